"""The ``geardyn`` command line: parse, call the library, print.

Every error a user can cause ends with one message on stderr and exit code 2, never a traceback.
``docs/cli.md`` is the reference.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from geardyn.errors import GeardynError
from geardyn.faults import COUPLING_CASES
from geardyn.io.results import json_default, write_atomic as _write_atomic

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse already exits 2; keep its message short
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"geardyn: error: {message}\n")


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"geardyn: warning: {message}", file=sys.stderr)


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1 (got {text})")
    return value


def _float_list(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers (got {text!r})") from None
    if not values:
        raise argparse.ArgumentTypeError("expected at least one number")
    return values


def _print_json(obj):
    print(json.dumps(obj, indent=2, default=json_default))


def _stage(train, number: int):
    """Stage ``number`` (1-based) of ``train``, or a user error naming the stages that exist."""
    try:
        return train.stage(number)
    except IndexError as err:
        raise GeardynError(str(err)) from None


def _select_stages(train, number):
    return train.stages if number is None else [_stage(train, number)]


# --- geardyn stiffness --------------------------------------------------------------------------
def _cmd_stiffness(args) -> int:
    from geardyn.studies import fault_reductions, groove_width_study, iso_comparison
    from geardyn.train import Train

    train = Train.from_case(args.case)
    stages = _select_stages(train, args.stage)

    if args.groove_widths is not None:
        out = []
        for stage in stages:
            if stage.geometry.kind != "herringbone":
                raise GeardynError(f"--groove-widths needs a herringbone stage; stage {stage.index} is {stage.geometry.kind}")
            rows = groove_width_study(stage, args.groove_widths, slices=args.slices,
                                      positions=args.positions, hertz=args.hertz)
            out.append({"stage": stage.name, "rows": rows})
        if args.json:
            _print_json(out if args.stage is None else out[0])
            return 0
        for block in out:
            print(f"Relief-groove width study (seed Table 1 analog), {block['stage']}, total face width fixed")
            print(f"{'L_t [mm]':>9} {'mean [1e9 N/m]':>15} {'fluct. [%]':>11} {'seed mean':>10} {'seed fluct.':>12}")
            for r in block["rows"]:
                sm = "" if r["seed_mean_N_per_m"] is None else f"{r['seed_mean_N_per_m'] / 1e9:.2f}"
                sf = "" if r["seed_fluctuation_percent"] is None else f"{r['seed_fluctuation_percent']:.1f}"
                print(f"{r['groove_width_mm']:9.1f} {r['mean_N_per_m'] / 1e9:15.4f} "
                      f"{r['fluctuation_percent']:11.2f} {sm:>10} {sf:>12}")
            print("The seed's values rise with the groove width; with the blank width fixed the toothed\n"
                  "width falls, so geardyn's fall (docs/theory.md explains why the seed's are not reproducible).")
        return 0

    results, summaries = [], []
    for stage in stages:
        faults = _cli_faults(args, stage)
        member = faults[0].member if faults else args.faulty_gear
        periods = stage.revolution_periods[member] if (args.revolution or (faults and args.plot)) else 1
        k = stage.mesh_stiffness(slices=args.slices, positions=args.positions, periods=periods,
                                 hertz=args.hertz, faults=faults)
        summary = k.summary()
        if faults:
            summary["faults"] = [f.describe() for f in faults]
            summary.update(fault_reductions(stage, faults, positions=args.positions, slices=args.slices,
                                            hertz=args.hertz))
        if args.iso:
            summary.update(iso_comparison(stage, k if not faults else stage.mesh_stiffness(
                slices=args.slices, positions=args.positions, hertz=args.hertz, faults=())))
        results.append((stage, k, faults))
        summaries.append(summary)

    if args.csv:
        if len(results) > 1:
            raise GeardynError("--csv writes one stage: add --stage N")
        _write_atomic(Path(args.csv), lambda p: results[0][1].to_dataframe().to_csv(p, index=False))
    if args.plot:
        _plot_stiffness(results, Path(args.plot), args)
    if args.json:
        _print_json(summaries if args.stage is None else summaries[0])
        return 0
    for s in summaries:
        print(f"{s['stage']} ({s['kind']}): normal mesh stiffness of the stage")
        print(f"  mean {s['mean_N_per_m'] / 1e9:.4f}  min {s['min_N_per_m'] / 1e9:.4f}  "
              f"max {s['max_N_per_m'] / 1e9:.4f}  [1e9 N/m]   fluctuation {s['fluctuation_percent']:.2f} %")
        print(f"  eps_alpha {s['eps_alpha']:.4f}  eps_beta {s['eps_beta']:.4f}  eps_gamma {s['eps_gamma']:.4f}"
              f"   mesh frequency {s['mesh_frequency_Hz']:.2f} Hz")
        if "faults" in s:
            t2 = s["reduction_percent_t2"]
            case = s["coupling_case"]
            print(f"  fault: {'; '.join(s['faults'])}")
            print(f"  healthy mean {s['healthy_mean_N_per_m'] / 1e9:.4f}, faulty min {s['faulty_min_N_per_m'] / 1e9:.4f}"
                  f" [1e9 N/m]; largest drop {s['reduction_percent_max']:.2f} %, at t1 {s['reduction_percent_t1']:.2f} %"
                  + (f", at t2 {t2:.2f} %" if t2 is not None else "")
                  + (f"; coupling case {case} ({COUPLING_CASES[case]})" if case else ""))
        if args.iso:
            print(f"  ISO 6336-1: c_gamma_alpha {s['iso_c_gamma_alpha_N_per_mm_um']:.3f} N/(mm um) "
                  f"-> {s['iso_mesh_stiffness_N_per_m'] / 1e9:.4f} 1e9 N/m; potential energy "
                  f"{s['pe_per_unit_width_N_per_mm_um']:.3f} N/(mm um), ratio {s['pe_to_iso_ratio']:.3f}")
    return 0


def _cli_faults(args, stage):
    """The fault given by --crack/--pitting (on --faulty-gear, --tooth, --half), else the case's faults."""
    from geardyn.faults import RootCrack, ToothFault
    from geardyn.io.case import halves_of

    if args.crack is None and args.pitting is None:
        if args.half is not None or args.tooth != 0:
            raise GeardynError("--half and --tooth place a fault: add --crack PCT or --pitting LEVEL")
        return stage.faults
    if args.half is not None and stage.geometry.kind != "herringbone":
        raise GeardynError(f"--half {args.half}: stage {stage.index} is {stage.geometry.kind}; only herringbone "
                           "gears have halves")
    crack = None
    if args.crack is not None:
        if not 0 <= args.crack <= 100:
            raise GeardynError(f"--crack {args.crack:g}: the crack level is a percentage of q_max, 0 to 100")
        crack = RootCrack(args.crack / 100)
    return [ToothFault(args.faulty_gear, args.tooth, halves_of(args.half), crack, args.pitting or ())]


def _cmd_faults_table(args) -> int:
    from geardyn.io.case import halves_of
    from geardyn.studies import fault_table
    from geardyn.train import Train

    train = Train.from_case(args.case)
    stage = _stage(train, args.stage)
    if args.half is not None and stage.geometry.kind != "herringbone":
        raise GeardynError(f"--half {args.half}: stage {stage.index} is {stage.geometry.kind}; only herringbone "
                           "gears have halves")
    if not 0 <= args.tooth < getattr(stage.geometry, args.faulty_gear).teeth:
        raise GeardynError(f"--tooth {args.tooth}: the {args.faulty_gear} has teeth 0 to "
                           f"{getattr(stage.geometry, args.faulty_gear).teeth - 1}")
    rows = fault_table(stage, args.faulty_gear, args.tooth, halves_of(args.half), positions=args.positions,
                       slices=args.slices, instant=args.instant)
    if args.csv:
        import pandas as pd

        _write_atomic(Path(args.csv), lambda p: pd.DataFrame(rows).to_csv(p, index=False))
    if args.json:
        _print_json({"stage": stage.name, "instant": args.instant, "rows": rows})
        return 0
    print(f"Crack x pitting stiffness reductions (seed Table 3 analog), {stage.name}, {args.faulty_gear} tooth "
          f"{args.tooth}, at instant {args.instant}; seed values in brackets")
    print(f"{'crack':>13} {'pitting':>13} {'pitting %':>15} {'crack %':>15} {'coupled %':>15} "
          f"{'pit. infl. %':>15} {'crack infl. %':>15} case")

    def cell(value, seed):
        return f"{'-' if value is None else f'{value:.2f}'} ({seed:.2f})".rjust(15)

    for r in rows:
        print(f"{r['crack']:>13} {r['pitting']:>13} "
              f"{cell(r['pitting_reduction_percent'], r['seed_pitting_reduction_percent'])} "
              f"{cell(r['crack_reduction_percent'], r['seed_crack_reduction_percent'])} "
              f"{cell(r['coupled_reduction_percent'], r['seed_coupled_reduction_percent'])} "
              f"{cell(r['pitting_influence_percent'], r['seed_pitting_influence_percent'])} "
              f"{cell(r['crack_influence_percent'], r['seed_crack_influence_percent'])} {r['coupling_case']}")
    print("Influence ratios are Delta_P/Delta_T and Delta_C/Delta_T: they need not sum to 100 % (docs/theory.md).")
    return 0


def _plot_stiffness(results, path: Path, args):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from geardyn.faults import engagement_window

    fig, axes = plt.subplots(len(results), 1, figsize=(8, 3.4 * len(results)), squeeze=False)
    for ax, (stage, k, faults) in zip(axes[:, 0], results):
        name = k.info.get("stage_name", "")
        if not faults and not args.revolution:
            k.plot(ax=ax, periods=2.0)
            ax.set_title(f"{name}: {k.stage.kind}, normal TVMS over two mesh periods")
            continue
        healthy = stage.mesh_stiffness(slices=args.slices, pinion_angle=k.angle, hertz=args.hertz, faults=())
        ax.plot(k.time * 1e3, healthy.total / 1e9, color="0.5", lw=0.8, label="healthy")
        if faults:
            ax.plot(k.time * 1e3, k.total / 1e9, color="C3", lw=0.9, label="faulty")
            for f in faults:
                window = engagement_window(stage.geometry, f.member, f.tooth, 8)
                ax.axvspan(window[0] / stage.pinion_speed * 1e3, window[-1] / stage.pinion_speed * 1e3,
                           color="C3", alpha=0.12, label=f"{f.member} tooth {f.tooth} in mesh")
        member = faults[0].member if faults else args.faulty_gear
        ax.set_title(f"{name}: normal TVMS over one revolution of the {member}"
                     + (f" ({'; '.join(f.describe() for f in faults)})" if faults else ""), fontsize="small")
        ax.set_xlabel("time [ms]")
        ax.set_ylabel("mesh stiffness [10$^9$ N/m]")
        ax.legend(loc="lower right", fontsize="small")
    fig.tight_layout()
    _write_atomic(path, lambda p: fig.savefig(p, format=path.suffix.lstrip(".") or "png", dpi=120))
    plt.close(fig)


def _cmd_simulate(args) -> int:
    from geardyn.train import Train

    train = Train.from_case(args.case)
    fault_stage = _stage(train, args.stage)
    faults = {args.stage: _cli_faults(args, fault_stage)}     # the case's faults unless --crack/--pitting
    for v, name in ((args.duration, "--duration"), (args.sample_rate, "--sample-rate")):
        if not v > 0:
            raise GeardynError(f"{name} {v:g}: must be > 0")
    if args.transient < 0:
        raise GeardynError(f"--transient {args.transient:g}: must be >= 0")
    overrides = {"friction": "xu"} if args.friction else {}
    options = train.dynamics_options(**overrides)
    max_fm = max(st.mesh_frequency for st in train.stages)
    if args.sample_rate < 2.5 * max_fm:
        raise GeardynError(f"--sample-rate {args.sample_rate:g} Hz is too low for the {max_fm:g} Hz mesh frequency "
                           f"(at least {2.5 * max_fm:g} Hz)")
    model = train.dynamic_model(faults, options)
    if args.modes_below is not None and args.modes_below <= 0:
        raise GeardynError(f"--modes-below {args.modes_below:g}: the cut-off must be > 0 Hz")
    result = train.simulate(args.duration, args.transient, args.sample_rate, model=model, method=args.integrator,
                            rtol=args.rtol, modes_below=args.modes_below,
                            **({} if args.modes_below is not None else
                               {"progress": not args.json and sys.stderr.isatty() or args.progress}))
    summary = result.summary()
    summary["faults"] = {f"stage{k}": [f.describe() for f in v] for k, v in faults.items() if v}
    if args.out:
        result.to_netcdf(Path(args.out))
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = result.plot()
        _write_atomic(Path(args.plot), lambda p: fig.savefig(p, format="png", dpi=110))
        plt.close(fig)
    if args.json:
        _print_json(summary)
        return 0
    print(f"{train.case.title}: {model.n_dof} DOF, {summary['duration_s']:g} s recorded after "
          f"{args.transient:g} s, {summary['method']}, wall time {summary['wall_time_s']:.2f} s")
    for st in summary["stages"]:
        peaks = ", ".join(f"{p['frequency_Hz']:g} Hz" for p in st["largest_peaks"])
        print(f"  {st['stage']}: mesh {st['mesh_frequency_Hz']:g} Hz; DTE mean {st['dte_mean_um']:.3f} um, "
              f"peak-to-peak {st['dte_peak_to_peak_um']:.3f} um; max y (pinion, gear) "
              f"{st['max_y_displacement_um']['pinion']:.4f}, {st['max_y_displacement_um']['gear']:.4f} um; "
              f"largest peaks {peaks}")
    return 0


def _cmd_modes(args) -> int:
    from geardyn.dynamics.modes import modal_analysis
    from geardyn.train import Train

    train = Train.from_case(args.case)
    model = train.dynamic_model()
    modes = modal_analysis(model)
    rows = []
    for i, f in enumerate(modes.frequency):
        rows.append({"mode": i + 1, "frequency_Hz": float(f), "rigid": bool(modes.rigid[i]),
                     "dominant_dofs": [{"dof": d, "kinetic_energy_fraction": x} for d, x in modes.dominant(i)]})
    harmonics = []
    for st in train.stages:
        for h in range(1, 6):
            fh = h * st.mesh_frequency
            j = modes.nearest(fh)
            harmonics.append({"stage": st.name, "harmonic": h, "frequency_Hz": fh,
                              "nearest_mode": j + 1, "nearest_mode_Hz": float(modes.frequency[j])})
    if args.plot:
        _plot_campbell(train, modes, Path(args.plot))
    if args.json:
        _print_json({"modes": rows, "mesh_harmonics": harmonics})
        return 0
    print(f"{train.case.title}: {model.n_dof} DOF, mean-stiffness modes")
    for r in rows[:args.count]:
        dom = ", ".join(f"{d['dof']} {d['kinetic_energy_fraction']:.0%}" for d in r["dominant_dofs"])
        print(f"  {r['mode']:3d} {r['frequency_Hz']:10.1f} Hz  {'(rigid rotation)' if r['rigid'] else dom}")
    print("Mesh harmonics and the nearest mode:")
    for h in harmonics:
        print(f"  {h['stage']} {h['harmonic']} x f_m = {h['frequency_Hz']:8.1f} Hz -> mode {h['nearest_mode']} "
              f"({h['nearest_mode_Hz']:.1f} Hz)")
    return 0


def _plot_campbell(train, modes, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rpm0 = train.case.operating.input_speed_rpm
    rpm = np.linspace(0, 1.5 * rpm0, 50)
    fig, ax = plt.subplots(figsize=(7, 5))
    f_max = 0
    for st in train.stages:
        for h in range(1, 6):
            line = h * st.mesh_frequency * rpm / rpm0
            f_max = max(f_max, line[-1])
            ax.plot(rpm, line, lw=0.8, label=f"{st.name} {h} x f_m" if h == 1 else None,
                    color=f"C{st.index - 1}")
    for f in modes.frequency[~modes.rigid]:
        if f < f_max:
            ax.axhline(f, color="0.6", lw=0.5)
    ax.axvline(rpm0, color="k", ls=":", lw=0.8, label="operating speed")
    ax.set_xlabel("input speed [rpm]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_ylim(0, f_max)
    ax.set_title("Campbell diagram: mesh harmonics (lines) and natural frequencies (grey)")
    ax.legend(fontsize="small")
    fig.tight_layout()
    _write_atomic(path, lambda p: fig.savefig(p, format="png", dpi=110))
    plt.close(fig)


def _speeds(args):
    if (args.rpm is None) != (args.teeth is None):
        raise GeardynError("--rpm and --teeth go together (shaft speed and teeth of the gear of interest)")
    if args.rpm is None:
        return None, None
    if not args.rpm > 0 or not args.teeth >= 1:
        raise GeardynError("--rpm must be > 0 and --teeth >= 1")
    return args.rpm / 60.0, args.teeth


def _cmd_analyze(args) -> int:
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
        _plot_analysis(rec, out, f_shaft, teeth, Path(args.plot))
    if args.json:
        _print_json(out)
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
        print(f"  displacement: max {out['displacement']['max_um']:.4g} um, peak-to-peak "
              f"{out['displacement']['peak_to_peak_um']:.4g} um (cut-off {rep['cutoff_Hz']:g} Hz removed "
              f"{rep['removed_energy_fraction']:.2%} of the energy; valid {rep['valid_interval_s'][0]:.3g}-"
              f"{rep['valid_interval_s'][1]:.3g} s)")
        if rep["warning"]:
            print(f"geardyn: warning: {rep['warning']}", file=sys.stderr)
    return 0


def _plot_analysis(rec, out, f_shaft, teeth, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from geardyn.analysis.spectra import amplitude_spectrum
    from geardyn.analysis.tsa import time_synchronous_average

    x = rec.samples
    panels = 3 if f_shaft else 2
    fig, axes = plt.subplots(panels, 1, figsize=(8, 2.8 * panels))
    t = np.arange(x.size) / rec.sample_rate
    axes[0].plot(t, x, lw=0.5)
    axes[0].set_xlabel("time [s]")
    axes[0].set_title(f"{Path(rec.source).name} [{rec.channel}]")
    f, a = amplitude_spectrum(x, rec.sample_rate)
    axes[1].plot(f, a, lw=0.6)
    for h in out["mesh_harmonics"]:
        axes[1].axvline(h["frequency_Hz"], color="C3", lw=0.6, ls=":")
    for fam in out["sidebands"]:
        for k in range(1, fam["count"] + 1):
            for sgn in (-1, 1):
                axes[1].axvline(fam["harmonic_Hz"] + sgn * k * fam["spacing_Hz"], color="C2", lw=0.4, ls="--")
    if out["mesh_harmonics"]:
        axes[1].set_xlim(0, 1.3 * out["mesh_harmonics"][-1]["frequency_Hz"])
    axes[1].set_xlabel("frequency [Hz]")
    axes[1].set_title("amplitude spectrum (dotted: mesh harmonics, dashed: sidebands)")
    if f_shaft:
        tsa = time_synchronous_average(x, rec.sample_rate, shaft_frequency=f_shaft, teeth=teeth)
        angle = np.arange(tsa.signal.size) / tsa.signal.size * 360
        axes[2].plot(angle, tsa.signal, lw=0.7, label="TSA")
        axes[2].plot(angle, tsa.difference, lw=0.7, label="difference")
        axes[2].set_xlabel("shaft angle [deg]")
        axes[2].set_title(f"time-synchronous average over {tsa.revolutions} revolutions")
        axes[2].legend(fontsize="small")
    fig.tight_layout()
    _write_atomic(path, lambda p: fig.savefig(p, format="png", dpi=110))
    plt.close(fig)


def _cmd_compare(args) -> int:
    from geardyn.analysis.diagnose import comparison_table, response_quantity, to_displacement
    from geardyn.io.measured import read_signal

    sims = args.sim.split(",")
    if len(sims) not in (1, len(args.measured)):
        raise GeardynError(f"{len(sims)} simulated files for {len(args.measured)} measured ones: give one, or one each")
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
        _print_json({"quantity": args.quantity, "unit": "um", "rows": rows})
        return 0
    print(f"Model against measurement ({args.quantity}, um; seed Table 9 analog)")
    print(f"{'case':>16} {'model':>10} {'measured':>10} {'error %':>9}")
    for r in rows:
        err = "-" if r["error_percent"] is None else f"{r['error_percent']:.1f}"
        print(f"{r['label']:>16} {r['model']:10.4g} {r['measured']:10.4g} {err:>9}")
    return 0


def _cmd_fe_check(args) -> int:
    from geardyn.fe.check import fe_check, transverse_slice
    from geardyn.train import Train

    train = Train.from_case(args.case)
    stage = _stage(train, args.stage)
    if args.crack is not None and not 0 < args.crack < 100:
        raise GeardynError(f"--crack {args.crack:g}: a crack level between 0 and 100 %")
    if not args.mesh_size > 0 or args.positions < 3:
        raise GeardynError("--mesh-size must be > 0 mm and --positions at least 3")
    try:
        out = fe_check(transverse_slice(stage.geometry.pinion), transverse_slice(stage.geometry.gear),
                       stage.pinion_material, stage.geometry.half_face_width, args.positions, args.mesh_size * 1e-3,
                       (args.crack or 0) / 100)
    except ImportError as err:
        raise GeardynError(str(err)) from None
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 3.5))
        x = np.linspace(0, 1, len(out["stiffness_fe_N_per_m"]), endpoint=False)
        ax.plot(x, np.array(out["stiffness_analytical_N_per_m"]) / 1e9, label="analytical (potential energy)")
        ax.plot(x, np.array(out["stiffness_fe_N_per_m"]) / 1e9, label=f"FE ({out['mesh_size_mm']:g} mm)")
        if "stiffness_cracked_fe_N_per_m" in out:
            ax.plot(x, np.array(out["stiffness_cracked_analytical_N_per_m"]) / 1e9, "--", label="analytical, cracked")
            ax.plot(x, np.array(out["stiffness_cracked_fe_N_per_m"]) / 1e9, "--", label="FE, cracked")
        ax.set_xlabel("mesh position [mesh periods]")
        ax.set_ylabel("slice mesh stiffness [10$^9$ N/m]")
        ax.set_title(f"{stage.name}: transverse slice, analytical against FE")
        ax.legend(fontsize="small")
        fig.tight_layout()
        _write_atomic(Path(args.plot), lambda p: fig.savefig(p, format="png", dpi=110))
        plt.close(fig)
    summary = {k: v for k, v in out.items() if not isinstance(v, (list, dict))}
    summary["stage"] = stage.name
    if args.json:
        _print_json(summary)
        return 0
    print(f"{stage.name}: one transverse slice ({out['face_width_mm']:g} mm wide), {out['positions']} positions, "
          f"FE mesh {out['mesh_size_mm']:g} mm ({out['elements']} triangles)")
    print(f"  mean  analytical {out['analytical_mean_N_per_m'] / 1e9:.4f}  FE {out['fe_mean_N_per_m'] / 1e9:.4f}"
          f"  [1e9 N/m]  error {out['error_mean_percent']:+.1f} %")
    print(f"  min   analytical {out['analytical_min_N_per_m'] / 1e9:.4f}  FE {out['fe_min_N_per_m'] / 1e9:.4f}"
          f"  [1e9 N/m]  error {out['error_min_percent']:+.1f} %")
    if "crack_percent" in out:
        print(f"  {out['crack_percent']:g} % crack: largest reduction analytical {out['reduction_analytical_percent']:.2f} %,"
              f" FE {out['reduction_fe_percent']:.2f} %")
    return 0


def _cmd_reproduce(args) -> int:
    from geardyn.report import reproduce

    t0 = time.perf_counter()
    results = reproduce(args.out, quick=args.quick, progress=not args.no_progress)
    out = Path(args.out)
    print(f"wrote {out / 'report.html'} and {out / 'results.json'} ({results['mode']}, "
          f"{time.perf_counter() - t0:.1f} s)")
    return 0


def _cmd_sweep(args) -> int:
    from geardyn.sweep import load_sweep, run_sweep

    spec = load_sweep(args.sweep)
    if args.workers is not None and args.workers < 1:
        raise GeardynError("--workers must be >= 1")
    out = Path(args.out)
    if out.suffix != ".zarr":
        raise GeardynError(f"--out {out}: the store must be a .zarr directory")
    report = run_sweep(spec, out, workers=args.workers or 2, scheduler=args.scheduler, resume=args.resume,
                       progress=not args.no_progress)
    print(f"{out}: {report.done} cases done, {report.failed} failed, {report.skipped} kept from before, "
          f"of {report.total}; {report.wall_time_s:.1f} s")
    return 0


def _add_fault_placement(p):
    p.add_argument("--faulty-gear", choices=["pinion", "gear"], default="pinion", help="gear with the fault (pinion)")
    p.add_argument("--half", choices=["left", "right", "both"], help="herringbone half with the fault (left)")
    p.add_argument("--tooth", type=int, default=0, help="faulty tooth number (0)")


def _add_fault_options(p):
    """Where the fault sits, and what it is (``geardyn stiffness`` and ``geardyn simulate``)."""
    _add_fault_placement(p)
    p.add_argument("--crack", type=float, metavar="PCT", help="root crack level, %% of q_max (seed: 10, 30, 50, 70)")
    p.add_argument("--pitting", choices=["slight", "transitional", "moderate", "severe"],
                   help="pitting level of the seed's Table 2, in the default layout")


def build_parser() -> argparse.ArgumentParser:
    from geardyn import __version__

    parser = _Parser(prog="geardyn", description="Fault-aware gear dynamics: mesh stiffness, faults, dynamics.")
    parser.add_argument("--version", action="version", version=f"geardyn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("stiffness", help="time-varying mesh stiffness of a case's stages")
    p.add_argument("case", help="case file (TOML) or built-in case name, e.g. 'paper'")
    p.add_argument("--stage", type=_positive_int, help="stage number (1-based); default all")
    p.add_argument("--slices", type=_positive_int, default=64, help="slices per half along the face width (64)")
    p.add_argument("--positions", type=_positive_int, default=256, help="positions per mesh period (256)")
    p.add_argument("--hertz", choices=["linear", "nonlinear"], default="linear", help="Hertzian contact model")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.add_argument("--csv", metavar="FILE", help="write k(t) of one stage as CSV")
    p.add_argument("--plot", metavar="FILE.png", help="plot k(t) over two mesh periods")
    p.add_argument("--iso", action="store_true", help="add the ISO 6336-1 mean stiffness")
    p.add_argument("--groove-widths", type=_float_list, metavar="MM,MM,...",
                   help="relief-groove width study (seed Table 1 analog)")
    _add_fault_options(p)
    p.add_argument("--revolution", action="store_true", help="TVMS over one revolution of the faulty gear")
    p.set_defaults(func=_cmd_stiffness)

    pf = sub.add_parser("faults", help="fault studies")
    fsub = pf.add_subparsers(dest="faults_command", required=True, parser_class=_Parser)
    pt = fsub.add_parser("table", help="crack x pitting reductions (seed Table 3 analog)")
    pt.add_argument("case", help="case file (TOML) or built-in case name")
    pt.add_argument("--stage", type=_positive_int, default=1, help="stage number (1)")
    pt.add_argument("--slices", type=_positive_int, default=64, help="slices per half (64)")
    pt.add_argument("--positions", type=_positive_int, default=256, help="positions per mesh period (256)")
    pt.add_argument("--instant", choices=["t1", "t2", "max"], default="t1",
                    help="t1/t2: the tooth meets the first/second row of pits; max: largest coupled drop")
    _add_fault_placement(pt)
    pt.add_argument("--json", action="store_true", help="print JSON")
    pt.add_argument("--csv", metavar="FILE", help="write the table as CSV")
    pt.set_defaults(func=_cmd_faults_table)

    ps = sub.add_parser("simulate", help="time response of the train's lumped-parameter model")
    ps.add_argument("case", help="case file (TOML) or built-in case name")
    ps.add_argument("--duration", type=float, default=1.0, help="recorded time [s] (1.0)")
    ps.add_argument("--transient", type=float, default=0.3, help="discarded start [s] (0.3)")
    ps.add_argument("--sample-rate", type=float, default=20000.0, help="output rate [Hz] (20000)")
    ps.add_argument("--stage", type=_positive_int, default=1, help="stage with the fault (1)")
    _add_fault_options(ps)
    ps.add_argument("--friction", action="store_true", help="EHL friction after Xu et al. 2007")
    ps.add_argument("--integrator", default="rk4",
                    choices=["rk4", "dopri54", "scipy-rk45", "scipy-dop853", "scipy-lsoda"], help="(rk4)")
    ps.add_argument("--rtol", type=float, default=1e-6, help="tolerance of the adaptive integrators (1e-6)")
    ps.add_argument("--modes-below", type=float, metavar="HZ",
                    help="reduced model: keep the modes below HZ (e.g. 20000), static correction for the rest")
    ps.add_argument("--out", metavar="FILE.nc", help="write the response as NetCDF")
    ps.add_argument("--json", action="store_true", help="print a JSON summary")
    ps.add_argument("--plot", metavar="FILE.png", help="plot the DTE and its spectrum")
    ps.add_argument("--progress", action="store_true", help="always show the progress bar")
    ps.set_defaults(func=_cmd_simulate)

    pm = sub.add_parser("modes", help="natural frequencies of the mean-stiffness system")
    pm.add_argument("case", help="case file (TOML) or built-in case name")
    pm.add_argument("--count", type=_positive_int, default=20, help="modes to print (20)")
    pm.add_argument("--json", action="store_true", help="print JSON")
    pm.add_argument("--plot", metavar="FILE.png", help="Campbell-style plot against input speed")
    pm.set_defaults(func=_cmd_modes)

    def measured_options(q):
        q.add_argument("--channel", help="channel / column / variable (name or index); NetCDF: VARIABLE:LABEL")
        q.add_argument("--fs", type=float, help="sample rate [Hz] when the file has none (or to override it)")
        q.add_argument("--input", choices=["acceleration", "velocity", "displacement"], default="acceleration",
                       help="what the measured signal is (acceleration)")
        q.add_argument("--unit", help="unit of the samples: m/s^2, g, mm/s^2, m/s, mm/s, um/s, m, mm, um")
        q.add_argument("--rpm", type=float, help="speed of the shaft of the gear of interest [rpm]")
        q.add_argument("--teeth", type=int, help="teeth of that gear (mesh frequency = teeth x rpm / 60)")

    pw = sub.add_parser("sweep", help="fault sweeps on dask.distributed into a Zarr dataset")
    pw.add_argument("sweep", help="sweep file (TOML) or built-in sweep name, e.g. 'paper-grid'")
    pw.add_argument("--out", required=True, metavar="DIR.zarr", help="the Zarr store")
    group = pw.add_mutually_exclusive_group()
    group.add_argument("--workers", type=int, help="worker processes of the local cluster (2)")
    group.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="use a running dask scheduler")
    pw.add_argument("--resume", action="store_true", help="continue an interrupted sweep")
    pw.add_argument("--no-progress", action="store_true", help="no progress bar")
    pw.set_defaults(func=_cmd_sweep)

    pr = sub.add_parser("reproduce", help="rebuild the seed paper's tables and figures as a report")
    pr.add_argument("--quick", action="store_true", help="coarser grids, shorter simulations (< 3 minutes)")
    pr.add_argument("--out", default="geardyn-report", metavar="DIR", help="output folder (geardyn-report/)")
    pr.add_argument("--no-progress", action="store_true", help="no progress bar")
    pr.set_defaults(func=_cmd_reproduce)

    pe = sub.add_parser("fe-check", help="analytical against finite-element stiffness of one transverse slice")
    pe.add_argument("case", help="case file (TOML) or built-in case name")
    pe.add_argument("--stage", type=_positive_int, default=1, help="stage number (1)")
    pe.add_argument("--positions", type=int, default=9, help="contact positions on the path of contact (9)")
    pe.add_argument("--mesh-size", type=float, default=0.1, metavar="MM", help="element size on the loaded tooth (0.1 mm)")
    pe.add_argument("--crack", type=float, metavar="PCT", help="also a root crack on pinion tooth 0")
    pe.add_argument("--json", action="store_true", help="print JSON")
    pe.add_argument("--plot", metavar="FILE.png", help="overlay both mesh stiffness curves")
    pe.set_defaults(func=_cmd_fe_check)

    pa = sub.add_parser("analyze", help="condition indicators, mesh harmonics and sidebands of a signal")
    pa.add_argument("file", help="CSV, WAV, .npy/.npz, NetCDF or TDMS file")
    measured_options(pa)
    pa.add_argument("--baseline", metavar="FILE", help="a healthy record, for NA4*")
    pa.add_argument("--json", action="store_true", help="print JSON")
    pa.add_argument("--plot", metavar="FILE.png", help="signal, spectrum with harmonics and sidebands, TSA")
    pa.set_defaults(func=_cmd_analyze)

    pc = sub.add_parser("compare", help="model against measurement (seed Table 9 analog)")
    pc.add_argument("sim", help="simulated NetCDF from geardyn simulate (or a comma-separated list, one per measured file)")
    pc.add_argument("measured", nargs="+", help="measured files, one per case")
    pc.add_argument("--signal", default="displacement:stage2.gear.L.y",
                    help="simulated signal as VARIABLE:LABEL (displacement:stage2.gear.L.y)")
    measured_options(pc)
    pc.add_argument("--quantity", choices=["max_displacement", "peak_to_peak", "rms", "sideband"],
                    default="max_displacement", help="compared quantity (max_displacement)")
    pc.add_argument("--labels", help="comma-separated row labels (default: file names)")
    pc.add_argument("--cutoff", type=float, help="high-pass cut-off of the integration [Hz] (half the shaft speed)")
    pc.add_argument("--json", action="store_true", help="print JSON")
    pc.set_defaults(func=_cmd_compare)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``geardyn`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    warnings.showwarning = _show_warning
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("once")
            warnings.showwarning = _show_warning
            return args.func(args)
    except GeardynError as err:
        print(f"geardyn: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
