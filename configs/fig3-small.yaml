# Paper Fig. 3, reduced (5.6 min of CPU, 334 s user time, measured on 2 cores with
# --workers 1; 22 min wall there while other runs kept the load at ~10): configs/fig3.yaml
# with 1 and 10 sources instead of 1, 40 and 120, 8 realisations of 600 s.
#
# Time scales of the merged GB grid (gridnoise grid gb --merge-below 1e-4): slowest
# relaxation time 4.61 s, damping time m/d = 2 s, fastest mode period 0.004 s.
# - Long tau0 = 50 s: 11x the slowest relaxation time, so the angles follow the noise
#   quasi-statically and every node carries a3, a4 (universality). 8 x 550 s / 50 s = 88
#   independent noise values: the raw per-node values carry the realisation's error
#   (sqrt(6/88) = 0.26 on the skewness against a3 = -0.15) as a block; the common-mode-
#   corrected rows (analysis.corrected_cumulants) remove it. Measured (seed 20223, M = 1):
#   realised noise a3 = -0.295, a4 = 0.22; raw skewness median -0.235 (rms 0.116 from the
#   theory), corrected -0.119 against theory -0.131 (rms 0.014), jackknife error median
#   0.046: above a quarter of the effect (0.033), so 2x the samples would be needed. The
#   corrected kurtosis is not usable here (error median 5.1: the realised a4 = 0.22 of 88
#   samples is too close to 0 to divide by); at M = 10 the theory is ~0.03 (skewness),
#   ~0.06 (kurtosis) and the corrected values scatter (rms 3.3): M > 1 corrects only in part.
# - Short tau0 = 0.2 s: short against the slowest relaxation and damping times (the
#   paper's regime where the non-Gaussianity decays with distance from the source), but
#   NOT white noise against the fastest mode (0.004 s): at tau0 << 0.004 s the standardized
#   skewness vanishes as tau0^(1/2) everywhere (configs/figS1-above.yaml), so there would
#   be no decay to see.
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
simulation: {dt: 0.01, duration: 600.0, burn_in: 50.0, realisations: 8}
report: {node_panels: true, map: true}
