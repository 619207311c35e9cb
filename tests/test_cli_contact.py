"""Case keys of modifications and errors, and the ``geardyn contact`` command."""

import json

import numpy as np
import pytest
from test_cli_stiffness import VALID

from geardyn.cli import main
from geardyn.io.case import load_case
from geardyn.train import Train

MODIFIED = VALID.replace("teeth = 25\nbore_radius_mm = 20", """teeth = 25
bore_radius_mm = 20
[stage.pinion.modification]
tip_relief_um = 12
tip_relief_start_diameter_mm = 54
tip_relief_shape = "parabolic"
crowning_um = 4
[stage.pinion.errors]
runout_um = 5
runout_phase_deg = 90
stagger_error_um = 10""")


def test_modification_and_error_keys_reach_the_stage(tmp_path):
    path = tmp_path / "mod.toml"
    path.write_text(MODIFIED)
    stage = Train.from_case(load_case(path)).stage(1)
    mod, err = stage.pinion_modification, stage.pinion_errors
    # case units -> SI, exact conversions
    assert mod.tip_relief == pytest.approx(12e-6, rel=1e-12)
    assert mod.tip_relief_start_diameter == pytest.approx(54e-3, rel=1e-12)
    assert mod.tip_relief_shape == "parabolic" and mod.crowning == pytest.approx(4e-6, rel=1e-12)
    assert err.runout_phase == pytest.approx(np.pi / 2, rel=1e-12)
    assert err.stagger_error == pytest.approx(10e-6, rel=1e-12)
    assert stage.gear_modification is None and stage.gear_errors is None
    assert stage.contact_periods() == 25                         # runout repeats once per pinion turn


BAD = [
    ("tip_relief_um = 12", "tip_relief_um = -1", "stage[0].pinion.modification.tip_relief_um = -1"),
    ("tip_relief_start_diameter_mm = 54", "tip_relief_start_diameter_mm = 54\ntip_relief_start_roll_angle_deg = 20",
     "not both"),
    ("tip_relief_start_diameter_mm = 54", "tip_relief_start_diameter_mm = 40", "below the base diameter"),
    ("runout_um = 5", "runout_um = 5\ntooth_position_errors_um = [1, 2]", "2 tooth position errors for a gear of 25"),
    ("crowning_um = 4", "crowning_um = 4\nend_relief_um = 3", "end_relief_length"),
    ('tip_relief_shape = "parabolic"', 'tip_relief_shape = "cubic"', "tip_relief_shape"),
]


@pytest.mark.parametrize("old, new, expected", BAD, ids=[b[2][:30] for b in BAD])
def test_bad_modification_keys(tmp_path, capsys, old, new, expected):
    assert old in MODIFIED
    path = tmp_path / "bad.toml"
    path.write_text(MODIFIED.replace(old, new, 1))
    assert main(["contact", str(path), "--torques", "100", "--positions", "8", "--slices", "4"]) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("geardyn: error:") == 1


def test_contact_json(capsys, tmp_path):
    png, csv = tmp_path / "c.png", tmp_path / "c.csv"
    assert main(["contact", "paper", "--stage", "1", "--torques", "100,200", "--tip-relief-um", "0,10",
                 "--slices", "16", "--positions", "32", "--json", "--plot", str(png), "--csv", str(csv)]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("torques_Nm", "ste_peak_to_peak_um", "ste_mean_um", "effective_contact_ratio",
                "geometric_contact_ratio", "mesh_force_N", "loaded_mean_stiffness_N_per_m", "load_share_left",
                "axial_shift_um", "harris_map", "compliance_model"):
        assert key in out
    assert out["compliance_model"] == "classic"
    # F_n = T / (r_b1 cos beta_b), written out from the case (m_n 2 mm, 20 deg, 15 deg, z 25): exact
    a_t = np.arctan(np.tan(np.deg2rad(20)) / np.cos(np.deg2rad(15)))
    r_b1 = 25 * 2e-3 / np.cos(np.deg2rad(15)) / 2 * np.cos(a_t)
    beta_b = np.arctan(np.tan(np.deg2rad(15)) * np.cos(a_t))
    assert out["mesh_force_N"] == pytest.approx([100 / (r_b1 * np.cos(beta_b)), 200 / (r_b1 * np.cos(beta_b))],
                                                rel=1e-12)
    # the unmodified case is linear: STE doubles with the torque (1e-9)
    assert out["ste_mean_um"][1] == pytest.approx(2 * out["ste_mean_um"][0], rel=1e-9)
    # the 0 um row of the Harris map is the unmodified case itself (same solve)
    assert out["harris_map"][0]["ste_peak_to_peak_um"] == pytest.approx(out["ste_peak_to_peak_um"], rel=1e-12)
    # symmetric halves: equal shares (0.1 %)
    assert out["load_share_left"] == pytest.approx([0.5, 0.5], abs=1e-3)
    assert png.stat().st_size > 10_000 and csv.read_text().startswith("pinion_angle_rad,ste_um")


def test_contact_text_and_bad_torque(capsys):
    assert main(["contact", "paper", "--torques", "100", "--slices", "8", "--positions", "16"]) == 0
    text = capsys.readouterr().out
    assert "loaded tooth contact" in text and "left share" in text
    assert main(["contact", "paper", "--torques", "0"]) == 2
    assert "--torques" in capsys.readouterr().err


def test_dynamics_mesh_key(tmp_path, capsys):
    path = tmp_path / "ltca.toml"
    path.write_text(MODIFIED.replace("[[stage]]", '[dynamics]\nmesh = "ltca"\n\n[[stage]]', 1))
    assert Train.from_case(load_case(path)).options.mesh == "ltca"
    path.write_text(MODIFIED.replace("[[stage]]", '[dynamics]\nmesh = "fe"\n\n[[stage]]', 1))
    assert main(["simulate", str(path), "--duration", "0.05"]) == 2
    assert "dynamics.mesh = 'fe'" in capsys.readouterr().err
