# Paper Fig. 6 (full size; takes hours: about 15 h on 2 cores, one job on one core;
# estimated from short runs: 1.2e6 ROS34PW2 steps x 10.1 ms with 381 sources (3.4 h),
# plus the theory: ~13 min of state-space eigendecomposition and ~107 s per source for
# 381 sources (11 h; per-source cost extrapolated as N^2.7 from pegase1354, 0.64 s, and
# pegase2869, 4.7 s) -- the theory dominates): as configs/fig5.yaml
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
