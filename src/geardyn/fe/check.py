"""Analytical against finite-element mesh stiffness of one transverse slice (the reference study's Table 4 analog).

Both methods give each gear's tooth + body compliance per unit face width at the same ``K``
contact positions on the path of contact; both add the same linear Hertz compliance and combine
the pairs in contact over a mesh period in the same way (:mod:`geardyn.fe.solve` explains the
FE measure). A root crack sits on pinion tooth 0; the cracked TVMS is taken over that tooth's
engagement.
"""

from __future__ import annotations

import time

import numpy as np

from geardyn.fe.solve import build_tooth_fe
from geardyn.geometry import GearGeometry, PairGeometry
from geardyn.materials import Material
from geardyn.results import FECheckResult
from geardyn.stiffness.components import hertz_stiffness_linear, section_integrals
from geardyn.stiffness.tvms import ToothModel

__all__ = ["fe_check", "transverse_slice"]


def transverse_slice(gear: GearGeometry) -> GearGeometry:
    """The spur gear of one transverse slice of a helical gear (transverse module and pressure angle)."""
    return GearGeometry(gear.teeth, gear.transverse_module, gear.transverse_pressure_angle, 0.0,
                        gear.face_width, gear.bore_radius, gear.profile_shift * np.cos(gear.helix_angle),
                        gear.addendum_coefficient * np.cos(gear.helix_angle),
                        gear.dedendum_coefficient * np.cos(gear.helix_angle), gear.root_fillet_coefficient)


def _tvms(c_pinion, c_gear, s_nodes, pair: PairGeometry, c_hertz, positions=400, cracked=None):
    """Mesh stiffness per unit width over one period from compliance tables on ``s_nodes``."""
    pbt, g = pair.base_pitch, pair.path_of_contact
    s0 = np.linspace(0, pbt, positions, endpoint=False)
    total = np.zeros(positions)
    for n in range(-3, 4):
        s = s0 + n * pbt
        inside = (s >= 0) & (s <= g)
        c1 = np.interp(s, s_nodes, c_pinion if cracked is None or n != 0 else cracked)
        c2 = np.interp(s, s_nodes, c_gear)
        total += np.where(inside, 1.0 / (c1 + c2 + c_hertz), 0.0)
    return total


def fe_check(pinion: GearGeometry, gear: GearGeometry, material: Material, face_width: float, positions: int = 9,
             mesh_size: float = 0.1e-3, crack_level: float = 0.0) -> FECheckResult:
    """The Table 4 analog for one slice: analytical and FE mean and minimum mesh stiffness.

    Parameters
    ----------
    pinion, gear : GearGeometry
        Transverse (spur) slice geometry, see :func:`transverse_slice`.
    material : Material
    face_width : float
        Width the per-unit-width results are scaled to [m] (one helical half).
    positions : int
        Contact positions on the path of contact where both methods are evaluated.
    mesh_size : float
        FE element size on the loaded tooth [m].
    crack_level : float
        Root crack on pinion tooth 0 (fraction of ``q_max``); 0 for healthy only.

    Returns
    -------
    FECheckResult

    Raises
    ------
    GeardynError
        ``positions`` below 3, or ``mesh_size`` not positive.
    """
    from geardyn.errors import GeardynError
    from geardyn.faults import RootCrack

    if positions < 3:
        raise GeardynError(f"positions = {positions}: at least 3 contact positions", parameter="positions")
    if not mesh_size > 0:
        raise GeardynError(f"mesh size = {mesh_size} m: must be > 0", parameter="mesh_size")
    if crack_level and not 0 < crack_level < 1:
        raise GeardynError(f"crack level = {crack_level * 100:g} %: between 0 and 100 %", parameter="crack_level")

    t0 = time.perf_counter()
    pair = PairGeometry(pinion, gear, face_width)
    s = np.linspace(0, pair.path_of_contact, positions)
    u1, u2 = pair.roll_angle_pinion(s), pair.roll_angle_gear(s)
    tm1, tm2 = ToothModel.build(pinion, material), ToothModel.build(gear, material)
    a1 = tm1.tooth_compliance(u1) + tm1.foundation_compliance(u1)
    a2 = tm2.tooth_compliance(u2) + tm2.foundation_compliance(u2)
    fe1, fe2 = build_tooth_fe(pinion, material, mesh_size), build_tooth_fe(gear, material, mesh_size)
    f1 = np.array([fe1.compliance(u) for u in u1])
    f2 = np.array([fe2.compliance(u) for u in u2])
    c_h = 1.0 / float(hertz_stiffness_linear(1.0, material.youngs_modulus, material.poisson_ratio))
    k_a = _tvms(a1, a2, s, pair, c_h) * face_width
    k_f = _tvms(f1, f2, s, pair, c_h) * face_width
    out = {
        "analytical_mean_N_per_m": float(k_a.mean()), "fe_mean_N_per_m": float(k_f.mean()),
        "analytical_min_N_per_m": float(k_a.min()), "fe_min_N_per_m": float(k_f.min()),
        "error_mean_percent": float((k_a.mean() - k_f.mean()) / k_f.mean() * 100),
        "error_min_percent": float((k_a.min() - k_f.min()) / k_f.min() * 100),
        "mesh_size_mm": mesh_size * 1e3, "elements": int(fe1.elements + fe2.elements),
        "positions": positions, "face_width_mm": face_width * 1e3,
        "contact_positions_mm": (s * 1e3).tolist(),
        "compliance_analytical_m2_per_N": {"pinion": a1.tolist(), "gear": a2.tolist()},
        "compliance_fe_m2_per_N": {"pinion": f1.tolist(), "gear": f2.tolist()},
        "stiffness_analytical_N_per_m": k_a.tolist(), "stiffness_fe_N_per_m": k_f.tolist(),
    }
    if crack_level > 0:
        crack = RootCrack(crack_level)
        ci = section_integrals(tm1.profile, crack.loaded_half_thickness(tm1.profile, np.array([0.0]), 1.0))
        a1c = tm1.tooth_compliance(u1, ci, rows=np.zeros(s.size, dtype=int)) + tm1.foundation_compliance(u1)
        fe1c = build_tooth_fe(pinion, material, mesh_size, crack_level=crack_level)
        f1c = np.array([fe1c.compliance(u) for u in u1])
        k_ac = _tvms(a1, a2, s, pair, c_h, cracked=a1c) * face_width
        k_fc = _tvms(f1, f2, s, pair, c_h, cracked=f1c) * face_width
        red_a = float(((k_a - k_ac) / k_a).max() * 100)
        red_f = float(((k_f - k_fc) / k_f).max() * 100)
        out.update({
            "crack_percent": crack_level * 100,
            "cracked_analytical_min_N_per_m": float(k_ac.min()), "cracked_fe_min_N_per_m": float(k_fc.min()),
            "cracked_analytical_mean_N_per_m": float(k_ac.mean()), "cracked_fe_mean_N_per_m": float(k_fc.mean()),
            "reduction_analytical_percent": red_a, "reduction_fe_percent": red_f,
            "stiffness_cracked_analytical_N_per_m": k_ac.tolist(), "stiffness_cracked_fe_N_per_m": k_fc.tolist(),
        })
    out["wall_time_s"] = time.perf_counter() - t0
    return FECheckResult(**out)
