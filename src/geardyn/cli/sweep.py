"""``geardyn sweep``: fault sweeps on dask.distributed into a Zarr dataset."""

from __future__ import annotations

from pathlib import Path

from geardyn.cli._common import add_progress_option, positive_int, progress_bar
from geardyn.errors import GeardynError


def add_parser(sub) -> None:
    pw = sub.add_parser("sweep", help="fault sweeps on dask.distributed into a Zarr dataset")
    pw.add_argument("sweep", help="sweep file (TOML) or built-in sweep name, e.g. 'paper-grid'")
    pw.add_argument("--out", required=True, metavar="DIR.zarr", help="the Zarr store")
    group = pw.add_mutually_exclusive_group()
    group.add_argument("--workers", type=positive_int, help="worker processes of the local cluster (2)")
    group.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="use a running dask scheduler")
    pw.add_argument("--resume", action="store_true", help="continue an interrupted sweep")
    add_progress_option(pw)
    pw.set_defaults(func=run)


def run(args) -> int:
    from geardyn.sweep import load_sweep, run_sweep

    spec = load_sweep(args.sweep)
    out = Path(args.out)
    if out.suffix != ".zarr":
        raise GeardynError(f"--out {out}: the store must be a .zarr directory")
    with progress_bar(args, "sweep", total=1.0) as callback:
        report = run_sweep(spec, out, workers=args.workers or 2, scheduler=args.scheduler, resume=args.resume,
                           progress=callback)
    print(f"{out}: {report.done} cases done, {report.failed} failed, {report.skipped} kept from before, "
          f"of {report.total}; {report.wall_time_s:.1f} s")
    return 0
