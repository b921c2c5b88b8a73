"""The per-job step rule gives whole steps; the relaxation time has no cancellation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_dynamics_system import ring_system

from gridnoise.dynamics import accuracy_timestep, simulate, slowest_relaxation, whole_step
from gridnoise.noise import LevyNoise


def _steps(span: float, dt: float) -> float:
    return abs(span / dt - round(span / dt))


@settings(derandomize=True, max_examples=200, deadline=None)
@given(
    dt=st.floats(1e-4, 0.05),
    duration=st.integers(1, 20_000),
    burn=st.integers(0, 999),
    digits=st.integers(0, 3),
)
def test_whole_step_divides_every_span_and_shortens_the_step_at_most_twofold(
    dt, duration, burn, digits
):
    # decimal spans as a user writes them (e.g. 250.0, 20.5, 0.125 s)
    duration, burn = duration / 10**digits, min(burn / 10**digits, duration / 2)
    step = whole_step(dt, duration, burn)
    assert step <= dt * (1 + 1e-12)
    assert _steps(duration, step) < 1e-6 * max(1.0, duration / step)
    assert _steps(burn, step) < 1e-6 * max(1.0, burn / step)
    base = math.gcd(round(duration * 10**digits), round(burn * 10**digits)) / 10**digits
    if base >= dt:
        assert step > dt / 2


def test_a_rule_step_that_does_not_divide_the_run_is_shortened_not_refused():
    # tau0 = 0.07 s: the accuracy rule's step tau0/20 = 0.0035 s leaves 20 s = 5714.3 steps;
    # the run takes the largest step below it that divides 20 s and 5 s (5 s / 1429)
    system = ring_system(n=5, b=2.0, m=1.0, d=0.5)
    noise = LevyNoise(sigma=0.02, skewness=0.0, kurtosis=0.0, tau0=0.07)
    rule = accuracy_timestep(system, 0.07)
    assert rule == pytest.approx(0.0035)
    res = simulate(system, noise, [0], duration=20.0, burn_in=5.0, realisations=2, seed=1)
    assert res.dt == pytest.approx(5.0 / 1429, rel=1e-12)
    assert res.dt <= rule


def test_slowest_relaxation_of_a_nearly_first_order_heavily_damped_grid_is_finite():
    # m = 1e-9, d = 1e9: the slow root 2 lambda2 / (d + sqrt(d^2 - 4 m lambda2)) ~ lambda2/d;
    # the textbook (d - sqrt(...)) / 2m cancels to 0 (ZeroDivisionError before)
    system = ring_system(n=5, b=2.0, m=1e-9, d=1e9)
    lam2 = np.linalg.eigvalsh(system.laplacian.toarray())[1]
    assert slowest_relaxation(system) == pytest.approx(1e9 / lam2, rel=1e-9)
