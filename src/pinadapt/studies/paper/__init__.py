"""Ohri & Dewan (2009) reproduced: the printed tables (:mod:`.tables`), the 2-link arm in
the paper's six parameters (:mod:`.arm`), the protocol of its study (:mod:`.protocol`) and
Table 5 run again beside the printed numbers (:mod:`.reproduce`).
"""

from .arm import (
    PARAMETER_NAMES,
    TwoLinkPaperRegressor,
    coriolis_matrix,
    gravity,
    mass_matrix,
    six_parameters,
)
from .protocol import CASES, PaperProtocol, build_paper_case, simulate_paper_case
from .reproduce import GENERIC_KEY, reproduce
from .tables import TABLE1, TABLE2_PRINTED, TABLE3_COULOMB, TABLE3_VISCOUS, TABLE4, TABLE5

__all__ = [
    "CASES",
    "GENERIC_KEY",
    "PARAMETER_NAMES",
    "TABLE1",
    "TABLE2_PRINTED",
    "TABLE3_COULOMB",
    "TABLE3_VISCOUS",
    "TABLE4",
    "TABLE5",
    "PaperProtocol",
    "TwoLinkPaperRegressor",
    "build_paper_case",
    "coriolis_matrix",
    "gravity",
    "mass_matrix",
    "reproduce",
    "simulate_paper_case",
    "six_parameters",
]
