"""Stores behave in plain xarray: layout coordinates, fill values, failed jobs keep their
theory, theory-only stores, plain-str labels, JSON attributes, the ``_sweep`` group.

One real sweep on the hand-written six-bus case: σ = 4 pu at τ0 = 10 s loses synchrony
from buses 4 and 6 (placements 1, 2) but not from bus 1 (placement 0).
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from gridnoise.cli import main

DATA = Path(__file__).parent / "data"

SIX = textwrap.dedent(f"""\
    name: six
    seed: 3
    grid: {{file: {DATA / "case6_balanced.m"}}}
    inertia:
      - {{profile: homogeneous, m: 1.0, d: 0.5}}
      - {{profile: realistic}}
    noise: {{model: levy, sigma: 4.0, skewness: 0.0, kurtosis: 1.0, tau0: [10.0]}}
    sources: {{nodes: [[1], [4], [6]]}}
    simulation: {{dt: 0.01, duration: 20.0, burn_in: 2.0, realisations: 4}}
    """)
HOPS = {1: [0, 1, 2, 1, 2, 3], 4: [1, 2, 3, 0, 1, 2], 6: [3, 2, 1, 2, 1, 0]}  # by hand


@pytest.fixture(scope="module")
def six(tmp_path_factory):
    """``(store, theory_only_store)`` of the six-bus config."""
    tmp = tmp_path_factory.mktemp("six")
    cfg = tmp / "six.yaml"
    cfg.write_text(SIX)
    stores = tmp / "six.zarr", tmp / "six-theory.zarr"
    assert (
        main(
            [
                "run",
                str(cfg),
                "-o",
                str(stores[0]),
                "--workers",
                "1",
                "--no-progress",
                "inertia=[{profile: homogeneous, m: 1.0, d: 0.5}]",
            ]
        )
        == 1
    )  # jobs failed
    assert (
        main(
            [
                "run",
                str(cfg),
                "-o",
                str(stores[1]),
                "--workers",
                "1",
                "--no-progress",
                "simulation=false",
            ]
        )
        == 0
    )
    return stores


def test_failed_jobs_keep_theory_and_placement_and_name_buses(six):
    ds = xr.open_zarr(six[0]).isel(inertia=0, tau0=0, n_sources=0).compute()
    assert ds.failed.values.tolist() == [False, True, True]
    assert bool(ds.theory_variance.notnull().all()) and bool(
        ds.participation_number.notnull().all()
    )
    assert bool(ds.skewness.isel(placement=[1, 2]).isnull().all())
    assert ds.distance.values.tolist() == [HOPS[1], HOPS[4], HOPS[6]]
    assert ds.node.values[ds.is_source.values.argmax(axis=1)].tolist() == [1, 4, 6]
    error = str(ds.error.values[1])
    assert error.startswith("SimulationError: loss of synchrony")
    assert "'sources': [4]" in error  # the case's bus number, not the index 3
    assert "the noise itself drives the grid out of synchrony" in error
    assert "safe dt" not in error  # dt = 0.01 s is far inside RK4's limit (0.53 s)


def test_placement_variables_are_coordinates_that_survive_masking(six):
    """The README's advice, then a groupby by hops (raised IndexError before)."""
    ds = xr.open_zarr(six[0])
    assert {"is_source", "distance", "resistance_distance"} <= set(ds.coords)
    one = ds.drop_vars("error").where(ds.done).sel(tau0=10.0, n_sources=1, placement=0)
    assert one.distance.dims == ("node",)
    by_hops = one.theory_variance.groupby(one.distance.compute()).mean()
    assert by_hops.distance.values.tolist() == [0, 1, 2, 3]


def test_integer_variables_have_a_real_fill_value(six):
    import zarr

    assert zarr.open_array(str(six[0] / "distance")).fill_value == -1
    assert xr.open_zarr(six[0]).distance.encoding["_FillValue"] == -1


def test_labels_read_back_as_plain_str_with_profile_and_units(six):
    ds = xr.open_zarr(six[1])
    assert ds.inertia.values.astype(str).tolist() == ["homogeneous(m=1.0,d=0.5)", "realistic"]
    assert ds.sel(inertia="realistic").inertia_profile.values.item() == "realistic"
    real = ds.theory_variance.where(ds.inertia_profile == "realistic")
    assert bool(real.sel(inertia="homogeneous(m=1.0,d=0.5)").isnull().all())
    assert bool(real.sel(inertia="realistic").notnull().all())
    kept = ds.isel(inertia=(ds.inertia_profile == "realistic").values)
    assert kept.inertia.values.tolist() == ["realistic"]
    by_profile = ds.set_xindex("inertia_profile").sel(inertia_profile="homogeneous")
    assert by_profile.inertia.values.item() == "homogeneous(m=1.0,d=0.5)"
    for axis in ("inertia", "n_sources", "placement"):
        assert ds[axis].attrs["units"] == "1"
    assert ds.tau0.attrs["units"] == "s"


def test_theory_only_store_has_no_simulation_variables(six):
    ds = xr.open_zarr(six[1])
    assert not {
        "mean",
        "variance",
        "skewness",
        "kurtosis",
        "variance_stderr",
        "noise_skewness",
    } & set(ds.variables)
    assert bool(ds.done.all()) and bool(ds.theory_kurtosis.notnull().all())


def test_attrs_are_json_and_the_store_goes_to_netcdf(six, tmp_path):
    ds = xr.open_zarr(six[0])
    json.dumps(dict(ds.attrs))
    assert json.loads(ds.attrs["versions"])["numpy"] == np.__version__
    ds.to_netcdf(tmp_path / "six.nc")
    back = xr.open_dataset(tmp_path / "six.nc")
    np.testing.assert_array_equal(back.theory_variance.values, ds.theory_variance.values)
    assert back.inertia.values.tolist() == ds.inertia.values.tolist()


def test_run_records_open_with_plain_open_zarr(six):
    runs = xr.open_zarr(six[0], group="_sweep").attrs["runs"]
    assert [r["status"] for r in runs] == ["finished"]
    assert runs[-1]["failed_in_store"] == 2


def test_stores_of_the_old_layout_still_analyse():
    """Before the layout coordinates: placement variables were data variables and there was
    no inertia_profile; the analyses read both layouts alike."""
    from gridnoise.analysis import berry_esseen, distance_decay, synthetic_dataset

    ds = synthetic_dataset(seed=2)
    old = ds.reset_coords(["is_source", "distance", "resistance_distance"]).drop_vars(
        "inertia_profile"
    )
    for analysis in (distance_decay, berry_esseen):
        new_result = analysis(ds)
        assert new_result.inertia_profile.values.tolist() == ["homogeneous", "realistic"]
        xr.testing.assert_allclose(analysis(old), new_result.drop_vars("inertia_profile"))
