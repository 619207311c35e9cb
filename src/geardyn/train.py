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
from geardyn.io.case import Case, dynamics_options, gear_body, gear_material, load_case, stage_faults, stage_geometry
from geardyn.materials import Material
from geardyn.faults import ToothFault
from geardyn.stiffness.mesh import MeshStiffness, PairModel, StiffnessOptions, ToothModel, stage_mesh_stiffness

__all__ = ["Train", "Stage"]

#: Positions per mesh period of the TVMS tables that drive the dynamics.
DYNAMICS_POSITIONS = 128
#: Slices per half for the dynamics tables.
DYNAMICS_SLICES = 32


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


    def dynamics_input(self, faults=None, positions: int = DYNAMICS_POSITIONS, slices: int = DYNAMICS_SLICES,
                       options=None):
        """:class:`~geardyn.dynamics.build.StageInput` of this stage (TVMS tables, bodies, friction).

        The TVMS is tabulated over one mesh period when healthy and over one revolution of the
        faulty gear otherwise (MODEL.md §10.7), so a single faulty tooth shows once per revolution.
        """
        from geardyn.dynamics.build import DynamicsOptions, StageInput, axial_sign, friction_table, pinion_rotation_sign
        from geardyn.stiffness.mesh import half_mesh_stiffness, mesh_angles

        faults = self.faults if faults is None else list(faults)
        options = options or DynamicsOptions()
        periods = max([self.revolution_periods[f.member] for f in faults], default=1)
        angles = mesh_angles(self.geometry.pinion.teeth, positions, periods)
        k = self.mesh_stiffness(slices=slices, pinion_angle=angles, faults=faults)
        tables = (k.k_left,) if self.geometry.halves == 1 else (k.k_left, k.k_right)
        friction = None
        if options.friction != "off":
            from geardyn.faults import faults_for_stage

            model = self.pair_model()
            opts = StiffnessOptions(slices=slices)
            damages = faults_for_stage(faults, self.geometry, slices,
                                       {"pinion": model.pinion.profile, "gear": model.gear.profile})
            mp, mg = self.pinion_material, self.gear_material
            e_star = 1 / ((1 - mp.poisson_ratio**2) / mp.youngs_modulus + (1 - mg.poisson_ratio**2) / mg.youngs_modulus)
            sign = pinion_rotation_sign(self.index)
            friction = []
            for half in range(self.geometry.halves):
                res = half_mesh_stiffness(model, angles, opts, [d for d in damages if d.half == half],
                                          phase=self.geometry.stagger if half == 1 else 0.0, return_slices=True)
                friction.append(friction_table(self.geometry, res, self.pinion_speed,
                                               self.normal_load / self.geometry.halves, sign, axial_sign(half),
                                               options, e_star))
            friction = tuple(friction)
        return StageInput(
            name=self.name, geometry=self.geometry, pinion_material=self.pinion_material,
            gear_material=self.gear_material, pinion_speed=self.pinion_speed, pinion_torque=self.pinion_torque,
            tvms=tables, table_period=2 * np.pi * periods / self.geometry.pinion.teeth,
            pinion=gear_body(self.case, self.index - 1, "pinion"), gear=gear_body(self.case, self.index - 1, "gear"),
            friction_tables=friction,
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

    def dynamics_options(self, **overrides):
        """The case's :class:`~geardyn.dynamics.build.DynamicsOptions`, with keyword overrides."""
        return dynamics_options(self.case, **overrides)

    def dynamic_model(self, faults: dict | None = None, options=None, positions: int = DYNAMICS_POSITIONS,
                      slices: int = DYNAMICS_SLICES):
        """Assemble the lumped-parameter model (48 DOF for the seed's two herringbone stages).

        Parameters
        ----------
        faults : dict, optional
            ``{stage number: [ToothFault, ...]}``; stages not named use the case's faults.
        options : DynamicsOptions, optional
            Default the case's ``[dynamics]``.
        positions, slices : int
            Resolution of the TVMS tables.
        """
        from geardyn.dynamics.build import build_model

        options = options or self.dynamics_options()
        faults = faults or {}
        inputs = [st.dynamics_input(faults.get(st.index), positions, slices, options) for st in self.stages]
        return build_model(inputs, options)

    def simulate(self, duration: float = 1.0, transient: float = 0.3, sample_rate: float = 20000.0,
                 faults: dict | None = None, options=None, method: str = "rk4", rtol: float = 1e-6,
                 progress: bool = False, model=None, modes_below: float | None = None, **kwargs):
        """Integrate the train's response and return a :class:`~geardyn.results.SimulationResult`.

        Parameters
        ----------
        duration : float
            Recorded time [s] (>= 1 s resolves the 4.17 Hz output-shaft lines).
        transient : float
            Discarded start-up time [s].
        sample_rate : float
            Output rate [Hz].
        faults : dict, optional
            ``{stage number: [ToothFault, ...]}``.
        options : DynamicsOptions, optional
        method : {"rk4", "dopri54", "scipy-rk45", "scipy-dop853", "scipy-lsoda"}
        rtol : float
            For the adaptive methods.
        progress : bool
            Progress bar on stderr.
        model : DynamicModel, optional
            A model already assembled with :meth:`dynamic_model`.
        modes_below : float, optional
            Integrate the modally reduced model with this cut-off [Hz] instead (fixed-step RK4,
            :mod:`geardyn.dynamics.reduced`).
        """
        from geardyn.dynamics.integrators import integrate
        from geardyn.results import SimulationResult

        model = model or self.dynamic_model(faults, options)
        if modes_below is not None:
            from geardyn.dynamics.reduced import integrate_reduced

            out = integrate_reduced(model, duration, sample_rate, modes_below, transient=transient, **kwargs)
        else:
            out = integrate(model, duration, sample_rate, transient=transient, method=method, rtol=rtol,
                            contact_loss=model.info["options"].contact_loss, progress=progress, **kwargs)
        return SimulationResult(model=model, time=out["time"], q=out["q"], delta=out["delta"], force=out["force"],
                                sample_rate=sample_rate, info={
                                    "method": out["method"], "dt_s": out["dt"], "steps": out["steps"],
                                    "wall_time_s": out["wall_time_s"], "case": self.case.title,
                                    "case_json": self.case.model_dump_json(),
                                    "transient_s": transient})
