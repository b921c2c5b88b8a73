"""Named inertia and damping profiles ``(m_i, d_i)`` for the swing equations.

The swing equations (paper ``eq:generators``, linearised in ``eq:swinglin``) read
``m_i theta_i'' + d_i theta_i' = P_i - sum_j B_ij sin(theta_i - theta_j)`` with ``P_i`` in
per unit (pu) of the case's power base ``S_base`` and ``theta_i`` in rad. Hence

* ``m_i`` is in pu s^2 (pu power per rad/s^2). A synchronous machine of rated apparent
  power ``S_n`` (MVA) and inertia constant ``H`` (s, stored kinetic energy at rated
  speed per MVA of rating) has ``m = 2 H S_n / (omega_0 S_base)``, ``omega_0 = 2 pi f``
  the rated angular frequency in rad/s (Kundur, *Power System Stability and Control*,
  1994, sec. 3.9; Machowski, Bialek & Bumby, *Power System Dynamics*, 2008, sec. 5.1).
* ``d_i`` is in pu s (pu power per rad/s). A damping coefficient ``D`` in pu power per
  pu frequency on a base ``S`` corresponds to ``d = D S / (omega_0 S_base)``.

A profile is chosen by name (:class:`InertiaProfile`) through :func:`inertia_profile`,
or by calling its function directly. The ``grid`` argument is any object with the fields
of :class:`GridLike`; every profile is a pure, deterministic function of it and of its
parameters (``low_inertia`` also of its ``seed``).
"""

from __future__ import annotations

import csv
import enum
import logging
import math
from collections.abc import Callable
from pathlib import Path
from typing import Protocol

import numpy as np

__all__ = [
    "MACHINE_MAX",
    "PROFILE_PARAMETERS",
    "REQUIRED_PARAMETERS",
    "GridLike",
    "InertiaFileError",
    "InertiaProfile",
    "file",
    "homogeneous",
    "inertia_profile",
    "kuramoto",
    "low_inertia",
    "low_inertia_buses",
    "realistic",
]

logger = logging.getLogger(__name__)

#: Default inertia constant of synchronous machines, s (literature range 2-9 s).
DEFAULT_H = 5.0
#: Default damping-to-inertia ratio ``gamma = d/m`` of synchronous machines, 1/s.
DEFAULT_GAMMA = 0.3
#: Default load frequency sensitivity ``D_L``: % load change per % frequency change.
DEFAULT_LOAD_DAMPING = 1.5
#: Default floor of the bus (load) damping, as a fraction of the median generator damping.
DEFAULT_DAMPING_FLOOR = 0.1
#: Largest inertia m (pu s^2) and damping d (pu s) of a homogeneous profile: twelve
#: orders of magnitude past a large machine's (m ~ 1 pu s^2, d ~ 1 pu s on a 100 MVA
#: base). The numerics are checked to there (case5, theory and simulation, no floating
#: point warning at m = d = 1e12); at d = 1e300 the theory's (d/2m)^2 overflows.
MACHINE_MAX = 1e12
#: Default frequency droop of inverter-connected sources, pu frequency per pu power.
DEFAULT_INVERTER_DROOP = 0.05
#: Default speed droop ``R`` of the synchronous machines' primary (governor) control, pu
#: frequency per pu power on the machine rating (the usual 5 % setting, Kundur sec. 11.1;
#: Machowski, Bialek & Bumby ch. 9 give 4-9 % as typical).
DEFAULT_DROOP = 0.05


class InertiaProfile(enum.StrEnum):
    """Names of the inertia profiles, as written in configuration files."""

    HOMOGENEOUS = "homogeneous"
    REALISTIC = "realistic"
    LOW_INERTIA = "low_inertia"
    KURAMOTO = "kuramoto"
    FILE = "file"


class GridLike(Protocol):
    """The grid fields the profiles read (the grid loaders' model provides them)."""

    n_buses: int
    #: (N,) int, the case's bus numbers in the case's order.
    bus_numbers: np.ndarray
    #: (N,) bool, bus has an in-service synchronous generator.
    is_generator: np.ndarray
    #: (N,) float, summed rated apparent power of the bus's synchronous machines, MVA.
    gen_rating_mva: np.ndarray
    #: (N,) bool, bus has a static (inverter-connected) generator.
    is_inverter: np.ndarray
    #: System power base, MVA.
    base_mva: float
    #: Rated frequency, Hz.
    frequency_hz: float


class InertiaFileError(ValueError):
    """A machine-data CSV file cannot be used; the message names the file and the problem."""


# -------------------------------------------------------------------------- profiles


def homogeneous(grid: GridLike, m: float = 1.0, d: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Same inertia and damping on every bus, loads included.

    The homogeneous case of the paper's analytical treatment (``m_i = m``, ``d_i = d``,
    paper section 3, after ``eq:swinglin``).

    Parameters
    ----------
    grid : GridLike
    m : float
        Inertia, pu s^2, ``>= 0`` and at most :data:`MACHINE_MAX`.
    d : float
        Damping, pu s, ``> 0`` and at most :data:`MACHINE_MAX`.

    Returns
    -------
    m, d : ndarray, shape (N,)

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> homogeneous(SimpleNamespace(n_buses=2), m=2.0, d=0.1)
    (array([2., 2.]), array([0.1, 0.1]))
    """
    n = _n_buses(grid)
    m = _number(m, "m", minimum=0.0, maximum=MACHINE_MAX)
    d = _number(d, "d", minimum=0.0, strict=True, maximum=MACHINE_MAX)
    return np.full(n, m), np.full(n, d)


def kuramoto(grid: GridLike) -> tuple[np.ndarray, np.ndarray]:
    """First-order (Kuramoto-like) dynamics: ``m_i = 0``, ``d_i = 1`` pu s on every bus."""
    n = _n_buses(grid)
    return np.zeros(n), np.ones(n)


def realistic(
    grid: GridLike,
    H=DEFAULT_H,
    gamma: float = DEFAULT_GAMMA,
    load_damping: float = DEFAULT_LOAD_DAMPING,
    damping_floor: float = DEFAULT_DAMPING_FLOOR,
    load_mw=None,
    droop: float = DEFAULT_DROOP,
) -> tuple[np.ndarray, np.ndarray]:
    """Inertia from rated power, machine damping and primary control, light damping elsewhere.

    * **Synchronous generators** (``is_generator`` with ``gen_rating_mva > 0``):
      ``m_i = 2 H_i S_n,i / (omega_0 S_base)`` pu s^2, ``omega_0 = 2 pi frequency_hz``;
      damping ``gamma m_i`` with one ratio ``gamma = d/m`` for all machines. Machine
      measurements show that ``d/m`` varies little between machines (paper, ref.
      "gamma", before ``eq:langevin2``), and the PanTaGruEl parametrisation of
      continental Europe (Pagnier & Jacquod, PLoS ONE 14, e0213550, 2019; Tyloo,
      Pagnier & Jacquod, Sci. Adv. 5, eaaw8359, 2019) takes ``m_i`` proportional to
      rated power with a common ``d/m``. ``gamma = 0.3 /s`` corresponds to a damping
      coefficient ``D = 2 H gamma = 3`` pu (machine base, per pu frequency) at
      ``H = 5 s``, of the order of the values in Kundur (sec. 3.9, 12.3) and
      Machowski et al. (sec. 5.1); literature estimates of ``gamma`` span about
      0.2-0.5 /s.
    * **Primary (droop) control** of the synchronous machines adds
      ``S_n,i / (R omega_0 S_base)`` pu s to their damping: a governor of speed droop
      ``R`` (pu frequency per pu power on the machine rating) changes the mechanical
      power by ``-(S_n,i / R) (theta_i' / omega_0)`` MW (Kundur sec. 11.1, the
      composite frequency response characteristic ``beta = 1/R + D``; Machowski et al.
      ch. 9), so ``d_i = gamma m_i + S_n,i / (R omega_0 S_base)``. The governor and
      turbine lags (0.2-0.5 s, Kundur example 11.1; several seconds for reheat units)
      are neglected, so this is the damping seen by fluctuations slower than them (an
      upper bound at faster ones). ``R = 5 %`` gives ``20 S_n,i / (omega_0 S_base)``,
      about 7 times the machine damping ``gamma m`` at ``H = 5 s``; ``droop=0`` leaves
      the machines without primary control (exactly the profile without the droop term).
    * **Every bus** (loads, inverter-connected sources, and generator buses on top of
      their machines) gets ``m = 0`` and a load damping
      ``max(D_L P_L,i / (omega_0 S_base), f * median_g(gamma m_g))``: ``D_L`` is the
      load frequency sensitivity, typically 1-2 (% load per % frequency; Kundur sec.
      11.1.3), ``P_L,i >= 0`` the bus's load in MW (``load_mw``, or a ``load_mw`` field
      of the grid; none: only the floor), and the floor, a fraction ``f`` of the median
      generator damping, keeps ``d_i > 0`` on buses without load and bounds the fastest
      first-order time scale ``d_i / lambda`` of the massless buses (paper: loads and
      inverters have no inertia and a damping significantly smaller than generators,
      ref. Ber81). Inverter-connected sources carry no ratings in the case data, so
      they get the load rule; :func:`low_inertia` gives them droop damping.

    Parameters
    ----------
    grid : GridLike
    H : float, (low, high) tuple or list, or ndarray of shape (N,)
        Inertia constant of the synchronous machines, s (Kundur table 3.2: 2-4 s hydro,
        2.5-10 s thermal; Machowski et al. and Ulbig, Borsche & Andersson, IFAC
        Proc. 47, 7290, 2014: about 2-9 s). A scalar applies to all machines; a
        ``(low, high)`` pair assigns ``H`` linearly in the rank of the rating (smallest
        unit ``low``, largest ``high``; ties in bus order), deterministically; an array
        gives ``H`` per bus (read on synchronous-generator buses only).
    gamma : float
        ``d/m`` of synchronous machines, 1/s, ``> 0``.
    load_damping : float
        ``D_L``, pu/pu, ``>= 0``.
    damping_floor : float
        ``f``, fraction of the median generator damping, ``> 0``.
    load_mw : ndarray of shape (N,), optional
        Active load per bus, MW; negative values count as 0.
    droop : float
        ``R``, speed droop of the machines' primary control, pu, ``>= 0``; 0: none.
        The floor of the load damping stays a fraction of the machine damping
        ``gamma m`` (primary control does not change the loads).

    Returns
    -------
    m : ndarray, shape (N,)
        pu s^2 on the case's base ``base_mva``; 0 off synchronous generators.
    d : ndarray, shape (N,)
        pu s, ``> 0`` everywhere.

    Raises
    ------
    ValueError
        A parameter is out of range (the message names it), or the grid has no rated
        synchronous generator.
    """
    m, d_gen, d_bus = _realistic_parts(grid, H, gamma, load_damping, damping_floor, load_mw, droop)
    return m, d_gen + d_bus


def low_inertia_buses(
    grid: GridLike, fraction: float, seed: int = 0, selection: str = "random"
) -> np.ndarray:
    """Synchronous-generator buses turned inverter-connected by :func:`low_inertia`.

    ``k = round(fraction * n_g)`` of the ``n_g`` rated synchronous-generator buses
    (a bus with several machines counts once). ``selection="random"``: drawn without
    replacement by ``numpy.random.default_rng(seed)``; ``"largest"``: the ``k`` largest
    ratings (ties in bus order; ``seed`` unused).

    Returns
    -------
    ndarray of bool, shape (N,)
    """
    fraction = _number(fraction, "fraction", minimum=0.0, maximum=1.0)
    if selection not in ("random", "largest"):
        raise ValueError(f"selection must be one of 'random', 'largest'; got {selection!r}")
    rating = _array(grid, "gen_rating_mva", float)
    sync = np.flatnonzero(_array(grid, "is_generator", bool) & (rating > 0))
    k = math.floor(fraction * sync.size + 0.5)
    if selection == "random":
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise ValueError(f"seed must be an integer, got {seed!r}")
        chosen = np.random.default_rng(seed).choice(sync, size=k, replace=False)
    else:
        chosen = sync[np.argsort(-rating[sync], kind="stable")[:k]]
    mask = np.zeros(_n_buses(grid), dtype=bool)
    mask[chosen] = True
    return mask


def low_inertia(
    grid: GridLike,
    fraction: float,
    seed: int = 0,
    selection: str = "random",
    inverter_droop: float | None = DEFAULT_INVERTER_DROOP,
    m_v: float | None = None,
    d_v: float | None = None,
    **realistic_params,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`realistic`, with a fraction of the generators turned inverter-connected.

    The buses of :func:`low_inertia_buses` lose their inertia (``m = 0``) and their
    machine damping ``gamma m`` is replaced by the damping of a frequency-droop
    controlled inverter of the same rating, ``S_n / (R omega_0 S_base)`` pu s
    (``R``: droop, pu frequency per pu power; 4-5 % is the usual setting of primary
    control, Kundur sec. 11.2; Ulbig, Borsche & Andersson 2014 model converter-based
    units by such a droop term). ``inverter_droop=None`` keeps ``gamma m`` instead,
    isolating the loss of inertia. Load damping and its floor are those of the
    unmodified grid; the remaining machines keep their primary control (``droop``).

    **Grid-forming variant** (``m_v`` and ``d_v`` given): the converted buses become
    grid-forming inverters, virtual synchronous machines of the converted rating
    ``S_n`` with ``m = 2 m_v S_n / (omega_0 S_base)`` pu s^2 and damping
    ``d = d_v S_n / (omega_0 S_base)`` pu s in place of the droop term: ``m_v`` is a
    virtual inertia constant in s (like ``H``), ``d_v`` a damping in pu power per pu
    frequency on the converter rating (like ``1/R``: ``d_v = 20`` is the damping of a
    5 % droop). A droop-controlled grid-forming inverter is such a machine with
    ``m_v = d_v tau_f / 2`` for a power-measurement filter of time constant ``tau_f``
    (D'Arco & Suul, IEEE Trans. Smart Grid 5, 394, 2014); virtual inertia constants of
    2-10 s are typical (Tamrakar et al., Energies 10, 1685, 2017; Ulbig, Borsche &
    Andersson 2014). Without them (the default) the converted buses are grid-following:
    ``m = 0``, as above.

    Parameters
    ----------
    grid : GridLike
    fraction : float
        Fraction of synchronous-generator buses converted, in [0, 1].
    seed : int
        Seed of the random selection.
    selection : {"random", "largest"}
    inverter_droop : float or None
        ``R``, pu, ``> 0``.
    m_v : float, optional
        Virtual inertia constant of grid-forming inverters, s (converter rating), ``>= 0``.
    d_v : float, optional
        Virtual damping of grid-forming inverters, pu power per pu frequency on the
        converter rating, ``> 0``. Give both ``m_v`` and ``d_v``, or neither.
    **realistic_params
        ``H``, ``gamma``, ``load_damping``, ``damping_floor``, ``load_mw`` of
        :func:`realistic`.

    Returns
    -------
    m, d : ndarray, shape (N,)
        pu s^2 and pu s.
    """
    unknown = set(realistic_params) - _REALISTIC
    if unknown:
        raise ValueError(f"low_inertia: unknown parameter {sorted(unknown)[0]!r}")
    m, d_gen, d_bus = _realistic_parts(grid, **_realistic_defaults(realistic_params))
    converted = low_inertia_buses(grid, fraction, seed=seed, selection=selection)
    rating = _array(grid, "gen_rating_mva", float)
    scale = _omega0(grid) * _base(grid)
    if (m_v is None) != (d_v is None):
        raise ValueError("m_v and d_v: give both (grid-forming inverters) or neither")
    if m_v is not None:
        m_v = _number(m_v, "m_v", minimum=0.0)
        d_v = _number(d_v, "d_v", minimum=0.0, strict=True)
        d_gen = np.where(converted, d_v * rating / scale, d_gen)
        m = np.where(converted, 2.0 * m_v * rating / scale, m)
    else:
        if inverter_droop is not None:
            droop = _number(inverter_droop, "inverter_droop", minimum=0.0, strict=True)
            d_gen = np.where(converted, rating / (droop * _omega0(grid) * _base(grid)), d_gen)
        m = np.where(converted, 0.0, m)
    logger.info(
        "low_inertia: %d of %d generator buses inverter-connected",
        converted.sum(),
        np.count_nonzero(_array(grid, "gen_rating_mva", float) > 0),
    )
    return m, d_gen + d_bus


def file(grid: GridLike, path) -> tuple[np.ndarray, np.ndarray]:
    """Inertia and damping from a CSV file of the user's machine data.

    The file has a header row with the columns ``bus``, ``m``, ``d`` (any order, case
    and surrounding spaces ignored) and one row per bus: ``bus`` the case's bus number,
    ``m`` in pu s^2 (``>= 0``) and ``d`` in pu s (``> 0``) on the case's base. Every
    bus of the grid appears exactly once. Blank lines and lines starting with ``#``
    are skipped.

    Raises
    ------
    InertiaFileError
        (a ValueError) naming the file, and the line where there is one: unreadable
        file, missing or unknown columns, non-numeric or non-finite value, unknown,
        duplicate or missing bus, ``m < 0`` or ``d <= 0``, ``m`` or ``d`` above
        :data:`MACHINE_MAX`.
    """
    path = Path(path)
    rows = _read_rows(path)
    bus_numbers = _array(grid, "bus_numbers", np.int64)
    position = {int(b): i for i, b in enumerate(bus_numbers)}
    m = np.full(bus_numbers.size, np.nan)
    d = np.full(bus_numbers.size, np.nan)
    seen: dict[int, int] = {}
    for line, bus, m_i, d_i in rows:
        where = f"{path}: line {line}"
        if bus not in position:
            raise InertiaFileError(f"{where}: bus {bus} is not a bus of the grid")
        if bus in seen:
            raise InertiaFileError(f"{where}: bus {bus} appears twice (also line {seen[bus]})")
        if m_i < 0:
            raise InertiaFileError(f"{where}: m = {m_i} < 0 at bus {bus}")
        if d_i <= 0:
            raise InertiaFileError(f"{where}: d = {d_i} <= 0 at bus {bus}")
        for name, value, unit in (("m", m_i, "pu s^2"), ("d", d_i, "pu s")):
            if value > MACHINE_MAX:
                raise InertiaFileError(
                    f"{where}: {name} = {value:g} {unit} at bus {bus} exceeds {MACHINE_MAX:g} "
                    f"{unit}, far past any machine (the numerics are checked to there)"
                )
        seen[bus] = line
        m[position[bus]], d[position[bus]] = m_i, d_i
    missing = bus_numbers[np.isnan(m)]
    if missing.size:
        listed = ", ".join(str(b) for b in missing[:10]) + (" ..." if missing.size > 10 else "")
        raise InertiaFileError(f"{path}: {missing.size} buses missing: {listed}")
    return m, d


# --------------------------------------------------------------------------- by name

_REALISTIC = frozenset({"H", "gamma", "load_damping", "damping_floor", "load_mw", "droop"})

#: The keyword parameters each profile function takes (``low_inertia`` also takes those of
#: ``realistic``): the one table the config's ``inertia:`` entries are checked against.
PROFILE_PARAMETERS: dict[InertiaProfile, frozenset[str]] = {
    InertiaProfile.HOMOGENEOUS: frozenset({"m", "d"}),
    InertiaProfile.REALISTIC: _REALISTIC,
    InertiaProfile.LOW_INERTIA: frozenset(
        {"fraction", "seed", "selection", "inverter_droop", "m_v", "d_v"}
    )
    | _REALISTIC,
    InertiaProfile.KURAMOTO: frozenset(),
    InertiaProfile.FILE: frozenset({"path"}),
}
#: The parameter a profile cannot do without, where it has one.
REQUIRED_PARAMETERS: dict[InertiaProfile, str] = {
    InertiaProfile.LOW_INERTIA: "fraction",
    InertiaProfile.FILE: "path",
}

_FUNCTIONS: dict[InertiaProfile, Callable[..., tuple[np.ndarray, np.ndarray]]] = {
    InertiaProfile.HOMOGENEOUS: homogeneous,
    InertiaProfile.REALISTIC: realistic,
    InertiaProfile.LOW_INERTIA: low_inertia,
    InertiaProfile.KURAMOTO: kuramoto,
    InertiaProfile.FILE: file,
}


def inertia_profile(grid: GridLike, name, **params) -> tuple[np.ndarray, np.ndarray]:
    """Inertia ``m`` (pu s^2) and damping ``d`` (pu s) of every bus, by profile name.

    Parameters
    ----------
    grid : GridLike
    name : str or InertiaProfile
        One of ``homogeneous``, ``realistic``, ``low_inertia``, ``kuramoto``, ``file``.
    **params
        The profile function's keyword parameters (``low_inertia`` also accepts those
        of ``realistic``).

    Returns
    -------
    m, d : ndarray, shape (N,)

    Raises
    ------
    ValueError
        Unknown name (the message lists the profiles), unknown, missing or
        out-of-range parameter (the message names it).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> inertia_profile(SimpleNamespace(n_buses=3), "kuramoto")
    (array([0., 0., 0.]), array([1., 1., 1.]))
    """
    try:
        profile = InertiaProfile(name)
    except ValueError:
        choices = ", ".join(p.value for p in InertiaProfile)
        raise ValueError(f"unknown inertia profile {name!r}; choose one of: {choices}") from None
    allowed = PROFILE_PARAMETERS[profile]
    for key in params:
        if key not in allowed:
            listed = ", ".join(sorted(allowed)) or "none"
            raise ValueError(
                f"unknown parameter {key!r} for inertia profile '{profile}'; allowed: {listed}"
            )
    required = REQUIRED_PARAMETERS.get(profile)
    if required is not None and required not in params:
        raise ValueError(f"inertia profile '{profile}' needs the parameter {required!r}")
    return _FUNCTIONS[profile](grid, **params)


# --------------------------------------------------------------------------- helpers


def _realistic_defaults(params: dict) -> dict:
    out = {
        "H": DEFAULT_H,
        "gamma": DEFAULT_GAMMA,
        "load_damping": DEFAULT_LOAD_DAMPING,
        "damping_floor": DEFAULT_DAMPING_FLOOR,
        "load_mw": None,
        "droop": DEFAULT_DROOP,
    }
    out.update(params)
    return out


def _realistic_parts(grid, H, gamma, load_damping, damping_floor, load_mw, droop):
    """(m, generator damping gamma m + droop term, bus load damping with floor), each (N,)."""
    gamma = _number(gamma, "gamma", minimum=0.0, strict=True)
    droop = _number(droop, "droop", minimum=0.0)
    load_damping = _number(load_damping, "load_damping", minimum=0.0)
    damping_floor = _number(damping_floor, "damping_floor", minimum=0.0, strict=True)
    rating = _array(grid, "gen_rating_mva", float)
    if np.any(~np.isfinite(rating)) or np.any(rating < 0):
        raise ValueError("grid.gen_rating_mva must be finite and >= 0")
    is_gen = _array(grid, "is_generator", bool)
    sync = is_gen & (rating > 0)
    if not sync.any():
        raise ValueError("realistic: the grid has no synchronous generator with a rating > 0")
    if np.any(is_gen & ~sync):
        logger.info("%d generator buses without rating get m = 0", np.count_nonzero(is_gen & ~sync))
    scale = _omega0(grid) * _base(grid)
    m = np.where(sync, 2.0 * _inertia_constants(H, rating, sync) * rating / scale, 0.0)
    d_gen = gamma * m
    load = _load_mw(grid, load_mw)
    floor = damping_floor * np.median(d_gen[sync])
    d_bus = np.maximum(load_damping * load / scale, floor)
    if droop > 0:  # primary control (Kundur sec. 11.1): S_n / (R omega_0 S_base)
        d_gen = d_gen + np.where(sync, rating / (droop * scale), 0.0)
    return m, d_gen, d_bus


def _inertia_constants(H, rating: np.ndarray, sync: np.ndarray) -> np.ndarray:
    """H per bus, s (values off ``sync`` are irrelevant and set to 0)."""
    n = rating.size
    if isinstance(H, tuple | list):
        if len(H) != 2:
            raise ValueError(f"H range must be (low, high), got {H!r}")
        low = _number(H[0], "H", minimum=0.0, strict=True)
        high = _number(H[1], "H", minimum=0.0, strict=True)
        if high < low:
            raise ValueError(f"H range (low, high) needs low <= high, got {H!r}")
        idx = np.flatnonzero(sync)
        rank = np.empty(idx.size)
        rank[np.argsort(rating[idx], kind="stable")] = np.arange(idx.size)
        out = np.zeros(n)
        span = max(idx.size - 1, 1)
        out[idx] = low + (high - low) * (rank / span if idx.size > 1 else 0.5)
        return out
    if isinstance(H, np.ndarray):
        if H.shape != (n,):
            raise ValueError(f"H array must have shape ({n},), got {H.shape}")
        values = np.asarray(H, dtype=float)
        if not np.all(np.isfinite(values[sync])) or np.any(values[sync] <= 0):
            raise ValueError("H must be finite and > 0 at every synchronous-generator bus")
        return np.where(sync, values, 0.0)
    return np.where(sync, _number(H, "H", minimum=0.0, strict=True), 0.0)


def _load_mw(grid, load_mw) -> np.ndarray:
    n = _n_buses(grid)
    if load_mw is None:
        load_mw = getattr(grid, "load_mw", None)
    if load_mw is None:
        return np.zeros(n)
    load = np.asarray(load_mw, dtype=float)
    if load.shape != (n,) or not np.all(np.isfinite(load)):
        raise ValueError(f"load_mw must be a finite array of shape ({n},)")
    return np.clip(load, 0.0, None)


def _read_rows(path: Path) -> list[tuple[int, int, float, float]]:
    """(line, bus, m, d) of each data row of a machine-data CSV."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InertiaFileError(f"{path}: cannot read the file ({exc})") from exc
    lines = [
        (k, row)
        for k, row in enumerate(text.splitlines(), start=1)
        if row.strip() and not row.lstrip().startswith("#")
    ]
    if not lines:
        raise InertiaFileError(f"{path}: the file is empty (expected columns bus, m, d)")
    header = [h.strip().lower() for h in _fields(lines[0][1])]
    columns = _header_columns(path, header)
    rows = []
    for line, text in lines[1:]:
        fields = _fields(text)
        if len(fields) != len(header):
            raise InertiaFileError(
                f"{path}: line {line}: {len(fields)} fields, the header has {len(header)}"
            )
        bus = _parse(path, line, "bus", fields[columns["bus"]], int)
        m = _parse(path, line, "m", fields[columns["m"]], float)
        d = _parse(path, line, "d", fields[columns["d"]], float)
        rows.append((line, bus, m, d))
    return rows


def _fields(row: str) -> list[str]:
    return next(csv.reader([row]), [])


def _header_columns(path: Path, header: list[str]) -> dict[str, int]:
    unknown = [h for h in header if h not in ("bus", "m", "d")]
    if unknown:
        raise InertiaFileError(f"{path}: unknown column {unknown[0]!r} (expected bus, m, d)")
    missing = [c for c in ("bus", "m", "d") if c not in header]
    if missing:
        raise InertiaFileError(f"{path}: missing column {missing[0]!r} (expected bus, m, d)")
    if len(set(header)) != len(header):
        raise InertiaFileError(f"{path}: a column appears twice in the header")
    return {c: header.index(c) for c in ("bus", "m", "d")}


def _parse(path: Path, line: int, column: str, text: str, kind):
    try:
        value = kind(text.strip())
    except ValueError:
        expected = "an integer bus number" if kind is int else "a number"
        raise InertiaFileError(
            f"{path}: line {line}: {column} = {text.strip()!r} is not {expected}"
        ) from None
    if kind is float and not math.isfinite(value):
        raise InertiaFileError(f"{path}: line {line}: {column} = {text.strip()!r} is not finite")
    return value


def _number(value, name: str, minimum=None, maximum=None, strict: bool = False) -> float:
    """A finite real parameter in range, or a ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise ValueError(f"{name} must be {'>' if strict else '>='} {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be <= {maximum}, got {value}")
    return value


def _n_buses(grid) -> int:
    return int(grid.n_buses)


def _array(grid, field: str, dtype) -> np.ndarray:
    arr = np.asarray(getattr(grid, field), dtype=dtype)
    if arr.shape != (_n_buses(grid),):
        raise ValueError(f"grid.{field} must have shape ({_n_buses(grid)},), got {arr.shape}")
    return arr


def _omega0(grid) -> float:
    """Rated angular frequency ``omega_0 = 2 pi f``, rad/s."""
    return 2.0 * math.pi * _number(grid.frequency_hz, "grid.frequency_hz", minimum=0.0, strict=True)


def _base(grid) -> float:
    return _number(grid.base_mva, "grid.base_mva", minimum=0.0, strict=True)
