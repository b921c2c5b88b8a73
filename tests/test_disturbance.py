"""The step-disturbance job (paper Fig. 1): Newton's law at the first instant, a wave whose
arrival time grows with the distance from the lost plant, the sweep store and its report."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from gridnoise.cli import main
from gridnoise.disturbance import step_response
from gridnoise.dynamics import SwingSystem
from gridnoise.inertia import inertia_profile
from gridnoise.layout import bus_layout, spectral_layout
from gridnoise.network import nearest_source_distance

BUS = 69  # case118: a generator bus in the middle of the grid (m > 0 in both profiles)

CONFIG = textwrap.dedent(f"""\
    name: wave
    seed: 1
    grid: {{case: case118}}
    inertia:
      - {{profile: homogeneous, m: 1.0, d: 0.5}}
      - {{profile: realistic}}
    disturbance: {{bus: {BUS}, delta_p: 200.0, at: 0.05, window: 0.25, duration: 0.55, dt: 0.005}}
    """)


@pytest.fixture(scope="module")
def case118(shipped_grid, operating_point):
    return shipped_grid("case118"), operating_point("case118")


def _system(grid, op, profile, **kw):
    m, d = inertia_profile(grid, profile, **kw)
    return SwingSystem.from_grid(grid, op.theta, m, d)


@pytest.mark.parametrize(
    "profile, kw, scheme",
    [("homogeneous", {"m": 1.0, "d": 0.5}, "rk4"), ("realistic", {}, "ros34pw2")],
)
def test_rocof_at_the_disturbed_bus_is_newtons_law(case118, profile, kw, scheme):
    """At t = at+ the grid is still at the operating point with zero frequency deviation,
    so m θ'' = −ΔP at the disturbed bus and θ'' = 0 elsewhere (`eq:generators`)."""
    grid, op = case118
    system = _system(grid, op, profile, **kw)
    bus = int(grid.index_of([BUS])[0])
    dp = 2.0  # pu
    res = step_response(system, bus, dp, at=0.1, duration=0.3, window=0.1, dt=0.005, scheme=scheme)
    m = system.inertia[bus]
    assert m > 0
    assert res.rocof_at_step[bus] == pytest.approx(-dp / m, rel=1e-9)
    others = np.delete(res.rocof_at_step, bus)
    assert np.nanmax(np.abs(others)) < 1e-6 * dp / m  # the operating point balances the rest
    assert res.max_rocof[0, bus] == pytest.approx(dp / m, rel=1e-6)
    assert res.max_rocof.shape == (2, grid.n_buses)


def test_arrival_time_grows_with_hop_distance(case118):
    """Homogeneous inertia: a damped wave on the graph. Its front reaches a node at hop
    distance k later the larger k (discrete wave equation: the response at k hops starts as
    t^(2k)); node by node the rank correlation is strong, shell by shell it is monotone."""
    grid, op = case118
    system = _system(grid, op, "homogeneous", m=1.0, d=0.5)
    bus = int(grid.index_of([BUS])[0])
    res = step_response(system, bus, 2.0, at=0.0, duration=1.5, window=0.5, dt=0.005)
    hops = nearest_source_distance(grid.n_buses, grid.edges, np.array([bus]))
    t = res.arrival_time
    assert t[bus] == 0.0 and np.all(np.isfinite(t))
    shells = [np.mean(t[hops == k]) for k in range(1, 7)]
    assert np.all(np.diff(shells) > 0), shells
    assert stats.spearmanr(hops, t).statistic > 0.9


def test_times_must_be_whole_steps(case118):
    grid, op = case118
    system = _system(grid, op, "homogeneous", m=1.0, d=0.5)
    with pytest.raises(ValueError, match="window = 0.1234 s is not a whole number of steps"):
        step_response(system, 0, 1.0, at=0.0, duration=0.5, window=0.1234, dt=0.01)


def test_spectral_layout_of_a_ring_is_a_circle_and_cases_keep_their_coordinates(case118):
    xy = spectral_layout(40, [(i, (i + 1) % 40) for i in range(40)])
    r = np.hypot(*xy.T)
    assert np.ptp(r) < 1e-8 * r.mean()
    angle = np.unwrap(np.arctan2(xy[:, 1], xy[:, 0]))
    assert abs(abs(angle[-1] - angle[0]) - 2 * np.pi * 39 / 40) < 1e-6  # neighbours stay neighbours
    grid, _ = case118
    assert np.array_equal(bus_layout(grid), grid.coordinates)
    bare = grid.replace(coordinates=None)
    assert bus_layout(bare).shape == (grid.n_buses, 2)


def test_disturbance_sweep_store_and_report(tmp_path, capsys):
    cfg = tmp_path / "wave.yaml"
    cfg.write_text(CONFIG)
    store = tmp_path / "wave.zarr"
    rc = main(["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress"])
    assert rc == 0, capsys.readouterr().err
    ds = xr.open_zarr(store)
    assert list(ds.inertia.values) == ["homogeneous(m=1.0,d=0.5)", "realistic"]
    assert ds.max_rocof.dims == ("inertia", "window", "node")
    assert ds.max_rocof.attrs["units"] == "rad s-2"
    assert ds.window.values.tolist() == [0.0, 0.25]
    assert ds.arrival_time.dims == ("inertia", "node") and ds.arrival_time.attrs["units"] == "s"
    assert ds.attrs["delta_p_pu"] == pytest.approx(2.0)
    i = int(np.flatnonzero(ds.node.values == BUS)[0])
    hom = ds.sel(inertia="homogeneous(m=1.0,d=0.5)")
    assert float(hom.rocof_at_step[i]) == pytest.approx(-2.0)
    assert float(hom.max_rocof.isel(window=0)[i]) == pytest.approx(2.0)
    assert ds.distance.dims == ("node",) and ds.bus_x.dims == ("node",)  # stored once
    assert int(ds.distance[i]) == 0
    out = tmp_path / "report"
    assert main(["report", str(store), "-o", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "arrival_time.png",
        "rocof_maps_homogeneous_m_1.0_d_0.5.png",
        "rocof_maps_realistic.png",
        "summary.md",
    ]
    for n in names[:-1]:
        assert (out / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (out / "summary.md").read_text(encoding="utf-8")
    assert "200 MW = 2 pu (base 100 MVA) lost at bus 69" in text
    # the RoCoF in Hz/s, the field's unit: (d²θ/dt²)/2π, −2 rad/s² at the bus
    assert "| RoCoF at the bus at t = at⁺ (Hz/s) | largest RoCoF magnitude (Hz/s) |" in text
    assert "| homogeneous(m=1.0,d=0.5) | -0.318 |" in text
    from gridnoise.analysis import as_variables
    from gridnoise.figures import rocof_maps

    fig = rocof_maps(as_variables(ds.load()), "homogeneous(m=1.0,d=0.5)")
    (bar,) = [ax for ax in fig.get_axes() if ax.get_ylabel()]
    assert bar.get_ylabel().endswith("(Hz/s)")
    drawn = np.nanmax(fig.get_axes()[0].collections[1].get_array())
    assert drawn == pytest.approx(float(hom.max_rocof.isel(window=0).max()) / (2 * np.pi))


BAD = [
    (
        "noise with disturbance",
        CONFIG + "noise: {model: levy, sigma: 0.05, tau0: [1.0]}\n",
        "noise: not used with 'disturbance'",
    ),
    (
        "bus not in grid",
        CONFIG.replace(f"bus: {BUS}", "bus: 999"),
        "disturbance.bus: bus 999 is not in grid",
    ),
    (
        "step beyond RK4",
        CONFIG.replace("dt: 0.005", "dt: 0.5, scheme: rk4"),
        "disturbance.dt: 0.5 s exceeds",
    ),
    (
        "window not whole steps",
        CONFIG.replace("window: 0.25", "window: 0.2537"),
        "disturbance.window: window = 0.2537 s is not a whole number of steps",
    ),
    (
        "at after duration",
        CONFIG.replace("at: 0.05", "at: 2.0"),
        "'at' must be earlier than 'duration'",
    ),
    (
        "zero loss",
        CONFIG.replace("delta_p: 200.0", "delta_p: 0"),
        "delta_p: give a non-zero power loss",
    ),
    (
        "neither noise nor disturbance",
        CONFIG.split("disturbance:")[0],
        "noise: required key missing (or give 'disturbance' instead)",
    ),
]


@pytest.mark.parametrize("text, message", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_disturbance_configs_exit_2(tmp_path, capsys, text, message):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    rc = main(
        ["run", str(cfg), "-o", str(tmp_path / "out.zarr"), "--workers", "1", "--no-progress"]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("gridnoise: error: ")
    assert message in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]
