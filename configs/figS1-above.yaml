# Supplement Fig. S1, right panel (1.9 min of CPU, 115 s user time, measured on 2 cores
# with --workers 1; 11 min wall there under a load of ~10): as figS1-inside.yaml but
# with 1/tau0 above the spectrum, lambda_N < 1/tau0 (merged GB: lambda_N = 6.0e4 pu;
# tau0 = 1e-5 s, i.e. 1/tau0 = 1e5). The step dt = 0.01 s is much longer than tau0: the
# integrator holds the exact step average of the Levy-driven OU noise, which is exact in
# this white-noise limit to O(dt^2) (dt is set by hand: the accuracy rule would ask for
# tau0/20).
#
#   gridnoise run configs/figS1-above.yaml
#   gridnoise report figS1-above.zarr -o figS1-above-report   # theory_vs_simulation.png
#
# What the figure should show: variances on the diagonal; skewness and kurtosis are
# suppressed (the standardized skewness vanishes as tau0^(1/2) in this limit), theory and
# simulation agree within the error bars around small values.
# Measured (seed 20225, 8 x 600 s): variance 0.928 of 2155 nodes within 2 sigma (about 5 %
# low together: the coarse dt); skewness suppressed (|simulated| <= 0.3 against the
# injected 1.4; theory 0.0015) but only 0.596 within 2 sigma (flagged): every node sits
# +0.18 (median, error 0.09) off together, the slow mode's finite sample (8 x 550 s /
# 4.61 s = 954 independent values: sqrt(6/954) = 0.08 common to all nodes).
name: figS1-above
seed: 20225
grid: {case: gb, merge_below: 1.0e-4}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.05, skewness: -1.4, kurtosis: 18.9, tau0: [1.0e-5]}
sources: {n_sources: [1], placements: 1}
simulation: {dt: 0.01, duration: 600.0, burn_in: 50.0, realisations: 8}
