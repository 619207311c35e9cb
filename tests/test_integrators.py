"""The time integrators (geardyn.dynamics.integrators, .kernels) against conservation laws, statics and SciPy."""

import dataclasses

import numpy as np
import pytest
from dynamics_helpers import conservative

from geardyn.dynamics.integrators import compile_model, integrate
from geardyn.dynamics.kernels import evaluate, quiet_compile
from geardyn.dynamics.modes import modal_analysis
from geardyn.errors import GeardynError, SolverError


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
        y = integrate(model, 100 / f1, sample_rate=f1, dt=1 / f1 / 600, y0=y, chunks=1).state
        assert energy(y) == pytest.approx(e0, rel=1e-6)


def test_statics(paper, healthy_model):
    # Constant stiffness and torque with all the damping: released from rest at q = 0, the response
    # settles on the direct solution of K q = F (up to the free rigid rotation), and each stage's
    # static mesh force is T / (r_b cos(beta_b)), shared equally by the halves (docs/theory.md §7, 0.1 %).
    model = healthy_model
    meshes = tuple(dataclasses.replace(m, stiffness_table=np.full(4, m.mean_stiffness), te_amplitudes=np.zeros(1))
                   for m in model.meshes)
    model = dataclasses.replace(model, meshes=meshes)
    out = integrate(model, 0.01, 2000.0, transient=0.6, y0=np.zeros(2 * model.n_dof))
    q_static = model.static_solution()
    r = model.rigid_rotation()
    q_end = out.q[-1] - (out.q[-1] @ r) * r
    assert np.max(np.abs(q_end - q_static)) < 1e-6 * np.max(np.abs(q_static))
    for k, stage in enumerate(paper.stages, start=1):
        expected = stage.pinion_torque / (stage.geometry.pinion.base_radius * np.cos(stage.geometry.pair.base_helix_angle))
        idx = [i for i, m in enumerate(model.meshes) if m.stage == k]
        forces = out.force[-1, idx]
        assert forces.sum() == pytest.approx(expected, rel=1e-3)
        assert forces[0] == pytest.approx(forces[1], rel=1e-6)
    assert expected == pytest.approx(20432, rel=1e-3)          # docs/theory.md §7, stage 2


def test_integrator_uses_the_modal_matrices(healthy_model):
    # The compiled right-hand side's Jacobian (central differences) must be -M^-1 K and -M^-1 C of
    # the matrices the modal analysis uses, and its eigenvalues the modal frequencies (an
    # independent eigen-solver: numpy's general eig of the first-order system).
    model = conservative(healthy_model)
    cm = compile_model(model)
    n = model.n_dof
    J = np.zeros((2 * n, 2 * n))
    y0 = np.zeros(2 * n)
    h = 1e-9
    for j in range(2 * n):
        yp, ym = y0.copy(), y0.copy()
        yp[j] += h
        ym[j] -= h
        with quiet_compile():
            J[:, j] = (evaluate(0.0, yp, cm)[0] - evaluate(0.0, ym, cm)[0]) / (2 * h)
    K = model.mean_stiffness_matrix()
    np.testing.assert_allclose(J[n:, :n], -K / model.mass[:, None], rtol=1e-6, atol=1e-6 * np.abs(K).max())
    lam = np.linalg.eigvals(J)
    f_first_order = np.sort(np.abs(lam.imag))[::2] / (2 * np.pi)
    f_modes = np.sort(modal_analysis(model).frequency)
    np.testing.assert_allclose(f_first_order[1:], f_modes[1:], rtol=1e-6)


def test_compiled_against_solve_ivp(healthy_model):
    # RK4 at its stability/accuracy step and adaptive Dormand-Prince against scipy's DOP853 at
    # rtol 1e-10 over 0.05 s from the static state: the DTE agrees within 1e-4 of its peak-to-peak.
    ref = integrate(healthy_model, 0.05, 20000.0, method="scipy-dop853", rtol=1e-10)
    ptp = np.ptp(ref.delta, axis=0)
    for method in ("rk4", "dopri54"):
        out = integrate(healthy_model, 0.05, 20000.0, method=method, rtol=1e-8)
        assert np.all(np.max(np.abs(out.delta - ref.delta), axis=0) < 1e-4 * ptp), method


def test_divergence_is_reported(healthy_model):
    with pytest.raises(SolverError, match="diverged at t ="):
        integrate(healthy_model, 0.01, 20000.0, dt=5e-5)         # 6x the RK4 stability limit


@pytest.mark.parametrize("kwargs, parameter", [
    ({"duration": float("inf")}, "duration"), ({"duration": 1e-5}, "duration"),
    ({"transient": float("nan")}, "transient"), ({"sample_rate": float("inf")}, "sample_rate"),
    ({"rtol": 0.0}, "rtol"), ({"method": "euler"}, "method")])
def test_bad_settings_name_the_parameter(healthy_model, kwargs, parameter):
    # Each setting out of range is refused before any work, with the parameter named for the CLI.
    args = {"duration": 0.01, "sample_rate": 20000.0, "transient": 0.0, "rtol": 1e-6, "method": "rk4"} | kwargs
    with pytest.raises(GeardynError) as err:
        integrate(healthy_model, args.pop("duration"), args.pop("sample_rate"), **args)
    assert err.value.parameter == parameter
