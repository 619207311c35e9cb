"""The error that the signal-analysis functions raise on bad input."""

from __future__ import annotations

from geardyn.errors import GeardynError

__all__ = ["AnalysisError"]


class AnalysisError(GeardynError, ValueError):
    """A signal, or a parameter of an analysis, cannot give what was asked (the message names it)."""
