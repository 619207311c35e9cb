"""Studies that compare variants of a stage: the seed's tables rebuilt with geardyn's model.

Each study returns plain rows (dicts with unit-suffixed keys) with the seed's published value
beside geardyn's wherever the seed gives one. The seed values are quoted, never targets: where
they cannot be reproduced, the docs say why (docs/theory.md, "Where the seed is wrong").
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

from geardyn.iso6336 import mesh_stiffness_c_gamma_alpha
from geardyn.stiffness.mesh import MeshStiffness, StiffnessOptions, stage_mesh_stiffness
from geardyn.train import Stage

__all__ = ["SEED_TABLE1", "groove_width_study", "iso_comparison"]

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
            stage_load=stage.normal_load, tooth_models=stage.tooth_models(),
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
    import numpy as np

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
