# Paper Fig. 5, reduced (about 6 min, 357 s measured on 2 cores): configs/fig4-small.yaml with the
# realistic inertia profile (pegase2869, ROS34PW2), 16 realisations of 1500 s.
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
