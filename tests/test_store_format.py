"""Stores behave in plain xarray: layout coordinates, fill values, failed jobs keep their
theory, theory-only stores, plain-str labels, JSON attributes, the ``_sweep`` group; masks
by ``done``, profile names that select, UDUNITS units, the NetCDF-4 export.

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
from cli_helpers import one_error_line

from gridnoise.cli import main
from sweep import open_store
from sweep._store import quiet_zarr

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
    one = ds.where(ds.done).sel(tau0=10.0, n_sources=1, placement=0)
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


def test_attrs_are_json_and_the_export_opens_in_xarray(six, tmp_path):
    ds = xr.open_zarr(six[0])
    json.dumps(dict(ds.attrs))
    assert json.loads(ds.attrs["versions"])["numpy"] == np.__version__
    assert main(["export", str(six[0]), str(tmp_path / "six.nc")]) == 0
    with xr.open_dataset(tmp_path / "six.nc") as back:
        np.testing.assert_array_equal(back.theory_variance.values, ds.theory_variance.values)
        assert back.inertia.values.tolist() == ds.inertia.values.tolist()
        assert back.done.dtype == bool and "error" in back.coords
        assert bool(back.where(back.done).skewness.isel(placement=[1, 2]).isnull().all())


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


# --- masks, short names, units, the export ---------------------------------------------------


def test_where_done_masks_a_store_with_failed_jobs(six):
    ds = xr.open_zarr(six[0])  # raised numpy's DTypePromotionError (the `error` strings)
    masked = ds.where(ds.done).sel(tau0=10.0, n_sources=1).compute()
    assert bool(masked.theory_variance.isel(placement=[1, 2]).isnull().all())
    assert bool(masked.theory_variance.isel(placement=0).notnull().all())
    assert masked.error.values[0, 1].startswith("SimulationError: loss of synchrony")
    kept = open_store(six[0]).where(open_store(six[0]).done, drop=True)
    assert kept.placement.values.tolist() == [0] and kept.sizes["inertia"] == 1
    assert bool(kept.skewness.notnull().all())


def test_profile_names_select_as_their_labels_do(six):
    ds = open_store(six[1])
    full = ds.sel(inertia="homogeneous(m=1.0,d=0.5)")
    xr.testing.assert_identical(ds.sel(inertia="homogeneous"), full)
    assert ds.sel(inertia="realistic").inertia.item() == "realistic"
    both = ds.sel(inertia=["realistic", "homogeneous"])
    assert both.inertia.values.tolist() == ["realistic", "homogeneous(m=1.0,d=0.5)"]
    np.testing.assert_array_equal(
        ds.theory_variance.sel(inertia="homogeneous").values, full.theory_variance.values
    )
    with pytest.raises(KeyError):
        ds.sel(inertia="kuramoto")
    with pytest.raises(KeyError):  # plain xarray knows the labels only
        xr.open_zarr(six[1]).sel(inertia="homogeneous")


def test_a_profile_name_of_two_entries_is_refused_with_their_labels(six):
    from sweep._labels import with_label_indexes

    twice = xr.open_zarr(six[1]).assign_coords(inertia_profile=("inertia", ["h", "h"]))
    ds = with_label_indexes(twice)  # what open_store does to a store with two entries of h
    with pytest.raises(KeyError, match=r"'h' names 2 entries of inertia \('homogeneous"):
        ds.sel(inertia="h")
    assert ds.isel(inertia=[1]).sel(inertia="h").inertia.item() == "realistic"


#: Physical dimensions a stored unit may have (besides none): time, rates, power.
_DIMENSIONS = ("s", "s-1", "s-2", "W")


def _udunits_problem(units: str) -> str | None:
    """Why ``units`` is not a UDUNITS-2 unit of a dimension the contract uses, or None."""
    import cf_units

    try:
        unit = cf_units.Unit(units)
    except ValueError as exc:
        return f"does not parse ({exc})"
    if unit.is_dimensionless() or any(unit.is_convertible(d) for d in _DIMENSIONS):
        return None
    return f"is {unit.definition!r}, no dimension of the contract (pu parses as a picodalton)"


def test_every_unit_of_the_contract_is_udunits():
    from gridnoise import contract

    units = {f"VARIABLES[{k}]": v.units for k, v in contract.VARIABLES.items()}
    units |= {f"COORDINATES[{k}]": v.units for k, v in contract.COORDINATES.items()}
    units |= {f"AXES[{k}]": u for k, (u, _) in contract.AXES.items()}
    units |= {
        "EXPLICIT_PLACEMENT": contract.EXPLICIT_PLACEMENT[0],
        "NODE_ATTRS": contract.NODE_ATTRS["units"],
        "DISTURBANCE_DISTANCE": contract.DISTURBANCE_DISTANCE.units,
    }
    bad = {k: (u, _udunits_problem(u)) for k, u in units.items() if u and _udunits_problem(u)}
    assert not bad


@pytest.fixture(scope="module")
def observed(tmp_path_factory):
    """A theory-only store with every optional group of variables that has units."""
    tmp = tmp_path_factory.mktemp("observed")
    cfg = tmp / "six.yaml"
    cfg.write_text(SIX)
    store = tmp / "observed.zarr"
    overrides = [
        "simulation=false",
        "observables=[angle, frequency, flow]",
        "theory={green_functions: true}",
        "report={map: true}",
    ]
    assert (
        main(["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress", *overrides])
        == 0
    )
    return store


def test_every_stored_unit_is_udunits_and_the_store_says_cf(six, observed):
    for store in (*six, observed):
        ds = xr.open_zarr(store)
        assert ds.attrs["Conventions"] == "CF-1.10"
        units = {k: v.attrs["units"] for k, v in ds.variables.items() if "units" in v.attrs}
        assert {"resistance_distance", "theory_variance"} <= set(units)
        bad = {k: (u, _udunits_problem(u)) for k, u in units.items() if _udunits_problem(u)}
        assert not bad, store.name
    ds = xr.open_zarr(observed)
    assert {"green_g1", "theory_flow_variance", "theory_frequency_upcrossings"} <= set(ds)
    assert ds.theory_frequency_variance.attrs["units"] == "Hz2"
    assert ds.theory_flow_variance.attrs["units"] == "1"  # pu²: per unit, dimensionless


def _netcdf_values(var) -> np.ndarray:
    var.set_auto_maskandscale(False)
    return np.asarray(var[...])


def test_export_reads_back_with_netcdf4_equal_to_the_store(six, observed, tmp_path):
    """Every array of the store, its dims, dtype, raw values and attributes, in the file as
    the netCDF-C library reads it; the store's attributes and run records too."""
    import netCDF4
    import zarr

    from sweep import read_runs

    for store in (six[0], observed):
        out = tmp_path / f"{store.stem}.nc"
        assert main(["export", str(store), str(out)]) == 0
        with quiet_zarr():
            root = zarr.open_group(str(store), mode="r")
        with netCDF4.Dataset(out) as nc:
            assert nc.data_model == "NETCDF4"
            arrays = dict(root.arrays())
            assert set(nc.variables) == set(arrays)
            for name, array in arrays.items():
                var, raw = nc.variables[name], array[...]
                assert var.dimensions == tuple(array.metadata.dimension_names), name
                got = _netcdf_values(var)
                if raw.dtype.kind in "TU":  # strings: NetCDF-4's variable-length str
                    assert got.tolist() == raw.tolist(), name
                    continue
                if raw.dtype == bool:  # NetCDF has no booleans: int8, marked for xarray
                    assert got.dtype == np.int8 and var.getncattr("dtype") == "bool", name
                    raw = raw.astype(np.int8)
                else:
                    assert got.dtype == raw.dtype, name
                np.testing.assert_array_equal(got, raw, err_msg=name)
                attrs = {
                    k: v for k, v in array.attrs.items() if k not in ("_FillValue", "coordinates")
                }
                assert {k: var.getncattr(k) for k in attrs} == attrs, name
            for key, value in root.attrs.items():  # `coordinates`: on the variables instead
                assert key == "coordinates" or nc.getncattr(key) == value, key
            assert json.loads(nc.groups["_sweep"].getncattr("runs")) == read_runs(store)


def test_export_keeps_64_bit_bus_numbers(six, tmp_path):
    import netCDF4

    from gridnoise.export import export_netcdf

    ds = open_store(six[1])
    big = ds.assign_coords(node=ds.node + 3_000_000_000)  # past 2**31: NetCDF-3 truncates
    export_netcdf(big, tmp_path / "big.nc")
    with netCDF4.Dataset(tmp_path / "big.nc") as nc:
        assert nc["node"].dtype == np.int64
        assert nc["node"][:].tolist() == big.node.values.tolist()


def test_export_refuses_user_mistakes_in_one_line(six, tmp_path, capsys):
    out = tmp_path / "six.nc"
    out.write_text("mine")
    assert main(["export", str(six[1]), str(out)]) == 2
    assert "exists: pass --overwrite" in one_error_line(capsys) and out.read_text() == "mine"
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "zarr.json").write_text(json.dumps({"attributes": {}}))
    assert main(["export", str(tmp_path / "plain"), str(tmp_path / "a.nc")]) == 2
    assert "not a sweep store" in one_error_line(capsys)
    assert main(["export", str(six[1]), str(tmp_path / "none" / "a.nc")]) == 2
    assert "does not exist" in one_error_line(capsys)
    assert main(["export", str(six[1]), "/sys/a.nc"]) == 2  # read-only, even for root
    assert "cannot write in /sys" in one_error_line(capsys)
    assert main(["export", str(six[1]), str(tmp_path)]) == 2
    assert "a folder is there" in one_error_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plain", "six.nc"]
    assert main(["export", str(six[1]), str(out), "--overwrite"]) == 0
    assert out.read_bytes()[:4] == b"\x89HDF"  # NetCDF-4 is HDF5


def test_an_export_that_fails_writing_leaves_nothing(six, tmp_path, capsys, monkeypatch):
    def full_disk(self, path, *args, **kwargs):
        Path(path).write_bytes(b"\x89HDF partial")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full_disk)
    assert main(["export", str(six[1]), str(tmp_path / "six.nc")]) == 2
    assert "No space left on device" in one_error_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_contract_and_export_doctests():
    import doctest

    from gridnoise import contract, export

    for module in (contract, export):
        result = doctest.testmod(module)
        assert result.attempted > 0 and result.failed == 0, module.__name__
