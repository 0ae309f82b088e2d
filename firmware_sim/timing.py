"""Durations and instants as sample counts, with integer arithmetic (one rounding rule).

A time or a duration given in seconds becomes a sample index ONCE, here, and every window
after that is a slice of integer indices -- never a comparison of float times such as
``t < time + width`` (``np.arange(3000) * 1e-3`` has 21 samples in [0.1, 0.12)).  Both
functions round ``x / T`` to the nearest integer when it is within ``TOL`` samples of one
(so 0.12 / 1e-3 = 119.99999999999999 is sample 120), which makes the result the same in
float and double and whatever the float error of ``x``.
"""
from __future__ import annotations

import math

__all__ = ["TOL", "sample_index", "sample_count", "sample_window"]

#: a time within this many samples of a sample instant is that instant
TOL = 1e-6


def _check(x: float, T: float, what: str) -> float:
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"sample period T = {T!r}: must be finite and > 0")
    if not math.isfinite(x):
        raise ValueError(f"{what} = {x!r}: must be finite")
    return x / T


def sample_index(time: float, T: float) -> int:
    """Index of the first sample at or after ``time`` [s]: ``ceil(time / T)``, a time within
    :data:`TOL` samples of a sample instant counting as that instant."""
    k = _check(time, T, "time")
    r = round(k)
    return int(r) if abs(k - r) <= TOL else int(math.ceil(k))


def sample_count(duration: float, T: float) -> int:
    """Number of samples in ``duration`` [s] (>= 0): ``duration / T`` rounded to the nearest
    integer (a pulse of 20 ms at 1 ms is 20 samples)."""
    if duration < 0:
        raise ValueError(f"duration = {duration!r}: must be >= 0")
    return int(round(_check(duration, T, "duration")))


def sample_window(start: float, stop: float, T: float) -> slice:
    """The samples of the time window ``[start, stop)`` [s] as a slice of integer indices
    (``sample_index(start) .. sample_index(stop)``; ``stop = inf``: to the end)."""
    return slice(sample_index(start, T), None if stop == math.inf else sample_index(stop, T))
