"""The mesh excitation (geardyn.dynamics.excitation) against NumPy's own evaluation."""

import numpy as np
import pytest

from geardyn.dynamics.excitation import table_series, transmission_error_series


def test_transmission_error_and_its_rate():
    # e(t) = e_m + sum_l e_l sin(l w t + phi_l) and its derivative, written out with NumPy here;
    # equal to round-off (1e-12 of the amplitude).
    t = np.linspace(0.0, 0.01, 997)
    amp, phase, w, mean = np.array([5e-6, 2e-6, 1e-6]), np.array([0.1, -0.7, 2.0]), 2 * np.pi * 750, 1e-6
    e, de = transmission_error_series(t, mean, amp, phase, w)
    l = np.arange(1, 4)[:, None]
    expected = mean + np.sum(amp[:, None] * np.sin(l * w * t + phase[:, None]), axis=0)
    rate = np.sum(amp[:, None] * l * w * np.cos(l * w * t + phase[:, None]), axis=0)
    np.testing.assert_allclose(e, expected, rtol=0, atol=1e-12 * amp.sum())
    np.testing.assert_allclose(de, rate, rtol=0, atol=1e-12 * (amp * l[:, 0] * w).sum())


def test_periodic_table_lookup_is_linear_interpolation():
    # The table spans one period of pinion angle; looked up at speed * t, it must equal np.interp
    # on the periodically extended table (exact up to round-off), including across the wrap.
    table = np.array([1.0, 3.0, 2.0, 5.0, 4.0])
    period, speed = 0.3, 7.0
    t = np.linspace(0.0, 3 * period / speed, 1001)
    angles = np.append(np.arange(table.size), table.size) * period / table.size
    expected = np.interp(np.mod(speed * t, period), angles, np.append(table, table[0]))
    np.testing.assert_allclose(table_series(t, table, speed, period), expected, rtol=1e-12)
    assert table_series(np.array([period / speed]), table, speed, period)[0] == pytest.approx(table[0], rel=1e-12)
