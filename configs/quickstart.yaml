# gridnoise quickstart: a small sweep on the IEEE 118-bus grid (24 jobs). The first run
# also compiles the kernels, once (about 35 s of CPU; `gridnoise run` says so).
# runtime: ~3.9 min on 2 cores (AMD EPYC, 2026-12-25, load 24.2: busy, expect less on a quiet machine), of which ~110 s start-up
#
#   gridnoise run configs/quickstart.yaml        # writes quickstart.zarr
#   gridnoise show quickstart.zarr
#   gridnoise report quickstart.zarr -o quickstart-report
#
# Change keys without editing this file (dotted keys, YAML values, list entries by index):
#   gridnoise run configs/quickstart.yaml noise.tau0=[1,2] simulation.realisations=32
#   gridnoise config configs/quickstart.yaml inertia.0.m=2   # prints the effective config
#
# Every key is checked when the file is read: an unknown key, a wrong type or an
# out-of-range value stops the run with a one-line message naming the key (exit code 2),
# before anything is written.

name: quickstart          # default store: quickstart.zarr (letters, digits, . _ -)
seed: 20221               # root seed: every job's random stream derives from it and the
                          # job's position in the parameter space (not from scheduling)

grid:                     # a shipped case (`gridnoise grids` lists them) ...
  case: case118           # ... or `file: path/to/case.m` (a MATPOWER case file)
  kron: negative          # negative (default) | zero_injection | generators | none
  # merge_below: 1.0e-4   # merge buses joined by branches with |x| below this (pu)

inertia:                  # sweep axis `inertia`: one entry per profile
  - {profile: homogeneous, m: 1.0, d: 0.5}   # m (pu s^2) and d (pu s) at every bus
  - {profile: realistic}                     # generators m = 2HS/(w0 S_base), loads m = 0;
                                             # droop: 0.05 (default) primary control adds
                                             # S_n/(R w0 S_base) to machine damping, 0: none
  # - {profile: low_inertia, fraction: 0.5}  # half the generators inverter-connected
  #   (grid-following, m = 0); add m_v: 4, d_v: 20 for grid-forming inverters: virtual
  #   inertia constant m_v (s) and damping d_v (pu per pu frequency) on the converter rating
  # - {profile: kuramoto}                    # m = 0, d = 1 everywhere
  # - {profile: file, path: machines.csv}    # CSV with columns bus, m, d
  # add `label: NAME` to any entry to name it on the axis

noise:                    # feed-in fluctuations dP at every source bus
  model: levy             # levy: OU driven by a Levy process (a3, a4 independent of dt)
                          # lognormal: the paper's construction (log_std, asymmetry)
  sigma: 0.05             # stationary standard deviation of dP (pu)
  skewness: -0.5          # standardized skewness a3 of dP (or a list: one per tau0)
  kurtosis: 2.0           # excess kurtosis a4 of dP; needs a3^2 <= (8/9) a4 (or a list)
  tau0: [0.2, 5.0]        # sweep axis `tau0`: correlation times (s); the step below
                          # resolves tau0 >= 20 dt (a coarser dt is warned about)

sources:                  # sweep axes `n_sources` and `placement`
  n_sources: [1, 4, 16]   # M independent sources
  placements: 2           # random draws of M distinct buses per M
  candidates: all         # all | generators | loads | renewables (static generators,
                          # or mpc.genfuel wind/solar/...; `gridnoise grid` counts them)
  # placement: clustered  # uniform (default) | clustered: M candidates within `radius`
  # radius: 2             #   hops of a random centre (sources in one region)
  nested: true            # the sources of a smaller M are among those of a larger M
  # or explicit sets of bus numbers instead: nodes: [[12], [3, 40]]
  # correlation: [0, 0.3]   # rho in [0, 1): dP_s = sqrt(rho) C + sqrt(1-rho) I_s, a common
  #   # factor C shared by all sources (each dP_s keeps sigma, a3, a4); a value
  #   # or a list (sweep axis `correlation`); omitted: independent sources, no axis

simulation:               # `simulation: false` maps the space with the theory alone
  dynamics: nonlinear     # nonlinear (eq:generators) | linear (eq:swinglin)
  scheme: auto            # auto | rk4 | stiff (auto: RK4 unless the grid is stiff for it)
  dt: 0.01                # time step (s); omit it for the accuracy rule per job:
                          # dt = min(0.01 s, tau0/20, slowest relaxation/100), shortened
                          # to divide duration and burn_in
  duration: 250.0         # simulated time per realisation (s), a whole number of steps
  burn_in: 20.0           # discarded initial transient (s), a whole number of steps
  realisations: 16        # independent realisations per job, integrated together
  # observe: [12, 40]     # buses whose angle is histogrammed (variables histogram,
  # histogram_bins: 60    #   histogram_edges; paper Figs. 4-6)
  # record_noise: 2000    # store this many held steps of dP per job (noise_series; Fig. S2)
  # block: 16            # realisations per block of the kernels (default: at most 64,
  #                       #   split evenly); same bits whatever it is, so not
  #                       #   part of the store's identity: a store resumes with another block

# observables: [angle]     # the default; add `frequency` (frequency deviation theta'/2pi
#   # in Hz at every bus, absolute) and/or `flow` (line-flow deviation in pu, over the new
#   # dimension `line` with coordinates from_bus, to_bus, rating): their moments,
#   # theory, exceedances and upcrossings (docs/dataset.md). `angle` is always in.
# thresholds: {frequency: 0.2, loading: 1.0}   # |df| > 0.2 Hz (exceedance; upcrossings of
#   # +0.2 Hz) and |F0 + dF| > 1.0 x the line's rating (loading_exceedance)
# angle_reference: mean     # mean (default, the plain network mean) | inertia (the centre
#   # of inertia, weights m; d where sum m = 0): the angles' reference in simulation and theory
# limits: {job_seconds: 172800, job_memory: 80%}   # the defaults: wall time (s) and
#   # resident memory of ONE job, enforced on the workers (each job runs in a child process
#   # of its worker); a job past either is killed, recorded failed (`error` names the limit)
#   # and the sweep goes on. job_memory: a size ("4 GiB", "500 MB") or a share of the
#   # worker host's physical memory ("80%"). Not part of the store's identity: a store
#   # resumes under other limits.
# theory: {green_functions: true}   # store sum_s G_p(s, i), p = 1..4 (green_g1..4; Fig. G)
# report: {node_panels: true, map: true}   # extra report figures (Fig. 3) and the bus map
#
# Instead of noise and sources, a deterministic step disturbance (paper Fig. 1; sweep
# axis `inertia` only):
# disturbance: {bus: 69, delta_p: 900.0, at: 0.0, window: 0.5, duration: 2.5, dt: 0.002}
#   # delta_p: MW lost at the bus (case base MVA converts it); windows of `window` s after
#   # `at`; optional scheme (auto | rk4 | stiff) and arrival_fraction (default 0.1)
