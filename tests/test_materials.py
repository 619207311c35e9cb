"""Elastic constants (geardyn.materials): E*, G and the allowed ranges."""

import pytest

from geardyn.errors import GeometryError
from geardyn.materials import Material, contact_modulus, shear_modulus


def test_moduli_closed_forms():
    # Steel on steel: E* = E / (2 (1 - nu^2)); G = E / (2 (1 + nu)) (Johnson, Contact Mechanics, 1985).
    steel = Material(206e9, 0.3)
    assert steel.contact_modulus() == pytest.approx(206e9 / (2 * (1 - 0.3**2)), rel=1e-14)
    assert steel.shear_modulus == pytest.approx(206e9 / 2.6, rel=1e-14)
    assert shear_modulus(1.0, 0.0) == 0.5
    # steel on an aluminium alloy: the harmonic combination, written out
    assert contact_modulus(206e9, 0.3, 70e9, 0.33) == pytest.approx(
        1 / ((1 - 0.09) / 206e9 + (1 - 0.1089) / 70e9), rel=1e-14)


@pytest.mark.parametrize("kwargs, name", [({"youngs_modulus": 0.0}, "youngs_modulus"),
                                          ({"poisson_ratio": 0.5}, "poisson_ratio"),
                                          ({"density": float("nan")}, "density")])
def test_out_of_range_is_refused_with_the_parameter_named(kwargs, name):
    with pytest.raises(GeometryError) as err:
        Material(**kwargs)
    assert err.value.parameter == f"Material.{name}"
