"""The claims of thesis chapter 5, each measured on the signal, joint and window the thesis uses.

A :class:`Claim` carries the source location, what the source says, the measured numbers
and the verdict computed from them by the claim's criterion (written out in ``criterion``).
Orderings are strict: a tie (equal values, or two runs that both never settle) gives no
verdict, with the reason (``Claim.reason``).  The runs come from :mod:`.thesis_runs` (the
shipped files and their variants only) through a :class:`Runs` source, or from the sweep
``thesis_claim_map`` (:mod:`.claim_map`) through the same interface.

Measures (docs/theory.md §7): the learning time is read on the tracking error
(:func:`ijc_rt.design.metrics.learning_time`) on the first motion phase after the learning signal
(:data:`LEARN_WINDOW`); the recovery time of 5.3 is from the droop peak back within
:data:`ijc_rt.design.metrics.RECOVERY_BAND` of the droop (:func:`ijc_rt.design.metrics.recovery_time`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from ..design.metrics import LEARN_FRACTION, RECOVERY_BAND
from .thesis_runs import Errors, errors, run, run_learned

C123 = ("control1", "control2", "control3")
#: learning windows [s] and joint: the first motion phase after the 0-0.2 s learning signal (5.4.1:
#: joint 1 accelerates on 0.2-0.4 s, up to the discontinuity; 5.4.2: the whole motion).  On 0-0.2 s
#: the error is the learning signal's own response and does not decay for any control.
LEARN_WINDOW = {"5.4.1": (3, 0.2, 0.4), "5.4.2": (1, 0.2, 1.2)}
#: 5.3 recovery: grasp at 0.75 s, droop peak sought on 0.75-0.95 s, recovery judged up to 1.5 s (end of the
#: return line)
RECOVERY_WINDOW = (2, 0.75, 0.95, 1.5)


class Runs:
    """Where the claims read their runs: the shipped files (+ an override document)."""

    def __init__(self, override: dict[str, Any] | None = None, bus: str | None = None) -> None:
        self.override, self.bus = override, bus

    def errors(self, exp: str, variant: str) -> Errors:
        """Joint-side errors of experiment ``exp`` with ``variant`` (``learned_A/B``: Fig. 5.10 runs)."""
        if variant.startswith("learned_"):
            if self.bus is not None:
                raise KeyError(f"{variant} with a bus alternative is not run")
            return errors(run_learned(variant, self.override))
        return errors(run(exp, variant, self.override, self.bus))


Source = Runs


def _src(x: Any) -> Any:
    return x if hasattr(x, "errors") else Runs(x)


@dataclass
class Claim:
    """One claim: ``ok`` is computed from ``values`` by ``criterion``; None = no verdict (``reason``)."""

    key: str
    source: str
    claim: str
    criterion: str
    measured: str
    ok: bool | None
    values: dict[str, Any] = field(default_factory=dict)
    reason: str = ""

    @property
    def verdict(self) -> str:
        """``confirmed``, ``NOT confirmed`` or ``no verdict``."""
        return {True: "confirmed", False: "NOT confirmed", None: "no verdict"}[self.ok]


def less(a: float, b: float) -> bool | None:
    """Strict ``a < b``; None when undecidable: equal (a tie, also inf = inf) or NaN."""
    if math.isnan(a) or math.isnan(b) or a == b:
        return None
    return a < b


def all_of(*xs: bool | None) -> bool | None:
    """Three-valued AND: False if any is False, else None if any is None, else True."""
    if any(x is False for x in xs):
        return False
    return None if any(x is None for x in xs) else True


def _why(ok: bool | None, what: str) -> str:
    return "" if ok is not None else what


def _fmt(v: list[float], unit: str) -> str:
    return " / ".join(f"{x:.3g}" for x in v) + f" {unit}"


def best_on_joints(exp: str, t0: float, t1: float, want: str, src: Any = None,
                   variants: tuple[str, ...] = C123) -> tuple[bool | None, dict[str, Any]]:
    """Whether ``want`` has the strictly smallest max abs(e) on at least 2 of the 3 joints on
    [t0, t1]; None when ties on the other joints decide it."""
    s = _src(src)
    E = {v: s.errors(exp, v) for v in variants}
    mx = {v: [E[v].max(j, t0, t1) for j in (1, 2, 3)] for v in variants}
    res = [all_of(*(less(mx[want][j], mx[w][j]) for w in variants if w != want)) for j in range(3)]
    wins, ties = sum(r is True for r in res), sum(r is None for r in res)
    ok = True if wins >= 2 else (None if wins + ties >= 2 else False)
    return ok, {"max": mx, "wins": wins, "ties": ties}


def c_5_2_best(src: Any = None) -> Claim:
    """5.2: control 2 gives the best performance (position errors, Figs. 5.4-5.6)."""
    ok, v = best_on_joints("5.2", 0.2, 1.5, "control2", src)
    m = "; ".join(f"joint {j + 1}: " + _fmt([v["max"][c][j] for c in C123], "rad" if j < 2 else "m")
                  for j in range(3))
    return Claim("5.2-best", "thesis 5.2, Figs. 5.4-5.6", "control 2 gives the best performance",
                 "control 2 has the strictly smallest max abs(e) on >= 2 of the 3 joints on 0.2-1.5 s (after an "
                 "initial learning period; max errors of controls 1 / 2 / 3)", m, ok, v,
                 _why(ok, "control 2 ties for the smallest error on a deciding joint"))


def c_5_3_other(src: Any = None) -> Claim:
    """5.2: the ranking holds for other straight lines and loads (5.3 is one: another line, a payload)."""
    ok1, v1 = best_on_joints("5.3", 0.2, 0.65, "control2", src)
    ok2, v2 = best_on_joints("5.3", 0.85, 1.5, "control2", src)
    ok = all_of(ok1, ok2)
    m = f"5.3 out (unloaded): control 2 strictly best on {v1['wins']} joints; return (5.4 kg): on {v2['wins']} joints"
    return Claim("5.2-general", "thesis 5.2 (last paragraph), tested on 5.3", "control 2 best also for other "
                 "straight lines and loading conditions", "control 2 best (as 5.2-best) on the 5.3 out line "
                 "0.2-0.65 s and on its loaded return 0.85-1.5 s", m, ok, {"out": v1, "return": v2},
                 _why(ok, "control 2 ties for the smallest error on a deciding joint"))


def c_5_3_recovery(src: Any = None) -> Claim:
    """5.3: with control 2, link 2 droops after the grasp but recovers very quickly."""
    s = _src(src)
    j, te, tp, t1 = RECOVERY_WINDOW
    rec = {v: s.errors("5.3", v).recovery(j, te, tp, t1) for v in ("fixed",) + C123}
    ok = less(rec["control2"][0], rec["fixed"][0])
    tr = [rec[v][0] for v in ("fixed",) + C123]
    dr = [rec[v][1] for v in ("fixed",) + C123]
    return Claim("5.3-recovery", "thesis 5.3, Fig. 5.8", "link 2 droops after the grasp (0.75 s) but recovers "
                 "very quickly (control 2)", f"joint-2 recovery time (from the droop peak on {te}-{tp} s back within "
                 f"{RECOVERY_BAND:g} of the droop, judged to {t1} s) of control 2 strictly below the fixed-gain "
                 "scheme 3's", f"recovery fixed / controls 1 / 2 / 3: {_fmt(tr, 's')}; droop {_fmt(dr, 'rad')}",
                 ok, {"recovery": tr, "droop": dr},
                 _why(ok, "control 2 and the fixed gains recover equally (or neither recovers by 1.5 s)"))


def c_5_4_1_disc(src: Any = None) -> Claim:
    """5.4.1: controls 1 and 3 reject the coupling at the 0.4 s discontinuity better than control 2."""
    s = _src(src)
    mx = [s.errors("5.4.1", c).max(3, 0.4, 0.6) for c in C123]
    ok = all_of(less(mx[0], mx[1]), less(mx[2], mx[1]))
    return Claim("5.4.1-disc", "thesis 5.4.1, Fig. 5.11; 5.5", "control 2 deviates sharply at t = 0.4 s; "
                 "controls 1 and 3 give superior disturbance rejection", "joint-3 max abs(e) on 0.4-0.6 s: controls 1 "
                 "and 3 strictly below control 2", _fmt(mx, "m"), ok, {"max": mx}, _why(ok, "equal errors"))


def _runs_ab(src: Any, a: str, b: str, key: str, label: str, words: str) -> Claim:
    s = _src(src)
    A, B, c2 = s.errors("5.4.1", a), s.errors("5.4.1", b), s.errors("5.4.1", "control2")
    ea, eb = A.max(3, 0.0, 0.3), B.max(3, 0.0, 0.3)
    da, db, d2 = A.max(3, 0.4, 0.6), B.max(3, 0.4, 0.6), c2.max(3, 0.4, 0.6)
    ok = all_of(less(ea, eb), less(db, d2))
    return Claim(key, "thesis 5.4.1, Fig. 5.10", "run B (skewed θ̂3(0)): overall poor from slow convergence on "
                 "0-0.3 s, rejection at 0.4 s acceptable", f"{words}: joint-3 max abs(e) on 0-0.3 s strictly larger in "
                 "run B than in run A, and on 0.4-0.6 s run B strictly below control 2",
                 f"{label} 0-0.3 s: A {ea:.3g}, B {eb:.3g} m; 0.4-0.6 s: A {da:.3g}, B {db:.3g}, control 2 {d2:.3g} m",
                 ok, {"early": (ea, eb), "disc": (da, db, d2)}, _why(ok, "equal errors"))


def c_5_4_1_runs(src: Any = None) -> Claim:
    """Fig. 5.10 as the thesis words it: θ̂(0) of joint 3 perturbed from the learned vector."""
    return _runs_ab(src, "learned_A", "learned_B", "5.4.1-runsAB", "learned θ̂:",
                    "θ̂3(0) = the vector control 1 learned, b̂0 / 1.2 (A) and / 4 (B)")


def c_5_4_1_runs_crude(src: Any = None) -> Claim:
    """A different experiment (the files' ``control1_runA/B``): the crude model's inertia perturbed."""
    c = _runs_ab(src, "control1_runA", "control1_runB", "5.4.1-runsAB-crude", "crude:",
                 "a different experiment, not the thesis's: the crude drive model's inertia x 1.2 (A) and x 4 (B), "
                 "couplings starting at 0")
    c.source = "variant of Fig. 5.10 (not the thesis's wording)"
    return c


def _learn(src: Any, exp: str) -> list[float]:
    j, t0, t1 = LEARN_WINDOW[exp]
    s = _src(src)
    return [s.errors(exp, c).learning_time(j, t0, t1) for c in C123]


def _lt_fmt(v: list[float], exp: str) -> str:
    t1 = LEARN_WINDOW[exp][2] - LEARN_WINDOW[exp][1]
    return " / ".join(f"> {t1:.3g}" if math.isinf(x) else f"{x:.3g}" for x in v) + " s"


_LT = (f"learning time = time from the window start after which abs(e) stays below {LEARN_FRACTION:g} of its "
       "peak on the window")


def c_5_4_1_learn(src: Any = None) -> Claim:
    """5.4.1: longer learning times of controls 1 and 3 than control 2 (joint 3)."""
    lt = _learn(src, "5.4.1")
    ok = all_of(less(lt[1], lt[0]), less(lt[1], lt[2]))
    return Claim("5.4.1-learn", "thesis 5.4.1, Fig. 5.11", "longer learning times of controls 1 and 3 than "
                 "control 2", f"joint 3 on 0.2-0.4 s ({_LT}): controls 1 and 3 strictly longer than control 2",
                 _lt_fmt(lt, "5.4.1"), ok, {"lt": lt}, _why(ok, "equal learning times (or none settles in the window)"))


def c_5_4_2_best(src: Any = None) -> Claim:
    """5.4.2: controls 2 and 3 give superior performance over control 1 (joint 1)."""
    s = _src(src)
    mx = [s.errors("5.4.2", c).max(1, 0.2, 1.2) for c in C123]
    ok = all_of(less(mx[1], mx[0]), less(mx[2], mx[0]))
    return Claim("5.4.2-best", "thesis 5.4.2, Fig. 5.13", "controls 2 and 3 superior to control 1",
                 "joint-1 max abs(e) on 0.2-1.2 s of controls 2 and 3 strictly below control 1", _fmt(mx, "rad"),
                 ok, {"max": mx}, _why(ok, "equal errors"))


def c_5_4_2_learn(src: Any = None) -> Claim:
    """5.4.2: the learning time of control 1 is longer than that of control 2 (joint 1)."""
    lt = _learn(src, "5.4.2")
    ok = less(lt[1], lt[0])
    return Claim("5.4.2-learn", "thesis 5.4.2, Fig. 5.13", "learning time of control 1 longer than control 2",
                 f"joint 1 on 0.2-1.2 s ({_LT}): control 1 strictly longer than control 2", _lt_fmt(lt, "5.4.2"),
                 ok, {"lt": lt}, _why(ok, "equal learning times (or neither settles in the window)"))


def c_5_5_order(src: Any = None) -> Claim:
    """5.5: convergence is slower with more parameters (2: 3, 3: 7, 1: 11), Figs. 5.11 and 5.13."""
    a, b = _learn(src, "5.4.1"), _learn(src, "5.4.2")
    ok = all_of(*(less(x[1], x[2]) for x in (a, b)), *(less(x[2], x[0]) for x in (a, b)))
    return Claim("5.5-order", "thesis 5.5, Figs. 5.11, 5.13", "convergence slower with more parameters "
                 "(learning time control 2 < 3 < 1)", "learning times (as 5.4.1-learn / 5.4.2-learn) strictly ordered "
                 "2 < 3 < 1 in 5.4.1 (joint 3) and 5.4.2 (joint 1)",
                 f"5.4.1: {_lt_fmt(a, '5.4.1')}; 5.4.2: {_lt_fmt(b, '5.4.2')}", ok, {"5.4.1": a, "5.4.2": b},
                 _why(ok, "two learning times are equal (or both never settle) and no pair is reversed"))


MODEL3_WINDOWS = (("5.2", None, 0.2, 1.5), ("5.3", None, 0.2, 1.8), ("5.4.1", 3, 0.2, 0.6), ("5.4.2", 1, 0.2, 1.2))


def c_5_5_model3(src: Any = None) -> Claim:
    """5.5: model 3 in between, good for a wide variety (never the worst of the three)."""
    s = _src(src)
    worst: dict[str, str] = {}
    res = []
    for exp, j, t0, t1 in MODEL3_WINDOWS:
        E = {c: s.errors(exp, c) for c in C123}
        if j is None:   # joint errors normalised by the largest of the three, summed over joints
            mx = {c: [E[c].max(k, t0, t1) for k in (1, 2, 3)] for c in C123}
            score = {c: sum(mx[c][k] / max(mx[d][k] for d in C123) for k in range(3)) for c in C123}
        else:
            score = {c: E[c].max(j, t0, t1) for c in C123}
        worst[exp] = max(score, key=lambda c: score[c])
        above = [less(score["control3"], score[c]) for c in C123 if c != "control3"]   # another is worse
        res.append(True if any(x is True for x in above) else (None if None in above else False))
    ok = all_of(*res)
    return Claim("5.5-model3", "thesis 5.5 (last paragraph)", "model 3 in between: good performance for a wide "
                 "variety of trajectories", "control 3 is strictly not the worst of the three in any experiment "
                 "(5.2/5.3: max joint errors normalised per joint and summed; 5.4.1 joint 3; 5.4.2 joint 1)",
                 "worst: " + ", ".join(f"{e} {w}" for e, w in worst.items()), ok, {"worst": worst},
                 _why(ok, "control 3 ties for the worst score"))


CLAIMS: tuple[Callable[..., Claim], ...] = (c_5_2_best, c_5_3_other, c_5_3_recovery, c_5_4_1_disc, c_5_4_1_runs,
                                            c_5_4_1_runs_crude, c_5_4_1_learn, c_5_4_2_best, c_5_4_2_learn,
                                            c_5_5_order, c_5_5_model3)
"""Every chapter-5 claim, in thesis order (``5.4.1-runsAB-crude`` is a labelled different experiment)."""


def all_claims(src: Any = None) -> list[Claim]:
    """Every claim measured (``src``: an override document merged over every run, or a :class:`Runs`)."""
    return [f(src) for f in CLAIMS]
