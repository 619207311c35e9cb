"""Time integration of ``M q'' + C q' + K q = F_ext - sum_m F_m g_m + Q_f`` (MODEL.md §10.9).

The whole time loop runs compiled (Numba, cached on disk): a fixed-step classical RK4 and an
adaptive Dormand-Prince 5(4). The right-hand side uses the sparse structure of the model: the
supports, couplings and shafts as a CSR matrix, and each half mesh as its 12 gradient entries, so
no dense ``n x n`` product is formed per step. ``scipy.integrate.solve_ivp`` on the same equations
(written with NumPy) is the independent reference.

Python only loops over output chunks (for the progress bar), never over time steps.
"""

from __future__ import annotations

import sys
import time as _time
from dataclasses import dataclass

import numba as nb
import numpy as np

from geardyn.dynamics.assembly import DynamicModel
from geardyn.errors import SolverError

__all__ = ["CompiledModel", "compile_model", "integrate", "stable_step", "reference_rhs"]


@dataclass(frozen=True)
class CompiledModel:
    """Flat arrays of a :class:`DynamicModel` for the compiled kernels."""

    minv: np.ndarray
    force: np.ndarray
    K_ptr: np.ndarray
    K_idx: np.ndarray
    K_val: np.ndarray
    C_ptr: np.ndarray
    C_idx: np.ndarray
    C_val: np.ndarray
    m_dofs: np.ndarray
    m_grad: np.ndarray
    m_table: np.ndarray
    m_len: np.ndarray
    m_period: np.ndarray
    m_speed: np.ndarray
    m_damp: np.ndarray
    m_te_mean: np.ndarray
    m_te_amp: np.ndarray
    m_te_phase: np.ndarray
    m_te_omega: np.ndarray
    m_backlash: np.ndarray
    m_friction: np.ndarray
    contact_loss: bool
    friction: bool


def compile_model(model: DynamicModel, contact_loss: bool = False) -> CompiledModel:
    """Flatten ``model`` into the arrays the kernels take."""
    K = model.structural_stiffness.tocsr()
    C = model.structural_damping.tocsr()
    K.eliminate_zeros()          # shafts and spur meshes leave structural zeros: skip them per step
    C.eliminate_zeros()
    nm = len(model.meshes)
    P = max(m.stiffness_table.size for m in model.meshes)
    L = max(1, max(m.te_amplitudes.size for m in model.meshes))
    table = np.zeros((nm, P))
    fric = np.zeros((nm, P, 12))
    amp, phase = np.zeros((nm, L)), np.zeros((nm, L))
    for i, m in enumerate(model.meshes):
        table[i, :m.stiffness_table.size] = m.stiffness_table
        amp[i, :m.te_amplitudes.size] = m.te_amplitudes
        phase[i, :m.te_phases.size] = m.te_phases
        if m.friction_table is not None:
            fric[i, :m.friction_table.shape[0]] = m.friction_table
    return CompiledModel(
        minv=1.0 / model.mass, force=model.torque.astype(float),
        K_ptr=K.indptr.astype(np.int64), K_idx=K.indices.astype(np.int64), K_val=K.data.astype(float),
        C_ptr=C.indptr.astype(np.int64), C_idx=C.indices.astype(np.int64), C_val=C.data.astype(float),
        m_dofs=np.array([m.dofs() for m in model.meshes], dtype=np.int64),
        m_grad=np.array([m.gradient for m in model.meshes]),
        m_table=table, m_len=np.array([m.stiffness_table.size for m in model.meshes], dtype=np.int64),
        m_period=np.array([m.table_period for m in model.meshes]),
        m_speed=np.array([m.pinion_speed for m in model.meshes]),
        m_damp=np.array([m.damping for m in model.meshes]),
        m_te_mean=np.array([m.te_mean for m in model.meshes]), m_te_amp=amp, m_te_phase=phase,
        m_te_omega=np.array([2 * np.pi * m.mesh_frequency for m in model.meshes]),
        m_backlash=np.array([m.backlash for m in model.meshes]),
        m_friction=fric, contact_loss=bool(contact_loss),
        friction=any(m.friction_table is not None for m in model.meshes),
    )


def _args(cm: CompiledModel):
    return (cm.minv, cm.force, cm.K_ptr, cm.K_idx, cm.K_val, cm.C_ptr, cm.C_idx, cm.C_val, cm.m_dofs, cm.m_grad,
            cm.m_table, cm.m_len, cm.m_period, cm.m_speed, cm.m_damp, cm.m_te_mean, cm.m_te_amp, cm.m_te_phase,
            cm.m_te_omega, cm.m_backlash, cm.m_friction, cm.contact_loss, cm.friction)


@nb.njit(cache=True, fastmath={'contract', 'arcp', 'reassoc'})
def _rhs(t, y, dy, delta_out, force_out, f, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val, m_dofs, m_grad,
         m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega, m_backlash,
         m_friction, contact_loss, friction):
    n = minv.size
    for i in range(n):
        dy[i] = y[n + i]
    for i in range(n):
        acc = force[i]
        for p in range(K_ptr[i], K_ptr[i + 1]):
            acc -= K_val[p] * y[K_idx[p]]
        for p in range(C_ptr[i], C_ptr[i + 1]):
            acc -= C_val[p] * y[n + C_idx[p]]
        f[i] = acc
    for m in range(m_dofs.shape[0]):
        d = 0.0
        dd = 0.0
        for j in range(12):
            d += m_grad[m, j] * y[m_dofs[m, j]]
            dd += m_grad[m, j] * y[n + m_dofs[m, j]]
        e = m_te_mean[m]
        de = 0.0
        w = m_te_omega[m]
        for l in range(m_te_amp.shape[1]):
            arg = (l + 1) * w * t + m_te_phase[m, l]
            e += m_te_amp[m, l] * np.sin(arg)
            de += m_te_amp[m, l] * (l + 1) * w * np.cos(arg)
        d -= e
        dd -= de
        P = m_len[m]
        ph = (m_speed[m] * t) % m_period[m] / m_period[m] * P
        i0 = int(ph)
        wt = ph - i0
        i0 = i0 % P
        i1 = (i0 + 1) % P
        k = m_table[m, i0] * (1.0 - wt) + m_table[m, i1] * wt
        b = m_backlash[m]
        if d > b:
            fd = d - b
        elif d < -b:
            fd = d + b
        else:
            fd = 0.0
        F = k * fd + m_damp[m] * dd
        if contact_loss and d <= b:
            F = 0.0
        delta_out[m] = d
        force_out[m] = F
        for j in range(12):
            f[m_dofs[m, j]] -= F * m_grad[m, j]
        if friction:
            for j in range(12):
                h = m_friction[m, i0, j] * (1.0 - wt) + m_friction[m, i1, j] * wt
                f[m_dofs[m, j]] += F * h
    for i in range(n):
        dy[n + i] = f[i] * minv[i]


@nb.njit(cache=True)
def rhs_floor(n_calls, y, dy, delta_out, force_out, f, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val,
              m_dofs, m_grad, m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase,
              m_te_omega, m_backlash, m_friction, contact_loss, friction):
    """Call the right-hand side ``n_calls`` times in a compiled loop (the cost floor of a step)."""
    for i in range(n_calls):
        _rhs(i * 1e-7, y, dy, delta_out, force_out, f, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val,
             m_dofs, m_grad, m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase,
             m_te_omega, m_backlash, m_friction, contact_loss, friction)


@nb.njit(cache=True)
def _diverged(y, limit):
    for i in range(y.size):
        if not np.isfinite(y[i]) or abs(y[i]) > limit:
            return i
    return -1


@nb.njit(cache=True, fastmath={'contract', 'arcp', 'reassoc'})
def _rk4(t0, y0, dt, steps_per_sample, n_samples, limit, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val,
         m_dofs, m_grad, m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega,
         m_backlash, m_friction, contact_loss, friction):
    N = y0.size
    n = N // 2
    nm = m_dofs.shape[0]
    out_q = np.empty((n_samples, n))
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
    fw = np.empty(n)
    t = t0
    for s in range(n_samples):
        for _ in range(steps_per_sample):
            _rhs(t, y, k1, dd, ff, fw, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val, m_dofs, m_grad,
                 m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega,
                 m_backlash, m_friction, contact_loss, friction)
            for i in range(N):
                tmp[i] = y[i] + 0.5 * dt * k1[i]
            _rhs(t + 0.5 * dt, tmp, k2, dd, ff, fw, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val, m_dofs,
                 m_grad, m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega,
                 m_backlash, m_friction, contact_loss, friction)
            for i in range(N):
                tmp[i] = y[i] + 0.5 * dt * k2[i]
            _rhs(t + 0.5 * dt, tmp, k3, dd, ff, fw, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val, m_dofs,
                 m_grad, m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega,
                 m_backlash, m_friction, contact_loss, friction)
            for i in range(N):
                tmp[i] = y[i] + dt * k3[i]
            _rhs(t + dt, tmp, k4, dd, ff, fw, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val, m_dofs, m_grad,
                 m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega,
                 m_backlash, m_friction, contact_loss, friction)
            for i in range(N):
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            t += dt
        bad = _diverged(y, limit)
        if bad >= 0:
            return out_q[:s], out_d[:s], out_f[:s], y, t, bad
        _rhs(t, y, k1, dd, ff, fw, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val, m_dofs, m_grad, m_table,
             m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega, m_backlash, m_friction,
             contact_loss, friction)
        out_q[s] = y[:n]
        out_d[s] = dd
        out_f[s] = ff
    return out_q, out_d, out_f, y, t, -1


# Dormand-Prince 5(4) tableau
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.array([
    [0, 0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
])
_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
_E = _B - np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])


@nb.njit(cache=True, fastmath={'contract', 'arcp', 'reassoc'})
def _dopri(t0, y0, h0, dt_out, n_samples, rtol, atol, h_max, limit, A, Bw, Ew, Cc, minv, force, K_ptr, K_idx, K_val,
           C_ptr, C_idx, C_val, m_dofs, m_grad, m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp,
           m_te_phase, m_te_omega, m_backlash, m_friction, contact_loss, friction):
    N = y0.size
    n = N // 2
    nm = m_dofs.shape[0]
    out_q = np.empty((n_samples, n))
    out_d = np.empty((n_samples, nm))
    out_f = np.empty((n_samples, nm))
    y = y0.copy()
    K = np.empty((7, N))
    tmp = np.empty(N)
    ynew = np.empty(N)
    enew = np.empty(N)
    dd = np.empty(nm)
    ff = np.empty(nm)
    fw = np.empty(n)
    t = t0
    h = h0
    steps = 0
    _rhs(t, y, K[0], dd, ff, fw, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val, m_dofs, m_grad, m_table, m_len,
         m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega, m_backlash, m_friction,
         contact_loss, friction)
    for s in range(n_samples):
        t_target = t0 + (s + 1) * dt_out
        while t < t_target - 1e-15 * abs(t_target):
            hs = min(h, h_max, t_target - t)
            for st in range(1, 7):
                # state index innermost: contiguous rows of K, which the compiler vectorises
                for i in range(N):
                    tmp[i] = y[i]
                for j in range(st):
                    c = hs * A[st, j]
                    if c != 0.0:
                        for i in range(N):
                            tmp[i] += c * K[j, i]
                _rhs(t + Cc[st] * hs, tmp, K[st], dd, ff, fw, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val,
                     m_dofs, m_grad, m_table, m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase,
                     m_te_omega, m_backlash, m_friction, contact_loss, friction)
            for i in range(N):
                ynew[i] = y[i]
                enew[i] = 0.0
            for j in range(7):
                cb, ce = hs * Bw[j], hs * Ew[j]
                if cb != 0.0 or ce != 0.0:
                    for i in range(N):
                        ynew[i] += cb * K[j, i]
                        enew[i] += ce * K[j, i]
            err = 0.0
            for i in range(N):
                sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
                err += (enew[i] / sc) ** 2
            err = np.sqrt(err / N)
            if err <= 1.0:
                t += hs
                for i in range(N):
                    y[i] = ynew[i]
                    K[0, i] = K[6, i]          # FSAL
                steps += 1
                fac = 0.9 * err ** -0.2 if err > 0 else 5.0
                h = hs * min(5.0, max(0.2, fac))
            else:
                h = hs * max(0.2, 0.9 * err ** -0.2)
            if h < 1e-14:
                return out_q[:s], out_d[:s], out_f[:s], y, t, -2, steps
        bad = _diverged(y, limit)
        if bad >= 0:
            return out_q[:s], out_d[:s], out_f[:s], y, t, bad, steps
        _rhs(t, y, tmp, dd, ff, fw, minv, force, K_ptr, K_idx, K_val, C_ptr, C_idx, C_val, m_dofs, m_grad, m_table,
             m_len, m_period, m_speed, m_damp, m_te_mean, m_te_amp, m_te_phase, m_te_omega, m_backlash, m_friction,
             contact_loss, friction)
        out_q[s] = y[:n]
        out_d[s] = dd
        out_f[s] = ff
    return out_q, out_d, out_f, y, t, -1, steps


def reference_rhs(model: DynamicModel, contact_loss: bool = False):
    """The same right-hand side in plain NumPy (dense matrices), for ``scipy.integrate.solve_ivp``."""
    cm = compile_model(model, contact_loss)
    K = model.structural_stiffness.toarray()
    C = model.structural_damping.toarray()
    n = model.n_dof

    def rhs(t, y):
        q, v = y[:n], y[n:]
        f = cm.force - K @ q - C @ v
        d = np.einsum("mj,mj->m", cm.m_grad, q[cm.m_dofs])
        dd = np.einsum("mj,mj->m", cm.m_grad, v[cm.m_dofs])
        L = np.arange(1, cm.m_te_amp.shape[1] + 1)
        arg = L[None, :] * cm.m_te_omega[:, None] * t + cm.m_te_phase
        d = d - cm.m_te_mean - np.sum(cm.m_te_amp * np.sin(arg), axis=1)
        dd = dd - np.sum(cm.m_te_amp * L[None, :] * cm.m_te_omega[:, None] * np.cos(arg), axis=1)
        ph = np.mod(cm.m_speed * t, cm.m_period) / cm.m_period * cm.m_len
        i0 = np.floor(ph).astype(int)
        w = ph - i0
        i0 = i0 % cm.m_len
        i1 = (i0 + 1) % cm.m_len
        rows = np.arange(len(i0))
        k = cm.m_table[rows, i0] * (1 - w) + cm.m_table[rows, i1] * w
        b = cm.m_backlash
        fd = np.where(d > b, d - b, np.where(d < -b, d + b, 0.0))
        F = k * fd + cm.m_damp * dd
        if contact_loss:
            F = np.where(d <= b, 0.0, F)
        contrib = -F[:, None] * cm.m_grad
        if cm.friction:
            h = cm.m_friction[rows, i0] * (1 - w)[:, None] + cm.m_friction[rows, i1] * w[:, None]
            contrib += F[:, None] * h
        np.add.at(f, cm.m_dofs.ravel(), contrib.ravel())
        return np.concatenate([v, f * cm.minv])

    return rhs


def first_order_eigenvalues(model: DynamicModel) -> np.ndarray:
    """Eigenvalues of the damped mean-stiffness first-order system [1/s]."""
    n = model.n_dof
    Minv = 1.0 / model.mass
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv[:, None] * model.mean_stiffness_matrix()
    A[n:, n:] = -Minv[:, None] * model.damping_matrix()
    return np.linalg.eigvals(A)


def stable_step(model: DynamicModel, accuracy_fraction: float = 80.0, lam_max: float | None = None) -> float:
    """Largest RK4 step [s]: ``0.8 * 2.83 / |lambda|_max`` and ``T_m / accuracy_fraction`` (MODEL.md §10.9).

    ``lam_max`` [1/s] is the largest eigenvalue magnitude of the first-order system (computed from
    ``model`` when not given; the reduced model passes its own).
    """
    lam = np.abs(first_order_eigenvalues(model)).max() if lam_max is None else lam_max
    t_mesh = min(1.0 / m.mesh_frequency for m in model.meshes)
    return min(0.8 * 2.83 / lam, t_mesh / accuracy_fraction)


def integrate(model: DynamicModel, duration: float, sample_rate: float, *, transient: float = 0.0,
              method: str = "rk4", rtol: float = 1e-6, dt: float | None = None, contact_loss: bool = False,
              progress: bool = False, chunks: int = 20, y0: np.ndarray | None = None):
    """Integrate the model from its static solution and sample the response.

    Parameters
    ----------
    model : DynamicModel
    duration : float
        Recorded time after the transient [s].
    sample_rate : float
        Output rate [Hz].
    transient : float
        Time integrated and discarded first [s].
    method : {"rk4", "dopri54", "scipy-rk45", "scipy-dop853", "scipy-lsoda"}
    rtol : float
        Relative tolerance of the adaptive methods.
    dt : float, optional
        RK4 step [s]; default the stability/accuracy bound of :func:`stable_step`, rounded down so
        that a whole number of steps fits in each output interval.
    contact_loss : bool
        Mesh force zero when the teeth separate.
    progress : bool
        Print a progress bar of simulated time on stderr.
    y0 : ndarray, optional
        Initial state ``[q, v]``; default the static solution at rest.

    Returns
    -------
    dict with ``time`` (S,), ``q`` (S, n), ``delta`` (S, meshes), ``force`` (S, meshes), ``state``
    (the final ``[q, v]``, shape (2n,)), ``dt``, ``steps``, ``wall_time_s``, ``method``.

    Raises
    ------
    SolverError
        The solution diverged or became non-finite (the message names the time and the DOF).
    """
    n = model.n_dof
    if y0 is None:
        y0 = np.concatenate([model.static_solution(), np.zeros(n)])
    dt_out = 1.0 / sample_rate
    n_transient = int(round(transient * sample_rate))
    n_record = int(round(duration * sample_rate))
    n_total = n_transient + n_record
    if n_record < 1:
        raise ValueError("duration * sample_rate must give at least one sample")
    lam = np.abs(first_order_eigenvalues(model)).max()
    scale = max(np.abs(model.static_solution()).max(), np.abs(y0[:n]).max(), 1e-9)
    # diverged: non-finite, or beyond 1e6 times the static deflection (velocities: times lambda_max)
    limit = 1e6 * scale * max(1.0, lam)
    cm = compile_model(model, contact_loss)
    t0 = _time.perf_counter()
    info = {"method": method}
    if method == "rk4":
        h = dt if dt is not None else stable_step(model, lam_max=lam)
        per = max(1, int(np.ceil(dt_out / h)))
        h = dt_out / per
        info.update(dt=h, steps=per * n_total)
        parts = _chunked(lambda y, t, k: _rk4(t, y, h, per, k, limit, *_args(cm)), y0, n_total, chunks, progress,
                         n_total * dt_out, dt_out)
    elif method == "dopri54":
        atol = np.concatenate([np.full(n, rtol * scale), np.full(n, rtol * scale * lam)])
        state = {"steps": 0}

        def run(y, t, k):
            out = _dopri(t, y, 1.0 / lam, dt_out, k, rtol, atol, dt_out, limit, _A, _B, _E, _C, *_args(cm))
            state["steps"] += out[6]
            if out[5] == -2:
                raise SolverError(f"dopri54: the step size fell below 1e-14 s at t = {out[4]:.6g} s")
            return out[:6]

        parts = _chunked(run, y0, n_total, chunks, progress, n_total * dt_out, dt_out)
        info.update(steps=state["steps"], dt=None)
    elif method.startswith("scipy-"):
        from scipy.integrate import solve_ivp

        scipy_method = {"scipy-rk45": "RK45", "scipy-dop853": "DOP853", "scipy-lsoda": "LSODA"}.get(method)
        if scipy_method is None:
            raise ValueError(f"integrator {method!r}: allowed rk4, dopri54, scipy-rk45, scipy-dop853, scipy-lsoda")
        rhs = reference_rhs(model, contact_loss)
        t_eval = np.arange(1, n_total + 1) * dt_out
        atol = np.concatenate([np.full(n, rtol * scale), np.full(n, rtol * scale * lam)])
        sol = solve_ivp(rhs, (0.0, t_eval[-1]), y0, method=scipy_method, t_eval=t_eval, rtol=rtol, atol=atol)
        if not sol.success or not np.all(np.isfinite(sol.y)):
            raise SolverError(f"{method}: {sol.message}")
        Q = sol.y[:n].T
        d, f = _mesh_outputs(cm, t_eval, sol.y.T, contact_loss)
        parts = (Q, d, f, sol.y[:, -1])
        info.update(steps=int(sol.nfev), dt=None)
    else:
        raise ValueError(f"integrator {method!r}: allowed rk4, dopri54, scipy-rk45, scipy-dop853, scipy-lsoda")
    Q, D, F, y_end = parts
    info["wall_time_s"] = _time.perf_counter() - t0
    time = (np.arange(n_total) + 1) * dt_out
    keep = slice(n_transient, n_total)
    return {"time": time[keep], "q": Q[keep], "delta": D[keep], "force": F[keep], "state": y_end, **info}


def _mesh_outputs(cm, t, Y, contact_loss):
    n = cm.minv.size
    d = np.empty((t.size, cm.m_dofs.shape[0]))
    f = np.empty_like(d)
    dy = np.empty(2 * n)
    fw = np.empty(n)
    for i in range(t.size):
        _rhs(t[i], Y[i], dy, d[i], f[i], fw, *_args(cm))
    return d, f


def _chunked(run, y0, n_total, chunks, progress, t_end, dt_out):
    """Run the compiled kernel in chunks of samples, checking divergence and drawing progress."""
    qs, ds, fs = [], [], []
    y, t, done = y0.copy(), 0.0, 0
    size = max(1, int(np.ceil(n_total / max(chunks, 1))))
    while done < n_total:
        k = min(size, n_total - done)
        q, d, f, y, t, bad = run(y, t, k)
        qs.append(q)
        ds.append(d)
        fs.append(f)
        if bad >= 0:
            raise SolverError(
                f"the solution diverged at t = {t:.6g} s: DOF {bad % (y.size // 2)} "
                f"({'displacement' if bad < y.size // 2 else 'velocity'}) is non-finite or beyond 1e6 times the "
                "static deflection; reduce the step (--integrator dopri54) or check the stiffness and damping",
                time=t, dof=int(bad % (y.size // 2)))
        done += k
        if progress:
            frac = done / n_total
            bar = "#" * int(30 * frac)
            print(f"\rsimulating [{bar:<30}] {t:.3f}/{t_end:.3f} s", end="", file=sys.stderr, flush=True)
    if progress:
        print(file=sys.stderr)
    return np.concatenate(qs), np.concatenate(ds), np.concatenate(fs), y
