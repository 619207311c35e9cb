"""Timing shared by the benchmarks: the best of several repeats (the machines are noisy)."""

from __future__ import annotations

import time


def best_of(func, repeats: int = 5) -> float:
    """Smallest wall time of ``repeats`` calls of ``func`` [s]."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return min(times)
