"""What to change when a design fails the sampled-data check: a key and a value that passes.

Two knobs are searched on the exact discrete loop (:mod:`ijc_rt.design.sampled`): a larger state
variable filter damping (the first passing value above the current one, by a geometric scan and
a bisection: the least damping is not monotone in it) and a lower natural frequency (the
largest passing one, :func:`ijc_rt.design.sampled.max_omega_n`).  Both ``ijc-rt design`` and the
scenario refusal use :func:`suggest`.
"""
from __future__ import annotations

import math
from typing import Callable

from ..core.config import ServoConfig
from .sampled import max_omega_n, sampled_loop

#: ``make(omega_n [rad/s], svf_zeta [-]) -> ServoConfig``; a ValueError counts as failing
Maker = Callable[[float, float], ServoConfig]


def passes(make: Maker, omega_n: float, svf_zeta: float, k_m: float, T_m: float, delay: bool,
           min_damping: float) -> bool:
    """Whether ``make(omega_n, svf_zeta)`` is stable with every relevant mode damped >= min_damping."""
    try:
        loop = sampled_loop(make(omega_n, svf_zeta), k_m, T_m, delay)
    except ValueError:
        return False
    return loop.stable and loop.min_damping >= min_damping


def _round_up(x: float, ok: Callable[[float], bool]) -> float:
    """``x`` rounded up to 2 significant digits when that value still passes."""
    e = math.floor(math.log10(x)) - 1
    r = math.ceil(x / 10**e) * 10**e
    return r if ok(r) else x


def _round_down(x: float, ok: Callable[[float], bool]) -> float:
    e = math.floor(math.log10(x)) - 2
    r = math.floor(x / 10**e) * 10**e
    return r if r > 0 and ok(r) else x


def svf_zeta_that_passes(make: Maker, omega_n: float, svf_zeta: float, k_m: float, T_m: float,
                         delay: bool, min_damping: float, hi: float = 10.0) -> float | None:
    """The smallest SVF damping above ``svf_zeta`` (to 2 digits) that passes; None if none up to ``hi``."""
    def ok(z: float) -> bool:
        return passes(make, omega_n, z, k_m, T_m, delay, min_damping)

    a, b = svf_zeta, svf_zeta * 1.05
    while b <= hi and not ok(b):
        a, b = b, b * 1.05
    if b > hi:
        return None
    while b - a > 1e-3 * b:
        m = 0.5 * (a + b)
        a, b = (a, m) if ok(m) else (m, b)
    return _round_up(b, ok)


def omega_n_that_passes(make: Maker, omega_n: float, svf_zeta: float, k_m: float, T_m: float,
                        delay: bool, min_damping: float) -> float | None:
    """The largest omega_n below ``omega_n`` (3 digits, rounded down) that passes; None if none."""
    w = max_omega_n(lambda x: make(x, svf_zeta), k_m, T_m, delay, min_damping=min_damping,
                    lo=min(0.1, omega_n / 2), hi=omega_n, tol=1e-4)
    if w <= 0 or w >= omega_n:
        return None
    return _round_down(w, lambda x: passes(make, x, svf_zeta, k_m, T_m, delay, min_damping))


def suggest(make: Maker, omega_n: float, svf_zeta: float, k_m: float, T_m: float, delay: bool,
            min_damping: float, zeta_key: str = "svf_zeta", omega_key: str = "omega_n") -> str:
    """``"raise svf_zeta to 0.96, or lower omega_n to <= 14.8"`` (names as given), or ``""``.

    Parameters
    ----------
    make : callable
        ``(omega_n [rad/s], svf_zeta [-]) -> ServoConfig`` of the failing design with these two
        changed and everything else kept.
    omega_n, svf_zeta : float
        The failing values.
    k_m, T_m : float
        Drive gain [rad/(V s)] and time constant [s].
    delay : bool
        One-sample computation delay.
    min_damping : float
        Required least damping [-].
    zeta_key, omega_key : str
        How the message names the two knobs (``controller.svf_zeta``, ``--svf-zeta``).
    """
    out = []
    z = svf_zeta_that_passes(make, omega_n, svf_zeta, k_m, T_m, delay, min_damping)
    if z is not None:
        out.append(f"raise {zeta_key} to {z:.3g}")
    w = omega_n_that_passes(make, omega_n, svf_zeta, k_m, T_m, delay, min_damping)
    if w is not None:
        out.append(f"lower {omega_key} to <= {w:.4g}")
    return ", or ".join(out)
