"""The mesh excitation: the transmission-error series and the periodic stiffness table, once.

Every consumer (the compiled right-hand sides of the full and the reduced model, the NumPy
reference right-hand side, :class:`~geardyn.dynamics.model.Mesh` and the reduced model's output)
calls these functions, so the excitation is written in one place (docs/theory.md §7):

* transmission error ``e(t) = e_m + sum_l e_l sin(l omega_m t + phi_l)`` [m] and its rate [m/s];
* the TVMS table over one table period ``Phi`` of pinion angle, looked up at the pinion angle
  ``Omega_1 t`` modulo ``Phi`` by periodic linear interpolation.

The scalar kernels are compiled with Numba; the ``*_series`` functions evaluate them over an
array of times (compiled loops, for NumPy callers).
"""

from __future__ import annotations

import numba as nb
import numpy as np

#: The compiler's floating-point freedoms, shared with the kernels: contraction to fused
#: multiply-adds, reciprocals and reassociation (no assumption of finite values, so NaN checks
#: still work).
FASTMATH = {"contract", "arcp", "reassoc"}

__all__ = [
    "table_position",
    "table_series",
    "table_value",
    "transmission_error",
    "transmission_error_series",
]


@nb.njit(cache=True, fastmath=FASTMATH, inline="always")
def transmission_error(t, row, mean, amplitudes, phases, omega):
    """``(e(t), de/dt)`` of mesh ``row`` at time ``t`` [s].

    Parameters
    ----------
    t : float  [s]
    row : int
        The mesh: row of ``amplitudes`` and ``phases`` (2-D, so that compiled callers pass the
        arrays themselves, not a view per call).
    mean : float
        ``e_m`` [m].
    amplitudes, phases : ndarray, shape (M, L)
        ``e_l`` [m] and ``phi_l`` [rad] of the mesh harmonics ``l = 1..L``.
    omega : float
        Mesh angular frequency ``omega_m = 2 pi f_m`` [rad/s].

    Returns
    -------
    (float [m], float [m/s])
    """
    e = mean
    de = 0.0
    for k in range(amplitudes.shape[1]):
        arg = (k + 1) * omega * t + phases[row, k]
        e += amplitudes[row, k] * np.sin(arg)
        de += amplitudes[row, k] * (k + 1) * omega * np.cos(arg)
    return e, de


@nb.njit(cache=True, fastmath=FASTMATH, inline="always")
def table_position(t, speed, period, size):
    """Where time ``t`` falls in a periodic table of ``size`` equal steps over ``period`` [rad].

    Returns
    -------
    (i0, i1, w)
        The two neighbouring entries and the weight of ``i1`` (``value = (1 - w) T[i0] + w T[i1]``).
    """
    ph = (speed * t) % period / period * size
    i0 = int(ph)
    w = ph - i0
    i0 = i0 % size
    return i0, (i0 + 1) % size, w


@nb.njit(cache=True, fastmath=FASTMATH, inline="always")
def table_value(table, row, i0, i1, w):
    """Linear interpolation between entries ``i0`` and ``i1`` of row ``row`` of the 2-D ``table``,
    with weight ``w`` on ``i1``."""
    return table[row, i0] * (1.0 - w) + table[row, i1] * w


@nb.njit(cache=True)
def transmission_error_series(t, mean, amplitudes, phases, omega):
    """:func:`transmission_error` over the times ``t`` (shape (S,)); returns ``(e, de/dt)``, shape (S,) each."""
    e = np.empty(t.size)
    de = np.empty(t.size)
    amp, phase = amplitudes.reshape(1, -1), phases.reshape(1, -1)
    for i in range(t.size):
        e[i], de[i] = transmission_error(t[i], 0, mean, amp, phase, omega)
    return e, de


@nb.njit(cache=True)
def table_series(t, table, speed, period):
    """The periodic table ``table`` (shape (P,), over ``period`` [rad] of pinion angle) at times ``t``
    for a pinion speed ``speed`` [rad/s]; shape (S,)."""
    out = np.empty(t.size)
    rows = table.reshape(1, -1)
    for i in range(t.size):
        i0, i1, w = table_position(t[i], speed, period, table.size)
        out[i] = table_value(rows, 0, i0, i1, w)
    return out
