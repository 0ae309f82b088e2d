"""The numpy RK4 integrators of the Stanford closed form (the reference path of
:class:`firmware_sim.plant.ManipulatorPlant` when the compiled kernel is not used).

Both integrate ``k`` classical RK4 steps of ``h`` s of the rigid arm + static drive,
``q̈ = (B + diag)⁻¹ (u − D q̇ − h(q, q̇))``, with the joint torque ``u`` held, on per-joint
columns: :func:`rk4_closed_form_scalar` on Python floats (one scenario without per-scenario
parameters, no numpy call overhead), :func:`rk4_closed_form_rows` in place on preallocated
(3, B) rows.  Only ``+ - * /`` and numpy's sin/cos, the same expression tree in both, so a
scenario's trajectory is bit-identical alone or inside a batch.
"""
from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["rk4_closed_form_rows", "rk4_closed_form_scalar"]


def rk4_closed_form_scalar(cf: Any, damping: tuple, u: NDArray, q: NDArray, qd: NDArray, k: int,
                           h: float) -> tuple[NDArray, NDArray]:
    """``k`` RK4 steps for ONE scenario (``u``, ``q``, ``qd`` of shape (1, 3)) on Python floats;
    ``cf`` a :class:`firmware_sim.stanford.ClosedFormDynamics`, ``damping`` the joint damping D.
    Returns the new ``(q, qd)``, each (1, 3)."""
    kern, K = cf.accel_kernel(damping), cf.consts
    sin, cos = np.sin, np.cos
    U1, U2, U3 = u[0].tolist()
    q1, q2, q3 = q[0].tolist()
    w1, w2, w3 = qd[0].tolist()

    def acc(q1, q2, q3, w1, w2, w3):  # type: ignore[no-untyped-def]
        t = np.array((q1, q2))
        s1, s2 = sin(t).tolist()
        c1, c2 = cos(t).tolist()
        return kern(c1, s1, c2, s2, q3, w1, w2, w3, U1, U2, U3, *K)

    hh, h6 = 0.5 * h, h / 6.0
    for _ in range(k):
        a1, a2, a3 = acc(q1, q2, q3, w1, w2, w3)
        v1, v2, v3 = w1 + hh * a1, w2 + hh * a2, w3 + hh * a3
        b1, b2, b3 = acc(q1 + hh * w1, q2 + hh * w2, q3 + hh * w3, v1, v2, v3)
        x1, x2, x3 = w1 + hh * b1, w2 + hh * b2, w3 + hh * b3
        c1, c2, c3 = acc(q1 + hh * v1, q2 + hh * v2, q3 + hh * v3, x1, x2, x3)
        y1, y2, y3 = w1 + h * c1, w2 + h * c2, w3 + h * c3
        d1, d2, d3 = acc(q1 + h * x1, q2 + h * x2, q3 + h * x3, y1, y2, y3)
        q1 = q1 + h6 * (w1 + 2.0 * v1 + 2.0 * x1 + y1)
        q2 = q2 + h6 * (w2 + 2.0 * v2 + 2.0 * x2 + y2)
        q3 = q3 + h6 * (w3 + 2.0 * v3 + 2.0 * x3 + y3)
        w1 = w1 + h6 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
        w2 = w2 + h6 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
        w3 = w3 + h6 * (a3 + 2.0 * b3 + 2.0 * c3 + d3)
    return np.array(((q1, q2, q3),)), np.array(((w1, w2, w3),))


def rk4_closed_form_rows(cf: Any, kern: Any, blk: NDArray, rows: tuple, u: NDArray,
                         q: NDArray, qd: NDArray, k: int, h: float) -> tuple[NDArray, NDArray]:
    """``k`` RK4 steps for B scenarios ((B, 3) arrays) in place on preallocated rows: ``kern`` is
    ``cf.accel_kernel_inplace(damping)``, ``blk`` a (14, 3, B) scratch block and ``rows`` the
    kernel's scratch rows (``kern.rows(B)``), both reused between calls.  The same expression tree
    as :func:`rk4_closed_form_scalar` (every element bit-identical), without a temporary per
    operation.  Returns the new ``(q, qd)``."""
    B = q.shape[0]
    Q, W, U, QS, T, V, X, Y, A, Bk, C, D = blk[:12]       # (3, B) each
    TR = blk[12:].reshape(-1, B)[:4]                         # sin q1, sin q2, cos q1, cos q2
    mul, add, sin, cos = np.multiply, np.add, np.sin, np.cos
    Q[...] = q.T
    W[...] = qd.T
    U[...] = u.T
    K = cf.consts  # type: ignore[attr-defined]
    need_q1 = cf.uses_q1  # type: ignore[attr-defined]
    fn = kern.fn
    S1, S2, C1, C2 = TR
    U1, U2, U3 = U
    z = 0.0

    def acc(qs: NDArray, ws: NDArray, out: NDArray) -> None:
        if need_q1:
            sin(qs[:2], out=TR[:2])
            cos(qs[:2], out=TR[2:])
            fn(C1, S1, C2, S2, qs[2], ws[0], ws[1], ws[2], U1, U2, U3, *K, out[0], out[1], out[2], *rows)
        else:                                   # vertical gravity: q1 does not enter
            sin(qs[1], out=S2)
            cos(qs[1], out=C2)
            fn(z, z, C2, S2, qs[2], ws[0], ws[1], ws[2], U1, U2, U3, *K, out[0], out[1], out[2], *rows)

    hh, h6 = 0.5 * h, h / 6.0
    for _ in range(k):
        acc(Q, W, A)
        mul(hh, A, out=V)
        add(W, V, out=V)                          # v = w + hh a
        mul(hh, W, out=QS)
        add(Q, QS, out=QS)                        # q + hh w
        acc(QS, V, Bk)
        mul(hh, Bk, out=X)
        add(W, X, out=X)                          # x = w + hh b
        mul(hh, V, out=QS)
        add(Q, QS, out=QS)                        # q + hh v
        acc(QS, X, C)
        mul(h, C, out=Y)
        add(W, Y, out=Y)                          # y = w + h c
        mul(h, X, out=QS)
        add(Q, QS, out=QS)                        # q + h x
        acc(QS, Y, D)
        mul(2.0, V, out=T)                        # q += h6 (w + 2 v + 2 x + y)
        add(W, T, out=T)
        mul(2.0, X, out=QS)
        add(T, QS, out=T)
        add(T, Y, out=T)
        mul(h6, T, out=T)
        add(Q, T, out=Q)
        mul(2.0, Bk, out=T)                       # w += h6 (a + 2 b + 2 c + d)
        add(A, T, out=T)
        mul(2.0, C, out=QS)
        add(T, QS, out=T)
        add(T, D, out=T)
        mul(h6, T, out=T)
        add(W, T, out=W)
    return Q.T.copy(), W.T.copy()
