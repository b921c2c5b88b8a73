# Paper Fig. 4 (full size; takes hours: about 2.6 h on 2 cores, one job on one core;
# estimated from short runs: 1.2e6 RK4 steps x 7.7 ms for 9216 nodes x 32 realisations,
# plus 2.3 min for the Laplacian modes and the theory): normalized
# distributions of the voltage angle, dtheta / sqrt(<dtheta^2>), at five buses, for a
# single non-Gaussian noise source with a long correlation time, homogeneous inertia and
# damping, on the European PEGASE grid pegase9241 (stand-in for the paper's PanTaGruEl).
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
