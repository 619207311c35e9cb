"""Helpers shared by the dynamics tests."""

import dataclasses

import numpy as np


def conservative(model, constant_stiffness=True):
    """The model with every damper, load, excitation and stiffness variation removed."""
    meshes = tuple(dataclasses.replace(m, damping=0.0, te_amplitudes=np.zeros(1), te_phases=np.zeros(1),
                                       stiffness_table=np.full(4, m.mean_stiffness) if constant_stiffness
                                       else m.stiffness_table) for m in model.meshes)
    bodies = tuple(dataclasses.replace(b, support_damping=0.0, tilt_damping=0.0) for b in model.bodies)
    springs = tuple(dataclasses.replace(s, damping=np.zeros(6)) for s in model.springs)
    return dataclasses.replace(model, meshes=meshes, bodies=bodies, springs=springs,
                               torque=np.zeros(model.n_dof), load_damping=np.zeros(model.n_dof))
