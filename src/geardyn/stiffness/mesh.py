"""Time-varying mesh stiffness of spur, helical and herringbone pairs by slicing.

A tooth pair is a series connection of both teeth's bending, shear, axial-compression and
fillet-foundation compliances and the Hertzian contact (MODEL.md §5.1; Chen & Shao 2011). A
helical half of width ``b`` is cut into ``N`` thin transverse slices of width ``dy = b / N``; slice
``j`` at ``y_j = (j - 1/2) dy`` is a thin spur pair whose contact position is shifted along the
transverse line of action by ``y_j tan(beta_b)`` (accumulated-integral slicing, Wan et al. 2015
[1]_; MODEL.md §5.3):

.. math:: K_t(\\sigma) = \\sum_n \\sum_j \\hat k_{pair}(\\sigma - n p_{bt} - y_j \\tan\\beta_b)\\,\\Delta y

``K_t`` relates the transverse load to the transverse deflection; the stiffness along the flank
normal (the dynamic model's direction) is ``K_n = K_t / cos^2(beta_b)`` (MODEL.md §5.3). A
herringbone stage has two halves of opposite hand with ``y`` measured from the relief groove
outward, so without stagger both halves have the same TVMS (MODEL.md §5.5).

Damaged teeth are described by :class:`ToothDamage`: the sections (per slice) and the contact
bands a fault changes. This module integrates whatever sections it is given; it knows nothing of
cracks or pits.

References
----------
.. [1] Z. Wan, H. Cao, Y. Zi, W. He, Y. Chen, "Mesh stiffness calculation using an accumulated
   integral potential energy method and dynamic analysis of helical gears", Mech. Mach. Theory
   92, 447-463, 2015. doi:10.1016/j.mechmachtheory.2015.06.011
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal, Sequence

import numpy as np

from geardyn.geometry import GearGeometry, PairGeometry, StageGeometry, ToothProfile, tooth_profile
from geardyn.materials import Material
from geardyn.stiffness.components import (
    SectionIntegrals,
    axial_compliance,
    bending_compliance,
    fillet_foundation_compliance,
    hertz_stiffness_linear,
    hertz_stiffness_nonlinear,
    sainsot_coefficients,
    section_integrals,
    shear_compliance,
)

__all__ = [
    "StiffnessOptions",
    "ToothModel",
    "ToothDamage",
    "HalfMeshStiffness",
    "MeshStiffness",
    "half_mesh_stiffness",
    "stage_mesh_stiffness",
    "mesh_angles",
]

HertzModel = Literal["linear", "nonlinear"]


@dataclass(frozen=True)
class StiffnessOptions:
    """Numerical and modelling options of the TVMS.

    Parameters
    ----------
    slices : int
        Slices per helical half (or spur face) along the face width; MODEL.md §5.3 finds 100
        sufficient, the mean converges well below 0.5 % from 32 on.
    hertz : {"linear", "nonlinear"}
        Linear Hertz (default, MODEL.md §4.1) or the Wang-Howard load-dependent form evaluated per
        tooth pair (§4.2), which needs the mesh load.
    profile_nodes : int
        Sections along the involute for the cantilever integrals (MODEL.md §2.4 asks >= 2000).
    extra_foundation_compliance : float
        Series compliance per unit face width added to every slice [m^2/N]: the hook for the
        seed's "axial foundation stiffness" ``k_af`` (MODEL.md §3.4). Default 0 (off): no such
        term exists in the published fillet-foundation literature.
    """

    slices: int = 64
    hertz: HertzModel = "linear"
    profile_nodes: int = 2000
    extra_foundation_compliance: float = 0.0

    def __post_init__(self):
        if self.slices < 1:
            raise ValueError(f"slices = {self.slices}: must be >= 1")
        if self.hertz not in ("linear", "nonlinear"):
            raise ValueError(f"hertz = {self.hertz!r}: allowed linear, nonlinear")
        if self.profile_nodes < 50:
            raise ValueError(f"profile_nodes = {self.profile_nodes}: must be >= 50")
        if self.extra_foundation_compliance < 0:
            raise ValueError("extra_foundation_compliance must be >= 0")


@dataclass(frozen=True)
class ToothModel:
    """Everything needed to evaluate one gear's tooth compliance at any contact position.

    Build it with :meth:`build`; it caches the section grid, the healthy section integrals and the
    Sainsot coefficients, so a TVMS never repeats them.
    """

    gear: GearGeometry
    material: Material
    profile: ToothProfile
    integrals: SectionIntegrals
    sainsot: dict

    @classmethod
    def build(cls, gear: GearGeometry, material: Material, profile_nodes: int = 2000) -> "ToothModel":
        """Tabulate the healthy tooth of ``gear`` made of ``material``."""
        profile = tooth_profile(gear, n_involute=profile_nodes, n_straight=max(profile_nodes // 10, 20))
        return cls(gear, material, profile, section_integrals(profile), sainsot_coefficients(gear))

    def tooth_compliance(self, roll_angle, integrals: SectionIntegrals | None = None, rows=None):
        """Bending + shear + axial compliance of a unit face width [m^2/N] at roll angle ``u`` [rad].

        ``integrals``/``rows`` select damaged sections (one row per slice); default healthy.
        """
        I = self.integrals if integrals is None else integrals
        E, nu = self.material.youngs_modulus, self.material.poisson_ratio
        return (bending_compliance(self.gear, self.profile, I, roll_angle, E, rows=rows)
                + shear_compliance(self.gear, self.profile, I, roll_angle, E, nu, rows=rows)
                + axial_compliance(self.gear, self.profile, I, roll_angle, E, rows=rows))

    def foundation_compliance(self, roll_angle):
        """Sainsot fillet-foundation compliance of a unit face width [m^2/N]."""
        return fillet_foundation_compliance(self.gear, roll_angle, self.material.youngs_modulus,
                                            coefficients=self.sainsot)

    def contact_height(self, roll_angle):
        """Height of the contact above the root section, ``x_c`` [m]."""
        return self.gear.contact_position(roll_angle) - self.profile.root_position


@dataclass(frozen=True)
class ToothDamage:
    """The sections and contact that a fault changes on one tooth of one gear in one half.

    Parameters
    ----------
    member : {"pinion", "gear"}
    tooth : int
        Tooth number on that gear, ``0 <= tooth < z``. Tooth ``n mod z`` meets the mating gear at
        mesh index ``n``; tooth 0 of both gears enters contact at ``t = 0``.
    half : int
        Mesh index within the stage: 0 (left half, or the only mesh) or 1 (right half).
    integrals : SectionIntegrals
        Damaged section integrals, one row per slice (shape ``(slices, n)``).
    contact_lost : ndarray of shape (slices, k, 2), optional
        Height intervals ``[x_lo, x_hi]`` [m] above the root in which a slice has no contact (a
        pit at the contact). Slices whose contact height falls inside carry no load.
    description : str
        Human-readable summary for reports.
    """

    member: Literal["pinion", "gear"]
    tooth: int
    half: int
    integrals: SectionIntegrals
    contact_lost: np.ndarray | None = None
    description: str = ""


@dataclass(frozen=True)
class HalfMeshStiffness:
    """TVMS of one helical half (or spur mesh) at the given pinion angles.

    Attributes
    ----------
    transverse : ndarray, shape (P,)
        Transverse mesh stiffness ``K_t`` [N/m].
    pair_stiffness : ndarray, shape (P, K)
        Transverse stiffness of each candidate tooth pair [N/m] (0 when out of contact).
    mesh_index : ndarray of int, shape (P, K)
        Mesh index ``n`` of each candidate pair (pinion tooth ``n mod z_1``, gear tooth ``n mod z_2``).
    pairs_in_contact : ndarray of int, shape (P,)
        Number of tooth pairs with at least one slice in contact.
    """

    transverse: np.ndarray
    pair_stiffness: np.ndarray
    mesh_index: np.ndarray
    pairs_in_contact: np.ndarray


def _slice_offsets(pair: PairGeometry, slices: int):
    dy = pair.face_width / slices
    y = (np.arange(slices) + 0.5) * dy
    return dy, y * np.tan(pair.base_helix_angle)


def half_mesh_stiffness(
    pair: PairGeometry,
    pinion: ToothModel,
    gear: ToothModel,
    pinion_angle,
    options: StiffnessOptions = StiffnessOptions(),
    damages: Sequence[ToothDamage] = (),
    normal_load: float | None = None,
    phase: float = 0.0,
) -> HalfMeshStiffness:
    """Transverse TVMS of one helical half (MODEL.md §5.1-§5.3), vectorised over angles and slices.

    Parameters
    ----------
    pair : PairGeometry
    pinion, gear : ToothModel
        Tabulated teeth of the driving and the driven gear.
    pinion_angle : ndarray, shape (P,)
        Pinion rotation from the reference position [rad]; the global contact coordinate is
        ``sigma = r_b1 * angle + phase``.
    options : StiffnessOptions
    damages : sequence of ToothDamage
        Damaged teeth of this half (their ``half`` is not checked here).
    normal_load : float, optional
        Normal load of this half [N]; required for ``options.hertz == "nonlinear"``.
    phase : float
        Shift of the contact coordinate [m] (stagger of a herringbone half).

    Returns
    -------
    HalfMeshStiffness
    """
    angle = np.atleast_1d(np.asarray(pinion_angle, dtype=float))
    pbt, g_alpha = pair.base_pitch, pair.path_of_contact
    dy, offsets = _slice_offsets(pair, options.slices)
    n_cand = int(np.ceil((g_alpha + offsets[-1] + offsets[0]) / pbt)) + 1
    sigma = pinion.gear.base_radius * angle + phase
    n_max = np.floor(sigma / pbt).astype(np.int64)
    mesh_index = n_max[:, None] - np.arange(n_cand)[None, :]                       # (P, K)
    s = sigma[:, None, None] - mesh_index[:, :, None] * pbt - offsets[None, None, :]  # (P, K, N)
    in_contact = (s >= 0.0) & (s <= g_alpha)
    s = np.clip(s, 0.0, g_alpha)
    u1, u2 = pair.roll_angle_pinion(s), pair.roll_angle_gear(s)

    c_pinion = pinion.tooth_compliance(u1)
    c_gear = gear.tooth_compliance(u2)
    slice_row = np.broadcast_to(np.arange(options.slices), s.shape)
    for damage in damages:
        model, u, comp, z = ((pinion, u1, c_pinion, pair.pinion.teeth) if damage.member == "pinion"
                             else (gear, u2, c_gear, pair.gear.teeth))
        hit = (np.mod(mesh_index, z) == damage.tooth)[:, :, None] & in_contact
        hit = np.broadcast_to(hit, s.shape)
        if not hit.any():
            continue
        comp[hit] = model.tooth_compliance(u[hit], damage.integrals, rows=slice_row[hit])
        if damage.contact_lost is not None and damage.contact_lost.size:
            x_c = model.contact_height(u[hit])
            bands = damage.contact_lost[slice_row[hit]]                              # (M, k, 2)
            lost = np.any((x_c[:, None] >= bands[..., 0]) & (x_c[:, None] <= bands[..., 1]), axis=1)
            idx = tuple(a[lost] for a in np.nonzero(hit))
            in_contact[idx] = False

    compliance = (c_pinion + c_gear + pinion.foundation_compliance(u1) + gear.foundation_compliance(u2)
                  + options.extra_foundation_compliance)
    width = np.where(in_contact, dy, 0.0)
    if options.hertz == "linear":
        mp, mg = pinion.material, gear.material
        c_hertz = 1.0 / hertz_stiffness_linear(1.0, mp.youngs_modulus, mp.poisson_ratio,
                                               mg.youngs_modulus, mg.poisson_ratio)
        pair_k = np.sum(width / (compliance + c_hertz), axis=2)
    else:
        if normal_load is None or not normal_load > 0:
            raise ValueError("the nonlinear Hertz model needs the normal load of the mesh (> 0 N)")
        pair_k = _pair_stiffness_nonlinear_hertz(compliance, width, pair, pinion, gear, normal_load)
    return HalfMeshStiffness(
        transverse=pair_k.sum(axis=1),
        pair_stiffness=pair_k,
        mesh_index=mesh_index,
        pairs_in_contact=np.count_nonzero(width.sum(axis=2) > 0, axis=1),
    )


def _pair_stiffness_nonlinear_hertz(compliance, width, pair, pinion, gear, normal_load):
    """Pair-level Wang-Howard Hertz with load sharing by one fixed-point step (MODEL.md §4.2).

    ``L`` is the pair's contact-line length ``sum(dy) / cos(beta_b)``; its Hertz stiffness is
    spread over the pair's slices per unit face width.
    """
    E1, E2 = pinion.material.youngs_modulus, gear.material.youngs_modulus
    E = 2 * E1 * E2 / (E1 + E2)            # equal materials: E; the fit is for one material
    width_pair = width.sum(axis=2)                                                 # (P, K)
    total = width_pair.sum(axis=1, keepdims=True)
    load = normal_load * np.divide(width_pair, total, out=np.zeros_like(width_pair), where=total > 0)
    length = width_pair / np.cos(pair.base_helix_angle)
    for _ in range(2):                     # start from length share, then one load-share update
        k_h = hertz_stiffness_nonlinear(length, np.maximum(load, 1e-12), E)
        c_h = np.divide(width_pair, k_h, out=np.zeros_like(k_h), where=k_h > 0)    # per unit width
        pair_k = np.sum(width / (compliance + c_h[:, :, None]), axis=2)
        k_sum = pair_k.sum(axis=1, keepdims=True)
        load = normal_load * np.divide(pair_k, k_sum, out=np.zeros_like(pair_k), where=k_sum > 0)
    return pair_k


def mesh_angles(pinion_teeth: int, positions: int, periods: float = 1.0) -> np.ndarray:
    """Pinion angles of ``positions`` equal steps per mesh period over ``periods`` periods [rad]."""
    n = int(round(positions * periods))
    return np.arange(n) * (2 * np.pi / pinion_teeth) / positions


@dataclass(frozen=True)
class MeshStiffness:
    """Normal time-varying mesh stiffness of one stage (both halves for herringbone).

    Attributes
    ----------
    angle : ndarray, shape (P,)
        Pinion angle [rad].
    time : ndarray, shape (P,)
        Time at the operating pinion speed [s].
    k_left, k_right : ndarray, shape (P,)
        Normal mesh stiffness ``K_t / cos^2(beta_b)`` of the left and right half [N/m]; for spur and
        helical stages the single mesh is ``k_left`` and ``k_right`` is zero.
    pairs_in_contact : ndarray of int, shape (P,)
        Tooth pairs in contact in the left half.
    mesh_period : float  [s]
    stage : StageGeometry
    info : dict
        Options and labels carried into reports.
    """

    angle: np.ndarray
    time: np.ndarray
    k_left: np.ndarray
    k_right: np.ndarray
    pairs_in_contact: np.ndarray
    mesh_period: float
    stage: StageGeometry
    info: dict = field(default_factory=dict)

    @cached_property
    def total(self) -> np.ndarray:
        """Stage mesh stiffness ``k_left + k_right`` [N/m]."""
        return self.k_left + self.k_right

    @property
    def mean(self) -> float:
        """Mean stage stiffness [N/m]."""
        return float(np.mean(self.total))

    @property
    def min(self) -> float:
        return float(np.min(self.total))

    @property
    def max(self) -> float:
        return float(np.max(self.total))

    @property
    def fluctuation_percent(self) -> float:
        """``(max - min) / mean * 100`` [%]."""
        return (self.max - self.min) / self.mean * 100

    @property
    def mesh_frequency(self) -> float:
        """[Hz]"""
        return 1.0 / self.mesh_period

    def summary(self) -> dict:
        """Scalar summary with unit-suffixed keys (the CLI's JSON)."""
        pair = self.stage.pair
        return {
            "stage": self.info.get("stage_name", ""),
            "kind": self.stage.kind,
            "mean_N_per_m": self.mean,
            "min_N_per_m": self.min,
            "max_N_per_m": self.max,
            "fluctuation_percent": self.fluctuation_percent,
            "eps_alpha": pair.contact_ratio_transverse,
            "eps_beta": pair.contact_ratio_overlap,
            "eps_gamma": pair.contact_ratio_total,
            "mesh_frequency_Hz": self.mesh_frequency,
            "mesh_period_s": self.mesh_period,
            "slices": self.info.get("slices"),
            "positions_per_mesh_period": self.info.get("positions"),
            "hertz": self.info.get("hertz"),
        }

    def to_dataframe(self):
        """``pandas.DataFrame`` with the CLI's CSV columns (SI units in the names)."""
        import pandas as pd

        return pd.DataFrame({
            "t_s": self.time,
            "angle_rad": self.angle,
            "k_N_per_m": self.total,
            "k_left_N_per_m": self.k_left,
            "k_right_N_per_m": self.k_right,
            "pairs_in_contact": self.pairs_in_contact,
        })

    def plot(self, ax=None, periods: float | None = 2.0, shade_zones: bool = True, label=None, **kwargs):
        """Plot the stage TVMS against time, with the multi-pair contact zones shaded.

        Parameters
        ----------
        ax : matplotlib Axes, optional
        periods : float or None
            Mesh periods to show (repeating the periodic table); ``None`` shows the computed range.
        shade_zones : bool
            Shade the positions where more pairs are in contact than the minimum.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 3.5))
        t, k, pairs = self.time, self.total, self.pairs_in_contact
        if periods is not None:
            span = self.time[-1] - self.time[0] + (self.time[1] - self.time[0])
            reps = int(np.ceil(periods * self.mesh_period / span))
            t = np.concatenate([self.time + i * span for i in range(reps)])
            k, pairs = np.tile(k, reps), np.tile(pairs, reps)
            keep = t <= periods * self.mesh_period
            t, k, pairs = t[keep], k[keep], pairs[keep]
        ax.plot(t * 1e3, k / 1e9, label=label or self.info.get("stage_name"), **kwargs)
        if shade_zones and pairs.size:
            more = pairs > pairs.min()
            ax.fill_between(t * 1e3, 0, 1, where=more, transform=ax.get_xaxis_transform(),
                            color="0.85", step="mid", zorder=0,
                            label=f"{pairs.min() + 1}+ pairs (left half)" if self.stage.kind != "spur"
                            else "double contact")
        ax.set_xlabel("time [ms]")
        ax.set_ylabel("mesh stiffness [10$^9$ N/m]")
        ax.legend(loc="best", fontsize="small")
        return ax


def stage_mesh_stiffness(
    stage: StageGeometry,
    pinion_material: Material,
    gear_material: Material | None = None,
    *,
    pinion_angle=None,
    positions: int = 256,
    periods: float = 1.0,
    pinion_speed: float = 2 * np.pi * 30,
    options: StiffnessOptions = StiffnessOptions(),
    damages: Sequence[ToothDamage] = (),
    stage_load: float | None = None,
    tooth_models: tuple[ToothModel, ToothModel] | None = None,
    info: dict | None = None,
) -> MeshStiffness:
    """Normal TVMS of a spur, helical or herringbone stage (MODEL.md §5.3-§5.5).

    Parameters
    ----------
    stage : StageGeometry
    pinion_material, gear_material : Material
    pinion_angle : ndarray, optional
        Pinion angles [rad]; default ``positions`` per mesh period over ``periods`` periods.
    positions : int
        Positions per mesh period (when ``pinion_angle`` is not given).
    periods : float
        Mesh periods covered (e.g. ``z_gear`` for a revolution of the gear).
    pinion_speed : float
        Pinion speed [rad/s], to convert angle to time.
    options : StiffnessOptions
    damages : sequence of ToothDamage
    stage_load : float, optional
        Normal mesh load of the whole stage [N], shared equally by the halves (nonlinear Hertz).
    tooth_models : (ToothModel, ToothModel), optional
        Pre-built teeth (to reuse across calls).
    info : dict, optional
        Labels stored on the result.

    Returns
    -------
    MeshStiffness
    """
    gear_material = pinion_material if gear_material is None else gear_material
    if tooth_models is None:
        tooth_models = (ToothModel.build(stage.pinion, pinion_material, options.profile_nodes),
                        ToothModel.build(stage.gear, gear_material, options.profile_nodes))
    if pinion_angle is None:
        pinion_angle = mesh_angles(stage.pinion.teeth, positions, periods)
    pinion_angle = np.asarray(pinion_angle, dtype=float)
    pair = stage.pair
    normal_factor = 1.0 / np.cos(pair.base_helix_angle) ** 2
    half_load = None if stage_load is None else stage_load / stage.halves
    halves = []
    for half in range(stage.halves):
        phase = stage.stagger if half == 1 else 0.0
        result = half_mesh_stiffness(pair, *tooth_models, pinion_angle, options,
                                     damages=[d for d in damages if d.half == half],
                                     normal_load=half_load, phase=phase)
        halves.append(result)
    k_left = halves[0].transverse * normal_factor
    k_right = halves[1].transverse * normal_factor if stage.halves == 2 else np.zeros_like(k_left)
    meta = {"slices": options.slices, "positions": positions, "hertz": options.hertz}
    meta.update(info or {})
    return MeshStiffness(
        angle=pinion_angle,
        time=pinion_angle / pinion_speed,
        k_left=k_left,
        k_right=k_right,
        pairs_in_contact=halves[0].pairs_in_contact,
        mesh_period=pair.mesh_period(pinion_speed),
        stage=stage,
        info=meta,
    )
