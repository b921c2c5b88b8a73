# Sources at the renewable buses of pegase1354 (its 52 static generators), with and without
# the machines' primary control (issue #13): the `realistic` profile's 5 % droop adds
# S_n/(R w0 S_base) to every machine's damping (about 7x the machine damping gamma m).
# Runtime measured: 25 min 56 s wall with --workers 1 (1524 s for the 12 jobs, 446 CPU s) on
# 2 cores shared with other work (load average 9-13; another sweep ran beside it for 20
# of the 26 min); about 37 CPU s per job.
# Redrawn (python -m gridnoise.docs, --workers 1, load 5-9 beside two other runs): 738 s for
# the 12 jobs, 13 min 18 s in all, the same numbers as below.
# Result (docs/paper.md, "Sources at renewable buses, with primary control"): droop cuts the
# slowest relaxation from 6.65 s to 0.87 s (`gridnoise grid pegase1354 --inertia
# realistic`), below tau0 = 1 s, so the angles follow the feed-in's non-Gaussianity:
# typical-node |skewness| at M = 1 is 1.18 (theory 1.06) with droop, 0.46 (0.47) without.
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
