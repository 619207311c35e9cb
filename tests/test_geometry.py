"""Geometry against the reference table of the model specification and closed-form limits."""

import numpy as np
import pytest

from geardyn.errors import GeometryError
from geardyn.geometry import GearGeometry, PairGeometry, StageGeometry, tooth_profile
from geardyn.io.case import load_case, stage_geometry

deg = np.deg2rad


def seed_pair(z2):
    p = GearGeometry(25, 2e-3, deg(20), deg(15), 20e-3, 20e-3)
    g = GearGeometry(z2, 2e-3, deg(20), deg(15), 20e-3, 20e-3)
    return PairGeometry(p, g)


# Reference values: docs/theory.md §1, computed independently of this code from the textbook
# formulas (Niemann & Winter). The table prints 5-7 significant digits; half a unit in the last
# printed digit is at most 6.1e-6 relative (0.82385), so 7e-6 relative is the tightest tolerance
# the table's rounding allows.
@pytest.mark.parametrize("z2, r2, rb2, ra2, rf2, a, g_alpha, eps_a, eps_g", [
    (60, 62.1166, 58.1269, 64.1166, 59.6166, 87.9985, 9.84378, 1.61717, 2.44102),
    (75, 77.6457, 72.6586, 79.6457, 75.1457, 103.5276, 9.93045, 1.63141, 2.45526),
])
def test_seed_geometry_table(z2, r2, rb2, ra2, rf2, a, g_alpha, eps_a, eps_g):
    pair = seed_pair(z2)
    p, g = pair.pinion, pair.gear
    tol = {"rel": 7e-6}
    assert p.transverse_module * 1e3 == pytest.approx(2.07055, **tol)
    assert np.rad2deg(p.transverse_pressure_angle) == pytest.approx(20.6469, **tol)
    assert np.rad2deg(pair.base_helix_angle) == pytest.approx(14.0761, **tol)
    for value, ref in [(p.pitch_radius, 25.8819), (p.base_radius, 24.2195), (p.tip_radius, 27.8819),
                       (p.root_radius, 23.3819), (g.pitch_radius, r2), (g.base_radius, rb2),
                       (g.tip_radius, ra2), (g.root_radius, rf2), (pair.centre_distance, a),
                       (pair.base_pitch, 6.08703), (pair.normal_base_pitch, 5.90426),
                       (pair.path_of_contact, g_alpha)]:
        assert value * 1e3 == pytest.approx(ref, **tol)
    assert pair.contact_ratio_transverse == pytest.approx(eps_a, **tol)
    assert pair.contact_ratio_overlap == pytest.approx(0.82385, **tol)
    assert pair.contact_ratio_total == pytest.approx(eps_g, **tol)
    assert p.half_tooth_angle_base == pytest.approx(0.079285, rel=1e-5)
    assert p.root_below_base and not g.root_below_base


def test_case_split_threshold_spur_and_helical():
    # Closed form (docs/theory.md §1): r_f < r_b  <=>  z < 2 (h_a* + c*) cos(beta) / (1 - cos(alpha_t)):
    # 41.45 for 20 deg spur teeth, 37.x for beta = 15 deg.
    spur = {z: GearGeometry(z, 2e-3, deg(20), 0.0, 10e-3, 5e-3).root_below_base for z in (41, 42)}
    assert spur == {41: True, 42: False}
    helical = {z: GearGeometry(z, 2e-3, deg(20), deg(15), 10e-3, 5e-3).root_below_base for z in (37, 38)}
    assert helical == {37: True, 38: False}


def test_involute_profile_is_consistent():
    # h^2 + X^2 must equal r_b^2 (1 + u^2) on the involute (exact identity), and the root section
    # of Case 2 must lie on the root circle.
    g = GearGeometry(60, 2e-3, deg(20), deg(15), 20e-3, 20e-3)
    prof = tooth_profile(g)
    u = g.half_tooth_angle_base - np.linspace(g.root_angle, g.half_tooth_angle_base - g.tip_roll_angle, 50)
    alpha = g.half_tooth_angle_base - u
    r2 = g.half_thickness(alpha) ** 2 + g.centreline_position(alpha) ** 2
    np.testing.assert_allclose(r2, g.base_radius**2 * (1 + u**2), rtol=1e-12)
    assert np.hypot(prof.X[0], prof.half_thickness[0]) == pytest.approx(g.root_radius, rel=1e-12)
    assert np.all(np.diff(prof.X) > 0)


def test_contact_point_identity():
    # docs/theory.md §1: the force line crosses the centreline at r_b / cos(alpha_1); equivalently
    # X_c cos(alpha_1) - h_c sin(alpha_1) = r_b (exact).
    g = GearGeometry(25, 2e-3, deg(20), deg(15), 20e-3, 20e-3)
    u = np.linspace(0.2, g.tip_roll_angle, 20)
    a1 = g.contact_angle(u)
    h_c = g.half_thickness(-a1)
    X_c = g.contact_position(u)
    np.testing.assert_allclose(X_c, g.centreline_position(-a1), rtol=1e-12)
    np.testing.assert_allclose(X_c * np.cos(a1) - h_c * np.sin(a1), g.base_radius, rtol=1e-12)


@pytest.mark.parametrize("kwargs, message", [
    ({"teeth": 10}, "undercut"),
    ({"teeth": 25, "profile_shift": 1.5}, "pointed"),
    ({"teeth": 25, "bore_radius": 30e-3}, "bore radius"),
    ({"teeth": 3}, "GearGeometry.teeth = 3: must be >= 5"),
])
def test_impossible_gears_are_refused(kwargs, message):
    base = {"teeth": 25, "normal_module": 2e-3, "normal_pressure_angle": deg(20), "helix_angle": 0.0,
                "face_width": 10e-3, "bore_radius": 5e-3}
    with pytest.raises(GeometryError, match=message):
        GearGeometry(**{**base, **kwargs})


def test_low_contact_ratio_is_refused():
    # A stub-tooth pair (h_a* = 0.5) has eps_alpha ~ 0.8 < 1.
    p = GearGeometry(20, 2e-3, deg(20), 0.0, 10e-3, 5e-3, addendum_coefficient=0.5, dedendum_coefficient=0.75)
    g = GearGeometry(30, 2e-3, deg(20), 0.0, 10e-3, 5e-3, addendum_coefficient=0.5, dedendum_coefficient=0.75)
    with pytest.raises(GeometryError, match="contact ratio"):
        PairGeometry(p, g)


def test_groove_radius_above_root_is_refused():
    # The seed's 26 mm groove radius for the z = 25 pinion exceeds its 23.38 mm root radius.
    case = load_case("paper")
    geo = stage_geometry(case, 0)
    with pytest.raises(GeometryError, match="relief groove radius"):
        StageGeometry("herringbone", geo.pinion, geo.gear, 43e-3, 3e-3, relief_groove_radius_pinion=26e-3)


def test_profile_shift_keeps_the_pair_meshing():
    # With x1 = -x2 the working centre distance equals the reference one (exact), and the
    # pinion tooth gets thicker at its base (alpha_2 grows with x).
    p0 = GearGeometry(18, 2e-3, deg(20), 0.0, 10e-3, 5e-3)
    p = GearGeometry(18, 2e-3, deg(20), 0.0, 10e-3, 5e-3, profile_shift=0.3)
    g = GearGeometry(40, 2e-3, deg(20), 0.0, 10e-3, 5e-3, profile_shift=-0.3)
    pair = PairGeometry(p, g)
    assert pair.centre_distance == pytest.approx(pair.reference_centre_distance, rel=1e-12)
    assert p.half_tooth_angle_base > p0.half_tooth_angle_base
    shifted = PairGeometry(p, GearGeometry(40, 2e-3, deg(20), 0.0, 10e-3, 5e-3, profile_shift=0.2))
    assert shifted.centre_distance > shifted.reference_centre_distance
