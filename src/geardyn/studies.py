"""Studies that compare variants of a stage: the seed's tables rebuilt with geardyn's model.

Each study returns plain rows (dicts with unit-suffixed keys) with the seed's published value
beside geardyn's wherever the seed gives one. The seed values are quoted, never targets: where
they cannot be reproduced, the docs say why (docs/theory.md, "Where the seed is wrong").
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from geardyn.faults import (
    CRACK_LEVELS,
    PITTING_LEVELS,
    RootCrack,
    ToothFault,
    coupling_case,
    engagement_window,
    pit_engagement_angle,
    resolve_pits,
)
from geardyn.iso6336 import mesh_stiffness_c_gamma_alpha
from geardyn.stiffness.mesh import MeshStiffness, StiffnessOptions, stage_mesh_stiffness
from geardyn.train import Stage

__all__ = [
    "SEED_TABLE1",
    "SEED_TABLE3",
    "fault_instants",
    "fault_reductions",
    "fault_table",
    "groove_width_study",
    "iso_comparison",
]

#: Seed Table 1: relief-groove width [mm] -> (mean mesh stiffness [1e9 N/m], fluctuation [%]).
#: Not reproducible (MODEL.md §3.4, §13 item 8): with the blank width fixed, a wider groove
#: shortens both toothed halves, so the stiffness must fall, not rise.
SEED_TABLE1: dict[float, tuple[float, float]] = {0: (2.85, 14.2), 5: (2.92, 14.0), 10: (2.98, 13.8), 15: (3.05, 13.6)}


def groove_width_study(stage: Stage, groove_widths_mm: Sequence[float], slices: int = 64,
                       positions: int = 256, hertz: str = "linear") -> list[dict]:
    """Seed Table 1 analog: mean stiffness and fluctuation against relief-groove width.

    The total face width of the blank stays fixed; each half is ``(B - L_t) / 2`` wide.

    Parameters
    ----------
    stage : Stage
        A herringbone stage.
    groove_widths_mm : sequence of float
        Relief-groove widths ``L_t`` [mm].

    Returns
    -------
    list of dict
        ``groove_width_mm, mean_N_per_m, fluctuation_percent, seed_mean_N_per_m,
        seed_fluctuation_percent`` (seed values ``None`` where the seed has no row).
    """
    geo = stage.geometry
    if geo.kind != "herringbone":
        raise ValueError("the relief-groove study needs a herringbone stage")
    rows = []
    for width_mm in groove_widths_mm:
        width = width_mm * 1e-3
        half = (geo.total_face_width - width) / 2
        variant = dataclasses.replace(
            geo,
            pinion=dataclasses.replace(geo.pinion, face_width=half),
            gear=dataclasses.replace(geo.gear, face_width=half),
            relief_groove_width=width,
        )
        k: MeshStiffness = stage_mesh_stiffness(
            variant, stage.pinion_material, stage.gear_material, positions=positions,
            pinion_speed=stage.pinion_speed, options=StiffnessOptions(slices=slices, hertz=hertz),
            stage_load=stage.normal_load, pair_model=stage.pair_model(),
        )
        seed = SEED_TABLE1.get(float(width_mm))
        rows.append({
            "groove_width_mm": float(width_mm),
            "mean_N_per_m": k.mean,
            "fluctuation_percent": k.fluctuation_percent,
            "seed_mean_N_per_m": None if seed is None else seed[0] * 1e9,
            "seed_fluctuation_percent": None if seed is None else seed[1],
        })
    return rows


def iso_comparison(stage: Stage, k: MeshStiffness) -> dict:
    """ISO 6336-1 mean stiffness beside the potential-energy mean of ``k``.

    ISO's ``c_gamma_alpha`` is a transverse stiffness per unit face width; it is converted to the
    normal stiffness of the whole stage, ``c_gamma_alpha * b * halves / cos^2(beta_b)``, to sit
    beside ``mean_N_per_m``. ``pe_per_unit_width_N_per_mm_um`` is the potential-energy transverse
    mean per unit face width, the like-for-like quantity.
    """
    pair = stage.geometry.pair
    c = mesh_stiffness_c_gamma_alpha(pair)
    cos2 = np.cos(pair.base_helix_angle) ** 2
    width = pair.face_width * stage.geometry.halves
    iso_normal = c * 1e9 * width / cos2
    pe_unit = k.mean * cos2 / width / 1e9
    return {
        "iso_c_gamma_alpha_N_per_mm_um": c,
        "iso_mesh_stiffness_N_per_m": iso_normal,
        "pe_per_unit_width_N_per_mm_um": pe_unit,
        "pe_to_iso_ratio": pe_unit / c,
    }


#: Seed Table 3, (crack level, pitting level) -> (pitting reduction, crack reduction, total coupling
#: reduction, pitting influence ratio, crack influence ratio), all [%]. Quoted for comparison only:
#: the ratios are Delta_P / Delta_T and Delta_C / Delta_T (they need not sum to 100 %), the last four
#: rows use other crack reductions than the first twelve, and "severe" pitting is below "moderate"
#: (MODEL.md §7.5). No test asserts these values.
SEED_TABLE3: dict[tuple[str, str], tuple[float, float, float, float, float]] = {
    ("slight", "slight"): (1.66, 0.35, 2.01, 82.59, 17.41),
    ("transitional", "slight"): (1.66, 1.34, 2.89, 57.44, 46.37),
    ("moderate", "slight"): (1.66, 3.05, 4.66, 35.62, 65.45),
    ("severe", "slight"): (1.66, 6.76, 7.92, 20.96, 85.35),
    ("slight", "transitional"): (3.60, 0.35, 3.95, 91.14, 8.86),
    ("transitional", "transitional"): (3.60, 1.34, 4.85, 74.27, 27.63),
    ("moderate", "transitional"): (3.60, 3.05, 5.79, 62.18, 52.68),
    ("severe", "transitional"): (3.60, 6.76, 9.29, 38.75, 72.7),
    ("slight", "moderate"): (5.11, 0.35, 5.46, 93.59, 6.41),
    ("transitional", "moderate"): (5.11, 1.34, 6.08, 84.05, 22.04),
    ("moderate", "moderate"): (5.11, 3.05, 6.98, 73.21, 43.70),
    ("severe", "moderate"): (5.11, 6.76, 10.40, 49.13, 65.00),
    ("slight", "severe"): (5.10, 0.98, 6.08, 83.88, 16.12),
    ("transitional", "severe"): (5.10, 4.46, 9.05, 56.35, 49.28),
    ("moderate", "severe"): (5.10, 6.76, 10.40, 49.04, 65.00),
    ("severe", "severe"): (5.10, 14.5, 17.60, 28.98, 82.39),
}


def _reference_pits(stage: Stage, fault: ToothFault):
    """Pits that define the instants t1, t2: the fault's own, else the 'slight' default layout."""
    pits = resolve_pits(fault, stage.geometry, stage.pair_model().flank(fault.member).profile)
    if not pits:
        pits = resolve_pits(dataclasses.replace(fault, pitting="slight"), stage.geometry,
                            stage.pair_model().flank(fault.member).profile)
    return pits


def fault_instants(stage: Stage, fault: ToothFault) -> tuple[float, float | None]:
    """Pinion angles [rad] of the seed's instants t1 and t2 for a fault (MODEL.md §7.5).

    t1: the faulty tooth's contact passes through the first pit of row 1 (the pitch line); t2: the
    first pit of row 2. Without pits, the default 'slight' layout on the same tooth defines them.
    """
    pits = _reference_pits(stage, fault)
    profile = stage.pair_model().flank(fault.member).profile
    angles = [pit_engagement_angle(stage.geometry, fault.member, fault.tooth, p, profile, fault.halves[0])
              for p in pits[:2]]
    return angles[0], (angles[1] if len(angles) > 1 else None)


def fault_reductions(stage: Stage, faults: Sequence[ToothFault], positions: int = 256, slices: int = 64,
                     hertz: str = "linear", healthy: MeshStiffness | None = None) -> dict:
    """Stiffness reductions of a faulty stage against the healthy one at the same positions.

    Extremes are searched over the engagement window of the (first) faulty tooth, since outside it
    the faulty and healthy TVMS are identical.

    Returns
    -------
    dict
        ``healthy_mean_N_per_m`` (one mesh period), ``faulty_min_N_per_m`` (over the revolution),
        ``reduction_percent_max``, ``reduction_percent_mean`` (mean drop while the faulty tooth is
        in contact), ``reduction_percent_t1``, ``reduction_percent_t2``, ``t1_s``, ``t2_s`` and
        ``coupling_case`` (1-4, or ``None`` unless the first fault is a crack with pits).
    """
    if not faults:
        raise ValueError("fault_reductions needs at least one fault")
    first = faults[0]
    window = engagement_window(stage.geometry, first.member, first.tooth, positions)
    t1, t2 = fault_instants(stage, first)
    angles = np.concatenate([window, [t1] + ([t2] if t2 is not None else [])])
    kw = dict(slices=slices, hertz=hertz, pinion_angle=angles)
    k_h = stage.mesh_stiffness(faults=(), **kw).total
    k_f = stage.mesh_stiffness(faults=faults, **kw).total
    drop = (k_h - k_f) / k_h * 100
    n = window.size
    healthy = healthy or stage.mesh_stiffness(slices=slices, positions=positions, hertz=hertz, faults=())
    engaged = drop[:n] > 0
    return {
        "healthy_mean_N_per_m": healthy.mean,
        "faulty_min_N_per_m": float(min(healthy.min, k_f[:n].min())),
        "reduction_percent_max": float(drop[:n].max()),
        "reduction_percent_mean": float(drop[:n][engaged].mean()) if engaged.any() else 0.0,
        "reduction_percent_t1": float(drop[n]),
        "reduction_percent_t2": float(drop[n + 1]) if t2 is not None else None,
        "t1_s": t1 / stage.pinion_speed,
        "t2_s": None if t2 is None else t2 / stage.pinion_speed,
        "coupling_case": coupling_case(first, stage.geometry, stage.pair_model().flank(first.member).profile),
    }


def fault_table(stage: Stage, member: str = "pinion", tooth: int = 0, halves: tuple[int, ...] = (0,),
                positions: int = 256, slices: int = 64, instant: str = "t1") -> list[dict]:
    """Seed Table 3 analog: 4 crack levels x 4 pitting levels on one tooth.

    For each combination: the pitting-only, crack-only and coupled reductions at the same instant
    (``"t1"``, ``"t2"`` or ``"max"``, where ``"max"`` is the instant of the largest coupled drop), the
    influence ratios ``Delta_P / Delta_T`` and ``Delta_C / Delta_T`` [%] (MODEL.md §7.5: not shares,
    they may sum to more than 100 %), the coupling case, and the seed's values beside.
    """
    if instant not in ("t1", "t2", "max"):
        raise ValueError(f"instant = {instant!r}: allowed t1, t2, max")
    window = engagement_window(stage.geometry, member, tooth, positions)
    kw = dict(slices=slices)
    rows = []
    for p_name, _ in PITTING_LEVELS.items():
        pit_fault = ToothFault(member, tooth, halves, None, p_name)
        t1, t2 = fault_instants(stage, pit_fault)
        angles = np.concatenate([window, [t1, t2]])
        k_h = stage.mesh_stiffness(pinion_angle=angles, faults=(), **kw).total

        def drop(fault):
            return (k_h - stage.mesh_stiffness(pinion_angle=angles, faults=[fault], **kw).total) / k_h * 100

        d_pit = drop(pit_fault)
        for c_name, level in CRACK_LEVELS.items():
            crack = RootCrack(level)
            d_crack = drop(ToothFault(member, tooth, halves, crack))
            coupled_fault = ToothFault(member, tooth, halves, crack, p_name)
            d_total = drop(coupled_fault)
            i = {"t1": window.size, "t2": window.size + 1, "max": int(np.argmax(d_total[:window.size]))}[instant]
            dp, dc, dt = float(d_pit[i]), float(d_crack[i]), float(d_total[i])
            seed = SEED_TABLE3[(c_name, p_name)]
            rows.append({
                "crack": c_name, "crack_percent": level * 100, "pitting": p_name, "instant": instant,
                "pitting_reduction_percent": dp, "crack_reduction_percent": dc, "coupled_reduction_percent": dt,
                "pitting_influence_percent": dp / dt * 100 if dt > 0 else None,
                "crack_influence_percent": dc / dt * 100 if dt > 0 else None,
                "coupled_reduction_max_percent": float(d_total[:window.size].max()),
                "coupling_case": coupling_case(coupled_fault, stage.geometry, stage.pair_model().flank(member).profile),
                "seed_pitting_reduction_percent": seed[0], "seed_crack_reduction_percent": seed[1],
                "seed_coupled_reduction_percent": seed[2], "seed_pitting_influence_percent": seed[3],
                "seed_crack_influence_percent": seed[4],
            })
    return rows
