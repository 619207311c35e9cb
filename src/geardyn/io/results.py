"""Writing results: atomically, so a killed run never leaves half a file."""

from __future__ import annotations

import math
import os
from pathlib import Path

from geardyn.errors import GeardynError

__all__ = ["json_default", "json_safe", "sweep_stale_temps", "write_atomic", "write_netcdf"]


def json_default(obj):
    """``json.dumps(default=...)`` for NumPy scalars and arrays (and slices, as [start, stop])."""
    import numpy as np

    if isinstance(obj, np.generic):
        return json_safe(obj.item())
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, slice):
        return [obj.start, obj.stop]
    raise TypeError(type(obj).__name__)


def json_safe(obj):
    """``obj`` with every non-finite float (NaN, inf) replaced by ``None``: strict JSON has no NaN."""
    import numpy as np

    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, float | np.floating):
        return float(obj) if math.isfinite(obj) else None
    return obj


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:                    # someone else's live process
        return True
    return True


def sweep_stale_temps(path) -> list[Path]:
    """Remove the temporary siblings ``.NAME.PID.tmp`` of ``path`` left by dead processes."""
    path = Path(path)
    removed = []
    try:
        candidates = list(path.parent.glob(f".{path.name}.*.tmp"))
    except OSError:
        return removed
    for tmp in candidates:
        pid = tmp.name[len(path.name) + 2:-len(".tmp")]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            try:
                tmp.unlink()
                removed.append(tmp)
            except OSError:
                pass
    return removed


def write_atomic(path, write) -> Path:
    """Call ``write(tmp_path)`` on a temporary sibling, then rename it onto ``path``.

    The rename is atomic on POSIX file systems: readers see the old file or the whole new one.
    Stale temporary files of dead processes are removed first; the temporary file is removed on
    any failure (and on SIGTERM/SIGINT/SIGHUP in the CLI, whose handlers unwind through here).

    Raises
    ------
    GeardynError
        The file cannot be written (missing folder, no permission, full disk), naming the path.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    sweep_stale_temps(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as err:
        reason = err.strerror or str(err)
        raise GeardynError(f"{path}: cannot write it ({reason})", parameter="output") from None
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_netcdf(dataset, path) -> Path:
    """Write an :class:`xarray.Dataset` to NetCDF atomically."""
    return write_atomic(path, lambda tmp: dataset.to_netcdf(tmp))
