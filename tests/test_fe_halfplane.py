"""The FE chain (geardyn.fe) against Hertz's closed form for a line contact on a half-plane."""

import numpy as np
import pytest

from geardyn.fe.halfplane import half_plane_axis_stress_fe, hertz_axis_stress, hertz_line_contact
from geardyn.materials import STEEL


def test_hertz_line_contact_closed_form():
    # a = sqrt(4 w R / (pi E*)) and p0 = 2 w / (pi a), so the pressure integrates back to the load
    a, p0 = hertz_line_contact(3e5, 0.01, STEEL.contact_modulus())
    assert np.pi * a * p0 / 2 == pytest.approx(3e5, rel=1e-12)
    assert a == pytest.approx(np.sqrt(4 * 3e5 * 0.01 / (np.pi * STEEL.contact_modulus())), rel=1e-12)
    sx, sz = hertz_axis_stress(0.0, a, p0)
    assert sz == pytest.approx(-p0, rel=1e-12) and sx == pytest.approx(-p0, rel=1e-12)   # the surface


def test_fe_subsurface_stress_matches_hertz():
    # A gear-like load (300 N/mm on R = 10 mm: a = 0.18 mm, p0 = 1.04 GPa). P2 elements of a/16 on a
    # clamped half-disc of 50 a: sigma_z on the axis from a/4 to 3 a within 1 % (measured: 0.05 %).
    # The disc's finite size adds a far-field stress of order w / (pi R_disc) = p0 / 100, which
    # sigma_x (small below a) feels and sigma_z (of order p0) does not, so sigma_x is checked in
    # absolute terms against twice that bound.
    a, p0 = hertz_line_contact(3e5, 0.01, STEEL.contact_modulus())
    z = np.array([0.25, 0.5, 1.0, 2.0, 3.0]) * a
    sx, sz = half_plane_axis_stress_fe(a, p0, STEEL, z)
    cx, cz = hertz_axis_stress(z, a, p0)
    np.testing.assert_allclose(sz, cz, rtol=0.01)
    assert np.max(np.abs(sx - cx)) < 2 * p0 / 50
