"""Glue to the optional compiled plant kernel ``firmware_sim._stanford_c``.

The C source (``firmware_sim/_stanford_closed_c.c``) is generated from the same closed-form term
table as the numpy kernel by ``firmware_sim/gen_stanford_closed.py`` and built by cffi
(``firmware_sim/_build_kernel.py``, listed in ``setup.py``).  :data:`AVAILABLE` is False when the
extension was not built; :class:`firmware_sim.plant.ManipulatorPlant` then integrates with numpy
(the reference path; ``ManipulatorPlant.use_compiled_kernel = False`` selects it explicitly).
"""
from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

try:
    from ._stanford_c import ffi as _ffi, lib as _lib
except ImportError:  # pragma: no cover - only on a build without the extension
    _ffi = _lib = None

__all__ = ["AVAILABLE", "FFI", "LIB", "rk4_stanford"]

AVAILABLE = _lib is not None
#: the extension's cffi ``ffi`` and ``lib`` (None when not built): ``LIB.stanford_rk4`` is the bare C
#: entry :func:`rk4_stanford` wraps, ``LIB.fused_run`` the fused period (:mod:`firmware_sim.fused`);
#: ``bench/kernel_speed.py`` calls the former directly as the reference of its ratios
FFI, LIB = _ffi, _lib


def rk4_stanford(cf: Any, damping: tuple[float, float, float], u: NDArray, q: NDArray, qd: NDArray,
                 k: int, h: float) -> tuple[NDArray, NDArray] | None:
    """``k`` RK4 steps of ``h`` s of the Stanford closed form ``cf``
    (:class:`firmware_sim.stanford.ClosedFormDynamics`) with joint damping ``damping`` and the
    joint torque ``u`` (B, 3) held, from ``q``, ``qd`` (B, 3); returns the new ``(q, qd)``, or
    None when the extension is missing or ``cf``'s coefficients do not fit B scenarios."""
    K = cf.coeff_rows
    B = q.shape[0]
    if _lib is None or K.ndim > 2 or (K.ndim == 2 and K.shape[0] != B) or q.shape != (B, 3):
        return None
    stride = K.shape[-1] if K.ndim == 2 else 0
    q_ = np.array(q, dtype=float, order="C")
    qd_ = np.array(qd, dtype=float, order="C")
    u_ = np.ascontiguousarray(u, dtype=float)
    d = np.array(damping, dtype=float)
    fb, cast = _ffi.from_buffer, _ffi.cast
    _lib.stanford_rk4(B, int(k), float(h), cast("double *", fb(K)), stride, int(cf.uses_q1),
                      cast("double *", fb(d)), cast("double *", fb(u_)), cast("double *", fb(q_)),
                      cast("double *", fb(qd_)))
    return q_, qd_
