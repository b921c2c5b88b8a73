# Berry–Esseen convergence on the IEEE 300-bus grid, theory only (issue 6).
#
#   gridnoise run configs/berry-esseen-theory.yaml && gridnoise report berry-esseen-theory.zarr
#
# The space of configs/berry-esseen.yaml mapped by the exact engine (simulation: false):
# 56 jobs in about two minutes on 2 cores (most of it the jobs with many sources), in
# the long-τ0 limit (τ0 = 1000 s). Measured slopes (8 nested placements, seed 300):
# |skewness| against M −0.50 (95% CI −0.55 … −0.45), excess kurtosis against M −0.80
# (−1.17 … −0.44): pre-asymptotic; against the participation number (Σ_s G1²)²/Σ_s G1⁴
# −0.56 (−0.62 … −0.49) and −1.0007 (−1.002 … −0.999).
name: berry-esseen-theory
seed: 300
grid: {case: case300}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.01, skewness: -1.5, kurtosis: 6.0, tau0: [1000.0]}
sources: {n_sources: [1, 2, 4, 8, 16, 32, 64], placements: 8, nested: true}
simulation: false
