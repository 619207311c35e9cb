"""Load balance of the two halves of a herringbone stage.

An axial shift ``x`` of the pinion moves its left-half flanks by ``+x tan(beta_b)`` and its
right-half flanks by ``-x tan(beta_b)`` along the transverse line of action (opposite hands; a
helical flank shifted axially by ``x`` is the same flank turned by ``x tan(beta_b) / r_b``). A
pinion free axially floats until the axial forces of the halves, and so their loads, balance (over
the mesh cycle: the shift is one number, the quasi-static float). For otherwise identical halves
whose right half carries an extra separation ``Delta`` (a stagger error, or the mean of a lead
error), the loads balance when both halves see the same separation,
``x tan(beta_b) = Delta - x tan(beta_b)``:

.. math:: x = \\frac{\\Delta}{2 \\tan\\beta_b}

(the closed form the numerical balance is checked against). Held axially (``x = 0``) the half
with the larger separation carries less.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

__all__ = ["balance_shift", "closed_form_shift", "half_loads"]


def closed_form_shift(delta: float, base_helix_angle: float) -> float:
    """``x = Delta / (2 tan(beta_b))`` [m] for a right-half separation ``delta`` [m]."""
    return delta / (2.0 * np.tan(base_helix_angle))


def half_loads(cells, force) -> np.ndarray:
    """Load of each half at every position [N], shape (P, halves), from cell loads ``force`` (P, M, N)."""
    per_line = force.sum(axis=2)
    return np.stack([per_line[:, cells.half == h].sum(axis=1) for h in range(int(cells.half.max()) + 1)], axis=1)


def balance_shift(cells, load: float, coupling_factor: float, tan_beta_b: float, xtol: float = 1e-12) -> float:
    """Axial shift of the pinion [m] at which the halves carry equal mean loads (Brent's method on the
    mean load difference, which falls monotonically with the shift).

    Parameters
    ----------
    cells : geardyn.contact.ltca.ContactCells
    load : float
        Transverse load of the stage [N].
    coupling_factor : float
    tan_beta_b : float
    xtol : float
        Shift tolerance [m].
    """
    from geardyn.contact.ltca import solve_cells

    def imbalance(x):
        _, force, _ = solve_cells(cells, load, coupling_factor, x, tan_beta_b)
        h = half_loads(cells, force).mean(axis=0)
        return (h[0] - h[1]) / load

    # The shift that moves one half's flanks past every separation bounds the root.
    span = float(np.ptp(cells.separation) + 1e-6) / tan_beta_b
    lo, hi = -span, span
    g_lo, g_hi = imbalance(lo), imbalance(hi)
    if g_lo * g_hi > 0:          # (cannot happen: at +-span one half carries everything)
        return lo if abs(g_lo) < abs(g_hi) else hi
    return float(brentq(imbalance, lo, hi, xtol=xtol))
