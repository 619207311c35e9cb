"""The user-facing object layer: a gear train built from a case, its stages and their analyses.

>>> import geardyn
>>> train = geardyn.Train.from_case("paper")
>>> stage = train.stage(1)
>>> k = stage.mesh_stiffness(slices=32, positions=64)
>>> round(k.mean / 1e9, 2)   # normal mesh stiffness of both halves [10^9 N/m]
0.8

The functions underneath (``geardyn.geometry``, ``geardyn.stiffness``, ...) stay usable without
these objects; the objects only compose them and cache what is expensive.
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path
from typing import Sequence

import numpy as np

from geardyn.geometry import StageGeometry
from geardyn.io.case import Case, gear_material, load_case, stage_faults, stage_geometry
from geardyn.materials import Material
from geardyn.faults import ToothFault
from geardyn.stiffness.mesh import MeshStiffness, PairModel, StiffnessOptions, ToothModel, stage_mesh_stiffness

__all__ = ["Train", "Stage"]


class Stage:
    """One stage of a :class:`Train`: geometry, materials and operating point.

    Attributes
    ----------
    index : int
        1-based stage number.
    name : str
    geometry : StageGeometry
    pinion_material, gear_material : Material
    faults : list of ToothFault
        The case file's faults on this stage.
    pinion_speed : float
        Pinion speed [rad/s].
    pinion_torque : float
        Torque on the pinion [N m] (lossless train).
    """

    def __init__(self, case: Case, index: int, pinion_speed: float, pinion_torque: float):
        self.case = case
        self.index = index
        self.name = case.stage[index - 1].name
        self.geometry: StageGeometry = stage_geometry(case, index - 1)
        self.pinion_material: Material = gear_material(case, index - 1, "pinion")
        self.gear_material: Material = gear_material(case, index - 1, "gear")
        self.pinion_speed = pinion_speed
        self.pinion_torque = pinion_torque
        self.faults: list[ToothFault] = stage_faults(case, index - 1)
        self._pair_models: dict[int, PairModel] = {}

    def __repr__(self):
        p, g = self.geometry.pinion, self.geometry.gear
        return f"<Stage {self.index} '{self.name}': {self.geometry.kind} z = {p.teeth}/{g.teeth}>"

    @property
    def revolution_periods(self) -> dict[str, int]:
        """Mesh periods in one revolution of the pinion and of the gear."""
        return {"pinion": self.geometry.pinion.teeth, "gear": self.geometry.gear.teeth}

    @property
    def gear_speed(self) -> float:
        """[rad/s]"""
        return self.pinion_speed * self.geometry.pinion.teeth / self.geometry.gear.teeth

    @property
    def mesh_frequency(self) -> float:
        """``z_1 Omega_1 / (2 pi)`` [Hz]."""
        return self.geometry.pinion.teeth * self.pinion_speed / (2 * np.pi)

    @cached_property
    def normal_load(self) -> float:
        """Static normal mesh load of the stage ``T / (r_b1 cos(beta_b))`` [N] (both halves)."""
        return self.pinion_torque / (self.geometry.pinion.base_radius * np.cos(self.geometry.pair.base_helix_angle))

    def pair_model(self, profile_nodes: int = 2000) -> PairModel:
        """The pair with healthy pinion and gear teeth tabulated (cached per resolution)."""
        if profile_nodes not in self._pair_models:
            self._pair_models[profile_nodes] = PairModel.build(
                self.geometry.pair,
                ToothModel.build(self.geometry.pinion, self.pinion_material, profile_nodes),
                ToothModel.build(self.geometry.gear, self.gear_material, profile_nodes),
            )
        return self._pair_models[profile_nodes]

    def mesh_stiffness(self, slices: int = 64, positions: int = 256, periods: float = 1.0,
                       hertz: str = "linear", faults: Sequence[ToothFault] | None = None,
                       options: StiffnessOptions | None = None, pinion_angle=None) -> MeshStiffness:
        """Normal TVMS of this stage at its operating point (see
        :func:`geardyn.stiffness.mesh.stage_mesh_stiffness`).

        Parameters
        ----------
        slices : int
            Slices per half along the face width.
        positions : int
            Positions per mesh period.
        periods : float
            Mesh periods covered.
        hertz : {"linear", "nonlinear"}
        faults : sequence of ToothFault, optional
            Tooth faults (crack, pits) on named teeth; default the case's faults (``stage.faults``);
            ``()`` for the healthy stage.
        options : StiffnessOptions, optional
            Overrides ``slices`` and ``hertz``.
        pinion_angle : ndarray, optional
            Explicit pinion angles [rad].
        """
        opts = options or StiffnessOptions(slices=slices, hertz=hertz)
        faults = self.faults if faults is None else faults
        return stage_mesh_stiffness(
            self.geometry, self.pinion_material, self.gear_material,
            pinion_angle=pinion_angle, positions=positions, periods=periods,
            pinion_speed=self.pinion_speed, options=opts, faults=faults,
            stage_load=self.normal_load, pair_model=self.pair_model(opts.profile_nodes),
            info={"stage_name": self.name, "stage_index": self.index},
        )


class Train:
    """A multi-stage gear train built from a :class:`~geardyn.io.case.Case`.

    Stage ``k + 1``'s pinion sits on the shaft of stage ``k``'s gear; speeds and torques follow
    from the input ones through the tooth ratios (no losses).
    """

    def __init__(self, case: Case):
        self.case = case
        speed = case.operating.input_speed_rpm * 2 * np.pi / 60
        torque = case.operating.input_torque_Nm
        self.stages: list[Stage] = []
        for i, spec in enumerate(case.stage, start=1):
            self.stages.append(Stage(case, i, speed, torque))
            ratio = spec.gear.teeth / spec.pinion.teeth
            speed, torque = speed / ratio, torque * ratio

    @classmethod
    def from_case(cls, case: Case | str | Path) -> "Train":
        """Build from a validated case, a case-file path or a built-in case name."""
        return cls(case if isinstance(case, Case) else load_case(case))

    def stage(self, number: int) -> Stage:
        """Stage by 1-based number."""
        if not 1 <= number <= len(self.stages):
            raise IndexError(f"stage {number} does not exist: the train has stages 1 to {len(self.stages)}")
        return self.stages[number - 1]

    def __repr__(self):
        return f"<Train '{self.case.title}': {len(self.stages)} stage(s)>"
