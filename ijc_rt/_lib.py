"""Access to the two compiled builds of the C core (double and float)."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

PRECISIONS = ("double", "float")


@dataclass(frozen=True)
class Backend:
    """One compiled build of csrc/: its cffi ``ffi``/``lib`` and numpy dtype."""

    precision: str
    ffi: Any
    lib: Any
    dtype: np.dtype

    def as_real_array(self, x: Any, name: str = "array") -> np.ndarray:
        """C-contiguous array of this build's real_t (copies only when needed)."""
        return np.ascontiguousarray(np.asarray(x, dtype=self.dtype))

    def ptr(self, a: np.ndarray, ctype: str = "real_t *") -> Any:
        return self.ffi.cast(ctype, self.ffi.from_buffer(a))


@lru_cache(maxsize=None)
def backend(precision: str = "double") -> Backend:
    """Return the build for ``precision`` ('double' default, or 'float')."""
    if precision in ("double", "f8", "float64"):
        from . import _core_d as mod  # type: ignore[attr-defined]

        return Backend("double", mod.ffi, mod.lib, np.dtype(np.float64))
    if precision in ("float", "f4", "float32", "single"):
        from . import _core_f as mod  # type: ignore[attr-defined]

        return Backend("float", mod.ffi, mod.lib, np.dtype(np.float32))
    raise ValueError(f"precision must be 'double' or 'float', got {precision!r}")
