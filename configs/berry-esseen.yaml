# Berry–Esseen convergence on the IEEE 300-bus grid (issue 6; paper Sec. III E). Full
# size: 79 min on 2 cores (4,743 s, measured).
#
#   gridnoise run configs/berry-esseen.yaml && gridnoise report berry-esseen.zarr
#
# M = 1 … 64 independent Lévy-OU sources (a3 = −1.5, a4 = 6) with τ0 = 20 s against a
# slowest relaxation of 4 s, 8 nested random placements per M; 56 jobs of 128
# realisations × 2,000 s on 299 buses. The report fits log–log slopes of |skewness| and
# excess kurtosis (median over the nodes of each placement, averaged over placements)
# against M, for simulation and theory on the same placements, and against the
# participation number (Σ_s G1²)²/Σ_s G1⁴, where the asymptotic −1/2 and −1 apply.
# Measured (seed 300): simulation against M −0.612 (95% CI −0.666 … −0.558) for |skewness|
# and −0.767 (−0.798 … −0.736) for the kurtosis; the exact theory for the same placements
# and τ0 −0.608 and −0.762; 96–98% of the 16,744 node values within 2σ of the theory.
# τ0 = 20 s is not yet the long-τ0 limit (configs/berry-esseen-theory.yaml: −0.58, −0.65).
# configs/berry-esseen-small.yaml is a reduced variant (5 min).
name: berry-esseen
seed: 300
grid: {case: case300}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.01, skewness: -1.5, kurtosis: 6.0, tau0: [20.0]}
sources: {n_sources: [1, 2, 4, 8, 16, 32, 64], placements: 8, nested: true}
simulation: {dynamics: linear, dt: 0.01, duration: 2000.0, burn_in: 40.0, realisations: 128}
