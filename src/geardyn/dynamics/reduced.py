"""Reduced model: modal truncation of the mean-stiffness system with static correction.

Write the equations about the mean-stiffness system,

    M q'' + C q' + K q = F_0 + G^T p(t),   p_m = k_mean,m (delta_m + e_m) - k_m(t) delta_m + c_m e_m',

where ``delta = G q - e`` and ``K`` holds the mean mesh stiffness. Keep the modes below a cut-off
(``Phi_r``, mass-normalised, with the rigid rotation) as dynamic coordinates ``eta`` and let the
dropped ones respond quasi-statically through the residual flexibility
``R = sum_dropped phi phi^T / omega^2`` (static correction, e.g. Craig & Kurdila, *Fundamentals
of Structural Dynamics*, 2006, §14.5):

    q = Phi_r eta + R (F_0 + G^T p).

Because ``p`` depends on ``delta`` and ``delta`` on ``q``, each evaluation solves the small system
``[I - G R G^T diag(k_mean - k)] delta = G Phi_r eta + G R F_0 + G R G^T (k_mean e + c e') - e``
(meshes x meshes). The lightly excited high modes no longer bound the step, which rises to the
accuracy limit (about ``T_m / 80``). Linear meshes only (no backlash, contact loss or friction).
"""

from __future__ import annotations

import time as _time

import numba as nb
import numpy as np

from geardyn.dynamics.assembly import DynamicModel
from geardyn.dynamics.integrators import compile_model, first_order_eigenvalues, stable_step
from geardyn.dynamics.modes import modal_analysis
from geardyn.errors import SolverError

__all__ = ["integrate_reduced"]


@nb.njit(cache=True)
def _solve_small(a, b, x):
    """Gaussian elimination with partial pivoting for the small mesh system (in place, into x)."""
    n = b.size
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[p, c]):
                p = r
        if p != c:
            for j in range(n):
                a[c, j], a[p, j] = a[p, j], a[c, j]
            b[c], b[p] = b[p], b[c]
        for r in range(c + 1, n):
            f = a[r, c] / a[c, c]
            for j in range(c, n):
                a[r, j] -= f * a[c, j]
            b[r] -= f * b[c]
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for j in range(r + 1, n):
            acc -= a[r, j] * x[j]
        x[r] = acc / a[r, r]


@nb.njit(cache=True)
def _reduced_rhs(t, y, dy, delta_out, force_out, work, lhs, lam, D, PhiF0, PhiGt, A, B, s0, kbar, m_table, m_len,
                 m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega):
    r = lam.size
    nm = kbar.size
    e, de, k, rhs, w_e, delta, p = work[0], work[1], work[2], work[3], work[4], work[5], work[6]
    for m in range(nm):
        em = m_te_mean[m]
        dem = 0.0
        w = m_te_omega[m]
        for l in range(m_te_amp.shape[1]):
            arg = (l + 1) * w * t + m_te_phase[m, l]
            em += m_te_amp[m, l] * np.sin(arg)
            dem += m_te_amp[m, l] * (l + 1) * w * np.cos(arg)
        e[m] = em
        de[m] = dem
        P = m_len[m]
        ph = (m_speed[m] * t) % m_period[m] / m_period[m] * P
        i0 = int(ph)
        wt = ph - i0
        i0 = i0 % P
        k[m] = m_table[m, i0] * (1.0 - wt) + m_table[m, (i0 + 1) % P] * wt
    # solve [I - B diag(kbar - k)] delta = A eta + s0 + B (kbar e + c de) - e
    for m in range(nm):
        w_e[m] = kbar[m] * e[m] + m_damp[m] * de[m]
    for i in range(nm):
        acc = s0[i] - e[i]
        for j in range(r):
            acc += A[i, j] * y[j]
        for j in range(nm):
            acc += B[i, j] * w_e[j]
            lhs[i, j] = (1.0 if i == j else 0.0) - B[i, j] * (kbar[j] - k[j])
        rhs[i] = acc
    _solve_small(lhs, rhs, delta)
    for m in range(nm):
        p[m] = (kbar[m] - k[m]) * delta[m] + w_e[m]
    for i in range(r):
        dy[i] = y[r + i]
        acc = PhiF0[i] - lam[i] * y[i]
        for j in range(r):
            acc -= D[i, j] * y[r + j]
        for j in range(nm):
            acc += PhiGt[i, j] * p[j]
        dy[r + i] = acc
    for m in range(nm):
        dd = -de[m]
        for j in range(r):
            dd += A[m, j] * y[r + j]
        delta_out[m] = delta[m]
        force_out[m] = k[m] * delta[m] + m_damp[m] * dd


@nb.njit(cache=True)
def _reduced_rk4(t0, y0, dt, per, n_samples, lam, D, PhiF0, PhiGt, A, B, s0, kbar, m_table, m_len, m_period,
                 m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega):
    N = y0.size
    r = N // 2
    nm = kbar.size
    out_eta = np.empty((n_samples, r))
    out_d = np.empty((n_samples, nm))
    out_f = np.empty((n_samples, nm))
    y = y0.copy()
    k1 = np.empty(N)
    k2 = np.empty(N)
    k3 = np.empty(N)
    k4 = np.empty(N)
    tmp = np.empty(N)
    dd = np.empty(nm)
    ff = np.empty(nm)
    work = np.empty((7, nm))
    lhs = np.empty((nm, nm))
    t = t0
    args = (lam, D, PhiF0, PhiGt, A, B, s0, kbar, m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp,
            m_te_phase, m_te_omega)
    for s in range(n_samples):
        for _ in range(per):
            _reduced_rhs(t, y, k1, dd, ff, work, lhs, *args)
            for i in range(N):
                tmp[i] = y[i] + 0.5 * dt * k1[i]
            _reduced_rhs(t + 0.5 * dt, tmp, k2, dd, ff, work, lhs, *args)
            for i in range(N):
                tmp[i] = y[i] + 0.5 * dt * k2[i]
            _reduced_rhs(t + 0.5 * dt, tmp, k3, dd, ff, work, lhs, *args)
            for i in range(N):
                tmp[i] = y[i] + dt * k3[i]
            _reduced_rhs(t + dt, tmp, k4, dd, ff, work, lhs, *args)
            for i in range(N):
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            t += dt
        for i in range(N):
            if not np.isfinite(y[i]):
                return out_eta[:s], out_d[:s], out_f[:s], y, t, i
        _reduced_rhs(t, y, k1, dd, ff, work, lhs, *args)
        out_eta[s] = y[:r]
        out_d[s] = dd
        out_f[s] = ff
    return out_eta, out_d, out_f, y, t, -1


def integrate_reduced(model: DynamicModel, duration: float, sample_rate: float, modes_below: float = 20e3, *,
                      transient: float = 0.0, accuracy_fraction: float = 80.0, dt: float | None = None):
    """Integrate the modally reduced model (see the module docstring).

    Parameters
    ----------
    model : DynamicModel
        Linear meshes only (no backlash, contact loss or friction).
    duration, sample_rate, transient : float
        As :func:`geardyn.dynamics.integrators.integrate` [s], [Hz], [s].
    modes_below : float
        Cut-off [Hz]: modes above it respond quasi-statically.
    accuracy_fraction : float
        The step is at most ``T_m / accuracy_fraction`` of the fastest mesh.
    dt : float, optional
        Step [s] (default from the retained system's eigenvalues and the accuracy limit).

    Returns
    -------
    dict as :func:`~geardyn.dynamics.integrators.integrate`, plus ``modes_kept``.
    """
    if any(m.backlash != 0 or m.friction_table is not None for m in model.meshes) or \
            model.info.get("options") is not None and model.info["options"].contact_loss:
        raise SolverError("the reduced model needs linear meshes: no backlash, contact loss or friction")
    modes = modal_analysis(model)
    keep = modes.frequency <= modes_below
    Phi, Phd = modes.shapes[:, keep], modes.shapes[:, ~keep]
    w2 = (2 * np.pi * modes.frequency) ** 2
    lam = np.where(modes.rigid[keep], 0.0, w2[keep])
    R = (Phd / w2[~keep]) @ Phd.T
    G = model.gradient_matrix()
    C = model.damping_matrix()
    F0 = model.torque.astype(float)
    cm = compile_model(model)
    kbar = np.array([m.mean_stiffness for m in model.meshes])
    D = Phi.T @ C @ Phi
    A, B = G @ Phi, G @ R @ G.T
    s0 = G @ R @ F0
    r = Phi.shape[1]
    # step from the retained first-order system and the accuracy limit
    Ar = np.block([[np.zeros((r, r)), np.eye(r)], [-np.diag(lam), -D]])
    h = dt or stable_step(model, accuracy_fraction, lam_max=np.abs(np.linalg.eigvals(Ar)).max())
    dt_out = 1.0 / sample_rate
    per = max(1, int(np.ceil(dt_out / h)))
    h = dt_out / per
    n_transient, n_record = int(round(transient * sample_rate)), int(round(duration * sample_rate))
    q_static = model.static_solution()
    eta0 = Phi.T @ (model.mass * (q_static - R @ (F0 + G.T @ (kbar * np.array([m.te_mean for m in model.meshes])))))
    y0 = np.concatenate([eta0, np.zeros(r)])
    args = (lam, D, Phi.T @ F0, Phi.T @ G.T, A, B, s0, kbar, cm.m_table, cm.m_len, cm.m_period, cm.m_speed,
            cm.m_damp, cm.m_te_mean, cm.m_te_amp, cm.m_te_phase, cm.m_te_omega)
    t0 = _time.perf_counter()
    eta, d, f, y, t, bad = _reduced_rk4(0.0, y0, h, per, n_transient + n_record, *args)
    wall = _time.perf_counter() - t0
    if bad >= 0:
        raise SolverError(f"the reduced model diverged at t = {t:.6g} s (modal coordinate {bad})", time=t)
    keep_s = slice(n_transient, None)
    eta, d, f = eta[keep_s], d[keep_s], f[keep_s]
    # physical response: retained modes plus the static correction
    e = np.stack([m.transmission_error((np.arange(n_transient, n_transient + n_record) + 1) * dt_out)
                  for m in model.meshes], axis=1)
    k_t = np.stack([m.stiffness_at((np.arange(n_transient, n_transient + n_record) + 1) * dt_out)
                    for m in model.meshes], axis=1)
    p = (kbar - k_t) * d + kbar * e        # e' term omitted in the output's static part (damping of dropped modes)
    q = eta @ Phi.T + (F0[None, :] + p @ G) @ R.T
    time = (np.arange(n_transient, n_transient + n_record) + 1) * dt_out
    return {"time": time, "q": q, "delta": d, "force": f, "state": y, "method": f"reduced<{modes_below:g}Hz",
            "dt": h, "steps": per * (n_transient + n_record), "wall_time_s": wall, "modes_kept": int(r),
            "first_order_eigenvalues_max": float(np.abs(first_order_eigenvalues(model)).max())}
