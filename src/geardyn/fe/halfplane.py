"""Hertzian line contact on an elastic half-plane: the closed form and the same problem by FE.

A check of geardyn's FE chain (gmsh mesh, scikit-fem P2 plane strain, a distributed traction on a
boundary, stresses recovered from the displacement) against a solution it did not produce: the
subsurface stresses under a Hertzian pressure ``p(x) = p_0 sqrt(1 - x^2/a^2)`` on the axis of
symmetry (K. L. Johnson, *Contact Mechanics*, Cambridge University Press, 1985, eq. 4.49):

.. math::

    \\sigma_z = -\\frac{p_0 a}{\\sqrt{a^2 + z^2}}, \\qquad
    \\sigma_x = -p_0\\left[\\frac{a^2 + 2 z^2}{a\\sqrt{a^2 + z^2}} - \\frac{2 z}{a}\\right],

with the half-width ``a = sqrt(4 w R / (pi E*))`` and peak pressure ``p_0 = 2 w / (pi a)`` of a
load ``w`` per unit length on a cylinder of relative radius ``R`` (Johnson eq. 4.43). The FE model
is a half-disc of radius ``radius_factor * a`` clamped on its arc; its finite size perturbs the
near-field stresses by about ``(z / R_disc)^2``.
"""

from __future__ import annotations

import numpy as np

from geardyn.errors import GeardynError
from geardyn.materials import Material

__all__ = ["half_plane_axis_stress_fe", "hertz_axis_stress", "hertz_line_contact"]


def hertz_line_contact(load_per_width: float, radius: float, contact_modulus: float) -> tuple[float, float]:
    """Half-width ``a`` [m] and peak pressure ``p_0`` [Pa] of a Hertzian line contact (Johnson eq. 4.43).

    Parameters
    ----------
    load_per_width : float
        Normal load per unit contact length ``w`` [N/m].
    radius : float
        Relative radius of curvature ``R = (1/R_1 + 1/R_2)^-1`` [m].
    contact_modulus : float
        ``E*`` [Pa] (:func:`geardyn.materials.contact_modulus`).
    """
    if not (load_per_width > 0 and radius > 0 and contact_modulus > 0):
        raise GeardynError("a Hertzian line contact needs a load, a radius and a modulus > 0", parameter="load")
    a = float(np.sqrt(4 * load_per_width * radius / (np.pi * contact_modulus)))
    return a, 2 * load_per_width / (np.pi * a)


def hertz_axis_stress(depth, half_width: float, peak_pressure: float):
    """``(sigma_x, sigma_z)`` [Pa] on the axis of a Hertzian line contact at ``depth`` [m] (Johnson eq. 4.49).

    Compression is negative; ``depth`` (>= 0) may be an array.
    """
    z, a, p0 = np.asarray(depth, dtype=float), half_width, peak_pressure
    root = np.sqrt(a**2 + z**2)
    return -p0 * ((a**2 + 2 * z**2) / (a * root) - 2 * z / a), -p0 * a / root


def half_plane_axis_stress_fe(half_width: float, peak_pressure: float, material: Material, depths,
                              mesh_size: float | None = None, radius_factor: float = 50.0):
    """The same stresses by plane-strain FE: P2 triangles on a clamped half-disc under the Hertzian traction.

    Parameters
    ----------
    half_width, peak_pressure : float
        ``a`` [m] and ``p_0`` [Pa] of the applied pressure.
    material : Material
    depths : array_like
        Depths on the axis where the stresses are returned [m], in ``(0, 5 a]``.
    mesh_size : float, optional
        Element size on the loaded patch and below it [m] (default ``a / 16``).
    radius_factor : float
        Disc radius over ``a``.

    Returns
    -------
    (sigma_x, sigma_z) : ndarray, shape (D,) each  [Pa]
    """
    from geardyn.fe.solve import _mesh, _require

    _require()
    import scipy.sparse.linalg as spla
    from skfem import Basis, ElementTriP2, ElementVector, FacetBasis, LinearForm, MeshTri, asm
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    a = half_width
    depths = np.atleast_1d(np.asarray(depths, dtype=float))
    if np.any(depths <= 0) or np.any(depths > 5 * a):
        raise GeardynError("depths must lie in (0, 5 a]", parameter="depths")
    h = mesh_size or a / 16
    R = radius_factor * a
    arc = np.linspace(0.0, -np.pi, 121)[1:-1]
    top = [(-R, 0.0), (-a, 0.0), (0.0, 0.0), (a, 0.0), (R, 0.0)]
    outline = np.array(top + [(R * np.cos(t), R * np.sin(t)) for t in arc])
    # refine the loaded patch and the axis below it: the outline's lines from -a to 0 and 0 to a
    p, tri = _mesh(outline, 0.0, lambda lines: lines[1:3], h, R / 8, None,
                   ((-6 * a, 6 * a), (-6 * a, 1e-9 * a)))
    mesh = MeshTri(np.ascontiguousarray(p), np.ascontiguousarray(tri))
    basis = Basis(mesh, ElementVector(ElementTriP2()))
    lam, mu = lame_parameters(material.youngs_modulus, material.poisson_ratio)   # 3-D Lame = plane strain
    K = asm(linear_elasticity(lam, mu), basis)
    patch = FacetBasis(mesh, basis.elem, intorder=8,
                       facets=mesh.facets_satisfying(lambda x: (np.abs(x[1]) < 1e-9 * a) & (np.abs(x[0]) < a)))

    @LinearForm
    def pressure(v, w):
        x = w.x[0]
        return -peak_pressure * np.sqrt(np.clip(1 - (x / a) ** 2, 0.0, None)) * v[1]

    f = asm(pressure, patch)
    fixed = basis.get_dofs(lambda x: np.hypot(x[0], x[1]) > 0.999 * R).all()    # the arc (its chords)
    if fixed.size == 0:
        raise GeardynError("the clamped arc holds no degree of freedom", parameter="radius_factor")
    free = np.setdiff1d(np.arange(basis.N), fixed)
    u = np.zeros(basis.N)
    u[free] = spla.spsolve(K[free][:, free].tocsc(), f[free])
    # displacement gradient on the axis by central differences of the P2 field (step a/2000, well
    # inside an element); points slightly off the axis avoid element edges along it
    interp = basis.interpolator(u)
    d = a / 2000
    x0 = a / 400
    pts = np.concatenate([[x0 + dx, -z + dy] for z in depths for dx, dy in ((d, 0), (-d, 0), (0, d), (0, -d))])
    vals = interp(pts.reshape(-1, 2).T).reshape(2, len(depths), 4)
    du_dx, dv_dy = (vals[0, :, 0] - vals[0, :, 1]) / (2 * d), (vals[1, :, 2] - vals[1, :, 3]) / (2 * d)
    trace = du_dx + dv_dy
    return lam * trace + 2 * mu * du_dx, lam * trace + 2 * mu * dv_dy
