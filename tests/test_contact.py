"""Loaded tooth contact analysis: STE against the TVMS, load sharing, the Harris map, contact loss,
pitch errors, the herringbone load balance, and the solver against an independent QP solve."""

import numpy as np
import pytest
from conftest import STEEL, spur_stage
from scipy.optimize import minimize

from geardyn.contact import (
    ContactOptions,
    ToothErrors,
    ToothModification,
    closed_form_shift,
    contact_cells,
    iso1328_single_pitch_tolerance,
    loaded_contact,
)
from geardyn.contact.harris import harris_map
from geardyn.contact.kernels import solve_contact
from geardyn.errors import GeardynError
from geardyn.stiffness.tvms import PairModel, ToothModel, half_mesh_stiffness, mesh_angles

SPUR_OPTIONS = ContactOptions(slices=4, positions=128)      # a spur face is uniform: 4 slices suffice


@pytest.fixture(scope="module")
def spur():
    st = spur_stage(25, 60)
    return st, PairModel.build(st.pair, ToothModel.build(st.pinion, STEEL), ToothModel.build(st.gear, STEEL))


@pytest.fixture(scope="module")
def stage1(paper_train):
    return paper_train.stage(1)


@pytest.mark.parametrize("coupling", [False, True])
def test_unmodified_ste_is_load_over_tvms(stage1, coupling):
    # Same cells as the TVMS: without coupling STE = F_t / K_t to round-off; the coupling moves it by
    # the small differences of the cells' structural share (~1e-5). Bound: the issue's 0.5 %.
    opts = ContactOptions(slices=32, positions=64, coupling=coupling)
    r = stage1.loaded_contact(200.0, opts, faults=())
    k = stage1.mesh_stiffness(slices=32, positions=64, faults=())
    k_t = k.total * np.cos(stage1.geometry.pair.base_helix_angle) ** 2       # normal -> transverse
    ratio = r.ste / (r.transverse_load / k_t)
    assert np.max(np.abs(ratio - 1)) < 5e-3
    # the loaded stiffness of the unmodified mesh is the TVMS itself (same 0.5 % bound)
    assert np.max(np.abs(r.stiffness / k_t - 1)) < 5e-3


def test_symmetric_herringbone_halves_share_equally(stage1):
    # Identical halves (no stagger, no error), pinion held: equal loads at every position; the
    # issue's 0.1 % bound (the solve is exact up to round-off, ~1e-12).
    r = stage1.loaded_contact(200.0, ContactOptions(slices=32, positions=64, axial="held"), faults=())
    left, right = r.half_loads[:, 0], r.half_loads[:, 1]
    assert np.max(np.abs(left / right - 1)) < 1e-3
    assert r.load_share_left == pytest.approx(0.5, abs=5e-4)


def test_long_tip_relief_harris_map(spur):
    st, m = spur
    Td = 150.0
    plain = loaded_contact(st, m, Td, SPUR_OPTIONS)
    # the pair deflection at the design load: the STE where one pair carries everything
    C = plain.ste[plain.pairs_loaded[:, 0] == 1].mean()
    torques = Td * np.arange(0.5, 1.51, 0.1)                  # a Harris map at 10 % of the design load
    hm = harris_map(st, m, torques, [0.0, C], SPUR_OPTIONS)
    pp0, pp = hm.ste_peak_to_peak
    t_min = torques[np.argmin(pp)]
    # The issue's +-15 %. The potential-energy pair is ~30 % softer at the ends of the path than
    # mid-path, so the flat bottom of the notch runs from 1.03 to 1.15 T_d (finer grids put the
    # minimum at 1.15 T_d); on this grid the minimum is at 1.1 T_d.
    assert abs(t_min / Td - 1) <= 0.15 + 1e-9
    i_d = np.argmin(np.abs(torques - Td))
    assert pp[i_d] < pp0[i_d] / 4                             # the quarter (found: 0.19)
    # unmodified: STE proportional to load (linear cells, no contact change) -> pp linear, 1e-9
    assert np.allclose(pp0 / torques, pp0[0] / torques[0], rtol=1e-9)


def test_large_relief_loses_contact_at_light_load(spur):
    st, m = spur
    mods = (ToothModification(tip_relief=30e-6),) * 2
    light = loaded_contact(st, m, 20.0, SPUR_OPTIONS, modifications=mods)
    heavy = loaded_contact(st, m, 2000.0, SPUR_OPTIONS, modifications=mods)
    eps = st.pair.contact_ratio_total
    # light: the relieved zones (half of the double-contact length each side) carry nothing -> the
    # effective ratio falls by far more than the 1/128 position step (found 1.09 against 1.70)
    assert light.effective_contact_ratio < eps - 0.3
    # heavy: deflection (~300 um) >> relief, every geometric contact loads; 1/128-step discretisation
    assert heavy.effective_contact_ratio == pytest.approx(eps, abs=2 / 128)


def test_single_tooth_position_error_pulse(spur, stage1):
    # Spur: while the displaced tooth carries the load alone, the STE rises by the whole error.
    st, m = spur
    e = 5e-6
    z = st.pinion.teeth
    pos = [0.0] * z
    pos[3] = e
    opts = ContactOptions(slices=4, positions=64)
    kw = {"periods": z}
    base = loaded_contact(st, m, 150.0, opts, **kw)
    err = loaded_contact(st, m, 150.0, opts, errors=(ToothErrors(tooth_position=tuple(pos)), None), **kw)
    d = err.ste - base.ste
    assert d.max() == pytest.approx(e, rel=1e-9)                 # exact in single contact
    period = np.floor(err.angle * z / (2 * np.pi)).astype(int)
    # once per pinion revolution: only the periods in which tooth 3 meshes (its engagement spans
    # eps_alpha < 2 periods, so at most 3 periods touch it) change
    assert set(np.unique(period[np.abs(d) > 1e-12])) <= {2, 3, 4}
    # Helical (stage 1, pinion held, uncoupled): the error minus the elastic share, e k_i / K, while the
    # displaced pair stays loaded (1 um against ~22 um of deflection): exact for linear cells, 1e-6
    e = 1e-6
    z = stage1.geometry.pinion.teeth
    pos = [0.0] * z
    pos[0] = e
    opts = ContactOptions(slices=16, positions=16, coupling=False, axial="held")
    angle = mesh_angles(z, 16, 3)
    r0 = loaded_contact(stage1.geometry, stage1.pair_model(), 400.0, opts, periods=3)
    r1 = loaded_contact(stage1.geometry, stage1.pair_model(), 400.0, opts, periods=3,
                        errors=(ToothErrors(tooth_position=tuple(pos)), None))
    cells = r0.cells
    k_cell = cells.structural * cells.hertz / np.where(cells.structural > 0, cells.structural + cells.hertz, 1.0)
    k_line = k_cell.sum(axis=2)
    k_i = np.where(cells.mesh_index % z == 0, k_line, 0.0).sum(axis=1)
    assert np.allclose(r1.ste - r0.ste, e * k_i / k_line.sum(axis=1), rtol=1e-6, atol=1e-15)
    assert angle.size == r0.angle.size


def test_herringbone_stagger_error_balance(stage1):
    delta = 10e-6
    errs = (ToothErrors(stagger_error=delta), None)
    opts = ContactOptions(slices=32, positions=32, coupling=False)
    geo, m = stage1.geometry, stage1.pair_model()
    free = loaded_contact(geo, m, 200.0, opts, errors=errs)
    held = loaded_contact(geo, m, 200.0, ContactOptions(slices=32, positions=32, coupling=False, axial="held"),
                          errors=errs)
    # free: equal mean half loads (Brent to 1e-12 m), the 0.1 %
    assert free.load_share_left == pytest.approx(0.5, abs=1e-3)
    # the shift against Delta / (2 tan beta_b): the 2 %
    assert free.axial_shift == pytest.approx(closed_form_shift(delta, geo.pair.base_helix_angle), rel=0.02)
    # held: the right half (larger separation) carries less. Uncoupled, equal halves, both in contact
    # (5 um < deflection): share_left = 1/2 + mean(K_t) Delta / (4 F_t) exactly (1e-9)
    k_t = held.stiffness
    assert held.load_share_left > 0.5
    expected = 0.5 + np.mean(k_t * delta / (4 * held.transverse_load))
    assert held.load_share_left == pytest.approx(expected, rel=1e-9)


def test_coupled_solve_matches_quadratic_program():
    # One position, two lines of 10 cells, crowned separations: the active-set solution against the QP
    # min 1/2 f'Cf + e'f, f >= 0, sum f = F with C = K_s^-1 + diag(1/k_h) (SLSQP to 1e-12 -> 1e-5)
    rng = np.random.default_rng(3)
    M, N = 2, 10
    ks = rng.uniform(2e7, 4e7, (1, M, N))
    kh = rng.uniform(1e8, 2e8, (1, M, N))
    y = np.linspace(-1, 1, N)
    e = np.stack([4e-6 * y**2, 4e-6 * y**2 + 1e-6])[None]
    cf, F = 0.8, 200.0
    _, f, _, it = solve_contact(ks, kh, e, cf, F)
    blocks = []
    for m in range(M):
        c = cf * 0.5 * (ks[0, m, :-1] + ks[0, m, 1:])
        K = np.diag(ks[0, m]) + np.diag(np.r_[c, 0] + np.r_[0, c]) - np.diag(c, 1) - np.diag(c, -1)
        blocks.append(np.linalg.inv(K) + np.diag(1 / kh[0, m]))
    C = np.block([[blocks[0], np.zeros((N, N))], [np.zeros((N, N)), blocks[1]]]) * 1e6
    ev = e[0].ravel() * 1e6
    res = minimize(lambda x: 0.5 * x @ C @ x + ev @ x, np.full(M * N, F / (M * N)), jac=lambda x: C @ x + ev,
                   bounds=[(0, None)] * (M * N), constraints=[{"type": "eq", "fun": lambda x: x.sum() - F}],
                   method="SLSQP", options={"ftol": 1e-14, "maxiter": 500})
    assert it[0] > 0                                            # the coupled path ran
    assert np.allclose(f[0].ravel(), res.x, atol=1e-5 * F)
    assert 0 < np.count_nonzero(f) < M * N                      # some cells lifted off (a real test)


def test_modification_shapes(spur):
    st, _ = spur
    pr = st.pair
    g, pbt = pr.path_of_contact, pr.base_pitch
    lin = ToothModification(tip_relief=10e-6)
    par = ToothModification(tip_relief=10e-6, tip_relief_shape="parabolic")
    s = np.array([pbt, (pbt + g) / 2, g])
    # linear / parabolic long relief on the pinion: 0 at the HPSC, half / a quarter midway, all at the tip
    assert np.allclose(lin.profile_separation(pr, "pinion", s), [0, 5e-6, 10e-6], atol=1e-15)
    assert np.allclose(par.profile_separation(pr, "pinion", s), [0, 2.5e-6, 10e-6], atol=1e-15)
    # the gear's tip meets the path at s = 0
    assert lin.profile_separation(pr, "gear", np.array([0.0]))[0] == pytest.approx(10e-6, rel=1e-12)
    # a start given as a diameter: the roll angle of that diameter
    r = 0.5 * (st.pinion.tip_radius + st.pinion.base_radius * np.sqrt(1 + pr.roll_angle_pinion(pbt) ** 2))
    by_d = ToothModification(tip_relief=10e-6, tip_relief_start_diameter=2 * r)
    s_start = st.pinion.base_radius * np.sqrt(r**2 / st.pinion.base_radius**2 - 1) - pr.start_of_contact
    assert by_d.profile_separation(pr, "pinion", np.array([s_start]))[0] == pytest.approx(0.0, abs=1e-15)
    crown = ToothModification(crowning=8e-6, end_relief=3e-6, end_relief_length=2e-3, helix_slope=2e-6)
    b = 20e-3
    assert np.allclose(crown.lead_separation(np.array([0.0, b / 2, b]), b), [8e-6 + 3e-6 - 1e-6, 0, 8e-6 + 3e-6 + 1e-6])
    # root relief of the pinion: all of it at s = 0, nothing from the LPSC up
    root = ToothModification(root_relief=4e-6)
    assert np.allclose(root.profile_separation(pr, "pinion", np.array([0.0, g - pbt])), [4e-6, 0.0], atol=1e-15)


def test_bad_modifications_and_errors_name_the_parameter(spur):
    st, m = spur
    with pytest.raises(GeardynError) as err:
        ToothModification(tip_relief=-1e-6)
    assert err.value.parameter == "ToothModification.tip_relief"
    with pytest.raises(GeardynError) as err:
        ToothModification(end_relief=1e-6)
    assert err.value.parameter == "ToothModification.end_relief_length"
    with pytest.raises(GeardynError) as err:
        ToothErrors(tooth_position=(1e-6,)).tooth_positions(st.pinion)
    assert err.value.parameter == "ToothErrors.tooth_position"
    with pytest.raises(GeardynError) as err:
        contact_cells(st, m, np.zeros(2), 4, errors=(ToothErrors(stagger_error=1e-6), None))
    assert err.value.parameter == "ToothErrors.stagger_error"
    with pytest.raises(GeardynError) as err:
        loaded_contact(st, m, 0.0)
    assert err.value.parameter == "torques"


def test_random_pitch_errors_iso_grade(spur):
    st, _ = spur
    # ISO 1328-1:2013 f_pT for d = 50 mm, m_n = 2 mm, class 5: 0.05 + 0.8 + 5 = 5.85 um (by hand)
    assert iso1328_single_pitch_tolerance(5, 50e-3, 2e-3) == pytest.approx(5.85e-6, rel=1e-12)
    a = ToothErrors(pitch_grade=7, seed=4).tooth_positions(st.pinion)
    b = ToothErrors(pitch_grade=7, seed=4).tooth_positions(st.pinion)
    assert np.array_equal(a, b)                                # seeded
    f_pt = iso1328_single_pitch_tolerance(7, 2 * st.pinion.pitch_radius, st.pinion.normal_module)
    single = np.diff(np.r_[a[-1], a])                          # closes round the gear
    assert np.abs(single).max() <= 2 * f_pt + 1e-15            # clipped to f_pT before the mean came off
    assert a[-1] == pytest.approx(0.0, abs=1e-15)


def test_coupling_limits():
    # One line of 12 equal cells, all in contact, separations varying linearly by 0.2 um.
    # Uncoupled: f_j = k_t (delta - e_j), slope -k_t with k_t = ks kh / (ks + kh). Stiff coupling
    # (lambda/dy = 1000): the structure deflects as one, only the local Hertz layer sees the
    # differences, slope -k_h. Both within 1 % (the stiff case leaves 1/1e6 of differential bending).
    N = 12
    ks, kh = np.full((1, 1, N), 3e7), np.full((1, 1, N), 1.5e8)
    e = np.linspace(0, 0.2e-6, N)[None, None, :]
    for cf, k_expected in ((0.0, 3e7 * 1.5e8 / 1.8e8), (1e6, 1.5e8)):
        _, f, _, _ = solve_contact(ks, kh, e, cf, 500.0)
        slope = np.polyfit(e[0, 0], f[0, 0], 1)[0]
        assert slope == pytest.approx(-k_expected, rel=1e-2)


def test_coupling_concentrates_a_crowned_load(stage1):
    # Crowning: with the coupling the loaded middle drags the edges' structure away from the mate,
    # so the middle-to-edge load ratio grows (found 2.2 uncoupled -> 4.6 with lambda = m_n); a
    # 20 % margin on the change
    mods = (ToothModification(crowning=10e-6), None)
    ratios = []
    for coupling in (False, True):
        r = loaded_contact(stage1.geometry, stage1.pair_model(), 200.0,
                           ContactOptions(slices=32, positions=16, coupling=coupling), modifications=mods)
        per_slice = r.load.sum(axis=(0, 1))
        ratios.append(per_slice[14:18].mean() / per_slice[[1, 30]].mean())
    assert ratios[1] > 1.2 * ratios[0]


def test_half_mesh_width_matches_stiffness(spur):
    _, m = spur
    h = half_mesh_stiffness(m, np.linspace(0, 0.2, 5), return_slices=True)
    # healthy slice k = width / (c_pinion(s) + c_gear(s) + c_H): the width reported is the one used
    # (same tables, same interpolation: round-off, 1e-12)
    s = h.slice_position
    c = np.interp(s, m.s_table, m.pinion_table) + np.interp(s, m.s_table, m.gear_table) + m.hertz_compliance()
    assert np.allclose(h.slice_stiffness, h.slice_width / c, rtol=1e-12, atol=0)
    assert np.all(h.slice_width[h.slice_stiffness == 0] == 0)
