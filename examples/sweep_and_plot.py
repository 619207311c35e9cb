"""A fault sweep on Dask, then its results with xarray: crack level x pitting on the spur pair
(docs/sweeps.md).

The sweep runs every combination of its axes (here crack level and pitting level on the pinion)
as one simulation each, and stores them in one Zarr store. xarray opens it with labelled
dimensions: the script prints the TVMS drop and the DTE's peak-to-peak per case and plots them
against the crack level, one line per pitting level.

Usage::

    python examples/sweep_and_plot.py                       # 5 x 2 cases, 0.3 s each, 2 Dask workers
    python examples/sweep_and_plot.py --cracks 0,50 --duration 0.06 --serial --out /tmp/x   # CI
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None) -> dict:
    from geardyn.plotting import new_figure
    from geardyn.sweep import SweepSpec, open_sweep, run_sweep

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--case", default=str(HERE / "cases" / "spur-pair.toml"), help="base case (spur-pair)")
    p.add_argument("--cracks", default="0,10,30,50,70", help="crack levels [%% of q_max]")
    p.add_argument("--pitting", default="none,moderate", help="pitting levels")
    p.add_argument("--duration", type=float, default=0.3, help="recorded time per case [s] (0.3)")
    p.add_argument("--workers", type=int, default=2, help="Dask worker processes (2)")
    p.add_argument("--serial", action="store_true", help="no Dask: run the cases in this process")
    p.add_argument("--out", default="sweep-out", help="output folder")
    args = p.parse_args(argv)

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    store = out / "sweep.zarr"
    if store.exists():
        shutil.rmtree(store)
    spec = SweepSpec.model_validate({
        "case": str(Path(args.case).resolve()),
        "simulation": {"duration_s": args.duration, "transient_s": 0.05, "sample_rate_Hz": 20000},
        "axes": {"stage": [1], "crack_percent": [float(c) for c in args.cracks.split(",")],
                 "pitting": args.pitting.split(",")},
        "store": {"signals": ["dte"]}})
    report = run_sweep(spec, store, workers=args.workers, serial=args.serial)
    print(f"{report.done} cases done, {report.failed} failed; stored in {store}")

    ds = open_sweep(store).squeeze()                        # dims: crack_percent, pitting, time
    ptp = (ds["dte"].max("time") - ds["dte"].min("time")) * 1e6     # DTE peak-to-peak [um]
    drop = ds["tvms_reduction_max_percent"]
    print(f"{'crack [%]':>9} " + " ".join(f"{p + ' drop [%]':>16} {p + ' DTE p-p [µm]':>18}"
                                          for p in ds.pitting.values))
    for c in ds.crack_percent.values:
        cells = [f"{float(drop.sel(crack_percent=c, pitting=p)):16.2f} "
                 f"{float(ptp.sel(crack_percent=c, pitting=p)):18.3f}" for p in ds.pitting.values]
        print(f"{c:9.0f} " + " ".join(cells))

    fig, axes = new_figure(1, 2, figsize=(8, 3.2))
    for p in ds.pitting.values:
        drop.sel(pitting=p).plot.line(ax=axes[0, 0], marker="o", label=str(p))
        ptp.sel(pitting=p).plot.line(ax=axes[0, 1], marker="o", label=str(p))
    axes[0, 0].set(xlabel="crack level [% of q_max]", ylabel="largest TVMS drop [%]", title="")
    axes[0, 1].set(xlabel="crack level [% of q_max]", ylabel="DTE peak-to-peak [µm]", title="")
    axes[0, 0].legend(title="pitting", fontsize=8)
    fig.savefig(out / "sweep.png", dpi=110)
    print(f"wrote {out / 'sweep.png'}", file=sys.stderr)
    return {"tvms_reduction_max_percent": drop.to_pandas(), "dte_peak_to_peak_um": ptp.to_pandas(),
            "done": report.done, "failed": report.failed}


if __name__ == "__main__":
    main()
