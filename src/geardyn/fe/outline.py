"""Transverse outline of a whole spur gear for the finite-element check.

One tooth's outline is built from :mod:`geardyn.geometry`: the involute flank from the tip down to
the base circle (Case 1: then the straight segment of constant half thickness the
potential-energy model uses) or to the root circle (Case 2), and a circular root fillet of radius
``rho_f* m_n`` tangent to the flank's lowest straight piece and to the root circle. The fillet
approximates the trochoid a rack cutter generates. The tooth is repeated ``z`` times.
Coordinates are in the gear frame, [m], with tooth 0's centreline on ``+y``.
"""

from __future__ import annotations

import numpy as np

from geardyn.errors import GeometryError
from geardyn.geometry import GearGeometry

__all__ = ["gear_outline", "tooth_flank"]


def tooth_flank(gear: GearGeometry, points: int = 60) -> np.ndarray:
    """The right flank of tooth 0 from the tip down to the fillet's start, shape (k, 2) [m].

    In the tooth frame ``(h, X)``: ``h`` across the tooth (positive to the right), ``X`` along
    the centreline from the gear centre.
    """
    a2 = gear.half_tooth_angle_base
    alpha_tip = a2 - gear.tip_roll_angle
    alpha_end = a2 if gear.root_below_base else gear.root_angle
    alpha = np.linspace(alpha_tip, alpha_end, points)
    flank = np.column_stack([gear.half_thickness(alpha), gear.centreline_position(alpha)])
    if gear.root_below_base:
        h_b = gear.base_radius * np.sin(a2)
        X_r = gear.root_position
        seg = np.linspace(flank[-1, 1], X_r, max(points // 4, 4))[1:]
        flank = np.vstack([flank, np.column_stack([np.full(seg.size, h_b), seg])])
    return flank


def _fillet(p_line, d_line, r_root, rho):
    """Circle of radius ``rho`` tangent to the line ``p + t d`` (on its outer side) and to the root circle.

    Returns (centre, tangent point on the line, tangent point on the root circle).
    """
    d = d_line / np.linalg.norm(d_line)
    nrm = np.array([d[1], -d[0]])                 # to the right of the downward flank = into the tooth space
    if nrm[0] < 0:
        nrm = -nrm
    # centre = p + t d + rho nrm with |centre| = r_root + rho
    q = p_line + rho * nrm
    b = 2 * q @ d
    c = q @ q - (r_root + rho) ** 2
    disc = b * b - 4 * c
    if disc < 0:
        raise GeometryError("no root fillet of this radius fits between the flank and the root circle",
                            parameter="GearGeometry.root_fillet_coefficient")
    ts = [(-b - np.sqrt(disc)) / 2, (-b + np.sqrt(disc)) / 2]
    t = min(ts, key=abs)
    centre = q + t * d
    return centre, p_line + t * d, centre * r_root / np.linalg.norm(centre)


def gear_outline(gear: GearGeometry, flank_points: int = 60, fillet_points: int = 12) -> np.ndarray:
    """Closed outline of the whole gear (counter-clockwise), shape (m, 2) [m].

    The fillet is tangent to the flank's lowest segment and to the root circle; the flank above the
    tangent point is kept.
    """
    z = gear.teeth
    flank = tooth_flank(gear, flank_points)           # tooth frame (h, X), tip first
    rho = gear.root_fillet_coefficient * gear.normal_module / np.cos(gear.helix_angle)
    p, q = flank[-2], flank[-1]
    centre, t_flank, t_root = _fillet(q, q - p, gear.root_radius, rho)
    keep = flank[:, 1] > t_flank[1]
    right = np.vstack([flank[keep], t_flank])
    a0 = np.arctan2(t_flank[1] - centre[1], t_flank[0] - centre[0])
    a1 = np.arctan2(t_root[1] - centre[1], t_root[0] - centre[0])
    sweep = (a1 - a0 + np.pi) % (2 * np.pi) - np.pi     # the shorter way round, in (-pi, pi]
    angles = a0 + np.linspace(0.0, sweep, fillet_points)
    arc = centre + rho * np.column_stack([np.cos(angles), np.sin(angles)])[1:]
    right = np.vstack([right, arc])
    # root circle arc to the tooth space's middle
    phi_root = np.arctan2(arc[-1, 0], arc[-1, 1])       # angle from the centreline (+y), to the right
    mid = np.pi / z
    if phi_root < mid:
        phis = np.linspace(phi_root, mid, 4)[1:]
        right = np.vstack([right, gear.root_radius * np.column_stack([np.sin(phis), np.cos(phis)])])
    left = right[::-1] * np.array([-1.0, 1.0])
    tip = np.linspace(-np.arctan2(right[0, 0], right[0, 1]), np.arctan2(right[0, 0], right[0, 1]), 6)[1:-1]
    tip_arc = gear.tip_radius * np.column_stack([np.sin(tip), np.cos(tip)])
    # one tooth from the middle of the left space, up the left flank, over the tip, down the right
    tooth = np.vstack([left, tip_arc, right])           # (x, y) with x = h, y = X
    pieces = []
    for k in range(z):
        ang = -2 * np.pi * k / z                        # teeth numbered clockwise (tooth 1 right of tooth 0)
        c, s = np.cos(ang), np.sin(ang)
        pieces.append(tooth[:-1] @ np.array([[c, s], [-s, c]]))
    outline = np.vstack(pieces)
    return outline[::-1]                                # counter-clockwise

