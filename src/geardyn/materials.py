"""Elastic material of a gear."""

from __future__ import annotations

from dataclasses import dataclass

from geardyn.errors import GeometryError

__all__ = ["Material", "STEEL"]


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material.

    Parameters
    ----------
    youngs_modulus : float  [Pa]
    poisson_ratio : float  [-]
    density : float  [kg/m^3]
    """

    youngs_modulus: float = 206e9
    poisson_ratio: float = 0.3
    density: float = 7850.0

    def __post_init__(self):
        if not self.youngs_modulus > 0:
            raise GeometryError(f"Young's modulus = {self.youngs_modulus} Pa: must be > 0")
        if not 0 <= self.poisson_ratio < 0.5:
            raise GeometryError(f"Poisson's ratio = {self.poisson_ratio}: allowed 0 to 0.5")
        if not self.density > 0:
            raise GeometryError(f"density = {self.density} kg/m^3: must be > 0")

    @property
    def shear_modulus(self) -> float:
        """``G = E / (2 (1 + nu))`` [Pa]."""
        return self.youngs_modulus / (2 * (1 + self.poisson_ratio))


#: Through-hardened gear steel; E is an assumption (the seed gives none, MODEL.md §5.6).
STEEL = Material()
