"""Readers for measured vibration data: CSV, WAV, NumPy .npy/.npz, NetCDF and TDMS.

Every reader returns a :class:`Record`: one channel's samples in SI units, its sample rate, and
where both came from. Channel selection is by name or index. The sample rate comes from the file
(WAV header, a time column or coordinate, TDMS ``wf_increment``, an ``fs`` array in .npz) or from
the caller; a file with neither is refused with a clear message.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from geardyn.errors import GeardynError

__all__ = ["Record", "read_signal", "UNIT_SCALE", "MeasuredDataError"]


class MeasuredDataError(GeardynError, ValueError):
    """A measured file cannot be read as asked (format, channel, sample rate, unit)."""


#: Unit name -> factor to SI, and the quantity it measures.
UNIT_SCALE: dict[str, tuple[float, str]] = {
    "m/s^2": (1.0, "acceleration"), "m/s2": (1.0, "acceleration"), "g": (9.80665, "acceleration"),
    "mm/s^2": (1e-3, "acceleration"),
    "m/s": (1.0, "velocity"), "mm/s": (1e-3, "velocity"), "um/s": (1e-6, "velocity"),
    "m": (1.0, "displacement"), "mm": (1e-3, "displacement"), "um": (1e-6, "displacement"),
}


@dataclass(frozen=True)
class Record:
    """One measured channel.

    Attributes
    ----------
    samples : ndarray  [SI unit of ``quantity``]
    sample_rate : float  [Hz]
    channel : str
    unit : str
        The unit it was read in (before conversion to SI).
    source : str
    """

    samples: np.ndarray
    sample_rate: float
    channel: str
    unit: str
    source: str

    @property
    def duration(self) -> float:
        """[s]"""
        return self.samples.size / self.sample_rate


def _pick(names: list[str], channel, source: str) -> int:
    if channel is None:
        return 0
    if isinstance(channel, int) or (isinstance(channel, str) and channel.lstrip("-").isdigit()):
        i = int(channel)
        if not -len(names) <= i < len(names):
            raise MeasuredDataError(f"{source}: channel {i} does not exist (channels: {', '.join(names)})")
        return i % len(names)
    if channel not in names:
        raise MeasuredDataError(f"{source}: no channel named {channel!r} (channels: {', '.join(names)})")
    return names.index(channel)


def _rate_from_time(t, source: str) -> float:
    dt = np.diff(np.asarray(t, dtype=float))
    if dt.size == 0 or np.any(dt <= 0) or np.ptp(dt) > 1e-6 * np.mean(dt):
        raise MeasuredDataError(f"{source}: the time column is not uniformly increasing")
    return float(1.0 / np.mean(dt))


def _read_csv(path: Path, channel, fs):
    import pandas as pd

    try:
        df = pd.read_csv(path, comment="#")
    except Exception as err:  # noqa: BLE001 - any parser failure is the user's file
        raise MeasuredDataError(f"{path}: not a readable CSV file ({err})") from None
    cols = [str(c) for c in df.columns]
    time_col = next((c for c in cols if c.lower() in ("t", "t_s", "time", "time_s")), None)
    data_cols = [c for c in cols if c != time_col]
    if not data_cols:
        raise MeasuredDataError(f"{path}: no data column")
    name = data_cols[_pick(data_cols, channel, str(path))]
    rate = fs or (_rate_from_time(df[time_col].to_numpy(), str(path)) if time_col else None)
    unit = ""
    if "[" in name and name.endswith("]"):
        unit = name[name.rindex("[") + 1:-1]
    return df[name].to_numpy(dtype=float), rate, name, unit


def _read_wav(path: Path, channel, fs):
    from scipy.io import wavfile

    try:
        rate, data = wavfile.read(path)
    except Exception as err:  # noqa: BLE001
        raise MeasuredDataError(f"{path}: not a readable WAV file ({err})") from None
    data = np.atleast_2d(data.T).T if data.ndim == 1 else data
    names = [str(i) for i in range(data.shape[1])]
    i = _pick(names, channel, str(path))
    x = data[:, i].astype(float)
    if np.issubdtype(data.dtype, np.integer):
        x /= np.iinfo(data.dtype).max
    return x, fs or float(rate), names[i], ""


def _read_numpy(path: Path, channel, fs):
    try:
        obj = np.load(path, allow_pickle=False)
    except Exception as err:  # noqa: BLE001
        raise MeasuredDataError(f"{path}: not a readable NumPy file ({err})") from None
    if isinstance(obj, np.ndarray):
        data = np.atleast_2d(obj.T).T if obj.ndim == 1 else obj
        names = [str(i) for i in range(data.shape[1])]
        i = _pick(names, channel, str(path))
        return data[:, i].astype(float), fs, names[i], ""
    with obj:
        names = [k for k in obj.files if k not in ("fs", "sample_rate", "t", "time")]
        name = names[_pick(names, channel, str(path))]
        rate = fs
        for key in ("fs", "sample_rate"):
            if rate is None and key in obj.files:
                rate = float(obj[key])
        if rate is None and ("t" in obj.files or "time" in obj.files):
            rate = _rate_from_time(obj["t" if "t" in obj.files else "time"], str(path))
        return obj[name].astype(float).ravel(), rate, name, ""


def _read_netcdf(path: Path, channel, fs):
    import xarray as xr

    try:
        ds = xr.open_dataset(path)
    except Exception as err:  # noqa: BLE001
        raise MeasuredDataError(f"{path}: not a readable NetCDF file ({err})") from None
    with ds:
        names = list(ds.data_vars)
        if channel is not None and ":" in str(channel):      # variable:coordinate label, e.g. displacement:stage1.gear.L.y
            var, label = str(channel).split(":", 1)
            if var not in names:
                raise MeasuredDataError(f"{path}: no variable {var!r} (variables: {', '.join(names)})")
            da = ds[var]
            other = [d for d in da.dims if d != "time"]
            if not other or label not in [str(v) for v in ds[other[0]].values]:
                raise MeasuredDataError(f"{path}: {var} has no entry {label!r}")
            da = da.sel({other[0]: label})
            name = str(channel)
        else:
            name = names[_pick(names, channel, str(path))]
            da = ds[name]
            if da.ndim != 1:
                raise MeasuredDataError(f"{path}: {name} has dims {da.dims}; name one entry as {name}:LABEL")
        rate = fs
        if rate is None and "time" in da.coords:
            rate = _rate_from_time(da["time"].values, str(path))
        return da.values.astype(float), rate, name, str(da.attrs.get("units", ""))


def _read_tdms(path: Path, channel, fs):
    try:
        from nptdms import TdmsFile
    except ImportError:
        raise MeasuredDataError("reading TDMS needs npTDMS: pip install 'geardyn[tdms]'") from None
    try:
        f = TdmsFile.read(path)
    except Exception as err:  # noqa: BLE001
        raise MeasuredDataError(f"{path}: not a readable TDMS file ({err})") from None
    chans = [c for g in f.groups() for c in g.channels()]
    names = [f"{c.group_name}/{c.name}" for c in chans]
    short = [c.name for c in chans]
    if channel is not None and not str(channel).lstrip("-").isdigit() and channel not in names and channel in short:
        channel = names[short.index(channel)]
    c = chans[_pick(names, channel, str(path))]
    rate = fs
    if rate is None and "wf_increment" in c.properties:
        rate = 1.0 / float(c.properties["wf_increment"])
    return c[:].astype(float), rate, f"{c.group_name}/{c.name}", str(c.properties.get("unit_string", ""))


READERS = {".csv": _read_csv, ".txt": _read_csv, ".wav": _read_wav, ".npy": _read_numpy, ".npz": _read_numpy,
           ".nc": _read_netcdf, ".nc4": _read_netcdf, ".tdms": _read_tdms}


def read_signal(path, channel=None, sample_rate: float | None = None, unit: str | None = None) -> Record:
    """Read one channel of a measured (or simulated) file.

    Parameters
    ----------
    path : str or Path
        ``.csv``/``.txt``, ``.wav``, ``.npy``/``.npz``, ``.nc``, ``.tdms``.
    channel : str or int, optional
        Column / channel / variable by name or index (default the first data channel). For NetCDF
        a ``VARIABLE:LABEL`` picks one entry, e.g. ``displacement:stage2.gear.L.y``.
    sample_rate : float, optional
        [Hz]; overrides the file's.
    unit : str, optional
        Unit of the samples (keys of :data:`UNIT_SCALE`); default the file's, else SI.

    Raises
    ------
    MeasuredDataError
        Unknown format, unreadable file, missing channel, no sample rate, unknown unit.
    """
    path = Path(path)
    if not path.is_file():
        raise MeasuredDataError(f"{path}: no such file")
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise MeasuredDataError(f"{path}: unknown format {path.suffix!r} (readable: {', '.join(sorted(READERS))})")
    x, rate, name, file_unit = reader(path, channel, sample_rate)
    if rate is None or not rate > 0:
        raise MeasuredDataError(f"{path}: the file gives no sample rate; pass it with --fs HZ")
    u = unit or file_unit or ""
    scale = 1.0
    if u:
        if u not in UNIT_SCALE:
            raise MeasuredDataError(f"unit {u!r} is unknown (known: {', '.join(UNIT_SCALE)})")
        scale = UNIT_SCALE[u][0]
    if x.size < 16 or not np.all(np.isfinite(x)):
        raise MeasuredDataError(f"{path}: channel {name} has fewer than 16 samples or non-finite values")
    return Record(x * scale, float(rate), name, u, str(path))
