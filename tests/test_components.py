"""Each stiffness component against an independent evaluation of its integral or closed form."""

import warnings

import numpy as np
import pytest

from geardyn.errors import GeardynWarning
from geardyn.geometry import GearGeometry, PairGeometry, tooth_profile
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
from geardyn.stiffness.quadrature import tooth_compliances_quad

E, NU = 206e9, 0.3
deg = np.deg2rad


def seed_pair(z2):
    return PairGeometry(GearGeometry(25, 2e-3, deg(20), deg(15), 20e-3, 20e-3),
                        GearGeometry(z2, 2e-3, deg(20), deg(15), 20e-3, 20e-3))


@pytest.mark.parametrize("z2", [60, 75])
@pytest.mark.parametrize("where", [0.0, 0.25, 0.5, 0.75, 1.0])
def test_cantilever_components_against_quadrature(z2, where):
    # The x-form (cumulative trapezoid on 2000 + 200 sections, then interpolation) against
    # adaptive quadrature of the angle form of Tian 2004 / Wu et al. 2008 plus the closed-form
    # straight segment (docs/theory.md §2): two independent formulations. The trapezoid error on
    # this grid is O(1e-6) relative; the bending lever vanishes near the tip, where the relative
    # error is largest (measured 1.4e-5). 1e-4 leaves margin but still catches any formula error
    # (a missing r_b or (1 + nu) factor changes a term by > 20 %).
    pair = seed_pair(z2)
    s = where * pair.path_of_contact
    for gear, u in ((pair.pinion, pair.roll_angle_pinion(s)), (pair.gear, pair.roll_angle_gear(s))):
        prof = tooth_profile(gear)
        integrals = section_integrals(prof)
        ref = tooth_compliances_quad(gear, float(u), E, NU)
        assert bending_compliance(gear, prof, integrals, u, E) == pytest.approx(ref["bending"], rel=1e-4)
        assert shear_compliance(gear, prof, integrals, u, E, NU) == pytest.approx(ref["shear"], rel=1e-4)
        assert axial_compliance(gear, prof, integrals, u, E) == pytest.approx(ref["axial"], rel=1e-4)


def test_uniform_cantilever_closed_form():
    # A constant section (h_L chosen so that h + h_L is constant) of length l loaded at its end
    # perpendicular to the axis: 1/k_b = 4 l^3 / (E t^3) per unit width (Euler-Bernoulli, exact
    # for the trapezoid rule up to O(dx^2); 1e-5 relative on this grid).
    gear = GearGeometry(60, 2e-3, deg(20), 0.0, 20e-3, 20e-3)
    prof = tooth_profile(gear)
    t = 2e-3
    integrals = section_integrals(prof, loaded_half_thickness=t - prof.half_thickness)
    x = prof.x
    l = x[-1]
    J0, J1, J2, K0 = integrals.at(np.array(l))
    assert J0 == pytest.approx(12 * l / t**3, rel=1e-9)
    # lever^2 integral with the load at x = l: int (l - x)^2 12 / t^3 dx = 4 l^3 / t^3
    assert (l * l * J0 - 2 * l * J1 + J2) == pytest.approx(4 * l**3 / t**3, rel=1e-5)
    assert K0 == pytest.approx(l / t, rel=1e-9)


def test_linear_hertz_closed_form():
    # docs/theory.md §4: pi E / (4 (1 - nu^2)) = 1.778e11 N/m per m of contact for steel
    # (exact; the quoted value has 4 digits, hence 3e-4).
    assert hertz_stiffness_linear(1.0, E, NU) == pytest.approx(1.778e11, rel=3e-4)
    assert hertz_stiffness_linear(1.0, E, NU, E, NU) == pytest.approx(np.pi * E / (4 * (1 - NU**2)), rel=1e-14)


def test_nonlinear_hertz_value():
    # docs/theory.md §4: the seed's stage-1 half, L = b / cos(beta_b) = 20.6 mm, F = 4257 N, gives
    # 1.23e9 N/m (3 significant digits quoted, hence 0.5 %).
    L = 20e-3 / np.cos(deg(14.0761))
    assert hertz_stiffness_nonlinear(L, 4256.7, E) == pytest.approx(1.23e9, rel=5e-3)


@pytest.mark.parametrize("z, ref", [
    (25, (6.880, 0.986, 2.089, 0.611)),
    (60, (6.936, 1.145, 4.470, 0.461)),
    (75, (6.946, 1.211, 5.809, 0.403)),
])
def test_sainsot_coefficients_of_seed_gears(z, ref):
    # Values from docs/theory.md §3 (computed there from Sainsot et al. 2004 Table 1); printed to
    # 3 decimals, so half a unit is 5e-4 absolute.
    gear = GearGeometry(z, 2e-3, deg(20), deg(15), 20e-3, 20e-3)
    k = sainsot_coefficients(gear, warn=False)
    assert [k[n] for n in "LMPQ"] == pytest.approx(ref, abs=5.1e-4)


def test_sainsot_warns_outside_fitted_range():
    # The seed pinion's 20 mm bore leaves a 3.4 mm rim: M* and P* are below the fitted range.
    gear = GearGeometry(25, 2e-3, deg(20), deg(15), 20e-3, 20e-3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sainsot_coefficients(gear)
    messages = [str(w.message) for w in caught if issubclass(w.category, GeardynWarning)]
    assert len(messages) == 1 and "M*" in messages[0] and "P*" in messages[0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sainsot_coefficients(GearGeometry(60, 2e-3, deg(20), deg(15), 20e-3, 20e-3))  # in range: silent


def test_fillet_foundation_against_hand_evaluation():
    # One point evaluated by hand from the published formula (Sainsot 2004 eq. 12) with the
    # coefficient values of docs/theory.md §3 for the z = 60 gear at the pitch point. Rounded inputs
    # (3 decimals) limit the agreement to ~1e-3 relative.
    pair = seed_pair(60)
    g = pair.gear
    u = float(pair.roll_angle_gear(pair.pitch_point))
    a1 = u - g.half_tooth_angle_base
    u_f = g.base_radius / np.cos(a1) - g.root_radius
    S_f = 2 * g.root_radius * 0.0388091
    L_, M_, P_, Q_ = 6.936, 1.145, 4.470, 0.461
    hand = np.cos(a1) ** 2 / E * (L_ * (u_f / S_f) ** 2 + M_ * u_f / S_f + P_ * (1 + Q_ * np.tan(a1) ** 2))
    assert fillet_foundation_compliance(g, u, E) == pytest.approx(hand, rel=1e-3)


def test_foundation_is_largest_compliance_for_seed_pinion():
    # docs/theory.md §3: with the bore close to the root, the fillet-foundation term dominates.
    pair = seed_pair(60)
    gear = pair.pinion
    prof = tooth_profile(gear)
    integrals = section_integrals(prof)
    u = pair.roll_angle_pinion(pair.pitch_point)
    f = fillet_foundation_compliance(gear, u, E)
    others = [bending_compliance(gear, prof, integrals, u, E), shear_compliance(gear, prof, integrals, u, E, NU),
              axial_compliance(gear, prof, integrals, u, E), 1 / hertz_stiffness_linear(1.0, E, NU)]
    assert f > max(others)
