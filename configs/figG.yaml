# Paper Fig. G (full size; about 4 minutes on 2 cores, 250 s measured; the pegase9241
# eigensolve alone takes about 2 minutes): the ratios G3/G2^(3/2) and G4/G2^2 of the
# p-particle Green's functions of the Laplacian against the hop distance to a single
# source, on the European PEGASE grid pegase9241 (stand-in for the paper's PanTaGruEl,
# for which the paper could not compute G4), for 20 random source buses.
#
#   gridnoise run configs/figG.yaml
#   gridnoise report figG.zarr -o figG-report   # green_ratios.png
#
# theory: {green_functions: true} stores sum_s G_p(s, i), p = 1..4 (pu^-1), from
# gridnoise.theory.green_functions (heat-kernel quadrature on the Laplacian's modes). With
# m = 0 (the kuramoto profile: m = 0, d = 1 pu s) and Levy-driven OU feed-in the white-
# noise limit of the cumulants is kappa_p -> p a_p sigma^p tau0^(p-1) d^(1-p) G_p, so
#     skewness -> (3 / 2^(3/2)) a3 (tau0/d)^(1/2) G3 / G2^(3/2),
#     excess kurtosis -> a4 (tau0/d) G4 / G2^2;
# the figure states these prefactors. The store is theory-only (simulation: false); its
# exact cumulants at tau0 = 1e-7 s (far below d/lambda_N = 2e-5 s), divided by the
# prefactors, are overlaid as a check (dashed orange on the median per hop).
#
# What the figure should show: both ratios largest at the source, falling off fast
# (roughly exponentially) over the first hops, then levelling off at small values far away
# (the paper's "decay, then saturate"): short tau0 keeps non-Gaussianity local.
name: figG
seed: 20227
grid: {case: pegase9241}
inertia:
  - {profile: kuramoto}
noise: {model: levy, sigma: 0.05, skewness: 1.0, kurtosis: 2.0, tau0: [1.0e-7]}
sources: {n_sources: [1], placements: 20}
simulation: false
theory: {green_functions: true}
