"""A fault study: root-crack levels, with and without pitting, on the spur pair (docs/theory.md §6).

For each crack level the stiffness drop of the stage against the healthy one: the largest drop over
the faulty tooth's time in mesh, and the mean drop while it is in mesh; then the same crack with the
reference study's "moderate" pitting on the same tooth, and the coupling case. Writes the healthy
and faulty TVMS over one pinion revolution.

Usage::

    python examples/fault_study.py                                   # 64 slices, 256 positions
    python examples/fault_study.py --slices 8 --positions 64 --out /tmp/x   # what CI runs
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None) -> dict:
    import geardyn
    from geardyn.faults import RootCrack, ToothFault
    from geardyn.plotting import plot_fault_ladder_stiffness
    from geardyn.reproduction.tables import fault_reductions

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--case", default=str(HERE / "cases" / "spur-pair.toml"), help="case (spur-pair)")
    p.add_argument("--cracks", default="10,30,50,70", help="crack levels [%% of q_max] (10,30,50,70)")
    p.add_argument("--slices", type=int, default=64, help="slices per half (64)")
    p.add_argument("--positions", type=int, default=256, help="positions per mesh period (256)")
    p.add_argument("--out", default=".", help="folder of fault-study.png")
    args = p.parse_args(argv)

    stage = geardyn.Train.from_case(args.case).stage(1)
    healthy = stage.mesh_stiffness(slices=args.slices, positions=args.positions, faults=())
    levels = [float(v) for v in args.cracks.split(",")]
    rows = []
    print(f"{stage.name} ({stage.geometry.kind}), pinion tooth 0: stiffness drop against healthy "
          f"(healthy mean {healthy.mean / 1e9:.4f} 1e9 N/m)")
    print(f"{'crack [%]':>9} {'pitting':>9} {'max drop [%]':>12} {'mean drop [%]':>13} {'case':>5}")
    for level in levels:
        for pitting in ((), "moderate"):
            fault = ToothFault("pinion", 0, crack=RootCrack(level / 100), pitting=pitting)
            r = fault_reductions(stage, [fault], positions=args.positions, slices=args.slices, healthy=healthy)
            rows.append({"crack_percent": level, "pitting": pitting or "none",
                         "reduction_percent_max": r.reduction_percent_max,
                         "reduction_percent_mean": r.reduction_percent_mean, "coupling_case": r.coupling_case})
            print(f"{level:9.0f} {pitting or 'none':>9} {r.reduction_percent_max:12.2f} "
                  f"{r.reduction_percent_mean:13.2f} {r.coupling_case if r.coupling_case else '-':>5}")
    fig = plot_fault_ladder_stiffness(stage, {f"{v:g} % crack": [ToothFault("pinion", 0, crack=RootCrack(v / 100))]
                                              for v in levels[::max(1, len(levels) // 3)]},
                                      slices=args.slices, positions=args.positions // 2)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "fault-study.png", dpi=110)
    print(f"wrote {out / 'fault-study.png'}", file=sys.stderr)
    return {"healthy_mean_N_per_m": healthy.mean, "rows": rows}


if __name__ == "__main__":
    main()
