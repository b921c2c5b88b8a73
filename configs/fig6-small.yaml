# Paper Fig. 6, reduced (about 7 min of CPU, 429 s user time, measured on 2 cores with
# --workers 2; 17 min wall for its one job under a load of 6-9): configs/fig5-small.yaml with
# 30 random independent sources instead of 381 (on pegase2869 the theory costs ~3 s per
# source), 16 realisations of 1000 s.
#
# Measured (seed 20230; realised noise a3 = 1.41, a4 = 3.46, mean over the 30 sources, against
# 1.5, 4; per source a4 = 1.65 ... 6.73): at M = 1 (fig5-small.yaml) every observer has skewness
# +-1.5 and excess kurtosis 4.3; at M = 30 (skewness +- stderr, theory):
#   bus 5489 (1 hop to a source)   skew  0.30 +- 0.20 (0.27)   kurt 1.72 +- 0.50 (0.79)
#   bus 2071 (2 hops)              skew  0.28 +- 0.19 (0.25)   kurt 1.64 +- 0.48 (0.77)
#   bus 1669 (5 hops)              skew -0.012 +- 0.097 (0.065) kurt 0.044 +- 0.085 (0.27)
#   bus 51 (2 hops)                skew  0.090 +- 0.095 (0.19)  kurt 0.052 +- 0.094 (0.37)
#   bus 5107 (15 hops)             skew  0.007 +- 0.099 (0.07)  kurt 0.086 +- 0.081 (0.28)
# Over the 2869 nodes: theory median |skewness| 0.21 and kurtosis 0.22 (Berry-Esseen:
# 1.5/sqrt(30) = 0.27, 4/30 = 0.13 for equal weights); within 2 sigma: variance 1.0,
# skewness 1.0, kurtosis 0.817 (flagged; common-mode-corrected 0.991). The observers'
# kurtosis sits off the theory by 1.8 sigma (high, 1-2 hops from a source) to 3.4 sigma
# (low, bus 51); the skewness is within 1.1 sigma at all five.
#
#   gridnoise run configs/fig6-small.yaml
#   gridnoise report fig6-small.zarr -o fig6-small-report   # ..._M30.png
name: fig6-small
seed: 20230
grid: {case: pegase2869}
inertia:
  - {profile: realistic}
noise: {model: levy, sigma: 0.1, skewness: 1.5, kurtosis: 4.0, tau0: [50.0]}
sources: {n_sources: [30], placements: 1}
simulation: {duration: 1000.0, burn_in: 50.0, realisations: 16,
             observe: [5489, 2071, 1669, 51, 5107], histogram_bins: 60}
report: {map: true}
