"""Amplitude spectra, peaks at mesh harmonics and sideband families."""

from __future__ import annotations

import numpy as np
from scipy.signal import find_peaks

__all__ = ["amplitude_spectrum", "largest_peaks", "line_amplitude", "sideband_amplitudes"]


def amplitude_spectrum(signal, sample_rate: float, window: str = "hann", detrend: bool = True):
    """Single-sided amplitude spectrum with amplitude-corrected windowing.

    A sine of amplitude ``A`` whose frequency falls on a bin gives a line of height ``A``
    (the window's coherent gain is divided out).

    Parameters
    ----------
    signal : ndarray, shape (N,)
        Samples [any unit].
    sample_rate : float  [Hz]
    window : {"hann", "rect"}
    detrend : bool
        Remove the mean first.

    Returns
    -------
    (frequency [Hz] shape (N//2 + 1,), amplitude [signal unit])
    """
    x = np.asarray(signal, dtype=float)
    if detrend:
        x = x - x.mean()
    n = x.size
    w = np.hanning(n + 1)[:-1] if window == "hann" else np.ones(n)   # periodic Hann
    spec = np.abs(np.fft.rfft(x * w)) / w.sum() * 2
    spec[0] /= 2
    if n % 2 == 0:
        spec[-1] /= 2
    return np.fft.rfftfreq(n, 1.0 / sample_rate), spec


def largest_peaks(frequency, amplitude, count: int = 3, f_min: float = 0.0):
    """The ``count`` largest local maxima above ``f_min`` [Hz], largest first: list of (f, A)."""
    f, a = np.asarray(frequency), np.asarray(amplitude)
    idx, _ = find_peaks(a)
    idx = idx[f[idx] > f_min]
    idx = idx[np.argsort(a[idx])[::-1][:count]]
    return [(float(f[i]), float(a[i])) for i in idx]


def line_amplitude(frequency, amplitude, f0: float, tolerance_bins: int = 1) -> float:
    """Largest amplitude within ``tolerance_bins`` of ``f0`` [signal unit]."""
    f = np.asarray(frequency)
    df = f[1] - f[0]
    sel = np.abs(f - f0) <= tolerance_bins * df + 1e-12
    return float(np.max(np.asarray(amplitude)[sel])) if sel.any() else 0.0


def sideband_amplitudes(frequency, amplitude, carrier: float, spacing: float, count: int = 3,
                        tolerance_bins: int = 1):
    """Amplitudes of the lower and upper sidebands ``carrier -+ k spacing``, k = 1..count.

    Returns
    -------
    (lower, upper) : ndarrays of shape (count,)
    """
    k = np.arange(1, count + 1)
    lower = np.array([line_amplitude(frequency, amplitude, carrier - i * spacing, tolerance_bins) for i in k])
    upper = np.array([line_amplitude(frequency, amplitude, carrier + i * spacing, tolerance_bins) for i in k])
    return lower, upper
