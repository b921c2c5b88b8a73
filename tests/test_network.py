"""Tests of gridnoise.network: Laplacians, Kron reduction, inertia count, spectra, metrics.

Reference answers are closed forms on rings, lattices and complete graphs, dense linear
algebra (Schur complements, eigvalsh, pinv) on small random graphs, and the modal sum on
the left-hand side of paper eq:grth.
"""

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gridnoise import network
from gridnoise.network import (
    connected_components,
    count_negative_eigenvalues,
    edge_list,
    extreme_eigenvalues,
    green_from_metrics,
    hop_distances,
    is_connected,
    kirchhoff_index,
    kron_reduce,
    laplacian,
    laplacian_pseudoinverse,
    nearest_source_distance,
    pseudoinverse_diagonal,
    resistance_centrality,
    resistance_distance,
)


def ring_edges(n):
    i = np.arange(n)
    return np.column_stack([i, (i + 1) % n])


def lattice_edges(a, b):
    idx = np.arange(a * b).reshape(a, b)
    horizontal = np.column_stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()])
    vertical = np.column_stack([idx[:-1, :].ravel(), idx[1:, :].ravel()])
    return np.vstack([horizontal, vertical])


def complete_edges(n):
    i, j = np.triu_indices(n, k=1)
    return np.column_stack([i, j])


def random_connected(n, n_extra, rng):
    """A random spanning tree plus n_extra random edges (possibly parallel)."""
    tree = np.column_stack([np.arange(1, n), rng.integers(0, np.arange(1, n))])
    extra = rng.integers(0, n, size=(n_extra, 2))
    extra = extra[extra[:, 0] != extra[:, 1]]
    return np.vstack([tree, extra])


def random_laplacian(n, n_extra, seed, low=0.1, high=3.0):
    rng = np.random.default_rng(seed)
    edges = random_connected(n, n_extra, rng)
    return laplacian(n, edges, rng.uniform(low, high, edges.shape[0])), edges


# --------------------------------------------------------------------------- building


def test_laplacian_sums_parallel_edges_drops_self_loops_and_has_zero_row_sums():
    edges = [[0, 1], [1, 0], [1, 2], [2, 2]]
    L = laplacian(3, edges, [1.0, 0.5, -2.0, 7.0]).toarray()
    expected = np.array([[1.5, -1.5, 0.0], [-1.5, -0.5, 2.0], [0.0, 2.0, -2.0]])
    np.testing.assert_array_equal(L, expected)


@pytest.mark.parametrize("seed", range(3))
def test_edge_list_inverts_laplacian(seed):
    """laplacian(edge_list(L)) == L, and edge_list returns i < j with summed parallel weights."""
    rng = np.random.default_rng(seed)
    n = 40
    edges = random_connected(n, 60, rng)
    L = laplacian(n, edges, rng.normal(size=edges.shape[0]))
    e, w = edge_list(L)
    assert np.all(e[:, 0] < e[:, 1])
    rebuilt = laplacian(n, e, w)
    off = ~np.eye(n, dtype=bool)
    np.testing.assert_array_equal(rebuilt.toarray()[off], L.toarray()[off])
    np.testing.assert_allclose(rebuilt.diagonal(), L.diagonal(), rtol=0, atol=1e-14)


def test_laplacian_rejects_bad_edges():
    with pytest.raises(ValueError, match="outside"):
        laplacian(3, [[0, 3]], [1.0])
    with pytest.raises(ValueError, match="entries"):
        laplacian(3, [[0, 1]], [1.0, 2.0])


def test_connectivity():
    edges = np.array([[0, 1], [2, 3], [3, 4]])
    count, labels = connected_components(5, edges)
    assert count == 2
    assert labels[0] == labels[1] != labels[2] == labels[3] == labels[4]
    assert not is_connected(5, edges)
    assert is_connected(5, np.vstack([edges, [[1, 2]]]))


# ----------------------------------------------------------------------- Kron reduction


def dense_schur(L, keep):
    e = np.setdiff1d(np.arange(L.shape[0]), keep)
    return L[np.ix_(keep, keep)] - L[np.ix_(keep, e)] @ np.linalg.solve(
        L[np.ix_(e, e)], L[np.ix_(e, keep)]
    )


@pytest.mark.parametrize("seed", range(4))
def test_kron_reduction_is_the_schur_complement_and_a_laplacian(seed):
    n = 120
    L, _ = random_laplacian(n, 80, seed)
    rng = np.random.default_rng(100 + seed)
    keep = np.sort(rng.choice(n, size=25, replace=False))
    reduced = kron_reduce(L, keep)
    dense = reduced.toarray()
    np.testing.assert_allclose(dense, dense_schur(L.toarray(), keep), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(dense, dense.T)
    np.testing.assert_allclose(dense.sum(axis=1), 0.0, atol=1e-12)
    off = dense[~np.eye(keep.size, dtype=bool)]
    assert off.max() <= 1e-14, "non-negative weights must give non-positive off-diagonals"
    mask = np.zeros(n, dtype=bool)
    mask[keep] = True
    assert (kron_reduce(L, mask) != reduced).nnz == 0


def test_kron_reduction_keeps_the_static_response_on_kept_buses():
    """Purely resistive network, injections only on kept buses: L theta = P gives the same
    angle differences on the kept buses as the reduced network (static limit of eq:swinglin)."""
    n = 150
    L, _ = random_laplacian(n, 120, seed=7)
    rng = np.random.default_rng(8)
    keep = np.sort(rng.choice(n, size=30, replace=False))
    p = np.zeros(n)
    p[keep] = rng.normal(size=keep.size)
    p[keep] -= p[keep].mean()
    theta = np.linalg.lstsq(L.toarray(), p, rcond=None)[0]
    theta_red = np.linalg.lstsq(kron_reduce(L, keep).toarray(), p[keep], rcond=None)[0]
    np.testing.assert_allclose(
        theta[keep] - theta[keep].mean(), theta_red - theta_red.mean(), atol=1e-10
    )


def test_kron_reduction_eliminating_most_buses_of_a_lattice_stays_sparse_and_exact():
    """Eliminating isolated interior buses only couples their neighbours (no global fill)."""
    a = 30
    L = laplacian(a * a, lattice_edges(a, a), np.ones(2 * a * (a - 1)))
    r, c = np.divmod(np.arange(a * a), a)
    eliminated = (r % 2 == 1) & (c % 2 == 1)
    keep = np.flatnonzero(~eliminated)
    reduced = kron_reduce(L, keep)
    np.testing.assert_allclose(reduced.toarray(), dense_schur(L.toarray(), keep), atol=1e-12)
    # each eliminated degree-4 bus becomes a 4-clique among its neighbours
    assert reduced.nnz < 10 * keep.size


def test_kron_reduction_of_an_island_raises():
    edges = np.array([[0, 1], [1, 2], [3, 4]])
    L = laplacian(5, edges, np.ones(3))
    with pytest.raises(ValueError, match="connected to no kept bus"):
        kron_reduce(L, [0, 1, 2])


def test_kron_reduction_rejects_unsorted_keep():
    L, _ = random_laplacian(10, 5, seed=0)
    with pytest.raises(ValueError, match="sorted"):
        kron_reduce(L, [3, 1])


# --------------------------------------------------------------------------- inertia


def dense_negative_count(L):
    w = np.linalg.eigvalsh(L.toarray())
    return int(np.sum(w < -1e-9 * np.abs(w).max()))


@pytest.mark.parametrize("seed", range(12))
def test_negative_eigenvalue_count_matches_dense_on_graphs_with_negative_weights(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(20, 200))
    edges = random_connected(n, n, rng)
    w = rng.uniform(0.5, 2.0, edges.shape[0])
    flip = rng.choice(edges.shape[0], size=int(rng.integers(1, 6)), replace=False)
    w[flip] *= -rng.uniform(0.1, 5.0, flip.size)
    L = laplacian(n, edges, w)
    assert count_negative_eigenvalues(L) == dense_negative_count(L)


def test_negative_eigenvalue_far_from_zero_is_counted_where_shift_invert_misses_it():
    """One strongly negative branch on a lattice gives an eigenvalue near -100: the six
    eigenvalues nearest 0 found by shift-invert are all >= 0, the count still finds it."""
    a = 20
    edges = lattice_edges(a, a)
    w = np.ones(edges.shape[0])
    w[0] = -50.0
    L = laplacian(a * a, edges, w)
    near_zero = spla.eigsh(L.tocsc(), k=6, sigma=1e-3, which="LM", return_eigenvectors=False)
    assert np.all(near_zero > -1e-8)
    assert count_negative_eigenvalues(L) == 1 == dense_negative_count(L)


def test_negative_count_on_disconnected_and_positive_graphs():
    edges = np.array([[0, 1], [1, 2], [0, 2], [3, 4], [4, 5], [3, 5]])
    w = np.array([1.0, 1.0, -5.0, 1.0, 1.0, -5.0])
    L = laplacian(6, edges, w)
    assert count_negative_eigenvalues(L) == 2 == dense_negative_count(L)
    L_pos, _ = random_laplacian(300, 200, seed=3)
    assert count_negative_eigenvalues(L_pos) == 0


def test_negative_count_falls_back_to_dense_when_the_pivots_fail(monkeypatch):
    monkeypatch.setattr(network._spectra, "_sparse_inertia", lambda A: None)
    L = laplacian(4, ring_edges(4), [1.0, 1.0, 1.0, -3.0])
    assert count_negative_eigenvalues(L) == dense_negative_count(L) == 1


# -------------------------------------------------------------------------- spectrum


def test_extreme_eigenvalues_of_a_lattice_match_the_closed_form():
    """Grid graph P_a x P_b: lambda = 4 sin^2(pi k / 2a) + 4 sin^2(pi l / 2b) (sparse route)."""
    a, b = 41, 40
    L = laplacian(a * b, lattice_edges(a, b), np.ones(a * (b - 1) + b * (a - 1)))
    lam2, lamn = extreme_eigenvalues(L)
    np.testing.assert_allclose(lam2, 4 * np.sin(np.pi / (2 * a)) ** 2, rtol=1e-9)
    s = 4 * np.sin(np.pi * (a - 1) / (2 * a)) ** 2 + 4 * np.sin(np.pi * (b - 1) / (2 * b)) ** 2
    np.testing.assert_allclose(lamn, s, rtol=1e-9)


def test_extreme_eigenvalues_on_a_stiff_ring_are_confirmed_by_sylvester_counts():
    """Ring C_6000 with one line 1000x stronger: lambda_N / lambda_2 ~ 2e9 (GB: 7e6).
    Check each value by Sylvester's law: L - mu I has as many negative eigenvalues as L
    has eigenvalues below mu."""
    n = 6000
    w = np.ones(n)
    w[0] = 1e3
    L = laplacian(n, ring_edges(n), w)
    lam2, lamn = extreme_eigenvalues(L)
    assert lamn / lam2 > 1e9
    eye = sp.identity(n, format="csr")
    below = [
        count_negative_eigenvalues(L - mu * eye) for mu in (lam2 * (1 - 1e-6), lam2 * (1 + 1e-6))
    ]
    assert below == [1, 2]
    below = [
        count_negative_eigenvalues(L - mu * eye) for mu in (lamn * (1 - 1e-9), lamn * (1 + 1e-9))
    ]
    assert below == [n - 1, n]


@pytest.mark.parametrize("negative", [False, True])
def test_sparse_and_dense_spectrum_routes_agree_on_heterogeneous_weights(monkeypatch, negative):
    rng = np.random.default_rng(11)
    n = 300
    edges = random_connected(n, 300, rng)
    w = 10.0 ** rng.uniform(-2, 4, edges.shape[0])
    if negative:
        w[:2] = -w[:2]
    L = laplacian(n, edges, w)
    dense = extreme_eigenvalues(L)
    expected = np.linalg.eigvalsh(L.toarray())
    np.testing.assert_allclose(dense[1], expected[-1], rtol=1e-10)
    monkeypatch.setattr(network._spectra, "DENSE_SPECTRUM_MAX_NODES", 10)
    sparse = extreme_eigenvalues(L)
    np.testing.assert_allclose(sparse, dense, rtol=1e-7)
    assert (dense[0] < 0) == negative


# ------------------------------------------------------------------------- distances


def test_hop_distances_on_a_ring_and_a_lattice():
    n = 17
    d = hop_distances(n, ring_edges(n), [0, 5])
    j = np.arange(n)
    np.testing.assert_array_equal(d[0], np.minimum(j, n - j))
    np.testing.assert_array_equal(d[1], np.minimum(np.abs(j - 5), n - np.abs(j - 5)))
    a, b = 6, 9
    d = hop_distances(a * b, lattice_edges(a, b), [b + 2])
    r, c = np.divmod(np.arange(a * b), b)
    np.testing.assert_array_equal(d[0], np.abs(r - 1) + np.abs(c - 2))


def test_nearest_source_distance_and_unreachable_buses():
    n = 20
    edges = ring_edges(n)
    expected = hop_distances(n, edges, [3, 12]).min(axis=0)
    np.testing.assert_array_equal(nearest_source_distance(n, edges, [3, 12]), expected)
    d = nearest_source_distance(4, [[0, 1]], [0])
    np.testing.assert_array_equal(d, [0, 1, -1, -1])
    np.testing.assert_array_equal(hop_distances(4, [[0, 1]], [1]), [[1, 0, -1, -1]])


# ---------------------------------------------------------------- resistance metrics


@pytest.mark.parametrize("seed", range(3))
def test_pseudoinverse_matches_numpy_pinv(seed):
    L, _ = random_laplacian(60, 50, seed)
    expected = np.linalg.pinv(L.toarray())
    np.testing.assert_allclose(laplacian_pseudoinverse(L), expected, atol=1e-11)


def test_pseudoinverse_of_an_indefinite_laplacian_uses_lu():
    rng = np.random.default_rng(4)
    edges = random_connected(40, 40, rng)
    w = rng.uniform(0.5, 2.0, edges.shape[0])
    w[0] = -10.0
    L = laplacian(40, edges, w)
    assert count_negative_eigenvalues(L) == 1
    np.testing.assert_allclose(laplacian_pseudoinverse(L), np.linalg.pinv(L.toarray()), atol=1e-10)


def test_laplacian_solver_reuses_one_factorisation_for_every_product():
    L, _ = random_laplacian(60, 90, seed=6)
    pinv = laplacian_pseudoinverse(L)
    solver = network.LaplacianSolver(L)
    rng = np.random.default_rng(3)
    block = rng.standard_normal((60, 4))
    np.testing.assert_allclose(solver.apply(block), pinv @ block, atol=1e-10)
    np.testing.assert_allclose(solver.apply(block[:, 0]), pinv @ block[:, 0], atol=1e-10)
    np.testing.assert_allclose(solver.diagonal, np.diag(pinv), atol=1e-12)
    for sources in ([7], [0, 31, 59]):
        np.testing.assert_allclose(
            solver.resistance_rows(sources), resistance_distance(L)[sources], atol=1e-11
        )


def test_resistance_distance_by_linear_solves_equals_the_pseudoinverse_route(monkeypatch):
    monkeypatch.setattr(
        network._resistance, "SOLVE_BLOCK", 7
    )  # exercise the blocked diagonal solves
    L, _ = random_laplacian(80, 100, seed=5)
    full = resistance_distance(L)
    sources = np.array([0, 13, 79])
    np.testing.assert_allclose(resistance_distance(L, sources), full[sources], atol=1e-11)
    np.testing.assert_allclose(
        pseudoinverse_diagonal(L), np.diag(laplacian_pseudoinverse(L)), atol=1e-12
    )


def test_resistance_distance_on_a_ring_is_series_parallel():
    """Unit ring: Omega between buses k hops apart is k (N - k) / N."""
    n = 12
    omega = resistance_distance(laplacian(n, ring_edges(n), np.ones(n)))
    k = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
    np.testing.assert_allclose(omega, k * (n - k) / n, atol=1e-12)


@pytest.mark.parametrize("n", [5, 16, 31])
def test_kirchhoff_index_and_centrality_closed_forms(n):
    ring = laplacian(n, ring_edges(n), np.ones(n))
    np.testing.assert_allclose(kirchhoff_index(ring), (n**3 - n) / 12, rtol=1e-12)
    edges = complete_edges(n)
    complete = laplacian(n, edges, np.ones(edges.shape[0]))
    np.testing.assert_allclose(kirchhoff_index(complete), n - 1, rtol=1e-12)
    # complete graph: Omega_ij = 2/n, so C_1 = n^2 / (2 (n - 1))
    np.testing.assert_allclose(resistance_centrality(complete), n**2 / (2 * (n - 1)), rtol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_green_function_from_metrics_equals_the_modal_sum_eq_grth(seed):
    """eq:grth: sum over non-zero modes u_{a,i0} u_{a,i} / lambda_a from metrics, to 1e-10."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(10, 80))
    L, _ = random_laplacian(n, n, seed)
    lam, u = scipy.linalg.eigh(L.toarray())
    source = int(rng.integers(n))
    modal = (u[source, 1:] / lam[1:]) @ u[:, 1:].T
    np.testing.assert_allclose(green_from_metrics(L, source), modal, rtol=0, atol=1e-10)


def test_metrics_reject_disconnected_and_non_laplacian_matrices():
    L = laplacian(4, [[0, 1], [2, 3]], [1.0, 1.0])
    with pytest.raises(ValueError, match="islands"):
        kirchhoff_index(L)
    with pytest.raises(ValueError, match="not a Laplacian"):
        resistance_centrality(L + np.eye(4))
    with pytest.raises(ValueError, match="not symmetric"):
        count_negative_eigenvalues(np.array([[1.0, -1.0], [0.0, 0.0]]))
