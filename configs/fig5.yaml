# Paper Fig. 5 (full size: about 35 min on 2 cores: its one job runs on one worker, its
# integration on both cores as 2 threads; estimated from costs measured end to end,
# python benchmarks/paper_runtimes.py --only fig5 --durations 40 600: this config at 40
# and 600 simulated seconds, 2026-12-24, AMD EPYC Zen 5: 0.128 s per simulated second,
# 1.2e6 ROS34PW2 steps of 0.01 s for 9216 nodes x 16 realisations at 115 M node-steps/s,
# 0.43 h, plus 8.1 min for the grid, the theory and the state-space eigendecomposition of
# 10661 states (a dense dgeev, then the real inverse of its eigenvector basis): 0.56 h;
# 0.63 h before the ROS34PW2 stages were cut to one pass each, 0.73 h before the kernel's
# rows moved into its factor's pivot order, 0.84 h before the kernels' arrays moved onto
# cache lines (each measured on its day, not alongside); 6.5 h estimated on the slower AMD EPYC of 2026-12-22, one core): as configs/fig4.yaml
# (same source, observers and noise) with realistic, inhomogeneous inertia and damping
# (generators m = 2HS/(w0 S_base), loads m = 0: first-order nodes, integrated by the
# L-stable ROS34PW2 scheme).
#
#   gridnoise run configs/fig5.yaml
#   gridnoise report fig5.zarr -o fig5-report   # angle_distributions_realistic_M1.png
#
# What the figure should show: the same distributions as Fig. 4 (long tau0: the angle
# statistics depend neither on inertia nor on damping), the same sign flips.
name: fig5
seed: 20229
grid: {case: pegase9241}
inertia:
  - {profile: realistic}
noise: {model: levy, sigma: 0.1, skewness: 1.5, kurtosis: 4.0, tau0: [300.0]}
sources: {nodes: [[5489]]}
simulation: {duration: 12000.0, burn_in: 300.0, realisations: 16,
             observe: [5489, 8108, 2676, 13, 4834], histogram_bins: 60}
report: {map: true}
