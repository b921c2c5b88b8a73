# Paper Fig. 6 (full size; takes hours: about 7-8 h on 2 cores, one job on one core;
# estimated from costs measured end to end by python benchmarks/paper_runtimes.py on an AMD
# EPYC whose RK4 kernel ran at a third of the README's quiet-machine rate, 2026-12-22:
# configs/fig5.yaml's 1.70 s per simulated second, 5.7 h for the 1.2e6 ROS34PW2 steps, and
# its 52 min for the grid and the state-space eigendecomposition, plus the theory of 381
# sources at 5.7-12 s each, 0.6-1.3 h, extrapolated as N^1.35 or N^2 from 0.43 s per source
# on pegase1354 and 1.18 s on pegase2869 (python benchmarks/state_space_theory.py, the same
# session); the integration dominates): as configs/fig5.yaml
# (realistic inertia, same observation buses and noise) with 381 independent sources at
# random buses instead of one.
#
#   gridnoise run configs/fig6.yaml
#   gridnoise report fig6.zarr -o fig6-report   # angle_distributions_realistic_M381.png
#
# What the figure should show: Gaussian distributions at every observation bus (the
# dashed curve): many independent sources average the non-Gaussianity out (Berry-Esseen).
name: fig6
seed: 20230
grid: {case: pegase9241}
inertia:
  - {profile: realistic}
noise: {model: levy, sigma: 0.1, skewness: 1.5, kurtosis: 4.0, tau0: [300.0]}
sources: {n_sources: [381], placements: 1}
simulation: {duration: 12000.0, burn_in: 300.0, realisations: 16,
             observe: [5489, 8108, 2676, 13, 4834], histogram_bins: 60}
report: {map: true}
