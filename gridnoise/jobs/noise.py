"""The noise job kind: one parameter point × R realisations → one ``xarray.Dataset``.

Parameter space: ``inertia`` × ``tau0`` (× ``correlation`` where ``sources.correlation``
is given) × ``n_sources`` × ``placement``. A job simulates
the swing equations under the config's feed-in noise (unless ``simulation: false``) and
computes the exact theory, the placement's distances and Green's functions at every node.
Its result holds the variables of :mod:`gridnoise.contract` that :func:`job_template`
lists: one group per optional part (simulation, histogram, recorded noise, Green's
functions, map), each filled by one step of :func:`run_job`.
"""

from __future__ import annotations

import functools
import json
import logging
import math

import numpy as np
import xarray as xr

from gridnoise.config import ConfigError, Placement, SweepConfig
from gridnoise.contract import (
    AXES,
    COORDINATES,
    CORRECTED,
    CORRELATION,
    EXPLICIT_PLACEMENT,
    GREEN,
    INT_FILL,
    LINE_COORDS,
    MAP_VARIABLES,
    N_SOURCES,
    NODE,
    NODE_ATTRS,
    PLACEMENT,
    PLACEMENT_COORDS,
    PLACEMENT_VARIABLES,
    PROFILE_VARIABLES,
    SIMULATED,
    TAU0,
    THEORY,
    VARIABLES,
)
from gridnoise.jobs import _observables as observables
from gridnoise.jobs._context import JobContext, check_stable_step, context, inertia_axis, systems
from gridnoise.jobs._costs import JobCost
from gridnoise.jobs._placement import clustered_draw

__all__ = [
    "NoisePoint",
    "build_space",
    "validate_for_grid",
    "job_cost",
    "job_template",
    "store_depends_on",
    "store_attrs",
    "run_job",
    "run",
    "draw_sources",
    "noise_for",
    "SIMULATED",
    "THEORY",
    "GREEN",
    "PLACEMENT_COORDS",
    "INT_FILL",
    "MAX_COARSENING",
    "THEORY_TOL",
]

log = logging.getLogger(__name__)

THEORY_TOL = 1e-6  # relative accuracy of the per-job theory (stationary_cumulants)
#: A given ``simulation.dt`` beyond this many accuracy steps of the grid's dynamics (τ0
#: aside: a step far above τ0 holds the noise's exact step average, the white-noise limit
#: of configs/figS1-above.yaml) is refused: fewer than five steps per slowest relaxation
#: time, or above 0.2 s. The stiff scheme stays stable at any step, but the statistics are
#: off by tens of percent (case118, τ0 = 0.5 s: dt = 1 s gives a variance 20% low,
#: dt = 30 s ninefold low).
MAX_COARSENING = 20.0
#: Seed-sequence word that separates the recorded noise sample from the simulation's stream.
_NOISE_RECORD_KEY = 0x5352
#: Variables of the template before the optional groups, in store order.
_NODE_VARIABLES = (
    *SIMULATED,
    *THEORY,
    "resistance_distance",
    "participation_number",
    *CORRECTED,
)


# --- the parameter space -------------------------------------------------------------------


class NoisePoint(float):
    """A value of the axis ``tau0``: the correlation time (s), and its position ``index``
    in ``noise.tau0``, which picks the per-τ0 noise parameters (a list of ``skewness``/
    ``kurtosis``). A float: ``params["tau0"]`` compares, hashes and prints as the time.

    Examples
    --------
    >>> p = NoisePoint(0.5, 1)
    >>> p == 0.5, p.index, {0.5: "x"}[p]
    (True, 1, 'x')
    """

    index: int

    def __new__(cls, tau0: float, index: int) -> NoisePoint:
        self = super().__new__(cls, tau0)
        self.index = int(index)
        return self

    def __reduce__(self):
        return (NoisePoint, (float(self), self.index))

    @property
    def tau0(self) -> float:
        """The correlation time (s), as a plain float."""
        return float(self)


def draw_sources(rng: np.random.Generator, k: int, params: dict, *, candidates: tuple) -> tuple:
    """The k-th random placement: ``n_sources`` distinct candidate buses (indices).

    A permutation prefix: with common random numbers across ``n_sources`` (nested
    placements), the sources of a smaller M are among those of a larger M.
    """
    m = int(params[N_SOURCES])
    return tuple(sorted(int(c) for c in rng.permutation(np.asarray(candidates))[:m]))


def _source_sets(n_candidates: int, params: dict) -> int:
    """How many different sets of ``n_sources`` buses ``n_candidates`` candidates give."""
    return math.comb(n_candidates, int(params[N_SOURCES]))


def _explicit_sources(rng, k: int, params: dict, *, sets: dict) -> tuple:
    return sets[int(params[N_SOURCES])][k]


def build_space(cfg: SweepConfig, ctx: JobContext):
    """The parameter space: axes ``inertia``, ``tau0``, ``n_sources``, ``placement``, and
    ``correlation`` after ``tau0`` where ``sources.correlation`` is given."""
    from sweep import Axis, ParameterSpace, RandomAxis

    src, tau0 = cfg.sources, list(cfg.noise.tau0)
    points = [NoisePoint(float(t), k) for k, t in enumerate(tau0)]
    axes = [
        inertia_axis(cfg),
        Axis(TAU0, points, labels=tau0, units=AXES[TAU0][0], long_name=AXES[TAU0][1]),
    ]
    if src.correlation_axis:
        units, name = AXES[CORRELATION]
        axes.append(Axis(CORRELATION, src.correlations, units=units, long_name=name))
    m_units, m_name = AXES[N_SOURCES]
    if src.nodes is not None:
        sets: dict[int, list[tuple]] = {}
        for s in src.nodes:
            sets.setdefault(len(s), []).append(tuple(sorted(int(i) for i in ctx.grid.index_of(s))))
        sizes = sorted(sets)
        draw = functools.partial(_explicit_sources, sets=sets)
        units, name = EXPLICIT_PLACEMENT
        axes += [
            Axis(N_SOURCES, sizes, units=m_units, long_name=m_name),
            RandomAxis(
                PLACEMENT,
                len(sets[sizes[0]]),
                draw,
                depends_on=(N_SOURCES,),
                units=units,
                long_name=name,
            ),
        ]
    else:
        draw = functools.partial(draw_sources, candidates=tuple(int(c) for c in ctx.candidates))
        distinct = functools.partial(_source_sets, len(ctx.candidates))
        if src.placement is Placement.clustered:
            draw, distinct = clustered_draw(ctx.grid, ctx.candidates, src.n_sources, src.radius)
        units, name = AXES[PLACEMENT]
        axes += [
            Axis(N_SOURCES, list(src.n_sources), units=m_units, long_name=m_name),
            RandomAxis(
                PLACEMENT,
                src.placements,
                draw,
                depends_on=(N_SOURCES,),
                nested=src.nested,
                units=units,
                long_name=name,
                distinct=distinct if ctx.placement_rule >= 2 else None,
            ),
        ]
    return ParameterSpace(axes, seed=cfg.seed)


# --- validation against the grid -----------------------------------------------------------


def validate_for_grid(cfg: SweepConfig, ctx: JobContext) -> None:
    """Checks that need the grid: source counts and buses, observation buses, dt bounds.

    Raises
    ------
    ConfigError
        Naming the key, e.g. ``sources.n_sources``, ``inertia.0`` or ``simulation.dt``.
    """
    by_label = systems(cfg, ctx)
    _check_sources(cfg, ctx)
    _check_theory_cost(cfg, ctx)
    if cfg.simulate:
        _check_simulation(cfg, ctx, by_label)


def _check_sources(cfg: SweepConfig, ctx: JobContext) -> None:
    grid, src = ctx.grid, cfg.sources
    if src.nodes is None:
        too_many = [m for m in src.n_sources if m > len(ctx.candidates)]
        if too_many:
            which = "buses with load" if src.candidates.value == "loads" else "candidate buses"
            raise ConfigError(
                f"sources.n_sources: {too_many[0]} exceeds the {len(ctx.candidates)} "
                f"{which} of {grid.name} (candidates: {src.candidates.value})"
            )
        return
    for s in src.nodes:
        missing = [b for b in s if b not in set(grid.bus_numbers.tolist())]
        if missing:
            raise ConfigError(
                f"sources.nodes: bus {missing[0]} is not in grid {grid.name!r} (after preparation)"
            )
    counts: dict[int, int] = {}
    for s in src.nodes:
        counts[len(s)] = counts.get(len(s), 0) + 1
    if len(set(counts.values())) > 1:
        raise ConfigError(
            "sources.nodes: give the same number of sets for every set size "
            f"(they form the placement axis); got {counts}"
        )


def _check_simulation(cfg: SweepConfig, ctx: JobContext, by_label: dict) -> None:
    """Observation buses exist; a given ``simulation.dt`` is stable and resolves the dynamics."""
    from gridnoise.dynamics import accuracy_timestep, choose_scheme

    sim, grid = cfg.simulation, ctx.grid
    bad = [b for b in sim.observe if b not in set(grid.bus_numbers.tolist())]
    if bad:
        raise ConfigError(f"simulation.observe: bus {bad[0]} is not in grid {grid.name!r}")
    if sim.dt is None:
        return
    coarse_for = []
    for entry in cfg.inertia:
        system = by_label[entry.name]
        scheme, dt = choose_scheme(system, sim.dt, sim.scheme)
        check_stable_step("simulation.dt", system, scheme, dt, entry.name, grid.name)
        coarse = MAX_COARSENING * accuracy_timestep(system)  # the grid's, not tau0's
        if dt > coarse:  # stable (stiff) but resolving nothing
            raise ConfigError(
                f"simulation.dt: {dt:g} s is more than {MAX_COARSENING:g}× the accuracy step "
                f"{coarse / MAX_COARSENING:.3g} s of the dynamics for inertia {entry.name!r}: "
                f"fewer than five steps per slowest relaxation time, or above 0.2 s "
                f"({scheme.value} stays stable, the statistics do not; omit dt for the "
                "accuracy rule per job)"
            )
        fine = accuracy_timestep(system, min(cfg.noise.tau0))
        if dt > 1.5 * fine:
            coarse_for.append((dt, fine, entry.name))
    for dt, fine, name in coarse_for:  # once every check passed: a refusal stays one line
        log.warning(
            "simulation.dt = %g s is coarser than the accuracy step %.3g s for "
            "inertia %r at tau0 = %g s: expect percent-level errors in the "
            "variance (omit dt to use the accuracy rule per job)",
            dt,
            fine,
            name,
            min(cfg.noise.tau0),
        )
    _warn_unresolved_oscillations(cfg, by_label)


def _warn_unresolved_oscillations(cfg: SweepConfig, by_label: dict) -> None:
    """One warning if a given ``simulation.dt`` under-resolves the local oscillations that
    carry frequency and flow variance (:func:`gridnoise.dynamics.oscillation_timestep`)."""
    from gridnoise.dynamics import choose_scheme, oscillation_timestep, shortest_oscillation

    if not observables.requested(cfg):
        return
    sim, worst = cfg.simulation, None
    for entry in cfg.inertia:
        system = by_label[entry.name]
        scheme, dt = choose_scheme(system, sim.dt, sim.scheme)
        step = oscillation_timestep(system, scheme)
        if dt > step * (1.0 + 1e-9) and (worst is None or step < worst[0]):
            worst = (step, shortest_oscillation(system), entry.name, scheme)
    if worst is not None:
        step, period, name, scheme = worst
        log.warning(
            "simulation.dt = %g s under-resolves the local oscillation period %.3g s "
            "(inertia %r, %s) that carries the frequency and flow variance: use "
            "simulation.dt <= %.3g s, or omit it for the rule per job",
            sim.dt,
            period,
            name,
            scheme.value,
            step,
        )


def schemes(cfg: SweepConfig, ctx: JobContext) -> set:
    """The integration schemes the jobs use (:func:`gridnoise.dynamics.choose_scheme` per
    inertia entry and ``tau0``, as each job resolves it); none without a simulation."""
    from gridnoise.dynamics import choose_scheme

    if not cfg.simulate:
        return set()
    sim, names = cfg.simulation, observables.requested(cfg)
    found: set = set()
    for entry in cfg.inertia:
        system = ctx.system(entry.name)
        for t in cfg.noise.tau0 if sim.dt is None else cfg.noise.tau0[:1]:  # a dt: one scheme
            found.add(choose_scheme(system, sim.dt, sim.scheme, tau0=t, observables=names)[0])
            if len(found) == 2:  # both: no need to look further (each look is an eigensolve)
                return found
    return found


def _uniform(m: np.ndarray, d: np.ndarray) -> bool:
    return bool(np.ptp(m) == 0 and np.ptp(d) == 0)


def _check_theory_cost(cfg: SweepConfig, ctx: JobContext) -> None:
    """Refuse uniform profiles so weakly damped that the exact theory's cost is unbounded.

    The theory's quadrature needs panels in proportion to the quality factor of the
    slowest-decaying oscillation (:func:`gridnoise.theory.quadrature_panels_bound`) and
    stops past :data:`~gridnoise.theory.MAX_PANELS`; other profiles meet that
    limit in the job (recorded failed with the reason).
    """
    from gridnoise.theory import MAX_PANELS, quadrature_panels_bound

    for k, entry in enumerate(cfg.inertia):
        m, d = ctx.profile(entry.name)
        if not (_uniform(m, d) and m[0] > 0):
            continue
        bound = quadrature_panels_bound(ctx.op.laplacian, m[0], d[0], THEORY_TOL)
        if bound > MAX_PANELS:
            d_min = d[0] * bound / MAX_PANELS
            raise ConfigError(
                f"inertia.{k}: damping d = {d[0]:g} pu s with m = {m[0]:g} pu s^2 is too weak "
                f"for the exact theory on {ctx.grid.name}: its oscillations live ~"
                f"{2 * m[0] / d[0] * np.log(1 / THEORY_TOL):.2g} s, which needs up to "
                f"{bound:.2g} quadrature panels (at most {MAX_PANELS}); use d >= {d_min:.2g} "
                "pu s at this m"
            )


def job_cost(cfg: SweepConfig, ctx: JobContext) -> JobCost:
    """A lower bound of the largest job's integration (:class:`~gridnoise.jobs.JobCost`).

    Its steps are ``duration / dt`` at the given ``simulation.dt``, or at the largest step
    the accuracy rule can give, ``min(0.01 s, τ0 / 20)`` at the shortest τ0
    (:func:`gridnoise.dynamics.largest_accuracy_step`); its memory is the kernel's arrays
    for every realisation at once (state, stage buffers and moment sums: twelve (N, R)
    float64 planes for RK4, the lightest scheme; :class:`gridnoise.dynamics._simulate.
    _Kernel`), with the recorded noise and the histograms of the result. None of the
    theory is counted. Theory only (``simulation: false``): no integration.
    """
    from gridnoise.dynamics import largest_accuracy_step

    if not cfg.simulate:
        return JobCost()
    sim, n = cfg.simulation, ctx.grid.n_buses
    dt = sim.dt or largest_accuracy_step(min(cfg.noise.tau0))
    steps, r = sim.duration / dt, int(sim.realisations)
    dt_key = "simulation.dt" if sim.dt else "noise.tau0"
    # the result's parts that grow with keys: recorded noise, histograms (int64, float64)
    result = 8.0 * sim.record_noise + 16.0 * len(sim.observe) * (sim.histogram_bins + 2)
    return JobCost(
        node_steps=float(n) * r * steps,
        steps_what=f"{n} nodes x {r} realisations x {steps:.3g} steps of {dt:g} s",
        time_keys=f"simulation.duration, simulation.realisations or {dt_key}",
        memory=_KERNEL_PLANES * 8.0 * n * r + result,
        memory_what=f"the integrator's state and sums of {n} nodes x {r} realisations",
        memory_keys="simulation.realisations",
    )


#: (N, R) float64 planes of the RK4 kernel: θ, ω, the moment sums (5), the stages (5).
_KERNEL_PLANES = 12


# --- the result template -------------------------------------------------------------------


def _variable(name: str, values) -> tuple:
    """``(dims, values, attrs)`` of a contract variable."""
    v = VARIABLES[name]
    return (v.dims, values, v.attrs())


def job_template(cfg: SweepConfig, ctx: JobContext) -> xr.Dataset:
    """One job's result: variables, dims, dtypes and attributes (the dataset contract).

    Optional parts: ``histogram``/``histogram_edges`` (``simulation.observe``),
    ``noise_series``/``noise_dt`` (``simulation.record_noise``), ``green_g1``..``green_g4``
    (``theory.green_functions``), the map ``bus_x``, ``bus_y``, ``branch_from``,
    ``branch_to`` (``report.map``).
    """
    n = ctx.grid.n_buses
    names = [k for k in _NODE_VARIABLES if cfg.simulate or k not in SIMULATED + CORRECTED]
    data = {k: _variable(k, np.full(n, np.nan)) for k in names}
    data["is_source"] = _variable("is_source", np.zeros(n, bool))
    data["distance"] = _variable("distance", np.full(n, INT_FILL, np.int64))
    coords = {NODE: xr.DataArray(ctx.grid.bus_numbers, dims=NODE, attrs=dict(NODE_ATTRS))}
    if cfg.simulate:
        data.update(_simulation_variables(cfg))
        if cfg.simulation.observe:
            coords["observer"] = (
                "observer",
                np.asarray(cfg.simulation.observe, np.int64),
                COORDINATES["observer"].attrs(),
            )
    if cfg.theory.green_functions:
        data.update({g: _variable(g, np.full(n, np.nan)) for g in GREEN})
    if cfg.report.map:
        from gridnoise.layout import map_variables

        data.update(map_variables(ctx.grid))
    data.update(observables.template_variables(cfg, ctx))  # frequency and flow (observables:)
    out = xr.Dataset(data, coords=coords)
    for name in ("distance", "histogram"):  # integers: a real fill value for jobs not done
        if name in out:
            out[name].encoding["_FillValue"] = INT_FILL
    return out


def _simulation_variables(cfg: SweepConfig) -> dict:
    """The simulation's scalar and optional variables (histogram, recorded noise)."""
    sim = cfg.simulation
    data = {
        "noise_skewness": _variable("noise_skewness", np.nan),
        "noise_kurtosis": _variable("noise_kurtosis", np.nan),
    }
    n_src = _max_sources(cfg)
    for name in ("source_noise_skewness", "source_noise_kurtosis"):
        data[name] = _variable(name, np.full(n_src, np.nan))
    if sim.observe:
        k, b = len(sim.observe), sim.histogram_bins
        data["histogram"] = _variable("histogram", np.full((k, b + 2), INT_FILL, np.int64))
        data["histogram_edges"] = _variable("histogram_edges", np.full((k, b + 1), np.nan))
    if sim.record_noise:
        data["noise_series"] = _variable("noise_series", np.full(sim.record_noise, np.nan))
        data["noise_dt"] = _variable("noise_dt", np.nan)
    return data


def _max_sources(cfg: SweepConfig) -> int:
    """The largest M of the sweep: the length of the ``source`` dimension."""
    src = cfg.sources
    return max(src.n_sources) if src.nodes is None else max(len(s) for s in src.nodes)


def store_depends_on(cfg: SweepConfig, template: xr.Dataset) -> dict[str, tuple]:
    """``{variable: sweep axes}`` for the variables that depend on fewer than all axes."""
    out = {v: (N_SOURCES, PLACEMENT) for v in PLACEMENT_VARIABLES if v in template}
    out.update({v: ("inertia", N_SOURCES, PLACEMENT) for v in PROFILE_VARIABLES if v in template})
    out.update({v: () for v in MAP_VARIABLES if v in template})  # the map: on no axis
    out.update({v: () for v in LINE_COORDS if v in template})  # the lines: likewise
    return out


def store_attrs(cfg: SweepConfig, ctx: JobContext) -> dict:
    """Dataset attributes that describe the job type (the noise model)."""
    attrs = {
        "job": "noise",
        "noise_model": cfg.noise.model,
        "noise_sigma": cfg.noise.sigma,
        "coordinates": " ".join(PLACEMENT_COORDS),  # read by xarray: these are coordinates
        "title": f"gridnoise sweep {cfg.name!r} on {ctx.grid.name}",
        "comment": "angles relative to the plain network mean; kurtosis is the excess one",
    }
    if (
        cfg.noise.model == "levy"
        and not isinstance(cfg.noise.skewness, list)
        and not isinstance(cfg.noise.kurtosis, list)
    ):
        attrs.update(
            noise_skewness_target=cfg.noise.skewness, noise_kurtosis_target=cfg.noise.kurtosis
        )
    attrs.update(observables.store_attrs(cfg, attrs))  # line coordinates, thresholds
    if cfg.sources.nodes is None:  # the buses random placements draw from ("all": every node)
        attrs.update(source_candidates=cfg.sources.candidates.value)
        attrs.update(source_candidate_count=len(ctx.candidates))
        attrs.update(source_placement_rule=ctx.placement_rule)
        if cfg.sources.placement is Placement.clustered:
            attrs.update(source_placement="clustered", source_radius=cfg.sources.radius)
        if cfg.sources.candidates.value != "all":
            buses = ctx.grid.bus_numbers[ctx.candidates].tolist()
            attrs.update(source_candidate_buses=json.dumps(buses))
    return attrs


# --- the job ---------------------------------------------------------------------------------


def noise_for(cfg: SweepConfig, tau0: NoisePoint | float, correlation: float = 0.0):
    """The config's noise process at one point of the axis ``tau0`` (or a ``tau0`` in s).

    A :class:`NoisePoint` picks the per-τ0 parameters by its position; a plain number
    takes the config's nearest ``tau0`` entry's parameters. ``correlation`` > 0 gives the
    :class:`~gridnoise.noise.CommonFactorNoise` whose every source has those parameters.
    """
    from gridnoise.noise import CommonFactorNoise, make_noise

    if isinstance(tau0, NoisePoint):
        parameters = dict(tau0=tau0.tau0, **cfg.noise.at_index(tau0.index))
    else:
        parameters = dict(tau0=float(tau0), **cfg.noise.at(float(tau0)))
    if correlation > 0.0:
        return CommonFactorNoise.of(cfg.noise.model, float(correlation), **parameters)
    return make_noise(cfg.noise.model, **parameters)


def correlation_of(noise) -> dict:
    """``{"correlation": rho}`` for the theory functions of correlated noise, else ``{}``."""
    rho = getattr(noise, "correlation", 0.0)
    return {"correlation": rho} if rho > 0.0 else {}


def run_job(params: dict, seed: np.random.SeedSequence, *, config_text: str) -> xr.Dataset:
    """Simulate (unless ``simulation: false``) and predict one parameter point.

    Parameters
    ----------
    params : dict
        ``inertia`` (label), ``tau0`` (a :class:`NoisePoint`, or s), ``n_sources``,
        ``placement`` (source bus indices), and ``correlation`` where the sweep has it.
    seed : numpy.random.SeedSequence
        The job's seed (from the root seed and the job's position in the space).
    config_text : str
        The YAML text of the sweep (parsed once per process: :func:`context`).

    Raises
    ------
    sweep.JobFailed
        If the simulation lost synchrony: the theory and placement variables are kept.
    """
    ctx = context(config_text)
    cfg = ctx.cfg
    out = job_template(cfg, ctx)
    label = params["inertia"]
    sources = np.asarray(params[PLACEMENT], dtype=np.int64)
    noise = noise_for(cfg, params[TAU0], params.get(CORRELATION, 0.0))
    _store_placement(out, ctx, label, sources)
    dt, res, failure = None, None, None
    if cfg.simulate:
        from gridnoise.dynamics import SimulationError

        try:
            res = _simulate(ctx, cfg, label, noise, sources, seed)
        except SimulationError as exc:  # the theory and the placement do not need it
            failure, dt = exc.with_sources(ctx.grid.bus_numbers[sources]), exc.dt
        else:
            dt = res.dt
            _store_simulation(out, res)
            _store_corrected(out, ctx, label, sources, noise, res)
    _store_theory(out, ctx, label, sources, noise, dt if dt is not None else 1e-3)
    observables.fill(
        out,
        cfg,
        ctx,
        label=label,
        sources=sources,
        noise=noise,
        dt=dt if dt is not None else 1e-3,
        res=res,
    )
    if "noise_series" in out and res is not None:
        out["noise_series"][:] = _noise_sample(noise, cfg.simulation.record_noise, dt, seed)
        out["noise_dt"][()] = dt
    if cfg.theory.green_functions:
        _store_green(out, ctx, sources)
    if failure is not None:
        from sweep import JobFailed

        raise JobFailed(out, failure) from failure
    return out


#: The :class:`~gridnoise.jobs.JobKind` entry point.
run = run_job


def _store_placement(out: xr.Dataset, ctx: JobContext, label: str, sources: np.ndarray) -> None:
    """Which buses are sources, distances to them, and their participation number."""
    from gridnoise.network import nearest_source_distance

    n = ctx.grid.n_buses
    is_src = np.zeros(n, bool)
    is_src[sources] = True
    out["is_source"][:] = is_src
    out["distance"][:] = nearest_source_distance(n, ctx.grid.edges, sources)
    out["resistance_distance"][:] = ctx.solver().resistance_rows(sources).min(axis=0)
    out["participation_number"][:] = _participation_number(ctx, label, sources)


def _store_simulation(out: xr.Dataset, res) -> None:
    """The simulated statistics of a finished run into the job's result."""
    for k in SIMULATED:
        out[k][:] = getattr(res, k)
    a3, a4 = res.noise_standardized
    out["noise_skewness"][()] = float(np.mean(a3))
    out["noise_kurtosis"][()] = float(np.mean(a4))
    out["source_noise_skewness"][: len(a3)] = a3
    out["source_noise_kurtosis"][: len(a4)] = a4
    if "histogram" in out:
        out["histogram"][:] = res.histogram_counts
        out["histogram_edges"][:] = res.histogram_edges


def _store_corrected(out: xr.Dataset, ctx: JobContext, label: str, sources, noise, res) -> None:
    """The common-mode-corrected skewness and kurtosis (jackknife errors over realisations).

    The realised noise's cumulants are those of the held step values the simulation
    integrated; the injected ones are the process's exact step-average cumulants.
    """
    from gridnoise.statistics import common_mode_corrected
    from gridnoise.theory import damped_green_function

    _m, d = ctx.profile(label)
    green = damped_green_function(ctx.op.laplacian, d, sources, solve=ctx.solver().apply)
    est = common_mode_corrected(
        res.realisation_moments,
        res.noise_realisation_moments,
        green,
        noise.step_average_cumulants(res.dt),
    )
    for name in CORRECTED:
        out[name][:] = est[name]


def _store_theory(out: xr.Dataset, ctx: JobContext, label: str, sources, noise, dt) -> None:
    """The exact stationary cumulants, standardized, into the job's result."""
    from gridnoise.theory import standardize

    var, skew, kurt = standardize(_theory(ctx, label, sources, noise, dt))
    out["theory_variance"][:], out["theory_skewness"][:], out["theory_kurtosis"][:] = (
        var,
        skew,
        kurt,
    )


def _store_green(out: xr.Dataset, ctx: JobContext, sources: np.ndarray) -> None:
    """Green's functions of orders 1-4 summed over the sources."""
    from gridnoise.theory import green_functions

    g = green_functions(ctx.modes(), sources, (1, 2, 3, 4))
    for p, name in enumerate(GREEN, start=1):
        out[name][:] = g[p].sum(axis=0)


def _participation_number(ctx: JobContext, label: str, sources: np.ndarray) -> np.ndarray:
    """P_i = (Σ_s G̃1(s, i)²)² / Σ_s G̃1(s, i)⁴: the sources that count at node i.

    With identical sources the long-τ0 limit of the excess kurtosis is exactly a4 / P_i
    (``eq_moments`` summed over independent sources), so Berry–Esseen's M^-1 holds in P
    at any M. G̃1 is the damping-weighted quasi-static response
    (:func:`gridnoise.theory.damped_green_function`; G1 for uniform damping). NaN where
    every G̃1(s, i) vanishes.
    """
    from gridnoise.theory import damped_green_function

    _m, d = ctx.profile(label)
    g1 = damped_green_function(ctx.op.laplacian, d, sources, solve=ctx.solver().apply)
    s2, s4 = (g1**2).sum(axis=0), (g1**4).sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s4 > 0, s2**2 / s4, np.nan)


def _theory(ctx: JobContext, label: str, sources: np.ndarray, noise, dt) -> dict[int, np.ndarray]:
    from gridnoise.theory import stationary_cumulants

    m, d = ctx.profile(label)
    mm, dd = (m[0], d[0]) if _uniform(m, d) else (m, d)
    kw = dict(ctx.theory_cache(label), tol=THEORY_TOL, **observables.angle_theory(ctx.cfg))
    kw.update(correlation_of(noise))
    if hasattr(noise, "rates"):
        return stationary_cumulants(
            ctx.op.laplacian, mm, dd, sources, noise.tau0, noise.rates, **kw
        )
    return stationary_cumulants(
        ctx.op.laplacian,
        mm,
        dd,
        sources,
        noise.tau0,
        source_cumulants=noise.stationary_cumulants(dt),
        **kw,
    )


def _noise_sample(noise, k: int, dt: float, seed: np.random.SeedSequence) -> np.ndarray:
    """``k`` held step values (pu) of the job's noise process, from its own stream.

    A sample of the same process the job integrates (stationary start), drawn from a seed
    derived from the job's seed and a fixed word, so the simulation's stream is untouched.
    """
    from gridnoise.noise import noise_seed

    rng = np.random.default_rng(noise_seed(seed, key=_NOISE_RECORD_KEY))
    if hasattr(noise, "sample_source"):  # correlated: one source's mixture
        return noise.sample_source(k, dt, rng)
    state = noise.initial_state(1, rng)
    avg, _end, _state = noise.sample_block(state, k, dt, rng)
    return avg[:, 0]


def _simulate(ctx, cfg, label, noise, sources, seed):
    from gridnoise.dynamics import simulate
    from gridnoise.noise import noise_seed
    from sweep import job_threads

    sim = cfg.simulation
    observe = ctx.grid.index_of(sim.observe) if sim.observe else None
    return simulate(
        ctx.system(label),
        noise,
        sources,
        dt=sim.dt,
        duration=sim.duration,
        burn_in=sim.burn_in,
        realisations=sim.realisations,
        seed=noise_seed(seed),
        dynamics=sim.dynamics,
        scheme=sim.scheme,
        observe=observe,
        histogram_bins=sim.histogram_bins if observe is not None else None,
        chunk=sim.block,
        # the cores a sweep with fewer jobs than workers would leave idle (the same bits)
        threads=job_threads(),
        **observables.simulate_arguments(cfg, ctx, label),
    )
