"""Fault sweeps on dask.distributed: a labelled Zarr dataset, written case by case, resumable.

A sweep file (TOML) names a base case and the axes to vary; every combination is one case. Cases
run on a ``dask.distributed`` cluster (a ``LocalCluster`` of worker processes by default, or an
existing scheduler). Only the client writes the Zarr store, one case region at a time, with the
case's ``status`` written last as its commit marker: a killed sweep leaves at most cases whose
marker is missing, and ``--resume`` recomputes exactly those. No case is ever written twice in
two places (each owns its region of the dataset). A case that fails (invalid parameters, a
diverging solve) is stored with its error and the sweep goes on.

Sweep file::

    case = "paper"                      # built-in name or path of the base case
    [simulation]
    duration_s = 0.2
    transient_s = 0.1
    sample_rate_Hz = 20000
    [axes]                              # every combination is a case
    stage = [1]
    crack_percent = [0, 30, 70]
    pitting = ["none", "severe"]
    faulty_gear = ["pinion"]
    half = ["left"]
    input_speed_rpm = [1800]
    input_torque_Nm = [200]
    noise_level = [0.0]                 # white noise, as a fraction of the acceleration RMS
    sensor = ["gear"]                   # body of the faulty stage whose y acceleration is recorded
    [store]
    signals = ["dte", "acceleration"]
    sensor_cutoff_Hz = 10000            # low-pass of the sensor transfer path (0: none)
    sensor_gain = 1.0
"""

from __future__ import annotations

import itertools
import time
import tomllib
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from geardyn.errors import CaseError, GeardynError, GeardynWarning

__all__ = ["AXES", "SweepSpec", "load_sweep", "open_sweep", "run_case", "run_sweep"]

AXES = ("stage", "crack_percent", "pitting", "faulty_gear", "half", "input_speed_rpm", "input_torque_Nm",
        "noise_level", "sensor")
STATUS_PENDING, STATUS_DONE, STATUS_FAILED = 0, 1, 2
SCALARS = ("tvms_mean_N_per_m", "tvms_min_N_per_m", "tvms_reduction_max_percent", "mesh_force_max_N",
           "mesh_force_min_N", "contact_loss_fraction")
INDICATORS = ("rms", "peak_to_peak", "crest_factor", "kurtosis", "fm0", "fm4", "m6a", "m8a", "na4", "nb4", "er")


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SimulationSpec(_Spec):
    duration_s: Annotated[float, Field(gt=0, le=100)] = 0.2
    transient_s: Annotated[float, Field(ge=0, le=100)] = 0.1
    sample_rate_Hz: Annotated[float, Field(gt=0, le=1e6)] = 20000.0


class AxesSpec(_Spec):
    stage: Annotated[list[int], Field(min_length=1)] = [1]
    crack_percent: Annotated[list[float], Field(min_length=1)] = [0.0]
    pitting: Annotated[list[str], Field(min_length=1)] = ["none"]
    faulty_gear: Annotated[list[Literal["pinion", "gear"]], Field(min_length=1)] = ["pinion"]
    half: Annotated[list[Literal["left", "right", "both"]], Field(min_length=1)] = ["left"]
    input_speed_rpm: Annotated[list[float], Field(min_length=1)] = [1800.0]
    input_torque_Nm: Annotated[list[float], Field(min_length=1)] = [200.0]
    noise_level: Annotated[list[float], Field(min_length=1)] = [0.0]
    sensor: Annotated[list[Literal["pinion", "gear"]], Field(min_length=1)] = ["gear"]


class StoreSpec(_Spec):
    signals: list[Literal["dte", "acceleration"]] = ["dte", "acceleration"]
    sensor_cutoff_Hz: Annotated[float, Field(ge=0)] = 10000.0
    sensor_gain: Annotated[float, Field(gt=0)] = 1.0


class SweepSpec(_Spec):
    """A validated sweep file."""

    case: str = "paper"
    simulation: SimulationSpec = SimulationSpec()
    axes: AxesSpec = AxesSpec()
    store: StoreSpec = StoreSpec()

    def coordinates(self) -> dict[str, list]:
        return {name: list(getattr(self.axes, name)) for name in AXES}

    def cases(self) -> list[dict]:
        """Every combination of the axes, in C order of the dataset's dims."""
        coords = self.coordinates()
        return [dict(zip(AXES, combo)) for combo in itertools.product(*coords.values())]


def builtin_sweeps() -> list[str]:
    folder = resources.files("geardyn") / "data" / "sweeps"
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))


def load_sweep(name_or_path) -> SweepSpec:
    """Load a sweep file by path or a built-in sweep by name (``paper-grid``)."""
    path = Path(name_or_path)
    if path.is_file():
        text, source = path.read_text(), str(path)
    elif str(name_or_path) in builtin_sweeps():
        text = (resources.files("geardyn") / "data" / "sweeps" / f"{name_or_path}.toml").read_text()
        source = f"built-in sweep '{name_or_path}'"
    else:
        raise CaseError(f"no sweep file or built-in sweep named '{name_or_path}' (built-in: {', '.join(builtin_sweeps())})")
    try:
        return SweepSpec.model_validate(tomllib.loads(text))
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"{source}: not valid TOML: {err}") from None
    except ValidationError as err:
        from geardyn.io.case import _format_validation_error

        raise CaseError(_format_validation_error(err, source)) from None


def _n_samples(spec: SweepSpec) -> int:
    return round(spec.simulation.duration_s * spec.simulation.sample_rate_Hz)


def run_case(spec_json: str, params: dict, index: int) -> dict:
    """Simulate one case; never raises (a failure comes back as ``{"error": ...}``).

    Deterministic: the measurement noise is seeded with the case index, so a case gives the same
    numbers on any worker and in a serial run.
    """
    t0 = time.perf_counter()
    try:
        return _run_case(SweepSpec.model_validate_json(spec_json), params, index, t0)
    except Exception as err:  # noqa: BLE001 - the failure is data, recorded with the case
        return {"error": f"{type(err).__name__}: {err}", "wall_time_s": time.perf_counter() - t0}


def _run_case(spec: SweepSpec, p: dict, index: int, t0: float) -> dict:
    from scipy.signal import butter, sosfiltfilt

    from geardyn.analysis.diagnose import diagnose
    from geardyn.faults import RootCrack, ToothFault, halves_of
    from geardyn.io.case import load_case
    from geardyn.train import Train

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GeardynWarning)
        case = load_case(spec.case)
        data = case.model_dump(exclude={"source"})
        data["operating"] = {"input_speed_rpm": p["input_speed_rpm"], "input_torque_Nm": p["input_torque_Nm"]}
        from geardyn.io.case import parse_case

        case = parse_case(data, f"{spec.case} (sweep case {index})")
        train = Train.from_case(case)
        stage = train.stage(int(p["stage"]))
        faults = []
        crack = RootCrack(p["crack_percent"] / 100) if p["crack_percent"] else None
        pitting = () if p["pitting"] == "none" else p["pitting"]
        if crack is not None or pitting:
            faults = [ToothFault(p["faulty_gear"], 0, halves_of(p["half"]), crack, pitting)]
        sim = spec.simulation
        result = train.simulate(sim.duration_s, sim.transient_s, sim.sample_rate_Hz, faults={stage.index: faults})
    out: dict = {"wall_time_s": 0.0}
    k = stage.mesh_stiffness(slices=32, positions=64, periods=stage.revolution_periods[p["faulty_gear"]],
                             faults=faults)
    k_h = stage.mesh_stiffness(slices=32, pinion_angle=k.angle, faults=())
    out["tvms_mean_N_per_m"] = k.mean
    out["tvms_min_N_per_m"] = k.min
    out["tvms_reduction_max_percent"] = float(((k_h.total - k.total) / k_h.total).max() * 100)
    out["dte"] = result.stage_dte(stage.index)
    # mesh force of the stage (all halves) and contact loss: a half is out of contact when its DTE
    # is at or below the backlash (its force is zero then, with contact loss on)
    meshes = result.stage_meshes(stage.index)
    total = result.force[:, meshes].sum(axis=1)
    b = np.array([result.model.meshes[i].backlash for i in meshes])
    out["mesh_force_max_N"] = float(total.max())
    out["mesh_force_min_N"] = float(total.min())
    out["contact_loss_fraction"] = float(np.mean(np.any(result.delta[:, meshes] <= b, axis=1)))
    # sensor: y acceleration of the chosen body's left half (spectral second derivative), a simple
    # transfer path (gain and a 4th-order low-pass), measurement noise
    prefix = result.model.meshes[result.stage_meshes(stage.index)[0]].name.rsplit(".", 1)[0]
    names = [n for n in result.model.dof_names if n.startswith(f"{prefix}.{p['sensor']}") and n.endswith(".y")]
    y = result.dof(names[0])
    spec_y = np.fft.rfft(y - y.mean())
    f = np.fft.rfftfreq(y.size, 1 / sim.sample_rate_Hz)
    acc = np.fft.irfft(-(2 * np.pi * f) ** 2 * spec_y, n=y.size) * spec.store.sensor_gain
    if 0 < spec.store.sensor_cutoff_Hz < sim.sample_rate_Hz / 2:
        acc = sosfiltfilt(butter(4, spec.store.sensor_cutoff_Hz, fs=sim.sample_rate_Hz, output="sos"), acc)
    if p["noise_level"] > 0:
        rng = np.random.default_rng(index)
        acc = acc + p["noise_level"] * np.sqrt(np.mean(acc**2)) * rng.standard_normal(acc.size)
    out["acceleration"] = acc
    diag = diagnose(acc, sim.sample_rate_Hz, "acceleration", stage.pinion_speed / (2 * np.pi),
                    stage.geometry.pinion.teeth)
    for name in INDICATORS:
        v = diag.indicators.get(name)
        out[name] = np.nan if v is None else float(v)
    out["wall_time_s"] = time.perf_counter() - t0
    return out


@dataclass
class SweepReport:
    """What a sweep run did."""

    total: int
    done: int
    failed: int
    skipped: int
    wall_time_s: float
    case_times_s: list = field(default_factory=list)


def _skeleton(spec: SweepSpec):
    import xarray as xr

    coords = spec.coordinates()
    shape = tuple(len(v) for v in coords.values())
    n = _n_samples(spec)
    dims = AXES
    data = {
        "status": (dims, np.zeros(shape, dtype="i1"), {"meaning": "0 pending, 1 done, 2 failed"}),
        "error": (dims, np.full(shape, "", dtype="<U200")),
        "wall_time_s": (dims, np.full(shape, np.nan), {"units": "s"}),
        "tvms_mean_N_per_m": (dims, np.full(shape, np.nan), {"units": "N/m"}),
        "tvms_min_N_per_m": (dims, np.full(shape, np.nan), {"units": "N/m"}),
        "tvms_reduction_max_percent": (dims, np.full(shape, np.nan), {"units": "%"}),
        "mesh_force_max_N": (dims, np.full(shape, np.nan), {"units": "N"}),
        "mesh_force_min_N": (dims, np.full(shape, np.nan), {"units": "N"}),
        "contact_loss_fraction": (dims, np.full(shape, np.nan),
                                  {"meaning": "share of samples with a half mesh out of contact"}),
    }
    for name in INDICATORS:
        data[name] = (dims, np.full(shape, np.nan))
    time_coord = spec.simulation.transient_s + (np.arange(n) + 1) / spec.simulation.sample_rate_Hz
    for sig, unit in (("dte", "m"), ("acceleration", "m/s^2")):
        if sig in spec.store.signals:
            data[sig] = (dims + ("time",), np.full(shape + (n,), np.nan, dtype="f4"), {"units": unit})
    from geardyn import __version__

    ds = xr.Dataset(data, coords={**coords, "time": ("time", time_coord, {"units": "s"})},
                    attrs={"sweep_json": spec.model_dump_json(), "geardyn_version": __version__})
    return ds


def _chunks(ds):
    enc = {}
    for name, var in ds.data_vars.items():
        enc[name] = {"chunks": tuple(1 for _ in AXES) + tuple(var.shape[len(AXES):])}
    return enc


def _open_or_create(spec: SweepSpec, store: Path, resume: bool):
    import xarray as xr

    leftover = store.with_name(store.name + ".creating")
    if leftover.exists():                      # a run killed while creating the store
        import shutil

        shutil.rmtree(leftover)
    if store.exists():
        if not resume:
            raise GeardynError(f"{store} exists: resume it, or choose another store", parameter="resume")
        ds = xr.open_zarr(store, consolidated=False)
        if ds.attrs.get("sweep_json") != spec.model_dump_json():
            raise GeardynError(f"{store} holds a different sweep; it cannot be resumed with this sweep file")
        status = ds["status"].values.copy()
        ds.close()
        return status
    ds = _skeleton(spec)
    tmp = store.with_name(store.name + ".creating")
    ds.to_zarr(tmp, mode="w", encoding=_chunks(ds), consolidated=False, zarr_format=2)
    tmp.rename(store)                          # the store appears whole or not at all
    return ds["status"].values.copy()


def _write_case(group, spec: SweepSpec, pos: tuple, result: dict):
    """Write one case's region through the open zarr group; the status marker last (the commit)."""
    n = _n_samples(spec)
    failed = "error" in result
    group["wall_time_s"][pos] = result.get("wall_time_s", np.nan)
    group["error"][pos] = result.get("error", "")[:200]
    for name in SCALARS + INDICATORS:
        group[name][pos] = np.nan if failed else result[name]
    for sig in spec.store.signals:
        row = np.full(n, np.nan, dtype="f4")
        if not failed:
            row[:] = np.asarray(result[sig], dtype="f4")[:n]
        group[sig][pos] = row
    group["status"][pos] = STATUS_FAILED if failed else STATUS_DONE


def run_sweep(spec: SweepSpec, store, *, workers: int | None = 2, scheduler: str | None = None,
              resume: bool = False, progress: Callable[[float], None] | None = None, client=None,
              serial: bool = False) -> SweepReport:
    """Run every pending case of ``spec`` and store it in the Zarr ``store``.

    Parameters
    ----------
    spec : SweepSpec
    store : path of the ``.zarr`` directory
    workers : int
        Worker processes of the default ``LocalCluster`` (one thread each).
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:port``) instead of a local cluster.
    resume : bool
        Continue an existing store: finished and failed cases are kept, the rest run.
    progress : callable, optional
        Called with the fraction of cases done, in ``[0, 1]``, after each case.
    client : distributed.Client, optional
        Use this client (tests).
    serial : bool
        No Dask at all: run the cases one after the other in this process.
    """
    store = Path(store)
    t0 = time.perf_counter()
    status = _open_or_create(spec, store, resume)
    cases = spec.cases()
    shape = status.shape
    pending = [(i, c) for i, c in enumerate(cases) if status.flat[i] == STATUS_PENDING]
    report = SweepReport(len(cases), 0, 0, len(cases) - len(pending), 0.0)
    spec_json = spec.model_dump_json()

    import zarr

    group = zarr.open_group(str(store), mode="r+", zarr_format=2)
    arrays = {name: group[name] for name in group.array_keys()}

    def record(i, result):
        pos = np.unravel_index(i, shape)
        _write_case(arrays, spec, tuple(int(x) for x in pos), result)
        if "error" in result:
            report.failed += 1
        else:
            report.done += 1
        report.case_times_s.append(result.get("wall_time_s", np.nan))
        if progress is not None:
            progress((report.done + report.failed + report.skipped) / len(cases))

    if serial:
        for i, c in pending:
            record(i, run_case(spec_json, c, i))
    else:
        from distributed import Client, LocalCluster, as_completed

        own_cluster = own_client = None
        if client is None:
            if scheduler:
                client = own_client = Client(scheduler)
            else:
                own_cluster = LocalCluster(n_workers=workers or 1, threads_per_worker=1, processes=True,
                                           dashboard_address=None, silence_logs=40)
                client = own_client = Client(own_cluster)
        try:
            futures = {client.submit(run_case, spec_json, c, i, key=f"geardyn-case-{i}-{store.name}", retries=2,
                                     pure=False): i for i, c in pending}
            for fut in as_completed(futures):
                i = futures[fut]
                try:
                    result = fut.result()
                except Exception as err:  # noqa: BLE001 - a lost or crashed worker, after retries
                    result = {"error": f"{type(err).__name__}: {err}", "wall_time_s": np.nan}
                record(i, result)
        finally:
            if own_client is not None:
                own_client.close()
            if own_cluster is not None:
                own_cluster.close()
    report.wall_time_s = time.perf_counter() - t0
    return report


def open_sweep(store):
    """Open a sweep's Zarr store as an :class:`xarray.Dataset` (lazily)."""
    import xarray as xr

    return xr.open_zarr(store, consolidated=False)
