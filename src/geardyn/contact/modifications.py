"""Tooth micro-geometry: profile (tip and root relief) and lead (crowning, end relief, helix slope)
modifications of one gear, as the initial separation they add to each slice's contact point.

Amounts are material removed from the flank, measured along the transverse line of action (the
direction in which the static transmission error is reported), so they add directly to the
separation of the loaded tooth contact analysis (:mod:`geardyn.contact.ltca`). The shapes are the
textbook ones (Smith, *Gear Noise and Vibration*, 2nd ed., Marcel Dekker 2003, ch. 3-4;
ISO 21771:2007 §9 for the names):

* tip relief ``C_a`` from a start roll angle ``u_a`` to the tip roll angle ``u_tip``:
  ``C_a ((u - u_a) / (u_tip - u_a))^p`` with ``p = 1`` (linear) or ``2`` (parabolic);
* root relief ``C_f`` from a start roll angle ``u_f`` down to the lowest active roll angle ``u_low``:
  ``C_f ((u_f - u) / (u_f - u_low))^p``;
* crowning ``C_b``: ``C_b (2 (y - b/2) / b)^2`` over the face width ``b`` of a half;
* end relief ``C_e`` over a length ``L_e`` at both ends: ``C_e (1 - d / L_e)`` within ``d < L_e`` of an end;
* helix slope ``f_H``: ``f_H (y - b/2) / b`` (a lead error or a deliberate slope; ``y`` from the
  groove end of a herringbone half outward).

The roll angle ``u`` of a flank point is ``sqrt(r^2 - r_b^2) / r_b``; a start given as a diameter
``d`` is converted with ``r = d / 2``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from geardyn.bounds import bounded, check_bounds
from geardyn.errors import GeardynError

__all__ = ["ToothModification", "roll_angle_of_diameter"]

ReliefShape = Literal["linear", "parabolic"]


def roll_angle_of_diameter(diameter: float, base_radius: float, parameter: str = "diameter") -> float:
    """Roll angle ``sqrt((d/2)^2 - r_b^2) / r_b`` [rad] of the flank point on diameter ``d`` [m].

    Raises
    ------
    GeardynError
        ``d`` is below the base diameter (no involute there).
    """
    r = diameter / 2
    if not r > base_radius:
        raise GeardynError(f"{parameter} = {diameter * 1e3:g} mm lies below the base diameter "
                           f"{2 * base_radius * 1e3:.3f} mm", parameter=parameter)
    return float(np.sqrt(r * r - base_radius**2) / base_radius)


@dataclass(frozen=True)
class ToothModification:
    """Profile and lead modifications of one gear (all teeth, both halves alike).

    Parameters
    ----------
    tip_relief : float
        Amount ``C_a`` at the tip [m].
    tip_relief_start_roll_angle, tip_relief_start_diameter : float, optional
        Where the tip relief starts, as a roll angle [rad] or a diameter [m] (at most one); default:
        the gear's highest point of single tooth contact (the "long relief").
    tip_relief_shape : {"linear", "parabolic"}
    root_relief : float
        Amount ``C_f`` at the lowest active point [m].
    root_relief_start_roll_angle, root_relief_start_diameter : float, optional
        Where the root relief starts [rad] / [m]; default the lowest point of single tooth contact.
    root_relief_shape : {"linear", "parabolic"}
    crowning : float
        Lead crowning ``C_b`` at the ends of the face width [m].
    end_relief : float
        Amount ``C_e`` at both ends of the face width [m].
    end_relief_length : float
        Length ``L_e`` of the end relief from each end [m].
    helix_slope : float
        Lead slope ``f_H`` across the face width of a half [m] (signed).
    """

    tip_relief: float = bounded(0.0, ge=0, le=1e-3, unit="m")
    tip_relief_start_roll_angle: float | None = bounded(None, gt=0, le=2.0, unit="rad")
    tip_relief_start_diameter: float | None = bounded(None, gt=0, le=20.0, unit="m")
    tip_relief_shape: ReliefShape = "linear"
    root_relief: float = bounded(0.0, ge=0, le=1e-3, unit="m")
    root_relief_start_roll_angle: float | None = bounded(None, gt=0, le=2.0, unit="rad")
    root_relief_start_diameter: float | None = bounded(None, gt=0, le=20.0, unit="m")
    root_relief_shape: ReliefShape = "linear"
    crowning: float = bounded(0.0, ge=0, le=1e-3, unit="m")
    end_relief: float = bounded(0.0, ge=0, le=1e-3, unit="m")
    end_relief_length: float = bounded(0.0, ge=0, le=1.0, unit="m")
    helix_slope: float = bounded(0.0, ge=-1e-3, le=1e-3, unit="m")

    def __post_init__(self):
        check_bounds(self)
        for which in ("tip", "root"):
            if getattr(self, f"{which}_relief_shape") not in ("linear", "parabolic"):
                raise GeardynError(f"{which}_relief_shape = {getattr(self, f'{which}_relief_shape')!r}: allowed "
                                   "linear, parabolic", parameter=f"ToothModification.{which}_relief_shape")
            if getattr(self, f"{which}_relief_start_roll_angle") is not None and \
                    getattr(self, f"{which}_relief_start_diameter") is not None:
                raise GeardynError(f"give the {which} relief start as a roll angle or as a diameter, not both",
                                   parameter=f"ToothModification.{which}_relief_start_diameter")
        if self.end_relief > 0 and self.end_relief_length <= 0:
            raise GeardynError("an end relief needs end_relief_length > 0",
                               parameter="ToothModification.end_relief_length")

    @property
    def is_zero(self) -> bool:
        """No modification at all."""
        return not any((self.tip_relief, self.root_relief, self.crowning, self.end_relief, self.helix_slope))

    def _start(self, which: str, gear, default: float) -> float:
        u = getattr(self, f"{which}_relief_start_roll_angle")
        d = getattr(self, f"{which}_relief_start_diameter")
        if d is not None:
            u = roll_angle_of_diameter(d, gear.base_radius, f"ToothModification.{which}_relief_start_diameter")
        return default if u is None else float(u)

    def profile_separation(self, pair, member: Literal["pinion", "gear"], s):
        """Separation from the tip and root reliefs of ``member``'s flank at contact positions ``s`` [m].

        Parameters
        ----------
        pair : geardyn.geometry.PairGeometry
        member : {"pinion", "gear"}
        s : ndarray
            Positions along the transverse line of action from the start of contact [m], any shape.

        Returns
        -------
        ndarray, shape of ``s``  [m]
        """
        s = np.asarray(s, dtype=float)
        out = np.zeros_like(s)
        if self.tip_relief == 0 and self.root_relief == 0:
            return out
        gear = pair.member(member)
        g, pbt = pair.path_of_contact, pair.base_pitch
        # The pinion's tip meets the path at s = g_alpha and its root at s = 0; the gear's the other way.
        s_tip, s_low = (g, 0.0) if member == "pinion" else (0.0, g)
        u_tip, u_low = pair.roll_angle(member, s_tip), pair.roll_angle(member, s_low)
        hpsc = pair.roll_angle(member, pbt if member == "pinion" else g - pbt)      # highest single contact
        lpsc = pair.roll_angle(member, g - pbt if member == "pinion" else pbt)      # lowest single contact
        u = pair.roll_angle(member, s)
        if self.tip_relief > 0:
            u_a = self._start("tip", gear, hpsc)
            if not u_low < u_a < u_tip:
                raise GeardynError(f"tip relief start (roll angle {u_a:.4f} rad) lies outside the active flank "
                                   f"({u_low:.4f} to {u_tip:.4f} rad)", parameter="ToothModification.tip_relief_start")
            x = np.clip((u - u_a) / (u_tip - u_a), 0.0, None)
            out += self.tip_relief * (x if self.tip_relief_shape == "linear" else x * x)
        if self.root_relief > 0:
            u_f = self._start("root", gear, lpsc)
            if not u_low < u_f < u_tip:
                raise GeardynError(f"root relief start (roll angle {u_f:.4f} rad) lies outside the active flank "
                                   f"({u_low:.4f} to {u_tip:.4f} rad)",
                                   parameter="ToothModification.root_relief_start")
            x = np.clip((u_f - u) / (u_f - u_low), 0.0, None)
            out += self.root_relief * (x if self.root_relief_shape == "linear" else x * x)
        return out

    def lead_separation(self, y, face_width: float):
        """Separation from crowning, end relief and helix slope at face-width positions ``y`` [m] of a
        half of width ``face_width`` [m]; shape of ``y``."""
        y = np.asarray(y, dtype=float)
        xi = (y - face_width / 2) / face_width                                  # -1/2 .. 1/2
        out = self.crowning * (2 * xi) ** 2 + self.helix_slope * xi
        if self.end_relief > 0:
            d = np.minimum(y, face_width - y)
            out = out + self.end_relief * np.clip(1 - d / self.end_relief_length, 0.0, None)
        return out
