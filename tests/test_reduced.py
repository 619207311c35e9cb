"""The modally reduced model (geardyn.dynamics.reduced) against the full model."""

import numpy as np

from geardyn.dynamics.integrators import integrate
from geardyn.dynamics.reduced import integrate_reduced


def test_reduced_model_matches_full(paper, healthy_model):
    # Modal truncation at 20 kHz with static correction: the DTE within 1e-3 of the full model's
    # peak-to-peak (issue requirement); keeping every mode reproduces the full model to round-off.
    full = integrate(healthy_model, 0.1, 20000.0, transient=0.05)
    ptp = np.ptp(full.delta, axis=0)
    red = integrate_reduced(healthy_model, 0.1, 20000.0, 20e3, transient=0.05)
    assert red.modes_kept < healthy_model.n_dof and red.dt > 2 * full.dt
    assert np.all(np.max(np.abs(red.delta - full.delta), axis=0) < 1e-3 * ptp)
    everything = integrate_reduced(healthy_model, 0.1, 20000.0, 1e9, transient=0.05, dt=full.dt)
    np.testing.assert_allclose(everything.delta, full.delta, rtol=0, atol=1e-9 * ptp.max())
