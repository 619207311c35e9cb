"""``geardyn reproduce``: rebuild the seed paper's results with geardyn and compare them.

Runs the whole pipeline on the built-in ``paper`` case and writes ``report.html`` (one
self-contained file: figures embedded as PNG data, readable offline) and ``results.json`` (every
table as numbers). Each of the seed's results stands beside geardyn's, with the difference and a
sentence where they differ and why (docs/theory.md, "Where the seed is wrong").
"""

from __future__ import annotations

import base64
import html
import io
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from geardyn import __version__
from geardyn.analysis.spectra import find_sideband_spacing, largest_peaks, sideband_family
from geardyn.errors import GeardynWarning
from geardyn.faults import CRACK_LEVELS, PITTING_LEVELS, RootCrack, ToothFault, engagement_window
from geardyn.io.results import json_default, write_atomic
from geardyn.studies import SEED_TABLE1, fault_table, groove_width_study, iso_comparison
from geardyn.train import Train

__all__ = ["reproduce", "SEED_TABLE7", "SEED_TABLE8", "SEED_TABLE9", "SEED_TABLE4", "SEED_SIDEBANDS"]

LEVELS = ["healthy", "10%", "30%", "50%", "70%"]
#: Seed Table 7: coupling level -> (stage-1 amplitude [um], stage-2 amplitude [um]).
SEED_TABLE7 = {"healthy": (0.50, 1.25), "10%": (0.60, 1.77), "30%": (0.71, 2.43), "50%": (0.84, 3.57),
               "70%": (1.16, 6.02)}
#: Seed Table 8: coupling level -> (stage-1, stage-2 maximum y displacement [um]).
SEED_TABLE8 = {"healthy": (0.52, 1.28), "10%": (0.62, 1.80), "30%": (0.73, 2.48), "50%": (0.86, 3.62),
               "70%": (1.18, 6.10)}
#: Seed Table 9: coupling level -> (theoretical, experimental maximum displacement [um], error [%]).
SEED_TABLE9 = {"healthy": (1.28, 1.35, 5.2), "10%": (1.80, 1.92, 6.3), "30%": (2.48, 2.65, 6.4),
               "50%": (3.62, 3.88, 6.7), "70%": (6.10, 6.55, 6.9)}
#: Seed Table 4: analytical and FE mean / minimum mesh stiffness [1e9 N/m], error [%].
SEED_TABLE4 = {"analytical": (2.98, 2.54), "fe": (2.91, 2.49), "error_percent": 2.4}
#: Seed sideband spacings [Hz].
SEED_SIDEBANDS = {"stage1": 30.0, "stage2": 12.5}

#: The coupled fault ladder of the seed's Tables 7-9 (crack level with the pitting level of the same rank).
LADDER = {"10%": (0.1, "slight"), "30%": (0.3, "transitional"), "50%": (0.5, "moderate"), "70%": (0.7, "severe")}

SETTINGS = {
    "quick": {"slices": 32, "positions": 128, "duration": 0.4, "transient": 0.1, "fe_positions": 5,
              "fe_mesh": 0.2e-3, "fe_stages": [1]},
    # 1.2 s (and 0.4 s) hold whole periods of the paper train's shaft and mesh frequencies (30, 12.5,
    # 4.17, 750, 312.5 Hz: common period 1.2 s), so their lines fall on bins and leak nothing
    "full": {"slices": 64, "positions": 256, "duration": 1.2, "transient": 0.3, "fe_positions": 9,
             "fe_mesh": 0.1e-3, "fe_stages": [1, 2]},
}


class _Steps:
    """Progress bar on stderr and per-step wall times."""

    def __init__(self, names, show):
        self.names, self.show, self.times, self.i = names, show, {}, 0

    def run(self, name, func):
        if self.show:
            done = "#" * int(30 * self.i / len(self.names))
            print(f"\rreproduce [{done:<30}] {self.i}/{len(self.names)} {name:<28}", end="", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        out = func()
        self.times[name] = time.perf_counter() - t0
        self.i += 1
        if self.show and self.i == len(self.names):
            print(f"\rreproduce [{'#' * 30}] {self.i}/{len(self.names)} {'done':<28}", file=sys.stderr)
        return out


def _png(fig) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _fault(level):
    p, pit = LADDER[level]
    return [ToothFault("pinion", 0, (0,), RootCrack(p), pit)]


def reproduce(out_dir="geardyn-report", quick: bool = False, progress: bool = True) -> dict:
    """Rebuild the seed's tables and figures; write ``report.html`` and ``results.json`` into ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
    quick : bool
        Coarser grids and shorter simulations (under 3 minutes on two cores).
    progress : bool
        Progress bar on stderr.

    Returns
    -------
    dict
        The contents of ``results.json``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = SETTINGS["quick" if quick else "full"]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    warnings.simplefilter("ignore", GeardynWarning)
    train = Train.from_case("paper")
    results: dict = {"geardyn_version": __version__, "mode": "quick" if quick else "full", "settings": {
        k: v for k, v in cfg.items()}}
    figures: dict[str, str] = {}
    steps = _Steps(["Table 1 (relief groove)", "ISO 6336-1", "Table 3 (faults)", "TVMS figure",
                    "Table 4 (FE check)", "dynamics: healthy", "dynamics: faulty ladder", "sidebands",
                    "figures"], progress)

    # --- Table 1 ------------------------------------------------------------------------------
    def table1():
        rows = groove_width_study(train.stage(1), [0, 5, 10, 15], slices=cfg["slices"], positions=cfg["positions"])
        return {"stage": "stage1", "rows": rows}

    results["table1"] = steps.run("Table 1 (relief groove)", table1)

    # --- ISO ------------------------------------------------------------------------------------
    def iso():
        rows = []
        for st in train.stages:
            k = st.mesh_stiffness(slices=cfg["slices"], positions=cfg["positions"], faults=())
            row = {"stage": st.name, "mean_N_per_m": k.mean, "min_N_per_m": k.min, "max_N_per_m": k.max,
                   "fluctuation_percent": k.fluctuation_percent}
            row.update(iso_comparison(st, k))
            rows.append(row)
        return rows

    results["iso"] = steps.run("ISO 6336-1", iso)

    # --- Table 3 --------------------------------------------------------------------------------
    results["table3"] = steps.run("Table 3 (faults)", lambda: {
        "stage": "stage1", "instant": "t1",
        "rows": fault_table(train.stage(1), positions=cfg["positions"], slices=cfg["slices"], instant="t1"),
        "rows_max": fault_table(train.stage(1), positions=cfg["positions"], slices=cfg["slices"], instant="max")})

    # --- TVMS figure ----------------------------------------------------------------------------
    def tvms_figure():
        st = train.stage(1)
        h = st.mesh_stiffness(slices=cfg["slices"], positions=cfg["positions"] // 2, periods=25, faults=())
        fig, ax = plt.subplots(figsize=(10, 3.6))
        ax.plot(h.time * 1e3, h.total / 1e9, color="0.4", lw=0.8, label="healthy")
        for level in ("10%", "50%", "70%"):
            k = st.mesh_stiffness(slices=cfg["slices"], pinion_angle=h.angle, faults=_fault(level))
            ax.plot(k.time * 1e3, k.total / 1e9, lw=0.8, label=f"{level} crack + {LADDER[level][1]} pitting")
        w = engagement_window(st.geometry, "pinion", 0, 8) / st.pinion_speed * 1e3
        ax.axvspan(w[0], w[-1], color="C3", alpha=0.1, label="faulty tooth in mesh")
        ax.set_xlim(0, h.time[-1] * 1e3)
        ax.set_xlabel("time [ms]")
        ax.set_ylabel("mesh stiffness [10$^9$ N/m]")
        ax.set_title("Stage 1 TVMS over one pinion revolution (faulty tooth 0, left half)")
        ax.legend(fontsize="x-small", loc="lower right")
        figures["tvms"] = _png(fig)

    steps.run("TVMS figure", tvms_figure)

    # --- Table 4 --------------------------------------------------------------------------------
    def table4():
        from geardyn.fe.check import fe_check, transverse_slice

        rows = []
        try:
            for k in cfg["fe_stages"]:
                st = train.stage(k)
                r = fe_check(transverse_slice(st.geometry.pinion), transverse_slice(st.geometry.gear),
                             st.pinion_material, st.geometry.half_face_width, cfg["fe_positions"], cfg["fe_mesh"],
                             crack_level=0.5)
                rows.append({"stage": st.name, **{key: v for key, v in r.items() if not isinstance(v, (list, dict))}})
        except ImportError as err:       # gmsh / scikit-fem missing (or their native libraries)
            return {"error": str(err), "rows": [], "seed": SEED_TABLE4}
        return {"rows": rows, "seed": SEED_TABLE4}

    results["table4"] = steps.run("Table 4 (FE check)", table4)

    # --- dynamics -------------------------------------------------------------------------------
    runs = {}

    def healthy():
        runs["healthy"] = train.simulate(cfg["duration"], cfg["transient"], faults={})

    steps.run("dynamics: healthy", healthy)

    def ladder():
        for level in LEVELS[1:]:
            for stage in (1, 2):
                runs[(level, stage)] = train.simulate(cfg["duration"], cfg["transient"], faults={stage: _fault(level)})

    steps.run("dynamics: faulty ladder", ladder)

    def y_figures(run, stage):
        # The seed's "gear pair vibrates between -37.3 and -36.3 um" is a relative (mesh)
        # displacement: geardyn's dynamic transmission error of the stage.
        dte = run.stage_dte(stage) * 1e6
        return float(np.ptp(dte) / 2), float(np.abs(dte - dte.mean()).max())

    t7, t8, t9 = [], [], []
    for level in LEVELS:
        vals = [y_figures(runs["healthy"] if level == "healthy" else runs[(level, st)], st) for st in (1, 2)]
        base = [y_figures(runs["healthy"], st) for st in (1, 2)]
        seed7, seed8, seed9 = SEED_TABLE7[level], SEED_TABLE8[level], SEED_TABLE9[level]
        t7.append({"level": level, "stage1_amplitude_um": vals[0][0], "stage2_amplitude_um": vals[1][0],
                   "stage1_increase_percent": (vals[0][0] / base[0][0] - 1) * 100,
                   "stage2_increase_percent": (vals[1][0] / base[1][0] - 1) * 100,
                   "seed_stage1_amplitude_um": seed7[0], "seed_stage2_amplitude_um": seed7[1]})
        t8.append({"level": level, "stage1_max_displacement_um": vals[0][1], "stage2_max_displacement_um": vals[1][1],
                   "seed_stage1_max_displacement_um": seed8[0], "seed_stage2_max_displacement_um": seed8[1]})
        t9.append({"level": level, "model_um": vals[1][1], "seed_theoretical_um": seed9[0],
                   "seed_experimental_um": seed9[1], "error_vs_seed_experiment_percent": (vals[1][1] / seed9[1] - 1) * 100,
                   "seed_error_percent": seed9[2]})
    results["table7"] = {"rows": t7, "quantity": "half the peak-to-peak dynamic transmission error of the stage"}
    results["table8"] = {"rows": t8, "quantity": "largest |DTE - mean| of the stage"}
    results["table9"] = {"rows": t9, "quantity": "stage-2 maximum displacement (Table 8) against the seed's measurement"}

    # --- sidebands ------------------------------------------------------------------------------
    def sidebands():
        rows = []
        shafts = [st.pinion_speed / (2 * np.pi) for st in train.stages] + [train.stages[-1].gear_speed / (2 * np.pi)]
        for stage in (1, 2):
            st = train.stage(stage)
            for label, run in (("healthy", runs["healthy"]), ("70%", runs[("70%", stage)])):
                f, a = run.spectrum("dte", stage)
                spacing = find_sideband_spacing(f, a, st.mesh_frequency, shafts)
                fam = sideband_family(f, a, st.mesh_frequency, spacing, 6)
                rows.append({"stage": st.name, "case": label, "mesh_frequency_Hz": st.mesh_frequency,
                             "spacing_Hz": spacing if fam["count"] else None, "count": fam["count"],
                             "first_order_um": [x * 1e6 for x in fam["amplitudes"][0]],
                             "carrier_um": fam["carrier_amplitude"] * 1e6,
                             "seed_spacing_Hz": SEED_SIDEBANDS[st.name]})
        return rows

    results["sidebands"] = steps.run("sidebands", sidebands)

    # --- figures ----------------------------------------------------------------------------------
    def more_figures():
        fig, axes = plt.subplots(2, 2, figsize=(11, 6))
        for row, stage in zip(axes, (1, 2)):
            for label, run in (("healthy", runs["healthy"]), ("70 % + severe", runs[("70%", stage)])):
                tt = run.time - run.time[0]
                sel = tt < 0.1 if stage == 1 else tt < 0.25
                row[0].plot(tt[sel], run.stage_dte(stage)[sel] * 1e6, lw=0.5, label=label)
                f, a = run.spectrum("dte", stage)
                row[1].plot(f, a * 1e6, lw=0.6, label=label)
            fm = train.stage(stage).mesh_frequency
            spacing = 30.0 if stage == 1 else 12.5
            for h in (1, 2, 3):
                row[1].axvline(h * fm, color="k", ls=":", lw=0.6)
                for k in (1, 2, 3):
                    for sgn in (-1, 1):
                        row[1].axvline(h * fm + sgn * k * spacing, color="C3", ls="--", lw=0.3)
            row[1].set_xlim(0.5 * fm, 3.3 * fm)
            row[1].set_yscale("log")
            row[1].set_ylim(1e-6, 5)
            row[0].set_title(f"stage {stage}: DTE, fault on the stage-{stage} pinion")
            row[1].set_title(f"stage {stage}: spectrum (dotted: harmonics, dashed: sidebands)")
            row[0].set_xlabel("time [s]")
            row[0].set_ylabel("DTE [um]")
            row[1].set_xlabel("frequency [Hz]")
            row[1].set_ylabel("amplitude [um]")
            row[0].legend(fontsize="x-small")
        fig.tight_layout()
        figures["response"] = _png(fig)
        fig, ax = plt.subplots(figsize=(7, 3.6))
        x = np.arange(len(LEVELS))
        for key, label in (("stage1_max_displacement_um", "stage 1"), ("stage2_max_displacement_um", "stage 2")):
            ax.plot(x, [r[key] for r in t8], "o-", label=f"geardyn {label}")
            ax.plot(x, [r["seed_" + key] for r in t8], "s--", alpha=0.6, label=f"seed {label}")
        ax.set_xticks(x, LEVELS)
        ax.set_xlabel("crack-pitting coupling level")
        ax.set_ylabel("max |DTE - mean| [um]")
        ax.set_yscale("log")
        ax.set_title("Response against severity (Table 8 analog)")
        ax.legend(fontsize="x-small")
        fig.tight_layout()
        figures["severity"] = _png(fig)

    steps.run("figures", more_figures)
    results["step_times_s"] = steps.times
    results["total_time_s"] = float(sum(steps.times.values()))
    write_atomic(out / "results.json", lambda p: p.write_text(json.dumps(results, indent=1, default=json_default)))
    write_atomic(out / "report.html", lambda p: p.write_text(_html(results, figures), encoding="utf-8"))
    return results


def _fmt(v, digits=3):
    if v is None:
        return "–"
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(v)
    if isinstance(v, (float, np.floating)):
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.4g}"
    return html.escape(str(v))


def _table(headers, rows):
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _diff(a, b):
    return None if a is None or b in (None, 0) else (a - b) / b * 100


def _html(r: dict, figures: dict) -> str:
    t1 = r["table1"]["rows"]
    sec = []
    sec.append("<h2>Summary</h2>" + _table(
        ["result", "seed", "geardyn", "note"],
        [["stage-1 mean mesh stiffness [10⁹ N/m]", 2.98, r["iso"][0]["mean_N_per_m"] / 1e9,
          "geardyn is within 4 % of ISO 6336-1; the seed's value is ~3.7 x both"],
         ["ISO 6336-1 stage 1 [10⁹ N/m]", None, r["iso"][0]["iso_mesh_stiffness_N_per_m"] / 1e9, "independent check"],
         ["stiffness drop, 70 % crack + severe pitting [%]", 17.6,
          r["table3"]["rows"][-1]["coupled_reduction_percent"], "at t1 (seed's instant); see Table 3"],
         ["sideband spacing stage 1 / stage 2 [Hz]", "30 / 12.5",
          f"{_fmt(r['sidebands'][1]['spacing_Hz'])} / {_fmt(r['sidebands'][3]['spacing_Hz'])}", "faulty pinion's shaft"],
         ["stage 2 responds more than stage 1", "yes",
          "yes" if r["table8"]["rows"][-1]["stage2_max_displacement_um"] > r["table8"]["rows"][-1]["stage1_max_displacement_um"]
          else "no", "70 % level"],
         ["FE check: analytical vs FE mean", "+2.4 %",
          f"{_fmt(r['table4']['rows'][0]['error_mean_percent']) if r['table4']['rows'] else '–'} %",
          "docs/fe-check.md explains the gap"]]))
    sec.append("<h2>Table 1 — relief-groove width</h2><p>Blank width fixed at 43 mm. A wider groove "
               "shortens both toothed halves, so the stiffness must fall; the seed's rising values cannot come from "
               "this geometry (MODEL.md §3.4).</p>" + _table(
                   ["L_t [mm]", "geardyn mean [10⁹ N/m]", "seed mean", "difference [%]", "geardyn fluct. [%]",
                    "seed fluct. [%]"],
                   [[x["groove_width_mm"], x["mean_N_per_m"] / 1e9, SEED_TABLE1[x["groove_width_mm"]][0],
                     _diff(x["mean_N_per_m"] / 1e9, SEED_TABLE1[x["groove_width_mm"]][0]), x["fluctuation_percent"],
                     SEED_TABLE1[x["groove_width_mm"]][1]] for x in t1]))
    sec.append("<h2>ISO 6336-1 beside the potential-energy result</h2>" + _table(
        ["stage", "PE mean [10⁹ N/m]", "ISO [10⁹ N/m]", "PE / ISO (per unit width)", "fluctuation [%]"],
        [[x["stage"], x["mean_N_per_m"] / 1e9, x["iso_mesh_stiffness_N_per_m"] / 1e9, x["pe_to_iso_ratio"],
          x["fluctuation_percent"]] for x in r["iso"]]))
    pits = "".join(f"<li>{k}: {n} pits, radius {rad * 1e3:g} mm, depth {d * 1e3:g} mm</li>"
                   for k, (n, rad, d) in PITTING_LEVELS.items())
    sec.append(f"<h2>Tables 2 and 3 — pitting levels and crack × pitting reductions</h2><p>Pitting levels (seed "
               f"Table 2), laid out on the pitch line and 2.5 R above it:</p><ul>{pits}</ul><p>Crack levels: "
               f"{', '.join(f'{k} {v:.0%}' for k, v in CRACK_LEVELS.items())} of q_max. Reductions of the stage-1 "
               "stiffness at t1 (the faulty tooth's contact line meets the first pit); seed values in brackets. The "
               "influence ratios are Δ_P/Δ_T and Δ_C/Δ_T and need not sum to 100 %. The orderings the seed states hold "
               "(pitting dominates at the slight crack, the crack at 70 %); the magnitudes at t1 are smaller, because "
               "the inclined contact line crosses one pit at a time. At the instant of the largest drop (second table) "
               "they are close to the seed's.</p>" + _table(
                   ["crack", "pitting", "pitting %", "crack %", "coupled %", "pit. infl. %", "crack infl. %", "case"],
                   [[x["crack"], x["pitting"],
                     f"{x['pitting_reduction_percent']:.2f} ({x['seed_pitting_reduction_percent']})",
                     f"{x['crack_reduction_percent']:.2f} ({x['seed_crack_reduction_percent']})",
                     f"{x['coupled_reduction_percent']:.2f} ({x['seed_coupled_reduction_percent']})",
                     f"{x['pitting_influence_percent']:.1f} ({x['seed_pitting_influence_percent']})",
                     f"{x['crack_influence_percent']:.1f} ({x['seed_crack_influence_percent']})",
                     x["coupling_case"]] for x in r["table3"]["rows"]])
               + "<p>At the instant of the largest coupled drop:</p>" + _table(
                   ["crack", "pitting", "pitting %", "crack %", "coupled %"],
                   [[x["crack"], x["pitting"], x["pitting_reduction_percent"], x["crack_reduction_percent"],
                     x["coupled_reduction_percent"]] for x in r["table3"]["rows_max"]]))
    sec.append(f'<h2>TVMS, healthy and faulty</h2><img alt="TVMS" src="data:image/png;base64,{figures["tvms"]}">')
    t4 = r["table4"]
    if not t4["rows"]:
        sec.append("<h2>Table 4 — analytical against finite element</h2><p>Not run: "
                   f"{html.escape(t4.get('error', ''))}. Install them with <code>pip install gmsh scikit-fem</code>.</p>")
    if t4["rows"]:
        sec.append("<h2>Table 4 — analytical against finite element</h2><p>One transverse slice, gmsh + scikit-fem, "
                   "plane strain; the same linear Hertz term in both. <b>The two do not agree within 5 %</b>: the "
                   "Sainsot foundation term is far outside its fitted range for the seed's thin-rimmed pinion, and "
                   "the FE root fillet adds material (docs/fe-check.md). The seed's 2.4 % is for a stiffness ~3.7 x "
                   "this geometry's.</p>" + _table(
                       ["stage", "analytical mean", "FE mean", "error mean %", "analytical min", "FE min", "error min %",
                        "50 % crack reduction analytical / FE %", "mesh [mm]", "triangles"],
                       [[x["stage"], x["analytical_mean_N_per_m"] / 1e9, x["fe_mean_N_per_m"] / 1e9,
                         x["error_mean_percent"], x["analytical_min_N_per_m"] / 1e9, x["fe_min_N_per_m"] / 1e9,
                         x["error_min_percent"],
                         f"{x.get('reduction_analytical_percent', 0):.2f} / {x.get('reduction_fe_percent', 0):.2f}",
                         x["mesh_size_mm"], x["elements"]] for x in t4["rows"]]
                       + [["seed", 2.98, 2.91, 2.4, 2.54, 2.49, None, None, None, None]]))
    sec.append("<h2>Tables 7 and 8 — response against coupling level</h2><p>The fault (crack with the pitting of the "
               "same rank) sits on the pinion of the stage whose response is shown. The seed's \"gear pair vibrates "
               "between −37.3 and −36.3 µm\" is a relative mesh displacement, so geardyn compares its dynamic "
               "transmission error (Table 7: half its peak-to-peak; Table 8: its largest deviation from the mean; "
               "the bodies' own y displacements are in <code>geardyn simulate --json</code>). The seed's absolute amplitudes "
               "depend on damping, transmission error and supports it does not give, and its healthy static "
               "deflection (−37 µm) is inconsistent with any stiffness here (MODEL.md §10.10), so only the trends "
               "compare: growth with severity, stage 2 above stage 1.</p>" + _table(
                   ["level", "stage-1 amplitude [µm]", "seed", "increase %", "stage-2 amplitude [µm]", "seed",
                    "increase %"],
                   [[x["level"], x["stage1_amplitude_um"], x["seed_stage1_amplitude_um"], x["stage1_increase_percent"],
                     x["stage2_amplitude_um"], x["seed_stage2_amplitude_um"], x["stage2_increase_percent"]]
                    for x in r["table7"]["rows"]])
               + _table(["level", "stage-1 max [µm]", "seed", "stage-2 max [µm]", "seed"],
                        [[x["level"], x["stage1_max_displacement_um"], x["seed_stage1_max_displacement_um"],
                          x["stage2_max_displacement_um"], x["seed_stage2_max_displacement_um"]]
                         for x in r["table8"]["rows"]])
               + f'<img alt="severity" src="data:image/png;base64,{figures["severity"]}">')
    sec.append("<h2>Table 9 — model against the seed's experiment</h2><p>geardyn has no test rig: its stage-2 "
               "maximum displacement stands beside the seed's measured values. The difference is dominated by the "
               "seed's unreproducible absolute level; <code>geardyn compare</code> builds this table from real "
               "measurements.</p>" + _table(
                   ["level", "geardyn [µm]", "seed theory [µm]", "seed experiment [µm]", "geardyn vs experiment %",
                    "seed error %"],
                   [[x["level"], x["model_um"], x["seed_theoretical_um"], x["seed_experimental_um"],
                     x["error_vs_seed_experiment_percent"], x["seed_error_percent"]] for x in r["table9"]["rows"]]))
    sec.append("<h2>Sidebands</h2><p>Spacing found among the shaft frequencies (30, 12.5, 4.17 Hz) around the mesh "
               "frequency of the DTE spectrum; count = orders above both 10 × the band's noise floor and −60 dB of "
               "the carrier.</p>" + _table(
                   ["stage", "case", "f_m [Hz]", "spacing [Hz]", "seed spacing [Hz]", "orders", "first-order [µm]",
                    "carrier [µm]"],
                   [[x["stage"], x["case"], x["mesh_frequency_Hz"], x["spacing_Hz"], x["seed_spacing_Hz"], x["count"],
                     " / ".join(f"{v:.3g}" for v in x["first_order_um"]), x["carrier_um"]] for x in r["sidebands"]])
               + f'<img alt="response" src="data:image/png;base64,{figures["response"]}">')
    times = _table(["step", "wall time [s]"], [[k, v] for k, v in r["step_times_s"].items()])
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>geardyn: the seed paper rebuilt</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}}
table{{border-collapse:collapse;margin:0.6em 0;font-size:0.85em}}td,th{{border:1px solid #bbb;padding:2px 6px;
text-align:right}}th{{background:#eee}}img{{max-width:100%;display:block;margin:0.8em 0}}</style></head>
<body data-figures-ok="0" data-figures-total="0" data-console-errors="0">
<script>
(function () {{
  var errors = 0;
  function count() {{ errors++; document.body.setAttribute("data-console-errors", String(errors)); }}
  window.addEventListener("error", count);
  var original = console.error;
  console.error = function () {{ count(); return original.apply(console, arguments); }};
}})();
</script>
<h1>The seed paper rebuilt with geardyn {html.escape(__version__)}</h1>
<p>Two-stage herringbone (double-helical) gear train with tooth-root cracks and surface pitting. The seed calls the
gears "miter gears"; they are herringbone gears. Every geardyn number sits beside the seed's. Where they differ, a
sentence says why; docs/theory.md lists the seed's known inconsistencies. Mode: {html.escape(r["mode"])};
total time {r["total_time_s"]:.1f} s.</p>
{''.join(sec)}
<h2>Step times</h2>{times}
<script>
window.addEventListener("load", function () {{
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) {{ if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++; }}
  document.body.setAttribute("data-figures-ok", String(ok));
  document.body.setAttribute("data-figures-total", String(imgs.length));
}});
</script>
</body></html>
"""
