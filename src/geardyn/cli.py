"""The ``geardyn`` command line: parse, call the library, print.

Every error a user can cause ends with one message on stderr and exit code 2, never a traceback.
``docs/cli.md`` is the reference.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from geardyn.errors import GeardynError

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


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(type(obj).__name__)


def _print_json(obj):
    print(json.dumps(obj, indent=2, default=_json_default))


def _write_atomic(path: Path, write):
    """Write a file through a temporary sibling and rename it, so a killed run leaves no half file."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        write(tmp)
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _select_stages(train, number):
    if number is None:
        return train.stages
    return [train.stage(number)]


# --- geardyn stiffness --------------------------------------------------------------------------
def _cmd_stiffness(args) -> int:
    from geardyn.studies import groove_width_study, iso_comparison
    from geardyn.train import Train

    train = Train.from_case(args.case)
    try:
        stages = _select_stages(train, args.stage)
    except IndexError as err:
        raise GeardynError(str(err)) from None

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
        k = stage.mesh_stiffness(slices=args.slices, positions=args.positions, hertz=args.hertz)
        summary = k.summary()
        if args.iso:
            summary.update(iso_comparison(stage, k))
        results.append(k)
        summaries.append(summary)

    if args.csv:
        if len(results) > 1:
            raise GeardynError("--csv writes one stage: add --stage N")
        _write_atomic(Path(args.csv), lambda p: results[0].to_dataframe().to_csv(p, index=False))
    if args.plot:
        _plot_stiffness(results, Path(args.plot))
    if args.json:
        _print_json(summaries if args.stage is None else summaries[0])
        return 0
    for s in summaries:
        print(f"{s['stage']} ({s['kind']}): normal mesh stiffness of the stage")
        print(f"  mean {s['mean_N_per_m'] / 1e9:.4f}  min {s['min_N_per_m'] / 1e9:.4f}  "
              f"max {s['max_N_per_m'] / 1e9:.4f}  [1e9 N/m]   fluctuation {s['fluctuation_percent']:.2f} %")
        print(f"  eps_alpha {s['eps_alpha']:.4f}  eps_beta {s['eps_beta']:.4f}  eps_gamma {s['eps_gamma']:.4f}"
              f"   mesh frequency {s['mesh_frequency_Hz']:.2f} Hz")
        if args.iso:
            print(f"  ISO 6336-1: c_gamma_alpha {s['iso_c_gamma_alpha_N_per_mm_um']:.3f} N/(mm um) "
                  f"-> {s['iso_mesh_stiffness_N_per_m'] / 1e9:.4f} 1e9 N/m; potential energy "
                  f"{s['pe_per_unit_width_N_per_mm_um']:.3f} N/(mm um), ratio {s['pe_to_iso_ratio']:.3f}")
    return 0


def _plot_stiffness(results, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(results), 1, figsize=(7, 3.2 * len(results)), squeeze=False)
    for ax, k in zip(axes[:, 0], results):
        k.plot(ax=ax, periods=2.0)
        ax.set_title(f"{k.info.get('stage_name', '')}: {k.stage.kind}, normal TVMS over two mesh periods")
    fig.tight_layout()
    _write_atomic(path, lambda p: fig.savefig(p, format=path.suffix.lstrip(".") or "png", dpi=120))
    plt.close(fig)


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
    p.set_defaults(func=_cmd_stiffness)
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
