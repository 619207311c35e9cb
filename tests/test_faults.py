"""Cracks, pits and their coupling in the mesh stiffness (docs/theory.md §6)."""

import numpy as np
import pytest
from conftest import STEEL, spur_stage

from geardyn.errors import FaultError
from geardyn.faults import (
    CRACK_LEVELS,
    PITTING_LEVELS,
    DamagedTooth,
    Pit,
    RootCrack,
    ToothFault,
    coupling_case,
    damaged_teeth,
    engagement_window,
    pitting_layout,
)
from geardyn.geometry import pitch_point_height
from geardyn.reproduction.tables import fault_reductions, fault_table
from geardyn.stiffness.tvms import PairModel, StiffnessOptions, ToothModel, half_mesh_stiffness, mesh_angles


@pytest.fixture(scope="module")
def stage1(paper_train):
    return paper_train.stage(1)


@pytest.fixture(scope="module")
def window(stage1):
    return engagement_window(stage1.geometry, "pinion", 0, 128)


def reduction(stage, faults, angles):
    healthy = stage.mesh_stiffness(pinion_angle=angles, faults=()).total
    faulty = stage.mesh_stiffness(pinion_angle=angles, faults=faults).total
    return (healthy - faulty) / healthy * 100


@pytest.mark.parametrize("fault", [
    ToothFault(crack=RootCrack(0.0)),
    ToothFault(pitting=(Pit(10e-3, 2.5e-3, 0.0, 0.3e-3),)),
    ToothFault(pitting=(Pit(10e-3, 2.5e-3, 0.3e-3, 0.0),)),
], ids=["crack p=0", "pit R=0", "pit d=0"])
def test_zero_size_fault_is_exactly_healthy(stage1, window, fault):
    healthy = stage1.mesh_stiffness(pinion_angle=window, faults=())
    faulty = stage1.mesh_stiffness(pinion_angle=window, faults=[fault])
    np.testing.assert_array_equal(faulty.total, healthy.total)


def test_reduction_grows_with_crack_level(stage1, window):
    # Strictly growing maximum drop for every pitting level (and none): a deeper crack removes
    # material from every section the shallower one did, and more.
    for pitting in [(), *PITTING_LEVELS]:
        drops = [reduction(stage1, [ToothFault(crack=RootCrack(p), pitting=pitting)], window).max()
                 for p in (0.0, *CRACK_LEVELS.values())]
        assert np.all(np.diff(drops) > 0), (pitting, drops)


def test_reduction_grows_with_pitting_level(stage1, window):
    # More pitted area -> a larger mean drop while the faulty tooth is in mesh (strict). The maximum
    # drop is not the right measure here: with the seed's pits spread along the face width, the
    # inclined contact line crosses about one pit at a time, so 3 and 6 pits of the same radius give
    # almost the same maximum (docs/theory.md, faults).
    for crack in (None, *[RootCrack(p) for p in CRACK_LEVELS.values()]):
        means = []
        for level in PITTING_LEVELS:
            d = reduction(stage1, [ToothFault(crack=crack, pitting=level)], window)
            base = reduction(stage1, [ToothFault(crack=crack)], window) if crack else 0 * d
            means.append(np.mean(d - base))
        assert np.all(np.diff(means) > 0), (crack, means)


def test_coupled_at_least_each_single_fault(stage1, window):
    for p in CRACK_LEVELS.values():
        for level in PITTING_LEVELS:
            coupled = reduction(stage1, [ToothFault(crack=RootCrack(p), pitting=level)], window).max()
            crack = reduction(stage1, [ToothFault(crack=RootCrack(p))], window).max()
            pits = reduction(stage1, [ToothFault(pitting=level)], window).max()
            assert coupled >= max(crack, pits) - 1e-12


def test_continuity_across_coupling_cases(stage1):
    # Move one pit up the flank past a 30 % crack: the coupling case changes 3 -> 2 -> 1. Find each
    # boundary on a 0.02 mm scan, then cross it in 1 um steps: the stiffness changes < 0.1 % per
    # step everywhere in the engagement window, i.e. the dominant-damage rule has no jump. (The
    # lost contact chord grows like sqrt(step) where the contact line touches the pit, so coarse
    # steps move the steep dip edges by more; 1 um keeps that below the threshold.)
    profile = stage1.pair_model().pinion.profile
    angles = engagement_window(stage1.geometry, "pinion", 0, 256)
    crack = RootCrack(0.3)

    def fault(x):
        return ToothFault(crack=crack, pitting=(Pit(10e-3, x, 0.3e-3, 0.3e-3),))

    scan = np.arange(1.5e-3, 4.2e-3, 0.02e-3)      # the active flank is 1.17-4.57 mm above the root
    cases = [coupling_case(fault(x), stage1.geometry, profile) for x in scan]
    boundaries = [scan[i] for i in range(1, scan.size) if cases[i] != cases[i - 1]]
    assert len(boundaries) >= 2 and set(cases) >= {1, 2}
    for x_b in boundaries:
        previous = None
        for x in x_b + np.arange(-25e-6, 5e-6, 1e-6):
            k = stage1.mesh_stiffness(pinion_angle=angles, faults=[fault(x)]).total
            if previous is not None:
                assert np.max(np.abs(k - previous) / previous) < 1e-3
            previous = k


def test_continuity_in_crack_level(stage1):
    # Crack level in 0.5 % steps through every case boundary with moderate pitting: < 0.1 % per step
    # (the smooth slope is at most ~0.1 % per 1 % of crack level, so a jump would stand out).
    angles = engagement_window(stage1.geometry, "pinion", 0, 256)
    previous = None
    for p in np.arange(0.0, 0.8, 0.005):
        k = stage1.mesh_stiffness(pinion_angle=angles, faults=[ToothFault(crack=RootCrack(p), pitting="moderate")]).total
        if previous is not None:
            assert np.max(np.abs(k - previous) / previous) < 1e-3
        previous = k


def test_left_crack_leaves_right_half(stage1):
    k_h = stage1.mesh_stiffness(periods=25, positions=64, faults=())
    k_f = stage1.mesh_stiffness(periods=25, positions=64, faults=[ToothFault(crack=RootCrack(0.5))])
    np.testing.assert_array_equal(k_f.k_right, k_h.k_right)
    assert np.any(k_f.k_left < k_h.k_left)


def test_fault_repeats_with_faulty_gear_revolution(stage1):
    # A pinion fault repeats every pinion revolution (25 mesh periods), a gear fault every gear
    # revolution (60); within one revolution the faulty tooth meshes once.
    angles = mesh_angles(25, 64, periods=25)
    pin = [ToothFault("pinion", 3, (0,), RootCrack(0.5))]
    k0 = stage1.mesh_stiffness(pinion_angle=angles, faults=pin).total
    k1 = stage1.mesh_stiffness(pinion_angle=angles + 2 * np.pi, faults=pin).total
    np.testing.assert_allclose(k1, k0, rtol=1e-9)
    gear = [ToothFault("gear", 7, (0,), RootCrack(0.5))]
    g_angles = mesh_angles(25, 32, periods=60)
    g0 = stage1.mesh_stiffness(pinion_angle=g_angles, faults=gear).total
    g1 = stage1.mesh_stiffness(pinion_angle=g_angles + 2 * np.pi * 60 / 25, faults=gear).total
    np.testing.assert_allclose(g1, g0, rtol=1e-9)
    healthy = stage1.mesh_stiffness(pinion_angle=g_angles, faults=()).total
    hit = g0 < healthy * (1 - 1e-9)
    runs = np.count_nonzero(np.diff(hit.astype(int)) == 1) + int(hit[0])
    assert runs == 1


def test_lost_contact_slices_carry_no_load():
    # Spur pair in double contact: if every slice of tooth 0 has lost contact along its contact line,
    # the mesh stiffness at that position equals the other pair's stiffness alone (exact).
    stage = spur_stage(25, 60)
    model = PairModel.build(stage.pair, ToothModel.build(stage.pinion, STEEL), ToothModel.build(stage.gear, STEEL))
    opts = StiffnessOptions(slices=8)
    angle = np.array([0.2 * stage.pair.base_pitch / stage.pinion.base_radius])   # tooth 0 near the start
    healthy = half_mesh_stiffness(model, angle, opts)
    assert healthy.pairs_in_contact[0] == 2
    s0 = stage.pinion.base_radius * angle[0]
    x0 = model.pinion.contact_height(stage.pair.roll_angle_pinion(s0))
    footprint = np.array([[10e-3, x0, 0.1]])       # a 100 mm "pit" covering the whole contact line
    damage = DamagedTooth("pinion", 0, 0, np.tile(model.pinion.profile.half_thickness, (8, 1)), footprint)
    faulty = half_mesh_stiffness(model, angle, opts, damages=[damage])
    other = healthy.pair_stiffness[0][healthy.mesh_index[0] != 0].sum()
    assert faulty.transverse[0] == pytest.approx(other, rel=1e-12)
    assert faulty.pairs_in_contact[0] == 1


def test_pit_crossing_matches_hand_estimate(stage1):
    # docs/theory.md §6: a pit of R = 0.3 mm on the pitch line removes contact from almost its full
    # width 2R when the inclined contact line passes its centre: ~2.1 % of one half's K_t, i.e.
    # ~1.05 % of the herringbone stage (only the left half is pitted). Tolerance 0.5 pp of the
    # half (the hand estimate neglects the section loss and the slice layout).
    profile = stage1.pair_model().pinion.profile
    x_p = pitch_point_height(stage1.geometry.pair, "pinion", profile)
    fault = ToothFault(pitting=(Pit(10e-3, x_p, 0.3e-3, 0.3e-3),))
    angles = engagement_window(stage1.geometry, "pinion", 0, 512)
    k_h = stage1.mesh_stiffness(pinion_angle=angles, faults=())
    k_f = stage1.mesh_stiffness(pinion_angle=angles, faults=[fault])
    drop_half = ((k_h.k_left - k_f.k_left) / k_h.k_left * 100).max()
    assert drop_half == pytest.approx(2.1, abs=0.5)


def test_crack_band_and_seed_coupling_cases(stage1):
    # docs/theory.md §6 for the seed pinion: the crack band grows with p and reaches the tip at
    # p = 0.7; with the seed's pits on the pitch line the cases map 10 % -> 1, 30 % -> 2, 70 % -> 4.
    profile = stage1.pair_model().pinion.profile
    y = np.array([10e-3])
    tops = [RootCrack(p).band_top(profile, y, 20e-3)[0] for p in (0.1, 0.3, 0.5, 0.7)]
    assert np.all(np.diff(tops) > 0) and tops[-1] == pytest.approx(profile.x[-1])
    assert tops[0] == pytest.approx(2.17e-3, abs=0.05e-3)     # docs/theory.md §6: x_q = 2.17 mm at 10 %
    cases = {p: coupling_case(ToothFault(crack=RootCrack(p), pitting="slight"), stage1.geometry, profile)
             for p in (0.1, 0.3, 0.7)}
    assert cases == {0.1: 1, 0.3: 2, 0.7: 4}


def test_crack_profiles_along_width():
    crack = RootCrack(0.5, width_profile="partial", width_fraction=0.5)
    p = crack.levels(np.array([0.0, 5e-3, 10e-3, 15e-3]), 20e-3)
    np.testing.assert_allclose(p, [0.5, 0.5 * np.sqrt(0.5), 0.0, 0.0], rtol=1e-12)
    through = RootCrack(0.2, width_profile="through", end_level=0.6)
    np.testing.assert_allclose(through.levels(np.array([0.0, 20e-3]), 20e-3), [0.2, 0.6], rtol=1e-12)


def test_seed_table3_orderings(stage1):
    # Only the orderings the seed states (docs/theory.md §6 says why no value is asserted): pitting
    # dominates at the slight (10 %) crack and the crack dominates at 70 %, for every pitting level,
    # at both instants t1 and t2.
    for instant in ("t1", "t2"):
        rows = fault_table(stage1, positions=128, slices=32, instant=instant)
        assert len(rows) == 16
        for r in rows:
            if r.crack == "slight":
                assert r.pitting_influence_percent > r.crack_influence_percent, r
            if r.crack == "severe":
                assert r.crack_influence_percent > r.pitting_influence_percent, r


def test_fault_reductions_summary(stage1):
    out = fault_reductions(stage1, [ToothFault(crack=RootCrack(0.5), pitting="moderate")], positions=128, slices=32)
    assert out.reduction_percent_max >= max(out.reduction_percent_t1, out.reduction_percent_t2)
    assert out.faulty_min_N_per_m < out.healthy_mean_N_per_m
    assert out.coupling_case in (2, 3)


@pytest.mark.parametrize("fault, message", [
    (ToothFault(tooth=25), "tooth 25 does not exist"),
    (ToothFault(pitting=(Pit(10e-3, 2.5e-3, 0.3e-3, 5e-3),)), "deeper than the tooth"),
    (ToothFault(pitting=(Pit(10e-3, 9e-3, 0.3e-3, 0.3e-3),)), "outside the active flank"),
    (ToothFault(pitting=(Pit(30e-3, 2.5e-3, 0.3e-3, 0.3e-3),)), "outside the face width"),
])
def test_impossible_faults_are_refused(stage1, fault, message):
    with pytest.raises(FaultError, match=message):
        damaged_teeth(fault, stage1.geometry, 16)


def test_half_on_a_spur_gear_is_refused():
    with pytest.raises(FaultError, match="one mesh"):
        damaged_teeth(ToothFault(halves=(1,), crack=RootCrack(0.3)), spur_stage(25, 60), 8)
    with pytest.raises(FaultError, match="crack level"):
        RootCrack(1.2)


def test_default_pit_layout():
    # docs/theory.md §6: row 1 on the pitch line, row 2 at x_P + 2.5 R, evenly along the width.
    pits = pitting_layout("severe", 2.5e-3, 20e-3)
    assert len(pits) == 12
    assert {round(p.height * 1e6) for p in pits} == {2500, 3500}
    np.testing.assert_allclose(np.diff([p.y for p in pits]), 20e-3 / 12)


def test_preset_pits_sit_on_the_pitch_line(stage1):
    # Row 1 of a preset layout lies on the pitch line of the tooth that the stiffness code
    # integrates. Independent reference: the pitch point lies on the working pitch circle r_w, and
    # a flank point at radius r sits at r cos(psi(r)) along the tooth centreline, with the standard
    # half tooth angle psi(r) = pi/(2z) + 2 x tan(a_n)/z + inv(a_t) - inv(a_r), cos(a_r) = r_b / r
    # (Niemann & Winter) -- not Tian's parametrisation that the code uses. Equal to round-off.
    from geardyn.faults import resolve_pits
    from geardyn.geometry import involute

    profile = stage1.pair_model().pinion.profile
    gear, pair = stage1.geometry.pinion, stage1.geometry.pair
    r_w = pair.centre_distance * gear.base_radius / (gear.base_radius + pair.gear.base_radius)
    psi = (np.pi / (2 * gear.teeth) + 2 * gear.profile_shift * np.tan(gear.normal_pressure_angle) / gear.teeth
           + involute(gear.transverse_pressure_angle) - involute(np.arccos(gear.base_radius / r_w)))
    expected = r_w * np.cos(psi) - profile.root_position
    pits = resolve_pits(ToothFault(pitting="moderate"), stage1.geometry, profile)
    row1 = [p.height for p in pits if np.isclose(p.height, pits[0].height)]
    assert len(row1) >= 1
    assert pits[0].height == pytest.approx(expected, rel=1e-9)
