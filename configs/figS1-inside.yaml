# Supplement Fig. S1, left panel (about 3 min, measured on 2 cores): variance and skewness per
# node, exact theory against simulation, for a single noisy node of the GB grid with the
# inverse correlation time inside the Laplacian spectrum, lambda_2 < 1/tau0 < lambda_N
# (merged GB: lambda_2 = 0.061 pu, lambda_N = 6.0e4 pu; tau0 = 1 s).
#
#   gridnoise run configs/figS1-inside.yaml
#   gridnoise report figS1-inside.zarr -o figS1-inside-report   # theory_vs_simulation.png
#
# What the figure should show (theory_vs_simulation.png): every node on the diagonal,
# variance over three decades and skewness, within the error bars; summary.md gives the
# fraction of nodes within 2 standard errors (about 0.95 means agreement).
name: figS1-inside
seed: 20224
grid: {case: gb, merge_below: 1.0e-4}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.05, skewness: -1.4, kurtosis: 18.9, tau0: [1.0]}
sources: {n_sources: [1], placements: 1}
simulation: {dt: 0.01, duration: 2000.0, burn_in: 50.0, realisations: 16}
