# Sources at the renewable buses of pegase1354 (its 52 static generators), with and without
# the machines' primary control (issue #13): the `realistic` profile's 5 % droop adds
# S_n/(R w0 S_base) to every machine's damping (about 7x the machine damping gamma m).
# RUNTIME_PLACEHOLDER
#
#   gridnoise run configs/renewables.yaml
#   gridnoise report renewables.zarr -o renewables-report
name: renewables
seed: 20313
grid: {case: pegase1354}
inertia:
  - {profile: realistic}                          # droop 5 % (the default)
  - {profile: realistic, droop: 0, label: no-droop}   # the machines without primary control
noise: {model: levy, sigma: 0.05, skewness: 1.0, kurtosis: 3.0, tau0: [1.0]}
sources: {n_sources: [1, 4, 16], placements: 2, candidates: renewables, nested: true}
simulation: {duration: 120.0, burn_in: 20.0, realisations: 8}
