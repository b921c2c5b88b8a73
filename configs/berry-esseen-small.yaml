# Berry–Esseen convergence on the IEEE 300-bus grid, reduced (issue 6; paper Sec. III E).
#
#   gridnoise run configs/berry-esseen-small.yaml && gridnoise report berry-esseen-small.zarr
#
# configs/berry-esseen.yaml with 4 nested placements instead of 8 and 64 realisations of
# 600 s instead of 128 of 2,000 s: the same M = 1 … 64, noise and grid, about 1/13 of the
# work. The M = 64 excess kurtosis (~0.2) then carries a standard error of ~20%, so the
# simulated slopes are rougher than the full run's; the theory columns of the report are
# exact for the same placements.
name: berry-esseen-small
seed: 300
grid: {case: case300}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.01, skewness: -1.5, kurtosis: 6.0, tau0: [20.0]}
sources: {n_sources: [1, 2, 4, 8, 16, 32, 64], placements: 4, nested: true}
simulation: {dynamics: linear, dt: 0.01, duration: 600.0, burn_in: 40.0, realisations: 64}
