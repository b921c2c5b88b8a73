"""Frequency and flow observables in a sweep's store (issue 12), driven through the CLI."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from gridnoise.analysis import flow_distance_decay, most_non_gaussian
from gridnoise.cli import main
from gridnoise.config import parse_config

DATA = Path(__file__).parent / "data"

BASE = textwrap.dedent(f"""\
    name: obstest
    seed: 7
    grid: {{file: {DATA / "case5_rated.m"}}}
    inertia:
      - {{profile: realistic}}
    noise: {{model: levy, sigma: 0.05, skewness: 1.0, kurtosis: 3.0, tau0: [0.5]}}
    sources: {{n_sources: [1], placements: 1, candidates: generators}}
    simulation: {{dt: 0.01, duration: 20.0, burn_in: 5.0, realisations: 4}}
    """)
OBSERVED = BASE + (
    "observables: [angle, frequency, flow]\nthresholds: {frequency: 0.002, "
    "loading: 0.5}\nreport: {map: true}\n"
)

CONTRACT_NODE = [
    f"{p}frequency_{s}" for p in ("", "theory_") for s in ("variance", "skewness", "kurtosis")
] + [
    "frequency_mean",
    "frequency_mean_stderr",
    "frequency_variance_stderr",
    "frequency_skewness_stderr",
    "frequency_kurtosis_stderr",
    "frequency_exceedance",
    "frequency_exceedance_stderr",
    "frequency_upcrossings",
    "frequency_upcrossings_stderr",
    "theory_frequency_exceedance",
    "theory_frequency_upcrossings",
]
CONTRACT_LINE = [c.replace("frequency", "flow") for c in CONTRACT_NODE[:6]] + [
    "flow_mean",
    "flow_mean_stderr",
    "flow_variance_stderr",
    "flow_skewness_stderr",
    "flow_kurtosis_stderr",
    "loading_exceedance",
    "loading_exceedance_stderr",
]


def _run(tmp_path, capsys, text):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    rc = main(
        ["run", str(cfg), "-o", str(tmp_path / "out.zarr"), "--workers", "1", "--no-progress"]
    )
    return rc, capsys.readouterr()


def test_default_observables_leave_the_config_dump_and_template_as_today():
    from gridnoise.job import context, job_template, store_attrs

    cfg = parse_config(BASE)
    dump = cfg.model_dump(mode="json")
    assert not {"observables", "thresholds", "angle_reference"} & dump.keys()
    spelt = parse_config(BASE + "observables: [angle]\nangle_reference: mean\n")
    assert spelt.model_dump(mode="json") == dump  # the same fingerprint
    ctx = context(BASE)
    template = job_template(cfg, ctx)
    assert "line" not in template.dims
    assert not [v for v in template.data_vars if "frequency" in v or "flow" in v]
    assert "from_bus" not in store_attrs(cfg, ctx)["coordinates"]


def test_a_sweep_with_frequency_and_flow_writes_every_contract_variable(tmp_path, capsys):
    rc, out = _run(tmp_path, capsys, OBSERVED)
    assert rc == 0, out.err
    ds = xr.open_zarr(tmp_path / "out.zarr")
    for name in CONTRACT_NODE:
        assert ds[name].dims[-1] == "node", name
    for name in CONTRACT_LINE:
        assert ds[name].dims[-1] == "line", name
    assert {"from_bus", "to_bus", "rating"} <= set(ds.coords)
    assert ds.rating.attrs["units"] == "MVA" and ds.frequency_variance.attrs["units"] == "Hz2"
    one = ds.isel(inertia=0, tau0=0, n_sources=0, placement=0).compute()
    rated = np.isfinite(one.rating.values)
    assert rated.any() and not rated.all()
    assert np.all(np.isnan(one.loading_exceedance.values[~rated]))
    assert np.all(np.isfinite(one.loading_exceedance.values[rated]))
    for name in (
        "frequency_variance",
        "theory_frequency_variance",
        "flow_variance",
        "theory_flow_variance",
        "theory_frequency_exceedance",
        "frequency_exceedance",
    ):
        assert np.all(np.isfinite(one[name].values)), name
    assert "Edgeworth" in ds.theory_frequency_exceedance.attrs["long_name"]
    assert "Rice" in ds.theory_frequency_upcrossings.attrs["long_name"]
    # the simulated flow variance is that of the theory within a few standard errors
    z = (one.flow_variance - one.theory_flow_variance) / one.flow_variance_stderr
    assert abs(float(np.median(z))) < 4
    # the analyses and the report read it
    top = most_non_gaussian(ds, "flow", "skewness", top=3)
    expected = np.sort(np.abs(one.flow_skewness.values))[::-1][:3]
    np.testing.assert_allclose(top.score.values, expected)
    assert set(zip(top.from_bus.values, top.to_bus.values, strict=True)) <= set(
        zip(ds.from_bus.values, ds.to_bus.values, strict=True)
    )
    decay = flow_distance_decay(ds)
    assert int(decay["count"].sum()) == ds.sizes["line"]
    assert main(["report", str(tmp_path / "out.zarr"), "-o", str(tmp_path / "rep")]) == 0
    names = {p.name for p in (tmp_path / "rep").iterdir()}
    assert {"flow_map_realistic.png", "frequency_exceedance_realistic.png"} <= names, names


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            "observables: [angle, voltage]\n",
            "observables.1: Input should be 'angle', 'frequency' or 'flow'",
        ),
        ("observables: [frequency]\n", "observables: must include 'angle'"),
        ("thresholds: {frequency: 0}\n", "thresholds.frequency: Input should be greater than 0"),
        ("thresholds: {voltage: 1}\n", "thresholds.voltage: unknown key"),
        ("angle_reference: median\n", "angle_reference: Input should be 'mean' or 'inertia'"),
    ],
)
def test_an_observable_key_mistake_is_one_line_exit_2_and_writes_nothing(
    tmp_path, capsys, extra, message
):
    rc, out = _run(tmp_path, capsys, BASE + extra)
    assert rc == 2
    assert out.err.count("\n") == 1 and message in out.err, out.err
    assert out.err.startswith("gridnoise: error: ")
    assert not (tmp_path / "out.zarr").exists()
