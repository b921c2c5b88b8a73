# Supplement Fig. S2 (runtime measured on 2 cores below, start-up included): sample noise sequences for a
# short and a long correlation time, with the paper's own construction of the feed-in
# noise (Supplement eq:noise: the OU recursion driven by partially de-symmetrized
# log-normal innovations).
# runtime: ~93 s on 2 cores (AMD EPYC, 2026-12-25, load 7.8: busy, expect less on a quiet machine), of which ~45 s start-up
#
#   gridnoise run configs/figS2.yaml
#   gridnoise report figS2.zarr -o figS2-report   # noise_series.png
#
# simulation.record_noise: K stores K held step values of dP of each job's noise process
# (variable noise_series over step, noise_dt in s), drawn from the job's seed on a stream
# of its own. The short run on case118 is only there to carry them.
#
# What the figure should show (noise_series.png): the tau0 = 2 s sequence wanders slowly,
# the tau0 = 0.1 s one fluctuates fast with rare large positive excursions. In this
# construction the skewness depends on tau0/dt (gridnoise.noise.LognormalNoise): at
# dt = 5 ms a3 = 1.3, a4 = 5.5 for tau0 = 0.1 s and a3 = 0.29, a4 = 0.28 for tau0 = 2 s
# (the titles give those measured over each whole run).
name: figS2
seed: 20226
grid: {case: case118}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: lognormal, sigma: 0.05, log_std: 1.0, asymmetry: 1.0, tau0: [2.0, 0.1]}
sources: {n_sources: [1], placements: 1}
simulation: {dt: 0.005, duration: 40.0, burn_in: 5.0, realisations: 2, record_noise: 6000}
