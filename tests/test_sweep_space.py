"""Parameter spaces: the job set is the product of the axes; keys and seeds are stable.

What is checked: each job's key is a function of its coordinate labels only and
its seed of the root seed and its position only (never of the order in which
jobs are built); random axes draw reproducibly, nested draws are nested, and
job streams are statistically independent.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sweep import Axis, ParameterSpace, RandomAxis
from sweep.testing import N_ITEMS, example_space


def _pick(rng, k, params):
    return np.sort(rng.permutation(N_ITEMS)[: params["m"]])


def _pick_other(rng, k, params):
    return np.sort(rng.permutation(N_ITEMS)[: params["m"]][::-1])[:1]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"name": "a", "values": []}, "no values"),
        ({"name": "a", "values": [1, 1]}, "not unique"),
        ({"name": "a", "values": [{"m": 1}]}, "not a scalar"),
        ({"name": "a", "values": [1, "x"]}, "mix strings and numbers"),
        ({"name": "done", "values": [1]}, "reserved"),
        ({"name": "2a", "values": [1]}, "identifier"),
        ({"name": "a", "values": [{"m": 1}, {"m": 2}], "labels": ["x"]}, "1 labels for 2 values"),
    ],
)
def test_axis_rejects_bad_definitions(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Axis(**kwargs)


def test_axis_with_labels_hands_values_to_jobs_and_labels_to_coordinates():
    profiles = [{"m": 1.0, "d": 0.5}, {"m": 2.0}]
    space = ParameterSpace([Axis("profile", profiles, labels=["light", "heavy"])], seed=1)
    assert space.job(1).params == {"profile": {"m": 2.0}}
    assert space.job(1).labels == {"profile": "heavy"}
    assert space["profile"].coordinate().tolist() == ["light", "heavy"]


def test_space_rejects_bad_definitions():
    a = Axis("a", [1, 2])
    with pytest.raises(ValueError, match="not unique"):
        ParameterSpace([a, Axis("a", [3])], seed=0)
    with pytest.raises(ValueError, match="non-negative int"):
        ParameterSpace([a], seed=-1)
    with pytest.raises(ValueError, match="depends on 'm'"):
        ParameterSpace([a, RandomAxis("p", 2, _pick, depends_on=("m",))], seed=0)
    with pytest.raises(ValueError, match="n_draws"):
        RandomAxis("p", 0, _pick)


def test_jobs_are_the_product_in_c_order_with_positional_seeds():
    space = ParameterSpace([Axis("a", [1, 2]), Axis("b", ["x", "y", "z"])], seed=5)
    jobs = list(space.jobs())
    assert [j.index for j in jobs] == list(itertools.product(range(2), range(3)))
    assert [space.ravel(j.index) for j in jobs] == list(range(6))
    assert jobs[4].params == {"a": 2, "b": "y"}
    assert jobs[4].seed.entropy == 5 and jobs[4].seed.spawn_key == (0, 1, 1)
    # building jobs in another order gives the same jobs
    for flat in (5, 0, 3):
        again = space.job(flat)
        assert again.key == jobs[flat].key
        assert again.seed.spawn_key == jobs[flat].seed.spawn_key


def test_random_axis_draws_are_reproducible_and_seeded_by_the_root_seed():
    def draws(seed):
        space = example_space(seed=seed)
        return [space.job(j.index).params["pick"].tolist() for j in space.jobs()]

    assert draws(3) == draws(3)
    assert draws(3) != draws(4)


def test_nested_draws_are_contained_in_larger_ones():
    # with nested=True, draw k of m items is a prefix of the same permutation for every m
    space = ParameterSpace(
        [Axis("m", [1, 3, 6]), RandomAxis("p", 20, _pick, depends_on=("m",), nested=True)], seed=9
    )
    for k in range(20):
        picks = [set(space.job((i, k)).params["p"].tolist()) for i in range(3)]
        assert picks[0] <= picks[1] <= picks[2]
        assert [len(p) for p in picks] == [1, 3, 6]


def test_independent_draws_are_not_nested():
    # with nested=False each m has its own stream: a 1-item pick lies in the 3-item
    # pick with probability 1/2 per draw, so all 20 nested has probability 2**-20
    space = ParameterSpace(
        [Axis("m", [1, 3]), RandomAxis("p", 20, _pick, depends_on=("m",), nested=False)], seed=9
    )
    contained = [
        set(space.job((0, k)).params["p"]) <= set(space.job((1, k)).params["p"]) for k in range(20)
    ]
    assert not all(contained)


def test_draws_depend_on_labels_not_positions():
    # extending the axis `m` keeps the draws made for the values it already had
    def space(ms):
        return ParameterSpace([Axis("m", ms), RandomAxis("p", 3, _pick, depends_on="m")], seed=2)

    short, long = space([1, 3]), space([2, 1, 3])
    for k in range(3):
        assert short.job((0, k)).params["p"].tolist() == long.job((1, k)).params["p"].tolist()
        assert short.job((1, k)).params["p"].tolist() == long.job((2, k)).params["p"].tolist()


def test_fingerprint_tracks_axes_seed_and_draws():
    def space(seed=1, draw=_pick, ms=(1, 3)):
        return ParameterSpace(
            [Axis("m", list(ms)), RandomAxis("p", 2, draw, depends_on="m")], seed=seed
        )

    base = space().fingerprint()
    assert space().fingerprint() == base
    assert space(seed=2).fingerprint() != base
    assert space(draw=_pick_other).fingerprint() != base
    assert space(ms=(1, 4)).fingerprint() != base


def test_job_streams_are_uncorrelated():
    # the first normal deviate of consecutive jobs: correlation within 4 standard
    # errors (1/sqrt(n)) of zero
    space = ParameterSpace([Axis("i", list(range(400)))], seed=11)
    z = np.array([np.random.default_rng(j.seed).standard_normal() for j in space.jobs()])
    r = np.corrcoef(z[:-1], z[1:])[0, 1]
    assert abs(r) < 4 / np.sqrt(len(z))
    assert abs(z.mean()) < 4 / np.sqrt(len(z))


_labels = st.one_of(
    st.lists(st.integers(-1000, 1000), min_size=1, max_size=4, unique=True),
    st.lists(st.text("abcxyz", min_size=1, max_size=3), min_size=1, max_size=4, unique=True),
    st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=1, max_size=4, unique=True),
)


@settings(max_examples=60, deadline=None)
@given(st.lists(_labels, min_size=1, max_size=3), st.integers(0, 2**63), st.randoms())
def test_keys_and_seeds_are_stable_and_unique(axes_labels, seed, random):
    axes = [Axis(f"a{i}", labels) for i, labels in enumerate(axes_labels)]
    space = ParameterSpace(axes, seed=seed)
    jobs = list(space.jobs())
    keys = [j.key for j in jobs]
    states = [tuple(j.seed.generate_state(4)) for j in jobs]
    assert len(set(keys)) == len(jobs) and len(set(states)) == len(jobs)
    # a fresh space gives the same keys and seeds, in any order of construction
    again = ParameterSpace([Axis(a.name, list(a.values)) for a in axes], seed=seed)
    order = list(range(len(jobs)))
    random.shuffle(order)
    for flat in order:
        job = again.job(flat)
        assert job.key == keys[flat]
        assert tuple(job.seed.generate_state(4)) == states[flat]
    # the key follows the labels when an axis is reordered; the seed follows the position
    reordered = ParameterSpace([Axis(a.name, list(a.values)[::-1]) for a in axes], seed=seed)
    for job in jobs:
        flipped = tuple(n - 1 - i for i, n in zip(job.index, space.shape, strict=True))
        other = reordered.job(flipped)
        assert other.key == job.key and other.labels == job.labels
        assert other.seed.spawn_key == (0, *flipped)


def test_space_doctests():
    import doctest

    from sweep import _space

    result = doctest.testmod(_space)
    assert result.attempted > 0 and result.failed == 0


def test_axis_coordinates_are_checked_and_read_back_as_plain_str():
    from sweep import Axis

    a = Axis("profile", ["a(x=1)", "b"], coords={"kind": ["a", "b"]})
    assert a.extra_coordinates()["kind"].tolist() == ["a", "b"]
    assert a.extra_coordinates()["kind"].dtype.kind == "U"  # plain str when read back
    with pytest.raises(ValueError, match="coordinate 'kind' has 1 values for 2 labels"):
        Axis("profile", ["a", "b"], coords={"kind": ["a"]})
