# Distance decay of non-Gaussianity from one source, theory only (issue 6; paper Fig. G).
#
#   gridnoise run configs/distance-decay-theory.yaml && gridnoise report distance-decay-theory.zarr
#
# One Lévy-OU source at 16 random buses of the IEEE 300-bus grid, for a short and a long
# correlation time, inertialess (Kuramoto, m = 0, d = 1) and homogeneous inertia. Short τ0:
# standardized skewness and kurtosis decay with hop distance (p-particle Green's
# functions; the report fits a finite decay length with its CI); long τ0: they stay at
# the noise's a3, a4 (up to the sign of G1) over the whole grid. 64 jobs, about 40 s on
# 2 cores. Measured (seed 17, 16 placements drawn without repeats): short-τ0 decay length of
# |skewness| 7.9 hops (95% CI 4.8 … 22) for m = 0, 3.4 hops (2.8 … 4.3) for m = 1; of the
# excess kurtosis 6.5 (5.1 … 8.9) and 5.0 (4.5 … 5.7) hops; long τ0: no decay (fitted length ∞).
name: distance-decay-theory
seed: 17
grid: {case: case300}
inertia:
  - {profile: kuramoto}
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.01, skewness: -1.4, kurtosis: 18.9, tau0: [0.001, 1000.0]}
sources: {n_sources: [1], placements: 16}
simulation: false
