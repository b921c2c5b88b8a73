"""Operating point: the lossless power flow (paper ``eq:powerflow``) and its Laplacian.

``P_i = Σ_j B_ij sin(θ_i − θ_j)`` is solved by sparse Newton from the DC solution; the
Jacobian is the cos-weighted Laplacian (the definition under paper ``eq:swinglin``), the
reference bus fixed.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gridnoise.grids import Grid, GridError
from gridnoise.network import laplacian

__all__ = [
    "OperatingPoint",
    "NoSynchronousState",
    "dc_angles",
    "solve_operating_point",
    "operating_laplacian",
    "line_flows",
]

log = logging.getLogger(__name__)


class NoSynchronousState(GridError):
    """The power-flow equations have no stable synchronous solution for these injections."""


@dataclass(frozen=True, eq=False)
class OperatingPoint:
    """A synchronous state of the lossless grid.

    Attributes
    ----------
    theta : ndarray, shape (N,)
        Voltage angles θ⁰ (rad), ``theta[reference] = 0``.
    laplacian : scipy.sparse.csr_matrix
        ``L_ij = −B_ij cos(θ_i⁰ − θ_j⁰)``, ``L_ii = Σ_k B_ik cos(θ_i⁰ − θ_k⁰)`` (pu).
    iterations : int
        Newton iterations taken from the DC solution.
    residual : float
        Final ``max_i |P_i − Σ_j B_ij sin(θ_i − θ_j)|`` (pu).
    max_angle_difference : float
        Largest ``|θ_i − θ_j|`` over the lines (rad); below π/2 for a stable state.
    reference : int
        Index of the reference bus.
    """

    theta: np.ndarray
    laplacian: sp.csr_matrix
    iterations: int
    residual: float
    max_angle_difference: float
    reference: int


def line_flows(grid: Grid, theta: np.ndarray) -> np.ndarray:
    """Active power on each line, ``B_ij sin(θ_i − θ_j)`` (pu), shape (E,)."""
    i, j = grid.edges.T
    return grid.susceptance * np.sin(theta[i] - theta[j])


def _mismatch(grid: Grid, theta: np.ndarray) -> np.ndarray:
    i, j = grid.edges.T
    f = line_flows(grid, theta)
    n = grid.n_buses
    return grid.power - (
        np.bincount(i, weights=f, minlength=n) - np.bincount(j, weights=f, minlength=n)
    )


def operating_laplacian(grid: Grid, theta: np.ndarray) -> sp.csr_matrix:
    """The cos-weighted Laplacian at angles ``theta`` (paper, under ``eq:swinglin``), pu."""
    i, j = grid.edges.T
    return laplacian(grid.n_buses, grid.edges, grid.susceptance * np.cos(theta[i] - theta[j]))


def _grounded_solve(mat: sp.spmatrix, rhs: np.ndarray, ref: int) -> np.ndarray:
    keep = np.setdiff1d(np.arange(mat.shape[0]), [ref])
    m = mat.tocsr()[keep][:, keep].tocsc()
    out = np.zeros(mat.shape[0])
    out[keep] = spla.splu(m).solve(rhs[keep])
    return out


def dc_angles(grid: Grid, reference: int | None = None) -> np.ndarray:
    """DC power-flow angles: ``B θ = P`` with ``θ[reference] = 0`` (rad).

    With unbalanced injections the reference bus takes the mismatch, as MATPOWER's and
    pandapower's ``rundcpp`` do.
    """
    ref = grid.metadata.get("slack_index", 0) if reference is None else reference
    return _grounded_solve(grid.susceptance_laplacian(), grid.power, ref)


def _most_loaded(grid: Grid, theta: np.ndarray) -> str:
    i, j = grid.edges.T
    dth = np.abs(theta[i] - theta[j])
    k = int(np.argmax(dth))
    a, b = grid.bus_numbers[i[k]], grid.bus_numbers[j[k]]
    load = abs(grid.susceptance[k] * np.sin(theta[i[k]] - theta[j[k]]))
    return (
        f"line {a}–{b} (DC flow {load:.3g} pu against capacity B = "
        f"{grid.susceptance[k]:.3g} pu, angle difference {np.degrees(dth[k]):.1f}°)"
    )


def solve_operating_point(
    grid: Grid, *, tol: float = 1e-10, max_iter: int = 20, reference: int | None = None
) -> OperatingPoint:
    """Solve the lossless power flow ``eq:powerflow`` by sparse Newton from the DC solution.

    Parameters
    ----------
    grid : Grid
        A prepared (balanced) grid.
    tol : float
        Convergence threshold on ``max |ΔP|`` (pu).
    max_iter : int
        Newton iterations allowed.
    reference : int, optional
        Reference bus index (default: the case's slack).

    Returns
    -------
    OperatingPoint

    Raises
    ------
    NoSynchronousState
        No convergence, or a line's angle difference beyond π/2 (no stable synchronous
        state); the message names the most loaded line.

    Examples
    --------
    >>> from gridnoise.grids import load_grid
    >>> op = solve_operating_point(load_grid("case118"))
    >>> op.iterations <= 4, op.residual < 1e-10
    (True, True)
    """
    if abs(grid.power.sum()) > 1e-8 * max(1.0, np.abs(grid.power).sum()):
        raise GridError(
            f"grid {grid.name!r}: injections are not balanced (sum P = {grid.power.sum():.3g} pu)"
        )
    ref = grid.metadata.get("slack_index", 0) if reference is None else reference
    ref = min(int(ref), grid.n_buses - 1)
    theta = dc_angles(grid, ref)
    i, j = grid.edges.T
    dc_max = np.abs(theta[i] - theta[j]).max(initial=0.0)
    if dc_max >= np.pi / 2:
        raise NoSynchronousState(
            f"grid {grid.name!r}: no synchronous state — the DC solution "
            f"already exceeds π/2 on {_most_loaded(grid, theta)}"
        )
    res = np.abs(_mismatch(grid, theta)).max()
    it = 0
    while res > tol and it < max_iter:
        theta = theta + _grounded_solve(
            operating_laplacian(grid, theta), _mismatch(grid, theta), ref
        )
        res = np.abs(_mismatch(grid, theta)).max()
        it += 1
        if not np.isfinite(res):
            break
    dmax = np.abs(theta[i] - theta[j]).max(initial=0.0)
    if not res <= tol or dmax >= np.pi / 2:
        raise NoSynchronousState(
            f"grid {grid.name!r}: no synchronous state (Newton residual {res:.2g} pu after {it} "
            f"iterations); most loaded: {_most_loaded(grid, dc_angles(grid, ref))}"
        )
    log.info("%s: Newton converged in %d iterations (residual %.2g pu)", grid.name, it, res)
    return OperatingPoint(
        theta=theta,
        laplacian=operating_laplacian(grid, theta),
        iterations=it,
        residual=float(res),
        max_angle_difference=float(dmax),
        reference=ref,
    )
