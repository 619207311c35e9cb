"""``geardyn fe-check``: analytical against finite-element stiffness of one transverse slice."""

from __future__ import annotations

from geardyn.cli._common import positive_int, print_json, stage_of, write_figure


def add_parser(sub) -> None:
    pe = sub.add_parser("fe-check", help="analytical against finite-element stiffness of one transverse slice")
    pe.add_argument("case", help="case file (TOML) or built-in case name")
    pe.add_argument("--stage", type=positive_int, default=1, help="stage number (1)")
    pe.add_argument("--positions", type=int, default=9, help="contact positions on the path of contact (9)")
    pe.add_argument("--mesh-size", type=float, default=0.1, metavar="MM",
                    help="element size on the loaded tooth (0.1 mm)")
    pe.add_argument("--crack", type=float, metavar="PCT", help="also a root crack on pinion tooth 0")
    pe.add_argument("--json", action="store_true", help="print JSON")
    pe.add_argument("--plot", metavar="FILE.png", help="overlay both mesh stiffness curves")
    pe.set_defaults(func=run)


def run(args) -> int:
    from geardyn.fe.check import fe_check, transverse_slice
    from geardyn.train import Train

    train = Train.from_case(args.case)
    stage = stage_of(train, args.stage)
    out = fe_check(transverse_slice(stage.geometry.pinion), transverse_slice(stage.geometry.gear),
                   stage.pinion_material, stage.geometry.half_face_width, args.positions, args.mesh_size * 1e-3,
                   (args.crack or 0) / 100)
    if args.plot:
        from geardyn.plotting import plot_fe_check

        write_figure(plot_fe_check(out, stage.name), args.plot)
    summary = out.summary()
    summary["stage"] = stage.name
    if args.json:
        print_json(summary)
        return 0
    print(f"{stage.name}: one transverse slice ({out.face_width_mm:g} mm wide), {out.positions} positions, "
          f"FE mesh {out.mesh_size_mm:g} mm ({out.elements} triangles)")
    print(f"  mean  analytical {out.analytical_mean_N_per_m / 1e9:.4f}  FE {out.fe_mean_N_per_m / 1e9:.4f}"
          f"  [1e9 N/m]  error {out.error_mean_percent:+.1f} %")
    print(f"  min   analytical {out.analytical_min_N_per_m / 1e9:.4f}  FE {out.fe_min_N_per_m / 1e9:.4f}"
          f"  [1e9 N/m]  error {out.error_min_percent:+.1f} %")
    if out.crack_percent is not None:
        print(f"  {out.crack_percent:g} % crack: largest reduction analytical {out.reduction_analytical_percent:.2f}"
              f" %, FE {out.reduction_fe_percent:.2f} %")
    return 0
