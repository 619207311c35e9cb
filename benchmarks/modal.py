"""Benchmarks of issue 17: damped modes, the FRF over 500 speeds, a 24-speed nonlinear sweep.

Called from ``benchmarks/run.py`` (``python benchmarks/run.py --only modal``). Each figure is set
against a baseline measured in the same run: the bare ``scipy.linalg.eig`` of the dense state
matrix (what the damped analysis costs on top of the eigen-solve), one time simulation of one
speed (what the FRF replaces), and the sweep's own serial compute time (what two workers save).
"""

from __future__ import annotations

import shutil
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from timing import best_of

ROOT = Path(__file__).resolve().parent.parent




def bench_modal() -> dict:
    """Damped modes of the 48-DOF train, FRF over 500 speeds, 24-speed nonlinear sweep on 2 workers."""
    import scipy.linalg

    import geardyn
    from geardyn.dynamics.frf import linearise, speed_response
    from geardyn.dynamics.modes import damped_modal_analysis
    from geardyn.sweep import SweepSpec, run_sweep

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", geardyn.GeardynWarning)
        train = geardyn.Train.from_case("paper")
        model = train.dynamic_model()
        case = ROOT / "examples" / "cases" / "paper-contact-loss.toml"
    n = model.n_dof

    # 1. damped modes against the bare eigen-solve of the dense state matrix
    def bare():
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -model.mean_stiffness_matrix() / model.mass[:, None]
        A[n:, n:] = -model.damping_matrix() / model.mass[:, None]
        scipy.linalg.eig(A)

    t_modes = best_of(lambda: damped_modal_analysis(model), 7)
    t_eig = best_of(bare, 7)

    # 2. FRF over 500 speeds (linearisation included) against one time simulation of one speed
    speeds = np.linspace(500, 12000, 500)
    t_frf = best_of(lambda: speed_response(model, speeds, 1800.0, harmonics=5), 3)
    lin = linearise(model, 5)
    t_frf_warm = best_of(lambda: speed_response(lin, speeds, 1800.0, harmonics=5), 3)
    train.simulate(0.01, 0.0, 20000.0, model=model)                       # compiled / cached
    t_sim = best_of(lambda: train.simulate(0.3, 0.1, 20000.0, model=model), 2)

    # 3. 24 speeds x (0.1 s transient + 0.3 s), contact loss on, 2 dask workers
    spec = SweepSpec.model_validate({
        "case": str(case), "simulation": {"duration_s": 0.3, "transient_s": 0.1, "sample_rate_Hz": 50000},
        "axes": {"stage": [1], "input_speed_rpm": list(np.arange(500.0, 12001.0, 500.0))},
        "store": {"signals": ["dte"]}})
    tmp = Path(tempfile.mkdtemp())
    try:
        t0 = time.perf_counter()
        rep = run_sweep(spec, tmp / "speeds.zarr", workers=2)
        t_sweep = time.perf_counter() - t0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    compute = float(np.nansum(rep.case_times_s))
    return {
        "name": "modal",
        "title": "Damped modes, FRF against speed and the nonlinear speed sweep (paper train, issue 17)",
        "rows": [
            ("damped modes of the 48-DOF train (best of 7)", f"{t_modes * 1e3:.1f} ms", "target < 50 ms"),
            ("baseline: scipy.linalg.eig of the dense 96 x 96 state matrix", f"{t_eig * 1e3:.1f} ms",
             f"modes / bare eig = {t_modes / t_eig:.1f} (the energies and shapes on top)"),
            ("FRF over 500 speeds, 2 stages x 5 harmonics, linearisation included", f"{t_frf:.2f} s",
             f"target < 2 s; {t_frf_warm:.2f} s with the linearised model reused"),
            ("baseline: one time simulation of one speed (0.1 s + 0.3 s, RK4)", f"{t_sim:.2f} s",
             f"500 speeds by simulation ~ {500 * t_sim / 60:.0f} min: {500 * t_sim / t_frf:.0f}x the FRF"),
            ("nonlinear sweep, 24 speeds x 0.3 s after 0.1 s, 2 workers", f"{t_sweep:.1f} s",
             f"{rep.done} done, {rep.failed} failed; target < 60 s"),
            ("its compute time summed over the cases (serial equivalent)", f"{compute:.1f} s",
             f"speed-up of 2 workers {compute / t_sweep:.2f}x (Dask start-up included)"),
        ],
    }
