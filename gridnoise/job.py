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

from gridnoise.config import ConfigError, SweepConfig, parse_config
from gridnoise.grids import Grid, load_grid
from gridnoise.operating_point import OperatingPoint, solve_operating_point

__all__ = ["JobContext", "context", "build_space", "job_template", "run_job", "validate_for_grid",
           "draw_sources", "SIMULATED", "THEORY"]

log = logging.getLogger(__name__)

SIMULATED = ("mean", "variance", "skewness", "kurtosis",
             "variance_stderr", "skewness_stderr", "kurtosis_stderr")
THEORY = ("theory_variance", "theory_skewness", "theory_kurtosis")
_PLACEMENT_VARS = ("is_source", "distance", "resistance_distance")
_SCHEME = {"auto": "auto", "rk4": "rk4", "stiff": "ros34pw2"}


@dataclass(eq=False)
class JobContext:
    """What every job of one config shares: grid, operating point, candidates, caches."""

    cfg: SweepConfig
    grid: Grid
    op: OperatingPoint
    candidates: np.ndarray
    _profiles: dict = field(default_factory=dict)
    _theory: dict = field(default_factory=dict)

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

    def theory_cache(self, label: str) -> dict:
        """Reusable modal / state-space decomposition for :func:`stationary_cumulants`."""
        if label not in self._theory:
            from gridnoise.theory import laplacian_modes

            m, d = self.profile(label)
            homogeneous = np.ptp(m) == 0 and np.ptp(d) == 0
            self._theory[label] = (
                {"modes": laplacian_modes(self.op.laplacian)} if homogeneous else {})
        return self._theory[label]


def _candidates(cfg: SweepConfig, grid: Grid) -> np.ndarray:
    kind = cfg.sources.candidates.value
    if kind == "generators":
        return np.flatnonzero(grid.is_generator | grid.is_inverter)
    if kind == "loads":
        return np.flatnonzero(~grid.is_generator & ~grid.is_inverter)
    return np.arange(grid.n_buses)


@functools.lru_cache(maxsize=4)
def context(config_text: str) -> JobContext:
    """The job context of a config (cached per process: workers build it once)."""
    cfg = parse_config(config_text)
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


def build_space(cfg: SweepConfig, ctx: JobContext):
    """The parameter space: axes ``inertia``, ``tau0``, ``n_sources``, ``placement``."""
    from sweep import Axis, ParameterSpace, RandomAxis

    src = cfg.sources
    axes = [
        Axis("inertia", [i.name for i in cfg.inertia], long_name="inertia profile"),
        Axis("tau0", list(cfg.noise.tau0), units="s", long_name="noise correlation time tau0"),
    ]
    if src.nodes is not None:
        sets: dict[int, list[tuple]] = {}
        for s in src.nodes:
            sets.setdefault(len(s), []).append(tuple(sorted(int(i) for i in ctx.grid.index_of(s))))
        sizes = sorted(sets)
        draw = functools.partial(_explicit_sources, sets=sets)
        n_draws = len(sets[sizes[0]])
        axes += [Axis("n_sources", sizes, long_name="number of noise sources M"),
                 RandomAxis("placement", n_draws, draw, depends_on=("n_sources",),
                            long_name="source placement (explicit set index)")]
    else:
        draw = functools.partial(draw_sources, candidates=tuple(int(c) for c in ctx.candidates))
        axes += [Axis("n_sources", list(src.n_sources), long_name="number of noise sources M"),
                 RandomAxis("placement", src.placements, draw, depends_on=("n_sources",),
                            nested=src.nested, long_name="random source placement index")]
    return ParameterSpace(axes, seed=cfg.seed)


def validate_for_grid(cfg: SweepConfig, ctx: JobContext) -> None:
    """Checks that need the grid: source counts and buses, observation buses, dt bounds.

    Raises
    ------
    ConfigError
        Naming the key, e.g. ``sources.n_sources`` or ``simulation.dt``.
    """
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
    if not cfg.simulate:
        return
    sim = cfg.simulation
    bad = [b for b in sim.observe if b not in set(grid.bus_numbers.tolist())]
    if bad:
        raise ConfigError(f"simulation.observe: bus {bad[0]} is not in grid {grid.name!r}")
    if sim.dt is None:
        return
    from gridnoise.dynamics import accuracy_timestep, choose_scheme, max_stable_dt

    for entry in cfg.inertia:
        system = ctx.system(entry.name)
        scheme, dt = choose_scheme(system, sim.dt, _SCHEME[sim.scheme.value])
        bound = max_stable_dt(system, scheme)
        if dt > bound:
            raise ConfigError(
                f"simulation.dt: {dt:g} s exceeds the largest stable {scheme.value} step "
                f"{bound:.3g} s for inertia {entry.name!r} on {grid.name} "
                "(lower dt, or use scheme: auto / stiff)")
        fine = accuracy_timestep(system, min(cfg.noise.tau0))
        if dt > 1.5 * fine:
            log.warning("simulation.dt = %g s is coarser than the accuracy step %.3g s for "
                        "inertia %r at tau0 = %g s: expect percent-level errors in the "
                        "variance (omit dt to use the accuracy rule per job)",
                        dt, fine, entry.name, min(cfg.noise.tau0))


def job_template(cfg: SweepConfig, ctx: JobContext) -> xr.Dataset:
    """One job's result: variables, dims, dtypes and attributes (the dataset contract)."""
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
        "resistance_distance": ("1", "resistance distance to the nearest source (pu reactance)"),
    }
    data = {k: ("node", nan.copy(), {"units": u, "long_name": ln}) for k, (u, ln) in spec.items()}
    data["is_source"] = ("node", np.zeros(n, bool), {"long_name": "bus is a noise source"})
    data["distance"] = ("node", np.zeros(n, np.int64),
                        {"units": "1", "long_name": "hops to the nearest source"})
    data["noise_skewness"] = ((), np.nan, {"units": "1", "long_name": "measured a3 of dP (mean over sources)"})
    data["noise_kurtosis"] = ((), np.nan, {"units": "1", "long_name": "measured a4 of dP (mean over sources)"})
    if cfg.simulate and cfg.simulation.observe:
        k, b = len(cfg.simulation.observe), cfg.simulation.histogram_bins
        data["histogram"] = (("observer", "bin"), np.zeros((k, b + 2), np.int64),
                             {"long_name": "counts of the angle deviation at observation buses "
                              "(first and last bins: below and above the range)"})
        data["histogram_edges"] = (("observer", "bin_edge"), np.full((k, b + 1), np.nan),
                                   {"units": "rad", "long_name": "histogram bin edges "
                                    "(±6 standard deviations of the node)"})
    coords = {"node": node}
    if "histogram" in data:
        coords["observer"] = ("observer", np.asarray(cfg.simulation.observe, np.int64),
                              {"long_name": "observation bus number"})
    return xr.Dataset(data, coords=coords)


def _theory(ctx: JobContext, label: str, sources: np.ndarray, noise, dt) -> dict[int, np.ndarray]:
    from gridnoise.theory import stationary_cumulants

    m, d = ctx.profile(label)
    homogeneous = np.ptp(m) == 0 and np.ptp(d) == 0
    mm, dd = (m[0], d[0]) if homogeneous else (m, d)
    kw = ctx.theory_cache(label)
    if hasattr(noise, "rates"):
        return stationary_cumulants(ctx.op.laplacian, mm, dd, sources, noise.tau0, noise.rates, **kw)
    return stationary_cumulants(ctx.op.laplacian, mm, dd, sources, noise.tau0,
                                source_cumulants=noise.stationary_cumulants(dt), **kw)


def noise_for(cfg: SweepConfig, tau0: float):
    """The config's noise process at one correlation time ``tau0`` (s)."""
    from gridnoise.noise import make_noise

    params = cfg.noise.model_dump(exclude={"model", "tau0"})
    return make_noise(cfg.noise.model, tau0=tau0, **params)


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
    from gridnoise.network import nearest_source_distance, resistance_distance
    from gridnoise.theory import standardize

    ctx = context(config_text)
    cfg = ctx.cfg
    out = job_template(cfg, ctx)
    label, tau0 = params["inertia"], float(params["tau0"])
    sources = np.asarray(params["placement"], dtype=np.int64)
    noise = noise_for(cfg, tau0)
    n = ctx.grid.n_buses
    is_src = np.zeros(n, bool)
    is_src[sources] = True
    out["is_source"][:] = is_src
    out["distance"][:] = nearest_source_distance(n, ctx.grid.edges, sources)
    out["resistance_distance"][:] = resistance_distance(ctx.op.laplacian, sources).min(axis=0)
    dt = None
    if cfg.simulate:
        res = _simulate(ctx, cfg, label, noise, sources, seed)
        dt = res.dt
        for k in SIMULATED:
            out[k][:] = getattr(res, k)
        a3, a4 = res.noise_standardized
        out["noise_skewness"][()] = float(np.mean(a3))
        out["noise_kurtosis"][()] = float(np.mean(a4))
    kappa = _theory(ctx, label, sources, noise, dt if dt is not None else 1e-3)
    var, skew, kurt = standardize(kappa)
    out["theory_variance"][:], out["theory_skewness"][:], out["theory_kurtosis"][:] = var, skew, kurt
    if cfg.simulate and "histogram" in out:
        out["histogram"][:] = res.histogram_counts
        out["histogram_edges"][:] = res.histogram_edges
    return out


def _simulate(ctx, cfg, label, noise, sources, seed):
    from gridnoise.dynamics import simulate

    sim = cfg.simulation
    observe = ctx.grid.index_of(sim.observe) if sim.observe else None
    return simulate(
        ctx.system(label), noise, sources, dt=sim.dt, duration=sim.duration,
        burn_in=sim.burn_in, realisations=sim.realisations,
        seed=[int(x) for x in seed.generate_state(4)], dynamics=sim.dynamics.value,
        scheme=_SCHEME[sim.scheme.value], observe=observe,
        histogram_bins=sim.histogram_bins if observe is not None else None,
    )
