# Paper Fig. 1, reduced (30-33 s measured on 2 cores with a load average of 7 from other work): configs/fig1.yaml on pegase2869
# (bus 1889, a 1524 MW plant at the southern edge of its map, loses 900 MW). Same figures.
#
#   gridnoise run configs/fig1-small.yaml
#   gridnoise report fig1-small.zarr -o fig1-small-report
name: fig1-small
seed: 20221
grid: {case: pegase2869}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
  - {profile: realistic}
disturbance: {bus: 1889, delta_p: 900.0, at: 0.0, window: 0.5, duration: 2.5, dt: 0.002}
