"""``[dynamics] mesh = "ltca"``: the loaded-contact mesh force in the time integration."""

import numpy as np
import pytest

from geardyn.contact import ToothErrors
from geardyn.errors import GeardynError
from geardyn.train import Train

RUN = {"duration": 0.4, "transient": 0.1}          # 0.4 s: 2.5 Hz bins, the 30 Hz pinion lines on bins


@pytest.fixture(scope="module")
def train():
    return Train.from_case("paper")


@pytest.fixture(scope="module")
def ltca_options(train):
    return train.dynamics_options(mesh="ltca", te_amplitudes=(), te_phases=())


def _line(signal, fs, f):
    spec = np.abs(np.fft.rfft((signal - signal.mean()) * np.hanning(signal.size))) * 2 / signal.size
    return spec[round(f * signal.size / fs)]


def test_unmodified_ltca_mesh_is_the_linear_mesh(train, ltca_options):
    # No modification, no error: every cell loads, the contact force is K(t) delta (the table is exact
    # on its linear segments), so the response is the linear model's with contact loss and no TE.
    # Bound 1e-4 relative: the slice coupling moves the stiffness by ~1e-5 (test_contact.py).
    lin = train.simulate(**RUN, options=train.dynamics_options(te_amplitudes=(), te_phases=(), contact_loss=True))
    lt = train.simulate(**RUN, options=ltca_options)
    assert np.max(np.abs(lt.delta - lin.delta)) < 1e-4 * np.max(np.abs(lin.delta))
    assert np.max(np.abs(lt.force - lin.force)) < 1e-4 * np.max(np.abs(lin.force))


def test_pitch_error_gives_shaft_sidebands(train, ltca_options):
    # A 10 um position error on pinion tooth 0 of stage 1: once per pinion turn (30 Hz) the mesh sees a
    # pulse, so the stage-1 DTE gains lines at f_m +- 30 Hz. Healthy, those bins hold only leakage;
    # with the error they must rise by more than 20x (found ~10^4).
    healthy = train.simulate(**RUN, options=ltca_options)
    stage = train.stage(1)
    pos = [0.0] * stage.geometry.pinion.teeth
    pos[0] = 10e-6
    stage.pinion_errors = ToothErrors(tooth_position=tuple(pos))
    try:
        faulty = train.simulate(**RUN, options=ltca_options)
    finally:
        stage.pinion_errors = None
    fs, fm, f1 = healthy.sample_rate, stage.mesh_frequency, stage.pinion_speed / (2 * np.pi)
    for f in (fm - f1, fm + f1):
        a_h = _line(healthy.delta[:, 0], fs, f)
        a_f = _line(faulty.delta[:, 0], fs, f)
        assert a_f > 20 * a_h
    # the shaft line itself: the pulse repeats every pinion turn (same 20x margin)
    assert _line(faulty.delta[:, 0], fs, f1) > 20 * _line(healthy.delta[:, 0], fs, f1)


def test_ltca_refuses_the_reduced_model(train, ltca_options):
    with pytest.raises(GeardynError) as err:
        train.simulate(duration=0.05, transient=0.0, options=ltca_options, modes_below=5000.0)
    assert err.value.parameter == "modes_below"
