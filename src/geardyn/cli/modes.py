"""``geardyn modes``: natural frequencies of the mean-stiffness system and a Campbell plot."""

from __future__ import annotations

from geardyn.cli._common import positive_int, print_json, write_figure


def add_parser(sub) -> None:
    pm = sub.add_parser("modes", help="natural frequencies of the mean-stiffness system")
    pm.add_argument("case", help="case file (TOML) or built-in case name")
    pm.add_argument("--count", type=positive_int, default=20, help="modes to print (20)")
    pm.add_argument("--json", action="store_true", help="print JSON")
    pm.add_argument("--plot", metavar="FILE.png", help="Campbell-style plot against input speed")
    pm.set_defaults(func=run)


def run(args) -> int:
    from geardyn.dynamics.modes import mesh_harmonic_modes, modal_analysis
    from geardyn.train import Train

    train = Train.from_case(args.case)
    model = train.dynamic_model()
    modes = modal_analysis(model)
    rows = [{"mode": i + 1, "frequency_Hz": float(f), "rigid": bool(modes.rigid[i]),
             "dominant_dofs": [{"dof": d, "kinetic_energy_fraction": x} for d, x in modes.dominant(i)]}
            for i, f in enumerate(modes.frequency)]
    harmonics = mesh_harmonic_modes(modes, {st.name: st.mesh_frequency for st in train.stages})
    if args.plot:
        from geardyn.plotting import plot_campbell

        write_figure(plot_campbell(train, modes), args.plot)
    if args.json:
        print_json({"modes": rows, "mesh_harmonics": harmonics})
        return 0
    title = f"{train.title}: " if train.title else ""
    print(f"{title}{model.n_dof} DOF, mean-stiffness modes")
    for r in rows[:args.count]:
        dom = ", ".join(f"{d['dof']} {d['kinetic_energy_fraction']:.0%}" for d in r["dominant_dofs"])
        print(f"  {r['mode']:3d} {r['frequency_Hz']:10.1f} Hz  {'(rigid rotation)' if r['rigid'] else dom}")
    print("Mesh harmonics and the nearest mode:")
    for h in harmonics:
        print(f"  {h['stage']} {h['harmonic']} x f_m = {h['frequency_Hz']:8.1f} Hz -> mode {h['nearest_mode']} "
              f"({h['nearest_mode_Hz']:.1f} Hz)")
    return 0
