"""Mesh stiffness by the potential-energy method.

``components`` holds the compliance of each energy mechanism; ``mesh`` combines them into tooth
pairs, slices, helical halves and herringbone stages; ``quadrature`` is an independent slow
reference of the healthy-tooth integrals.
"""

from geardyn.stiffness.components import (
    axial_compliance,
    bending_compliance,
    fillet_foundation_compliance,
    hertz_stiffness_linear,
    hertz_stiffness_nonlinear,
    sainsot_coefficients,
    section_integrals,
    shear_compliance,
)
from geardyn.stiffness.tvms import (
    MeshStiffness,
    PairModel,
    StiffnessOptions,
    ToothModel,
    half_mesh_stiffness,
    mesh_angles,
    stage_mesh_stiffness,
)

__all__ = [
    "MeshStiffness",
    "PairModel",
    "StiffnessOptions",
    "ToothModel",
    "axial_compliance",
    "bending_compliance",
    "fillet_foundation_compliance",
    "half_mesh_stiffness",
    "hertz_stiffness_linear",
    "hertz_stiffness_nonlinear",
    "mesh_angles",
    "sainsot_coefficients",
    "section_integrals",
    "shear_compliance",
    "stage_mesh_stiffness",
]
