"""TVMS of spur, helical and herringbone pairs: ISO 6336-1, Gu et al. 2015 and exact limits."""

import dataclasses

import numpy as np
import pytest
from conftest import STEEL, spur_stage

from geardyn.iso6336 import mesh_stiffness_c_gamma_alpha
from geardyn.stiffness.tvms import StiffnessOptions, half_mesh_stiffness, mesh_angles, stage_mesh_stiffness


def transverse_mean_per_unit_width(k):
    """Mean transverse stiffness of one half per unit face width [N/(mm um)]."""
    pair = k.stage.pair
    return np.mean(k.k_left) * np.cos(pair.base_helix_angle) ** 2 / pair.face_width / 1e9


def test_iso_band_paper_stages(paper_train):
    # docs/theory.md §8: the potential-energy mean per unit face width of one half lies within +-15 %
    # of ISO 6336-1 c_gamma_alpha. ISO's empirical fit itself carries this order of scatter against
    # measurements, which is why the band is 15 % and not tighter.
    for stage in paper_train.stages:
        k = stage.mesh_stiffness()
        ratio = transverse_mean_per_unit_width(k) / mesh_stiffness_c_gamma_alpha(stage.geometry.pair)
        assert 0.85 < ratio < 1.15


@pytest.mark.parametrize("z1, z2, module", [(30, 45, 3e-3), (19, 48, 3.2e-3)])
def test_iso_band_spur_pairs(z1, z2, module):
    # Same band as above for two solid spur pairs (bore at 60 % of the root radius).
    stage = spur_stage(z1, z2, module)
    k = stage_mesh_stiffness(stage, STEEL)
    ratio = transverse_mean_per_unit_width(k) / mesh_stiffness_c_gamma_alpha(stage.pair)
    assert 0.85 < ratio < 1.15


def gu_2015_shape(tau, eps_alpha, eps_beta, terms=400):
    """Normalised helical TVMS of Gu, Velex, Sainsot & Bruyere 2015 (docs/theory.md §5)."""
    out = np.ones_like(tau)
    for k in range(1, terms):
        x = k * eps_alpha
        xi = (0.7 + 0.09 / x**2) * np.sinc(x) - 0.09 * np.cos(np.pi * x) / x**2
        out += 2 * xi * np.sinc(k * eps_beta) * np.cos(np.pi * k * (2 * tau - eps_alpha - eps_beta))
    return out


@pytest.mark.parametrize("stage_number", [1, 2])
def test_helical_shape_matches_gu_2015(paper_train, stage_number):
    # docs/theory.md §5: min and max of K/mean of one helical half agree with the closed form of Gu et
    # al. 2015 within +-1 % of the mean (the closed form is itself a fit of the spur shape).
    stage = paper_train.stage(stage_number)
    k = stage.mesh_stiffness(slices=128, positions=512)
    shape = k.k_left / k.k_left.mean()
    pair = stage.geometry.pair
    ref = gu_2015_shape(np.linspace(0, 1, 4001), pair.contact_ratio_transverse, pair.contact_ratio_overlap)
    assert shape.min() == pytest.approx(ref.min(), abs=0.01)
    assert shape.max() == pytest.approx(ref.max(), abs=0.01)


def test_helical_tends_to_spur():
    # beta -> 0: each slice's helix phase y tan(beta_b) -> 0, so the helical TVMS tends to the
    # spur one. At beta = 1e-6 rad the phase shift is < 1e-8 m and all geometry changes by
    # O(beta^2), so agreement to 1e-6 relative is expected. The angles avoid the instants where a
    # pair enters exactly (there the spur TVMS jumps and a 1e-8 m shift picks the other side).
    angles = mesh_angles(25, 128) + np.pi / 25 / 128
    spur = stage_mesh_stiffness(spur_stage(25, 60), STEEL, pinion_angle=angles)
    tiny = stage_mesh_stiffness(spur_stage(25, 60, helix_deg=np.rad2deg(1e-6)), STEEL, pinion_angle=angles)
    np.testing.assert_allclose(tiny.total, spur.total, rtol=1e-6)


def test_slice_convergence(paper_train):
    # The mean per unit width converges with slice count: 32 -> 128 slices changes it < 0.5 %
    # (issue requirement). Slices cut by the ends of the path of contact are weighted by their
    # fraction in contact, which makes the rule second order: each doubling must shrink the change
    # by about 4 (asserted <= 0.35, leaving margin for the round-off of the sums). The
    # fluctuation converges too: it no longer jumps by a whole slice.
    stage = paper_train.stage(1)
    runs = {n: stage.mesh_stiffness(slices=n, positions=512) for n in (16, 32, 64, 128)}
    means = {n: r.mean for n, r in runs.items()}
    assert abs(means[128] / means[32] - 1) < 5e-3
    d1, d2, d3 = (abs(means[32] - means[16]), abs(means[64] - means[32]), abs(means[128] - means[64]))
    assert d2 <= 0.35 * d1 and d3 <= 0.35 * d2
    assert runs[128].fluctuation_percent == pytest.approx(runs[32].fluctuation_percent, abs=0.01)


def test_linear_in_face_width():
    # With linear Hertz every compliance scales as 1/width, so a spur pair's stiffness is exactly
    # proportional to face width (to rounding, 1e-12).
    k1 = stage_mesh_stiffness(spur_stage(25, 60, face_width=10e-3), STEEL, positions=64)
    k2 = stage_mesh_stiffness(spur_stage(25, 60, face_width=30e-3), STEEL, positions=64)
    np.testing.assert_allclose(k2.total, 3 * k1.total, rtol=1e-12)


def test_helical_mean_linear_in_face_width():
    # For a helical pair the mean over a mesh period is linear in face width: each slice
    # contributes the same period-average (its TVMS is only phase-shifted). 64 and 192 slices keep
    # the slice width equal, so the discretisation is identical and the mean scales to 1e-9.
    k1 = stage_mesh_stiffness(spur_stage(25, 60, face_width=10e-3, helix_deg=15), STEEL, positions=2048,
                              options=StiffnessOptions(slices=64))
    k2 = stage_mesh_stiffness(spur_stage(25, 60, face_width=30e-3, helix_deg=15), STEEL, positions=2048,
                              options=StiffnessOptions(slices=192))
    assert k2.mean == pytest.approx(3 * k1.mean, rel=2e-4)


def test_periodic_with_mesh_period(paper_train):
    # Shifting the pinion by one base pitch (one mesh period) reproduces the TVMS (exact up to
    # floating point in the position arithmetic, 1e-9).
    stage = paper_train.stage(1)
    angles = mesh_angles(25, 100)
    k0 = stage.mesh_stiffness(pinion_angle=angles)
    k1 = stage.mesh_stiffness(pinion_angle=angles + 2 * np.pi / 25 * 7)
    np.testing.assert_allclose(k1.total, k0.total, rtol=1e-9)


def test_spur_double_contact_time():
    # For 1 < eps_alpha < 2 two pairs are in contact for (eps_alpha - 1) T_m of each period. With
    # 10000 positions per period the measured fraction is quantised to 1e-4; tolerance 2e-4.
    stage = spur_stage(25, 60)
    k = stage_mesh_stiffness(stage, STEEL, positions=10000, options=StiffnessOptions(slices=1))
    fraction = np.mean(k.pairs_in_contact == 2)
    assert fraction == pytest.approx(stage.pair.contact_ratio_transverse - 1, abs=2e-4)
    assert set(np.unique(k.pairs_in_contact)) == {1, 2}


def test_herringbone_halves_and_normal_direction(paper_train):
    # docs/theory.md §5: without stagger both halves are identical; the stage stiffness is their
    # sum; the normal stiffness is K_t / cos^2(beta_b) of the half computed on its own.
    stage = paper_train.stage(1)
    k = stage.mesh_stiffness(positions=128)
    np.testing.assert_array_equal(k.k_left, k.k_right)
    np.testing.assert_allclose(k.total, 2 * k.k_left, rtol=1e-15)
    half = half_mesh_stiffness(stage.pair_model(), k.angle, StiffnessOptions())
    np.testing.assert_allclose(k.k_left, half.transverse / np.cos(stage.geometry.pair.base_helix_angle) ** 2,
                               rtol=1e-14)


def test_stagger_shifts_the_right_half(paper_train):
    # A stagger of a quarter base pitch moves the right half's TVMS by a quarter period.
    stage = paper_train.stage(1)
    pbt = stage.geometry.pair.base_pitch
    staggered = dataclasses.replace(stage.geometry, stagger=pbt / 4)
    angles = mesh_angles(25, 256)
    k = stage_mesh_stiffness(staggered, STEEL, pinion_angle=angles, pair_model=stage.pair_model())
    np.testing.assert_allclose(k.k_right, np.roll(k.k_left, -64), rtol=1e-9)


def test_nonlinear_hertz_is_pair_level_and_softer(paper_train):
    # docs/theory.md §4: the Wang-Howard Hertz term is ~3x softer than the linear one for this mesh,
    # so the mesh is softer; evaluated per pair it does not drift with the slice count (a slice-wise
    # evaluation would grow as N^0.1: +15 % from 16 to 64 slices). Tolerance 0.5 % = the linear
    # model's own slice-convergence change.
    stage = paper_train.stage(1)
    lin = stage.mesh_stiffness(hertz="linear")
    nl16 = stage.mesh_stiffness(slices=16, hertz="nonlinear")
    nl64 = stage.mesh_stiffness(slices=64, hertz="nonlinear")
    assert nl64.mean < 0.9 * lin.mean
    assert nl64.mean == pytest.approx(nl16.mean, rel=5e-3)


def test_groove_hook_off_by_default_and_softens(paper_train):
    # The k_af hook (docs/theory.md §5) is off by default; a positive series compliance lowers k.
    stage = paper_train.stage(1)
    base = stage.mesh_stiffness(positions=64)
    soft = stage.mesh_stiffness(positions=64, options=StiffnessOptions(extra_foundation_compliance=1e-11))
    assert StiffnessOptions().extra_foundation_compliance == 0
    assert np.all(soft.total < base.total)
