# Frequency and line-flow statistics on pegase1354 (issue 12): a small sweep that writes
# every observable variable (frequency_*, flow_*, exceedances, upcrossings, their theory).
# Runtime: 98.7 s for the 4 jobs (105.6 s wall with start-up, 155 CPU s) on this project's
# 2 cores, quiet machine, warm numba cache; the exact frequency theory takes the modal route
# for these uniform m, d (an earlier, pre-modal run took 704 s).
#
#   gridnoise run configs/observables-small.yaml    # writes observables-small.zarr
#   gridnoise report observables-small.zarr -o observables-report

name: observables-small
seed: 12

grid:
  case: pegase1354

inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}

noise:
  model: levy
  sigma: 0.05
  skewness: 1.0
  kurtosis: 3.0
  tau0: [0.5, 5.0]

sources:
  n_sources: [1, 8]
  placements: 1
  candidates: generators

simulation:
  dynamics: nonlinear
  scheme: rk4
  dt: 0.01
  duration: 60.0
  burn_in: 10.0
  realisations: 8

observables: [angle, frequency, flow]
thresholds: {frequency: 0.0005, loading: 0.8}   # Hz (about 2 standard deviations here); fraction of RATE_A

report:
  map: true     # stores the bus positions, so `gridnoise report` draws the line map
