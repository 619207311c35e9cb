"""Tooth stiffness parameters of ISO 6336-1 (method B): an independent check of the mean.

ISO 6336-1:2006, clause 9 gives the single-tooth stiffness ``c'`` and the mean mesh stiffness
``c_gamma_alpha`` per unit face width of solid steel spur and helical gears from an empirical
polynomial in the virtual numbers of teeth and profile shifts [1]_ (also Niemann & Winter [2]_).
geardyn uses it only to check the potential-energy mean, never as a fallback.

References
----------
.. [1] ISO 6336-1:2006, Calculation of load capacity of spur and helical gears - Part 1: Basic
   principles, introduction and general influence factors, clause 9 (tooth stiffness parameters).
.. [2] G. Niemann, H. Winter, Maschinenelemente Band II, Springer, 1989, section 21.
"""

from __future__ import annotations

import numpy as np

from geardyn.geometry import PairGeometry

__all__ = [
    "ISO_Q_COEFFICIENTS",
    "basic_rack_factor",
    "mesh_stiffness_c_gamma_alpha",
    "mesh_stiffness_iso",
    "single_tooth_stiffness",
    "theoretical_single_tooth_compliance",
    "virtual_teeth",
]

#: ``C_1 ... C_9`` of ISO 6336-1 eq. (76) for ``q'`` [mm um / N].
ISO_Q_COEFFICIENTS = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)

_N_PER_MM_UM = 1e9  # 1 N/(mm um) in N/m^2


def virtual_teeth(teeth: int, helix_angle: float, base_helix_angle: float) -> float:
    """Virtual number of teeth ``z_n = z / (cos^2(beta_b) cos(beta))`` [-]."""
    return teeth / (np.cos(base_helix_angle) ** 2 * np.cos(helix_angle))


def theoretical_single_tooth_compliance(pair: PairGeometry) -> float:
    """Minimum flexibility ``q'`` of a tooth pair, ISO 6336-1 eq. (76) [mm um / N].

    ``q' = C1 + C2/zn1 + C3/zn2 + C4 x1 + C5 x1/zn1 + C6 x2 + C7 x2/zn2 + C8 x1^2 + C9 x2^2``.
    """
    p, g = pair.pinion, pair.gear
    zn1 = virtual_teeth(p.teeth, p.helix_angle, pair.base_helix_angle)
    zn2 = virtual_teeth(g.teeth, g.helix_angle, pair.base_helix_angle)
    x1, x2 = p.profile_shift, g.profile_shift
    C = ISO_Q_COEFFICIENTS
    return (C[0] + C[1] / zn1 + C[2] / zn2 + C[3] * x1 + C[4] * x1 / zn1 + C[5] * x2 + C[6] * x2 / zn2
            + C[7] * x1**2 + C[8] * x2**2)


def basic_rack_factor(dedendum_coefficient: float, normal_pressure_angle: float) -> float:
    """``C_B = [1 + 0.5 (1.2 - h_fP/m_n)] [1 - 0.02 (20 deg - alpha_Pn)]`` [-] (0.975 for 1.25, 20 deg).

    ``normal_pressure_angle`` in [rad]; the bracket uses degrees as the standard does.
    """
    return (1 + 0.5 * (1.2 - dedendum_coefficient)) * (1 - 0.02 * (20 - np.rad2deg(normal_pressure_angle)))


def single_tooth_stiffness(pair: PairGeometry, rim_factor: float = 1.0, correction_factor: float = 0.8) -> float:
    """Single-tooth stiffness ``c' = c'_th C_M C_R C_B cos(beta)`` [N/(mm um)].

    Parameters
    ----------
    pair : PairGeometry
    rim_factor : float
        ``C_R`` (1 for solid blanks).
    correction_factor : float
        ``C_M`` (0.8, the measured-to-theoretical correction of ISO 6336-1).
    """
    c_th = 1.0 / theoretical_single_tooth_compliance(pair)
    C_B = basic_rack_factor(pair.pinion.dedendum_coefficient, pair.pinion.normal_pressure_angle)
    return c_th * correction_factor * rim_factor * C_B * np.cos(pair.pinion.helix_angle)


def mesh_stiffness_c_gamma_alpha(pair: PairGeometry, **kwargs) -> float:
    """Mean transverse mesh stiffness per unit face width ``c_gamma_alpha = c' (0.75 eps_alpha + 0.25)``.

    Valid for ``eps_alpha >= 1.2`` (ISO 6336-1 eq. (82)). Keyword arguments go to
    :func:`single_tooth_stiffness`.

    Returns
    -------
    float  [N/(mm um)] (= 1e9 N/m^2)
    """
    return single_tooth_stiffness(pair, **kwargs) * (0.75 * pair.contact_ratio_transverse + 0.25)


def mesh_stiffness_iso(pair: PairGeometry, face_width: float | None = None, **kwargs) -> float:
    """``c_gamma_alpha * b`` for one mesh of width ``b`` [N/m] (transverse, per ISO's definition)."""
    b = pair.face_width if face_width is None else face_width
    return mesh_stiffness_c_gamma_alpha(pair, **kwargs) * _N_PER_MM_UM * b
