# Paper Fig. 3, reduced (about 11 min, measured on 2 cores): configs/fig3.yaml with 1, 10 and
# 30 sources instead of 1, 40 and 120 (the theory of 120 sources alone takes ~10 min of
# CPU here), a long tau0 of 20 s and 16 realisations of 1500 s. Same grid, noise and
# figure; the long-tau0 simulation is noisy (about 600 independent samples: standard
# error of the skewness ~0.1 against a3 = -0.15), the theory circles show the expectation.
#
#   gridnoise run configs/fig3-small.yaml
#   gridnoise report fig3-small.zarr -o fig3-small-report   # node_panels_*.png
name: fig3-small
seed: 20223
grid: {case: gb, merge_below: 1.0e-4}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise:
  model: levy
  sigma: 0.05
  tau0: [20.0, 0.2]
  skewness: [-0.15, -1.4]
  kurtosis: [0.4, 18.9]
sources: {n_sources: [1, 10, 30], placements: 1, nested: true}
simulation: {dt: 0.01, duration: 1500.0, burn_in: 50.0, realisations: 16}
report: {node_panels: true, map: true}
