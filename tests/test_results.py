"""The simulated response of the reference study's train: spectra, sidebands, trends (geardyn.results.SimulationResult)."""

import numpy as np
import pytest

from geardyn.analysis.spectra import largest_peaks, line_amplitude, sideband_amplitudes
from geardyn.faults import RootCrack, ToothFault


def run(paper, faults=None, duration=0.8):
    # 0.8 s holds whole periods of 750, 312.5, 30 and 12.5 Hz: every line falls on a bin (1.25 Hz)
    return paper.simulate(duration=duration, transient=0.2, faults=faults)


def test_healthy_spectra(healthy_run):
    # Largest DTE lines at the mesh harmonics (within one bin). Stage 1: f_m and 2 f_m are the two
    # largest, and 3 f_m is among the top four; geardyn's 4 f_m (3000 Hz) is as large as 3 f_m
    # because it sits on the broad, damped stage-1 mesh mode (3.9 kHz, zeta 0.24; docs/theory.md §9).
    f, a = healthy_run.spectrum("dte", 1)
    df = f[1] - f[0]
    peaks = [p[0] for p in largest_peaks(f, a, 4, f_min=1.0)]
    assert abs(peaks[0] - 750) <= df and abs(peaks[1] - 1500) <= df
    assert any(abs(p - 2250) <= df for p in peaks)
    f, a = healthy_run.spectrum("dte", 2)
    peaks = [p[0] for p in largest_peaks(f, a, 2, f_min=1.0)]
    assert abs(peaks[0] - 312.5) <= df and abs(peaks[1] - 625) <= df


@pytest.mark.parametrize("stage, spacing", [(1, 30.0), (2, 12.5)])
def test_fault_sidebands(paper, healthy_run, stage, spacing):
    # A 70 % crack + severe pitting on the stage's pinion modulates the mesh once per pinion
    # revolution: sidebands f_m -+ k f_shaft appear, 1000x above the healthy spectrum's level there
    # (the healthy train is periodic with 1/62.5 Hz, so those bins hold only round-off).
    faulty = run(paper, {stage: [ToothFault("pinion", 0, (0,), RootCrack(0.7), "severe")]})
    fm = 750.0 if stage == 1 else 312.5
    f, a = faulty.spectrum("dte", stage)
    fh, ah = healthy_run.spectrum("dte", stage)
    carrier = line_amplitude(f, a, fm)
    for harmonic in (1, 2):
        lo, up = sideband_amplitudes(f, a, harmonic * fm, spacing, 3, tolerance_bins=0)
        lo_h, up_h = sideband_amplitudes(fh, ah, harmonic * fm, spacing, 3, tolerance_bins=0)
        assert np.all(lo > 1e3 * lo_h) and np.all(up > 1e3 * up_h)
        assert np.all(lo > 1e-3 * carrier) and np.all(up > 1e-3 * carrier)
        assert np.all(lo_h < 1e-6 * carrier) and np.all(up_h < 1e-6 * carrier)


def test_seed_trends(paper, healthy_run):
    # The seed's qualitative results: the response of the faulty stage grows with the coupled
    # severity (10/30/50/70 % crack with slight/transitional/moderate/severe pitting on the
    # pinion), and stage 2 responds more than stage 1 to the same fault.
    ladder = [(0.1, "slight"), (0.3, "transitional"), (0.5, "moderate"), (0.7, "severe")]
    for stage in (1, 2):
        dte = [healthy_run.stage_summary(stage)["dte_peak_to_peak_um"]]
        for p, level in ladder:
            r = paper.simulate(duration=0.2, transient=0.1,
                               faults={stage: [ToothFault("pinion", 0, (0,), RootCrack(p), level)]})
            dte.append(r.stage_summary(stage)["dte_peak_to_peak_um"])
        assert np.all(np.diff(dte) > 0), (stage, dte)
        if stage == 1:
            stage1 = r.stage_summary(1)["max_y_displacement_um"]["gear"]
        else:
            assert r.stage_summary(2)["max_y_displacement_um"]["gear"] > stage1


def test_netcdf_output(tmp_path, healthy_run):
    import xarray as xr

    path = tmp_path / "r.nc"
    healthy_run.to_netcdf(path)
    ds = xr.open_dataset(path)
    assert ds.sizes["dof"] == 48 and "stage2.gear.R.theta_z" in list(ds["dof"].values)
    assert {"displacement", "dte", "mesh_force"} <= set(ds.data_vars)
    assert ds.attrs["geardyn_version"] and ds.attrs["case"]
    np.testing.assert_array_equal(ds["dte"].values, healthy_run.delta)
    ds.close()
