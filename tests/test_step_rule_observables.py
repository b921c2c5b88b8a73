"""The step rule resolves the local oscillations when frequency or flow statistics are
requested (issue 12); angle-only jobs keep their step; a given coarser dt is warned about."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from test_cli import GOOD  # a small valid sweep on case118

from gridnoise.cli import main
from gridnoise.dynamics import (
    Scheme,
    SwingSystem,
    accuracy_timestep,
    choose_scheme,
    default_timestep,
    oscillation_timestep,
    shortest_oscillation,
)
from gridnoise.inertia import inertia_profile


@pytest.fixture(scope="module")
def case118_systems(shipped_grid, operating_point):
    grid, op = shipped_grid("case118"), operating_point("case118")
    out = {}
    for profile, kw in (("realistic", {}), ("homogeneous", {"m": 1.0, "d": 0.5})):
        m, d = inertia_profile(grid, profile, **kw)
        out[profile] = SwingSystem.from_grid(grid, op.theta, m, d)
    return out


@pytest.mark.parametrize("profile", ["realistic", "homogeneous"])
@pytest.mark.parametrize("tau0", [None, 0.2, 1.0])
def test_angle_only_jobs_keep_the_accuracy_step_and_scheme(case118_systems, profile, tau0):
    system = case118_systems[profile]
    before = choose_scheme(system, None, tau0=tau0)
    assert choose_scheme(system, None, tau0=tau0, observables=["angle"]) == before
    assert before[1] == accuracy_timestep(system, tau0)
    for scheme in ("rk4", "ros34pw2"):
        assert default_timestep(
            system, scheme, tau0=tau0, observables=("angle",)
        ) == default_timestep(system, scheme, tau0=tau0)


@pytest.mark.parametrize("observables", [["frequency"], ["angle", "flow"]])
def test_frequency_rule_resolves_the_fast_local_oscillations_of_realistic_case118(
    case118_systems, observables
):
    system = case118_systems["realistic"]
    period = shortest_oscillation(system)
    assert 0.04 < period < 0.05  # bus 116: m = 0.027 pu s^2 behind kappa = 494 pu
    scheme, dt = choose_scheme(system, None, tau0=0.2, observables=observables)
    assert scheme is Scheme.ROS34PW2
    assert dt == pytest.approx(period / 32) == oscillation_timestep(system, scheme)
    assert dt < accuracy_timestep(system, 0.2) / 6
    # a given step stays as given
    assert choose_scheme(system, 0.01, tau0=0.2, observables=observables)[1] == 0.01


def test_frequency_rule_leaves_homogeneous_case118_at_the_accuracy_step(case118_systems):
    # T_min = 0.26 s: 4 RK4 steps per period (65 ms) are coarser than the angles' 10 ms
    system = case118_systems["homogeneous"]
    assert shortest_oscillation(system) / 4 > 0.01
    for tau0 in (0.2, 1.0):
        assert choose_scheme(system, None, tau0=tau0, observables=["frequency", "flow"]) == (
            Scheme.RK4,
            accuracy_timestep(system, tau0),
        )


def _config(tmp_path, inertia: str, observables: str, dt: str = "dt: 0.01, ") -> str:
    text = GOOD.replace("- {profile: homogeneous, m: 1.0, d: 0.5}", inertia)
    text = text.replace("dt: 0.01, ", dt) + f"observables: {observables}\n"
    path = tmp_path / "c.yaml"
    path.write_text(text)
    return str(path)


def _warnings(caplog):
    return [
        r.getMessage()
        for r in caplog.records
        if r.levelno == logging.WARNING and "oscillation" in r.getMessage()
    ]


def test_a_given_dt_that_under_resolves_the_oscillations_is_warned_about_once(
    tmp_path, caplog, capsys
):
    inertia = "- {profile: realistic}\n  - {profile: homogeneous, m: 1.0, d: 0.5}"
    path = _config(tmp_path, inertia, "[angle, frequency, flow]")
    with caplog.at_level(logging.WARNING):
        assert main(["config", path]) == 0
    capsys.readouterr()
    (line,) = _warnings(caplog)
    assert "\n" not in line
    assert "simulation.dt = 0.01 s" in line
    assert "period 0.0461 s" in line and "'realistic'" in line
    assert "simulation.dt <= 0.00144 s" in line


@pytest.mark.parametrize(
    ("inertia", "observables", "dt"),
    [
        ("- {profile: realistic}", "[angle]", "dt: 0.01, "),  # angles only
        ("- {profile: homogeneous, m: 1.0, d: 0.5}", "[angle, frequency, flow]", "dt: 0.01, "),
        ("- {profile: realistic}", "[angle, frequency]", "dt: 0.00125, "),  # fine enough
        ("- {profile: realistic}", "[angle, frequency]", ""),  # the rule per job
    ],
)
def test_no_oscillation_warning_where_the_step_resolves_them_or_none_are_asked_for(
    tmp_path, caplog, capsys, inertia, observables, dt
):
    path = _config(tmp_path, inertia, observables, dt)
    with caplog.at_level(logging.WARNING):
        assert main(["config", path]) == 0
    capsys.readouterr()
    assert _warnings(caplog) == []


def test_the_frequency_step_is_finite_without_second_order_nodes():
    from test_dynamics_system import ring_system

    system = ring_system(n=5, b=2.0, m=0.0, d=0.5)
    assert shortest_oscillation(system) == np.inf
    assert choose_scheme(system, None, tau0=1.0, observables=["frequency"]) == choose_scheme(
        system, None, tau0=1.0
    )


def test_gridnoise_run_warns_once_about_a_given_dt_that_under_resolves_the_oscillations(
    tmp_path, caplog, capsys
):
    # case5_rated realistic: T_min = 0.206 s, 32 ROS34PW2 steps = 6.4 ms < the given 10 ms
    from test_observables_job import OBSERVED

    path = tmp_path / "c.yaml"
    path.write_text(OBSERVED)
    with caplog.at_level(logging.WARNING):
        rc = main(
            ["run", str(path), "-o", str(tmp_path / "out.zarr"), "--workers", "1", "--no-progress"]
        )
    capsys.readouterr()
    assert rc == 0
    (line,) = _warnings(caplog)
    assert "simulation.dt = 0.01 s" in line and "period 0.206 s" in line
    assert "simulation.dt <= 0.00643 s" in line
