"""The dataset contract: dimensions and variables of a gridnoise store, with their units.

One place says what a store holds: the job templates (:mod:`gridnoise.jobs`) build each
job's result from :data:`VARIABLES`, and the readers (:mod:`gridnoise.analysis`,
:mod:`gridnoise.figures`, :mod:`gridnoise.report`) name dimensions and variables by the
constants here. A new observable is a new entry in :data:`VARIABLES` (and a group such as
:data:`SIMULATED` if readers handle it as one), filled by the job kind that computes it.

``units`` are UDUNITS-2 strings, as the CF conventions ask (``rad2``, ``rad s-2``, ``Hz2``,
``1/h``, ``1`` for dimensionless); quantities per unit of the case's base (powers, flows,
impedances) are dimensionless, ``1``, and their ``long_name`` says "pu" (``pu`` itself
would parse as a picodalton). ``None`` means no ``units`` attribute (booleans, counts,
node indices). A ``long_name`` with ``{…}`` fields is completed by the template from the
config (e.g. the window length). :func:`pretty_units` writes a unit for an axis label.

Examples
--------
>>> VARIABLES["variance"].attrs()
{'units': 'rad2', 'long_name': 'variance kappa2 of the angle deviation'}
>>> VARIABLES["max_rocof"].dims
('window', 'node')
>>> pretty_units(VARIABLES["variance"].units), pretty_units("1")
('rad²', '')
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "AXES",
    "BRANCH",
    "CONVENTIONS",
    "COORDINATES",
    "DISTURBANCE_DIMS",
    "DISTURBANCE_DISTANCE",
    "DISTURBANCE_VARIABLES",
    "EXPLICIT_PLACEMENT",
    "GREEN",
    "INERTIA",
    "INT_FILL",
    "JOB_DIMS",
    "LAYOUT_DIMS",
    "LINE",
    "LINE_COORDS",
    "MAP_VARIABLES",
    "NODE",
    "NODE_ATTRS",
    "N_SOURCES",
    "CORRELATION",
    "OBSERVABLE_SIMULATED",
    "OBSERVABLE_THEORY",
    "PLACEMENT",
    "PLACEMENT_COORDS",
    "PLACEMENT_VARIABLES",
    "PROFILE_VARIABLES",
    "SIMULATED",
    "SOURCE",
    "CORRECTED",
    "TAU0",
    "THEORY",
    "VARIABLES",
    "Variable",
    "pretty_units",
]

#: The root attribute ``Conventions`` of a store: its units are UDUNITS-2 strings, its
#: variables carry ``units`` and ``long_name``, its coordinates are marked as such.
CONVENTIONS = "CF-1.10"

# --- dimensions ---------------------------------------------------------------------------
INERTIA, TAU0, N_SOURCES, PLACEMENT = "inertia", "tau0", "n_sources", "placement"
#: The axis of ``sources.correlation`` (correlated sources), after ``tau0``; only in stores whose
#: config gives the key (not in :data:`JOB_DIMS`, the dims every noise store has).
CORRELATION = "correlation"
NODE, BRANCH = "node", "branch"
#: A job's noise sources, in the placement's order (``source_noise_*``; length max M).
SOURCE = "source"
#: The prepared branches of a store with line-flow statistics (``observables: [..., flow]``),
#: in the grid's order, oriented from -> to as in the case.
LINE = "line"
#: Sweep dimensions of a noise job (the parameter space, in store order).
JOB_DIMS = (INERTIA, TAU0, N_SOURCES, PLACEMENT)
#: Sweep dimensions of a disturbance job.
DISTURBANCE_DIMS = (INERTIA,)
#: Dimensions of the source layout variables (``is_source``, ``distance``, ...).
LAYOUT_DIMS = (N_SOURCES, PLACEMENT, NODE)
#: ``(units, long_name)`` of the sweep axes' coordinates (``placement``: random draws; an
#: explicit ``sources.nodes`` list is :data:`EXPLICIT_PLACEMENT`).
AXES = {
    INERTIA: ("1", "inertia profile (config entry or its label)"),
    TAU0: ("s", "noise correlation time tau0"),
    CORRELATION: ("1", "correlation rho of the sources' feed-in (common factor)"),
    N_SOURCES: ("1", "number of noise sources M"),
    PLACEMENT: ("1", "random source placement index"),
}
EXPLICIT_PLACEMENT = ("1", "source placement (explicit set index)")
#: Attributes of the ``node`` coordinate (the case's bus numbers).
NODE_ATTRS = {"long_name": "bus number of the case", "units": "1"}
#: Fill value of integer variables (``distance``, ``histogram``) where no job wrote them.
INT_FILL = -1


@dataclass(frozen=True)
class Variable:
    """One store variable of one job: its dimensions, units and ``long_name``."""

    dims: tuple[str, ...]
    units: str | None
    long_name: str

    def attrs(self, **fields) -> dict[str, str]:
        """``{"units": ..., "long_name": ...}``, the long name's ``{…}`` filled from ``fields``."""
        name = self.long_name.format(**fields) if fields else self.long_name
        return (
            {"long_name": name} if self.units is None else {"units": self.units, "long_name": name}
        )


_N = (NODE,)
_L = (LINE,)
_STATISTICS = {  # statistic: (power of the observable's unit, None: dimensionless; long name)
    "mean": ("", "mean {what}"),
    "variance": ("2", "variance kappa2 of the {what}"),
    "skewness": (None, "standardized skewness kappa3/kappa2^1.5 of the {what}"),
    "kurtosis": (None, "standardized excess kurtosis kappa4/kappa2^2 of the {what}"),
}
_OBSERVABLES = {  # observable: (dims, unit, what it is)
    "frequency": (_N, "Hz", "frequency deviation theta'/2pi (absolute)"),
    "flow": (_L, "1", "line-flow deviation (from -> to, pu on the case's base)"),
}


def _moments(name: str) -> dict[str, Variable]:
    """Simulated moments, their standard errors and the exact ones of one observable."""
    dims, unit, what = _OBSERVABLES[name]
    out = {}
    for stat, (power, text) in _STATISTICS.items():
        units = "1" if power is None or unit == "1" else unit + power
        out[f"{name}_{stat}"] = Variable(dims, units, text.format(what=what))
        out[f"{name}_{stat}_stderr"] = Variable(
            dims, units, f"standard error of {name}_{stat} (batch means)"
        )
        if stat != "mean":
            out[f"theory_{name}_{stat}"] = Variable(
                dims, units, "exact stationary " + text.format(what=what) + " (linearised dynamics)"
            )
    return out


def _with_stderr(variables: dict[str, Variable]) -> dict[str, Variable]:
    out = dict(variables)
    for key, v in variables.items():
        out[f"{key}_stderr"] = Variable(v.dims, v.units, f"standard error of {key} (batch means)")
    return out


#: Every variable a job kind writes, by name.
VARIABLES: dict[str, Variable] = {
    # noise jobs: statistics of the simulated angle deviation (per node)
    "mean": Variable(
        _N, "rad", "mean angle deviation from the operating point, relative to the network mean"
    ),
    "variance": Variable(_N, "rad2", "variance kappa2 of the angle deviation"),
    "skewness": Variable(_N, "1", "standardized skewness kappa3/kappa2^1.5 of the angle deviation"),
    "kurtosis": Variable(
        _N, "1", "standardized excess kurtosis kappa4/kappa2^2 of the angle deviation"
    ),
    "variance_stderr": Variable(_N, "rad2", "standard error of variance (batch means)"),
    "skewness_stderr": Variable(_N, "1", "standard error of skewness (batch means)"),
    "kurtosis_stderr": Variable(_N, "1", "standard error of kurtosis (batch means)"),
    # noise jobs: the exact theory
    "theory_variance": Variable(_N, "rad2", "exact stationary variance of the linearised dynamics"),
    "theory_skewness": Variable(
        _N, "1", "exact stationary standardized skewness (linearised dynamics)"
    ),
    "theory_kurtosis": Variable(
        _N, "1", "exact stationary standardized excess kurtosis (linearised)"
    ),
    # noise jobs: the source placement and the profile
    "resistance_distance": Variable(
        _N, "1", "resistance distance to the nearest source (pu impedance: rad per pu power)"
    ),
    "participation_number": Variable(
        _N,
        "1",
        "participation number (sum_s G1~^2)^2 / sum_s "
        "G1~^4 of the sources (long-tau0 Green's functions, "
        "eq_moments)",
    ),
    "is_source": Variable(_N, None, "bus is a noise source"),
    "distance": Variable(_N, "1", "hops to the nearest source"),
    **{
        f"green_g{p}": Variable(
            _N,
            "1",
            f"{p}-particle Green's function summed over the "
            f"sources, sum_s G_{p}(s, i) (unweighted Laplacian modes; per pu)",
        )
        for p in range(1, 5)
    },
    # noise jobs: the simulated noise itself
    "noise_skewness": Variable((), "1", "measured a3 of dP (mean over sources)"),
    "noise_kurtosis": Variable((), "1", "measured a4 of dP (mean over sources)"),
    # ... per source (position k: the k-th source of the placement; NaN past M)
    "source_noise_skewness": Variable((SOURCE,), "1", "measured a3 of each source's dP"),
    "source_noise_kurtosis": Variable((SOURCE,), "1", "measured a4 of each source's dP"),
    # noise jobs: the common-mode-corrected estimator (gridnoise.statistics.common_mode_corrected)
    "corrected_skewness": Variable(
        _N,
        "1",
        "skewness times rho3(injected)/rho3(realised noise): the shared noise realisation's "
        "error removed (rho3: long-tau0 sum over sources, eq_moments)",
    ),
    "corrected_kurtosis": Variable(
        _N,
        "1",
        "excess kurtosis times rho4(injected)/rho4(realised noise): the shared noise "
        "realisation's error removed (rho4: long-tau0 sum over sources, eq_moments)",
    ),
    "corrected_skewness_stderr": Variable(
        _N, "1", "standard error of corrected_skewness (jackknife over realisations)"
    ),
    "corrected_kurtosis_stderr": Variable(
        _N, "1", "standard error of corrected_kurtosis (jackknife over realisations)"
    ),
    "histogram": Variable(
        ("observer", "bin"),
        None,
        "counts of the angle deviation at "
        "observation buses (first and last bins: below and above the range)",
    ),
    "histogram_edges": Variable(
        ("observer", "bin_edge"), "rad", "histogram bin edges (±6 standard deviations of the node)"
    ),
    "noise_series": Variable(
        ("step",),
        "1",
        "sample of the job's noise process dP (pu), held step "
        "values (first source's process, own random stream)",
    ),
    "noise_dt": Variable((), "s", "time step of noise_series"),
    # disturbance jobs
    "max_rocof": Variable(("window", NODE), "rad s-2", "largest |d2theta/dt2| in the window"),
    "arrival_time": Variable(
        _N,
        "s",
        "arrival time of the wave after the step (|RoCoF| first "
        "reaches {arrival_fraction:g} of its maximum)",
    ),
    "max_frequency_deviation": Variable(_N, "Hz", "largest |dtheta/dt|/2pi after the step"),
    "rocof_at_step": Variable(
        _N, "rad s-2", "d2theta/dt2 just after the step (inertial nodes; NaN at first-order nodes)"
    ),
    # the map (``report.map``; always in a disturbance store)
    "bus_x": Variable(_N, "1", "map x of the bus"),
    "bus_y": Variable(_N, "1", "map y of the bus"),
    "branch_from": Variable(
        (BRANCH,), None, "node index (position on node) of a branch's first end"
    ),
    "branch_to": Variable(
        (BRANCH,), None, "node index (position on node) of a branch's second end"
    ),
    # noise jobs with ``observables: [..., frequency, flow]``: moments ...
    **_moments("frequency"),
    **_moments("flow"),
    # ... and events: exceedances of ``thresholds`` and upcrossings
    **_with_stderr(
        {
            "frequency_exceedance": Variable(
                _N, "1", "fraction of sampled time with |df| > {frequency_threshold:g} Hz"
            ),
            "frequency_upcrossings": Variable(
                _N,
                "1/h",
                "upcrossings of +{frequency_threshold:g} "
                "Hz per hour (sampled at every sample step)",
            ),
            "loading_exceedance": Variable(
                _L,
                "1",
                "fraction of sampled time with |F0 + dF| / "
                "rating > {loading_threshold:g}; NaN without a rating",
            ),
        }
    ),
    "theory_frequency_exceedance": Variable(
        _N,
        "1",
        "P(|df| > {frequency_threshold:g} Hz): Gaussian tail of the exact variance "
        "with the Edgeworth correction from the exact skewness and kurtosis",
    ),
    "theory_frequency_upcrossings": Variable(
        _N,
        "1/h",
        "Rice's formula for upcrossings of +{frequency_threshold:g} Hz per hour "
        "from the exact variances of df and d(df)/dt (Gaussian); NaN where Var d(df)/dt is "
        "infinite",
    ),
    # the lines' coordinates (with ``flow``)
    "from_bus": Variable(_L, "1", "case bus number of the line's from end"),
    "to_bus": Variable(_L, "1", "case bus number of the line's to end"),
    "rating": Variable(
        _L,
        "MVA",
        "thermal rating RATE_A (summed over merged parallel branches; NaN where none or Kron-made)",
    ),
}

#: Coordinates of a job's own dimensions (``node`` is :data:`NODE_ATTRS`).
COORDINATES: dict[str, Variable] = {
    "observer": Variable(("observer",), None, "observation bus number"),
    "window": Variable(("window",), "s", "window start after the step (windows of {window:g} s)"),
}

#: Simulated statistics (absent from a ``simulation: false`` store).
SIMULATED = (
    "mean",
    "variance",
    "skewness",
    "kurtosis",
    "variance_stderr",
    "skewness_stderr",
    "kurtosis_stderr",
)
#: The common-mode-corrected estimator and the per-source realised noise it uses.
CORRECTED = (
    "corrected_skewness",
    "corrected_kurtosis",
    "corrected_skewness_stderr",
    "corrected_kurtosis_stderr",
)
#: The exact theory's standardized cumulants.
THEORY = ("theory_variance", "theory_skewness", "theory_kurtosis")
#: Green's functions summed over the sources (``theory.green_functions``).
GREEN = ("green_g1", "green_g2", "green_g3", "green_g4")
#: Placement-only variables stored as coordinates (``ds.where(ds.done)`` leaves them be).
PLACEMENT_COORDS = ("is_source", "distance", "resistance_distance")
#: Variables that depend on the sources only (stored over ``n_sources``, ``placement``).
PLACEMENT_VARIABLES = PLACEMENT_COORDS + GREEN
#: Variables that depend on the sources and the damping profile, not on tau0.
PROFILE_VARIABLES = ("participation_number",)
#: Simulated variables of each observable besides the angle (``observables:``), in store order.
OBSERVABLE_SIMULATED = {
    "frequency": tuple(f"frequency_{s}{e}" for s in _STATISTICS for e in ("", "_stderr"))
    + (
        "frequency_exceedance",
        "frequency_upcrossings",
        "frequency_exceedance_stderr",
        "frequency_upcrossings_stderr",
    ),
    "flow": tuple(f"flow_{s}{e}" for s in _STATISTICS for e in ("", "_stderr"))
    + ("loading_exceedance", "loading_exceedance_stderr"),
}
#: Exact-theory variables of each observable besides the angle.
OBSERVABLE_THEORY = {
    "frequency": (
        "theory_frequency_variance",
        "theory_frequency_skewness",
        "theory_frequency_kurtosis",
        "theory_frequency_exceedance",
        "theory_frequency_upcrossings",
    ),
    "flow": ("theory_flow_variance", "theory_flow_skewness", "theory_flow_kurtosis"),
}
#: Variables over ``line`` that xarray reads as coordinates (store attribute ``coordinates``).
LINE_COORDS = ("from_bus", "to_bus", "rating")
#: Store variables that draw a grid: bus positions and branch ends.
MAP_VARIABLES = ("bus_x", "bus_y", "branch_from", "branch_to")
#: ``distance`` of a disturbance store: hops to the disturbed bus, not to a source.
DISTURBANCE_DISTANCE = Variable(_N, "1", "hops to the disturbed bus")
#: What a disturbance job computes (``distance`` is to the disturbed bus there).
DISTURBANCE_VARIABLES = ("max_rocof", "arrival_time", "max_frequency_deviation", "rocof_at_step")


_SUPERSCRIPTS = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def pretty_units(units: str | None) -> str:
    """A UDUNITS string as an axis label writes it: powers as superscripts, ``""`` for none.

    Examples
    --------
    >>> [pretty_units(u) for u in ("rad2", "rad s-2", "Hz2", "1/h", "s", "1", None)]
    ['rad²', 'rad s⁻²', 'Hz²', '1/h', 's', '', '']
    """
    if units is None or units.strip() in ("", "1"):
        return ""
    words = units.split()
    out = []
    for word in words:
        stem = word.rstrip("-0123456789")
        out.append(stem + word[len(stem) :].translate(_SUPERSCRIPTS) if stem else word)
    return " ".join(out)
