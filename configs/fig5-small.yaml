# Paper Fig. 5, reduced (about 6 min, 357 s measured on 2 cores on a quiet machine; 494 s
# user time, 8.6 min wall with --workers 1 under a load of ~2): configs/fig4-small.yaml with the
# realistic inertia profile (pegase2869, ROS34PW2), 16 realisations of 1500 s.
#
# Measured (seed 20229; realised a3 = 1.69, a4 = 4.0): skewness corrected 1.526 +- 0.004
# at the source (theory 1.524), -1.610 +- 0.017 at 20 hops (-1.603); raw 1.72 +- 0.20 and
# -1.81 +- 0.20; excess kurtosis corrected 4.24 +- 0.06 (theory 4.20).
#
#   gridnoise run configs/fig5-small.yaml
#   gridnoise report fig5-small.zarr -o fig5-small-report
name: fig5-small
seed: 20229
grid: {case: pegase2869}
inertia:
  - {profile: realistic}
noise: {model: levy, sigma: 0.1, skewness: 1.5, kurtosis: 4.0, tau0: [50.0]}
sources: {nodes: [[5489]]}
simulation: {duration: 1500.0, burn_in: 50.0, realisations: 16,
             observe: [5489, 2071, 1669, 51, 5107], histogram_bins: 60}
report: {map: true}
