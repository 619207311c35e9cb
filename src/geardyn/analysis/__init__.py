"""Signal analysis for gear diagnosis: speed, order tracking, spectra, sidebands, condition indicators.

Works on any signal, simulated or measured; it does not depend on the dynamics.
"""

from geardyn.analysis.errors import AnalysisError
from geardyn.analysis.synthetic import RigSignal, rig_signal

__all__ = ["AnalysisError", "RigSignal", "rig_signal"]
