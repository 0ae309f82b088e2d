"""The comparison study, saturation part (paper §4): "trajectory tracking is lost when any of the
[limited] quantities saturates".

Each limit the schemes offer (scheme 1: sat_u; scheme 2: sat_V, sat_u; scheme 3: sat_V, sat_A, sat_u)
is set to ``fraction`` (70 %) of the peak its quantity reaches in the unsaturated run of the same
scheme, one limit at a time, so that it really acts.  The drive is the ideal linear one of
:mod:`.compare_ideal` (no load, no quantisation, tachometer velocity) so that the unsaturated run
tracks to the discretisation error only and any loss is the limit's.  Time in saturation is read
from the status bits (``St.SAT_V_*``, ``St.SAT_A_*``, ``St.SAT_U_*``); the tracking loss is the
max abs(e) on the samples where the limit acts against the unsaturated run's max abs(e) on the same
samples.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..core.config import Limit
from ..core.constants import St
from .compare_ideal import ideal_config, ideal_setup
from .compare_linear import Setup, run_linear
from .tables import md_table

#: status bits of each limit (either direction)
SAT_BITS = {"sat_V": int(St.SAT_V_HI | St.SAT_V_LO), "sat_A": int(St.SAT_A_HI | St.SAT_A_LO),
            "sat_u": int(St.SAT_U_HI | St.SAT_U_LO)}
#: the limits each scheme has (paper §4: the more loops, the more quantities can be limited)
LIMITS = {1: ("sat_u",), 2: ("sat_V", "sat_u"), 3: ("sat_V", "sat_A", "sat_u")}
_FIELD = {"sat_V": ("sat_v", "ref_v"), "sat_A": ("sat_a", "ref_a"), "sat_u": ("sat_u", "u_cmd")}


def saturation_study(s: Setup | None = None, fraction: float = 0.7, after: float = 0.3) -> dict[str, Any]:
    """Run every (scheme, limit) case and its unsaturated twin; return ``{'rows': [...], 'table': md}``.

    Each row: scheme, limit, limit value, time in that limit [s] (and in any other limit [s]),
    max abs(e) while it acts [rad], the unsaturated max abs(e) on the same samples [rad], their
    ratio, and max abs(e) from ``after`` s past the last saturated sample to the end (the
    tracking regained) against the unsaturated run's on the same window.
    """
    s = s or ideal_setup(0.01, duration=3.0)
    base = {k: ideal_config(s, k, True) for k in (1, 2, 3)}
    r0 = run_linear(s, [(f"S{k}", base[k], False) for k in (1, 2, 3)])
    cases, keys = [], []
    for k in (1, 2, 3):
        for lim in LIMITS[k]:
            field, sig = _FIELD[lim]
            peak = float(np.max(np.abs(getattr(r0["log"], sig)[:, k - 1, 0])))
            cfg = dataclasses.replace(base[k], **{field: Limit.symmetric(fraction * peak)})
            cases.append((f"S{k} {lim}", cfg, False))
            keys.append((k, lim, fraction * peak))
    r = run_linear(s, cases)
    t, log = r["t"], r["log"]
    rows, out = [], []
    for b, (k, lim, val) in enumerate(keys):
        st = log.status[:, b, 0].astype(np.int64)
        on = (st & SAT_BITS[lim]) != 0
        other = (st & (sum(SAT_BITS.values()) - SAT_BITS[lim])) != 0
        e = np.abs(log.err[:, b, 0])
        e0 = np.abs(r0["log"].err[:, k - 1, 0])
        idx = np.nonzero(on)[0]
        e_sat = float(e[on].max()) if idx.size else 0.0
        e0_sat = float(e0[on].max()) if idx.size else 0.0
        tail = t > (t[idx[-1]] + after if idx.size else 0.0)
        d = {"scheme": k, "limit": lim, "value": val, "t_sat": float(on.sum() * s.T),
             "t_other": float(other.sum() * s.T), "e_sat": e_sat, "e0_sat": e0_sat,
             "ratio": e_sat / e0_sat if e0_sat > 0 else float("inf"),
             "e_after": float(e[tail].max()) if tail.any() else 0.0,
             "e0_after": float(e0[tail].max()) if tail.any() else 0.0,
             "t_on": (float(t[idx[0]]), float(t[idx[-1]])) if idx.size else (float("nan"),) * 2}
        out.append(d)
        unit = {"sat_V": "rad/s", "sat_A": "rad/s²", "sat_u": "V"}[lim]
        rows.append([f"scheme {k}", f"{lim} = ±{val:.3g} {unit}", d["t_sat"], d["t_other"],
                     f"{d['t_on'][0]:.2f}-{d['t_on'][1]:.2f}", e_sat, e0_sat, d["ratio"], d["e_after"],
                     d["e0_after"]])
    head = ["scheme", "limit (70 % of its unsaturated peak)", "t in this limit [s]", "t in other limits [s]",
            "acts on [s]", "max abs(e) while it acts [rad]", "unsaturated, same samples [rad]", "ratio",
            f"max abs(e) from {after} s after release [rad]", "unsaturated, same window [rad]"]
    return {"rows": out, "table": md_table(rows, head), "setup": s, "t": t, "err": log.err[:, :, 0],
            "err0": r0["log"].err[:, :, 0], "sat_on": [(log.status[:, b, 0].astype(np.int64) & SAT_BITS[lim]) != 0
                                                      for b, (_k, lim, _v) in enumerate(keys)]}


def plot_saturation(sat: dict[str, Any], path: str) -> None:
    """Write a PNG of each saturated case's tracking error against its unsaturated twin, the samples
    where the limit acts shaded, to ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, t = sat["rows"], sat["t"]
    fig, ax = plt.subplots(len(rows), 1, figsize=(10, 2.0 * len(rows)), sharex=True)
    for b, (a, d) in enumerate(zip(ax, rows)):
        a.plot(t, sat["err"][:, b], label=f"scheme {d['scheme']}, {d['limit']} ±{d['value']:.3g}")
        a.plot(t, sat["err0"][:, d["scheme"] - 1], "--", label="unsaturated")
        a.fill_between(t, 0, 1, where=sat["sat_on"][b], alpha=0.15, transform=a.get_xaxis_transform(),
                       label="limit acts")
        a.set_ylabel("e [rad]")
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7, loc="upper right")
    ax[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
