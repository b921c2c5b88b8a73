# Paper Fig. 1 (full size; about 1 minute on 2 cores, 52 s measured; the reduced variant
# on pegase2869 takes 30 s): the wave that follows the abrupt loss of 900 MW at one
# plant, on the European PEGASE grid pegase9241 (stand-in for PanTaGruEl;
# bus 1889, a 1510 MW plant at the western edge of the case's map, stands in for the
# paper's Iberian plant).
#
#   gridnoise run configs/fig1.yaml
#   gridnoise report fig1.zarr -o fig1-report   # rocof_maps_<inertia>.png, arrival_time.png
#
# disturbance: replaces noise and sources. From the operating point, the injection of
# `bus` drops by delta_p MW (900 MW / 100 MVA = 9 pu) at t = `at`; the nonlinear swing
# equations are integrated for `duration` s and every node's largest |d2theta/dt2| (RoCoF,
# rad/s^2) is stored per window of `window` s after the step (max_rocof over window,
# node), with its arrival time (first time |RoCoF| reaches arrival_fraction of the node's
# own maximum; arrival_time, s after the step) and largest frequency deviation (Hz). The
# sweep axis is `inertia`: one job per profile. dt = 2 ms resolves the wave front (RK4 for
# the homogeneous profile, the L-stable ROS34PW2 for the realistic one with its
# first-order load buses).
#
# What the figure should show (rocof_maps_*.png, 0-0.5, ..., 2-2.5 s): the RoCoF is
# largest at the lost plant (-delta_p/m there at t = 0+, Newton's law, see summary.md)
# and spreads over the grid as a wave, weaker and later with distance; arrival_time.png:
# arrival times grow with the hop distance from the plant.
name: fig1
seed: 20221
grid: {case: pegase9241}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
  - {profile: realistic}
disturbance: {bus: 1889, delta_p: 900.0, at: 0.0, window: 0.5, duration: 2.5, dt: 0.002}
