# Paper Fig. 3 (full size: 37.7 min measured end to end on 2 cores, below): skewness and
# excess kurtosis of the voltage angle per node of the GB transmission
# grid for 1, 40 and 120 independent noise sources, at a long and at a short noise
# correlation time, with the paper's noise: a3 = -0.15, a4 = 0.4 at long tau0; a3 = -1.4,
# a4 = 18.9 at short tau0.
#
#   gridnoise run configs/fig3.yaml            # writes fig3.zarr
#   gridnoise report fig3.zarr -o fig3-report  # node_panels_<inertia>.png is the figure
#
# What the figure should show (node_panels_*.png; blue: long tau0, red: short tau0;
# points with their standard errors: simulation, lines: exact theory of the linearised
# dynamics): with one source
# and long tau0 every node's skewness and kurtosis are close to the injected a3, a4 up to
# the sign of the Green's function G1 (odd cumulants flip far from the source); at short
# tau0 they are much smaller and fall off away from the source; with 40 and 120 sources
# both shrink towards zero (Berry-Esseen). distance_decay_*.png, berry_esseen_*.png and
# theory_vs_simulation.png come with it; summary.md gives the agreement per tau0.
#
# Choices: tau0 = 100 s is long (about 12x the slowest relaxation time d/lambda_2 = 8 s;
# the theory gives |skewness|/|a3| = 0.95 at the median node), tau0 = 0.2 s is short
# against the slow modes (|skewness|/|a3| = 0.15 at the median node); dt = 0.01 s is the
# accuracy step of both and within RK4's stability limit once the GB case's buses joined
# by |x| < 1e-4 pu are merged (0.0116 s; unmerged 0.0045 s). Nested random placements:
# the source of M = 1 is among the 40, which are among the 120; the map row shows them.
# Runtime, measured end to end: `gridnoise run configs/fig3.yaml` (2 local workers, the
# default) took 2260.8 s (37.7 min; 6 jobs, 4452 CPU-s; the largest process 547 MB) on an
# AMD EPYC (Zen 5, AVX-512, 2 cores, 1 MB L2 each, 32 MB L3), 2026-12-24, whose RK4
# kernel ran at 236 M node-steps/s per core on GB in the same session
# (python benchmarks/integrator.py --quick); a few short test runs shared the machine
# for some minutes. On the slower AMD EPYC of 2026-12-22 (its
# kernel at 19.7 M on GB) the same config was estimated at 6.7 h from its costs measured
# at 40 and 120 simulated seconds (python benchmarks/paper_runtimes.py --only fig3: 0.80 s
# per simulated second per job plus 75 s per job), about 2.2 h at 60 M.
# The reduced variant: 11 min.
name: fig3
seed: 20223
grid: {case: gb, merge_below: 1.0e-4}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
noise:
  model: levy
  sigma: 0.05
  tau0: [100.0, 0.2]            # long, short (s)
  skewness: [-0.15, -1.4]       # a3 per tau0 (the paper's)
  kurtosis: [0.4, 18.9]         # a4 per tau0
sources: {n_sources: [1, 40, 120], placements: 1, nested: true}
simulation: {dt: 0.01, duration: 10000.0, burn_in: 200.0, realisations: 64}
report: {node_panels: true, map: true}
