"""The lumped-parameter dynamics against conservation laws, statics, closed-form modes and scipy."""

import dataclasses

import numpy as np
import pytest

from geardyn.analysis.spectra import largest_peaks, line_amplitude, sideband_amplitudes
from geardyn.dynamics.build import DynamicsOptions
from geardyn.dynamics.integrators import _args, _rhs, compile_model, integrate
from geardyn.dynamics.modes import modal_analysis
from geardyn.faults import RootCrack, ToothFault
from geardyn.train import Train


@pytest.fixture(scope="module")
def paper():
    return Train.from_case("paper")


@pytest.fixture(scope="module")
def healthy_model(paper):
    return paper.dynamic_model()


def conservative(model, constant_stiffness=True):
    """The model with every damper, load, excitation and stiffness variation removed."""
    meshes = tuple(dataclasses.replace(m, damping=0.0, te_amplitudes=np.zeros(1), te_phases=np.zeros(1),
                                       stiffness_table=np.full(4, m.mean_stiffness) if constant_stiffness
                                       else m.stiffness_table) for m in model.meshes)
    bodies = tuple(dataclasses.replace(b, support_damping=0.0, tilt_damping=0.0) for b in model.bodies)
    springs = tuple(dataclasses.replace(s, damping=np.zeros(6)) for s in model.springs)
    return dataclasses.replace(model, meshes=meshes, bodies=bodies, springs=springs,
                               torque=np.zeros(model.n_dof), load_damping=np.zeros(model.n_dof))


def test_energy_is_conserved(healthy_model):
    # Undamped, constant stiffness, no excitation, released along the two lowest elastic modes:
    # the total energy 1/2 v'Mv + 1/2 q'Kq must stay constant. That holds only if the assembled
    # forces are conservative (symmetric K from the gradient form). RK4 itself loses
    # ~(w dt)^6 / 144 per step; with dt = T_1 / 600 that is < 1e-7 over 1000 periods of mode 1, so
    # 1e-6 relative tests the model, not the integrator. Checked at 10 points over 1000 periods.
    model = conservative(healthy_model)
    modes = modal_analysis(model)
    elastic = np.nonzero(~modes.rigid)[0][:2]
    y = np.concatenate([modes.shapes[:, elastic] @ np.array([1e-4, 0.5e-4]), np.zeros(model.n_dof)])
    f1 = modes.frequency[elastic[0]]
    K, n = model.mean_stiffness_matrix(), model.n_dof

    def energy(state):
        q, v = state[:n], state[n:]
        return 0.5 * q @ K @ q + 0.5 * v @ (model.mass * v)

    e0 = energy(y)
    for _ in range(10):
        y = integrate(model, 100 / f1, sample_rate=f1, dt=1 / f1 / 600, y0=y, chunks=1)["state"]
        assert energy(y) == pytest.approx(e0, rel=1e-6)


def test_statics(paper, healthy_model):
    # Constant stiffness and torque with all the damping: released from rest at q = 0, the response
    # settles on the direct solution of K q = F (up to the free rigid rotation), and each stage's
    # static mesh force is T / (r_b cos(beta_b)), shared equally by the halves (MODEL.md §12, 0.1 %).
    model = healthy_model
    meshes = tuple(dataclasses.replace(m, stiffness_table=np.full(4, m.mean_stiffness), te_amplitudes=np.zeros(1))
                   for m in model.meshes)
    model = dataclasses.replace(model, meshes=meshes)
    out = integrate(model, 0.01, 2000.0, transient=0.6, y0=np.zeros(2 * model.n_dof))
    q_static = model.static_solution()
    r = model.rigid_rotation()
    q_end = out["q"][-1] - (out["q"][-1] @ r) * r
    assert np.max(np.abs(q_end - q_static)) < 1e-6 * np.max(np.abs(q_static))
    for k, stage in enumerate(paper.stages, start=1):
        expected = stage.pinion_torque / (stage.geometry.pinion.base_radius * np.cos(stage.geometry.pair.base_helix_angle))
        idx = [i for i, m in enumerate(model.meshes) if m.stage == k]
        forces = out["force"][-1, idx]
        assert forces.sum() == pytest.approx(expected, rel=1e-3)
        assert forces[0] == pytest.approx(forces[1], rel=1e-6)
    assert expected == pytest.approx(20432, rel=1e-3)          # MODEL.md §10.10, stage 2


def test_torsional_spur_mode_closed_form(tmp_path):
    # A spur stage whose translations and tilts are held by 1e14 N/m (1e12 N m/rad) supports is a two-inertia torsional
    # system: omega^2 = k (r_bp^2 / J_p + r_bg^2 / J_g). The finite supports shift it by ~k_m / k_s = 5e-6.
    text = """
[operating]
input_speed_rpm = 1800
input_torque_Nm = 100
[[stage]]
name = "spur"
kind = "spur"
normal_module_mm = 3
normal_pressure_angle_deg = 20
helix_angle_deg = 0
face_width_mm = 20
[stage.pinion]
teeth = 30
bore_radius_mm = 15
support_stiffness_N_per_m = 1e14
tilt_support_stiffness_Nm_per_rad = 1e12
[stage.gear]
teeth = 45
bore_radius_mm = 20
support_stiffness_N_per_m = 1e14
tilt_support_stiffness_Nm_per_rad = 1e12
"""
    path = tmp_path / "spur.toml"
    path.write_text(text)
    model = Train.from_case(str(path)).dynamic_model()
    modes = modal_analysis(model)
    p, g = model.bodies
    mesh = model.meshes[0]
    geo = Train.from_case(str(path)).stage(1).geometry
    rbp, rbg = geo.pinion.base_radius, geo.gear.base_radius
    closed = np.sqrt(mesh.mean_stiffness * (rbp**2 / p.polar_inertia + rbg**2 / g.polar_inertia)) / (2 * np.pi)
    elastic = modes.frequency[~modes.rigid]
    assert elastic.min() == pytest.approx(closed, rel=5e-5)
    assert modes.rigid.sum() == 1


def test_integrator_uses_the_modal_matrices(healthy_model):
    # The compiled right-hand side's Jacobian (central differences) must be -M^-1 K and -M^-1 C of
    # the matrices the modal analysis uses, and its eigenvalues the modal frequencies (an
    # independent eigen-solver: numpy's general eig of the first-order system).
    model = conservative(healthy_model)
    cm = compile_model(model)
    n = model.n_dof
    J = np.zeros((2 * n, 2 * n))
    y0 = np.zeros(2 * n)
    dy_p, dy_m = np.empty(2 * n), np.empty(2 * n)
    dd, ff = np.empty(len(model.meshes)), np.empty(len(model.meshes))
    h = 1e-9
    for j in range(2 * n):
        yp, ym = y0.copy(), y0.copy()
        yp[j] += h
        ym[j] -= h
        _rhs(0.0, yp, dy_p, dd, ff, np.empty(n), *_args(cm))
        _rhs(0.0, ym, dy_m, dd, ff, np.empty(n), *_args(cm))
        J[:, j] = (dy_p - dy_m) / (2 * h)
    K = model.mean_stiffness_matrix()
    np.testing.assert_allclose(J[n:, :n], -K / model.mass[:, None], rtol=1e-6, atol=1e-6 * np.abs(K).max())
    lam = np.linalg.eigvals(J)
    f_first_order = np.sort(np.abs(lam.imag))[::2] / (2 * np.pi)
    f_modes = np.sort(modal_analysis(model).frequency)
    np.testing.assert_allclose(f_first_order[1:], f_modes[1:], rtol=1e-6)


def test_symmetric_halves_have_no_net_axial_force(paper, healthy_model):
    # Identical halves of opposite hand: the axial mesh forces sin(beta_b) F_L and -sin(beta_b) F_R
    # cancel on each herringbone body pair (< 1 % of one half's axial force, MODEL.md §12). A crack
    # on the left half breaks the symmetry.
    sin_b = np.sin(paper.stage(1).geometry.pair.base_helix_angle)
    out = integrate(healthy_model, 0.05, 20000.0, transient=0.05)
    for stage in (1, 2):
        L, R = [i for i, m in enumerate(healthy_model.meshes) if m.stage == stage]
        net = np.abs(out["force"][:, L] - out["force"][:, R]) * sin_b
        assert net.max() < 0.01 * sin_b * out["force"][:, L].mean()
    faulty = paper.dynamic_model({1: [ToothFault("pinion", 0, (0,), RootCrack(0.7))]})
    out = integrate(faulty, 0.05, 20000.0, transient=0.05)
    net = np.abs(out["force"][:, 0] - out["force"][:, 1]) * sin_b
    assert net.max() > 0.01 * sin_b * out["force"][:, 0].mean()


def run(paper, faults=None, duration=0.8):
    # 0.8 s holds whole periods of 750, 312.5, 30 and 12.5 Hz: every line falls on a bin (1.25 Hz)
    return paper.simulate(duration=duration, transient=0.2, faults=faults)


@pytest.fixture(scope="module")
def healthy_run(paper):
    return run(paper)


def test_healthy_spectra(healthy_run):
    # Largest DTE lines at the mesh harmonics (within one bin). Stage 1: f_m and 2 f_m are the two
    # largest, and 3 f_m is among the top four; geardyn's 4 f_m (3000 Hz) is as large as 3 f_m
    # because the mean-stiffness system has modes at 2907 and 3183 Hz (docs/theory.md, dynamics).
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


def test_compiled_against_solve_ivp(healthy_model):
    # RK4 at its stability/accuracy step and adaptive Dormand-Prince against scipy's DOP853 at
    # rtol 1e-10 over 0.05 s from the static state: the DTE agrees within 1e-4 of its peak-to-peak.
    ref = integrate(healthy_model, 0.05, 20000.0, method="scipy-dop853", rtol=1e-10)
    ptp = np.ptp(ref["delta"], axis=0)
    for method in ("rk4", "dopri54"):
        out = integrate(healthy_model, 0.05, 20000.0, method=method, rtol=1e-8)
        assert np.all(np.max(np.abs(out["delta"] - ref["delta"]), axis=0) < 1e-4 * ptp), method


def test_divergence_is_reported(healthy_model):
    from geardyn.errors import SolverError

    with pytest.raises(SolverError, match="diverged at t ="):
        integrate(healthy_model, 0.01, 20000.0, dt=5e-5)         # 6x the RK4 stability limit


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
    assert np.all(lo > 1e-3 * line_amplitude(f, a, 750.0))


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


def test_reduced_model_matches_full(paper, healthy_model):
    # Modal truncation at 20 kHz with static correction: the DTE within 1e-3 of the full model's
    # peak-to-peak (issue requirement); keeping every mode reproduces the full model to round-off.
    from geardyn.dynamics.reduced import integrate_reduced

    full = integrate(healthy_model, 0.1, 20000.0, transient=0.05)
    ptp = np.ptp(full["delta"], axis=0)
    red = integrate_reduced(healthy_model, 0.1, 20000.0, 20e3, transient=0.05)
    assert red["modes_kept"] < healthy_model.n_dof and red["dt"] > 2 * full["dt"]
    assert np.all(np.max(np.abs(red["delta"] - full["delta"]), axis=0) < 1e-3 * ptp)
    everything = integrate_reduced(healthy_model, 0.1, 20000.0, 1e9, transient=0.05, dt=full["dt"])
    np.testing.assert_allclose(everything["delta"], full["delta"], rtol=0, atol=1e-9 * ptp.max())


def test_coupling_caps_do_not_change_the_mesh_response(paper):
    # MODEL.md §10.5: the left-right coupling stiffness is capped (1e11 N/m, 1e8 N m/rad) to keep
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
