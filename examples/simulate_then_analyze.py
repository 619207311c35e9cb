"""Simulate the spur pair healthy and with a cracked pinion tooth, then analyse the records
(docs/theory.md §7; docs/analysis.md).

Each run is written to NetCDF (the file `geardyn simulate --out` writes, with its provenance) and
read back, as a measured record would be. The analysis order-tracks the dynamic transmission error
on the pinion shaft, computes the condition indicators (FM4, NA4, ...) and searches the sideband
families around the mesh harmonics: the crack adds sidebands at the pinion's shaft frequency
(25 Hz at 1500 rpm) and raises FM4.

Usage::

    python examples/simulate_then_analyze.py                       # 1.2 s records
    python examples/simulate_then_analyze.py --duration 0.24 --transient 0.06 --out /tmp/x  # CI
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None) -> dict:
    import xarray as xr

    import geardyn
    from geardyn.analysis.diagnose import diagnose
    from geardyn.faults import RootCrack, ToothFault

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--case", default=str(HERE / "cases" / "spur-pair.toml"), help="case (spur-pair)")
    p.add_argument("--crack", type=float, default=50.0, help="crack level on pinion tooth 0 [%% of q_max] (50)")
    p.add_argument("--duration", type=float, default=1.2, help="recorded time [s] (1.2: whole shaft periods)")
    p.add_argument("--transient", type=float, default=0.2, help="discarded start [s] (0.2)")
    p.add_argument("--out", default=".", help="folder of the NetCDF records and the figure")
    args = p.parse_args(argv)

    train = geardyn.Train.from_case(args.case)
    stage = train.stage(1)
    f_shaft = stage.pinion_speed / (2 * 3.141592653589793)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    runs = {"healthy": {}, f"{args.crack:g} % crack": {1: [ToothFault("pinion", 0, crack=RootCrack(args.crack / 100))]}}
    for label, faults in runs.items():
        run = train.simulate(args.duration, args.transient, sample_rate=20000, faults=faults)
        path = out / f"{label.replace(' ', '').replace('%', 'pct')}.nc"
        run.to_netcdf(path, faults=faults)
        with xr.open_dataset(path) as ds:                       # read back, as a measured record
            dte = ds["dte"].mean("mesh").values                # the stage DTE [m]
            rate = float(ds.attrs["sample_rate_Hz"])
        d = diagnose(dte, rate, kind="displacement", shaft_frequency=f_shaft, teeth=stage.geometry.pinion.teeth)
        family = max(d.sidebands, key=lambda f: f["count"]) if d.sidebands else None
        results[label] = {"fm4": d.indicators["fm4"], "mesh_line_um": d.mesh_harmonics[0]["amplitude"] * 1e6,
                          "sideband_spacing_Hz": family["spacing_Hz"] if family and family["count"] else None,
                          "sideband_count": family["count"] if family else 0}
        r = results[label]
        print(f"{label:>14}: DTE peak-to-peak {(dte.max() - dte.min()) * 1e6:7.3f} µm, "
              f"f_m line {r['mesh_line_um']:.4f} µm, FM4 {r['fm4']:.3f}, sidebands: {r['sideband_count']} orders"
              + (f" at {r['sideband_spacing_Hz']:.2f} Hz" if r["sideband_spacing_Hz"] else ""))
        if label != "healthy":
            fig = run.plot(f_max=4 * stage.mesh_frequency, window=4 / f_shaft)
            fig.savefig(out / "simulate-then-analyze.png", dpi=110)
            print(f"wrote {path}\nwrote {out / 'simulate-then-analyze.png'}", file=sys.stderr)
        else:
            print(f"wrote {path}", file=sys.stderr)
    print(f"pinion shaft frequency {f_shaft:.2f} Hz, mesh frequency {stage.mesh_frequency:.1f} Hz")
    return results


if __name__ == "__main__":
    main()
