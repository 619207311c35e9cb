"""Reference tooth compliances by adaptive quadrature of the angle-form integrals.

This is a second, independent formulation of the healthy-tooth integrals of
:mod:`geardyn.stiffness.components`: the integrals are written in the involute parameter
``alpha`` (Tian 2004 [1]_, Wu, Zuo & Parey 2008 [2]_, docs/theory.md §2) and evaluated point by point
with :func:`scipy.integrate.quad`; the straight segment below the base circle (Case 1) is added
in closed form (docs/theory.md §2). It is slow and healthy-only: it serves the tests and the benchmark
baseline, not production.

References
----------
.. [1] X. Tian, MSc thesis, University of Alberta, 2004.
.. [2] S. Wu, M. J. Zuo, A. Parey, "Simulation of spur gear dynamics and estimation of fault
   growth", J. Sound Vib. 317, 608-624, 2008. doi:10.1016/j.jsv.2008.03.038
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad

from geardyn.geometry import GearGeometry

__all__ = ["tooth_compliances_quad"]


def tooth_compliances_quad(gear: GearGeometry, roll_angle: float, youngs_modulus: float,
                           poisson_ratio: float, face_width: float = 1.0) -> dict[str, float]:
    """Bending, shear and axial compliance of a healthy tooth by quadrature [m/N].

    Parameters
    ----------
    gear : GearGeometry
    roll_angle : float
        Flank roll angle ``u`` at the contact [rad]; ``alpha_1 = u - alpha_2``.
    youngs_modulus : float  [Pa]
    poisson_ratio : float  [-]
    face_width : float  [m]

    Returns
    -------
    dict with keys ``"bending", "shear", "axial"``  [m/N]
    """
    E, nu, L = youngs_modulus, poisson_ratio, face_width
    a2 = gear.half_tooth_angle_base
    a1 = roll_angle - a2
    a_end = a2 if gear.root_below_base else gear.root_angle
    c1, s1 = np.cos(a1), np.sin(a1)

    def bend(a):
        lever = 1 + c1 * ((a2 - a) * np.sin(a) - np.cos(a))
        return 3 * lever**2 * (a2 - a) * np.cos(a) / (2 * E * L * (np.sin(a) + (a2 - a) * np.cos(a)) ** 3)

    def shear(a):
        return 1.2 * (1 + nu) * (a2 - a) * np.cos(a) * c1**2 / (E * L * (np.sin(a) + (a2 - a) * np.cos(a)))

    def axial(a):
        return (a2 - a) * np.cos(a) * s1**2 / (2 * E * L * (np.sin(a) + (a2 - a) * np.cos(a)))

    opts = {"epsabs": 0.0, "epsrel": 1e-10, "limit": 200}
    out = {name: quad(f, -a1, a_end, **opts)[0] for name, f in (("bending", bend), ("shear", shear),
                                                                 ("axial", axial))}
    if gear.root_below_base:
        rb, rf, a3 = gear.base_radius, gear.root_radius, gear.root_angle
        d1 = rb * np.cos(a2) - rf * np.cos(a3)
        out["bending"] += ((1 - rf / rb * c1 * np.cos(a3)) ** 3 - (1 - c1 * np.cos(a2)) ** 3) / (
            2 * E * L * c1 * np.sin(a2) ** 3)
        out["shear"] += 1.2 * (1 + nu) * c1**2 * d1 / (E * L * rb * np.sin(a2))
        out["axial"] += s1**2 * d1 / (2 * E * L * rb * np.sin(a2))
    return out
