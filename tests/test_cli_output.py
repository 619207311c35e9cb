"""Consistent CLI output: each warning once per run, a `wrote PATH` line for every file written."""

import pytest

from geardyn.cli import main


def warnings_of(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("geardyn: warning:")]


@pytest.mark.parametrize("argv, expected", [
    # both stages have the same z = 25 pinion on a 20 mm bore: its Sainsot range warning once, and
    # the z = 75 gear's once; the z = 60 gear is inside the range
    (["stiffness", "paper", "--slices", "8", "--positions", "32"], {"z = 25", "z = 75"}),
    # the Table 3 analog computes dozens of stiffness curves of the same stage: still one warning
    (["faults", "table", "paper", "--stage", "1", "--slices", "4", "--positions", "16"], {"z = 25"}),
])
def test_each_warning_is_printed_once_per_run(argv, expected, capsys):
    assert main(argv) == 0
    lines = warnings_of(capsys.readouterr().err)
    assert len(lines) == len(set(lines)) == len(expected)
    assert {line.split(" gear body")[0].removeprefix("geardyn: warning: ") for line in lines} == expected


def test_warnings_again_in_the_next_run(capsys):
    # "once" is per run (per call of main), not per Python session
    for _ in range(2):
        assert main(["stiffness", "paper", "--stage", "1", "--slices", "4", "--positions", "16"]) == 0
        assert len(warnings_of(capsys.readouterr().err)) == 1


def test_every_written_file_is_announced(tmp_path, capsys):
    csv_path, png = tmp_path / "k.csv", tmp_path / "k.png"
    assert main(["stiffness", "paper", "--stage", "1", "--slices", "4", "--positions", "16",
                 "--csv", str(csv_path), "--plot", str(png)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert [line for line in err if line.startswith("wrote ")] == [f"wrote {csv_path}", f"wrote {png}"]
    assert csv_path.is_file() and png.is_file()
