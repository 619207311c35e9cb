"""geardyn: fault-aware gear dynamics.

Time-varying mesh stiffness of spur, helical and herringbone (double-helical) gear pairs by the
potential-energy method, tooth faults, lumped-parameter train dynamics and vibration analysis.

>>> import geardyn
>>> train = geardyn.Train.from_case("paper")
>>> train.stage(1)
<Stage 1 'stage1': herringbone z = 25/60>
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

try:
    __version__ = _version("geardyn")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"

from geardyn.errors import CaseError, FaultError, GeardynError, GeardynWarning, GeometryError, SolverError
from geardyn.io.case import Case, load_case
from geardyn.train import Stage, Train

__all__ = [
    "Case",
    "CaseError",
    "FaultError",
    "GeardynError",
    "GeardynWarning",
    "GeometryError",
    "SolverError",
    "Stage",
    "Train",
    "__version__",
    "load_case",
]
