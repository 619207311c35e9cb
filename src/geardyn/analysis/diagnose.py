"""One call that diagnoses a signal: indicators, mesh harmonics, sideband families, displacement.

Used by ``geardyn analyze`` and ``geardyn compare``; every result is a plain dict with unit
suffixes in the keys. An indicator the input cannot give is ``None`` with the reason beside it.
"""

from __future__ import annotations

import numpy as np

from geardyn.analysis import indicators as ind
from geardyn.analysis.spectral_integration import integrate_spectral, minimum_cutoff
from geardyn.analysis.spectra import amplitude_spectrum, mesh_harmonics, sideband_family
from geardyn.analysis.tsa import time_synchronous_average

__all__ = ["diagnose", "to_displacement", "response_quantity", "comparison_table", "QUANTITIES"]

QUANTITIES = ("max_displacement", "peak_to_peak", "rms", "sideband")


def default_cutoff(duration: float, shaft_frequency: float | None) -> float:
    """Half the shaft frequency, but never below the record's :func:`minimum_cutoff` [Hz]."""
    low = minimum_cutoff(duration)
    return max(0.5 * shaft_frequency, low) if shaft_frequency else max(2.0, low)


def to_displacement(x, sample_rate: float, kind: str, cutoff: float | None = None,
                    shaft_frequency: float | None = None):
    """Convert acceleration or velocity to displacement (spectral integration); pass displacement through.

    The integrated signal is trimmed to its taper-free part. ``cutoff`` defaults to
    :func:`default_cutoff`.

    Returns (displacement [m], integration report or ``None``).
    """
    x = np.asarray(x, dtype=float)
    if kind == "displacement":
        return x - x.mean(), None
    if kind not in ("acceleration", "velocity"):
        raise ValueError(f"input kind {kind!r}: allowed acceleration, velocity, displacement")
    cutoff = cutoff or default_cutoff(x.size / sample_rate, shaft_frequency)
    y, report = integrate_spectral(x, sample_rate, 2 if kind == "acceleration" else 1, cutoff)
    valid = report.pop("valid")
    return y[valid], report


def diagnose(x, sample_rate: float, kind: str = "acceleration", shaft_frequency: float | None = None,
             teeth: int | None = None, harmonics: int = 3, sideband_orders: int = 6,
             baseline_residual_variance: float | None = None, cutoff: float | None = None) -> dict:
    """Condition indicators, mesh harmonics and sideband families of one signal.

    Parameters
    ----------
    x : ndarray
        Samples in SI units of ``kind``.
    sample_rate : float  [Hz]
    kind : {"acceleration", "velocity", "displacement"}
    shaft_frequency : float, optional
        Speed of the shaft carrying the gear of interest [Hz].
    teeth : int, optional
        Its number of teeth (mesh frequency ``z f_shaft``).
    harmonics : int
        Mesh harmonics examined.
    sideband_orders : int
        Sideband orders examined per harmonic (spacing = the shaft frequency).
    baseline_residual_variance : float, optional
        Variance of a healthy residual signal, for NA4*.
    cutoff : float, optional
        High-pass cut-off of the integration to displacement [Hz] (default :func:`default_cutoff`).

    Returns
    -------
    dict with ``indicators``, ``reasons`` (why an indicator is ``None``), ``mesh_harmonics``,
    ``sidebands`` (one entry per harmonic found), ``displacement`` and ``integration``.
    """
    x = np.asarray(x, dtype=float)
    values, reasons = {}, {}
    for name, func in (("rms", ind.rms), ("peak_to_peak", ind.peak_to_peak), ("crest_factor", ind.crest_factor),
                       ("kurtosis", ind.kurtosis)):
        values[name] = func(x - x.mean()) if name != "peak_to_peak" else func(x)
    tsa_names = ("fm0", "fm4", "m6a", "m8a", "na4", "na4_star", "nb4", "er", "ser")
    f, a = amplitude_spectrum(x, sample_rate)
    harm, sides = [], []
    if shaft_frequency is None or teeth is None:
        for name in tsa_names:
            values[name], reasons[name] = None, "needs the shaft speed and the number of teeth (--rpm, --teeth)"
    else:
        fm = teeth * shaft_frequency
        harm = [{"harmonic": h, "frequency_Hz": fh, "amplitude": amp}
                for h, fh, amp in mesh_harmonics(f, a, fm, harmonics)]
        for h in harm:
            fam = sideband_family(f, a, h["frequency_Hz"], shaft_frequency, sideband_orders)
            if h["amplitude"] > 10 * fam["noise_floor"]:
                sides.append(fam)
        duration = x.size / sample_rate
        if duration * shaft_frequency < 2:
            for name in tsa_names:
                values[name], reasons[name] = None, "the record holds fewer than two shaft revolutions"
        else:
            tsa = time_synchronous_average(x, sample_rate, shaft_frequency=shaft_frequency, teeth=teeth)
            d, r = tsa.difference, tsa.residual
            values["fm0"] = ind.fm0(tsa.signal, tsa.mesh_harmonic_amplitudes())
            values["fm4"], values["m6a"], values["m8a"] = ind.fm4(d), ind.m6a(d), ind.m8a(d)
            values["na4"] = ind.na4(r)
            reasons["na4"] = "no run ensemble: the variance of this run (NA4 = residual kurtosis)"
            if baseline_residual_variance:
                values["na4_star"] = ind.na4_star(r, baseline_residual_variance)
            else:
                values["na4_star"], reasons["na4_star"] = None, "needs a healthy baseline (--baseline FILE)"
            spec = np.fft.rfft(tsa.signal)
            orders = np.arange(spec.size)
            band = np.abs(orders - teeth) <= max(1, teeth // 2)
            values["nb4"] = ind.nb4(np.fft.irfft(np.where(band, spec, 0), n=tsa.signal.size))
            values["er"] = ind.energy_ratio(d, tsa.regular_meshing)
            values["ser"] = sides[0]["ser"] if sides else None
            if not sides:
                reasons["ser"] = "no mesh harmonic above the noise floor"
    disp, report = to_displacement(x, sample_rate, kind, cutoff, shaft_frequency)
    return {
        "indicators": values,
        "reasons": reasons,
        "mesh_harmonics": harm,
        "sidebands": sides,
        "displacement": {"max_um": float(np.abs(disp).max() * 1e6), "peak_to_peak_um": float(np.ptp(disp) * 1e6),
                         "rms_um": float(np.sqrt(np.mean(disp**2)) * 1e6)},
        "integration": report,
        "sample_rate_Hz": float(sample_rate),
        "duration_s": float(x.size / sample_rate),
    }


def response_quantity(displacement, sample_rate: float, quantity: str, shaft_frequency: float | None = None,
                      mesh_frequency: float | None = None) -> float:
    """One of :data:`QUANTITIES` of a displacement signal [m].

    ``max_displacement``: largest ``|x - mean|``; ``peak_to_peak``; ``rms`` of ``x - mean``;
    ``sideband``: mean amplitude of the first-order sidebands ``f_m -+ f_shaft``.
    """
    x = np.asarray(displacement, dtype=float)
    x = x - x.mean()
    if quantity == "max_displacement":
        return float(np.abs(x).max())
    if quantity == "peak_to_peak":
        return float(np.ptp(x))
    if quantity == "rms":
        return float(np.sqrt(np.mean(x**2)))
    if quantity == "sideband":
        if shaft_frequency is None or mesh_frequency is None:
            raise ValueError("the sideband quantity needs the shaft and mesh frequencies")
        f, a = amplitude_spectrum(x, sample_rate)
        fam = sideband_family(f, a, mesh_frequency, shaft_frequency, 1)
        return float(np.mean(fam["amplitudes"][0]))
    raise ValueError(f"quantity {quantity!r}: allowed {', '.join(QUANTITIES)}")


def comparison_table(labels, model_values, measured_values) -> list[dict]:
    """The seed's Table 9 analog: model, measurement and error ``(model - measured) / measured`` [%]."""
    rows = []
    for label, m, e in zip(labels, model_values, measured_values):
        rows.append({"label": label, "model": float(m), "measured": float(e),
                     "error_percent": float((m - e) / e * 100) if e != 0 else None})
    return rows
