"""Faults in case files and on the command line (exit code 2 on impossible faults)."""

import json

import numpy as np
import pytest
from test_cli_stiffness import VALID

from geardyn.cli import main
from geardyn.io.case import load_case, stage_faults

CRACK = '\n[[stage.fault]]\nkind = "crack"\ngear = "pinion"\nhalf = "left"\ntooth = 0\nlevel_percent = 50\n'
PITS = '\n[[stage.fault]]\nkind = "pitting"\ngear = "pinion"\nhalf = "left"\ntooth = 0\nlevel = "moderate"\n'


def write(tmp_path, text):
    path = tmp_path / "case.toml"
    path.write_text(text)
    return str(path)


def test_case_file_faults_are_used(tmp_path, capsys):
    path = write(tmp_path, VALID + CRACK + PITS)
    faults = stage_faults(load_case(path), 0)
    assert len(faults) == 1 and faults[0].crack.level == 0.5 and faults[0].pitting == "moderate"
    assert main(["stiffness", path, "--stage", "1", "--json", "--slices", "32", "--positions", "64"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("healthy_mean_N_per_m", "faulty_min_N_per_m", "reduction_percent_max", "reduction_percent_t1",
                "reduction_percent_t2", "coupling_case"):
        assert key in out
    assert out["reduction_percent_max"] > 0 and out["coupling_case"] in (2, 3)


@pytest.mark.parametrize("fault, expected", [
    (CRACK.replace("level_percent = 50", "level_percent = 120"), "fault[0].crack.level_percent = 120"),
    (CRACK.replace("tooth = 0", "tooth = 99"), "pinion tooth 99 does not exist"),
    (PITS.replace('level = "moderate"', "pits = [{y_mm = 10, height_mm = 2.5, radius_mm = 0.3, depth_mm = 5}]"),
     "deeper than the tooth"),
    (PITS.replace('level = "moderate"', "pits = [{y_mm = 10, height_mm = 9, radius_mm = 0.3, depth_mm = 0.3}]"),
     "outside the active flank"),
    (PITS.replace('level = "moderate"', "pits = [{y_mm = 30, height_mm = 2.5, radius_mm = 0.3, depth_mm = 0.3}]"),
     "outside the face width"),
    (PITS.replace('level = "moderate"', 'level = "awful"'), "fault[0].pitting.level = 'awful'"),
    (PITS.replace('level = "moderate"', ""), "exactly one of 'level' or 'pits'"),
])
def test_impossible_faults_exit_2(tmp_path, capsys, fault, expected):
    assert main(["stiffness", write(tmp_path, VALID + fault)]) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err


def test_two_cracks_on_one_tooth_exit_2(tmp_path, capsys):
    assert main(["stiffness", write(tmp_path, VALID + CRACK + CRACK)]) == 2
    assert "a second crack on pinion tooth 0" in capsys.readouterr().err


def test_half_on_a_spur_gear_exit_2(tmp_path, capsys):
    spur = (VALID.replace('kind = "herringbone"', 'kind = "spur"').replace("helix_angle_deg = 15", "helix_angle_deg = 0")
            .replace("relief_groove_width_mm = 3\n", ""))
    assert main(["stiffness", write(tmp_path, spur + CRACK)]) == 2
    assert "has no halves" in capsys.readouterr().err
    assert main(["stiffness", write(tmp_path, spur), "--crack", "30", "--half", "right"]) == 2
    assert "--half: a spur stage has one mesh" in capsys.readouterr().err


@pytest.mark.parametrize("args, expected", [
    (["--crack", "150"], "--crack: crack level = 150 %: allowed 0 to 100 %"),
    (["--crack", "30", "--tooth", "25"], "--tooth: pinion tooth 25 does not exist"),
    (["--tooth", "3"], "add --crack PCT or --pitting LEVEL"),
])
def test_cli_fault_options_errors(capsys, args, expected):
    assert main(["stiffness", "paper", "--stage", "1", *args]) == 2
    assert expected in capsys.readouterr().err


def test_revolution_csv_and_plot(tmp_path, capsys):
    csv, png = tmp_path / "k.csv", tmp_path / "k.png"
    assert main(["stiffness", "paper", "--stage", "2", "--crack", "70", "--pitting", "severe", "--revolution",
                 "--slices", "16", "--positions", "16", "--csv", str(csv), "--plot", str(png)]) == 0
    lines = csv.read_text().strip().split("\n")
    assert len(lines) == 1 + 25 * 16          # one revolution of the z = 25 pinion
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_faults_table_json(capsys, paper):
    assert main(["faults", "table", "paper", "--stage", "1", "--json", "--slices", "16", "--positions", "64"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["rows"]) == 16
    row = out["rows"][0]
    for key in ("pitting_reduction_percent", "crack_reduction_percent", "coupled_reduction_percent",
                "pitting_influence_percent", "crack_influence_percent", "seed_coupled_reduction_percent"):
        assert key in row
    # Independent of the table code: the three reductions at instant t1, recomputed here from the
    # stage's TVMS with each fault alone. The instant t1 (the faulty tooth's contact reaching the
    # first pit) is found from the pit layout; both sides evaluate the same angle, so they agree to
    # round-off (1e-9 relative).
    from geardyn.faults import RootCrack, ToothFault
    from geardyn.reproduction.tables import fault_instants

    stage = paper.stage(1)
    pits = ToothFault("pinion", 0, (0,), None, row["pitting"])
    t1 = np.array([fault_instants(stage, pits)[0]])
    k_h = stage.mesh_stiffness(slices=16, pinion_angle=t1, faults=()).total[0]

    def drop(fault):
        return (k_h - stage.mesh_stiffness(slices=16, pinion_angle=t1, faults=[fault]).total[0]) / k_h * 100

    crack = RootCrack(row["crack_percent"] / 100)
    d_p, d_c = drop(pits), drop(ToothFault("pinion", 0, (0,), crack))
    d_t = drop(ToothFault("pinion", 0, (0,), crack, row["pitting"]))
    assert row["pitting_reduction_percent"] == pytest.approx(d_p, rel=1e-9)
    assert row["crack_reduction_percent"] == pytest.approx(d_c, rel=1e-9)
    assert row["coupled_reduction_percent"] == pytest.approx(d_t, rel=1e-9)
    assert row["pitting_influence_percent"] == pytest.approx(d_p / d_t * 100, rel=1e-9)
