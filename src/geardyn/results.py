"""Result objects of analyses: they summarise, plot and save themselves."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from geardyn.analysis.spectra import amplitude_spectrum, largest_peaks
from geardyn.dynamics.assembly import DynamicModel

__all__ = ["SimulationResult"]


@dataclass(frozen=True)
class SimulationResult:
    """Time response of a train.

    Attributes
    ----------
    model : DynamicModel
    time : ndarray, shape (S,)  [s]
    q : ndarray, shape (S, n)
        Displacements [m] and rotations [rad] of every DOF (``model.dof_names``).
    delta : ndarray, shape (S, meshes)
        Dynamic transmission error of each half mesh [m] (positive = compression).
    force : ndarray, shape (S, meshes)
        Dynamic mesh force of each half mesh [N].
    sample_rate : float  [Hz]
    info : dict
    """

    model: DynamicModel
    time: np.ndarray
    q: np.ndarray
    delta: np.ndarray
    force: np.ndarray
    sample_rate: float
    info: dict = field(default_factory=dict)

    def dof(self, name: str) -> np.ndarray:
        """Time series of one DOF by name, e.g. ``"stage2.gear.L.y"`` [m or rad]."""
        return self.q[:, self.model.dof_index(name)]

    @cached_property
    def stages(self) -> list[int]:
        return sorted({m.stage for m in self.model.meshes})

    def stage_meshes(self, stage: int) -> list[int]:
        return [i for i, m in enumerate(self.model.meshes) if m.stage == stage]

    def stage_dte(self, stage: int) -> np.ndarray:
        """Dynamic transmission error of a stage: the mean over its halves [m]."""
        return self.delta[:, self.stage_meshes(stage)].mean(axis=1)

    def spectrum(self, signal: str | np.ndarray = "dte", stage: int = 1):
        """Hann-windowed amplitude spectrum of the stage DTE (``"dte"``), a DOF name, or an array.

        Returns
        -------
        (frequency [Hz], amplitude [signal unit])
        """
        if isinstance(signal, str):
            x = self.stage_dte(stage) if signal == "dte" else self.dof(signal)
        else:
            x = np.asarray(signal)
        return amplitude_spectrum(x, self.sample_rate)

    def stage_summary(self, stage: int) -> dict:
        """Per-stage figures of the CLI's JSON (micrometres where the key says ``_um``)."""
        meshes = self.stage_meshes(stage)
        dte = self.stage_dte(stage)
        f, a = self.spectrum("dte", stage)
        prefix = self.model.meshes[meshes[0]].name.rsplit(".", 1)[0]
        gears = {}
        for member in ("pinion", "gear"):
            names = [n for n in self.model.dof_names if n.startswith(f"{prefix}.{member}") and n.endswith(".y")]
            ys = np.stack([self.dof(n) for n in names])
            dyn = ys - ys.mean(axis=1, keepdims=True)
            gears[member] = {
                "max_y_displacement_um": float(np.abs(dyn).max() * 1e6),
                "y_amplitude_um": float((ys.max(axis=1) - ys.min(axis=1)).max() / 2 * 1e6),
                "y_mean_um": float(ys.mean() * 1e6),
            }
        return {
            "stage": prefix,
            "mesh_frequency_Hz": self.model.meshes[meshes[0]].mesh_frequency,
            "dte_mean_um": float(dte.mean() * 1e6),
            "dte_peak_to_peak_um": float((dte.max() - dte.min()) * 1e6),
            "mesh_force_mean_N": float(self.force[:, meshes].sum(axis=1).mean()),
            "gears": gears,
            "max_y_displacement_um": {k: v["max_y_displacement_um"] for k, v in gears.items()},
            "largest_peaks": [{"frequency_Hz": fr, "amplitude_um": amp * 1e6}
                              for fr, amp in largest_peaks(f, a, 3, f_min=1.0)],
        }

    def summary(self) -> dict:
        """JSON-ready summary: every stage plus the run's figures."""
        return {
            "stages": [self.stage_summary(k) for k in self.stages],
            "duration_s": float(self.time[-1] - self.time[0] + 1 / self.sample_rate),
            "sample_rate_Hz": self.sample_rate,
            "dof": self.model.n_dof,
            "method": self.info.get("method"),
            "steps": self.info.get("steps"),
            "wall_time_s": self.info.get("wall_time_s"),
        }

    def to_dataset(self):
        """:class:`xarray.Dataset` with dims ``time``, ``dof`` and ``mesh``; attributes carry the case."""
        import xarray as xr

        from geardyn import __version__

        mesh_names = [m.name for m in self.model.meshes]
        ds = xr.Dataset(
            {
                "displacement": (("time", "dof"), self.q, {"units": "m or rad", "long_name": "DOF displacement"}),
                "dte": (("time", "mesh"), self.delta, {"units": "m", "long_name": "dynamic transmission error"}),
                "mesh_force": (("time", "mesh"), self.force, {"units": "N", "long_name": "dynamic mesh force"}),
            },
            coords={"time": ("time", self.time, {"units": "s"}), "dof": self.model.dof_names, "mesh": mesh_names},
            attrs={"geardyn_version": __version__, "case": str(self.info.get("case", "")),
                   "case_json": str(self.info.get("case_json", "")),
                   "method": str(self.info.get("method", "")), "sample_rate_Hz": self.sample_rate,
                   "transient_s": float(self.info.get("transient_s", 0.0))},
        )
        return ds

    def to_netcdf(self, path) -> None:
        """Write :meth:`to_dataset` to NetCDF atomically."""
        from geardyn.io.results import write_netcdf

        write_netcdf(self.to_dataset(), path)

    def plot(self, stage: int | None = None, f_max: float | None = None):
        """Time response (DTE of each stage) and its spectrum; returns the matplotlib figure."""
        import matplotlib.pyplot as plt

        stages = self.stages if stage is None else [stage]
        fig, axes = plt.subplots(len(stages), 2, figsize=(11, 3.2 * len(stages)), squeeze=False)
        for row, k in zip(axes, stages):
            dte = self.stage_dte(k) * 1e6
            row[0].plot(self.time, dte, lw=0.6)
            row[0].set_xlabel("time [s]")
            row[0].set_ylabel("DTE [um]")
            fm = self.model.meshes[self.stage_meshes(k)[0]].mesh_frequency
            row[0].set_title(f"stage {k}: dynamic transmission error")
            f, a = self.spectrum("dte", k)
            row[1].plot(f, a * 1e6, lw=0.6)
            for h in (1, 2, 3):
                row[1].axvline(h * fm, color="C3", lw=0.5, ls=":")
            row[1].set_xlim(0, f_max or 3.5 * fm)
            row[1].set_xlabel("frequency [Hz]")
            row[1].set_ylabel("amplitude [um]")
            row[1].set_title(f"stage {k}: spectrum (dotted: mesh harmonics)")
        fig.tight_layout()
        return fig
