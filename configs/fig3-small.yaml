# Paper Fig. 3, reduced (about 7 min of CPU, 417 s user time, measured on 2 cores with
# --workers 2; 15 min wall, 905 s for the 4 jobs, under a load of 6-9; 8 realisations took
# 334 s user time): configs/fig3.yaml with 1 and 10 sources instead of 1, 40 and 120,
# 16 realisations of 600 s.
#
# Time scales of the merged GB grid (gridnoise grid gb --merge-below 1e-4): slowest
# relaxation time 4.61 s, damping time m/d = 2 s, fastest mode period 0.004 s.
# - Long tau0 = 50 s: 11x the slowest relaxation time, so the angles follow the noise
#   quasi-statically and every node carries a3, a4 (universality). 16 x 550 s / 50 s = 176
#   independent noise values: the raw per-node values carry the realisation's error
#   (sqrt(6/176) = 0.18 on the skewness against a3 = -0.15) as a block; the common-mode-
#   corrected rows (analysis.corrected_cumulants) remove it. Measured (seed 20223, M = 1):
#   realised noise a3 = +0.186 (the target's opposite sign), a4 = 0.662; raw skewness
#   median +0.217 (rms 0.356 from the theory), corrected -0.175 against theory -0.131
#   (|corrected| 0.18 against 0.135 on both plateaus; rms 0.069; every node within 2 sigma,
#   mean z -0.18), jackknife error median 0.047: still above a quarter of the effect
#   (0.033). Doubling the samples did not shrink it (0.046 at 8 realisations): the
#   correction divides by the realised a3, whose sampling error (0.18) exceeds a3. The
#   corrected kurtosis now works: median 0.372 against theory 0.319 (rms 0.121, raw 0.288),
#   jackknife error median 0.053, below a quarter of the effect (0.080), 0.999 of the nodes
#   within 2 sigma. At M = 10 the theory is ~0.03 (skewness), ~0.06 (kurtosis) and the
#   corrected values scatter (rms 0.62 and 13; realised a4 = 0.197): M > 1 corrects only in
#   part.
# - Short tau0 = 0.2 s: short against the slowest relaxation and damping times (the
#   paper's regime where the non-Gaussianity decays with distance from the source), but
#   NOT white noise against the fastest mode (0.004 s): at tau0 << 0.004 s the standardized
#   skewness vanishes as tau0^(1/2) everywhere (configs/figS1-above.yaml), so there would
#   be no decay to see.
#   Measured (M = 1): decay length 14.8 hops (95 % CI 12.0...19.1) for the skewness against
#   13.9 (9.9...23.7) from the theory, 10.3 (9.1...11.8) for the kurtosis against 9.9
#   (8.4...12.1).
#
#   gridnoise run configs/fig3-small.yaml
#   gridnoise report fig3-small.zarr -o fig3-small-report   # node_panels_*.png
name: fig3-small
seed: 20223
grid: {case: gb, merge_below: 1.0e-4}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise:
  model: levy
  sigma: 0.05
  tau0: [50.0, 0.2]
  skewness: [-0.15, -1.4]
  kurtosis: [0.4, 18.9]
sources: {n_sources: [1, 10], placements: 1, nested: true}
simulation: {dt: 0.01, duration: 600.0, burn_in: 50.0, realisations: 16}
report: {node_panels: true, map: true}
