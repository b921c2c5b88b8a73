# Supplement Fig. S1, right panel (2.4 min of CPU, 133 s user time, measured on 2 cores
# with --workers 1; 8.4 min wall, 444 s for its job, under a load of 6-9): as
# figS1-inside.yaml but with 1/tau0 above the spectrum, lambda_N < 1/tau0 (merged GB:
# lambda_N = 6.0e4 pu; tau0 = 1e-5 s, i.e. 1/tau0 = 1e5). The step dt = 0.01 s is much
# longer than tau0: the integrator holds the exact step average of the Levy-driven OU
# noise, which is exact in this white-noise limit to O(dt^2) (dt is set by hand: the
# accuracy rule would ask for tau0/20).
#
#   gridnoise run configs/figS1-above.yaml
#   gridnoise report figS1-above.zarr -o figS1-above-report   # theory_vs_simulation.png
#
# What the figure should show: variances on the diagonal; skewness and kurtosis are
# suppressed (the standardized skewness vanishes as tau0^(1/2) in this limit), theory and
# simulation agree within the error bars around small values.
# Measured (seed 20225, 16 x 600 s): variance every one of the 2155 nodes within 2 sigma
# (median simulated/theory 1.001, 5-95 % 0.992...1.041, error 4.8 %); skewness suppressed
# (simulated -0.095...+0.105 against the injected -1.4; theory 0.0015, at most 0.0041),
# 0.985 within 2 sigma: the nodes sit +0.067 off together (median; error 0.10), the slow
# mode's finite sample (16 x 550 s / 4.61 s = 1909 independent values: sqrt(6/1909) = 0.056
# common to all nodes); excess kurtosis 0.976 within 2 sigma (median 0.19, error 0.30,
# theory 2e-5). With 8 realisations (954 values) the common offset was +0.18 (error 0.09)
# and only 0.596 of the nodes were within 2 sigma, the variance 0.928.
name: figS1-above
seed: 20225
grid: {case: gb, merge_below: 1.0e-4}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.05, skewness: -1.4, kurtosis: 18.9, tau0: [1.0e-5]}
sources: {n_sources: [1], placements: 1}
simulation: {dt: 0.01, duration: 600.0, burn_in: 50.0, realisations: 16}
