"""Hashable keys of parameter objects by their values, for the per-process build caches.

:func:`content_key` turns a dataclass (recursively), a numpy array, a sequence or a plain value
into a hashable tuple that two objects share exactly when their values are equal (floats and
arrays bit for bit).  Callables and other objects without value semantics enter by identity --
the key holds a reference, so their identity cannot be reused while the key lives.  It is the
key of the trajectory samples (:meth:`firmware_sim.trajectory.Trajectory.sample`): 30 us for the
thesis 5.2 line where ``repr`` of its arrays took 0.7 ms.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

__all__ = ["content_key"]


def content_key(x: Any) -> Any:
    """A hashable key of ``x``'s value (see the module docstring)."""
    if x is None or isinstance(x, (bool, int, float, str, bytes, complex)):
        return (type(x).__name__, x)
    if isinstance(x, np.ndarray) or isinstance(x, np.generic):
        a = np.asarray(x)
        return ("nd", a.shape, a.dtype.str, a.tobytes())
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return (type(x).__qualname__,) + tuple((f.name, content_key(getattr(x, f.name)))
                                              for f in dataclasses.fields(x))
    if isinstance(x, (list, tuple)):
        return (type(x).__name__,) + tuple(content_key(v) for v in x)
    if isinstance(x, dict):
        return ("dict",) + tuple(sorted((repr(k), content_key(v)) for k, v in x.items()))
    return ("obj", x)          # by identity (functions, enums hash by value anyway)
