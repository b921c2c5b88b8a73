# Paper Fig. 4, reduced (about 6.5 min, 383 s measured on 2 cores on a quiet machine; 655 s
# user time, 30 min wall with --workers 1 under a load of ~10): configs/fig4.yaml on pegase2869,
# tau0 = 50 s (4.4x its slowest relaxation time, 11.3 s), 16 realisations of 2500 s
# (about 400 independent samples: histograms are noisy, the shape and sign flips show).
# Measured (seed 20228; realised noise a3 = 1.35, a4 = 3.05): skewness raw 1.31 +- 0.15
# at the source (theory 1.46), -1.20 +- 0.15 at 20 hops (theory -1.35); common-mode
# corrected 1.459 +- 0.005 and -1.329 +- 0.021; excess kurtosis corrected 3.73 +- 0.03
# (theory 3.78) and 2.93 +- 0.13 (3.14), raw 2.84 +- 0.47 and 2.23 +- 0.43.
#
#   gridnoise run configs/fig4-small.yaml
#   gridnoise report fig4-small.zarr -o fig4-small-report
#
# Observation buses (gridnoise.figures.suggest_observers(grid, op, 5489) on pegase2869):
#   5489 source (G1 > 0); 2071 2 hops (G1 > 0); 1669 20 hops, 51 23 hops, 5107 33 hops
#   (G1 < 0: mirrored distributions).
name: fig4-small
seed: 20228
grid: {case: pegase2869}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.1, skewness: 1.5, kurtosis: 4.0, tau0: [50.0]}
sources: {nodes: [[5489]]}
simulation: {duration: 2500.0, burn_in: 50.0, realisations: 16,
             observe: [5489, 2071, 1669, 51, 5107], histogram_bins: 60}
report: {map: true}
