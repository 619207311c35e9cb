"""Signal analysis against closed forms: integration, indicators, TSA, sidebands, readers."""

import json

import numpy as np
import pytest
from scipy.special import jv

from geardyn.analysis import indicators as ind
from geardyn.analysis.spectra import (
    amplitude_spectrum,
    find_sideband_spacing,
    line_amplitude,
    sideband_family,
    welch_psd,
)
from geardyn.analysis.spectral_integration import integrate_spectral
from geardyn.analysis.tsa import order_spectrum, time_synchronous_average
from geardyn.cli import main
from geardyn.io.measured import MeasuredDataError, read_signal

FS = 10000.0


@pytest.mark.parametrize("duration", [2.0, 1.3137])
def test_double_integration_recovers_displacement(duration):
    # A known displacement (three tones, an amplitude-modulated tone, an offset and noise in the
    # acceleration) differentiated analytically; the record need not hold whole periods. The
    # spectral double integration recovers every line's amplitude within 2 % (issue requirement)
    # over the taper-free part of the record.
    t = np.arange(int(duration * FS)) / FS
    tones = [(30.0, 5e-6, 0.3), (125.0, 2e-6, 1.0), (750.0, 0.5e-6, 2.0)]
    disp = sum(a * np.sin(2 * np.pi * f * t + p) for f, a, p in tones)
    acc = sum(-(2 * np.pi * f) ** 2 * a * np.sin(2 * np.pi * f * t + p) for f, a, p in tones)
    fc, fs_mod, a_c, m = 312.5, 12.5, 0.3e-6, 0.5
    wc, wm = 2 * np.pi * fc, 2 * np.pi * fs_mod
    disp = disp + a_c * (1 + m * np.cos(wm * t)) * np.sin(wc * t)
    # second derivative of a_c (1 + m cos wm t) sin wc t
    acc = acc + a_c * (-(wc**2 + m * (wc**2 + wm**2) * np.cos(wm * t)) * np.sin(wc * t)
                       - 2 * m * wm * wc * np.sin(wm * t) * np.cos(wc * t))
    # without noise the integration itself is exact to 1 % of the amplitude over the valid part
    # (the residual is the taper's leakage above the 15 Hz cut-off, largest for the short record)
    clean, report = integrate_spectral(acc + 0.05, FS, 2, cutoff=15.0)
    v = report["valid"]
    assert np.max(np.abs(clean[v] - disp[v])) < 0.01 * np.max(np.abs(disp))
    # with white noise in the acceleration (0.2 % of its RMS; integrated, it is real low-frequency
    # content of the displacement), every line's amplitude is still within 2 %
    rng = np.random.default_rng(0)
    acc = acc + 0.002 * np.std(acc) * rng.standard_normal(t.size) + 0.05
    rec, report = integrate_spectral(acc, FS, 2, cutoff=15.0)
    v = report["valid"]
    f, a_true = amplitude_spectrum(disp[v], FS)
    _, a_rec = amplitude_spectrum(rec[v], FS)
    for line in (30.0, 125.0, 750.0, fc):
        assert line_amplitude(f, a_rec, line) == pytest.approx(line_amplitude(f, a_true, line), rel=0.02)
    if duration == 2.0:   # whole periods: the fitted line is the offset alone
        assert report["removed_mean"] == pytest.approx(0.05, rel=0.01)
    assert report["warning"] is None
    _, low = integrate_spectral(acc, FS, 2, cutoff=1.0)
    assert "leakage" in low["warning"]


def test_kurtosis_closed_forms():
    t = np.arange(10000) / 10000
    assert ind.kurtosis(np.sin(2 * np.pi * 50 * t)) == pytest.approx(1.5, rel=1e-9)   # exact for whole periods
    # Gaussian noise: 3, with standard error sqrt(24 / N) = 0.0049 at N = 1e6; 5 standard errors
    x = np.random.default_rng(1).standard_normal(1_000_000)
    assert ind.kurtosis(x) == pytest.approx(3.0, abs=5 * np.sqrt(24 / x.size))
    # M6A and M8A of Gaussian noise: 15 and 105 (their estimators have wide tails: 3 % and 10 %)
    assert ind.m6a(x) == pytest.approx(15.0, rel=0.03)
    assert ind.m8a(x) == pytest.approx(105.0, rel=0.10)
    assert ind.crest_factor(np.sin(2 * np.pi * 50 * t)) == pytest.approx(np.sqrt(2), rel=1e-6)


def make_tsa(teeth=20, points=1024, extra=None):
    theta = np.arange(points) / points * 2 * np.pi
    x = 1.0 * np.sin(teeth * theta)
    if extra is not None:
        x = x + extra(theta)
    revs = 8
    sig = np.tile(x, revs)
    return time_synchronous_average(sig, points * 10.0, shaft_frequency=10.0, points=points, teeth=teeth), x


def test_fm0_er_and_the_decomposition():
    # Pure mesh sine: FM0 = peak-to-peak / amplitude = 2 (exact). A component at order 7 (neither a
    # shaft order 1-3 nor a mesh order +-1) of amplitude 0.1 is all of the difference signal, the
    # mesh sine and the first-order sideband (order 21, amplitude 0.2) the regular meshing signal:
    # ER = 0.1 / sqrt(1 + 0.2^2) (exact).
    tsa, x = make_tsa()
    assert tsa.revolutions == 8
    assert ind.fm0(tsa.signal, tsa.mesh_harmonic_amplitudes()) == pytest.approx(2.0, rel=1e-9)
    tsa, x = make_tsa(extra=lambda th: 0.1 * np.sin(7 * th) + 0.3 * np.sin(2 * th) + 0.2 * np.cos(21 * th))
    np.testing.assert_allclose(tsa.signal, x, atol=1e-12)
    assert ind.energy_ratio(tsa.difference, tsa.regular_meshing) == pytest.approx(0.1 / np.sqrt(1.04), rel=1e-9)
    np.testing.assert_allclose(tsa.regular + tsa.difference, tsa.signal - tsa.signal.mean(), atol=1e-12)
    # the residual keeps the first-order sideband (order 21), the difference does not
    assert np.max(np.abs(tsa.residual - (0.1 * np.sin(7 * th(1024)) + 0.2 * np.cos(21 * th(1024))))) < 1e-12


def th(points):
    return np.arange(points) / points * 2 * np.pi


def test_fm4_of_a_localised_fault():
    # A healthy difference signal (Gaussian) has FM4 ~ 3; one tooth's impulse makes it large.
    rng = np.random.default_rng(2)
    noise = 0.01 * rng.standard_normal(1024)
    tsa, _ = make_tsa(extra=lambda t: np.tile(noise, 1)[: t.size])
    healthy = ind.fm4(tsa.difference)
    tsa_f, _ = make_tsa(extra=lambda t: noise + 0.5 * np.exp(-((t - 2.0) / 0.01) ** 2))
    assert healthy == pytest.approx(3.0, abs=0.5)       # 1024 samples: standard error 0.15
    assert ind.fm4(tsa_f.difference) > 10


def test_na4_ensemble_and_baseline():
    r = np.random.default_rng(3).standard_normal(4096)
    k = ind.kurtosis(r)
    assert ind.na4(r) == pytest.approx(k, rel=1e-12)                      # no ensemble: kurtosis
    assert ind.na4(r, [r.copy(), r.copy()]) == pytest.approx(k, rel=1e-12)
    # an ensemble whose variance is half of this run's: mean variance 3/4 -> NA4 = k / (3/4)^2
    assert ind.na4(r, [r / np.sqrt(2)]) == pytest.approx(k / 0.75**2, rel=1e-9)
    assert ind.na4_star(r, np.var(r)) == pytest.approx(k, rel=1e-12)
    assert ind.na4_star(r, np.var(r) / 2) == pytest.approx(4 * k, rel=1e-12)


def test_sideband_energy_ratio_by_hand():
    # Carrier 1.0 with sidebands 0.1, 0.05, 0.02 on each side: SER = 2 (0.17) / 1 = 0.34 (exact
    # for lines on bins with the amplitude-corrected Hann window).
    t = np.arange(int(FS)) / FS
    x = np.cos(2 * np.pi * 750 * t)
    for k, amp in enumerate((0.1, 0.05, 0.02), start=1):
        x += amp * (np.cos(2 * np.pi * (750 - 30 * k) * t) + np.cos(2 * np.pi * (750 + 30 * k) * t))
    f, a = amplitude_spectrum(x, FS)
    fam = sideband_family(f, a, 750.0, 30.0)
    assert fam["ser"] == pytest.approx(0.34, rel=1e-9)
    assert ind.sideband_energy_ratio(1.0, [0.1, 0.05, 0.02] * 2) == pytest.approx(0.34)
    assert fam["count"] == 3


@pytest.mark.parametrize("use_tach", [False, True])
def test_tsa_converges_as_one_over_sqrt_n(use_tach):
    # Synchronous signal plus white noise sigma: the TSA error has RMS sigma / sqrt(N) (the RMS of
    # 1024 points is itself estimated to ~2 %, hence 10 %). With a tachometer the revolution starts
    # fall between samples and the interpolation averages neighbouring noise samples, which lowers
    # the level by up to sqrt(2); the 1 / sqrt(N) rate is what both must show.
    points, f_shaft, sigma = 1024, 10.0, 0.5
    fs = points * f_shaft
    rng = np.random.default_rng(4)
    sync = lambda th_: np.sin(25 * th_) + 0.3 * np.sin(50 * th_ + 1)
    errors = {}
    for n in (16, 64, 256):
        t = np.arange(n * points) / fs
        x = sync(2 * np.pi * f_shaft * t) + sigma * rng.standard_normal(t.size)
        kwargs = {"shaft_frequency": f_shaft}
        if use_tach:   # a once-per-revolution sine: it rises through zero at each revolution start
            kwargs = {"tach": np.sin(2 * np.pi * f_shaft * t)}
        tsa = time_synchronous_average(x, fs, points=points, **kwargs)
        errors[n] = np.sqrt(np.mean((tsa.signal - sync(th(points))) ** 2))
        if not use_tach:
            assert errors[n] == pytest.approx(sigma / np.sqrt(tsa.revolutions), rel=0.1)
    assert errors[16] / errors[64] == pytest.approx(2.0, rel=0.1)
    assert errors[64] / errors[256] == pytest.approx(2.0, rel=0.1)


def test_am_and_pm_sidebands():
    # AM: (1 + m cos w_s t) cos w_c t has lines m/2 at f_c +- f_s. PM: cos(w_c t + beta sin w_s t)
    # has lines J_k(beta) at f_c +- k f_s. Spacing found exactly among candidates; amplitudes 2 %.
    t = np.arange(int(2 * FS)) / FS
    fc, fsb = 750.0, 30.0
    am = (1 + 0.4 * np.cos(2 * np.pi * fsb * t)) * np.cos(2 * np.pi * fc * t)
    f, a = amplitude_spectrum(am, FS)
    assert find_sideband_spacing(f, a, fc, [10.0, 12.5, 30.0, 37.0]) == 30.0
    fam = sideband_family(f, a, fc, fsb, 3)
    assert fam["count"] == 1 and fam["spacing_Hz"] == 30.0
    assert fam["amplitudes"][0] == pytest.approx([0.2, 0.2], rel=0.02)
    beta = 0.8
    pm = np.cos(2 * np.pi * fc * t + beta * np.sin(2 * np.pi * fsb * t))
    f, a = amplitude_spectrum(pm, FS)
    assert find_sideband_spacing(f, a, fc, [10.0, 12.5, 30.0, 37.0]) == 30.0
    fam = sideband_family(f, a, fc, fsb, 4)
    for k in range(1, 4):
        assert fam["amplitudes"][k - 1] == pytest.approx([abs(jv(k, beta))] * 2, rel=0.02)
    assert line_amplitude(f, a, fc) == pytest.approx(jv(0, beta), rel=0.02)


def test_welch_psd_integrates_to_the_variance():
    x = np.random.default_rng(5).standard_normal(200000) * 0.3
    f, p = welch_psd(x, FS)
    assert np.trapezoid(p, f) == pytest.approx(0.09, rel=0.03)   # estimator spread ~1 % at this length


def test_order_spectrum():
    t = np.arange(int(4 * FS)) / FS
    x = np.sin(2 * np.pi * 25 * 30 * t)       # order 25 of a 30 Hz shaft
    o, a = order_spectrum(x, FS, shaft_frequency=30.0)
    assert o[np.argmax(a)] == pytest.approx(25.0, abs=o[1])


def write_all_formats(tmp_path, x, fs):
    import pandas as pd
    import xarray as xr
    from nptdms import ChannelObject, TdmsWriter
    from scipy.io import wavfile

    t = np.arange(x.size) / fs
    paths = {}
    paths["csv"] = tmp_path / "a.csv"
    pd.DataFrame({"time": t, "acc [m/s^2]": x, "other": -x}).to_csv(paths["csv"], index=False)
    paths["wav"] = tmp_path / "a.wav"
    wavfile.write(paths["wav"], int(fs), np.stack([x, -x], axis=1).astype(np.float32))
    paths["npy"] = tmp_path / "a.npy"
    np.save(paths["npy"], x)
    paths["npz"] = tmp_path / "a.npz"
    np.savez(paths["npz"], acc=x, fs=fs)
    paths["nc"] = tmp_path / "a.nc"
    xr.Dataset({"acc": ("time", x, {"units": "m/s^2"})}, coords={"time": t}).to_netcdf(paths["nc"])
    paths["tdms"] = tmp_path / "a.tdms"
    with TdmsWriter(paths["tdms"]) as w:
        w.write_segment([ChannelObject("g", "acc", x, properties={"wf_increment": 1 / fs, "unit_string": "m/s^2"})])
    return paths


def test_readers_round_trip(tmp_path):
    fs = 5000.0
    x = np.sin(2 * np.pi * 50 * np.arange(2000) / fs)
    paths = write_all_formats(tmp_path, x, fs)
    for fmt, path in paths.items():
        rec = read_signal(path, channel="acc" if fmt in ("npz", "nc", "tdms") else None,
                          sample_rate=fs if fmt == "npy" else None)
        tol = 1e-7 if fmt == "wav" else 1e-12                   # WAV stores float32
        np.testing.assert_allclose(rec.samples, x, atol=tol, err_msg=fmt)
        assert rec.sample_rate == pytest.approx(fs, rel=1e-9), fmt
    assert read_signal(paths["csv"], "other").samples[5] == pytest.approx(-x[5])
    assert read_signal(paths["wav"], 1).samples[5] == pytest.approx(-x[5], abs=1e-7)
    assert read_signal(paths["csv"], unit="g").samples[5] == pytest.approx(9.80665 * x[5])
    with pytest.raises(MeasuredDataError, match="no sample rate"):
        read_signal(paths["npy"])
    with pytest.raises(MeasuredDataError, match="no channel named 'nope'"):
        read_signal(paths["csv"], "nope")
    bad = tmp_path / "bad.wav"
    bad.write_bytes(b"not a wav")
    with pytest.raises(MeasuredDataError, match="not a readable WAV"):
        read_signal(bad)


def synthetic_faulty(tmp_path, impulse=2.0):
    import pandas as pd

    t = np.arange(2 * 20000) / 20000
    x = np.sin(2 * np.pi * 750 * t) * (1 + 0.2 * np.cos(2 * np.pi * 30 * t)) + 0.3 * np.sin(2 * np.pi * 1500 * t)
    x += impulse * np.exp(-(((t * 30) % 1) - 0.3) ** 2 / (2 * 0.004**2)) * np.sin(2 * np.pi * 3000 * t)
    x += 0.05 * np.random.default_rng(6).standard_normal(t.size)
    path = tmp_path / f"sig{impulse}.csv"
    pd.DataFrame({"time": t, "acc": x}).to_csv(path, index=False)
    return path


def test_analyze_cli_json(tmp_path, capsys):
    faulty, healthy = synthetic_faulty(tmp_path), synthetic_faulty(tmp_path, 0.0)
    assert main(["analyze", str(faulty), "--rpm", "1800", "--teeth", "25", "--baseline", str(healthy),
                 "--json", "--plot", str(tmp_path / "a.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("rms", "peak_to_peak", "crest_factor", "kurtosis", "fm0", "fm4", "m6a", "m8a", "na4", "nb4",
                "er", "ser", "na4_star"):
        assert key in out["indicators"]
    assert out["indicators"]["fm4"] > 10 and out["indicators"]["na4_star"] > out["indicators"]["na4"]
    first = out["sidebands"][0]
    assert {"harmonic_Hz", "spacing_Hz", "count", "amplitudes", "ser"} <= set(first)
    # the speed is measured from the record (exactly 1800 rpm here): 0.05 % is the tolerance
    assert first["harmonic_Hz"] == pytest.approx(750.0, rel=5e-4) and first["count"] >= 1
    assert first["spacing_Hz"] == pytest.approx(30.0, rel=5e-4)
    assert (tmp_path / "a.png").stat().st_size > 0
    assert main(["analyze", str(faulty), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["indicators"]["fm4"] is None and "shaft speed" in out["reasons"]["fm4"]


@pytest.mark.parametrize("args, message", [
    (["no-such-file.csv"], "no such file"),
    (["{faulty}", "--channel", "zz"], "no channel named 'zz'"),
    (["{faulty}", "--rpm", "1800", "--teeth", "25", "--fs", "1000"], "too low for the mesh frequency"),
    (["{faulty}", "--rpm", "1800"], "--rpm and --teeth go together"),
])
def test_analyze_cli_errors(tmp_path, capsys, args, message):
    faulty = synthetic_faulty(tmp_path)
    assert main(["analyze", *[a.format(faulty=faulty) for a in args]]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_compare_table(tmp_path, capsys):
    # A "simulation" and "measurements" whose displacement is known: the measured accelerations,
    # integrated twice, give the model's maximum displacement back (error < 2 %), and a measurement
    # 10 % larger shows +-10 % (the seed's error convention, relative to the measurement).
    import pandas as pd
    import xarray as xr

    fs = 20000.0
    t = np.arange(int(fs)) / fs
    disp = 2e-6 * np.sin(2 * np.pi * 312.5 * t) + 0.5e-6 * np.sin(2 * np.pi * 625 * t)
    acc = -(2 * np.pi * 312.5) ** 2 * 2e-6 * np.sin(2 * np.pi * 312.5 * t) - \
        (2 * np.pi * 625) ** 2 * 0.5e-6 * np.sin(2 * np.pi * 625 * t)
    sim = tmp_path / "sim.nc"
    xr.Dataset({"displacement": (("time", "dof"), disp[:, None])},
               coords={"time": t, "dof": ["stage2.gear.L.y"]}).to_netcdf(sim)
    m1, m2 = tmp_path / "same.csv", tmp_path / "larger.csv"
    pd.DataFrame({"time": t, "acc": acc}).to_csv(m1, index=False)
    pd.DataFrame({"time": t, "acc": 1.1 * acc}).to_csv(m2, index=False)
    assert main(["compare", str(sim), str(m1), str(m2), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert abs(rows[0]["error_percent"]) < 2
    assert rows[1]["error_percent"] == pytest.approx(-100 / 11, abs=2)
