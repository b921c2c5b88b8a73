"""Human-readable summary of a prepared grid (``gridnoise grid NAME``)."""

from __future__ import annotations

import numpy as np

__all__ = ["grid_summary", "time_scales"]


def time_scales(m: np.ndarray, d: np.ndarray, lam2: float, lamn: float) -> dict[str, tuple]:
    """The paper's intrinsic time scales (Sec. III B), as (min, max) ranges in seconds.

    Damping time ``m/d`` over inertial nodes, mode periods ``sqrt(m/λ)`` for λ₂ … λ_N and
    ``d/λ`` for λ₂ … λ_N (using the nodes' smallest and largest m, d).
    """
    inertial = m > 0
    out: dict[str, tuple] = {}
    if inertial.any():
        gm = m[inertial] / d[inertial]
        out["damping time m/d"] = (gm.min(), gm.max())
        out["mode period sqrt(m/lambda)"] = (
            np.sqrt(m[inertial].min() / lamn),
            np.sqrt(m[inertial].max() / lam2),
        )
    out["d/lambda"] = (d.min() / lamn, d.max() / lam2)
    return out


def grid_summary(
    spec: str, *, kron: str = "negative", merge_below: float | None = None, inertia="homogeneous"
) -> str:
    """Summary text: buses after preparation, spectrum, time scales, largest stable RK4 step.

    ``inertia`` is an :class:`~gridnoise.config.InertiaConfig` or its label spelling,
    e.g. ``"homogeneous(m=2,d=1)"`` (:func:`~gridnoise.config.parse_inertia_label`).

    Raises
    ------
    ConfigError
        For an inertia profile that does not parse or does not fit the grid.
    """
    from gridnoise.config import ConfigError, InertiaConfig, parse_inertia_label
    from gridnoise.dynamics import SwingSystem, rk4_stability_limit, slowest_relaxation
    from gridnoise.grids import load_grid, load_raw
    from gridnoise.inertia import InertiaFileError, inertia_profile

    entry = inertia if isinstance(inertia, InertiaConfig) else parse_inertia_label(inertia)
    from gridnoise.network import count_negative_eigenvalues, extreme_eigenvalues
    from gridnoise.operating_point import solve_operating_point

    raw, _ = load_raw(spec)
    grid = load_grid(spec, kron=kron, merge_below=merge_below)
    op = solve_operating_point(grid)
    lam2, lamn = extreme_eigenvalues(op.laplacian)
    try:
        m, d = inertia_profile(grid, entry.profile, **entry.params())
    except InertiaFileError:
        raise
    except ValueError as exc:
        raise ConfigError(f"inertia {entry.name}: {exc}") from None
    meta = grid.metadata
    lines = [
        f"grid        {grid.name}  ({meta.get('source', '')})",
        f"licence     {meta.get('licence', '')}",
        f"buses       {raw.n_buses} raw -> {grid.n_buses} prepared (kron: {kron}"
        + (f", merged below |x| < {merge_below} pu" if merge_below else "")
        + ")",
        f"branches    {grid.n_branches} (parallel branches summed)",
        f"generators  {grid.n_generators} synchronous, {int(grid.is_inverter.sum())} inverter buses",
        _candidate_line(grid),
        *_dispatch_lines(grid),
        f"negative eigenvalues of the susceptance Laplacian: raw "
        f"{count_negative_eigenvalues(raw.susceptance_laplacian())}, prepared "
        f"{count_negative_eigenvalues(grid.susceptance_laplacian())}",
        f"operating point  Newton {op.iterations} iterations, residual {op.residual:.1e} pu, "
        f"max line angle {np.degrees(op.max_angle_difference):.1f} deg",
        f"spectrum    lambda_2 = {lam2:.4g} pu, lambda_N = {lamn:.4g} pu, "
        f"stiffness lambda_N/lambda_2 = {lamn / lam2:.3g}",
        f"inertia     {entry.name}: m in [{m.min():.3g}, {m.max():.3g}] pu s^2, "
        f"d in [{d.min():.3g}, {d.max():.3g}] pu s, {int((m == 0).sum())} first-order buses",
    ]
    for k, (lo, hi) in time_scales(m, d, lam2, lamn).items():
        lines.append(f"time scale  {k}: {lo:.3g} .. {hi:.3g} s")
    system = SwingSystem.from_grid(grid, op.theta, m, d)
    lines.append(
        f"relaxation  slowest relaxation time {slowest_relaxation(system):.3g} s "
        "(long tau0: well above it)"
    )
    lines.append(f"RK4 step    largest stable dt = {rk4_stability_limit(system):.3g} s")
    return "\n".join(lines)


def _candidate_line(grid) -> str:
    """How many buses each ``sources: {candidates: ...}`` choice draws from."""
    counts = {k: len(grid.candidate_buses(k)) for k in ("generators", "loads", "renewables")}
    return (
        "candidates  " + ", ".join(f"{k} {v}" for k, v in counts.items()) + " (sources.candidates)"
    )


def _dispatch_lines(grid, listed: int = 12) -> list[str]:
    """The dispatch the grid was read with, the mismatch balanced, and the generators' P."""
    meta = grid.metadata
    mismatch = meta.get("balanced_mismatch_pu", 0.0)
    mismatch = 0.0 if abs(mismatch) < 1e-12 else mismatch
    lines = []
    if "generation_mw" in meta:
        lines.append(
            f"dispatch    generation {meta['generation_mw']:.6g} MW, demand "
            f"{meta['demand_mw']:.6g} MW ({meta.get('dispatch_source', '')})"
        )
    lines.append(
        f"balancing   mismatch {mismatch:.4g} pu "
        f"({100 * meta.get('balanced_mismatch_fraction_of_load', 0):.1f}% of load) "
        "spread over generators in proportion to their rating"
    )
    gens = np.flatnonzero(grid.is_generator)
    p = grid.power[gens] * grid.base_mva
    if 0 < len(gens) <= listed:
        lines.append(
            "generators  net injection at generator buses (MW): "
            + ", ".join(f"bus {b} {v:.6g}" for b, v in zip(grid.bus_numbers[gens], p, strict=True))
        )
    elif len(gens):
        lines.append(
            f"generators  net injection {p.sum():.6g} MW at {len(gens)} buses, "
            f"{p.min():.4g} .. {p.max():.4g} MW per bus"
        )
    return lines
