"""The claims of the paper [P] (docs/theory.md bibliography), §3-§4, each with its criterion and the verdict
computed from the numbers measured by the comparison study (:mod:`.compare`).

The pattern is :mod:`.thesis_claims`'s: a :class:`~.thesis_claims.Claim` carries the source
location, what the source says, the criterion written out, the measured numbers and ``ok``
computed by that criterion.  The functions take the studies' result dicts, so a test can run the
studies at reduced size and check the same verdict code.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .compare_ideal import ideal_config, ideal_setup
from .compare_linear import CONTROLLERS, Setup, disturbance_run, gains_for
from .tables import md_table
from .thesis_claims import Claim

L = [c[0] for c in CONTROLLERS]
SRC = "paper [P]"


def _f(v: list[float], unit: str = "") -> str:
    return " / ".join(f"{x:.3g}" for x in v) + (f" {unit}" if unit else "")


def c_xr_formulas(s: Setup | None = None) -> Claim:
    """§3, eqs. 11/18/22: the disturbance rejection factor of each scheme, measured on ideal sensors."""
    s = ideal_setup(0.01, duration=3.2) if s is None else s
    s = Setup(**{**s.__dict__, "dist": 0.05})
    cases = [(f"S{k}", ideal_config(s, k, False), False) for k in (1, 2, 3)]
    pred = [gains_for(s, f"scheme{k}").X_R for k in (1, 2, 3)]
    meas = [m["X_R_meas"] for m in disturbance_run(s, cases)]
    err = [abs(m / p - 1) for m, p in zip(meas, pred)]
    return Claim("P-XR", f"{SRC} §3.1-3.3, eqs. 11, 18, 22", "X_R = K_P k_TP, K_P k_TP K_V, K_P k_TP K_V K_A",
                 "measured X_R = V_d/(T Σe) within 1 % of the formula for schemes 1/2/3 (T = 10 ms, no "
                 "quantisation, step disturbance at rest)",
                 f"predicted {_f(pred)}; measured {_f(meas)}", max(err) < 0.01, {"pred": pred, "meas": meas})


def c_rejects_best(lin: dict[str, Any]) -> Claim:
    """§3.3 and §5: scheme 3 rejects disturbances best (largest X_R, smallest peak error)."""
    r = lin["rows"]
    x = [r[L[i]]["X_R_meas"] for i in range(3)]
    pk = [r[L[i]]["peak_dist_err"] for i in range(3)]
    return Claim("P-reject", f"{SRC} §3.3, §5", "scheme 3 guarantees excellent disturbance rejection",
                 "measured X_R ordered 1 < 2 < 3 and peak disturbance error 1 > 2 > 3 (main table, equal ω_n "
                 "for 2 and 3)", f"X_R {_f(x)}; peak {_f(pk, 'rad')}",
                 x[2] > x[1] > x[0] and pk[2] < pk[1] < pk[0], {"X_R": x, "peak": pk})


def c_recovery_2_vs_1(rec: dict[str, Any]) -> Claim:
    """§3.2, eq. 19: scheme 2 recovers faster than scheme 1 (T_m < T_P)."""
    tr = {T: (d["scheme 1"]["t_recovery"], d["scheme 2"]["t_recovery"]) for T, d in rec["data"].items()}
    return Claim("P-rec21", f"{SRC} §3.2, eq. 19", "T_R = max(T_m, 1/(ζω_n)): an improvement over scheme 1 "
                 "since T_m < T_P", "measured recovery of scheme 2 below scheme 1's at every period",
                 "; ".join(f"T = {T * 1e3:g} ms: {a:.3g} -> {b:.3g} s" for T, (a, b) in tr.items()),
                 all(b < a for a, b in tr.values()), {"tr": tr})


def _rec3(rec: dict[str, Any], T: float, lab: str) -> tuple[bool, list[float]]:
    d = rec["data"][T]
    tr = [d["scheme 1"]["t_recovery"], d["scheme 2"]["t_recovery"], d[lab]["t_recovery"]]
    return tr[2] < min(tr[0], tr[1]), tr


def c_recovery_3(rec: dict[str, Any], T: float, equal: bool) -> Claim:
    """§3.3, eq. 23: scheme 3 recovers fastest; with T_A = T_m (equal) or T_A < T_m (the paper's argument)."""
    lab = "scheme 3, T_A = T_m" if equal else rec["lt"]
    ok, tr = _rec3(rec, T, lab)
    d = rec["data"][T][lab]
    cond = ("T_A = T_m (the main table's design): eq. 23 then predicts the same T_R as eq. 19 for scheme 2, "
            "so this is not the paper's argument" if equal else
            f"T_A = {rec['ta_fraction']:g} T_m < T_m with g = k_m K_A k_TA = {d['g']:.3g}, g T_A = "
            f"{d['gTA_over_Tm']:.3g} T_m > T_m (the paper's condition), same ω_n, ζ")
    return Claim(f"P-rec3-{'eq' if equal else 'lt'}-{T * 1e3:g}ms", f"{SRC} §3.3, eq. 23",
                 "T_R = max(T_A, 1/(ζω_n)) where T_A can be made less than T_m: scheme 3 recovers fastest",
                 f"T = {T * 1e3:g} ms, {cond}: measured recovery of scheme 3 below schemes 1 and 2",
                 f"recovery {_f(tr, 's')} (schemes 1/2/3); T_R of scheme 3 from its disturbance pole "
                 f"{d['T_R_pole']:.3g} s", ok, {"tr": tr})


def c_perfect_tracking(ideal: dict[str, Any]) -> Claim:
    """§4, eqs. 27-29: perfect tracking with decentralized feedforward in the linear model."""
    D = ideal["data"]
    order = {k: D[k]["order"] for k in (1, 2, 3)}
    flat = {k: max(D[k]["no_ff"]) / min(D[k]["no_ff"]) - 1 for k in (1, 2, 3)}
    ok = all(abs(o - 1) < 0.1 for k in order for o in order[k]) and all(v < 0.05 for v in flat.values())
    P = ideal["periods"]
    m = "; ".join(f"S{k}: ff {_f(D[k]['ff'], 'rad')} (order {_f(order[k])}), no ff {_f(D[k]['no_ff'], 'rad')}"
                  for k in (1, 2, 3))
    return Claim("P-perfect", f"{SRC} §4, eqs. 27-29", "perfect tracking of the desired trajectory within the "
                 "linear model", f"ideal linear drive, T = {_f([p * 1e3 for p in P], 'ms')}: the feedforward "
                 "error vanishes with T at first order (the ZOH/sampling residual; order within 0.1 of 1) while "
                 "the error without feedforward does not change with T (< 5 %)", m, ok,
                 {"order": order, "flat": flat})


def c_ff_improves(lin: dict[str, Any]) -> Claim:
    """§4 and §5: feedforward enhances the tracking of every scheme (main table)."""
    r = lin["rows"]
    imp = [(r[L[i]]["max_track_err"], r[L[i + 3]]["max_track_err"]) for i in range(3)]
    return Claim("P-ff", f"{SRC} §4, §5", "the linear feedforward actions enhance the tracking performance",
                 "max tracking error with decentralized ff below without, for schemes 1/2/3 (main table: load, "
                 "quantisation)", ", ".join(f"S{i + 1} {a:.3g} -> {b:.3g} rad" for i, (a, b) in enumerate(imp)),
                 all(b < a for a, b in imp), {"imp": imp})


def c_saturation_loses_tracking(sat: dict[str, Any], factor: float = 10.0) -> Claim:
    """§4: trajectory tracking is lost when any of the limited quantities saturates."""
    rows = sat["rows"]
    ok = all(d["t_sat"] > 0 and d["ratio"] >= factor for d in rows)
    m = "; ".join(f"S{d['scheme']} {d['limit']}: {d['t_sat']:.3g} s, {d['e_sat']:.3g} vs {d['e0_sat']:.2g} rad "
                  f"(x{d['ratio']:.3g})" for d in rows)
    return Claim("P-sat", f"{SRC} §4", "trajectory tracking is lost when any of the limited quantities "
                 "(velocity, acceleration, voltage) saturates", f"each limit acts (time in its status bits > 0) and "
                 f"max abs(e) while it acts >= {factor:g} x the unsaturated run's on the same samples (ideal "
                 "linear drive)", m, ok, {"rows": rows})


def c_equivalent(lin: dict[str, Any]) -> Claim:
    """§4: the PI / PID / PIDD² regulators are equivalent to schemes 1/2/3 in disturbance rejection."""
    r = lin["rows"]
    ud = [float(np.max(np.abs(r[L[i + 3]]["u_dist"] - r[L[i + 6]]["u_dist"])) /
                max(float(np.max(np.abs(r[L[i + 3]]["u_dist"]))), 1e-300)) for i in range(3)]
    eq = [abs(r[L[i + 3]]["max_track_err"] - r[L[i + 6]]["max_track_err"]) / r[L[i + 3]]["max_track_err"]
          for i in range(3)]
    return Claim("P-equiv", f"{SRC} §4, Figs. 11-13", "the equivalent position-only regulators are equivalent in "
                 "disturbance rejection and trajectory tracking", "disturbance-response commands of scheme k and "
                 "its PI/PID/PIDD² differ by < 1e-6 of the peak", f"command difference {max(ud):.2g} of the peak; "
                 f"max tracking errors with ff differ by {', '.join(f'{100 * v:.2g} %' for v in eq)} (the "
                 "regulator's voltage ff (θ̇_d + T θ̈_d)/k_m against the nested form's discrete integral of θ̈_d)",
                 max(ud) < 1e-6, {"ud": ud, "eq": eq})


def c_arm(arm: dict[str, Any]) -> list[Claim]:
    """§5 (the three-joint robot): decentralized ff and the model-based (inverse model) term on the arm."""
    a_no, a_ff, a_ct = arm[L[2]]["gripper_err"], arm[L[5]]["gripper_err"], arm[L[9]]["gripper_err"]
    a_pid = arm[L[7]]["gripper_err"]
    return [Claim("P-arm-ff", f"{SRC} §5", "feedforward enhances tracking (three-joint robot)",
                  "gripper error of scheme 3 with decentralized ff below without (Stanford arm, thesis 5.2 path)",
                  f"{a_no:.3g} -> {a_ff:.3g} m", a_ff < a_no, {"no": a_no, "ff": a_ff}),
            Claim("P-arm-pid", f"{SRC} §5", "improved performance of the scheme with acceleration feedback over "
                  "the conventional PID scheme", "gripper error of scheme 3 + ff (controller 6) below PID + ff "
                  "(controller 8), Stanford arm", f"{a_pid:.3g} (PID) vs {a_ff:.3g} m (scheme 3)", a_ff < a_pid,
                  {"pid": a_pid, "ff": a_ff}),
            Claim("P-arm-ct", f"{SRC} §5", "comparable performance with a model-based control scheme",
                  "gripper error of scheme 3 + ff within a factor 2 of scheme 3 + ff + inverse model (controller "
                  "10; the paper's robot was a parallel prototype, this is the Stanford arm)",
                  f"{a_ff:.3g} vs {a_ct:.3g} m (ratio {a_ff / a_ct:.3g})", a_ff <= 2.0 * a_ct,
                  {"ff": a_ff, "ct": a_ct})]


def all_claims(lin: dict[str, Any], rec: dict[str, Any], ideal: dict[str, Any], sat: dict[str, Any],
               arm: dict[str, Any] | None = None) -> list[Claim]:
    """Every §3-§5 claim in source order, from the studies' results (``arm`` optional)."""
    out = [c_xr_formulas(), c_rejects_best(lin), c_recovery_2_vs_1(rec)]
    for T in rec["data"]:
        out.append(c_recovery_3(rec, T, equal=True))
        out.append(c_recovery_3(rec, T, equal=False))
    out += [c_perfect_tracking(ideal), c_ff_improves(lin), c_saturation_loses_tracking(sat), c_equivalent(lin)]
    if arm:
        out += c_arm(arm)
    return out


def claims_table(claims: list[Claim]) -> str:
    """Markdown table: claim, source, criterion, measured, verdict."""
    return md_table([[c.claim, c.source, c.criterion, c.measured, f"**{c.verdict}**"] for c in claims],
                    ["claim", "source", "criterion", "measured", "verdict"])
