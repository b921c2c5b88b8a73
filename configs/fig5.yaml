# Paper Fig. 5 (full size; takes hours: about 3.1 h on 2 cores, one job on one core;
# estimated from short runs: 1.2e6 ROS34PW2 steps x 8.3 ms for 9216 nodes x 16
# realisations, plus ~15 min of theory: the state-space eigendecomposition of 10661
# states, extrapolated as N^2.9 from pegase1354 (2.9 s) and pegase2869 (25 s)): as configs/fig4.yaml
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
