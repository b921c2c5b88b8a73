"""The observed integrator: states bitwise those of a per-step loop of `propagate`,
observers equal to their function applied to the step-by-step trajectory, the step
response unchanged from its per-step loop."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from gridnoise.dynamics import (
    ObservedState,
    PiecewiseForcing,
    SaveAt,
    SimulationError,
    SwingSystem,
    _observe,
    integrate,
    propagate,
    step_response,
)
from gridnoise.inertia import inertia_profile

BUS = 69  # case118, a generator bus (m > 0 in both profiles)
SCHEMES = [("homogeneous", {"m": 1.0, "d": 0.5}, "rk4"), ("realistic", {}, "ros34pw2")]


@pytest.fixture(scope="module")
def case118(shipped_grid, operating_point):
    grid, op = shipped_grid("case118"), operating_point("case118")

    def system(profile, **kw):
        m, d = inertia_profile(grid, profile, **kw)
        return SwingSystem.from_grid(grid, op.theta, m, d)

    return system, int(grid.index_of([BUS])[0])


def _per_step(system, d, w, forcing, bus, dt, scheme):
    """The trajectory (states after 0..n steps) by one `propagate` call per step."""
    traj = [(d.copy(), w.copy())]
    for k in range(len(forcing)):
        d, w = propagate(
            system,
            d,
            w,
            dt=dt,
            n_steps=1,
            sources=[bus],
            forcing=forcing[k : k + 1],
            dynamics="nonlinear",
            scheme=scheme,
        )
        traj.append((d.copy(), w.copy()))
    return np.array([t[0] for t in traj]), np.array([t[1] for t in traj])


def _imbalance(system, delta, level, bus):
    """p = P + δP − Σ_j B_ij sin(θ_i − θ_j) (pu) with numpy, state by state."""
    i, j = system.edges.T
    th = system.theta0[None, :, None] + delta
    flow = system.susceptance[None, :, None] * np.sin(th[:, i] - th[:, j])
    p = np.repeat(system.power[None, :, None], len(delta), 0).astype(float)
    np.subtract.at(p, (slice(None), i), flow)
    np.add.at(p, (slice(None), j), flow)
    p[:, bus] += level
    return p


@pytest.mark.parametrize("profile, kw, scheme", SCHEMES)
def test_states_are_bitwise_those_of_a_per_step_loop(case118, profile, kw, scheme):
    """Same kernel, same IEEE operations: grouping steps into one compiled run (saved at
    every step, at a few, or not at all) changes no bit of the state."""
    make, bus = case118
    system = make(profile, **kw)
    n, n_steps, dt = system.n_nodes, 40, 0.005
    rng = np.random.default_rng(3)
    d0 = 1e-3 * rng.standard_normal((n, 2))
    forcing = np.zeros((n_steps, 1, 2))
    forcing[10:] = [[-1.5, -0.5]]
    ref_d, ref_w = _per_step(system, d0, np.zeros((n, 2)), forcing, bus, dt, scheme)
    for saveat in (SaveAt(every=1), SaveAt(steps=[0, 7, 10, 11, 39]), ()):
        sol = integrate(
            system,
            d0,
            dt=dt,
            n_steps=n_steps,
            sources=[bus],
            saveat=saveat,
            forcing=PiecewiseForcing.step(10, [[0.0, 0.0]], [[-1.5, -0.5]]),
            scheme=scheme,
        )
        assert np.array_equal(sol.delta, ref_d[-1]) and np.array_equal(sol.omega, ref_w[-1])
        if saveat:
            delta, omega = sol.ys
            assert np.array_equal(delta, ref_d[sol.steps]) and np.array_equal(
                omega, ref_w[sol.steps]
            )
    per_step = integrate(
        system, d0, dt=dt, n_steps=n_steps, sources=[bus], forcing=forcing, scheme=scheme
    )  # the forcing as an array, one level per step
    assert np.array_equal(per_step.delta, ref_d[-1])


@pytest.mark.parametrize("profile, kw, scheme", SCHEMES)
def test_observed_values_are_the_function_of_the_step_by_step_trajectory(
    case118, monkeypatch, profile, kw, scheme
):
    """Each SaveAt's function, applied by the integrator chunk by chunk (a buffer of 5
    states here), equals the function applied to the trajectory computed step by step; the
    saved imbalance equals P + δP − Σ B sin(Δθ) evaluated with numpy to rounding (1e-12
    of the largest flow: the kernel's sine and summation order differ from numpy's)."""
    make, bus = case118
    system = make(profile, **kw)
    n, n_steps, dt = system.n_nodes, 30, 0.005
    monkeypatch.setattr(_observe, "SAVE_BUFFER_BYTES", 5 * 24 * n)
    forcing = np.zeros((n_steps, 1, 1))
    forcing[4:] = -2.0
    ref_d, ref_w = _per_step(system, np.zeros((n, 1)), np.zeros((n, 1)), forcing, bus, dt, scheme)

    def speed(state: ObservedState):
        return np.abs(state.omega).max(axis=(1, 2)), state.t

    subs = [
        SaveAt(steps=[0, 3, 4, 5, 17, 29, 30], fn=lambda s: (s.imbalance, s.step)),
        SaveAt(every=4, fn=speed),
        SaveAt(steps=range(20, 31)),
    ]
    sol = integrate(
        system,
        np.zeros(n),
        dt=dt,
        n_steps=n_steps,
        sources=[bus],
        saveat=subs,
        forcing=PiecewiseForcing.step(4, [[0.0]], [[-2.0]]),
        scheme=scheme,
    )
    (imb, steps), (top, t), (delta, omega) = sol.ys
    assert steps.tolist() == [0, 3, 4, 5, 17, 29, 30] == sol.steps[0].tolist()
    levels = np.where(steps >= 4, -2.0, 0.0)[:, None]
    want = _imbalance(system, ref_d[steps], levels, bus)
    scale = np.abs(system.susceptance).max()
    np.testing.assert_allclose(imb, want, rtol=0, atol=1e-12 * scale)
    assert sol.steps[1].tolist() == [4, 8, 12, 16, 20, 24, 28]
    assert np.array_equal(top, np.abs(ref_w[sol.steps[1]]).max(axis=(1, 2)))
    assert np.array_equal(t, sol.steps[1] * dt)
    assert np.array_equal(delta, ref_d[20:]) and np.array_equal(omega, ref_w[20:])


def _per_step_reference():
    """The step response's old per-step loop, kept in benchmarks/disturbance.py."""
    path = Path(__file__).parents[1] / "benchmarks" / "disturbance.py"
    spec = importlib.util.spec_from_file_location("benchmark_disturbance", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.per_step_loop


@pytest.mark.parametrize("profile, kw, scheme", SCHEMES)
def test_step_response_equals_its_per_step_loop(case118, profile, kw, scheme):
    """First-order nodes (central differences of the bitwise-equal states): bitwise. Inertial
    nodes: θ̈ from the imbalance the kernel evaluates (its sine, its summation order) instead
    of numpy's, so equal to 1e-12 of the largest |RoCoF| (the float32 rounding of |RoCoF| is
    6e-8 relative: most values are bitwise equal too)."""
    from gridnoise.dynamics._disturbance import _integrate

    make, bus = case118
    system = make(profile, **kw)
    old = _per_step_reference()(system, bus, 2.0, 10, 60, 0.005, scheme)
    new = _integrate(system, bus, 2.0, 10, 60, 0.005, scheme)
    fo, top = ~system.second_order, np.abs(old[0]).max()
    assert np.array_equal(new[0][:, fo], old[0][:, fo]) and np.array_equal(new[1][fo], old[1][fo])
    np.testing.assert_allclose(new[0], old[0], rtol=1e-6, atol=1e-12 * top)
    np.testing.assert_allclose(new[1], old[1], rtol=1e-12, atol=0)
    np.testing.assert_allclose(new[2], old[2], rtol=0, atol=1e-12 * top, equal_nan=True)
    res = step_response(
        system, bus, 2.0, at=0.05, duration=0.3, window=0.05, dt=0.005, scheme=scheme
    )
    assert res.max_rocof.shape == (5, system.n_nodes)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({}, "exactly one of steps and every"),
        ({"steps": [1], "every": 2}, "exactly one of steps and every"),
        ({"every": 0}, "every must be an integer >= 1"),
        ({"steps": [3, 2]}, "strictly increasing"),
        ({"steps": [0.5]}, "sequence of step indices"),
    ],
)
def test_saveat_refuses_bad_choices_of_steps(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SaveAt(**kwargs)


def test_steps_past_the_end_and_wrong_forcing_shapes_are_refused(case118):
    make, bus = case118
    system = make("homogeneous", m=1.0, d=0.5)
    n = system.n_nodes
    with pytest.raises(ValueError, match=r"steps must lie in 0..10, got 11"):
        integrate(system, np.zeros(n), dt=0.01, n_steps=10, saveat=SaveAt(steps=[11]))
    with pytest.raises(ValueError, match=r"forcing must have shape \(10, 1, 1\)"):
        integrate(system, np.zeros(n), dt=0.01, n_steps=10, sources=[bus], forcing=np.zeros(10))
    with pytest.raises(ValueError, match="starts must begin at 0"):
        PiecewiseForcing([1, 5], np.zeros((2, 1, 1)))
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        integrate(system, np.zeros(n), dt=0.0, n_steps=10)
    with pytest.raises(ValueError, match=r"delta must have shape \(N=118,\)"):
        integrate(system, np.zeros(n + 1), dt=0.01, n_steps=10)


def test_a_loss_of_synchrony_is_reported_with_its_step(case118):
    """A huge step loss pulls the bus out of synchrony: SimulationError with its time."""
    make, bus = case118
    system = make("homogeneous", m=1.0, d=0.5)
    with pytest.raises(SimulationError, match="loss of synchrony") as info:
        integrate(
            system,
            np.zeros(system.n_nodes),
            dt=0.005,
            n_steps=400,
            sources=[bus],
            forcing=PiecewiseForcing.step(0, [[0.0]], [[-500.0]]),
            saveat=SaveAt(every=1),
        )
    assert 0.0 < info.value.time < 2.0
