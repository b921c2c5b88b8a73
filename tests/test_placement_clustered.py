"""``sources: {placement: clustered, radius: R}``: every placement lies within R hops of one
candidate centre (checked by an independent breadth-first search), draws are seeded and
nested like uniform ones, too large a region request is a one-line error, and configs
without the keys keep today's fingerprint and draws."""

from __future__ import annotations

import textwrap

import networkx as nx
import pytest

from gridnoise.cli import main
from gridnoise.config import ConfigError, parse_config
from gridnoise.jobs import fingerprint, prepare_sweep, store_attributes

CONFIG = textwrap.dedent("""\
    name: clustered
    seed: 11
    grid: {case: case118}
    inertia: [{profile: homogeneous, m: 1.0, d: 0.5}]
    noise: {model: levy, sigma: 0.05, skewness: 0.5, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [2, 5], placements: 12, candidates: generators, nested: true,
              placement: clustered, radius: 2}
    simulation: false
    """)
CLUSTERED = ",\n          placement: clustered, radius: 2"
assert CLUSTERED in CONFIG
UNIFORM = CONFIG.replace(CLUSTERED, "")


def _sweep(tmp_path, text=CONFIG):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    return prepare_sweep(path)


def _placements(sweep) -> dict:
    """``{(n_sources, k): set of bus indices}`` of every job."""
    return {
        (job.params["n_sources"], job.index[-1]): set(job.params["placement"])
        for job in sweep.space.jobs()
    }


def test_clustered_sources_lie_within_radius_hops_of_one_candidate(tmp_path):
    sweep = _sweep(tmp_path)
    grid, candidates = sweep.ctx.grid, set(sweep.ctx.candidates.tolist())
    graph = nx.Graph()
    graph.add_nodes_from(range(grid.n_buses))
    graph.add_edges_from(grid.edges.tolist())
    ball = {c: set(nx.single_source_shortest_path_length(graph, c, cutoff=2)) for c in candidates}
    placed = _placements(sweep)
    assert len(placed) == 24
    for (m, _), buses in placed.items():
        assert len(buses) == m and buses <= candidates
        assert any(buses <= ball[c] for c in candidates), buses
    # the regions are local: some 5-source placement spans more than 2 hops pairwise
    spans = [
        max(nx.shortest_path_length(graph, a, b) for a in s for b in s)
        for (m, _), s in placed.items()
        if m == 5
    ]
    assert max(spans) <= 4 and min(spans) >= 1


def test_uniform_placements_of_the_same_config_are_not_confined_to_a_region(tmp_path):
    """The check above can fail: uniform draws on case118 spread wider than 4 hops."""
    sweep = _sweep(tmp_path, UNIFORM)
    grid = sweep.ctx.grid
    graph = nx.Graph(grid.edges.tolist())
    spans = [
        max(nx.shortest_path_length(graph, a, b) for a in s for b in s)
        for (m, _), s in _placements(sweep).items()
        if m == 5
    ]
    assert max(spans) > 4


def test_clustered_draws_are_seeded_and_nested(tmp_path):
    first, again = _placements(_sweep(tmp_path)), _placements(_sweep(tmp_path))
    assert first == again
    other = _placements(_sweep(tmp_path, CONFIG.replace("seed: 11", "seed: 12")))
    assert other != first
    for k in range(12):  # nested: the 2 sources of draw k are among its 5
        assert first[(2, k)] <= first[(5, k)]


def test_clustered_placement_is_recorded_and_changes_the_fingerprint(tmp_path):
    sweep = _sweep(tmp_path)
    attrs = store_attributes(sweep)
    assert attrs["source_placement"] == "clustered" and attrs["source_radius"] == 2
    assert fingerprint(CONFIG) != fingerprint(UNIFORM)


def test_a_config_without_the_placement_keys_keeps_its_fingerprint_and_draws(tmp_path):
    """Values computed on main before clustered placement existed (same config)."""
    uniform = UNIFORM.replace("placements: 12", "placements: 4")
    explicit = uniform.replace("nested: true", "nested: true, placement: uniform")
    assert fingerprint(uniform) == fingerprint(explicit) == "84edb0023b714db6"
    assert _sweep(tmp_path, uniform).space.fingerprint() == "4591326d17308e4b"


@pytest.mark.parametrize(
    ("sources", "message"),
    [
        ("{n_sources: [2], placement: clustered}", "sources.radius: give it"),
        ("{n_sources: [2], radius: 2}", "sources.radius: give it"),
        ("{n_sources: [2], placement: clustered, radius: 0}", "sources.radius"),
        ("{nodes: [[1, 2]], placement: clustered, radius: 1}", "sources.placement: clustered"),
        ("{n_sources: [2], placement: regional}", "sources.placement"),
    ],
)
def test_clustered_keys_are_checked_by_name(sources, message):
    text = CONFIG.replace(
        CONFIG[CONFIG.index("sources:") : CONFIG.index("simulation:")], f"sources: {sources}\n"
    )
    with pytest.raises(ConfigError, match=message):
        parse_config(text)


def test_too_few_candidates_within_the_radius_is_one_line_exit_2(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        CONFIG.replace("n_sources: [2, 5]", "n_sources: [2, 30]").replace("radius: 2", "radius: 1")
    )
    out = tmp_path / "out.zarr"
    assert main(["run", str(cfg), "-o", str(out), "--workers", "1", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        "gridnoise: error: sources.radius: no candidate bus of case118 has 30 candidates "
        "(sources.n_sources) within 1 hops, at most "
    ), err
    assert not out.exists()
