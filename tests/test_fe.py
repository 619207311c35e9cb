"""The finite-element chain (gmsh + scikit-fem) against beam theory, its convergence, and the crack seam.

The analytical-against-FE comparison of the gear slice is reported (docs/fe-check.md and
`geardyn fe-check`), not asserted: the two disagree by ~30 % for the seed's thin-rimmed pinion, a
finding, not something to tune away.
"""

import numpy as np
import pytest

from geardyn.fe.solve import build_tooth_fe, cantilever_fe
from geardyn.geometry import GearGeometry, PairGeometry
from geardyn.materials import Material

STEEL = Material(206e9, 0.3)


def test_cantilever_against_timoshenko():
    # Plane strain cantilever, L/h = 10, parabolic shear load at the tip: Timoshenko beam theory
    # with E' = E / (1 - nu^2) and kappa = 5/6. The clamp's local effect is of order (h/L)^2, which
    # the 1 % tolerance allows (measured 0.4 %).
    L, h = 20e-3, 2e-3
    E = STEEL.youngs_modulus / (1 - STEEL.poisson_ratio**2)
    timoshenko = L**3 / (3 * E * h**3 / 12) + L / (5 / 6 * STEEL.shear_modulus * h)
    assert cantilever_fe(L, h, STEEL, 0.25e-3) == pytest.approx(timoshenko, rel=0.01)


@pytest.fixture(scope="module")
def pair():
    d = np.deg2rad
    return PairGeometry(GearGeometry(25, 2e-3, d(20), 0.0, 20e-3, 20e-3), GearGeometry(60, 2e-3, d(20), 0.0, 20e-3, 20e-3))


def test_tooth_compliance_converges(pair):
    # The pitch-point compliance of the z = 25 tooth on three meshes (0.2, 0.1, 0.05 mm on the
    # loaded tooth, P2 elements): converged to 0.1 % already at 0.2 mm (measured 1e-4; the section
    # measure samples the field at fixed points, so it does not depend on the mesh).
    u = float(pair.roll_angle_pinion(pair.pitch_point))
    c = [build_tooth_fe(pair.pinion, STEEL, h).compliance(u) for h in (0.2e-3, 0.1e-3, 0.05e-3)]
    assert abs(c[1] / c[0] - 1) < 1e-3 and abs(c[2] / c[1] - 1) < 1e-3


def test_crack_seam_opens(pair):
    # A 50 % root crack on the loaded side (a seam whose nodes gmsh's Crack plugin duplicates)
    # makes the tooth more compliant at every contact position, and a deeper one more so.
    us = [float(pair.roll_angle_pinion(s)) for s in (0.3 * pair.path_of_contact, pair.path_of_contact)]
    healthy = build_tooth_fe(pair.pinion, STEEL, 0.1e-3)
    c0 = [healthy.compliance(u) for u in us]
    c30 = [build_tooth_fe(pair.pinion, STEEL, 0.1e-3, crack_level=0.3).compliance(u) for u in us]
    c50 = [build_tooth_fe(pair.pinion, STEEL, 0.1e-3, crack_level=0.5).compliance(u) for u in us]
    assert all(a < b < c for a, b, c in zip(c0, c30, c50))


def test_fe_check_cli(capsys):
    import json

    from geardyn.cli import main

    assert main(["fe-check", "paper", "--stage", "1", "--positions", "5", "--mesh-size", "0.2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("analytical_mean_N_per_m", "fe_mean_N_per_m", "analytical_min_N_per_m", "fe_min_N_per_m",
                "error_mean_percent", "error_min_percent", "mesh_size_mm", "elements"):
        assert key in out
    # The analytical side against geardyn's stiffness engine, an independent path (slices, phases,
    # its own contact search): a helical half's mean over a period equals its transverse slice's mean
    # times b / cos^2(beta_b) (each slice is the same curve, shifted). The FE check samples 5
    # positions and interpolates linearly, which costs up to ~2 % of the mean.
    from geardyn.train import Train

    stage = Train.from_case("paper").stage(1)
    pair = stage.geometry.pair
    k = stage.mesh_stiffness(slices=64, positions=256, faults=())
    engine = k.k_left.mean() * np.cos(pair.base_helix_angle) ** 2
    assert out["analytical_mean_N_per_m"] == pytest.approx(engine, rel=0.02)
    assert out["error_mean_percent"] == pytest.approx((engine - out["fe_mean_N_per_m"]) / out["fe_mean_N_per_m"] * 100,
                                                      abs=2.0)
