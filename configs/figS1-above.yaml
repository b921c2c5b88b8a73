# Supplement Fig. S1, right panel (about 3.5 min, measured on 2 cores): as figS1-inside.yaml but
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
name: figS1-above
seed: 20225
grid: {case: gb, merge_below: 1.0e-4}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.05, skewness: -1.4, kurtosis: 18.9, tau0: [1.0e-5]}
sources: {n_sources: [1], placements: 1}
simulation: {dt: 0.01, duration: 2000.0, burn_in: 50.0, realisations: 16}
