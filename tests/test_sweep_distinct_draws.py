"""``RandomAxis(distinct=...)``: draws of a random axis repeat no earlier draw where the
values allow it, draws that repeat nothing are those without ``distinct`` (so a store whose
draws never repeated keeps its fingerprint), nested draws stay nested, and the repeats
left where too few values exist are counted."""

from __future__ import annotations

import math

from sweep import Axis, ParameterSpace, RandomAxis

N = 6  # items to pick from


def _pick(rng, k, params):
    return tuple(sorted(int(i) for i in rng.permutation(N)[: params["m"]]))


def _sets(params) -> int:
    return math.comb(N, params["m"])


def _space(n_draws, *, distinct=_sets, nested=False, sizes=(1, 2)):
    axis = RandomAxis("p", n_draws, _pick, depends_on=("m",), nested=nested, distinct=distinct)
    return ParameterSpace([Axis("m", list(sizes)), axis], seed=4)


def _draws(space) -> dict[int, list[tuple]]:
    out: dict[int, list[tuple]] = {}
    for job in space.jobs():
        out.setdefault(job.params["m"], []).append(job.params["p"])
    return out


def test_distinct_draws_repeat_no_earlier_draw_where_the_values_allow():
    plain, distinct = _draws(_space(6, distinct=None)), _draws(_space(6))
    assert any(len(set(v)) < len(v) for v in plain.values())  # the seed repeats without it
    assert all(len(set(v)) == len(v) for v in distinct.values())
    assert sorted(distinct[1]) == [(i,) for i in range(N)]  # 6 draws of 1 of 6: each once


def test_a_draw_that_repeats_nothing_is_the_draw_without_distinct():
    plain, distinct = _draws(_space(6, distinct=None)), _draws(_space(6))
    redrawn = 0
    for m in (1, 2):
        for k, value in enumerate(plain[m]):
            if value not in distinct[m][:k]:  # the first try repeats nothing: kept
                assert distinct[m][k] == value
            else:
                redrawn += 1
                assert distinct[m][k] != value
    assert redrawn > 0
    assert _space(6).fingerprint() != _space(6, distinct=None).fingerprint()


def test_a_space_whose_draws_never_repeat_keeps_its_fingerprint_with_distinct():
    plain = _space(3, distinct=None, sizes=(2, 3))
    assert all(len(set(v)) == len(v) for v in _draws(plain).values())
    assert _space(3, sizes=(2, 3)).fingerprint() == plain.fingerprint()


def test_extending_a_distinct_axis_keeps_its_earlier_draws():
    short, long = _draws(_space(4)), _draws(_space(6))
    assert all(long[m][:4] == short[m] for m in (1, 2))


def test_nested_distinct_draws_stay_nested():
    draws = _draws(_space(6, nested=True, sizes=(1, 2, 4)))
    assert len(set(draws[1])) == 6 and len(set(draws[2])) == 6
    for k in range(6):
        assert set(draws[1][k]) <= set(draws[2][k]) <= set(draws[4][k])


def test_where_too_few_values_exist_every_value_comes_first_and_repeats_are_counted():
    space = _space(9)  # 6 sets of one item, 15 of two
    draws = _draws(space)
    assert len(set(draws[2])) == 9
    assert sorted(draws[1][:6]) == [(i,) for i in range(N)]  # all six, then repeats
    assert space.repeated_draws() == {"p": {(1,): 3}}
    assert _space(9, distinct=None).repeated_draws() == {}  # counted only where asked
