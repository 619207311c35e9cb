"""``geardyn analyze`` and ``geardyn compare``: diagnosis of a signal, and model against measurement."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from geardyn.cli._common import print_json, write_figure
from geardyn.errors import GeardynError


def _measured_options(q) -> None:
    q.add_argument("--channel", help="channel / column / variable (name or index); NetCDF: VARIABLE:LABEL")
    q.add_argument("--fs", type=float, help="sample rate [Hz] when the file has none (or to override it)")
    q.add_argument("--input", choices=["acceleration", "velocity", "displacement"], default="acceleration",
                   help="what the measured signal is (acceleration)")
    q.add_argument("--unit", help="unit of the samples: m/s^2, g, mm/s^2, m/s, mm/s, um/s, m, mm, um")
    q.add_argument("--rpm", type=float, help="speed of the shaft of the gear of interest [rpm]")
    q.add_argument("--teeth", type=int, help="teeth of that gear (mesh frequency = teeth x rpm / 60)")


def add_parser(sub) -> None:
    pa = sub.add_parser("analyze", help="condition indicators, mesh harmonics and sidebands of a signal")
    pa.add_argument("file", help="CSV, WAV, .npy/.npz, NetCDF or TDMS file")
    _measured_options(pa)
    pa.add_argument("--baseline", metavar="FILE", help="a healthy record, for NA4*")
    pa.add_argument("--json", action="store_true", help="print JSON")
    pa.add_argument("--plot", metavar="FILE.png", help="signal, spectrum with harmonics and sidebands, TSA")
    pa.set_defaults(func=run_analyze)

    pc = sub.add_parser("compare", help="model against measurement (the reference study's Table 9 analog)")
    pc.add_argument("sim", help="simulated NetCDF from geardyn simulate (or a comma-separated list, one per "
                    "measured file)")
    pc.add_argument("measured", nargs="+", help="measured files, one per case")
    pc.add_argument("--signal", default="displacement:stage2.gear.L.y",
                    help="simulated signal as VARIABLE:LABEL (displacement:stage2.gear.L.y)")
    _measured_options(pc)
    pc.add_argument("--quantity", choices=["max_displacement", "peak_to_peak", "rms", "sideband"],
                    default="max_displacement", help="compared quantity (max_displacement)")
    pc.add_argument("--labels", help="comma-separated row labels (default: file names)")
    pc.add_argument("--cutoff", type=float, help="high-pass cut-off of the integration [Hz] (half the shaft speed)")
    pc.add_argument("--json", action="store_true", help="print JSON")
    pc.set_defaults(func=run_compare)


def _speeds(args):
    if (args.rpm is None) != (args.teeth is None):
        raise GeardynError("--rpm and --teeth go together (shaft speed and teeth of the gear of interest)")
    if args.rpm is None:
        return None, None
    if not args.rpm > 0 or not args.teeth >= 1:
        raise GeardynError("--rpm must be > 0 and --teeth >= 1")
    return args.rpm / 60.0, args.teeth


def run_analyze(args) -> int:
    from geardyn.analysis.diagnose import diagnose
    from geardyn.analysis.tsa import time_synchronous_average
    from geardyn.io.measured import read_signal

    rec = read_signal(args.file, args.channel, args.fs, args.unit)
    f_shaft, teeth = _speeds(args)
    if f_shaft is not None and rec.sample_rate < 2.5 * teeth * f_shaft:
        raise GeardynError(f"{rec.source}: sample rate {rec.sample_rate:g} Hz is too low for the mesh frequency "
                           f"{teeth * f_shaft:g} Hz (at least {2.5 * teeth * f_shaft:g} Hz)")
    baseline = None
    if args.baseline:
        if f_shaft is None:
            raise GeardynError("--baseline needs --rpm and --teeth")
        base = read_signal(args.baseline, args.channel, args.fs, args.unit)
        baseline = float(np.var(time_synchronous_average(base.samples, base.sample_rate, shaft_frequency=f_shaft,
                                                           teeth=teeth).residual))
    out = diagnose(rec.samples, rec.sample_rate, args.input, f_shaft, teeth, baseline_residual_variance=baseline)
    out["file"], out["channel"] = rec.source, rec.channel
    if args.plot:
        from geardyn.plotting import plot_analysis

        write_figure(plot_analysis(rec, out, f_shaft, teeth), args.plot)
    if args.json:
        print_json(out)
        return 0
    print(f"{rec.source} [{rec.channel}]: {out['duration_s']:.3f} s at {rec.sample_rate:g} Hz ({args.input})")
    for name, value in out["indicators"].items():
        text = f"{value:.4g}" if value is not None else f"- ({out['reasons'].get(name, '')})"
        print(f"  {name:13s} {text}")
    for h in out["mesh_harmonics"]:
        print(f"  mesh harmonic {h['harmonic']}: {h['frequency_Hz']:.2f} Hz, amplitude {h['amplitude']:.4g}")
    for fam in out["sidebands"]:
        ser = "-" if fam["ser"] is None else f"{fam['ser']:.4g}"
        print(f"  sidebands around {fam['harmonic_Hz']:.2f} Hz: spacing {fam['spacing_Hz']:.3f} Hz, "
              f"{fam['count']} orders above the floor, SER {ser}")
    if out["integration"]:
        rep = out["integration"]
        print(f"  displacement: max {out['displacement']['max_um']:.4g} µm, peak-to-peak "
              f"{out['displacement']['peak_to_peak_um']:.4g} µm (cut-off {rep['cutoff_Hz']:g} Hz removed "
              f"{rep['removed_energy_fraction']:.2%} of the energy; valid {rep['valid_interval_s'][0]:.3g}-"
              f"{rep['valid_interval_s'][1]:.3g} s)")
        if rep["warning"]:
            import warnings

            from geardyn.errors import GeardynWarning

            warnings.warn(rep["warning"], GeardynWarning, stacklevel=1)
    return 0


def run_compare(args) -> int:
    from geardyn.analysis.diagnose import comparison_table, response_quantity, to_displacement
    from geardyn.io.measured import read_signal

    sims = args.sim.split(",")
    if len(sims) not in (1, len(args.measured)):
        raise GeardynError(f"{len(sims)} simulated files for {len(args.measured)} measured ones: give one, or "
                           "one each")
    f_shaft, teeth = _speeds(args)
    fm = None if f_shaft is None else f_shaft * teeth
    if args.quantity == "sideband" and fm is None:
        raise GeardynError("--quantity sideband needs --rpm and --teeth")
    labels = args.labels.split(",") if args.labels else [Path(m).stem for m in args.measured]
    if len(labels) != len(args.measured):
        raise GeardynError("--labels needs one label per measured file")
    model, measured = [], []
    for i, path in enumerate(args.measured):
        sim = read_signal(sims[i if len(sims) > 1 else 0], args.signal)
        model.append(response_quantity(sim.samples, sim.sample_rate, args.quantity, f_shaft, fm))
        rec = read_signal(path, args.channel, args.fs, args.unit)
        disp, _ = to_displacement(rec.samples, rec.sample_rate, args.input, args.cutoff, f_shaft)
        measured.append(response_quantity(disp, rec.sample_rate, args.quantity, f_shaft, fm))
    rows = comparison_table(labels, np.array(model) * 1e6, np.array(measured) * 1e6)
    if args.json:
        print_json({"quantity": args.quantity, "unit": "um", "rows": rows})
        return 0
    print(f"Model against measurement ({args.quantity}, µm; the reference study's Table 9 analog)")
    print(f"{'case':>16} {'model':>10} {'measured':>10} {'error %':>9}")
    for r in rows:
        err = "-" if r["error_percent"] is None else f"{r['error_percent']:.1f}"
        print(f"{r['label']:>16} {r['model']:10.4g} {r['measured']:10.4g} {err:>9}")
    return 0
