"""Building the dynamic model (geardyn.dynamics.build): fault periods, and one model from either front end."""

import dataclasses

import numpy as np
import pytest

from geardyn.dynamics.build import DynamicsOptions, GearBody, fault_table_periods
from geardyn.faults import RootCrack, ToothFault
from geardyn.geometry import GearGeometry, StageGeometry
from geardyn.materials import Material
from geardyn.train import Train


def test_fault_periods_are_the_least_common_multiple(paper):
    geo = paper.stage(1).geometry                       # z = 25 / 60
    pinion = ToothFault("pinion", 3, (0,), RootCrack(0.5))
    gear = ToothFault("gear", 7, (0,), RootCrack(0.5))
    assert fault_table_periods(geo, []) == 1
    assert fault_table_periods(geo, [pinion]) == 25
    assert fault_table_periods(geo, [gear]) == 60
    assert fault_table_periods(geo, [pinion, gear]) == 300     # lcm(25, 60), not max(25, 60)


def test_each_fault_recurs_once_per_revolution_of_its_gear(paper):
    # With a crack on a pinion tooth and one on a gear tooth, the TVMS table must show the pinion
    # tooth's dip every 25 mesh periods and the gear tooth's every 60. The independent reference is
    # the stage's TVMS computed directly at the same angles with each fault alone: the table, which
    # holds both, must dip wherever either single-fault curve dips, and nowhere else.
    stage = paper.stage(1)
    pinion = ToothFault("pinion", 0, (0,), RootCrack(0.7))
    gear = ToothFault("gear", 0, (0,), RootCrack(0.7))
    positions = 8
    model = paper.dynamic_model({1: [pinion, gear]}, positions=positions, slices=8)
    table = model.meshes[0].stiffness_table
    assert table.size == 300 * positions
    angles = np.arange(table.size) * model.meshes[0].table_period / table.size
    healthy = stage.mesh_stiffness(slices=8, pinion_angle=angles, faults=()).k_left
    only_p = stage.mesh_stiffness(slices=8, pinion_angle=angles, faults=[pinion]).k_left
    only_g = stage.mesh_stiffness(slices=8, pinion_angle=angles, faults=[gear]).k_left
    dips_p, dips_g = only_p < healthy * (1 - 1e-9), only_g < healthy * (1 - 1e-9)
    dips = table < healthy * (1 - 1e-9)
    np.testing.assert_array_equal(dips, dips_p | dips_g)
    # the pinion tooth is in mesh in 12 separate windows over 300 periods, the gear tooth in 5
    starts_p = np.flatnonzero(np.diff(dips_p.astype(int)) == 1)
    starts_g = np.flatnonzero(np.diff(dips_g.astype(int)) == 1)
    np.testing.assert_array_equal(np.diff(starts_p), 25 * positions)
    np.testing.assert_array_equal(np.diff(starts_g), 60 * positions)
    assert len(starts_p) in (11, 12) and len(starts_g) in (4, 5)   # a window may straddle the table's start


def test_python_objects_and_toml_build_the_same_model(paper):
    # The reference study's train built from geometry objects with the physics defaults, and from
    # the built-in TOML case, must give identical models: the case schema takes its defaults from
    # the dataclasses, so the two front ends cannot drift apart.
    case = paper.case

    def gear(spec, stage):
        half = StageGeometry.half_width(stage.kind, stage.face_width_mm * 1e-3, stage.relief_groove_width_mm * 1e-3)
        return GearGeometry(spec.teeth, stage.normal_module_mm * 1e-3, np.deg2rad(stage.normal_pressure_angle_deg),
                            np.deg2rad(stage.helix_angle_deg), half, spec.bore_radius_mm * 1e-3)

    geometries, bodies = [], []
    for st in case.stage:
        geometries.append(StageGeometry(st.kind, gear(st.pinion, st), gear(st.gear, st), st.face_width_mm * 1e-3,
                                        st.relief_groove_width_mm * 1e-3,
                                        st.pinion.relief_groove_radius_mm * 1e-3,
                                        st.gear.relief_groove_radius_mm * 1e-3))
        bodies.append(tuple(GearBody(mass=g.mass_kg, groove_radius=g.relief_groove_radius_mm * 1e-3)
                            for g in (st.pinion, st.gear)))
    steel = Material(case.material.youngs_modulus_GPa * 1e9)
    train = Train.from_geometry(geometries, case.operating.input_speed_rpm * np.pi / 30, case.operating.input_torque_Nm,
                                materials=[(steel, steel)] * len(geometries), bodies=bodies,
                                names=[st.name for st in case.stage], options=DynamicsOptions())
    a, b = train.dynamic_model(positions=16, slices=8), paper.dynamic_model(positions=16, slices=8)
    assert a.options == b.options
    assert a.bodies == b.bodies and len(a.meshes) == len(b.meshes)
    for ma, mb in zip(a.meshes, b.meshes):
        for f in dataclasses.fields(ma):
            va, vb = getattr(ma, f.name), getattr(mb, f.name)
            if isinstance(va, np.ndarray):
                np.testing.assert_array_equal(va, vb, err_msg=f.name)
            else:
                assert va == vb, f.name
    np.testing.assert_array_equal(a.structural_stiffness.toarray(), b.structural_stiffness.toarray())
    np.testing.assert_array_equal(a.torque, b.torque)


def test_options_refuse_unknown_choices():
    from geardyn.errors import GeardynError

    with pytest.raises(GeardynError) as err:
        DynamicsOptions(friction="grease")
    assert err.value.parameter == "DynamicsOptions.friction"
