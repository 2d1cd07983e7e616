"""Timing shared by the benchmarks: one warm-up call, then the median of repeats."""

from __future__ import annotations

import statistics
import time


def timed(fn, repeats: int, number: int = 1) -> tuple[float, object]:
    """(median seconds per call over ``repeats`` timings of ``number`` calls each, the last result)."""
    result = fn()  # warm-up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(number):
            result = fn()
        times.append((time.perf_counter() - t) / number)
    return statistics.median(times), result


def median_time(fn, repeats: int, number: int = 1) -> float:
    """Median seconds per call (see :func:`timed`)."""
    return timed(fn, repeats, number)[0]
