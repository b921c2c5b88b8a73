# Paper Fig. G, reduced (about 40 s, measured on 2 cores): configs/figG.yaml on pegase2869
# with 5 random source buses. Same figure (green_ratios.png) and expectations.
#
#   gridnoise run configs/figG-small.yaml
#   gridnoise report figG-small.zarr -o figG-small-report
name: figG-small
seed: 20227
grid: {case: pegase2869}
inertia:
  - {profile: kuramoto}
noise: {model: levy, sigma: 0.05, skewness: 1.0, kurtosis: 2.0, tau0: [1.0e-7]}
sources: {n_sources: [1], placements: 5}
simulation: false
theory: {green_functions: true}
