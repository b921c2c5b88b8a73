"""Tests of gridnoise.inertia: values and units of each named profile, and its errors.

The fixture is a 6-bus stand-in with the grid loaders' fields: two synchronous
generators (100 and 300 MVA), one unrated generator bus, one inverter bus and loads,
on a 100 MVA base at 50 Hz (omega_0 = 100 pi rad/s).
"""

import math
import re
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np
import pytest

from gridnoise.inertia import (
    InertiaFileError,
    InertiaProfile,
    file,
    homogeneous,
    inertia_profile,
    kuramoto,
    low_inertia,
    low_inertia_buses,
    realistic,
)

OMEGA0 = 2 * math.pi * 50.0


@dataclass(frozen=True)
class StandInGrid:
    n_buses: int
    bus_numbers: np.ndarray
    is_generator: np.ndarray
    gen_rating_mva: np.ndarray
    is_inverter: np.ndarray
    base_mva: float
    frequency_hz: float


@pytest.fixture
def grid():
    return StandInGrid(
        n_buses=6,
        bus_numbers=np.array([10, 20, 30, 40, 50, 60]),
        is_generator=np.array([True, False, True, False, False, True]),
        gen_rating_mva=np.array([100.0, 0.0, 300.0, 0.0, 0.0, 0.0]),
        is_inverter=np.array([False, False, False, True, False, False]),
        base_mva=100.0,
        frequency_hz=50.0,
    )


def many_generators(n, seed=0):
    rating = np.random.default_rng(seed).uniform(50, 1000, n)
    return StandInGrid(
        n_buses=n,
        bus_numbers=np.arange(1, n + 1),
        is_generator=np.ones(n, dtype=bool),
        gen_rating_mva=rating,
        is_inverter=np.zeros(n, dtype=bool),
        base_mva=100.0,
        frequency_hz=60.0,
    )


# ---------------------------------------------------------------- simple profiles


def test_homogeneous_gives_every_bus_the_same_values_loads_included(grid):
    m, d = homogeneous(grid, m=0.2, d=0.05)
    np.testing.assert_array_equal(m, np.full(6, 0.2))
    np.testing.assert_array_equal(d, np.full(6, 0.05))
    m, d = homogeneous(grid)
    assert m[1] == 1.0 and d[1] == 0.5


@pytest.mark.parametrize(
    ("params", "name"),
    [
        ({"m": -1.0}, "m"),
        ({"d": 0.0}, "d"),
        ({"d": "x"}, "d"),
        ({"d": 1e300}, "d"),
        ({"m": 1e13}, "m"),
    ],
)
def test_homogeneous_rejects_bad_values_by_name(grid, params, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        homogeneous(grid, **params)


def test_kuramoto_is_first_order_with_unit_damping(grid):
    m, d = kuramoto(grid)
    np.testing.assert_array_equal(m, 0.0)
    np.testing.assert_array_equal(d, 1.0)


# ---------------------------------------------------------------------- realistic


def test_realistic_inertia_is_2HS_over_omega0_Sbase_in_pu_s2(grid):
    """A 100 MVA machine with H = 5 s on a 100 MVA, 50 Hz base: m = 10 / (100 pi) pu s^2."""
    m, d = realistic(grid, H=5.0, gamma=0.3, load_damping=1.5, damping_floor=0.1)
    np.testing.assert_allclose(m[0], 2 * 5.0 * 100.0 / (OMEGA0 * 100.0), rtol=1e-14)
    np.testing.assert_allclose(m[0], 0.0318309886, rtol=1e-9)
    np.testing.assert_allclose(m[2], 3 * m[0], rtol=1e-14)
    # the unrated generator, the inverter and the loads have no inertia
    np.testing.assert_array_equal(m[[1, 3, 4, 5]], 0.0)
    # stored energy: (1/2) M omega_0 = H S_n in MW s, with M = m S_base in MW s^2
    np.testing.assert_allclose(0.5 * m[2] * 100.0 * OMEGA0, 5.0 * 300.0, rtol=1e-14)


def test_realistic_damping_has_constant_ratio_on_generators_and_a_floor_elsewhere(grid):
    """Without primary control (``droop=0``: the profile before issue #13)."""
    gamma, floor = 0.3, 0.1
    m, d = realistic(grid, gamma=gamma, damping_floor=floor, droop=0)
    d_floor = floor * np.median(gamma * m[[0, 2]])
    np.testing.assert_allclose(d[[1, 3, 4, 5]], d_floor, rtol=1e-14)
    np.testing.assert_allclose(d[[0, 2]], gamma * m[[0, 2]] + d_floor, rtol=1e-14)
    assert np.all(d > 0)
    assert d[[1, 3, 4, 5]].max() < 0.2 * d[[0, 2]].min(), "loads damp much less than generators"


def test_realistic_load_damping_is_DL_times_load_over_omega0_Sbase(grid):
    load = np.array([0.0, 500.0, 0.0, 0.0, -20.0, 0.0])
    m, d = realistic(grid, load_mw=load, load_damping=2.0)
    base = realistic(grid)[1]
    np.testing.assert_allclose(d[1], 2.0 * 500.0 / (OMEGA0 * 100.0), rtol=1e-14)
    assert d[1] > base[1]
    # negative load (net injection) gets only the floor
    assert d[4] == base[4]
    # a load_mw field of the grid is used when no argument is given
    with_field = SimpleNamespace(**vars(grid), load_mw=load)
    np.testing.assert_array_equal(realistic(with_field, load_damping=2.0)[1], d)


def test_realistic_inertia_constant_range_follows_rating_rank():
    g = many_generators(5)
    m, _ = realistic(g, H=(2.0, 9.0))
    h = m * (2 * math.pi * 60.0) * g.base_mva / (2 * g.gen_rating_mva)
    order = np.argsort(g.gen_rating_mva)
    np.testing.assert_allclose(h[order], [2.0, 3.75, 5.5, 7.25, 9.0], rtol=1e-14)
    per_bus = np.array([2.0, 3.0, 4.0, 5.0, 6.0])
    m2, _ = realistic(g, H=per_bus)
    np.testing.assert_allclose(
        m2, 2 * per_bus * g.gen_rating_mva / (2 * math.pi * 60 * 100), rtol=1e-14
    )


def test_realistic_is_deterministic(grid):
    first, second = realistic(grid, H=[2, 9]), realistic(grid, H=[2, 9])
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])


@pytest.mark.parametrize(
    ("params", "name"),
    [
        ({"H": 0.0}, "H"),
        ({"H": (5.0, 2.0)}, "H"),
        ({"H": np.ones(3)}, "H"),
        ({"gamma": -0.1}, "gamma"),
        ({"load_damping": -1.0}, "load_damping"),
        ({"damping_floor": 0.0}, "damping_floor"),
        ({"load_mw": np.ones(2)}, "load_mw"),
    ],
)
def test_realistic_rejects_bad_parameters_by_name(grid, params, name):
    with pytest.raises(ValueError, match=name):
        realistic(grid, **params)


def test_realistic_needs_a_rated_synchronous_generator(grid):
    no_gen = replace(grid, gen_rating_mva=np.zeros(6))
    with pytest.raises(ValueError, match="no synchronous generator"):
        realistic(no_gen)


# -------------------------------------------------------------------- low inertia


def test_low_inertia_converts_the_requested_fraction_reproducibly():
    g = many_generators(40)
    mask = low_inertia_buses(g, 0.25, seed=3)
    assert mask.sum() == 10
    np.testing.assert_array_equal(mask, low_inertia_buses(g, 0.25, seed=3))
    assert not np.array_equal(mask, low_inertia_buses(g, 0.25, seed=4))
    largest = low_inertia_buses(g, 0.25, selection="largest")
    assert g.gen_rating_mva[largest].min() > g.gen_rating_mva[~largest].max()
    assert low_inertia_buses(g, 0.0).sum() == 0 and low_inertia_buses(g, 1.0).all()


def test_low_inertia_removes_inertia_and_uses_droop_damping():
    """Machines without primary control (``droop=0``), so d0 - gamma m0 is the load part."""
    g = many_generators(20)
    m0, d0 = realistic(g, droop=0)
    m, d = low_inertia(g, 0.5, seed=1, inverter_droop=0.05, droop=0)
    mask = low_inertia_buses(g, 0.5, seed=1)
    np.testing.assert_array_equal(m[mask], 0.0)
    np.testing.assert_array_equal(m[~mask], m0[~mask])
    np.testing.assert_array_equal(d[~mask], d0[~mask])
    load_part = d0 - 0.3 * m0
    droop = g.gen_rating_mva / (0.05 * 2 * math.pi * 60.0 * 100.0)
    np.testing.assert_allclose(d[mask], droop[mask] + load_part[mask], rtol=1e-13)
    # without droop the machine damping is kept: only inertia is lost
    m_keep, d_keep = low_inertia(g, 0.5, seed=1, inverter_droop=None, droop=0)
    np.testing.assert_array_equal(m_keep, m)
    np.testing.assert_allclose(d_keep, d0, rtol=1e-15)


def test_realistic_primary_control_adds_S_over_R_omega0_Sbase_to_the_machines(grid):
    """Hand computation on the stand-in: 100 and 300 MVA machines, 100 MVA base, 50 Hz."""
    m, d = realistic(grid, gamma=0.3, damping_floor=0.1, droop=0.04)
    m0, d0 = realistic(grid, gamma=0.3, damping_floor=0.1, droop=0)
    np.testing.assert_array_equal(m, m0)
    # 1/R = 25 pu power per pu frequency on the machine rating: 25 S_n / (omega_0 S_base)
    expected = np.array([25 * 100 / (OMEGA0 * 100), 0, 25 * 300 / (OMEGA0 * 100), 0, 0, 0])
    np.testing.assert_allclose(d - d0, expected, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(d[0] - d0[0], 0.0795774715, rtol=1e-9)
    # the load buses (floor included) do not change with primary control
    np.testing.assert_array_equal(d[[1, 3, 4, 5]], d0[[1, 3, 4, 5]])


def test_realistic_default_is_five_percent_droop_and_zero_is_none(grid):
    np.testing.assert_array_equal(realistic(grid)[1], realistic(grid, droop=0.05)[1])
    # droop=0 is the profile before primary control: gamma m + the floor on machines
    m, d = realistic(grid, droop=0)
    floor = 0.1 * np.median(0.3 * m[[0, 2]])
    np.testing.assert_allclose(d[[0, 2]], 0.3 * m[[0, 2]] + floor, rtol=1e-14)
    # by name, and through low_inertia: the same
    np.testing.assert_array_equal(
        inertia_profile(grid, "realistic", droop=0.05)[1], realistic(grid)[1]
    )
    with pytest.raises(ValueError, match="droop"):
        realistic(grid, droop=-0.01)


def test_low_inertia_keeps_primary_control_on_the_remaining_machines():
    g = many_generators(20)
    mask = low_inertia_buses(g, 0.5, seed=1)
    m, d = low_inertia(g, 0.5, seed=1)
    m0, d0 = realistic(g)
    np.testing.assert_array_equal(m[~mask], m0[~mask])
    np.testing.assert_array_equal(d[~mask], d0[~mask])


def test_grid_forming_inverters_get_virtual_inertia_and_damping_on_their_rating():
    g = many_generators(20)
    mask = low_inertia_buses(g, 0.5, seed=1)
    following_m, following_d = low_inertia(g, 0.5, seed=1)
    m, d = low_inertia(g, 0.5, seed=1, m_v=4.0, d_v=30.0)
    scale = 2 * math.pi * 60.0 * 100.0
    s_n = g.gen_rating_mva
    np.testing.assert_allclose(m[mask], 2 * 4.0 * s_n[mask] / scale, rtol=1e-14)
    load_part = following_d - s_n / (0.05 * scale)  # grid-following: droop term + load part
    np.testing.assert_allclose(d[mask], 30.0 * s_n[mask] / scale + load_part[mask], rtol=1e-12)
    np.testing.assert_array_equal(m[~mask], following_m[~mask])
    np.testing.assert_array_equal(d[~mask], following_d[~mask])
    # m_v = 0 with d_v = 1/R is the grid-following inverter of the same droop
    m0, d0 = low_inertia(g, 0.5, seed=1, m_v=0.0, d_v=20.0)
    np.testing.assert_array_equal(m0, following_m)
    np.testing.assert_allclose(d0, following_d, rtol=1e-14)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"m_v": 4.0}, "m_v and d_v: give both"),
        ({"d_v": 20.0}, "m_v and d_v: give both"),
        ({"m_v": -1.0, "d_v": 20.0}, "m_v"),
        ({"m_v": 4.0, "d_v": 0.0}, "d_v"),
    ],
)
def test_grid_forming_parameters_are_checked_by_name(grid, params, message):
    with pytest.raises(ValueError, match=message):
        low_inertia(grid, 0.5, **params)


def test_low_inertia_passes_realistic_parameters_through(grid):
    m, _ = low_inertia(grid, 0.0, H=2.0)
    np.testing.assert_allclose(m, realistic(grid, H=2.0)[0])


@pytest.mark.parametrize(
    ("params", "name"),
    [
        ({"fraction": 1.5}, "fraction"),
        ({"fraction": 0.5, "selection": "smallest"}, "selection"),
        ({"fraction": 0.5, "inverter_droop": 0.0}, "inverter_droop"),
        ({"fraction": 0.5, "seed": 1.5}, "seed"),
        ({"fraction": 0.5, "Hx": 1.0}, "Hx"),
    ],
)
def test_low_inertia_rejects_bad_parameters_by_name(grid, params, name):
    with pytest.raises(ValueError, match=name):
        low_inertia(grid, **params)


# --------------------------------------------------------------------------- file


def write(tmp_path, text):
    path = tmp_path / "machines.csv"
    path.write_text(text)
    return path


def test_file_reads_bus_m_d_in_any_row_and_column_order(grid, tmp_path):
    rows = "\n".join(
        f"{d},{b},{m}"
        for b, m, d in [
            (60, 0, 0.1),
            (10, 1.5, 0.2),
            (20, 0, 0.3),
            (30, 2, 0.4),
            (40, 0, 0.5),
            (50, 0.5, 0.6),
        ]
    )
    path = write(tmp_path, "# machine data\n D , Bus , m\n" + rows + "\n\n")
    m, d = file(grid, path)
    np.testing.assert_array_equal(m, [1.5, 0, 2, 0, 0.5, 0])
    np.testing.assert_array_equal(d, [0.2, 0.3, 0.4, 0.5, 0.6, 0.1])


GOOD = ["10,1,1", "20,0,1", "30,1,1", "40,0,1", "50,0,1", "60,0,1"]


@pytest.mark.parametrize(
    ("lines", "message"),
    [
        (GOOD[:-1], r"1 buses missing: 60"),
        (GOOD + ["10,1,1"], r"line 8: bus 10 appears twice \(also line 2\)"),
        (GOOD + ["70,1,1"], r"line 8: bus 70 is not a bus of the grid"),
        (["10,-1,1"] + GOOD[1:], r"line 2: m = -1.0 < 0 at bus 10"),
        (["10,1,0"] + GOOD[1:], r"line 2: d = 0.0 <= 0 at bus 10"),
        (["10,abc,1"] + GOOD[1:], r"line 2: m = 'abc' is not a number"),
        (["10.5,1,1"] + GOOD[1:], r"line 2: bus = '10.5' is not an integer bus number"),
        (["10,nan,1"] + GOOD[1:], r"line 2: m = 'nan' is not finite"),
        (["10,1"] + GOOD[1:], r"line 2: 2 fields, the header has 3"),
    ],
)
def test_file_errors_name_the_file_line_and_problem(grid, tmp_path, lines, message):
    path = write(tmp_path, "bus,m,d\n" + "\n".join(lines) + "\n")
    with pytest.raises(InertiaFileError, match=re.escape(str(path)) + ": .*" + message):
        file(grid, path)


@pytest.mark.parametrize(
    ("text", "message"),
    [("bus,m\n10,1\n", "missing column 'd'"), ("bus,m,d,h\n", "unknown column 'h'"), ("", "empty")],
)
def test_file_header_errors(grid, tmp_path, text, message):
    with pytest.raises(InertiaFileError, match=message):
        file(grid, write(tmp_path, text))


def test_file_that_does_not_exist_is_named(grid, tmp_path):
    with pytest.raises(InertiaFileError, match="nothere.csv: cannot read"):
        file(grid, tmp_path / "nothere.csv")


# ------------------------------------------------------------------------ by name


def test_profiles_by_name_match_the_functions(grid, tmp_path):
    path = write(tmp_path, "bus,m,d\n" + "\n".join(GOOD) + "\n")
    cases = {
        "homogeneous": ({"m": 2.0}, homogeneous(grid, m=2.0)),
        "realistic": ({"H": 4.0}, realistic(grid, H=4.0)),
        "low_inertia": ({"fraction": 0.5, "gamma": 0.4}, low_inertia(grid, 0.5, gamma=0.4)),
        "kuramoto": ({}, kuramoto(grid)),
        "file": ({"path": path}, file(grid, path)),
    }
    assert set(cases) == {p.value for p in InertiaProfile}
    for name, (params, expected) in cases.items():
        m, d = inertia_profile(grid, name, **params)
        np.testing.assert_array_equal(m, expected[0])
        np.testing.assert_array_equal(d, expected[1])
    m, _ = inertia_profile(grid, InertiaProfile.KURAMOTO)
    assert m.shape == (6,)


def test_unknown_profile_lists_the_choices(grid):
    with pytest.raises(ValueError, match="homogeneous, realistic, low_inertia, kuramoto, file"):
        inertia_profile(grid, "heavy")


def test_unknown_or_missing_parameter_is_named(grid):
    with pytest.raises(ValueError, match="unknown parameter 'H' for inertia profile 'homogeneous'"):
        inertia_profile(grid, "homogeneous", H=3.0)
    with pytest.raises(ValueError, match="needs the parameter 'fraction'"):
        inertia_profile(grid, "low_inertia")
    with pytest.raises(ValueError, match="needs the parameter 'path'"):
        inertia_profile(grid, "file")


# ----------------------------------------------------------------- config entries

_SWEEP = """\
name: t
seed: 1
grid: {case: case118}
inertia: [%s]
noise: {model: levy, sigma: 0.05, tau0: [0.5]}
sources: {n_sources: [1]}
"""


@pytest.mark.parametrize(
    ("entry", "label"),
    [
        ("{profile: realistic}", "realistic"),
        ("{profile: realistic, droop: 0.05}", "realistic"),  # the default: the same label
        ("{profile: realistic, droop: 0}", "realistic(droop=0.0)"),
        ("{profile: low_inertia, fraction: 0.5, m_v: 4, d_v: 20}", None),
    ],
)
def test_droop_and_grid_forming_keys_of_inertia_entries(entry, label):
    from gridnoise.config import parse_config

    cfg = parse_config(_SWEEP % entry)
    (inertia,) = cfg.inertia
    if label is not None:
        assert inertia.name == label
    else:
        assert inertia.name == "low_inertia(fraction=0.5,m_v=4.0,d_v=20.0)"
        # the effective droop is filled in (the machines' 5 % default), so a dumped
        # config parses back to an equal one
        assert inertia.params() == {"fraction": 0.5, "droop": 0.05, "m_v": 4.0, "d_v": 20.0}


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ("{profile: homogeneous, droop: 0.05}", r"inertia\.0: profile 'homogeneous' takes"),
        ("{profile: realistic, m_v: 4, d_v: 20}", r"not \['d_v', 'm_v'\]"),
        ("{profile: low_inertia, fraction: 0.5, m_v: 4}", "give both 'm_v' and 'd_v'"),
        ("{profile: realistic, droop: -0.01}", r"inertia\.0\.droop"),
        ("{profile: low_inertia, fraction: 0.5, m_v: 4, d_v: 0}", r"inertia\.0\.d_v"),
    ],
)
def test_droop_and_grid_forming_keys_are_checked_by_name(entry, message):
    from gridnoise.config import ConfigError, parse_config

    with pytest.raises(ConfigError, match=message):
        parse_config(_SWEEP % entry)


def test_primary_control_changes_the_fingerprint_of_realistic_configs_only():
    """Values computed on main before primary control: homogeneous keeps its fingerprint,
    realistic (whose physics changed) gets a new one; droop 0.05 spelt out is the default."""
    from gridnoise.jobs import fingerprint

    assert fingerprint(_SWEEP % "{profile: homogeneous}") == "f8443279df899c8b"
    realistic_now = fingerprint(_SWEEP % "{profile: realistic}")
    assert realistic_now != "e60cb5fa6fded605"
    assert realistic_now == fingerprint(_SWEEP % "{profile: realistic, droop: 0.05}")
    assert realistic_now != fingerprint(_SWEEP % "{profile: realistic, droop: 0}")
