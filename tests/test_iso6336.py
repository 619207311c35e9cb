"""ISO 6336-1 method B (dynamic factor) against values worked out by hand for textbook pairs."""

import numpy as np
import pytest

from geardyn.errors import GeardynError
from geardyn.geometry import GearGeometry, PairGeometry
from geardyn.iso6336 import (
    dynamic_factor_coefficients,
    dynamic_factor_method_b,
    iso_dynamic_factor,
    reduced_mass,
    reduced_mass_of_pair,
    resonance_speed,
)

# Textbook spur pair: z = 20/40, m = 4 mm, alpha = 20 deg, no shift, standard rack (h_a* = 1,
# h_f* = 1.25), solid steel blanks rho = 7.83e-6 kg/mm^3, c_gamma_alpha = 20 N/(mm um).
# By hand (ISO's units):
#   d_1 = 80, d_a1 = 88, d_f1 = 80 - 2.5 x 4 = 70, d_m1 = (88 + 70)/2 = 79 mm
#   d_b1 = 80 cos 20 deg = 75.1754 mm, (d_m1/d_b1)^2 = (1.050876)^2 = 1.104339
#   1/rho = 127 713.9, 1/(rho u^2) = 31 928.5, sum 159 642.4
#   m_red = (pi/8) x 1.104339 x 79^2 / 159 642.4 = 0.392699 x 1.104339 x 6241 / 159 642.4
#         = 0.016954 kg/mm
#   n_E1 = 30000/(pi x 20) x sqrt(20 / 0.016954) = 477.465 x 34.346 = 16 399 rpm
# Hand arithmetic carries 5-6 digits: 2e-4 relative.
M_RED_HAND = 0.016954        # kg/mm
N_E1_HAND = 16399.0          # rpm


def test_reduced_mass_and_resonance_speed_by_hand():
    d_b1 = 80 * np.cos(np.deg2rad(20)) * 1e-3
    m_red = reduced_mass(79e-3, d_b1, 2.0, 7830.0, 7830.0)             # SI: kg/m
    assert m_red / 1e3 == pytest.approx(M_RED_HAND, rel=2e-4)
    assert resonance_speed(20, 20e9, m_red) == pytest.approx(N_E1_HAND, rel=2e-4)


def test_reduced_mass_from_the_geometry_of_the_textbook_pair():
    # The same pair as geardyn geometry (tiny bores: q = 1 mm / 79 mm, q^4 = 3e-8): d_a, d_f from
    # the standard rack give the hand value within the hand rounding.
    def gear(z):
        return GearGeometry(z, 4e-3, np.deg2rad(20), 0.0, 20e-3, 0.5e-3)

    pair = PairGeometry(gear(20), gear(40), face_width=20e-3)
    assert 2 * pair.pinion.tip_radius == pytest.approx(88e-3, rel=1e-12)
    assert 2 * pair.pinion.root_radius == pytest.approx(70e-3, rel=1e-12)
    assert reduced_mass_of_pair(pair, 7830.0, 7830.0) / 1e3 == pytest.approx(M_RED_HAND, rel=2e-4)


def test_bored_blank_by_hand():
    # q_1 = q_2 = 0.5 (1 - q^4 = 0.9375): both terms of the denominator grow by 1/0.9375, so m_red
    # falls to 0.9375 of the solid value, n_E1 rises by 1/sqrt(0.9375) = 1.032796.
    d_b1 = 80 * np.cos(np.deg2rad(20)) * 1e-3
    solid = reduced_mass(79e-3, d_b1, 2.0, 7830.0, 7830.0)
    bored = reduced_mass(79e-3, d_b1, 2.0, 7830.0, 7830.0, 0.5, 0.5)
    assert bored / solid == pytest.approx(0.9375, rel=1e-12)
    assert resonance_speed(20, 20e9, bored) / resonance_speed(20, 20e9, solid) == pytest.approx(1.032796, rel=1e-6)


# K_v by hand, eps_gamma = 1.6 (<= 2): C_v1..6 = 0.32, 0.34, 0.23, 0.90, 0.47, 0.47;
# C_v7 = 0.125 sin(pi (1.6 - 2)) + 0.875 = 0.125 x (-0.951057) + 0.875 = 0.756118.
# c' = 14 N/(mm um), f_pb,eff = 10 um, f_falpha,eff = 8 um, K_A F_t / b = 350 N/mm, C_a = 0:
#   B_p = 14 x 10 / 350 = 0.4, B_f = 14 x 8 / 350 = 0.32, B_k = 1, N_S = 0.85 (load >= 100 N/mm)
#   N = 0.5 (subcritical):  1 + 0.5 (0.32 x 0.4 + 0.34 x 0.32 + 0.23) = 1 + 0.5 x 0.4668 = 1.2334
#   N = 1.0 (resonance):    0.128 + 0.1088 + 0.90 + 1 = 2.1368
#   N = 2.0 (supercritical): 0.47 x 0.4 + 0.47 x 0.32 + 0.756118 = 1.094518
#   N = 1.3 (intermediate): 1.094518 + (2.1368 - 1.094518)/0.35 x 0.2 = 1.690108
KV_HAND = {0.5: 1.2334, 1.0: 2.1368, 2.0: 1.094518, 1.3: 1.690108}


def kv(N, load=350e3, eps=1.6):
    return dynamic_factor_method_b(N, eps, 14e9, 10e-6, 8e-6, load)


def test_kv_ranges_by_hand():
    for N, value in KV_HAND.items():
        assert float(kv(N)) == pytest.approx(value, rel=1e-6)      # hand values to 6-7 digits


def test_kv_is_continuous_at_the_intermediate_range_ends():
    # the linear interpolation meets the main-resonance value at N = 1.15 and the supercritical one
    # at N = 1.5 (ISO's construction); the subcritical line jumps to the resonance value at N_S
    eps = 1e-9
    assert float(kv(1.15 + eps)) == pytest.approx(float(kv(1.15)), abs=1e-6)
    assert float(kv(1.5 - eps)) == pytest.approx(float(kv(1.5)), abs=1e-6)


def test_light_load_lowers_the_subcritical_limit():
    # K_A F_t / b = 49 N/mm: N_S = 0.5 + 0.35 sqrt(0.49) = 0.745. Just below it the subcritical
    # formula holds, just above the resonance one: B_p = 14 x 10 / 49 = 2.857143,
    # B_f = 14 x 8 / 49 = 2.285714; at N = 0.74: 1 + 0.74 (0.914286 + 0.777143 + 0.23) = 2.421857;
    # at N = 0.75: 0.914286 + 0.777143 + 0.90 + 1 = 3.591429.
    assert float(kv(0.74, load=49e3)) == pytest.approx(2.421857, rel=1e-6)
    assert float(kv(0.75, load=49e3)) == pytest.approx(3.591429, rel=1e-6)


def test_coefficients_above_eps_gamma_2_by_hand():
    # eps_gamma = 2.4: C_v2 = 0.57/2.1 = 0.271429, C_v3 = 0.096/0.84 = 0.114286,
    # C_v4 = (0.57 - 0.12)/0.96 = 0.468750, C_v6 = 0.12/0.66 = 0.181818,
    # C_v7 = 0.125 sin(0.4 pi) + 0.875 = 0.993882
    cv = dynamic_factor_coefficients(2.4)
    hand = {"C_v1": 0.32, "C_v2": 0.271429, "C_v3": 0.114286, "C_v4": 0.468750, "C_v5": 0.47,
            "C_v6": 0.181818, "C_v7": 0.993882}
    for key, value in hand.items():
        assert cv[key] == pytest.approx(value, rel=5e-6)   # 6 decimals on values >= 0.11
    assert dynamic_factor_coefficients(3.0)["C_v7"] == 1.0 and dynamic_factor_coefficients(1.4)["C_v7"] == 0.75


def test_paper_stage_resonance_ratio_is_reported(paper_train):
    # Not a check of geardyn against ISO (they model different things: ISO rigid supports and
    # blank inertias); the ratio is reported by `geardyn frf`. Here only ISO's own consistency:
    # the resonance mesh frequency is z_1 n_E1 / 60 and K_v rises from 1 at standstill.
    st = paper_train.stage(1)
    r = iso_dynamic_factor(st.geometry, [0.0, 1000.0, 5000.0], st.pinion_torque, 5e-6, 5e-6)
    assert r.resonance_mesh_frequency_Hz == pytest.approx(st.geometry.pinion.teeth * r.resonance_speed_rpm / 60)
    assert r.K_v[0] == 1.0 and np.all(np.diff(r.K_v) > 0)


def test_bad_input_names_the_parameter():
    with pytest.raises(GeardynError, match="total_contact_ratio"):
        dynamic_factor_coefficients(0.9)
    with pytest.raises(GeardynError, match="load_per_width"):
        dynamic_factor_method_b(1.0, 1.6, 14e9, 1e-5, 1e-5, -1.0)
    with pytest.raises(GeardynError, match="bore_ratio_gear"):
        reduced_mass(79e-3, 75e-3, 2.0, 7830.0, 7830.0, 0.0, 1.0)
    with pytest.raises(GeardynError, match="pinion_teeth"):
        resonance_speed(0, 20e9, 17.0)
