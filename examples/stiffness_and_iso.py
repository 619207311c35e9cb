"""Mesh stiffness of a spur, a helical and a herringbone stage, beside ISO 6336-1 (docs/theory.md §5, §8).

For each example case: the normal TVMS over one mesh period (mean, fluctuation, contact ratios),
ISO 6336-1's mean mesh stiffness c_gamma_alpha, and the like-for-like ratio of the two per unit
face width, which the potential-energy method and ISO agree on within about +-15 %. Writes one
figure with the three TVMS curves.

Usage::

    python examples/stiffness_and_iso.py                     # 64 slices, 256 positions
    python examples/stiffness_and_iso.py --slices 16 --positions 64 --out /tmp/x   # what CI runs
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
CASES = ("spur-pair", "helical-pair", "herringbone-paper")


def main(argv=None) -> dict:
    import geardyn
    from geardyn.plotting import new_figure
    from geardyn.reproduction.tables import iso_comparison

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--slices", type=int, default=64, help="slices per half (64)")
    p.add_argument("--positions", type=int, default=256, help="positions per mesh period (256)")
    p.add_argument("--out", default=".", help="folder of stiffness-and-iso.png")
    args = p.parse_args(argv)

    fig, axes = new_figure(figsize=(7, 3.5))
    results = {}
    print(f"{'case':<18} {'kind':<12} {'mean [1e9 N/m]':>14} {'fluct. [%]':>10} {'eps_gamma':>9} "
          f"{'ISO [1e9 N/m]':>13} {'PE/ISO':>7}")
    for name in CASES:
        stage = geardyn.Train.from_case(HERE / "cases" / f"{name}.toml").stage(1)
        k = stage.mesh_stiffness(slices=args.slices, positions=args.positions)
        iso = iso_comparison(stage, k)
        results[name] = {"mean_N_per_m": k.mean, "fluctuation_percent": k.fluctuation_percent,
                         "pe_to_iso_ratio": iso.pe_to_iso_ratio}
        print(f"{name:<18} {stage.geometry.kind:<12} {k.mean / 1e9:14.4f} {k.fluctuation_percent:10.2f} "
              f"{stage.geometry.pair.contact_ratio_total:9.4f} {iso.iso_mesh_stiffness_N_per_m / 1e9:13.4f} "
              f"{iso.pe_to_iso_ratio:7.3f}")
        k.plot(ax=axes[0, 0], periods=2.0, shade_zones=False, label=f"{name} ({stage.geometry.kind})")
    axes[0, 0].legend(fontsize=8)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "stiffness-and-iso.png", dpi=110)
    print(f"wrote {out / 'stiffness-and-iso.png'}", file=sys.stderr)
    return results


if __name__ == "__main__":
    main()
