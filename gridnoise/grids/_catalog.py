"""Static table of the shipped grid cases (no pandapower import: `gridnoise grids` is fast)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["CaseInfo", "CATALOG", "case_info"]


@dataclass(frozen=True)
class CaseInfo:
    """Provenance of one shipped case.

    Attributes
    ----------
    name : str
        Name used in configs (``grid: {case: NAME}``).
    loader : str
        The ``pandapower.networks`` function that returns the case (offline, shipped JSON).
    buses, branches : int
        Raw counts as shipped: buses, and in-service branches before parallel ones are summed.
    prepared_buses : int
        Buses after the default preparation (``load_grid(name)``: main island, the minimal
        Kron reduction of negative-reactance end buses), as ``gridnoise grid NAME`` reports.
    generators : int
        Buses with in-service synchronous generation, the slack's included (several units
        at one bus count once), as ``gridnoise grid NAME`` reports.
    source : str
        Where the data come from.
    licence : str
        Licence of the data.
    citation : str
        What users must cite.
    """

    name: str
    loader: str
    buses: int
    branches: int
    prepared_buses: int
    generators: int
    source: str
    licence: str
    citation: str


_PEGASE_CITE = (
    "C. Josz, S. Fliscounakis, J. Maeght, P. Panciatici, 'AC power flow data in MATPOWER "
    "and QCQP format: iTesla, RTE snapshots, and PEGASE', arXiv:1603.01533 (2016); "
    "S. Fliscounakis et al., IEEE Trans. Power Syst. 28, 4909 (2013)"
)
_MATPOWER_CITE = (
    "R. D. Zimmerman, C. E. Murillo-Sanchez, R. J. Thomas, 'MATPOWER', IEEE Trans. Power "
    "Syst. 26, 12 (2011); IEEE test case archive, University of Washington"
)

CATALOG: dict[str, CaseInfo] = {
    c.name: c
    for c in [
        CaseInfo(
            "gb",
            "GBnetwork",
            2224,
            3207,
            2224,
            378,
            "GB transmission network model (Bialek group, Durham University), via pandapower",
            "free for research use, cite the source",
            "W. Bukhsh, K. McKinnon, 'Network data of real transmission networks' "
            "(2013); pandapower.networks.GBnetwork",
        ),
        CaseInfo(
            "pegase1354",
            "case1354pegase",
            1354,
            1991,
            1354,
            260,
            "PEGASE project, European high-voltage grid part (MATPOWER case1354pegase)",
            "CC-BY-4.0",
            _PEGASE_CITE,
        ),
        CaseInfo(
            "pegase2869",
            "case2869pegase",
            2869,
            4582,
            2869,
            510,
            "PEGASE project, European high-voltage grid part (MATPOWER case2869pegase)",
            "CC-BY-4.0",
            _PEGASE_CITE,
        ),
        CaseInfo(
            "pegase9241",
            "case9241pegase",
            9241,
            16049,
            9216,
            1445,
            "PEGASE project, European high-voltage grid (MATPOWER case9241pegase); "
            "stand-in for the paper's PanTaGruEl model",
            "CC-BY-4.0",
            _PEGASE_CITE,
        ),
        CaseInfo(
            "case118",
            "case118",
            118,
            186,
            118,
            54,
            "IEEE 118-bus test case (MATPOWER case118)",
            "public domain (IEEE test case)",
            _MATPOWER_CITE,
        ),
        CaseInfo(
            "case300",
            "case300",
            300,
            411,
            299,
            69,
            "IEEE 300-bus test case (MATPOWER case300)",
            "public domain (IEEE test case)",
            _MATPOWER_CITE,
        ),
        CaseInfo(
            "iceland",
            "iceland",
            189,
            206,
            187,
            35,
            "Icelandic transmission grid (Bialek group), via pandapower",
            "free for research use, cite the source",
            "pandapower.networks.iceland; Bialek group, Durham University",
        ),
    ]
}


def case_info(name: str) -> CaseInfo:
    """The catalogue entry of a shipped case.

    Raises
    ------
    GridError
        If the name is unknown; the message lists the available names.
    """
    from ._model import GridError

    try:
        return CATALOG[name.lower()]
    except KeyError:
        raise GridError(
            f"unknown grid {name!r}; available: {', '.join(CATALOG)} (or a MATPOWER .m file path)"
        ) from None
