"""Writing results: atomically, so a killed run never leaves half a file."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["write_atomic", "write_netcdf"]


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
