"""Time scales, the RK4 stability bound, default steps and the scheme choice.

Time scales of the swing equations (paper Sec. "Time scales"): the damping time
m_i/d_i, the mode periods 2π √(m/λ) and, on first-order nodes, the relaxation time
d_i/λ. The local stiffness κ_i of node i is λ_N, the Laplacian's largest eigenvalue
(``eigsh``), when m and d are homogeneous, else Gershgorin's 2 Σ_j |L_ij|.
Node i is modelled as the linear test system

    m_i c̈ + d_i ċ + k c = 0,   0 < k ≤ κ_i      (d_i ċ + k c = 0 if m_i = 0),

whose roots μ(k) must lie in RK4's stability region |R(hμ)| ≤ 1,
R(z) = 1 + z + z²/2 + z³/6 + z⁴/24. Along a ray of angle φ the region reaches
r(φ) ∈ [2.616, 2.954] (2.785 on the negative real axis, 2√2 on the imaginary one), so
node i allows h ≤ min_k r(arg μ(k))/|μ(k)|. For homogeneous m, d this is exact (the modes
of `eq:langevin2` decouple, λ_α ≤ λ_N); for heterogeneous m, d it is a local model: on
600 random graphs with random m ≥ 0 and d > 0 it gave 0.50–0.98 of the limit from the
Jacobian's exact spectrum (``rk4_stability_limit(..., exact=True)``), never more
(tests/test_dynamics_stability.py).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gridnoise.options import Dynamics, Scheme

from ._system import SwingSystem

logger = logging.getLogger(__name__)

__all__ = [
    "Dynamics",
    "Scheme",
    "accuracy_timestep",
    "oscillation_timestep",
    "shortest_oscillation",
    "default_timestep",
    "max_stable_dt",
    "check_stable_dt",
    "UnstableStepError",
    "rk4_stability_limit",
    "choose_scheme",
    "jacobian",
    "slowest_relaxation",
]

#: Shortest time scale of interest (s).
T_INTEREST = 0.1
#: Steps per time scale of interest in the accuracy rule.
STEPS_PER_SCALE = 10
#: Steps per noise correlation time τ0 in the accuracy rule.
STEPS_PER_TAU = 20


def largest_accuracy_step(tau0: float) -> float:
    """The largest step (s) the accuracy rule gives at correlation time ``tau0`` (s), on
    any grid: ``min(T_INTEREST / STEPS_PER_SCALE, tau0 / STEPS_PER_TAU)``; a grid's slow
    relaxation can only make it shorter (:func:`accuracy_timestep`)."""
    return min(T_INTEREST / STEPS_PER_SCALE, float(tau0) / STEPS_PER_TAU)


#: Steps per shortest local oscillation period 2π √(m_i/κ_i) when frequency or flow
#: statistics are requested (see :func:`oscillation_timestep`), per scheme.
STEPS_PER_OSCILLATION = {Scheme.ROS34PW2: 32, Scheme.RK4: 4}
#: Observables whose variance lives at the local oscillation periods.
FAST_OBSERVABLES = frozenset({"frequency", "flow"})
#: RK4 steps are chosen at most this fraction of the stability limit.
RK4_SAFETY = 0.9
#: Number of stiffness values k sampled in (0, κ_i] per node.
_N_K = 64


def rk4_amplification(z: np.ndarray) -> np.ndarray:
    """RK4 stability function R(z) = 1 + z + z²/2 + z³/6 + z⁴/24."""
    return 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))


@lru_cache(maxsize=1)
def _ray_table(n: int = 2049) -> tuple[np.ndarray, np.ndarray]:
    """r(φ) on φ ∈ [π/2, π]: first exit of |R(r e^{iφ})| ≤ 1 along the ray (bisection)."""
    phi = np.linspace(math.pi / 2, math.pi, n)
    u = np.exp(1j * phi)[:, None]
    grid = np.linspace(1e-2, 4.0, 400)
    outside = np.abs(rk4_amplification(grid[None, :] * u)) > 1.0
    first = np.argmax(outside, axis=1)
    lo = grid[first - 1]
    hi = grid[first]
    u = u[:, 0]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        out = np.abs(rk4_amplification(mid * u)) > 1.0
        hi = np.where(out, mid, hi)
        lo = np.where(out, lo, mid)
    return phi, lo


def rk4_step_limit(mu: np.ndarray) -> np.ndarray:
    """Largest h (s) with |R(h' μ)| ≤ 1 for all 0 < h' ≤ h, per eigenvalue μ (1/s)."""
    mu = np.asarray(mu, dtype=complex)
    phi_tab, r_tab = _ray_table()
    phi = np.clip(np.abs(np.angle(mu)), math.pi / 2, math.pi)
    pos = (phi - phi_tab[0]) / (phi_tab[1] - phi_tab[0])
    k = np.clip(np.floor(pos).astype(int), 0, len(phi_tab) - 2)
    r = np.minimum(r_tab[k], r_tab[k + 1])
    mag = np.abs(mu)
    with np.errstate(divide="ignore"):
        return np.where(mag > 0.0, r / np.where(mag > 0.0, mag, 1.0), np.inf)


def largest_laplacian_eigenvalue(system: SwingSystem) -> float:
    """λ_N of the cos-weighted Laplacian (pu), ``eigsh(which='LA')``, Gershgorin fallback."""
    lap = system.laplacian
    gersh = float(2.0 * np.max(system.weighted_degree))
    if system.n_nodes < 64:
        return float(np.linalg.eigvalsh(lap.toarray())[-1])
    try:
        val = spla.eigsh(
            lap,
            k=1,
            which="LA",
            return_eigenvectors=False,
            tol=1e-6,
            v0=np.ones(system.n_nodes) + np.arange(system.n_nodes) * 1e-3,
        )
        return float(min(val[0] * (1.0 + 1e-5), gersh))
    except spla.ArpackNoConvergence:
        logger.warning("eigsh did not converge: using the Gershgorin bound for λ_N")
        return gersh


def local_stiffness(system: SwingSystem) -> np.ndarray:
    """κ_i (pu), the largest stiffness node i can feel: λ_N if m and d are homogeneous
    (the modes decouple exactly), else Gershgorin's 2 Σ_j |L_ij|."""
    gersh = 2.0 * system.weighted_degree
    if np.ptp(system.inertia) == 0.0 and np.ptp(system.damping) == 0.0:
        return np.minimum(gersh, largest_laplacian_eigenvalue(system))
    return gersh


def _local_roots(m: np.ndarray, d: np.ndarray, kappa: np.ndarray) -> np.ndarray:
    """Roots μ (1/s) of m μ² + d μ + k = 0 for k sampled in (0, κ], shape (N, 2·_N_K)."""
    k = kappa[:, None] * (np.arange(1, _N_K + 1) / _N_K)[None, :]
    m = m[:, None]
    d = d[:, None]
    first = np.broadcast_to(-k / d, k.shape).astype(complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt((d * d - 4.0 * m * k).astype(complex))
        mm = np.where(m > 0.0, m, 1.0)
        plus = (-d + disc) / (2.0 * mm)
        minus = (-d - disc) / (2.0 * mm)
    second = m > 0.0
    return np.concatenate([np.where(second, plus, first), np.where(second, minus, first)], axis=1)


def rk4_stability_limit(system: SwingSystem, *, exact: bool = False) -> float:
    """Largest stable RK4 step (s) of the swing equations linearised at θ⁰.

    Parameters
    ----------
    system : SwingSystem
        The grid, its operating point and m, d.
    exact : bool
        Use the dense spectrum of the Jacobian (O(N³): small systems only) instead of
        the node-local model of the module notes.

    Returns
    -------
    float
        h_max (s) with |R(h μ)| ≤ 1 for every eigenvalue μ considered.

    Notes
    -----
    A first-order node alone gives h ≤ 2.785 d_i/κ_i (θ̇ = −(κ/d) θ); an underdamped
    second-order node h ≤ r(φ) √(m_i/κ_i), φ = arg μ, r ∈ [2.616, 2.954].
    """
    if exact:
        mu = np.linalg.eigvals(jacobian(system).toarray())
        mu = mu[np.abs(mu) > 1e-9 * np.max(np.abs(mu))]
        return float(np.min(rk4_step_limit(mu)))
    mu = _local_roots(system.inertia, system.damping, local_stiffness(system))
    return float(np.min(rk4_step_limit(mu)))


def jacobian(system: SwingSystem):
    """Jacobian (1/s) of (δ, ω_g) ↦ (δ̇, ω̇_g) at θ⁰, sparse, order (N + N_g).

    Rows: δ̇_g = ω_g; ω̇_g = −(L δ)_g/m_g − (d_g/m_g) ω_g; δ̇_l = −(L δ)_l/d_l.
    """
    n = system.n_nodes
    gen = np.flatnonzero(system.second_order)
    lap = system.laplacian.tocsr()
    sel = sp.csr_matrix((np.ones(len(gen)), (gen, np.arange(len(gen)))), shape=(n, len(gen)))
    m = system.inertia[gen]
    d = system.damping
    top = sp.hstack([-sp.diags(np.where(system.second_order, 0.0, 1.0 / d)) @ lap, sel])
    bottom = sp.hstack([-sp.diags(1.0 / m) @ lap[gen], -sp.diags(d[gen] / m)])
    return sp.vstack([top, bottom]).tocsr()


def fiedler(system: SwingSystem) -> tuple[float, np.ndarray]:
    """λ_2 (pu) and its unit eigenvector of the cos-weighted Laplacian (shift-invert)."""
    lap = system.laplacian
    if system.n_nodes < 64:
        vals, vecs = np.linalg.eigh(lap.toarray())
        return float(vals[1]), vecs[:, 1]
    shift = -1e-6 * float(np.mean(system.weighted_degree))
    vals, vecs = spla.eigsh(
        lap.tocsc(),
        k=2,
        sigma=shift,
        which="LM",
        v0=np.ones(system.n_nodes) + np.arange(system.n_nodes) * 1e-3,
    )
    order = np.argsort(vals)
    return float(vals[order[1]]), vecs[:, order[1]]


def slowest_relaxation(system: SwingSystem) -> float:
    """Slowest relaxation time (s) of the linearised dynamics, zero mode excluded.

    The Fiedler mode u₂ (L u₂ = λ₂ u₂) with m̄ = Σ m_i u_i², d̄ = Σ d_i u_i² relaxes at
    |Re μ| of m̄ μ² + d̄ μ + λ₂ = 0 (λ₂/d̄ if m̄ = 0); an underdamped node rings down over
    2 m_i/d_i. Returns the larger of the two times.
    """
    lam2, u = fiedler(system)
    mbar = float(np.sum(system.inertia * u * u))
    dbar = float(np.sum(system.damping * u * u))
    disc = dbar * dbar - 4.0 * mbar * lam2
    if mbar > 0.0 and disc < 0.0:  # underdamped: the pair rings down at d̄/(2m̄)
        rate = dbar / (2.0 * mbar)
    else:  # overdamped: the slow root 2λ₂/(d̄ + √disc), free of cancellation (m̄ → 0)
        rate = 2.0 * lam2 / (dbar + math.sqrt(max(disc, 0.0)))
    ring = float(np.max(2.0 * system.inertia / system.damping))
    return max(1.0 / rate, ring)


def shortest_oscillation(system: SwingSystem) -> float:
    """Shortest local oscillation period (s), min 2π √(m_i/κ_i) over second-order nodes.

    κ_i is :func:`local_stiffness`; ``inf`` if no node has inertia.
    """
    so = system.second_order
    if not np.any(so):
        return math.inf
    kappa = local_stiffness(system)[so]
    return float(np.min(2.0 * math.pi * np.sqrt(system.inertia[so] / kappa)))


def oscillation_timestep(system: SwingSystem, scheme: Scheme | str) -> float:
    """Step (s) that resolves the local oscillations carrying frequency and flow variance.

    ``T_min / STEPS_PER_OSCILLATION[scheme]``, T_min from :func:`shortest_oscillation`:
    32 steps for ROS34PW2 (whose L-stable damping of an under-resolved oscillation
    removes its variance), 4 for RK4 (whose damping at a stable step is far weaker).

    Notes
    -----
    Calibration (common random numbers, τ0 = 0.2 s, Lévy-OU source at the fourth
    generator, variance of frequency and flows against a step four times finer, largest
    error over nodes and over lines with at least 10⁻³ of the largest flow variance):
    case118 ``realistic`` (T_min = 0.046 s at bus 116: m = 0.027 pu s², κ = 494 pu,
    Q = √(mκ)/d ≈ 240), ROS34PW2: frequency 33% / 8.5% / 1.3% / 0.18% / 0.027%
    and flows 75% / 23% / 3.7% / 0.50% / 0.072% at dt = 10 / 5 / 2.5 / 1.25 / 0.625 ms,
    order ≈ 2.9; 32 steps per T_min (1.44 ms) give < 1% on both. Only the few nodes and
    lines at the lightly damped local oscillations err: the median error over nodes is
    0.09% even at 10 ms. Homogeneous case118 (m = 1, d = 0.5: T_min = 0.26 s, RK4):
    0.22% (frequency) and 0.21% (flows) at 10 ms (26 steps per T_min); at τ0 = 1 s,
    0.50% / 0.67% at 20 ms (13 steps) and 2.1% / 3.2% at 40 ms (6.5 steps). Homogeneous
    pegase1354 (T_min = 0.041 s, RK4, τ0 = 0.5 s): 0.27% / 0.64% at 10 ms (4.1 steps),
    hence 4 steps for RK4: both homogeneous grids keep the angles' 10 ms.
    pegase1354 ``realistic`` (T_min = 5.6 ms, ROS34PW2, τ0 = 0.5 s): frequency 5.6% /
    1.6% / 0.26% / 0.039% and flows 33% / 10% / 1.7% / 0.25% at 5 / 2.5 / 1.25 /
    0.625 ms: 1% needs ~0.9 ms ≈ T_min/6, so the rule's T_min/32 = 0.18 ms is about five
    times finer than needed there (the shortest period sits at a node carrying little
    variance); conservative, not tight, across grids.
    """
    scheme = Scheme.parse(scheme)
    return shortest_oscillation(system) / STEPS_PER_OSCILLATION[scheme]


def _fast(observables: Iterable[str]) -> bool:
    return bool(FAST_OBSERVABLES.intersection(str(o) for o in observables))


def accuracy_timestep(system: SwingSystem, tau0: float | None = None) -> float:
    """Step (s) that resolves the time scales of interest, whatever the stiffness.

    ``dt = min(T_INTEREST/10, τ0/20, t_slow/100)`` with T_INTEREST = 0.1 s
    (the physics of interest lives at 0.1–100 s; paper Sec. "Time scales": γ⁻¹ ≈
    2.5 s, T_α < 1 s), τ0 the noise correlation time if given and t_slow the slowest
    relaxation time (:func:`slowest_relaxation`), so that a system whose dynamics is
    all fast still gets a fine step. Faster scales (stiff loads' d/λ, the top mode
    periods) carry little of the angles' variance and are left to the scheme: the
    L-stable ROS34PW2 slaves them quasi-statically; RK4 must resolve them for stability
    anyway. Frequencies and line flows do carry variance at the local oscillation
    periods: :func:`choose_scheme` with ``observables`` adds :func:`oscillation_timestep`
    (on case118 ``realistic`` this step's 0.01 s left the frequency variance 33% and
    the flow variance 75% off at the worst node and line).

    Notes
    -----
    Calibration (common random numbers, ROS34PW2, τ0 = 1 s, κ2 against a step four
    times finer, largest error over the nodes): pegase2869 ``realistic`` 0.32% at
    0.01 s, 2.1% at 0.02 s; case118 ``realistic`` 0.25% at 0.01 s, 1.5% at 0.02 s.
    At τ0 = 0.1 s (pegase2869 ``realistic``): 0.20% at 0.005 s, 1.5% at 0.01 s, hence
    20 steps per τ0. Not covered: stiff grids whose machines ring lightly at periods
    near 0.1–0.2 s; the 10-node stiff test system (tests/test_dynamics_stiff.py) needs
    0.005 s for 1% (2–4% at 0.01 s). A step-halving check with ``noise_substeps``
    (common random numbers) measures the error of any job.
    """
    dt = min(T_INTEREST, slowest_relaxation(system) / 10.0) / STEPS_PER_SCALE
    if tau0 is not None:
        dt = min(dt, float(tau0) / STEPS_PER_TAU)
    return dt


def whole_step(dt: float, *spans: float) -> float:
    """The largest step (s) ``<= dt`` of which every span (s) is a whole number.

    Used where the step comes from a rule (``dt`` omitted): the duration and burn-in of
    a run must be whole numbers of steps. Spans of 0 are ignored; spans whose ratios are
    not fractions with denominators up to 10⁶ leave ``dt`` unchanged.

    Examples
    --------
    >>> round(whole_step(0.0035, 20.0, 5.0), 12)  # 5 s / 1429 steps
    0.003498950315
    >>> whole_step(0.01, 250.0, 20.0)
    0.01
    """
    from fractions import Fraction

    spans = tuple(float(s) for s in spans if s > 0)
    if not spans:
        return float(dt)
    base = spans[0]
    for span in spans[1:]:
        ratio = Fraction(span / base).limit_denominator(1_000_000)
        if abs(float(ratio) - span / base) > 1e-12 * span / base:
            return float(dt)
        base /= ratio.denominator
    return base / math.ceil(base / dt * (1.0 - 1e-12))


def max_stable_dt(system: SwingSystem, scheme: Scheme | str) -> float:
    """Largest step (s) the scheme is stable at: RK4's limit, ∞ for the L-stable ROS34PW2."""
    scheme = Scheme.parse(scheme)
    if scheme is Scheme.AUTO:
        raise ValueError("max_stable_dt needs a concrete scheme, not 'auto'")
    if scheme is Scheme.RK4:
        return rk4_stability_limit(system)
    return math.inf


class UnstableStepError(ValueError):
    """A step ``dt`` (s) above the scheme's stability ``limit`` (s) for a system."""

    def __init__(self, dt: float, limit: float, scheme: Scheme) -> None:
        super().__init__(
            f"dt = {dt:.3g} s exceeds the {scheme.value} stability limit "
            f"{limit:.3g} s of this system; use dt <= {limit:.3g} s or "
            f"scheme='ros34pw2'"
        )
        self.dt, self.limit, self.scheme = dt, limit, scheme


def check_stable_dt(system: SwingSystem, scheme: Scheme | str, dt: float) -> None:
    """The one stability check: ``dt`` (s) within :func:`max_stable_dt` of ``scheme``.

    Raises
    ------
    UnstableStepError
        If ``dt`` exceeds the limit (its ``limit`` attribute holds it, in s).
    """
    scheme = Scheme.parse(scheme)
    limit = max_stable_dt(system, scheme)
    if dt > limit:
        raise UnstableStepError(dt, limit, scheme)


def choose_scheme(
    system: SwingSystem,
    dt: float | None,
    scheme: Scheme | str = "auto",
    *,
    tau0: float | None = None,
    observables: Iterable[str] = (),
) -> tuple[Scheme, float]:
    """Resolve ``scheme`` and ``dt``: the documented per-job rule.

    ``auto``: the step is ``dt`` if given, else :func:`accuracy_timestep`; RK4 is used
    if that step is within ``RK4_SAFETY`` × the RK4 stability limit, else ROS34PW2 at
    that step. An explicit scheme with ``dt=None`` gets :func:`default_timestep`.
    With ``frequency`` or ``flow`` among ``observables`` and ``dt=None`` the rule's step
    is also at most :func:`oscillation_timestep` of the scheme; a given ``dt`` stays.
    """
    scheme = Scheme.parse(scheme)
    if scheme is not Scheme.AUTO:
        if dt is not None:
            return scheme, dt
        return scheme, default_timestep(system, scheme, tau0=tau0, observables=observables)
    if dt is not None:
        step = float(dt)
        rk4 = step <= RK4_SAFETY * rk4_stability_limit(system)
        return (Scheme.RK4 if rk4 else Scheme.ROS34PW2), step
    step = accuracy_timestep(system, tau0)
    if _fast(observables):
        rk4_step = min(step, oscillation_timestep(system, Scheme.RK4))
        if rk4_step <= RK4_SAFETY * rk4_stability_limit(system):
            return Scheme.RK4, rk4_step
        return Scheme.ROS34PW2, min(step, oscillation_timestep(system, Scheme.ROS34PW2))
    if step <= RK4_SAFETY * rk4_stability_limit(system):
        return Scheme.RK4, step
    return Scheme.ROS34PW2, step


def default_timestep(
    system: SwingSystem,
    scheme: Scheme | str = "auto",
    *,
    tau0: float | None = None,
    observables: Iterable[str] = (),
) -> float:
    """Default step (s): the accuracy step, capped at RK4_SAFETY × limit for RK4.

    Parameters
    ----------
    system : SwingSystem
        Grid, operating point, m and d.
    scheme : {"auto", "rk4", "ros34pw2"}
        ``auto`` applies :func:`choose_scheme`.
    tau0 : float, optional
        Noise correlation time (s), resolved with 20 steps if given.
    observables : sequence of str
        The requested observables; ``frequency`` or ``flow`` also caps the step at
        :func:`oscillation_timestep` of the scheme.
    """
    scheme = Scheme.parse(scheme)
    if scheme is Scheme.AUTO:
        return choose_scheme(system, None, scheme, tau0=tau0, observables=observables)[1]
    dt = accuracy_timestep(system, tau0)
    if _fast(observables):
        dt = min(dt, oscillation_timestep(system, scheme))
    if scheme is Scheme.RK4:
        dt = min(dt, RK4_SAFETY * rk4_stability_limit(system))
    return dt
