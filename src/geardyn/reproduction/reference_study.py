"""Every number the reference study publishes, once.

The reference study is the paper whose method geardyn implements and goes beyond: a two-stage
herringbone (double-helical) gear train with tooth-root cracks and surface pitting, whose mesh
stiffness comes from the potential-energy method with slicing, checked against a finite-element
model, and whose 48-DOF lumped-parameter dynamics are compared with a test rig. The paper calls the
gears "miter gears"; they are herringbone gears. docs/theory.md describes it and lists where its
numbers cannot be reproduced and why.

These values are quoted beside geardyn's, never used as targets: no test asserts them and no model
is tuned to them. The tables and the report import them from here.
"""

from __future__ import annotations

__all__ = [
    "CRACK_PITTING_LADDER",
    "LADDER_LEVELS",
    "SEED_SIDEBANDS",
    "SEED_TABLE1",
    "SEED_TABLE3",
    "SEED_TABLE4",
    "SEED_TABLE7",
    "SEED_TABLE8",
    "SEED_TABLE9",
    "STAGE1_MEAN_STIFFNESS",
]

#: Table 1: relief-groove width [mm] -> (mean mesh stiffness [1e9 N/m], fluctuation [%]). Not
#: reproducible (docs/theory.md §5): with the blank width fixed, a wider groove shortens both
#: toothed halves, so the stiffness must fall, not rise.
SEED_TABLE1: dict[float, tuple[float, float]] = {0: (2.85, 14.2), 5: (2.92, 14.0), 10: (2.98, 13.8), 15: (3.05, 13.6)}

#: The stage-1 mean mesh stiffness the study's text quotes [1e9 N/m].
STAGE1_MEAN_STIFFNESS = 2.98

#: Table 3, (crack level, pitting level) -> (pitting reduction, crack reduction, total coupling
#: reduction, pitting influence ratio, crack influence ratio), all [%]. The ratios are
#: Delta_P / Delta_T and Delta_C / Delta_T (they need not sum to 100 %), the last four rows use other
#: crack reductions than the first twelve, and "severe" pitting is below "moderate" (docs/theory.md §6).
SEED_TABLE3: dict[tuple[str, str], tuple[float, float, float, float, float]] = {
    ("slight", "slight"): (1.66, 0.35, 2.01, 82.59, 17.41),
    ("transitional", "slight"): (1.66, 1.34, 2.89, 57.44, 46.37),
    ("moderate", "slight"): (1.66, 3.05, 4.66, 35.62, 65.45),
    ("severe", "slight"): (1.66, 6.76, 7.92, 20.96, 85.35),
    ("slight", "transitional"): (3.60, 0.35, 3.95, 91.14, 8.86),
    ("transitional", "transitional"): (3.60, 1.34, 4.85, 74.27, 27.63),
    ("moderate", "transitional"): (3.60, 3.05, 5.79, 62.18, 52.68),
    ("severe", "transitional"): (3.60, 6.76, 9.29, 38.75, 72.7),
    ("slight", "moderate"): (5.11, 0.35, 5.46, 93.59, 6.41),
    ("transitional", "moderate"): (5.11, 1.34, 6.08, 84.05, 22.04),
    ("moderate", "moderate"): (5.11, 3.05, 6.98, 73.21, 43.70),
    ("severe", "moderate"): (5.11, 6.76, 10.40, 49.13, 65.00),
    ("slight", "severe"): (5.10, 0.98, 6.08, 83.88, 16.12),
    ("transitional", "severe"): (5.10, 4.46, 9.05, 56.35, 49.28),
    ("moderate", "severe"): (5.10, 6.76, 10.40, 49.04, 65.00),
    ("severe", "severe"): (5.10, 14.5, 17.60, 28.98, 82.39),
}

#: Table 4: analytical and FE mean / minimum mesh stiffness [1e9 N/m], and the error [%].
SEED_TABLE4 = {"analytical": (2.98, 2.54), "fe": (2.91, 2.49), "error_percent": 2.4}

#: The coupling levels of Tables 7-9, and the fault of each: crack level (fraction of q_max) with
#: the pitting level of the same rank.
LADDER_LEVELS = ["healthy", "10%", "30%", "50%", "70%"]
CRACK_PITTING_LADDER = {"10%": (0.1, "slight"), "30%": (0.3, "transitional"), "50%": (0.5, "moderate"),
                        "70%": (0.7, "severe")}

#: Table 7: coupling level -> (stage-1 amplitude [µm], stage-2 amplitude [µm]).
SEED_TABLE7 = {"healthy": (0.50, 1.25), "10%": (0.60, 1.77), "30%": (0.71, 2.43), "50%": (0.84, 3.57),
               "70%": (1.16, 6.02)}
#: Table 8: coupling level -> (stage-1, stage-2 maximum y displacement [µm]).
SEED_TABLE8 = {"healthy": (0.52, 1.28), "10%": (0.62, 1.80), "30%": (0.73, 2.48), "50%": (0.86, 3.62),
               "70%": (1.18, 6.10)}
#: Table 9: coupling level -> (theoretical, experimental maximum displacement [µm], error [%]).
SEED_TABLE9 = {"healthy": (1.28, 1.35, 5.2), "10%": (1.80, 1.92, 6.3), "30%": (2.48, 2.65, 6.4),
               "50%": (3.62, 3.88, 6.7), "70%": (6.10, 6.55, 6.9)}
#: Sideband spacings of the faulty stages [Hz].
SEED_SIDEBANDS = {"stage1": 30.0, "stage2": 12.5}
