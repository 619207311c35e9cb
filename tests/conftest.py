"""Shared fixtures: the seed's stages and simple spur pairs, built once per session."""

import warnings

import numpy as np
import pytest

from geardyn.errors import GeardynWarning
from geardyn.geometry import GearGeometry, PairGeometry, StageGeometry
from geardyn.materials import Material
from geardyn.train import Train

STEEL = Material(206e9, 0.3, 7850.0)


def spur_stage(z1, z2, module=2e-3, face_width=20e-3, bore=None, helix_deg=0.0, kind=None):
    """A standard-rack pair with a bore at 60 % of each root radius unless given."""
    def gear(z):
        g = GearGeometry(z, module, np.deg2rad(20), np.deg2rad(helix_deg), face_width, 1e-3)
        r_int = bore if bore is not None else 0.6 * g.root_radius
        return GearGeometry(z, module, np.deg2rad(20), np.deg2rad(helix_deg), face_width, r_int)
    kind = kind or ("spur" if helix_deg == 0 else "helical")
    return StageGeometry(kind, gear(z1), gear(z2), face_width)


@pytest.fixture(scope="session")
def paper_train():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GeardynWarning)  # the seed's thin pinion rim; tested on its own
        train = Train.from_case("paper")
        for stage in train.stages:
            stage.pair_model()
    return train


@pytest.fixture(autouse=True)
def _quiet_sainsot():
    """The seed pinion is outside Sainsot's fitted range; that warning has its own test."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=GeardynWarning)
        yield
