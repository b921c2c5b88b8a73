# Paper Fig. 6 (full size; about 1.0 h on 2 cores: its one job runs on one worker, its
# integration on both cores as 2 threads; estimated from costs measured end to end by
# python benchmarks/paper_runtimes.py --only fig5 fig6 --durations 40 600, 2026-12-24,
# AMD EPYC Zen 5: configs/fig5.yaml's 0.128 s per simulated second, 0.43 h for the
# 1.2e6 ROS34PW2 steps, and its 8.1 min for the grid and the state-space
# eigendecomposition (both re-measured with --only fig5 after the ROS34PW2 stages were
# cut to one pass each; 1.1 h before that, 1.2 h before the kernel's rows moved into
# its factor's pivot order, 1.3 h before the kernels' arrays moved onto cache lines), plus the theory of 381 sources at 4.38 s each, 0.46 h
# (this config at 8 and 24 sources); 7-8 h estimated on the slower AMD EPYC of
# 2026-12-22): as configs/fig5.yaml (realistic inertia, same observation buses and
# noise) with 381 independent sources at random buses instead of one.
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
