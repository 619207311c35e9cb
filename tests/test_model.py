"""The assembled train (geardyn.dynamics.model, .build): symmetry, options, fault periods (modes: test_modes.py)."""

import numpy as np
import pytest

from geardyn.analysis.spectra import line_amplitude, sideband_amplitudes
from geardyn.dynamics.build import DynamicsOptions
from geardyn.dynamics.integrators import integrate
from geardyn.faults import RootCrack, ToothFault


def test_symmetric_halves_have_no_net_axial_force(paper, healthy_model):
    # Identical halves of opposite hand: the axial mesh forces sin(beta_b) F_L and -sin(beta_b) F_R
    # cancel on each herringbone body pair (< 1 % of one half's axial force, docs/theory.md §7). A crack
    # on the left half breaks the symmetry.
    sin_b = np.sin(paper.stage(1).geometry.pair.base_helix_angle)
    out = integrate(healthy_model, 0.05, 20000.0, transient=0.05)
    for stage in (1, 2):
        L, R = [i for i, m in enumerate(healthy_model.meshes) if m.stage == stage]
        net = np.abs(out.force[:, L] - out.force[:, R]) * sin_b
        assert net.max() < 0.01 * sin_b * out.force[:, L].mean()
    faulty = paper.dynamic_model({1: [ToothFault("pinion", 0, (0,), RootCrack(0.7))]})
    out = integrate(faulty, 0.05, 20000.0, transient=0.05)
    net = np.abs(out.force[:, 0] - out.force[:, 1]) * sin_b
    assert net.max() > 0.01 * sin_b * out.force[:, 0].mean()


def test_fourier_tvms_option(paper):
    # The seed's Fourier series, fitted over the faulty pinion's revolution, keeps the once-per-
    # revolution fault: its sidebands appear too. With all harmonics kept it reproduces the table.
    fault = {1: [ToothFault("pinion", 0, (0,), RootCrack(0.7), "severe")]}
    table = paper.dynamic_model(fault)
    full = paper.dynamic_model(fault, options=DynamicsOptions(tvms="fourier", fourier_order=100000))
    np.testing.assert_allclose(full.meshes[0].stiffness_table, table.meshes[0].stiffness_table, rtol=1e-10)
    fourier = paper.dynamic_model(fault, options=DynamicsOptions(tvms="fourier"))
    r = paper.simulate(duration=0.4, transient=0.1, model=fourier)
    f, a = r.spectrum("dte", 1)
    lo, up = sideband_amplitudes(f, a, 750.0, 30.0, 2, tolerance_bins=0)
    assert np.all(lo > 1e-3 * line_amplitude(f, a, 750.0)) and np.all(up > 1e-3 * line_amplitude(f, a, 750.0))


def test_friction_option(paper):
    # EHL friction (Xu et al.) at the slices: the friction moment reverses at the pitch point, so
    # it adds a mesh-frequency excitation; the mean mesh force is unchanged to 2 % (friction arms
    # are small against the base radius).
    healthy = paper.simulate(duration=0.1, transient=0.1)
    friction = paper.simulate(duration=0.1, transient=0.1, options=paper.dynamics_options(friction="xu"))
    for k in (1, 2):
        a, b = healthy.stage_summary(k), friction.stage_summary(k)
        assert b["mesh_force_mean_N"] == pytest.approx(a["mesh_force_mean_N"], rel=0.02)
        assert b["dte_peak_to_peak_um"] != pytest.approx(a["dte_peak_to_peak_um"], rel=1e-3)


def test_coupling_caps_do_not_change_the_mesh_response(paper):
    # docs/theory.md §7: the left-right coupling stiffness is capped (1e11 N/m, 1e8 N m/rad) to keep
    # the ODE tractable; raising the caps tenfold must leave the f_m line of the DTE within 2 %
    # (measured: 7e-6), although the RK4 step falls from 7.1 to 2.5 us.
    amplitudes = {}
    for scale in (1.0, 10.0):
        run = paper.simulate(0.16, 0.08, options=paper.dynamics_options(coupling_scale=scale))
        for stage in (1, 2):
            f, a = run.spectrum("dte", stage)
            amplitudes[scale, stage] = line_amplitude(f, a, paper.stage(stage).mesh_frequency, 0)
    for stage in (1, 2):
        assert amplitudes[10.0, stage] == pytest.approx(amplitudes[1.0, stage], rel=0.02)
