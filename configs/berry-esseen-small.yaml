# Berry–Esseen convergence on the IEEE 300-bus grid, reduced (issue 6; paper Sec. III E):
# 4.6 min on 2 cores (276 s, measured on a quiet machine; redrawn by python -m gridnoise.docs
# with --workers 1: 666 s user time, 32 min wall under a load of ~10, the same numbers).
#
#   gridnoise run configs/berry-esseen-small.yaml && gridnoise report berry-esseen-small.zarr
#
# configs/berry-esseen.yaml with 4 nested placements instead of 8 and 64 realisations of
# 600 s instead of 128 of 2,000 s: the same M = 1 … 64, noise and grid, 1/13 of the work.
# Measured (seed 300): simulation against M −0.592 (95% CI −0.675 … −0.510) for |skewness|
# and −0.766 (−0.817 … −0.715) for the kurtosis; theory for the same placements −0.602
# and −0.770.
name: berry-esseen-small
seed: 300
grid: {case: case300}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.01, skewness: -1.5, kurtosis: 6.0, tau0: [20.0]}
sources: {n_sources: [1, 2, 4, 8, 16, 32, 64], placements: 4, nested: true}
simulation: {dynamics: linear, dt: 0.01, duration: 600.0, burn_in: 40.0, realisations: 64}
