"""Tooth faults as damaged sections: root cracks, cylindrical pits and their coupling.

A fault is a description of the tooth sections and contact it changes; ``geardyn.stiffness``
integrates whatever sections it is given (no special case per fault).
"""

from geardyn.faults.crack import CRACK_LEVELS, RootCrack
from geardyn.faults.damage import (
    COUPLING_CASES,
    DamagedTooth,
    ToothFault,
    coupling_case,
    damaged_teeth,
    engagement_window,
    faults_for_stage,
    halves_of,
    pit_engagement_angle,
    resolve_pits,
)
from geardyn.faults.pitting import PITTING_LEVELS, Pit, pitting_layout

__all__ = [
    "COUPLING_CASES",
    "CRACK_LEVELS",
    "PITTING_LEVELS",
    "DamagedTooth",
    "Pit",
    "RootCrack",
    "ToothFault",
    "coupling_case",
    "damaged_teeth",
    "engagement_window",
    "faults_for_stage",
    "halves_of",
    "pit_engagement_angle",
    "pitting_layout",
    "resolve_pits",
]
