"""Units by pint, channel listings, and the provenance of simulate's NetCDF (issue 13, item 4)."""

import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from geardyn.analysis.diagnose import diagnose, to_displacement
from geardyn.io.measured import (
    MeasuredDataError,
    UnitWarning,
    read_provenance,
    read_signal,
    unit_info,
)

FS = 5000.0


@pytest.mark.parametrize("unit, factor, quantity", [
    ("m/s^2", 1.0, "acceleration"), ("g", 9.80665, "acceleration"), ("mm/s^2", 1e-3, "acceleration"),
    ("mm/s", 1e-3, "velocity"), ("in/s", 0.0254, "velocity"), ("um", 1e-6, "displacement"),
    ("m", 1.0, "displacement"), ("mrad", 1e-3, "rotation"), ("deg", np.pi / 180, "rotation"),
    ("N", 1.0, "force"), ("kN", 1e3, "force"),
])
def test_unit_factors_and_quantities(unit, factor, quantity):
    # Conversion factors by definition (the inch is 0.0254 m exactly; g_n = 9.80665 m/s^2 by CGPM 1901)
    f, q = unit_info(unit)
    assert f == pytest.approx(factor, rel=1e-12) and q == quantity


def test_unknown_unit_is_refused():
    with pytest.raises(MeasuredDataError, match="unit 'bogus' is unknown"):
        unit_info("bogus")


def test_unit_override_warns_and_wins(tmp_path):
    # The CSV header says mm; --unit m overrides it (it used to be ignored), with a warning that
    # names both; an equivalent spelling (um vs micrometer) does not warn.
    x = np.sin(np.arange(400) / 7.0)
    path = tmp_path / "d.csv"
    pd.DataFrame({"time": np.arange(400) / FS, "disp [mm]": x}).to_csv(path, index=False)
    assert read_signal(path).samples[3] == pytest.approx(1e-3 * x[3])
    assert read_signal(path).quantity == "displacement"
    with pytest.warns(UnitWarning, match="in mm by the file; using the unit given, m"):
        rec = read_signal(path, unit="m")
    assert rec.samples[3] == pytest.approx(x[3]) and rec.unit == "m" and rec.file_unit == "mm"
    path2 = tmp_path / "u.csv"
    pd.DataFrame({"time": np.arange(400) / FS, "disp [um]": x}).to_csv(path2, index=False)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitWarning)
        assert read_signal(path2, unit="micrometer").samples[3] == pytest.approx(1e-6 * x[3])


def test_a_displacement_is_never_integrated():
    # A displacement (or a rotation) passes through with its mean removed; only accelerations and
    # velocities are integrated.
    x = 1e-6 * np.sin(2 * np.pi * 50 * np.arange(5000) / FS) + 3e-6
    y, report = to_displacement(x, FS, "displacement")
    assert report is None and np.allclose(y, x - x.mean())
    out = diagnose(x, FS, "displacement").to_dict()
    assert out["integration"] is None and out["displacement"]["max_um"] == pytest.approx(1.0, rel=1e-3)
    rot = diagnose(x, FS, "rotation").to_dict()
    assert rot["integration"] is None and "displacement" not in rot and rot["rotation"]["max_urad"] == \
        pytest.approx(1.0, rel=1e-3)


def test_netcdf_channel_listing(tmp_path):
    # A missing variable or label lists what there is; a label in another variable is pointed at.
    t = np.arange(100) / FS
    path = tmp_path / "s.nc"
    xr.Dataset({"displacement": (("time", "translation"), np.zeros((100, 2)), {"units": "m"}),
                "rotation": (("time", "rotation_dof"), np.zeros((100, 1)), {"units": "rad"})},
               coords={"time": t, "translation": ["a.x", "a.y"], "rotation_dof": ["a.theta_z"]}).to_netcdf(path)
    with pytest.raises(MeasuredDataError, match=r"no variable 'dte'; channels: displacement:LABEL with LABEL one "
                                                r"of a\.x, a\.y; rotation:LABEL"):
        read_signal(path, "dte:a.x")
    with pytest.raises(MeasuredDataError, match=r"'a\.theta_z' is in rotation"):
        read_signal(path, "displacement:a.theta_z")
    with pytest.raises(MeasuredDataError, match="name one entry"):
        read_signal(path, "displacement")
    assert read_signal(path, "rotation:a.theta_z").quantity == "rotation"


def test_files_before_the_split_read_per_label(tmp_path):
    # geardyn 0.1 wrote one "displacement" variable in "m or rad": the label decides.
    t = np.arange(100) / FS
    path = tmp_path / "old.nc"
    xr.Dataset({"displacement": (("time", "dof"), np.ones((100, 2)), {"units": "m or rad"})},
               coords={"time": t, "dof": ["g.y", "g.theta_z"]}).to_netcdf(path)
    assert read_signal(path, "displacement:g.y").quantity == "displacement"
    assert read_signal(path, "displacement:g.theta_z").quantity == "rotation"


def test_simulation_netcdf_units_and_provenance(tmp_path, paper_train):
    # simulate writes one CF unit per variable and its provenance; re-reading the file rebuilds
    # the same run (same case, faults, options and run settings: the RK4 result is identical).
    from geardyn.faults import RootCrack, ToothFault

    faults = {1: [ToothFault("pinion", 0, (0,), RootCrack(0.7), "severe")]}
    run = paper_train.simulate(0.01, 0.005, 20000.0, faults=faults)
    path = tmp_path / "sim.nc"
    run.to_netcdf(path, faults=faults)
    with xr.open_dataset(path) as ds:
        assert {ds[v].attrs["units"] for v in ds.data_vars} == {"m", "rad", "N"}
        assert ds["displacement"].attrs["units"] == "m" and ds["rotation"].attrs["units"] == "rad"
        assert "70 % root crack + severe pitting on pinion tooth 0" in ds.attrs["faults"]
        assert ds.attrs["geardyn_version"] and json.loads(ds.attrs["model_json"])["n_dof"] == 48
    prov = read_provenance(path)
    assert prov.faults == faults and prov.options == run.model.options
    again = prov.simulate()
    np.testing.assert_array_equal(again.delta, run.delta)
    np.testing.assert_array_equal(again.q, run.q)
    dte = read_signal(path, "dte:stage1.L")
    assert dte.quantity == "displacement" and dte.unit == "m"
    theta = read_signal(path, "rotation:stage2.gear.L.theta_z")
    assert theta.quantity == "rotation"
    np.testing.assert_array_equal(theta.samples, run.dof("stage2.gear.L.theta_z"))
