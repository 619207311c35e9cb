"""Writing results: atomically, so a killed run never leaves half a file."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["json_default", "write_atomic", "write_netcdf"]


def json_default(obj):
    """``json.dumps(default=...)`` for NumPy scalars and arrays (and slices, as [start, stop])."""
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, slice):
        return [obj.start, obj.stop]
    raise TypeError(type(obj).__name__)


def write_atomic(path, write) -> Path:
    """Call ``write(tmp_path)`` on a temporary sibling, then rename it onto ``path``.

    The rename is atomic on POSIX file systems: readers see the old file or the whole new one.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_netcdf(dataset, path) -> Path:
    """Write an :class:`xarray.Dataset` to NetCDF atomically."""
    return write_atomic(path, lambda tmp: dataset.to_netcdf(tmp))
