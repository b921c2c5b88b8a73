# Berry–Esseen under correlated sources on the IEEE 300-bus grid (issue 13). Full size:
# RUNTIME-FULL
#
#   gridnoise run configs/correlated-sources.yaml && gridnoise report correlated-sources.zarr
#
# M = 1 … 64 Lévy-OU sources (a3 = −1.5, a4 = 6) sharing a common factor,
# δP_s = √ρ C + √(1−ρ) I_s with ρ = 0, 0.1, 0.3 (sweep axis `correlation`; C and every
# I_s carry σ and ã_p = a_p/(ρ^{p/2} + (1−ρ)^{p/2}), so each δP_s keeps σ, a3, a4), 8
# nested placements per M, the same at every ρ and τ0. τ0 = 200 s is long against the
# slowest relaxation d/λ₂ = 6.3 s of case300 at m = 1, d = 0.5 (`gridnoise grid case300`),
# τ0 = 0.5 s short; 336 jobs of 128 realisations × 2,000 s on 299 buses. The report draws
# |skewness| and excess kurtosis against M per ρ (berry_esseen_correlated_*.png) with the
# saturation levels the theory predicts, and tabulates slopes and fitted saturations.
# configs/correlated-sources-small.yaml is a reduced variant.
name: correlated-sources
seed: 300
grid: {case: case300}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.01, skewness: -1.5, kurtosis: 6.0, tau0: [0.5, 200.0]}
sources:
  n_sources: [1, 2, 4, 8, 16, 32, 64]
  placements: 8
  nested: true
  correlation: [0.0, 0.1, 0.3]
simulation: {dynamics: linear, dt: 0.01, duration: 2000.0, burn_in: 40.0, realisations: 128}
