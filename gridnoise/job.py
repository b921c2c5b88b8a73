"""The gridnoise sweep job: one parameter point × R realisations → one ``xarray.Dataset``.

Data flow: config → :func:`build_space` → jobs ``run_job(params, seed)`` (pure functions of
their parameters and seed) → per-job datasets matching :func:`job_template` → one Zarr store.
Every worker process builds the grid, operating point and theory caches once per config
(:func:`context`), so jobs pay only for their own simulation.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
import yaml

from gridnoise import observables
from gridnoise.config import ConfigError, SweepConfig, parse_config
from gridnoise.grids import Grid, load_grid
from gridnoise.operating_point import OperatingPoint, solve_operating_point

__all__ = ["JobContext", "context", "build_space", "job_template", "run_job", "validate_for_grid",
           "draw_sources", "inertia_axis", "noise_for", "store_attrs", "store_depends_on", "SIMULATED", "THEORY",
           "GREEN", "EXECUTION_KEYS", "job_config_text"]

log = logging.getLogger(__name__)

SIMULATED = ("mean", "variance", "skewness", "kurtosis",
             "variance_stderr", "skewness_stderr", "kurtosis_stderr")
THEORY = ("theory_variance", "theory_skewness", "theory_kurtosis")
GREEN = ("green_g1", "green_g2", "green_g3", "green_g4")
_PLACEMENT_VARS = ("is_source", "distance", "resistance_distance") + GREEN
#: Variables that depend on the sources and the damping profile, not on tau0.
_PROFILE_VARS = ("participation_number",)
#: Placement-only variables stored as coordinates (``ds.where(ds.done)`` leaves them be).
PLACEMENT_COORDS = ("is_source", "distance", "resistance_distance")
#: Fill value of integer variables (``distance``, ``histogram``) where no job wrote them.
INT_FILL = -1
#: Top-level config keys that only say where and how jobs run (``cluster``, ``limits``) or how
#: reports look (``report``): jobs never see them, and a store's fingerprint ignores them, so a
#: sweep moves between a laptop, a scheduler and a batch system. ``report.map`` is the one
#: exception: it adds the map variables to every job's result, so jobs get it.
EXECUTION_KEYS = ("cluster", "report", "limits")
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


@dataclass(eq=False)
class JobContext:
    """What every job of one config shares: grid, operating point, candidates, caches."""

    cfg: SweepConfig
    grid: Grid
    op: OperatingPoint
    candidates: np.ndarray
    _profiles: dict = field(default_factory=dict)
    _theory: dict = field(default_factory=dict)
    _modes: object = None
    _solver: object = None

    def profile(self, label: str) -> tuple[np.ndarray, np.ndarray]:
        """``(m, d)`` arrays of the inertia entry labelled ``label``."""
        if label not in self._profiles:
            from gridnoise.inertia import inertia_profile

            entry = next(i for i in self.cfg.inertia if i.name == label)
            self._profiles[label] = inertia_profile(self.grid, entry.profile, **entry.params())
        return self._profiles[label]

    def system(self, label: str):
        """The :class:`~gridnoise.dynamics.SwingSystem` of one inertia entry."""
        from gridnoise.dynamics import SwingSystem

        m, d = self.profile(label)
        return SwingSystem.from_grid(self.grid, self.op.theta, m, d)

    def modes(self):
        """Modes of the (unweighted) Laplacian at the operating point, computed once."""
        if self._modes is None:
            from gridnoise.theory import laplacian_modes

            self._modes = laplacian_modes(self.op.laplacian)
        return self._modes

    def solver(self):
        """The factorised Laplacian at the operating point (:class:`LaplacianSolver`), once."""
        if self._solver is None:
            from gridnoise.network import LaplacianSolver

            self._solver = LaplacianSolver(self.op.laplacian)
        return self._solver

    def theory_cache(self, label: str) -> dict:
        """Reusable modal / state-space decomposition for :func:`stationary_cumulants`."""
        if label not in self._theory:
            m, d = self.profile(label)
            homogeneous = np.ptp(m) == 0 and np.ptp(d) == 0
            self._theory[label] = {"modes": self.modes()} if homogeneous else {}
        return self._theory[label]


def _uniform(m: np.ndarray, d: np.ndarray) -> bool:
    return bool(np.ptp(m) == 0 and np.ptp(d) == 0)


def _candidates(cfg: SweepConfig, grid: Grid) -> np.ndarray:
    kind = cfg.sources.candidates.value if cfg.sources is not None else "all"
    if kind == "generators":
        return np.flatnonzero(grid.is_generator | grid.is_inverter)
    if kind == "loads":
        return np.flatnonzero(~grid.is_generator & ~grid.is_inverter)
    return np.arange(grid.n_buses)


def job_config_text(config_text: str) -> str:
    """The part of a config that shapes results: what the jobs get (YAML text).

    The config without its :data:`EXECUTION_KEYS` (``report`` keeps ``map: true`` when set).
    Parsing it never imports dask-jobqueue, which cannot be imported off the main thread.

    Parameters
    ----------
    config_text : str
        A valid sweep config (YAML text).
    """
    data = yaml.safe_load(config_text)
    report = data.get("report") or {}
    data = {k: v for k, v in data.items() if k not in EXECUTION_KEYS}
    if isinstance(report, dict) and report.get("map"):
        data["report"] = {"map": True}
    return yaml.safe_dump(data, sort_keys=False)


@functools.lru_cache(maxsize=4)
def context(config_text: str) -> JobContext:
    """The job context of a config (cached per process: workers build it once).

    Built from :func:`job_config_text`: ``ctx.cfg`` has no execution keys.
    """
    cfg = parse_config(job_config_text(config_text))
    g = cfg.grid
    grid = load_grid(g.spec, kron=g.kron, merge_below=g.merge_below)
    return JobContext(cfg=cfg, grid=grid, op=solve_operating_point(grid),
                      candidates=_candidates(cfg, grid))


def draw_sources(rng: np.random.Generator, k: int, params: dict, *, candidates: tuple) -> tuple:
    """The k-th random placement: ``n_sources`` distinct candidate buses (indices).

    A permutation prefix: with common random numbers across ``n_sources`` (nested
    placements), the sources of a smaller M are among those of a larger M.
    """
    m = int(params["n_sources"])
    return tuple(sorted(int(c) for c in rng.permutation(np.asarray(candidates))[:m]))


def _explicit_sources(rng, k: int, params: dict, *, sets: dict) -> tuple:
    return sets[int(params["n_sources"])][k]


def inertia_axis(cfg: SweepConfig):
    """The axis ``inertia``: one label per config entry, the profile's name beside it
    (coordinate ``inertia_profile``, e.g. ``ds.where(ds.inertia_profile == "realistic")``)."""
    from sweep import Axis

    return Axis("inertia", [i.name for i in cfg.inertia], units="1",
                long_name="inertia profile (config entry or its label)",
                coords={"inertia_profile": [i.profile for i in cfg.inertia]})


def build_space(cfg: SweepConfig, ctx: JobContext):
    """The parameter space: axes ``inertia``, ``tau0``, ``n_sources``, ``placement``.

    A disturbance config (``disturbance:``) has the axis ``inertia`` only
    (:mod:`gridnoise.disturbance`).
    """
    from sweep import Axis, ParameterSpace, RandomAxis

    if cfg.disturbance is not None:
        from gridnoise import disturbance

        return disturbance.build_space(cfg)
    src = cfg.sources
    axes = [
        inertia_axis(cfg),
        Axis("tau0", list(cfg.noise.tau0), units="s", long_name="noise correlation time tau0"),
    ]
    if src.nodes is not None:
        sets: dict[int, list[tuple]] = {}
        for s in src.nodes:
            sets.setdefault(len(s), []).append(tuple(sorted(int(i) for i in ctx.grid.index_of(s))))
        sizes = sorted(sets)
        draw = functools.partial(_explicit_sources, sets=sets)
        n_draws = len(sets[sizes[0]])
        axes += [Axis("n_sources", sizes, units="1", long_name="number of noise sources M"),
                 RandomAxis("placement", n_draws, draw, depends_on=("n_sources",), units="1",
                            long_name="source placement (explicit set index)")]
    else:
        draw = functools.partial(draw_sources, candidates=tuple(int(c) for c in ctx.candidates))
        axes += [Axis("n_sources", list(src.n_sources), units="1",
                      long_name="number of noise sources M"),
                 RandomAxis("placement", src.placements, draw, depends_on=("n_sources",),
                            nested=src.nested, units="1", long_name="random source placement index")]
    return ParameterSpace(axes, seed=cfg.seed)


def validate_for_grid(cfg: SweepConfig, ctx: JobContext) -> None:
    """Checks that need the grid: source counts and buses, observation buses, dt bounds.

    Raises
    ------
    ConfigError
        Naming the key, e.g. ``sources.n_sources``, ``inertia.0`` or ``simulation.dt``.
    """
    systems = {entry.name: _system_for(ctx, k, entry) for k, entry in enumerate(cfg.inertia)}
    if cfg.disturbance is not None:
        from gridnoise import disturbance

        return disturbance.validate_for_grid(cfg, ctx)
    grid, src = ctx.grid, cfg.sources
    if src.nodes is not None:
        for s in src.nodes:
            missing = [b for b in s if b not in set(grid.bus_numbers.tolist())]
            if missing:
                raise ConfigError(f"sources.nodes: bus {missing[0]} is not in grid {grid.name!r} "
                                  "(after preparation)")
        counts = {}
        for s in src.nodes:
            counts[len(s)] = counts.get(len(s), 0) + 1
        if len(set(counts.values())) > 1:
            raise ConfigError("sources.nodes: give the same number of sets for every set size "
                              f"(they form the placement axis); got {counts}")
    else:
        too_many = [m for m in src.n_sources if m > len(ctx.candidates)]
        if too_many:
            raise ConfigError(f"sources.n_sources: {too_many[0]} exceeds the {len(ctx.candidates)} "
                              f"candidate buses (candidates: {src.candidates.value})")
    _check_theory_cost(cfg, ctx)
    if not cfg.simulate:
        return
    sim = cfg.simulation
    bad = [b for b in sim.observe if b not in set(grid.bus_numbers.tolist())]
    if bad:
        raise ConfigError(f"simulation.observe: bus {bad[0]} is not in grid {grid.name!r}")
    if sim.dt is None:
        return
    from gridnoise.dynamics import accuracy_timestep, choose_scheme, max_stable_dt

    coarse_for = []
    for entry in cfg.inertia:
        system = systems[entry.name]
        scheme, dt = choose_scheme(system, sim.dt, sim.scheme.kernel)
        bound = max_stable_dt(system, scheme)
        if dt > bound:
            raise ConfigError(
                f"simulation.dt: {dt:g} s exceeds the largest stable {scheme.value} step "
                f"{bound:.3g} s for inertia {entry.name!r} on {grid.name} "
                "(lower dt, or use scheme: auto / stiff)")
        coarse = MAX_COARSENING * accuracy_timestep(system)  # the grid's, not tau0's
        if dt > coarse:  # stable (stiff) but resolving nothing
            raise ConfigError(
                f"simulation.dt: {dt:g} s is more than {MAX_COARSENING:g}× the accuracy step "
                f"{coarse / MAX_COARSENING:.3g} s of the dynamics for inertia {entry.name!r}: "
                f"fewer than five steps per slowest relaxation time, or above 0.2 s "
                f"({scheme.value} stays stable, the statistics do not; omit dt for the "
                "accuracy rule per job)")
        fine = accuracy_timestep(system, min(cfg.noise.tau0))
        if dt > 1.5 * fine:
            coarse_for.append((dt, fine, entry.name))
    for dt, fine, name in coarse_for:  # once every check passed: a refusal stays one line
        log.warning("simulation.dt = %g s is coarser than the accuracy step %.3g s for "
                    "inertia %r at tau0 = %g s: expect percent-level errors in the "
                    "variance (omit dt to use the accuracy rule per job)",
                    dt, fine, name, min(cfg.noise.tau0))


def _system_for(ctx: JobContext, k: int, entry):
    """The swing system of inertia entry ``k``; its profile's problems as ``inertia.k: ...``."""
    try:
        return ctx.system(entry.name)
    except ValueError as exc:  # InertiaFileError included: a file the user named
        raise ConfigError(f"inertia.{k}: {exc}") from None


def _check_theory_cost(cfg: SweepConfig, ctx: JobContext) -> None:
    """Refuse uniform profiles so weakly damped that the exact theory's cost is unbounded.

    The theory's quadrature needs panels in proportion to the quality factor of the
    slowest-decaying oscillation (:func:`gridnoise.theory.quadrature_panels_bound`) and
    stops past :data:`~gridnoise.theory._quadrature.MAX_PANELS`; other profiles meet that
    limit in the job (recorded failed with the reason).
    """
    from gridnoise.theory import quadrature_panels_bound
    from gridnoise.theory._quadrature import MAX_PANELS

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
                "pu s at this m")


def job_template(cfg: SweepConfig, ctx: JobContext) -> xr.Dataset:
    """One job's result: variables, dims, dtypes and attributes (the dataset contract).

    Optional parts: ``histogram``/``histogram_edges`` (``simulation.observe``),
    ``noise_series``/``noise_dt`` (``simulation.record_noise``), ``green_g1``..``green_g4``
    (``theory.green_functions``), the map ``bus_x``, ``bus_y``, ``branch_from``,
    ``branch_to`` (``report.map``). A disturbance config has its own template
    (:func:`gridnoise.disturbance.job_template`).
    """
    if cfg.disturbance is not None:
        from gridnoise import disturbance

        return disturbance.job_template(cfg, ctx)
    n = ctx.grid.n_buses
    node = xr.DataArray(ctx.grid.bus_numbers, dims="node",
                        attrs={"long_name": "bus number of the case", "units": "1"})
    nan = np.full(n, np.nan)
    spec = {
        "mean": ("rad", "mean angle deviation from the operating point, relative to the network mean"),
        "variance": ("rad2", "variance kappa2 of the angle deviation"),
        "skewness": ("1", "standardized skewness kappa3/kappa2^1.5 of the angle deviation"),
        "kurtosis": ("1", "standardized excess kurtosis kappa4/kappa2^2 of the angle deviation"),
        "variance_stderr": ("rad2", "standard error of variance (batch means)"),
        "skewness_stderr": ("1", "standard error of skewness (batch means)"),
        "kurtosis_stderr": ("1", "standard error of kurtosis (batch means)"),
        "theory_variance": ("rad2", "exact stationary variance of the linearised dynamics"),
        "theory_skewness": ("1", "exact stationary standardized skewness (linearised dynamics)"),
        "theory_kurtosis": ("1", "exact stationary standardized excess kurtosis (linearised)"),
        "resistance_distance": ("1/pu", "resistance distance to the nearest source (rad per pu power)"),
        "participation_number": ("1", "participation number (sum_s G1~^2)^2 / sum_s G1~^4 of "
                                 "the sources (long-tau0 Green's functions, eq_moments)"),
    }
    if not cfg.simulate:  # a theory-only store has no simulation variables
        spec = {k: v for k, v in spec.items() if k not in SIMULATED}
    data = {k: ("node", nan.copy(), {"units": u, "long_name": ln}) for k, (u, ln) in spec.items()}
    data["is_source"] = ("node", np.zeros(n, bool), {"long_name": "bus is a noise source"})
    data["distance"] = ("node", np.full(n, INT_FILL, np.int64),
                        {"units": "1", "long_name": "hops to the nearest source"})
    if cfg.simulate:
        data["noise_skewness"] = ((), np.nan, {"units": "1", "long_name": "measured a3 of dP (mean over sources)"})
        data["noise_kurtosis"] = ((), np.nan, {"units": "1", "long_name": "measured a4 of dP (mean over sources)"})
    if cfg.simulate and cfg.simulation.observe:
        k, b = len(cfg.simulation.observe), cfg.simulation.histogram_bins
        data["histogram"] = (("observer", "bin"), np.full((k, b + 2), INT_FILL, np.int64),
                             {"long_name": "counts of the angle deviation at observation buses "
                              "(first and last bins: below and above the range)"})
        data["histogram_edges"] = (("observer", "bin_edge"), np.full((k, b + 1), np.nan),
                                   {"units": "rad", "long_name": "histogram bin edges "
                                    "(±6 standard deviations of the node)"})
    if cfg.simulate and cfg.simulation.record_noise:
        k = cfg.simulation.record_noise
        data["noise_series"] = ("step", np.full(k, np.nan),
                                {"units": "pu", "long_name": "sample of the job's noise process dP, "
                                 "held step values (first source's process, own random stream)"})
        data["noise_dt"] = ((), np.nan, {"units": "s", "long_name": "time step of noise_series"})
    if cfg.theory.green_functions:
        for p in range(1, 5):
            data[f"green_g{p}"] = ("node", nan.copy(), {
                "units": "pu-1", "long_name": f"{p}-particle Green's function summed over the "
                f"sources, sum_s G_{p}(s, i) (unweighted Laplacian modes)"})
    if cfg.report.map:
        from gridnoise.layout import map_variables

        data.update(map_variables(ctx.grid))
    data.update(observables.template_variables(cfg, ctx))  # issue 12: frequency, flow
    coords = {"node": node}
    if "histogram" in data:
        coords["observer"] = ("observer", np.asarray(cfg.simulation.observe, np.int64),
                              {"long_name": "observation bus number"})
    out = xr.Dataset(data, coords=coords)
    for name in ("distance", "histogram"):  # integers: a real fill value for jobs not done
        if name in out:
            out[name].encoding["_FillValue"] = INT_FILL
    return out


def store_depends_on(cfg: SweepConfig, template: xr.Dataset) -> dict[str, tuple]:
    """``{variable: sweep axes}`` for the variables that depend on fewer than all axes."""
    if cfg.disturbance is not None:
        from gridnoise import disturbance

        return disturbance.depends_on(template)
    out = {v: ("n_sources", "placement") for v in _PLACEMENT_VARS if v in template}
    out.update({v: ("inertia", "n_sources", "placement") for v in _PROFILE_VARS if v in template})
    from gridnoise.layout import MAP_VARIABLES

    out.update({v: () for v in MAP_VARIABLES if v in template})  # the map: on no axis
    out.update({v: () for v in observables.LINE_COORDS if v in template})  # issue 12
    return out


def store_attrs(cfg: SweepConfig, ctx: JobContext) -> dict:
    """Dataset attributes that describe the job type (noise model or disturbance)."""
    if cfg.disturbance is not None:
        from gridnoise import disturbance

        return disturbance.store_attrs(cfg, ctx)
    attrs = {"job": "noise", "noise_model": cfg.noise.model, "noise_sigma": cfg.noise.sigma,
             "coordinates": " ".join(PLACEMENT_COORDS),  # read by xarray: these are coordinates
             "title": f"gridnoise sweep {cfg.name!r} on {ctx.grid.name}",
             "conventions": "angles relative to the plain network mean; kurtosis is the excess one"}
    if cfg.noise.model == "levy" and not isinstance(cfg.noise.skewness, list) \
            and not isinstance(cfg.noise.kurtosis, list):
        attrs.update(noise_skewness_target=cfg.noise.skewness,
                     noise_kurtosis_target=cfg.noise.kurtosis)
    attrs.update(observables.store_attrs(cfg, attrs))  # issue 12: line coordinates, thresholds
    return attrs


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
    kw = dict(ctx.theory_cache(label), tol=THEORY_TOL, **observables.angle_theory(ctx.cfg))  # #12
    if hasattr(noise, "rates"):
        return stationary_cumulants(ctx.op.laplacian, mm, dd, sources, noise.tau0, noise.rates, **kw)
    return stationary_cumulants(ctx.op.laplacian, mm, dd, sources, noise.tau0,
                                source_cumulants=noise.stationary_cumulants(dt), **kw)


def noise_for(cfg: SweepConfig, tau0: float):
    """The config's noise process at one correlation time ``tau0`` (s)."""
    from gridnoise.noise import make_noise

    return make_noise(cfg.noise.model, tau0=tau0, **cfg.noise.at(tau0))


def run_job(params: dict, seed: np.random.SeedSequence, *, config_text: str) -> xr.Dataset:
    """Simulate (unless ``simulation: false``) and predict one parameter point.

    Parameters
    ----------
    params : dict
        ``inertia`` (label), ``tau0`` (s), ``n_sources``, ``placement`` (source bus indices).
    seed : numpy.random.SeedSequence
        The job's seed (from the root seed and the job's position in the space).
    config_text : str
        The YAML text of the sweep.
    """
    from gridnoise.network import nearest_source_distance
    from gridnoise.theory import standardize

    ctx = context(config_text)
    cfg = ctx.cfg
    if cfg.disturbance is not None:
        from gridnoise import disturbance

        return disturbance.run_job(params, seed, config_text=config_text)
    out = job_template(cfg, ctx)
    label, tau0 = params["inertia"], float(params["tau0"])
    sources = np.asarray(params["placement"], dtype=np.int64)
    noise = noise_for(cfg, tau0)
    n = ctx.grid.n_buses
    is_src = np.zeros(n, bool)
    is_src[sources] = True
    out["is_source"][:] = is_src
    out["distance"][:] = nearest_source_distance(n, ctx.grid.edges, sources)
    out["resistance_distance"][:] = ctx.solver().resistance_rows(sources).min(axis=0)
    out["participation_number"][:] = _participation_number(ctx, label, sources)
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
    kappa = _theory(ctx, label, sources, noise, dt if dt is not None else 1e-3)
    var, skew, kurt = standardize(kappa)
    out["theory_variance"][:], out["theory_skewness"][:], out["theory_kurtosis"][:] = var, skew, kurt
    observables.fill(out, cfg, ctx, label=label, sources=sources, noise=noise,  # issue 12
                     dt=dt if dt is not None else 1e-3, res=res)
    if "noise_series" in out and res is not None:
        out["noise_series"][:] = _noise_sample(noise, cfg.simulation.record_noise, dt, seed)
        out["noise_dt"][()] = dt
    if cfg.theory.green_functions:
        from gridnoise.theory import green_functions

        g = green_functions(ctx.modes(), sources, (1, 2, 3, 4))
        for p in range(1, 5):
            out[f"green_g{p}"][:] = g[p].sum(axis=0)
    if failure is not None:
        from sweep import JobFailed

        raise JobFailed(out, failure) from failure
    return out


def _store_simulation(out: xr.Dataset, res) -> None:
    """The simulated statistics of a finished run into the job's result."""
    for k in SIMULATED:
        out[k][:] = getattr(res, k)
    a3, a4 = res.noise_standardized
    out["noise_skewness"][()] = float(np.mean(a3))
    out["noise_kurtosis"][()] = float(np.mean(a4))
    if "histogram" in out:
        out["histogram"][:] = res.histogram_counts
        out["histogram_edges"][:] = res.histogram_edges


def _noise_sample(noise, k: int, dt: float, seed: np.random.SeedSequence) -> np.ndarray:
    """``k`` held step values (pu) of the job's noise process, from its own stream.

    A sample of the same process the job integrates (stationary start), drawn from a seed
    derived from the job's seed and a fixed word, so the simulation's stream is untouched.
    """
    entropy = [int(x) for x in seed.generate_state(4)] + [_NOISE_RECORD_KEY]
    rng = np.random.default_rng(np.random.SeedSequence(entropy))
    state = noise.initial_state(1, rng)
    avg, _end, _state = noise.sample_block(state, k, dt, rng)
    return avg[:, 0]


def _simulate(ctx, cfg, label, noise, sources, seed):
    from gridnoise.dynamics import simulate

    sim = cfg.simulation
    observe = ctx.grid.index_of(sim.observe) if sim.observe else None
    return simulate(
        ctx.system(label), noise, sources, dt=sim.dt, duration=sim.duration,
        burn_in=sim.burn_in, realisations=sim.realisations,
        seed=[int(x) for x in seed.generate_state(4)], dynamics=sim.dynamics.value,
        scheme=sim.scheme.kernel, observe=observe,
        histogram_bins=sim.histogram_bins if observe is not None else None,
        **observables.simulate_arguments(cfg, ctx, label),  # issue 12
    )
