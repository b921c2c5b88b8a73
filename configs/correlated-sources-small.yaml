# Berry–Esseen under correlated sources on the IEEE 300-bus grid, reduced (issue 13;
# measured 8 min 41 s wall on 2 cores shared with other work, load average 9-12:
# 490 s for the 32 jobs with --workers 2, 223 CPU s):
#
#   gridnoise run configs/correlated-sources-small.yaml
#   gridnoise report correlated-sources-small.zarr
#
# configs/correlated-sources.yaml with M = 1, 4, 16, 64, 2 nested placements, ρ = 0 and
# 0.3 and 16 realisations of 200 s at τ0 = 0.5 s and 10 s: the slowest relaxation time of
# case300 at m = 1, d = 0.5 is d/λ₂ = 6.3 s (`gridnoise grid case300`), so 10 s is the
# longer side (about 290 independent samples per job; the full config's 200 s is the long
# limit), 0.5 s short. The sources share a common factor: δP_s = √ρ C + √(1−ρ) I_s (sweep
# axis `correlation`, the same placements at every ρ). The report draws
# berry_esseen_correlated_homogeneous_m_1.0_d_0.5.png (docs/paper.md, "Berry–Esseen under
# correlated sources") and tabulates per ρ the small-M slopes, the saturation S of
# |skewness| ≈ A M^-1/2 + S and kurtosis ≈ A M^-1 + S, and the level the theory predicts
# where the common factor dominates (its response's standardized cumulants:
# ã_p = a_p/(ρ^{p/2} + (1−ρ)^{p/2}) at long τ0).
name: correlated-sources-small
seed: 300
grid: {case: case300}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.01, skewness: -1.5, kurtosis: 6.0, tau0: [0.5, 10.0]}
sources:
  n_sources: [1, 4, 16, 64]
  placements: 2
  nested: true
  correlation: [0.0, 0.3]
simulation: {dynamics: linear, dt: 0.01, duration: 200.0, burn_in: 20.0, realisations: 16}
