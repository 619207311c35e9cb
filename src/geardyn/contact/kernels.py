"""Compiled contact solve of the loaded tooth contact analysis (one call for all mesh positions).

At each position the contact cells (tooth pair ``m``, slice ``j``) carry a structural stiffness
``ks`` (bending + shear + axial + fillet foundation of both teeth) in series with a Hertzian
stiffness ``kh``, and an initial separation ``e``; neighbouring cells of one contact line are
coupled through their structural deflections ``w`` by shear springs
``c_j = lambda^2 (ks_j + ks_j+1) / (2 dy^2)`` (a discrete Pasternak foundation, see
:mod:`geardyn.contact.ltca`). For the rigid approach ``delta`` and the active (loaded) set ``A``:

.. math::

   (k_h + k_s) w_j + (L w)_j = k_h (\\delta - e_j),\\quad f_j = k_h (\\delta - e_j - w_j) \\quad (j \\in A)

   k_s w_j + (L w)_j = 0,\\quad f_j = 0 \\quad (j \\notin A)

with ``(L w)_j = c_{j-1} (w_j - w_{j-1}) + c_j (w_j - w_{j+1})``: a tridiagonal system per line,
solved for the two right-hand sides (the ``delta`` part and the ``e`` part) with the Thomas
algorithm; ``sum f = F`` then fixes ``delta``. Cells with ``f < 0`` leave ``A``; cells outside
``A`` that would penetrate (``w_j < delta - e_j``) join it; repeat until neither happens (the
active-set method for the linear complementarity problem of contact; the matrix is an M-matrix).
It starts from the exact uncoupled solution (sort the separations, walk the piecewise-linear
load-approach curve), which is already the answer when ``lambda = 0``.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["solve_contact"]

MAX_ITERATIONS = 200


@nb.njit(cache=True)
def _uncoupled(ks, kh, e, F):
    M, N = ks.shape
    n = M * N
    kt = np.zeros(n)
    ee = np.empty(n)
    cnt = 0
    for m in range(M):
        for j in range(N):
            if ks[m, j] > 0.0 and kh[m, j] > 0.0:
                kt[cnt] = ks[m, j] * kh[m, j] / (ks[m, j] + kh[m, j])
                ee[cnt] = e[m, j]
                cnt += 1
    if cnt == 0:
        return np.nan
    order = np.argsort(ee[:cnt])
    k_sum = 0.0
    ke_sum = 0.0
    delta = np.nan
    for i in range(cnt):
        idx = order[i]
        k_sum += kt[idx]
        ke_sum += kt[idx] * ee[idx]
        d = (F + ke_sum) / k_sum
        if i == cnt - 1 or d <= ee[order[i + 1]]:
            delta = d
            break
    return delta


@nb.njit(cache=True)
def _thomas2(lo, di, up, ra, rb, xa, xb, cp, n):
    # Tridiagonal solve with two right-hand sides (lo[0] and up[n-1] unused).
    cp[0] = up[0] / di[0]
    xa[0] = ra[0] / di[0]
    xb[0] = rb[0] / di[0]
    for j in range(1, n):
        den = di[j] - lo[j] * cp[j - 1]
        cp[j] = up[j] / den
        xa[j] = (ra[j] - lo[j] * xa[j - 1]) / den
        xb[j] = (rb[j] - lo[j] * xb[j - 1]) / den
    for j in range(n - 2, -1, -1):
        xa[j] -= cp[j] * xa[j + 1]
        xb[j] -= cp[j] * xb[j + 1]


@nb.njit(cache=True)
def _solve_position(ks, kh, e, cfac, F, f):
    M, N = ks.shape
    delta = _uncoupled(ks, kh, e, F)
    geo = (ks > 0.0) & (kh > 0.0)
    active = geo & (e < delta)
    if cfac == 0.0:
        slope = 0.0
        for m in range(M):
            for j in range(N):
                f[m, j] = 0.0
                if active[m, j]:
                    kt = ks[m, j] * kh[m, j] / (ks[m, j] + kh[m, j])
                    f[m, j] = kt * (delta - e[m, j])
                    slope += kt
        return delta, slope, 0
    c = np.zeros(N)
    lo = np.zeros(N)
    di = np.zeros(N)
    up = np.zeros(N)
    ra = np.zeros(N)
    rb = np.zeros(N)
    cp = np.zeros(N)
    wa = np.zeros((M, N))
    wb = np.zeros((M, N))
    fa = np.zeros((M, N))
    fb = np.zeros((M, N))
    tol_f = 1e-12 * F
    slope = 0.0
    it = 0
    for it in range(1, MAX_ITERATIONS + 1):
        sa = 0.0
        sb = 0.0
        for m in range(M):
            for j in range(N - 1):
                c[j] = cfac * 0.5 * (ks[m, j] + ks[m, j + 1]) if geo[m, j] and geo[m, j + 1] else 0.0
            c[N - 1] = 0.0
            for j in range(N):
                cl = c[j - 1] if j > 0 else 0.0
                if not geo[m, j]:
                    lo[j] = 0.0
                    up[j] = 0.0
                    di[j] = 1.0
                    ra[j] = 0.0
                    rb[j] = 0.0
                    continue
                lo[j] = -cl
                up[j] = -c[j]
                if active[m, j]:
                    di[j] = kh[m, j] + ks[m, j] + cl + c[j]
                    ra[j] = kh[m, j]
                    rb[j] = -kh[m, j] * e[m, j]
                else:
                    di[j] = ks[m, j] + cl + c[j]
                    ra[j] = 0.0
                    rb[j] = 0.0
            _thomas2(lo, di, up, ra, rb, wa[m], wb[m], cp, N)
            for j in range(N):
                if active[m, j]:
                    fa[m, j] = kh[m, j] * (1.0 - wa[m, j])
                    fb[m, j] = kh[m, j] * (-e[m, j] - wb[m, j])
                    sa += fa[m, j]
                    sb += fb[m, j]
                else:
                    fa[m, j] = 0.0
                    fb[m, j] = 0.0
        delta = (F - sb) / sa
        slope = sa
        changed = False
        for m in range(M):
            for j in range(N):
                if active[m, j] and delta * fa[m, j] + fb[m, j] < -tol_f:
                    active[m, j] = False
                    changed = True
        if not changed:
            for m in range(M):
                for j in range(N):
                    if geo[m, j] and not active[m, j]:
                        w = delta * wa[m, j] + wb[m, j]
                        if w < delta - e[m, j] - 1e-15:
                            active[m, j] = True
                            changed = True
        if not changed:
            break
    for m in range(M):
        for j in range(N):
            f[m, j] = max(delta * fa[m, j] + fb[m, j], 0.0) if active[m, j] else 0.0
    return delta, slope, (it if it < MAX_ITERATIONS else -1)


@nb.njit(cache=True)
def _solve_all(ks, kh, e, cfac, F, f, delta, slope, iterations):
    for p in range(ks.shape[0]):
        d, s, it = _solve_position(ks[p], kh[p], e[p], cfac, F[p], f[p])
        delta[p] = d
        slope[p] = s
        iterations[p] = it


def solve_contact(ks, kh, e, coupling_factor: float, load):
    """Loaded contact at every position.

    Parameters
    ----------
    ks, kh : ndarray, shape (P, M, N)
        Structural and Hertzian stiffness of each cell (position, contact line, slice) [N/m]
        (0 outside the path of contact).
    e : ndarray, shape (P, M, N)
        Initial separation [m].
    coupling_factor : float
        ``lambda^2 / dy^2`` [-] (0: uncoupled slices).
    load : float or ndarray, shape (P,)
        Transverse load to carry [N] (> 0).

    Returns
    -------
    delta : ndarray, shape (P,)
        Rigid approach (the static transmission error) [m].
    force : ndarray, shape (P, M, N)
        Load of each cell [N].
    slope : ndarray, shape (P,)
        ``dF / d delta`` at the solution (the loaded mesh stiffness) [N/m].
    iterations : ndarray of int, shape (P,)
        Active-set iterations (0: uncoupled exact solve; -1: not converged).
    """
    ks = np.ascontiguousarray(ks, dtype=float)
    kh = np.ascontiguousarray(kh, dtype=float)
    e = np.ascontiguousarray(e, dtype=float)
    P = ks.shape[0]
    F = np.ascontiguousarray(np.broadcast_to(np.asarray(load, dtype=float), (P,)))
    f = np.zeros_like(ks)
    delta, slope = np.zeros(P), np.zeros(P)
    iterations = np.zeros(P, dtype=np.int64)
    _solve_all(ks, kh, e, float(coupling_factor), F, f, delta, slope, iterations)
    return delta, f, slope, iterations
