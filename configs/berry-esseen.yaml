# Berry–Esseen convergence on the IEEE 300-bus grid (issue 6; paper Sec. III E).
#
#   gridnoise run configs/berry-esseen.yaml && gridnoise report berry-esseen.zarr
#
# M = 1 … 64 independent Lévy-OU sources with long correlation time (τ0 = 20 s against a
# slowest relaxation of 4 s), 8 nested random placements per M. The report fits log–log
# slopes of |skewness| and excess kurtosis against M, for simulation and theory on the
# same placements, and against the participation number (Σ_s G1²)²/Σ_s G1⁴, where the
# asymptotic −1/2 and −1 apply; over M ≤ 64 the slopes in M are pre-asymptotic.
#
# FULL SIZE: 56 jobs of 128 realisations × 2,000 s on 299 buses, about 1.5·10¹¹
# node-steps: several hours on 2 cores. The kurtosis at M = 64 is ~0.03, so its error
# bars stay large even then. `configs/berry-esseen-theory.yaml` maps the same space
# with the theory alone in about a minute.
name: berry-esseen
seed: 300
grid: {case: case300}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.01, skewness: -1.5, kurtosis: 6.0, tau0: [20.0]}
sources: {n_sources: [1, 2, 4, 8, 16, 32, 64], placements: 8, nested: true}
simulation: {dynamics: linear, dt: 0.01, duration: 2000.0, burn_in: 40.0, realisations: 128}
