"""Fault sweeps on dask.distributed: equal to a serial run, resumable, failures recorded, remote cluster."""

import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from dask_helpers import dask_processes

from geardyn.sweep import STATUS_DONE, STATUS_FAILED, SweepSpec, open_sweep, run_sweep

SWEEP = {
    "case": "paper",
    "simulation": {"duration_s": 0.05, "transient_s": 0.02, "sample_rate_Hz": 10000},
    "axes": {"stage": [1], "crack_percent": [0, 30, 70], "pitting": ["none", "severe"], "noise_level": [0.05]},
}
VARIABLES = ("status", "tvms_mean_N_per_m", "tvms_reduction_max_percent", "kurtosis", "fm4", "dte", "acceleration")


@pytest.fixture(scope="module")
def spec():
    return SweepSpec.model_validate(SWEEP)


@pytest.fixture(scope="module")
def serial(spec, tmp_path_factory):
    store = tmp_path_factory.mktemp("serial") / "serial.zarr"
    report = run_sweep(spec, store, serial=True, progress=None)
    assert report.done == 6 and report.failed == 0
    return open_sweep(store).load()


def assert_same(a, b):
    for name in VARIABLES:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def test_local_cluster_equals_serial(spec, serial, tmp_path):
    # A real LocalCluster with 2 worker processes: every case exactly as the serial run (the cases
    # are deterministic, noise seeded by the case index), every case done once.
    store = tmp_path / "dask.zarr"
    report = run_sweep(spec, store, workers=2, progress=None)
    assert (report.done, report.failed, report.skipped) == (6, 0, 0)
    ds = open_sweep(store).load()
    assert_same(ds, serial)
    assert np.all(ds["status"].values == STATUS_DONE)
    # the dataset is labelled by the sweep's coordinates
    assert list(ds["crack_percent"].values) == [0, 30, 70] and list(ds["pitting"].values) == ["none", "severe"]
    assert ds["tvms_reduction_max_percent"].sel(crack_percent=70, pitting="severe").item() > \
        ds["tvms_reduction_max_percent"].sel(crack_percent=30, pitting="none").item() > 0


def test_killed_worker_loses_nothing(spec, serial, tmp_path):
    # SIGKILL one of two worker processes while it runs a case: the scheduler must see that task
    # lost and run it again (its transition log shows the key processing twice, once on the dead
    # worker), the nanny restarts the worker, and the result equals the serial run, every case once.
    from distributed import Client, LocalCluster

    store = tmp_path / "killed.zarr"
    lost = {}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=50) as cluster, Client(cluster) as client:
        pids = client.run(os.getpid)
        victim = min(pids)

        def killer():
            deadline = time.time() + 60
            while time.time() < deadline:
                running = [k for k in client.processing().get(victim, ()) if str(k).startswith("geardyn-case")]
                if running:
                    lost["keys"] = running
                    os.kill(pids[victim], signal.SIGKILL)
                    return
                time.sleep(0.02)

        thread = threading.Thread(target=killer)
        thread.start()
        report = run_sweep(spec, store, client=client, progress=None)
        thread.join()

        def processing_count(dask_scheduler, keys):
            return {k: sum(1 for entry in dask_scheduler.transition_log if entry[0] == k and entry[2] == "processing")
                    for k in keys}

        counts = client.run_on_scheduler(processing_count, keys=lost.get("keys", []))
    assert lost.get("keys"), "the killer found no case running on the victim worker"
    assert all(n >= 2 for n in counts.values()), counts     # lost with the worker, then rescheduled
    assert report.done == 6 and report.failed == 0
    assert_same(open_sweep(store).load(), serial)


def test_interrupted_client_resumes(spec, serial, tmp_path):
    # Kill the whole `geardyn sweep` process group after two cases are stored, then resume: the
    # finished cases are kept (not recomputed), the rest run, and the dataset equals the serial run.
    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text(_toml(SWEEP))
    store = tmp_path / "interrupted.zarr"
    proc = subprocess.Popen([sys.executable, "-m", "geardyn.cli", "sweep", str(sweep_file), "--out", str(store),
                             "--workers", "1", "--no-progress"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    done = 0
    while time.time() < deadline and proc.poll() is None:
        try:
            done = int((open_sweep(store)["status"].values == STATUS_DONE).sum())
        except Exception:  # noqa: BLE001
            done = 0
        if done >= 2:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = open_sweep(store).load()
    kept = before["status"].values == STATUS_DONE
    assert 2 <= kept.sum() < 6
    report = run_sweep(spec, store, resume=True, serial=True, progress=None)
    assert report.skipped == kept.sum() and report.done == 6 - kept.sum()
    after = open_sweep(store).load()
    assert_same(after, serial)
    # the kept cases were not rewritten
    np.testing.assert_array_equal(after["wall_time_s"].values[kept], before["wall_time_s"].values[kept])


def test_failing_case_is_recorded(tmp_path):
    # An impossible crack level in one case: that case is stored with its error, the others run.
    spec = SweepSpec.model_validate({**SWEEP, "axes": {"stage": [1], "crack_percent": [30, 150]}})
    store = tmp_path / "fail.zarr"
    report = run_sweep(spec, store, serial=True, progress=None)
    assert (report.done, report.failed) == (1, 1)
    ds = open_sweep(store).load()
    bad = ds.sel(crack_percent=150).squeeze()
    assert int(bad["status"]) == STATUS_FAILED and "crack level = 150 %" in str(bad["error"].values)
    good = ds.sel(crack_percent=30).squeeze()
    assert int(good["status"]) == STATUS_DONE and np.isfinite(good["tvms_mean_N_per_m"])


def test_remote_scheduler_and_workers(spec, serial, tmp_path):
    # A scheduler and two workers started as separate processes on 127.0.0.1, as on a cluster.
    with dask_processes(2) as address:
        store = tmp_path / "remote.zarr"
        report = run_sweep(spec, store, scheduler=address, progress=None)
        assert report.done == 6
        assert_same(open_sweep(store).load(), serial)


def test_paper_grid_ships():
    from geardyn.sweep import load_sweep

    spec = load_sweep("paper-grid")
    cases = spec.cases()
    assert len(cases) == 50
    faulty = [c for c in cases if c["crack_percent"] and c["pitting"] != "none"]
    assert len(faulty) == 32                          # 16 crack x pitting combinations on each stage


def _toml(d, prefix=""):
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {_value(v)}")
    for k, v in tables:
        lines.append(f"[{prefix}{k}]")
        lines.append(_toml(v, prefix=f"{prefix}{k}."))
    return "\n".join(lines)


def _value(v):
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(v)
