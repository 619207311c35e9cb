"""Every user error is one ``geardyn: error:`` line naming the input, exit code 2, no traceback
(issue 12, item 9), and output paths are checked before any computation."""

import json
import os
import shutil
import signal
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from geardyn.cli import main

PAPER = (resources.files("geardyn") / "data" / "cases" / "paper.toml").read_text()
FAST = ["--duration", "0.01", "--transient", "0"]      # a simulation that would finish in a moment


def _files(tmp: Path) -> dict:
    """The bad inputs, written into ``tmp``; keys are used in the table below."""
    f = {}
    f["latin1"] = tmp / "latin1.toml"
    f["latin1"].write_bytes("title = 'Zahnr\u00e4der'\n".encode("latin-1"))
    f["binary"] = tmp / "binary.toml"
    f["binary"].write_bytes(bytes(range(256)))
    f["nested"] = tmp / "nested.toml"
    f["nested"].write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    f["zero_torque"] = tmp / "zero_torque.toml"
    f["zero_torque"].write_text(PAPER.replace("input_torque_Nm = 200", "input_torque_Nm = 0"))
    assert "input_torque_Nm = 200" in PAPER
    f["tiny_mass"] = tmp / "tiny_mass.toml"
    assert "mass_kg = 2\n" in PAPER
    f["tiny_mass"].write_text(PAPER.replace("mass_kg = 2\n", "mass_kg = 1e-300\n", 1))
    f["module_str"] = tmp / "module_str.toml"
    f["module_str"].write_text(PAPER.replace("normal_module_mm = 2\n", 'normal_module_mm = "2"\n', 1))
    f["torque_bool"] = tmp / "torque_bool.toml"
    f["torque_bool"].write_text(PAPER.replace("input_torque_Nm = 200", "input_torque_Nm = true"))
    f["phase_nan"] = tmp / "phase_nan.toml"
    f["phase_nan"].write_text(PAPER.replace("[material]", "[dynamics]\ntransmission_error_um = [1.0]\n"
                                            "transmission_error_phase_deg = [nan]\n\n[material]", 1))
    f["npz_2d"] = tmp / "two_d.npz"
    np.savez(f["npz_2d"], a=np.ones((64, 2)), fs=1000.0)
    f["existing"] = tmp / "existing_file"
    f["existing"].write_text("x")
    f["folder"] = tmp / "folder.png"
    f["folder"].mkdir()
    t = np.arange(64) / 1000.0
    f["csv_text"] = tmp / "text.csv"
    f["csv_text"].write_text("t,a\n" + "".join(f"{x},{'oops' if i == 5 else 1.0}\n" for i, x in enumerate(t)))
    f["csv_header"] = tmp / "header.csv"
    f["csv_header"].write_text("t,a\n")
    f["csv_one_row"] = tmp / "one_row.csv"
    f["csv_one_row"].write_text("t,a\n0.0,1.0\n")
    f["npy_str"] = tmp / "str.npy"
    np.save(f["npy_str"], np.array(["a", "b"] * 20))
    f["npy_0d"] = tmp / "zero_d.npy"
    np.save(f["npy_0d"], np.float64(1.0))
    f["npy_3d"] = tmp / "three_d.npy"
    np.save(f["npy_3d"], np.zeros((4, 4, 4)))
    f["npz_nodata"] = tmp / "nodata.npz"
    np.savez(f["npz_nodata"], fs=1000.0)
    f["npz_fs_array"] = tmp / "fs_array.npz"
    np.savez(f["npz_fs_array"], a=np.ones(64), fs=np.array([1000.0, 2000.0]))
    f["npz_fs_str"] = tmp / "fs_str.npz"
    np.savez(f["npz_fs_str"], a=np.ones(64), fs=np.array("fast"))
    f["tdms_empty"] = tmp / "empty.tdms"
    from nptdms import TdmsWriter

    with TdmsWriter(str(f["tdms_empty"])):
        pass
    import xarray as xr

    f["nc_empty"] = tmp / "empty.nc"
    xr.Dataset(attrs={"title": "nothing"}).to_netcdf(f["nc_empty"])
    f["nc_cf_time"] = tmp / "cf_time.nc"
    xr.Dataset({"a": ("time", np.sin(2 * np.pi * 50 * t))}, coords={"time": ("time", t, {"units": "seconds since 2020-01-01"})}
               ).to_netcdf(f["nc_cf_time"])
    f["signal"] = tmp / "ok.csv"
    f["signal"].write_text("a\n" + "".join(f"{np.sin(i)}\n" for i in range(256)))
    return f


# (argv with {name} placeholders, text the error line must contain)
TABLE = [
    # output paths, checked before the computation
    (["simulate", "paper", *FAST, "--out", "{tmp}/missing/dir/run.nc"], "missing/dir/run.nc"),
    (["simulate", "paper", *FAST, "--out", "{folder}"], "folder.png"),
    (["simulate", "paper", *FAST, "--plot", "{tmp}/plot.xyz"], "plot.xyz"),
    (["stiffness", "paper", "--stage", "1", "--positions", "8", "--slices", "4", "--csv", "{tmp}/missing/k.csv"],
     "missing/k.csv"),
    (["stiffness", "paper", "--positions", "8", "--slices", "4", "--plot", "{folder}"], "folder.png"),
    (["stiffness", "paper", "--positions", "8", "--slices", "4", "--plot", "{tmp}/k.unknownsuffix"], "k.unknownsuffix"),
    (["modes", "paper", "--plot", "{tmp}/missing/c.png"], "missing/c.png"),
    (["reproduce", "--quick", "--out", "{existing}"], "existing_file"),
    (["sweep", "paper-grid", "--out", "{tmp}/missing/w.zarr"], "missing/w.zarr"),
    # case and sweep files
    (["simulate", "{latin1}", *FAST], "latin1.toml"),
    (["stiffness", "{binary}"], "binary.toml"),
    (["modes", "{nested}"], "nested.toml"),
    (["sweep", "{latin1}", "--out", "{tmp}/w.zarr"], "latin1.toml"),
    (["sweep", "{nested}", "--out", "{tmp}/w.zarr"], "nested.toml"),
    # numbers out of range
    (["simulate", "paper", *FAST, "--integrator", "dopri54", "--rtol", "0"], "--rtol"),
    (["simulate", "paper", *FAST, "--integrator", "dopri54", "--rtol", "-1"], "--rtol"),
    (["simulate", "paper", "--duration", "0.01", "--transient", "nan"], "--transient"),
    (["simulate", "paper", "--duration", "0.01", "--transient", "inf"], "--transient"),
    (["simulate", "paper", "--duration", "inf"], "--duration"),
    (["simulate", "paper", "--duration", "1e-5"], "--duration"),
    (["simulate", "paper", "--duration", "1e9"], "--duration"),
    (["simulate", "paper", *FAST, "--sample-rate", "inf"], "--sample-rate"),
    (["simulate", "paper", "--duration", "0.01", "--sample-rate", "1e12"], "--sample-rate"),
    (["simulate", "paper", *FAST, "--modes-below", "nan"], "--modes-below"),
    (["analyze", "{signal}", "--fs", "inf"], "--fs"),
    (["analyze", "{signal}", "--fs", "1e-300"], "--fs"),
    (["analyze", "{signal}", "--fs", "0"], "--fs"),
    (["analyze", "{signal}", "--fs", "-1"], "--fs"),
    (["stiffness", "{zero_torque}", "--hertz", "nonlinear", "--positions", "8", "--slices", "4"], "--hertz"),
    (["simulate", "{tiny_mass}", *FAST], "mass_kg"),
    # readers
    (["analyze", "{csv_text}"], "text.csv"),
    (["analyze", "{npy_str}", "--fs", "1000"], "str.npy"),
    (["analyze", "{npy_0d}", "--fs", "1000"], "zero_d.npy"),
    (["analyze", "{npy_3d}", "--fs", "1000"], "three_d.npy"),
    (["analyze", "{npz_nodata}"], "nodata.npz"),
    (["analyze", "{npz_fs_array}"], "fs_array.npz"),
    (["analyze", "{npz_fs_str}"], "fs_str.npz"),
    (["analyze", "{tdms_empty}", "--fs", "1000"], "empty.tdms"),
    (["analyze", "{nc_empty}", "--fs", "1000"], "empty.nc"),
    (["analyze", "{csv_header}"], "header.csv: 0 data row"),
    (["analyze", "{csv_one_row}"], "one_row.csv: 1 data row"),
    # silent nonsense that is now refused (item 10)
    (["simulate", "{module_str}", *FAST], "normal_module_mm = '2'"),
    (["simulate", "{torque_bool}", *FAST], "input_torque_Nm = True"),
    (["simulate", "{phase_nan}", *FAST], "transmission_error_phase_deg"),
    (["stiffness", "paper", "--stage", "1", "--groove-widths", "2,-1", "--positions", "8", "--slices", "4"],
     "--groove-widths"),
    (["analyze", "{npz_2d}"], "shape (64, 2)"),
    (["analyze", "{signal}", "--fs", "1000", "--unit", "mm", "--input", "acceleration"], "--input acceleration"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bad_inputs")
    return tmp, _files(tmp)


@pytest.mark.parametrize("argv, needle", TABLE, ids=[f"{a[0]}: {n}" for a, n in TABLE])
def test_user_error_is_one_line(files, argv, needle, capsys):
    tmp, f = files
    args = [a.format(tmp=tmp, **f) for a in argv]
    try:
        code = main(args)
    except SystemExit as exit_:                # argparse's own errors
        code = exit_.code
    err = capsys.readouterr().err
    created = (tmp / "missing").exists()      # no command creates a missing output folder
    shutil.rmtree(tmp / "missing", ignore_errors=True)
    lines = [line for line in err.splitlines() if line.startswith("geardyn: error:")]
    assert not created
    assert code == 2, err
    assert len(lines) == 1, err
    assert needle in lines[0], lines[0]
    assert "Traceback" not in err


def test_output_path_checked_before_the_run(tmp_path, monkeypatch, capsys):
    # simulate --out into a missing folder fails before the integration starts, not after it
    import geardyn.train

    def never(*args, **kwargs):
        raise AssertionError("the simulation ran although its output path is impossible")

    monkeypatch.setattr(geardyn.train.Train, "simulate", never)
    assert main(["simulate", "paper", "--out", str(tmp_path / "no" / "run.nc")]) == 2
    assert "no/run.nc" in capsys.readouterr().err


def test_full_disk_is_one_line(tmp_path, monkeypatch, capsys):
    import errno

    from geardyn.io import results

    def full(src, dst):
        raise OSError(errno.ENOSPC, "No space left on device", str(dst))

    monkeypatch.setattr(results.os, "replace", full)
    code = main(["stiffness", "paper", "--stage", "1", "--positions", "8", "--slices", "4",
                 "--csv", str(tmp_path / "k.csv")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("geardyn: error:") == 1 and "No space left" in err and "k.csv" in err, err


def test_killed_simulate_leaves_no_temp_file(tmp_path):
    # SIGTERM while the NetCDF is being written: the handler of the CLI entry point unwinds, and the
    # temporary file is removed. The write is made slow on purpose (a patched to_netcdf that sleeps
    # after writing), so that the signal surely arrives during it.
    out = tmp_path / "run.nc"
    script = (
        "import time, xarray\n"
        "orig = xarray.Dataset.to_netcdf\n"
        "def slow(self, path, *a, **k):\n"
        "    orig(self, path, *a, **k); print('written', flush=True); time.sleep(60)\n"
        "xarray.Dataset.to_netcdf = slow\n"
        "from geardyn.cli import main\n"
        f"raise SystemExit(main(['simulate', 'paper', '--duration', '0.01', '--transient', '0', '--out', {str(out)!r}]))\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    tmp_file = tmp_path / f".run.nc.{proc.pid}.tmp"
    assert proc.stdout.readline().strip() == "written"       # blocks until the temporary file is complete
    assert tmp_file.exists()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0 and "Traceback" not in err, err
    assert not tmp_file.exists() and not out.exists()


def test_stale_temp_file_of_a_dead_process_is_swept(tmp_path, capsys):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".k.csv.{dead.pid}.tmp"
    stale.write_text("half a file")
    alive = tmp_path / f".k.csv.{os.getppid()}.tmp"          # a live process's: left alone
    alive.write_text("being written")
    assert main(["stiffness", "paper", "--stage", "1", "--positions", "8", "--slices", "4",
                 "--csv", str(tmp_path / "k.csv")]) == 0
    assert not stale.exists() and alive.exists() and (tmp_path / "k.csv").exists()


def test_json_output_is_valid_json(capsys):
    # NaN is not JSON: the CLI prints null instead (item 10)
    from geardyn.cli._common import print_json

    print_json({"a": float("nan"), "b": [1.0, float("inf")], "c": np.float64("nan")})
    text = capsys.readouterr().out
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"invalid JSON token {c}")) == \
        {"a": None, "b": [1.0, None], "c": None}


def test_cf_time_coordinate_gives_the_rate(files):
    # CF "seconds since <date>" was decoded to datetimes and refused; it is a time in seconds
    from geardyn.io.measured import read_signal

    _, f = files
    assert read_signal(f["nc_cf_time"], "a").sample_rate == pytest.approx(1000.0, rel=1e-9)


def test_uint8_wav_has_no_dc_offset(tmp_path):
    # 8-bit WAV is offset binary (128 = 0): a sine read back has zero mean, not 0.5
    from scipy.io import wavfile

    from geardyn.io.measured import read_signal

    x = np.round(128 + 100 * np.sin(2 * np.pi * np.arange(800) / 40)).astype(np.uint8)
    wavfile.write(tmp_path / "u8.wav", 8000, x)
    rec = read_signal(tmp_path / "u8.wav")
    # 20 whole periods: the mean of the rounded sine is within 1/128 of zero (rounding), vs 0.5 before
    assert abs(rec.samples.mean()) < 1 / 128
    assert rec.samples.max() == pytest.approx(100 / 128, abs=1 / 128)


@pytest.mark.parametrize("replace, cause", [
    (("youngs_modulus_GPa = 206", "youngs_modulus_GPa = 0.01"), "mean mesh stiffness"),   # ~4e4 N/m
    (("input_torque_Nm = 200", "input_torque_Nm = 9000000"), "more than the normal module"),
])
def test_meaningless_design_warns_with_its_cause(tmp_path, capsys, replace, cause):
    case = tmp_path / "absurd.toml"
    assert replace[0] in PAPER
    case.write_text(PAPER.replace(*replace))
    assert main(["simulate", str(case), *FAST, "--json"]) == 0
    warned = [line for line in capsys.readouterr().err.splitlines() if line.startswith("geardyn: warning:")]
    assert any(cause in line for line in warned), warned


def test_plausible_design_does_not_warn(capsys):
    from geardyn.train import Train

    train = Train.from_case("paper")
    assert train.check_plausible(train.simulate(0.01, 0.0)) == []
