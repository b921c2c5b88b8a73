"""Observing a deterministic integration: functions of the state at chosen steps.

:func:`integrate` advances R given states of the swing equations (`eq:generators`, or
`eq:swinglin`) under a piecewise-constant power forcing δP at chosen nodes, and applies
functions of the state at the steps a :class:`SaveAt` names, the way diffrax's
``SaveAt(ts=…, fn=…)`` observes its solver (several :class:`SaveAt` play the role of its
``SubSaveAt``).

One kernel per call: its node order (and for ROS34PW2 the sparse LU of
L + diag(c)) is built once. A compiled driver runs the scheme's block kernel between
saved steps and, at each saved step, writes the state (δ, ω) and the power imbalance
p = P + δP − Σ_j flow_ij (pu) to a buffer of about ``SAVE_BUFFER_BYTES``; each full
buffer is handed to the functions once (an :class:`ObservedState` with a leading step
axis), so Python runs once per chunk of saved steps, never once per step. The steps
are the same IEEE operations as :func:`~gridnoise.dynamics.propagate` one step at a
time (the kernels' bits do not depend on how steps are grouped into blocks), so the
states are bitwise those of a per-step loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np
from numba.extending import overload
from threadpoolctl import threadpool_limits

from ._kernels import line_forces
from ._rk4 import rk4_block
from ._simulate import _failure, _Kernel, _node_indices, deterministic_job
from ._stiff import ros_block
from ._system import SwingSystem
from ._timestep import Scheme

__all__ = ["ObservedState", "PiecewiseForcing", "SaveAt", "Solution", "integrate"]

#: Target size (bytes) of the buffer of saved states (δ, ω, p) handed to the functions.
SAVE_BUFFER_BYTES = 32 * 2**20
#: Most steps the block kernel advances between two events (size of the held forcing).
HOLD_STEPS = 256
#: Arguments of the RK4 block kernel after (d, w, h, n_steps, step0).
_RK4_TAIL = 10  # ..., work, obs (ROS34PW2's: ..., work, tableau, factor, obs)


@dataclass(frozen=True, eq=False)
class ObservedState:
    """The saved steps of one chunk, as an observing function receives them.

    Attributes
    ----------
    step : ndarray (T,)
        Step indices k (the state after k steps; 0 is the initial state).
    t : ndarray (T,)
        Times k·dt (s).
    delta : ndarray (T, N, R)
        δ = θ − θ⁰ (rad).
    omega : ndarray (T, N, R)
        ω = θ̇ (rad/s) at second-order nodes; 0 at first-order nodes (not a state there:
        their θ̇ is ``imbalance / d``).
    imbalance : ndarray (T, N, R)
        p_i = P_i + δP_i − Σ_j B_ij sin(θ_i − θ_j) (pu), the right-hand side of
        m θ̈ + d θ̇ = p (`eq:generators`), with the forcing δP held over step k → k + 1
        (the last step's for k = n_steps) and the flows evaluated as the kernel does.
        Linear dynamics: −Σ_j B_ij cos(Δ⁰_ij)(δ_i − δ_j) + δP_i (`eq:swinglin`).

    The arrays are views into a buffer that the next chunk overwrites: a function
    returns new arrays (or copies).
    """

    step: np.ndarray
    t: np.ndarray
    delta: np.ndarray
    omega: np.ndarray
    imbalance: np.ndarray


def _state_angles(state: ObservedState):
    return state.delta, state.omega


@dataclass(frozen=True, eq=False)
class SaveAt:
    """Which steps to observe and what to keep of them.

    Give exactly one of ``steps`` and ``every``.

    Parameters
    ----------
    steps : sequence of int, optional
        Step indices k in 0..n_steps, strictly increasing (a ``range`` is fine).
    every : int, optional
        Every ``every``-th step: k = every, 2·every, … ≤ n_steps (not the initial state).
    fn : callable, optional
        ``fn(state: ObservedState) -> ndarray | tuple[ndarray, ...]``, each array with
        the chunk's steps on its leading axis; called once per chunk, in step order.
        Default: ``(delta, omega)``.

    Raises
    ------
    ValueError
        On a missing, doubled or invalid choice of steps.

    Examples
    --------
    >>> SaveAt(every=10).resolve(35).tolist()
    [10, 20, 30]
    >>> SaveAt(steps=range(3, 6)).resolve(5).tolist()
    [3, 4, 5]
    """

    steps: Sequence[int] | None = None
    every: int | None = None
    fn: Callable[[ObservedState], Any] | None = None

    def __post_init__(self) -> None:
        if (self.steps is None) == (self.every is None):
            raise ValueError("SaveAt needs exactly one of steps and every")
        if self.every is not None and (int(self.every) != self.every or self.every < 1):
            raise ValueError(f"every must be an integer >= 1, got {self.every!r}")
        if self.steps is not None:
            k = np.asarray(self.steps)
            if k.ndim != 1 or (k.size and k.dtype.kind not in "iu"):
                raise ValueError("steps must be a sequence of step indices")
            if k.size and (k.min() < 0 or np.any(np.diff(k) <= 0)):
                raise ValueError("steps must be >= 0 and strictly increasing")
        if self.fn is not None and not callable(self.fn):
            raise ValueError("fn must be callable")

    def resolve(self, n_steps: int) -> np.ndarray:
        """The saved step indices (int64) of a run of ``n_steps`` steps."""
        if self.every is not None:
            return np.arange(self.every, n_steps + 1, self.every, dtype=np.int64)
        k = np.asarray(self.steps, dtype=np.int64).reshape(-1)
        if k.size and k[-1] > n_steps:
            raise ValueError(f"steps must lie in 0..{n_steps}, got {int(k[-1])}")
        return k

    def apply(self, state: ObservedState) -> tuple:
        """This observer's arrays for ``state`` (a tuple, copies of views included)."""
        out = (self.fn or _state_angles)(state)
        return tuple(np.array(a) for a in (out if isinstance(out, tuple) else (out,)))


@dataclass(frozen=True, eq=False)
class PiecewiseForcing:
    """δP (pu) held at the sources: ``levels[p]`` from step ``starts[p]`` on.

    Parameters
    ----------
    starts : array_like of int (P,)
        First step of each level; ``starts[0] == 0``, strictly increasing.
    levels : array_like (P, M, R)
        δP at the M sources for the R states (pu; positive: injected).

    Examples
    --------
    A loss of 2 pu at the one source from step 50 on, for one state:

    >>> f = PiecewiseForcing.step(50, [[0.0]], [[-2.0]])
    >>> f.starts.tolist(), f.levels[:, 0, 0].tolist()
    ([0, 50], [0.0, -2.0])
    """

    starts: np.ndarray
    levels: np.ndarray

    def __post_init__(self) -> None:
        starts = np.asarray(self.starts, dtype=np.int64).reshape(-1)
        levels = np.ascontiguousarray(self.levels, dtype=np.float64)
        if levels.ndim != 3 or len(levels) != len(starts) or starts.size == 0:
            raise ValueError("levels must have shape (P, M, R) for P starts")
        if starts[0] != 0 or np.any(np.diff(starts) <= 0):
            raise ValueError("starts must begin at 0 and increase strictly")
        object.__setattr__(self, "starts", starts)
        object.__setattr__(self, "levels", levels)

    @classmethod
    def step(cls, at: int, before, after) -> PiecewiseForcing:
        """``before`` (M, R) until step ``at``, ``after`` from it on (pu)."""
        if at == 0:
            return cls(np.array([0]), np.asarray(after, dtype=np.float64)[None])
        return cls(
            np.array([0, at]), np.stack([np.asarray(before, float), np.asarray(after, float)])
        )

    @classmethod
    def per_step(cls, forcing) -> PiecewiseForcing:
        """One level per step, as :func:`~gridnoise.dynamics.propagate` takes it."""
        forcing = np.asarray(forcing, dtype=np.float64)
        return cls(np.arange(len(forcing)), forcing)

    def level_at(self, steps: np.ndarray) -> np.ndarray:
        """Index of the level held over each of ``steps``."""
        return np.searchsorted(self.starts, steps, side="right") - 1


@dataclass(frozen=True, eq=False)
class Solution:
    """What :func:`integrate` returns.

    Attributes
    ----------
    ys : tuple
        Per :class:`SaveAt` (in the order given), the tuple of its function's arrays
        over all its saved steps (leading axis); a single :class:`SaveAt` gives its
        tuple directly.
    steps, t : tuple of ndarray
        Per :class:`SaveAt`, its step indices and times (s).
    delta, omega : ndarray (N, R)
        The state after the last step (rad, rad/s).
    """

    ys: tuple
    steps: tuple
    t: tuple
    delta: np.ndarray
    omega: np.ndarray


def integrate(
    system: SwingSystem,
    delta,
    omega=None,
    *,
    dt: float,
    n_steps: int,
    saveat: SaveAt | Sequence[SaveAt] = (),
    sources=None,
    forcing: PiecewiseForcing | np.ndarray | None = None,
    dynamics: str = "nonlinear",
    scheme: str = "rk4",
) -> Solution:
    """Advance given states ``n_steps`` steps and observe them at the saved steps.

    Parameters
    ----------
    system : SwingSystem
    delta : ndarray (N, R) or (N,)
        Initial δ = θ − θ⁰ (rad).
    omega : ndarray like ``delta``, optional
        Initial ω (rad/s; first-order rows ignored); default zero.
    dt : float
        Step (s).
    n_steps : int
        Steps to take.
    saveat : SaveAt or sequence of SaveAt
        What to observe (none: just the final state).
    sources : array_like of int, optional
        The M nodes that receive ``forcing``.
    forcing : PiecewiseForcing or ndarray (n_steps, M, R), optional
        δP (pu) held over each step; default zero.
    dynamics : {"nonlinear", "linear"}
    scheme : {"rk4", "ros34pw2"}

    Returns
    -------
    Solution

    Raises
    ------
    ValueError
        On inconsistent shapes or steps, or a dt that is not finite and positive (the
        step is not checked against the scheme's stability limit:
        :func:`~gridnoise.dynamics.max_stable_dt`).
    SimulationError
        On loss of synchrony (a line's |θ_i − θ_j| past π/2, or NaN).
    """
    subs = (saveat,) if isinstance(saveat, SaveAt) else tuple(saveat)
    n = system.n_nodes
    d0 = np.asarray(delta, dtype=np.float64)
    d0 = d0[:, None] if d0.ndim == 1 else d0
    if d0.ndim != 2 or d0.shape[0] != n:
        raise ValueError(f"delta must have shape (N={n},) or (N={n}, R), got {np.shape(delta)}")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be finite and > 0, got {dt!r}")
    if int(n_steps) != n_steps or n_steps < 0:
        raise ValueError(f"n_steps must be an integer >= 0, got {n_steps!r}")
    n_steps, r = int(n_steps), d0.shape[1]
    src = np.zeros(0, dtype=np.int64) if sources is None else _node_indices(sources, n, "sources")
    force = _forcing(forcing, n_steps, len(src), r)
    sch = Scheme.parse(scheme)
    if sch is Scheme.AUTO:
        raise ValueError("integrate needs scheme='rk4' or 'ros34pw2'")
    job = deterministic_job(system, src, dt, n_steps, sch, dynamics, r)
    with threadpool_limits(limits=1):
        kernel = _Kernel(job, 0)
        kernel.d[...] = d0[kernel.order]
        if omega is not None:
            w0 = np.reshape(np.asarray(omega, dtype=np.float64), d0.shape)
            kernel.w[...] = np.where(system.second_order[:, None], w0, 0.0)[kernel.order]
        saved = [s.resolve(n_steps) for s in subs]
        ys = _observe(kernel, src, force, saved, subs)
    single = isinstance(saveat, SaveAt)
    return Solution(
        ys=ys[0] if single else tuple(ys),
        steps=saved[0] if single else tuple(saved),
        t=saved[0] * job.dt if single else tuple(k * job.dt for k in saved),
        delta=kernel.d[kernel.inv],
        omega=kernel.w[kernel.inv],
    )


def _forcing(forcing, n_steps: int, m: int, r: int) -> PiecewiseForcing:
    if forcing is None:
        return PiecewiseForcing(np.array([0]), np.zeros((1, m, r)))
    if not isinstance(forcing, PiecewiseForcing):
        forcing = np.asarray(forcing, dtype=np.float64)
        if forcing.shape != (n_steps, m, r):
            raise ValueError(f"forcing must have shape {(n_steps, m, r)}, got {forcing.shape}")
        forcing = PiecewiseForcing.per_step(forcing)
    if forcing.levels.shape[1:] != (m, r):
        raise ValueError(
            f"forcing levels must be (M={m}, R={r}) each, got {forcing.levels.shape[1:]}"
        )
    return forcing


def _events(n_steps: int, saved: np.ndarray, forcing: PiecewiseForcing):
    """Steps at which the driver stops: saved steps, forcing switches, every HOLD_STEPS."""
    stops = np.union1d(saved, forcing.starts[1:][forcing.starts[1:] < n_steps])
    stops = np.union1d(stops, np.arange(HOLD_STEPS, n_steps, HOLD_STEPS))
    stops = np.union1d(stops, [n_steps]).astype(np.int64)
    gaps = np.diff(stops, prepend=0)
    level = forcing.level_at(stops - gaps)  # held over the steps before the stop
    at = forcing.level_at(np.minimum(stops, max(n_steps - 1, 0)))  # in the saved imbalance
    slot = np.full(len(stops), -1, dtype=np.int64)
    slot[np.searchsorted(stops, saved)] = np.arange(len(saved))
    return stops, gaps, level, at, slot


def _observe(kernel: _Kernel, src, forcing: PiecewiseForcing, saved: list, subs) -> list:
    job = kernel.job
    n, r = kernel.d.shape
    every = np.unique(np.concatenate([np.zeros(0, np.int64), *saved]))
    stops, gaps, level, at, slot = _events(job.n_steps, every, forcing)
    per_chunk = int(min(max(SAVE_BUFFER_BYTES // (24 * n * r), 1), max(len(every), 1)))
    local = np.where(slot >= 0, slot % per_chunk, -1)
    bufs = np.zeros((per_chunk, 3, n, r))
    held = np.zeros((HOLD_STEPS, forcing.levels.shape[1], r))
    # no samples: burn-in that never ends, nothing stored
    sampling = (
        *np.array([np.iinfo(np.int64).max // 2, 1, 0, 0], dtype=np.int64),
        np.zeros(0, np.int64),
    )
    tail = (
        kernel.graph,
        kernel.nodes,
        kernel.inv[src],
        held,
        sampling,
        kernel.buf,
        kernel.moments,
        (np.int64(job.chunk), np.int64(0), np.int64(r)),
        kernel.work,
        *kernel.extra,
        kernel.obs,
    )
    force = kernel.work[4]  # both schemes' work buffers have the line sums fifth
    # a chunk ends with the event of its last saved step (the last chunk at the end)
    last = np.searchsorted(stops, every[per_chunk - 1 :: per_chunk]) + 1
    bounds = np.unique(np.r_[0, last, len(stops)])
    out: list[list] = [[] for _ in subs]
    for e0, e1 in zip(bounds[:-1], bounds[1:], strict=True):
        failed = _drive(
            kernel.d,
            kernel.w,
            job.dt,
            stops[e0] - gaps[e0],
            gaps[e0:e1],
            forcing.levels,
            level[e0:e1],
            at[e0:e1],
            local[e0:e1],
            kernel.order,
            force,
            bufs,
            tail,
        )
        if failed >= 0:
            raise _failure(job, failed)
        k = stops[e0:e1][slot[e0:e1] >= 0]
        if len(k):
            _apply(k, job.dt, bufs[: len(k)], saved, subs, out)
    return [tuple(np.concatenate(col) for col in zip(*acc, strict=True)) for acc in out]


def _apply(k, dt, bufs, saved, subs, out) -> None:
    for sub, steps, acc in zip(subs, saved, out, strict=True):
        rows = np.flatnonzero(np.isin(k, steps, assume_unique=True))
        if len(rows) == 0:
            continue
        view = rows if len(rows) < len(k) else slice(None)
        state = ObservedState(
            step=k[view],
            t=k[view] * dt,
            delta=bufs[view, 0],
            omega=bufs[view, 1],
            imbalance=bufs[view, 2],
        )
        acc.append(sub.apply(state))


@nb.njit(cache=True)
def _record(d, w, fresh, force, graph, p_base, src, level, order, out):
    """Write δ, ω and p (system order) of the current state to ``out[0:3]``."""
    heads, tails, weight, delta0, linear = graph
    n, r = d.shape
    u0, u1 = np.uint64(0), np.uint64(r)
    if not fresh:  # else the block's final check has left the state's flows in force
        line_forces(d, u0, u1, heads, tails, weight, delta0, linear, force, False, True)
    for i in range(n):
        k = order[i]
        pb = p_base[i]
        for c in range(r):
            out[0, k, c] = d[i, c]
            out[1, k, c] = w[i, c]
            out[2, k, c] = pb - force[i, c]
    for q in range(src.shape[0]):
        k = order[src[q]]
        for c in range(r):
            out[2, k, c] += level[q, c]


@nb.njit(cache=True)
def _hold(held, level, g):
    for s in range(g):
        held[s] = level


def _block(d, w, h, g, k, tail):
    """The scheme's block kernel for ``tail`` (compiled only: see the overload below)."""
    raise NotImplementedError


@overload(_block)
def _block_of(d, w, h, g, k, tail):
    # chosen when numba compiles: RK4's tail ends with its work buffers and the (disabled)
    # observables, ROS34PW2's has the tableau and the factor before them (two more entries)
    if len(tail) == _RK4_TAIL:
        return lambda d, w, h, g, k, tail: rk4_block(d, w, h, g, k, *tail)
    return lambda d, w, h, g, k, tail: ros_block(d, w, h, g, k, *tail)


@nb.njit(cache=True)
def _drive(d, w, h, k, gaps, levels, level, at, slot, order, force, bufs, tail):
    """Run the events, recording the saved ones; −1 or the failed step count."""
    graph, nodes, src, held = tail[0], tail[1], tail[2], tail[3]
    for e in range(gaps.shape[0]):
        g = gaps[e]
        if g > 0:
            _hold(held, levels[level[e]], g)
            failed = _block(d, w, h, g, k, tail)
            if failed >= 0:
                return failed
            k += g
        if slot[e] >= 0:
            _record(d, w, g > 0, force, graph, nodes[0], src, levels[at[e]], order, bufs[slot[e]])
    return -1
