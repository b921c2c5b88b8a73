# Berry–Esseen convergence on the IEEE 300-bus grid, theory only (issue 6): 40 s on 2
# cores (measured).
#
#   gridnoise run configs/berry-esseen-theory.yaml && gridnoise report berry-esseen-theory.zarr
#
# The space of configs/berry-esseen.yaml (same seed, so the same placements) mapped by the
# exact engine (simulation: false) in the long-τ0 limit (τ0 = 1000 s). Measured slopes of
# the typical node (median over the nodes of each placement, averaged over 8 placements):
# |skewness| against M −0.576 (95% CI −0.65 … −0.50), excess kurtosis −0.648
# (−0.74 … −0.56): pre-asymptotic. Against the participation number (Σ_s G1²)²/Σ_s G1⁴
# the kurtosis falls as P^−1.01 (−1.02 … −1.00), the asymptotic rate; |skewness| is not a
# function of P alone (−0.82, −1.12 … −0.52).
name: berry-esseen-theory
seed: 300
grid: {case: case300}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.01, skewness: -1.5, kurtosis: 6.0, tau0: [1000.0]}
sources: {n_sources: [1, 2, 4, 8, 16, 32, 64], placements: 8, nested: true}
simulation: false
