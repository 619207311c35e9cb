"""`geardyn reproduce --quick`: the report builds, holds every table, loads cleanly, shows the seed's trends."""

import json
import os
import re
import shutil
import subprocess
import tempfile

import numpy as np
import pytest

from geardyn.cli import main

TABLES = ("table1", "table3", "table4", "table7", "table8", "table9", "sidebands", "iso")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["reproduce", "--quick", "--out", str(out), "--no-progress"]) == 0
    return out, json.loads((out / "results.json").read_text())


def numbers(obj):
    if isinstance(obj, dict):
        return [x for v in obj.values() for x in numbers(v)]
    if isinstance(obj, list):
        return [x for v in obj for x in numbers(v)]
    return [obj] if isinstance(obj, (int, float)) and not isinstance(obj, bool) else []


def test_every_table_has_numbers(report):
    _, r = report
    for key in TABLES:
        assert key in r, key
        values = numbers(r[key])
        assert values and all(np.isfinite(values)), key
    assert len(r["table3"]["rows"]) == 16 and len(r["table7"]["rows"]) == 5
    assert r["table4"]["rows"], "the FE check must run (gmsh and scikit-fem are test dependencies)"


def test_seed_trends_hold(report):
    _, r = report
    # stiffness reduction grows with the coupled severity (crack and pitting of the same rank)
    diag = {(x["crack"], x["pitting"]): x["coupled_reduction_percent"] for x in r["table3"]["rows"]}
    ladder = [diag[(k, k)] for k in ("slight", "transitional", "moderate", "severe")]
    assert np.all(np.diff(ladder) > 0)
    # response amplitude grows with severity, on both stages; stage 2 responds more than stage 1
    for key in ("stage1_amplitude_um", "stage2_amplitude_um"):
        assert np.all(np.diff([x[key] for x in r["table7"]["rows"]]) > 0), key
    for x in r["table8"]["rows"]:
        assert x["stage2_max_displacement_um"] > x["stage1_max_displacement_um"]
    # sidebands appear only with a fault, at the faulty pinion's shaft frequency
    for x in r["sidebands"]:
        if x["case"] == "healthy":
            assert x["count"] == 0
        else:
            assert x["count"] > 0 and x["spacing_Hz"] == pytest.approx(x["seed_spacing_Hz"], abs=1e-9)


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def test_report_loads_in_headless_chromium(report):
    out, _ = report
    browser = chromium()
    if browser is None:
        if os.environ.get("CI") == "true":
            pytest.fail("CI must have Chromium: .ci/run installs Debian's chromium package")
        pytest.skip("no Chromium on this machine (.ci/run installs it)")
    html = out / "report.html"
    text = html.read_text()
    assert "http://" not in text.replace("http://www.w3.org", "") and "https://" not in text   # self-contained
    proc = subprocess.run(
        [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         f"--user-data-dir={tempfile.mkdtemp()}", "--virtual-time-budget=5000", "--dump-dom", html.as_uri()],
        capture_output=True, text=True, timeout=120, check=False)
    dom = proc.stdout
    body = re.search(r"<body([^>]*)>", dom).group(1)
    attrs = dict(re.findall(r'data-([\w-]+)="(\d+)"', body))
    assert int(attrs["figures-total"]) >= 3
    assert attrs["figures-ok"] == attrs["figures-total"]          # every figure decoded, non-zero size
    assert attrs["console-errors"] == "0"
