# Supplement Fig. S1, left panel (2.0 min of CPU, 123 s user time, measured on 2 cores
# with --workers 1; 12 min wall there under a load of ~10): 8 realisations of 600 s;
# variance and skewness per node, exact theory against simulation, for a single noisy
# node of the GB grid with the inverse correlation time inside the Laplacian spectrum,
# lambda_2 < 1/tau0 < lambda_N
# (merged GB: lambda_2 = 0.061 pu, lambda_N = 6.0e4 pu; tau0 = 1 s).
#
#   gridnoise run configs/figS1-inside.yaml
#   gridnoise report figS1-inside.zarr -o figS1-inside-report   # theory_vs_simulation.png
#
# What the figure should show (theory_vs_simulation.png): every node on the diagonal,
# variance over three decades and skewness, within the error bars; summary.md gives the
# fraction of nodes within 2 standard errors (about 0.95 means agreement).
# Measured (seed 20224): variance 1.00 and skewness 1.00 of the 2155 nodes within 2σ
# (variance mean z = +1.3: every node ~12 % high together, the realised noise's variance);
# the excess kurtosis 0.865 (flagged): the realised a4 = 15.7 against 18.9 pulls every
# node low together (the common-mode-corrected kurtosis: 0.972 within 2σ).
name: figS1-inside
seed: 20224
grid: {case: gb, merge_below: 1.0e-4}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.05, skewness: -1.4, kurtosis: 18.9, tau0: [1.0]}
sources: {n_sources: [1], placements: 1}
simulation: {dt: 0.01, duration: 600.0, burn_in: 50.0, realisations: 8}
