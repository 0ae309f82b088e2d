"""Access to the two compiled builds of the C core (double and float)."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

PRECISIONS = ("double", "float")


@dataclass(frozen=True)
class Backend:
    """One compiled build of csrc/: its cffi ``ffi``/``lib`` and numpy dtype.

    Obtain it with :func:`backend`; ``lib`` exposes every ``ijc_*`` function and ``IJC_*`` constant
    of ``csrc/ijc_rt.h``.

    Parameters
    ----------
    precision : {'double', 'float'}
        What ``real_t`` is in this build.
    ffi : cffi.FFI
        The build's ffi (``ffi.new``, ``ffi.cast``, ...).
    lib : cffi library
        The compiled functions and constants.
    dtype : numpy.dtype
        ``float64`` or ``float32``, matching ``real_t``.
    """

    precision: str
    ffi: Any
    lib: Any
    dtype: np.dtype

    def as_real_array(self, x: Any, name: str = "array") -> np.ndarray:
        """C-contiguous array of this build's real_t (copies only when needed).

        Parameters
        ----------
        x : array_like
            Values to convert.
        name : str
            What the array is (kept for error messages of callers).

        Returns
        -------
        numpy.ndarray
            ``x`` as a C-contiguous array of :attr:`dtype`.
        """
        return np.ascontiguousarray(np.asarray(x, dtype=self.dtype))

    def ptr(self, a: np.ndarray, ctype: str = "real_t *") -> Any:
        """A C pointer into the buffer of ``a`` (no copy; ``a`` must stay alive and contiguous).

        Parameters
        ----------
        a : numpy.ndarray
            A C-contiguous array of the matching element type.
        ctype : str
            The C pointer type, e.g. ``"real_t *"`` or ``"uint32_t *"``.

        Returns
        -------
        cffi cdata
            The pointer.
        """
        return self.ffi.cast(ctype, self.ffi.from_buffer(a))


@lru_cache(maxsize=None)
def backend(precision: str = "double") -> Backend:
    """The compiled build of the C core for ``precision`` (cached: one per precision).

    Parameters
    ----------
    precision : str
        'double' (default; also 'f8', 'float64') or 'float' (also 'f4', 'float32', 'single'),
        what a Cortex-M4F runs.

    Returns
    -------
    Backend

    Raises
    ------
    ValueError
        For any other ``precision``.
    """
    if precision in ("double", "f8", "float64"):
        from . import _core_d as mod  # type: ignore[attr-defined]

        return Backend("double", mod.ffi, mod.lib, np.dtype(np.float64))
    if precision in ("float", "f4", "float32", "single"):
        from . import _core_f as mod  # type: ignore[attr-defined]

        return Backend("float", mod.ffi, mod.lib, np.dtype(np.float32))
    raise ValueError(f"precision must be 'double' or 'float', got {precision!r}")
