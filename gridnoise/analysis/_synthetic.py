"""A small dataset of the sweep contract whose truth is known, for tests and examples.

The grid is a perturbed square lattice with unit-to-1.5 susceptances (so that no symmetry
makes a Green's function vanish); its Laplacian pseudo-inverse is the Green's function G1
of the paper. The statistics follow the long-τ0 theory of the paper (label
``eq_moments``) with an explicit, known exponential decay with distance standing in for the
short-τ0 physics, and the "simulation" is that truth plus Gaussian errors of the stated
standard errors. It is a test bed for the analysis layer, not physics.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
import xarray as xr
import yaml
from scipy.sparse.csgraph import shortest_path

from gridnoise.contract import JOB_DIMS, NODE

__all__ = ["synthetic_dataset"]

_UNITS = {
    "mean": ("rad", "mean angle deviation"),
    "variance": ("rad^2", "variance of the angle deviation"),
    "skewness": ("1", "standardized skewness of the angle deviation"),
    "kurtosis": ("1", "standardized excess kurtosis of the angle deviation"),
}


def _lattice(rows: int, cols: int, rng: np.random.Generator) -> np.ndarray:
    """Weighted adjacency of a rows x cols lattice plus a few random chords."""
    n = rows * cols
    b = np.zeros((n, n))
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            for j in ([i + 1] if c + 1 < cols else []) + ([i + cols] if r + 1 < rows else []):
                b[i, j] = b[j, i] = rng.uniform(1.0, 1.5)
    for _ in range(max(1, n // 10)):
        i, j = rng.choice(n, 2, replace=False)
        b[i, j] = b[j, i] = rng.uniform(1.0, 1.5)
    return b


def _layout(b: np.ndarray, n_sources, placements: int, rng):
    """Nested source draws, hop and resistance distances for every (M, placement)."""
    n = b.shape[0]
    lap = np.diag(b.sum(1)) - b
    g1 = np.linalg.pinv(lap)
    hops = shortest_path(b > 0, unweighted=True, directed=False)
    omega = np.diag(g1)[:, None] + np.diag(g1)[None, :] - 2 * g1
    orders = [rng.permutation(n) for _ in range(placements)]
    sources = [[order[:m] for order in orders] for m in n_sources]
    shape = (len(n_sources), placements, n)
    is_source = np.zeros(shape, bool)
    distance = np.zeros(shape, int)
    resistance = np.zeros(shape)
    for a, per_m in enumerate(sources):
        for p, src in enumerate(per_m):
            is_source[a, p, src] = True
            distance[a, p] = hops[src].min(0)
            resistance[a, p] = omega[src].min(0)
    return g1, hops, sources, is_source, distance, resistance


def _theory(g1, hops, sources, tau0, inertia, sigma, a3, a4, ell3, ell4):
    """Variance and standardized cumulants: Σ_s a_p g^p e^(−d/ℓ_p(τ0)) / (Σ_s g²)^(p/2)."""
    n_m, n_p, n = len(sources), len(sources[0]), g1.shape[0]
    shape = (len(inertia), len(tau0), n_m, n_p, n)
    var, skew, kurt = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    for t, tau in enumerate(tau0):
        scale = tau / min(tau0)
        for a in range(n_m):
            for p in range(n_p):
                g, d = g1[sources[a][p]], hops[sources[a][p]]
                g2 = (g**2).sum(0)
                k3 = (g**3 * np.exp(-d / (ell3 * scale))).sum(0)
                k4 = (g**4 * np.exp(-d / (ell4 * scale))).sum(0)
                for k in range(len(inertia)):
                    var[k, t, a, p] = sigma**2 * g2 * tau / (1.0 + tau) * (1.0 + 0.1 * k)
                    skew[k, t, a, p] = a3 * k3 / g2**1.5
                    kurt[k, t, a, p] = a4 * k4 / g2**2
    return var, skew, kurt


def synthetic_dataset(
    *,
    shape: tuple[int, int] = (4, 5),
    tau0: Sequence[float] = (0.05, 5.0),
    n_sources: Sequence[int] = (1, 2, 4, 8),
    placements: int = 3,
    inertia: Sequence[str] = ("homogeneous", "realistic"),
    sigma: float = 0.05,
    skewness: float = -0.5,
    kurtosis: float = 2.0,
    decay_length: float | tuple[float, float] = (1.5, 1.0),
    samples: float = 20_000.0,
    simulation: bool = True,
    not_done: int = 0,
    failed: int = 0,
    seed: int = 0,
) -> xr.Dataset:
    """Build a dataset of the sweep contract with a known truth.

    Truth model: for sources S (nested random draws per placement), Green's function
    g_s(i) = G1(s, i) and hop distance d_s(i),

    * ``theory_variance`` = σ² Σ_s g² · τ0/(1 + τ0) · (1 + 0.1 k) for the k-th inertia
      profile (rad²);
    * ``theory_skewness`` = a3 Σ_s g³ e^(−d/ℓ3) / (Σ_s g²)^(3/2);
    * ``theory_kurtosis`` = a4 Σ_s g⁴ e^(−d/ℓ4) / (Σ_s g²)²,

    with ℓ_p(τ0) = ℓ_p · τ0 / min(τ0) hops (so the shortest τ0 decays with the given
    lengths and the longer ones barely decay). For M = 1 the standardized cumulants are
    exactly a_p sign(g)^p e^(−d/ℓ_p), and for ℓ = ∞ they are the long-τ0 theory, whose
    excess kurtosis is a4 / P with P the participation number. The simulated values are
    the truth plus Gaussian errors with the large-sample standard errors of `samples`
    independent samples: var·√(2/n), √(6/n), √(24/n).

    Parameters
    ----------
    shape : (int, int)
        Lattice rows and columns; bus numbers are 101, 103, 105, ...
    tau0 : sequence of float
        Noise correlation times (s).
    n_sources : sequence of int
        Numbers of sources M (each at most the number of nodes).
    placements : int
        Random source draws per M.
    inertia : sequence of str
        Inertia profile labels.
    sigma, skewness, kurtosis : float
        Noise standard deviation (pu), standardized skewness a3, excess kurtosis a4.
    decay_length : float or (float, float)
        ℓ3 and ℓ4 at the shortest τ0 (hops); one value for both.
    samples : float
        Effective sample size behind the simulated statistics.
    simulation : bool
        False gives a theory-only store (no simulated variables).
    not_done, failed : int
        Numbers of random jobs left not done, or marked failed (simulated values NaN).
    seed : int
        Seed of the grid, the placements and the errors.

    Returns
    -------
    xarray.Dataset
        In memory; ``to_zarr`` it to get a store.
    """
    rng = np.random.default_rng(seed)
    ell3, ell4 = (decay_length, decay_length) if np.isscalar(decay_length) else decay_length
    b = _lattice(*shape, rng)
    nodes = 101 + 2 * np.arange(b.shape[0])
    g1, hops, sources, is_source, distance, resistance = _layout(b, n_sources, placements, rng)
    truth = _theory(g1, hops, sources, tau0, inertia, sigma, skewness, kurtosis, ell3, ell4)
    dims = (*JOB_DIMS, NODE)
    job_shape = tuple(len(v) for v in (inertia, tau0, n_sources)) + (placements,)
    ok = np.ones(job_shape, bool)
    flat = rng.permutation(ok.size)
    done = ok.copy()
    done.flat[flat[: not_done + failed]] = False
    is_failed = np.zeros(job_shape, bool)
    is_failed.flat[flat[not_done : not_done + failed]] = True
    data = {}
    errors = (
        truth[0] * np.sqrt(2 / samples),
        np.full(truth[1].shape, np.sqrt(6 / samples)),
        np.full(truth[2].shape, np.sqrt(24 / samples)),
    )
    for name, true, err in zip(("variance", "skewness", "kurtosis"), truth, errors, strict=True):
        units, long_name = _UNITS[name]
        sim = true + err * rng.standard_normal(true.shape)
        keep = done[..., None] if simulation else np.zeros_like(done[..., None])
        data[name] = (dims, np.where(keep, sim, np.nan), {"units": units, "long_name": long_name})
        data[f"{name}_stderr"] = (dims, np.where(keep, err, np.nan), {"units": units})
        data[f"theory_{name}"] = (dims, true, {"units": units, "long_name": "theory: " + long_name})
    mean_err = np.sqrt(truth[0] / samples)
    data["mean"] = (
        dims,
        np.where(
            done[..., None] & simulation, mean_err * rng.standard_normal(mean_err.shape), np.nan
        ),
        dict(zip(("units", "long_name"), _UNITS["mean"], strict=True)),
    )
    job_dims = dims[:-1]
    noise_keep = np.where(done & simulation, 1.0, np.nan)
    data["noise_skewness"] = (
        job_dims,
        noise_keep * (skewness + np.sqrt(6 / samples) * rng.standard_normal(job_shape)),
        {"units": "1", "long_name": "measured standardized skewness of the noise"},
    )
    data["noise_kurtosis"] = (
        job_dims,
        noise_keep * (kurtosis + np.sqrt(24 / samples) * rng.standard_normal(job_shape)),
        {"units": "1", "long_name": "measured excess kurtosis of the noise"},
    )
    layout = ("n_sources", "placement", "node")
    data["is_source"] = (layout, is_source, {"long_name": "node is a noise source"})
    data["distance"] = (layout, distance, {"units": "1", "long_name": "hops to the nearest source"})
    data["resistance_distance"] = (
        layout,
        resistance,
        {"units": "1", "long_name": "resistance distance to the nearest source (pu impedance)"},
    )
    data["done"] = (job_dims, done, {"long_name": "job finished"})
    data["failed"] = (job_dims, is_failed, {"long_name": "job failed"})
    coords = {
        "inertia": (
            "inertia",
            np.asarray(list(inertia), dtype=object),
            {"long_name": "inertia profile"},
        ),
        "tau0": (
            "tau0",
            np.asarray(tau0, float),
            {"units": "s", "long_name": "noise correlation time"},
        ),
        "n_sources": (
            "n_sources",
            np.asarray(n_sources, int),
            {"units": "1", "long_name": "number of noise sources"},
        ),
        "placement": ("placement", np.arange(placements), {"long_name": "source placement draw"}),
        "node": ("node", nodes, {"long_name": "bus number"}),
    }
    config = {
        "name": "synthetic",
        "seed": seed,
        "grid": {"case": f"synthetic-lattice-{shape[0]}x{shape[1]}"},
        "inertia": [{"profile": p} for p in inertia],
        "noise": {
            "model": "levy",
            "sigma": sigma,
            "skewness": skewness,
            "kurtosis": kurtosis,
            "tau0": [float(t) for t in tau0],
        },
        "sources": {"n_sources": [int(m) for m in n_sources], "placements": placements},
        "simulation": {
            "dynamics": "linear",
            "dt": 0.01,
            "duration": 100.0,
            "burn_in": 10.0,
            "realisations": 4,
        }
        if simulation
        else False,
    }
    attrs = {
        "config": yaml.safe_dump(config, sort_keys=False),
        "seed": seed,
        "grid": config["grid"]["case"],
        "versions": json.dumps({"gridnoise": "synthetic"}),
        "created": "1970-01-01T00:00:00Z",
    }
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    profiles = np.array([str(p).split("(")[0] for p in inertia], dtype=np.dtypes.StringDType())
    ds = ds.assign_coords(inertia_profile=("inertia", profiles))
    ds = ds.set_coords(["is_source", "distance", "resistance_distance"])  # as in a store
    if not simulation:  # a theory-only store has no simulation variables
        ds = ds.drop_vars(
            [
                "mean",
                "noise_skewness",
                "noise_kurtosis",
                *(f"{v}{e}" for v in ("variance", "skewness", "kurtosis") for e in ("", "_stderr")),
            ]
        )
    return ds
