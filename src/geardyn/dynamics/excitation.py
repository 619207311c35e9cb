"""The mesh excitation: the transmission-error series and the periodic stiffness table, once.

Every consumer (the compiled right-hand sides of the full and the reduced model, the NumPy
reference right-hand side, :class:`~geardyn.dynamics.model.Mesh` and the reduced model's output)
calls these functions, so the excitation is written in one place (docs/theory.md §9):

* transmission error ``e(t) = e_m + sum_l e_l sin(l omega_m t + phi_l)`` [m] and its rate [m/s];
* the TVMS table over one table period ``Phi`` of pinion angle, looked up at the pinion angle
  ``Omega_1 t`` modulo ``Phi`` by periodic linear interpolation.

The scalar kernels are compiled with Numba; the ``*_series`` functions evaluate them over an
array of times (compiled loops, for NumPy callers).
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = [
    "transmission_error",
    "table_position",
    "table_value",
    "transmission_error_series",
    "table_series",
]


@nb.njit(cache=True)
def transmission_error(t, mean, amplitudes, phases, omega):
    """``(e(t), de/dt)`` of one mesh at time ``t`` [s].

    Parameters
    ----------
    t : float  [s]
    mean : float
        ``e_m`` [m].
    amplitudes, phases : ndarray, shape (L,)
        ``e_l`` [m] and ``phi_l`` [rad] of the mesh harmonics ``l = 1..L``.
    omega : float
        Mesh angular frequency ``omega_m = 2 pi f_m`` [rad/s].

    Returns
    -------
    (float [m], float [m/s])
    """
    e = mean
    de = 0.0
    for k in range(amplitudes.size):
        arg = (k + 1) * omega * t + phases[k]
        e += amplitudes[k] * np.sin(arg)
        de += amplitudes[k] * (k + 1) * omega * np.cos(arg)
    return e, de


@nb.njit(cache=True)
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


@nb.njit(cache=True)
def table_value(table, i0, i1, w):
    """Linear interpolation between entries ``i0`` and ``i1`` of ``table`` with weight ``w`` on ``i1``."""
    return table[i0] * (1.0 - w) + table[i1] * w


@nb.njit(cache=True)
def transmission_error_series(t, mean, amplitudes, phases, omega):
    """:func:`transmission_error` over the times ``t`` (shape (S,)); returns ``(e, de/dt)``, shape (S,) each."""
    e = np.empty(t.size)
    de = np.empty(t.size)
    for i in range(t.size):
        e[i], de[i] = transmission_error(t[i], mean, amplitudes, phases, omega)
    return e, de


@nb.njit(cache=True)
def table_series(t, table, speed, period):
    """The periodic table ``table`` (shape (P,), over ``period`` [rad] of pinion angle) at times ``t``
    for a pinion speed ``speed`` [rad/s]; shape (S,)."""
    out = np.empty(t.size)
    for i in range(t.size):
        i0, i1, w = table_position(t[i], speed, period, table.size)
        out[i] = table_value(table, i0, i1, w)
    return out
