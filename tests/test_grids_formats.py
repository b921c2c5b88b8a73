"""``grid: {pandapower: net.json}`` and ``grid: {pypsa: network.nc}``: nets the tests build
read into the same DC model as the same grid from pandapower's case (MATPOWER case9): buses,
susceptances, injections, generators, ratings; usable in a sweep through the CLI; a file that
is missing or not a net is one line; a ``case`` or ``file`` config's fingerprint is unchanged
by the new keys."""

from __future__ import annotations

import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from gridnoise.cli import main
from gridnoise.config import parse_config
from gridnoise.grids import load_grid, prepare, source_kind
from gridnoise.grids._pandapower import grid_from_net
from gridnoise.grids._prepare import Preparation
from gridnoise.jobs import fingerprint


def _case9():
    import pandapower.networks as pn

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pn.case9()


@pytest.fixture(scope="module")
def reference():
    """case9 read from pandapower's own case, as the catalogue reads its cases."""
    grid, branches = grid_from_net(_case9(), "case9", {})
    return prepare(grid, branches, Preparation())


@pytest.fixture(scope="module")
def json_net(tmp_path_factory) -> Path:
    import pandapower as pp

    path = tmp_path_factory.mktemp("pp") / "case9.json"
    pp.to_json(_case9(), str(path))
    return path


def _pypsa_case9(path: Path) -> Path:
    """MATPOWER case9 built as a PyPSA network: the same buses, line reactances (ohm),
    generators (the reference one ``Slack``), loads and ratings, exported to netCDF."""
    pypsa = pytest.importorskip("pypsa")
    net = _case9()
    name = net.bus["name"].astype(int).astype(str)
    network = pypsa.Network()
    for b, row in net.bus.iterrows():
        network.add("Bus", name[b], v_nom=float(row.vn_kv))
    for k, row in net.line.iterrows():
        network.add(
            "Line",
            f"line{k}",
            bus0=name[row.from_bus],
            bus1=name[row.to_bus],
            x=float(row.x_ohm_per_km * row.length_km),
            r=float(row.r_ohm_per_km * row.length_km),
            s_nom=250.0,
        )
    for k, row in net.gen.iterrows():
        network.add("Generator", f"gen{k}", bus=name[row.bus], p_set=float(row.p_mw),
                    p_nom=float(row.max_p_mw), carrier="gas")  # fmt: skip
    for k, row in net.ext_grid.iterrows():
        network.add("Generator", f"slack{k}", bus=name[row.bus], p_set=0.0,
                    p_nom=float(row.max_p_mw), control="Slack", carrier="gas")  # fmt: skip
    for k, row in net.load.iterrows():
        network.add("Load", f"load{k}", bus=name[row.bus], p_set=float(row.p_mw))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        network.export_to_netcdf(str(path))
    return path


@pytest.fixture(scope="module")
def pypsa_net(tmp_path_factory) -> Path:
    return _pypsa_case9(tmp_path_factory.mktemp("pypsa") / "case9.nc")


def _same_dc_model(grid, reference) -> None:
    assert grid.n_buses == reference.n_buses == 9
    assert grid.bus_numbers.tolist() == reference.bus_numbers.tolist() == list(range(1, 10))
    np.testing.assert_array_equal(grid.edges, reference.edges)
    np.testing.assert_allclose(grid.susceptance, reference.susceptance, rtol=1e-12)
    np.testing.assert_allclose(grid.power, reference.power, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(grid.is_generator, reference.is_generator)
    np.testing.assert_allclose(grid.load_mw, reference.load_mw)


def test_a_pandapower_json_net_is_the_grid_of_the_same_case(json_net, reference):
    grid = load_grid(json_net)
    _same_dc_model(grid, reference)
    # MATPOWER case9: x(1-4) = 0.0576 pu -> b = 17.36 pu; loads 90, 100, 125 MW at 5, 7, 9
    assert grid.susceptance[0] == pytest.approx(1 / 0.0576)
    assert grid.load_mw[[4, 6, 8]].tolist() == [90.0, 100.0, 125.0]
    assert grid.metadata["source"] == f"pandapower net {json_net}"


def test_a_pypsa_network_is_the_grid_of_the_same_case(pypsa_net, reference):
    grid = load_grid(pypsa_net, kind="pypsa")
    _same_dc_model(grid, reference)
    assert np.allclose(grid.rating_mva, 250.0)  # s_nom of every line
    assert grid.metadata["bus_names"] == [str(b) for b in range(1, 10)]


def test_a_pypsa_wind_generator_is_an_inverter_renewable_bus(tmp_path, reference):
    pypsa = pytest.importorskip("pypsa")
    network = pypsa.Network(str(_pypsa_case9(tmp_path / "a.nc")))
    network.add("Generator", "wind", bus="5", p_set=10.0, p_nom=20.0, carrier="wind")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        network.export_to_netcdf(str(tmp_path / "b.nc"))
    grid = load_grid(tmp_path / "b.nc")
    assert grid.bus_numbers[grid.is_renewable].tolist() == [5]
    assert grid.bus_numbers[grid.is_inverter].tolist() == [5]
    assert grid.bus_numbers[grid.candidate_buses("renewables")].tolist() == [5]


CONFIG = textwrap.dedent("""\
    name: formats
    seed: 3
    grid: {GRID}
    inertia: [{profile: homogeneous, m: 1.0, d: 0.5}]
    noise: {model: levy, sigma: 0.05, skewness: 0.5, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [2], placements: 2, candidates: loads}
    simulation: false
    """)


def test_sweeps_on_a_pandapower_and_a_pypsa_net_give_the_same_theory(json_net, pypsa_net, tmp_path):
    stores = []
    for key, path in (("pandapower", json_net), ("pypsa", pypsa_net)):
        config = path.parent / f"{key}.yaml"
        config.write_text(CONFIG.replace("{GRID}", f"{{{key}: {path.name}}}"))
        store = tmp_path / f"{key}.zarr"
        argv = ["run", str(config), "-o", str(store), "--workers", "1", "--no-progress"]
        assert main(argv) == 0
        stores.append(xr.open_zarr(store).load())
    a, b = stores
    assert a.node.values.tolist() == b.node.values.tolist() == list(range(1, 10))
    assert (a.is_source.values == b.is_source.values).all()  # loads 5, 7, 9 on both
    assert set(a.node.values[a.is_source.values.any(axis=(0, 1))].tolist()) <= {5, 7, 9}
    np.testing.assert_allclose(a.theory_variance.values, b.theory_variance.values, rtol=1e-9)


@pytest.mark.parametrize(
    ("key", "name", "message"),
    [
        ("pandapower", "missing.json", "pandapower net {path!r} does not exist"),
        ("pandapower", "text.json", "pandapower net {path!r} is not a readable pandapower JSON"),
        ("pypsa", "missing.nc", "PyPSA network {path!r} does not exist"),
        ("pypsa", "text.nc", "PyPSA network {path!r} is not a readable PyPSA netCDF network"),
    ],
)
def test_a_net_that_is_missing_or_not_a_net_is_one_line(tmp_path, capsys, key, name, message):
    if key == "pypsa":
        pytest.importorskip("pypsa")
    (tmp_path / "text.json").write_text("not json")
    (tmp_path / "text.nc").write_text("not netcdf")
    config = tmp_path / "c.yaml"
    config.write_text(CONFIG.replace("{GRID}", f"{{{key}: {name}}}"))
    assert main(["config", str(config)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gridnoise: error: " + message.format(path=str(tmp_path / name)))
    assert len(err.strip().splitlines()) == 1


def test_the_grid_keys_are_exclusive_and_case_and_file_fingerprints_unchanged():
    text = CONFIG.replace("{GRID}", "{case: case118}")
    cfg = parse_config(text)
    assert cfg.grid.model_dump(mode="json") == {
        "case": "case118",
        "file": None,
        "kron": "negative",
        "merge_below": None,
    }
    assert fingerprint(cfg) == fingerprint(text)
    with pytest.raises(ValueError, match="grid: give exactly one of 'case'"):
        parse_config(CONFIG.replace("{GRID}", "{case: case118, pypsa: x.nc}"))
    assert source_kind("net.json") == "pandapower" and source_kind("x.nc") == "pypsa"


def test_gridnoise_grid_reads_a_pandapower_net_by_its_suffix(json_net, capsys):
    assert main(["grid", str(json_net)]) == 0
    out = capsys.readouterr().out
    assert "buses       9 raw -> 9 prepared" in out
