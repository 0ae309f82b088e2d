"""What to change when a design fails the sampled-data check: settings and values that pass.

Every setting the message may name (a :class:`Knob`: the natural frequency, the design damping,
the state variable filter damping) is searched in both directions on the exact discrete loop
(:mod:`ijc_rt.design.sampled`): a too slow loop passes by raising omega_n, a too fast one by
lowering it, an underdamped one by raising zeta.  Each direction gives the passing value nearest
to the current one (:func:`nearest_passing`: a geometric scan whose step grows, then a bisection;
the least damping is not monotone in these settings, so the scan goes step by step).  Lowering
omega_n keeps its long-standing meaning: the largest passing value reached from below
(:func:`ijc_rt.design.sampled.max_omega_n`), every smaller one down to the scan's start passing
too, hence ``<=``.  Both ``ijc-rt design`` and the scenario refusal use :func:`suggest`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

from ..core.config import ServoConfig
from .sampled import loop_passes, max_omega_n

#: ``make(omega_n=..., svf_zeta=..., zeta=...) -> ServoConfig`` (the failing design with the given
#: settings changed, every other kept); a ValueError (an infeasible design) counts as failing
Maker = Callable[..., ServoConfig]

#: a direction's scan stops this far from the current value (a factor) when the domain is wider
SCAN_RATIO = 1e6
#: relative width at which the bisection of a crossing stops [-]
REL_TOL = 1e-3


@dataclass(frozen=True)
class Knob:
    """One setting :func:`suggest` may change.

    Parameters
    ----------
    param : str
        The keyword of the maker: ``omega_n``, ``svf_zeta`` or ``zeta``.
    name : str
        How the message names it (``--omega-n``, ``controller.omega_n (joint 1)``).
    value : float
        The failing value.
    lo, hi : float
        Its domain ``(lo, hi]`` (the CLI option's or the scenario key's).
    """

    param: str
    name: str
    value: float
    lo: float
    hi: float


def passes(make: Maker, settings: dict[str, float], k_m: float, T_m: float, delay: bool,
           min_damping: float) -> bool:
    """Whether ``make(**settings)`` is stable with every relevant mode damped >= min_damping."""
    return loop_passes(lambda: make(**settings), k_m, T_m, delay, min_damping)


def _round(x: float, up: bool, digits: int) -> float:
    """``x`` rounded to ``digits`` significant digits, up or down (the float nearest the decimal)."""
    e = math.floor(math.log10(x)) - (digits - 1)
    m = (math.ceil if up else math.floor)(x / 10**e)
    return float(f"{m}e{e}")


def nearest_passing(ok: Callable[[float], bool], x: float, lo: float, hi: float, up: bool) -> float | None:
    """The passing value nearest ``x`` on one side (above when ``up``), inside ``(lo, hi]``.

    The scan multiplies (or divides) by a factor that starts at 1.05 and grows by 1.5 after every
    fifth failing step, up to 2 (about 80 evaluations across 16 decades), stopping at the domain
    bound or :data:`SCAN_RATIO` from ``x``; the crossing found is bisected to :data:`REL_TOL` and
    rounded away from the failing side to the fewest significant digits (3 to 6) that still pass.
    None when nothing passes on that side.
    """
    if not (x > 0 and math.isfinite(x)):
        return None
    end = min(hi, x * SCAN_RATIO) if up else max(lo, x / SCAN_RATIO)
    a, f, n = x, 1.05, 0
    while True:
        b = min(a * f, end) if up else max(a / f, end)
        if b == a or (not up and b <= lo):
            return None
        if ok(b):
            break
        if b == end:
            return None
        a, n = b, n + 1
        if n % 5 == 0:
            f = min(f ** 1.5, 2.0)
    while abs(b - a) > REL_TOL * abs(b):          # a fails, b passes
        m = 0.5 * (a + b)
        a, b = (a, m) if ok(m) else (m, b)
    for digits in (3, 4, 5, 6):               # the shortest rounding that still passes
        r = _round(b, up, digits)
        if lo < r <= hi and ok(r):
            return r
    return b


def omega_n_below(make: Maker, omega_n: float, k_m: float, T_m: float, delay: bool, min_damping: float,
                  others: dict[str, float]) -> float | None:
    """The largest omega_n below ``omega_n`` (3 digits, rounded down) that passes, reached from
    below (:func:`~ijc_rt.design.sampled.max_omega_n`); None if none."""
    def mk(w: float) -> ServoConfig:
        return make(omega_n=w, **others)

    w = max_omega_n(mk, k_m, T_m, delay, min_damping=min_damping, lo=min(0.1, omega_n / 2), hi=omega_n, tol=1e-4)
    if w <= 0 or w >= omega_n:
        return None
    r = _round(w, False, 3)
    return r if r > 0 and passes(make, {"omega_n": r, **others}, k_m, T_m, delay, min_damping) else w


def remedies(make: Maker, knobs: Sequence[Knob], k_m: float, T_m: float, delay: bool,
             min_damping: float) -> list[tuple[Knob, bool, float]]:
    """Every single-setting change that passes: ``(knob, up, value)``, in the order raise
    ``svf_zeta``, lower ``omega_n``, then the other directions of each knob (knob order)."""
    base = {k.param: k.value for k in knobs}
    found: list[tuple[Knob, bool, float]] = []
    for k in knobs:
        others = {p: v for p, v in base.items() if p != k.param}

        def ok(x: float, k: Knob = k, others: dict[str, float] = others) -> bool:
            return passes(make, {k.param: x, **others}, k_m, T_m, delay, min_damping)

        for up in (k.param != "omega_n", k.param == "omega_n"):   # the long-standing direction first
            if k.param == "omega_n" and not up:
                v = omega_n_below(make, k.value, k_m, T_m, delay, min_damping, others)
            else:
                v = nearest_passing(ok, k.value, k.lo, k.hi, up)
            if v is not None:
                found.append((k, up, v))
    first = [f for f in found if (f[0].param, f[1]) in (("svf_zeta", True), ("omega_n", False))]
    first.sort(key=lambda f: f[0].param != "svf_zeta")
    return first + [f for f in found if f not in first]


#: the two-setting search tries omega_n this many steps of :data:`PAIR_STEP` each way
PAIR_STEPS = 20
PAIR_STEP = 1.25


def zeta_and_omega_n(make: Maker, knobs: Sequence[Knob], k_m: float, T_m: float, delay: bool,
                     min_damping: float) -> tuple[float, bool, float] | None:
    """A two-setting remedy when no single one passes: ``(zeta, up, omega_n)``.

    Raising the design damping alone may make the design infeasible at the current omega_n
    (scheme 1: 2 zeta omega_n T_m < 1), and changing omega_n alone cannot lift a damping that
    is too low.  So omega_n steps away from its value (:data:`PAIR_STEPS` steps of a factor
    :data:`PAIR_STEP`, down first, then up) and, at each, zeta is searched upward
    (:func:`nearest_passing`); the first omega_n where some zeta passes gives the pair.
    None when neither knob is searched or nothing is found.
    """
    by = {k.param: k for k in knobs}
    if "zeta" not in by or "omega_n" not in by:
        return None
    kz, kw = by["zeta"], by["omega_n"]
    rest = {k.param: k.value for k in knobs if k.param not in ("zeta", "omega_n")}
    for up in (False, True):
        w = kw.value
        for _ in range(PAIR_STEPS):
            w = _round(w * PAIR_STEP if up else w / PAIR_STEP, up, 3)
            if not kw.lo < w <= kw.hi:
                break

            def ok(z: float, w: float = w) -> bool:
                return passes(make, {"zeta": z, "omega_n": w, **rest}, k_m, T_m, delay, min_damping)

            z = nearest_passing(ok, kz.value, kz.lo, kz.hi, True)
            if z is not None:
                return z, up, w
    return None


def suggest(make: Maker, knobs: Sequence[Knob], k_m: float, T_m: float, delay: bool, min_damping: float) -> str:
    """``"raise svf_zeta to 0.96, or lower omega_n to <= 14.8, or raise zeta to 0.31"`` (the knobs
    named as given); when no single setting passes, the pair of :func:`zeta_and_omega_n`
    (``"raise zeta to 0.335 and lower omega_n to 12.8"``); ``""`` when nothing is found.

    Parameters
    ----------
    make : callable
        :data:`Maker` of the failing design.
    knobs : sequence of Knob
        The settings to search, with their failing values and domains.
    k_m, T_m : float
        Drive gain [rad/(V s)] and time constant [s].
    delay : bool
        One-sample computation delay.
    min_damping : float
        Required least damping [-].
    """
    out = []
    for k, up, v in remedies(make, knobs, k_m, T_m, delay, min_damping):
        le = "<= " if (k.param == "omega_n" and not up) else ""
        out.append(f"{'raise' if up else 'lower'} {k.name} to {le}{short(v)}")
    if not out:
        pair = zeta_and_omega_n(make, knobs, k_m, T_m, delay, min_damping)
        if pair is not None:
            by = {k.param: k for k in knobs}
            z, up, w = pair
            out.append(f"{'raise' if z > by['zeta'].value else 'set'} {by['zeta'].name} to {short(z)} and "
                       f"{'raise' if up else 'lower'} {by['omega_n'].name} to {short(w)}")
    return ", or ".join(out)


def short(v: float) -> str:
    """The shortest ``%g`` text (3 significant digits or more) that reads back as ``v`` exactly, so
    that the value named is the value that was checked."""
    for d in range(3, 18):
        t = f"{v:.{d}g}"
        if float(t) == v:
            return t
    return repr(v)


def nothing_passes(knobs: Sequence[Knob]) -> str:
    """The message when :func:`suggest` finds nothing: which settings were tried, both ways."""
    names = [k.name for k in knobs]
    listed = ", ".join(names[:-1]) + f" or {names[-1]}" if len(names) > 1 else names[0]
    return (f"no change of {listed} found that passes (each searched up and down within its domain, "
            f"and zeta with omega_n together)")
