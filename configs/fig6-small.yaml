# Paper Fig. 6, reduced (about 7 min, 415 s measured on 2 cores): configs/fig5-small.yaml with 30
# random independent sources instead of 381 (on pegase2869 the theory costs ~3 s per
# source), 16 realisations of 1000 s.
#
#   gridnoise run configs/fig6-small.yaml
#   gridnoise report fig6-small.zarr -o fig6-small-report   # ..._M30.png
name: fig6-small
seed: 20230
grid: {case: pegase2869}
inertia:
  - {profile: realistic}
noise: {model: levy, sigma: 0.1, skewness: 1.5, kurtosis: 4.0, tau0: [50.0]}
sources: {n_sources: [30], placements: 1}
simulation: {duration: 1000.0, burn_in: 50.0, realisations: 16,
             observe: [5489, 2071, 1669, 51, 5107], histogram_bins: 60}
report: {map: true}
