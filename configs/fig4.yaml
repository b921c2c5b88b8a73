# Paper Fig. 4 (full size: about 19 min on 2 cores: its one job runs on one worker, its
# integration on both cores as 2 threads; estimated from costs measured end to end,
# python benchmarks/paper_runtimes.py --only fig4 --durations 40 600: this config at 40
# and 600 simulated seconds, 2026-12-24, AMD EPYC Zen 5: 0.087 s per simulated second,
# 1.2e6 RK4 steps of 0.01 s for 9216 nodes x 32 realisations at 339 M node-steps/s, plus
# 103 s for the grid, the Laplacian modes and the theory: 0.32 h; 0.36 h before the sine
# went to Estrin's scheme (each measured on its day, not alongside), 0.42 h before the
# kernels' arrays moved onto cache lines; on one core (--workers 1) 0.72 h then, at
# 0.207 s per simulated second; 8.0 h estimated on the slower AMD EPYC of 2026-12-22):
# normalized distributions of the voltage angle, dtheta / sqrt(<dtheta^2>), at five buses,
# for a single non-Gaussian noise source with a long correlation time, homogeneous inertia
# and damping, on the European PEGASE grid pegase9241 (stand-in for the paper's PanTaGruEl).
#
#   gridnoise run configs/fig4.yaml
#   gridnoise report fig4.zarr -o fig4-report   # angle_distributions_<inertia>_M1.png
#
# The source is bus 5489 (the case's largest plant). simulation.observe lists the
# observation buses; the job histograms the angle there (histogram, histogram_edges).
# They were picked with gridnoise.figures.suggest_observers(grid, op, 5489) by the sign of
# G1(5489, i) = L+ (paper eq:grth), far ones among the buses with |G1| above the median
# of their sign (away from a sign change of G1, where the variance is small):
#   5489  the source                          G1 > 0
#   8108  2 hops, G1 > 0: same distribution as the source
#   2676  44 hops, G1 < 0: mirrored distribution (odd cumulants flip)
#   13    48 hops, G1 < 0: mirrored
#   4834  69 hops, G1 < 0: mirrored
# tau0 = 300 s is long: about 7x the slowest relaxation time (42.5 s for m = 1, d = 0.5).
#
# What the figure should show: five skewed, non-Gaussian distributions that are the same
# up to the sign of dtheta (the last column mirrors the G1 < 0 buses: all collapse onto
# the source's), dashed Gaussian for comparison; the map row marks source and observers.
name: fig4
seed: 20228
grid: {case: pegase9241}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise: {model: levy, sigma: 0.1, skewness: 1.5, kurtosis: 4.0, tau0: [300.0]}
sources: {nodes: [[5489]]}
simulation: {duration: 12000.0, burn_in: 300.0, realisations: 32,
             observe: [5489, 8108, 2676, 13, 4834], histogram_bins: 60}
report: {map: true}
