"""The comparison study, recovery part (paper §3.3, eq. 23): "T_R = max{T_A, 1/(ζ ω_n)}, where T_A
can be made less than T_m" -- the argument for scheme 3 recovering faster than scheme 2, whose
T_R = max{T_m, 1/(ζ ω_n)} (eq. 19).

With T_A = T_m (the pole-cancelling design of the main table) both are max{T_m, 1/(ζω_n)}: the
argument needs T_A < T_m, which the paper allows under its alternative condition
k_m K_A k_TA T_A > T_m with k_m K_A k_TA > 1.  Here scheme 3 keeps the study's ω_n and ζ, takes
g = k_m K_A k_TA = 4 (X_R = ω_n² (1 + g)/k_m) and T_A = T_m/2, so g T_A = 2 T_m > T_m; the row
with the same g and T_A = T_m isolates T_A.  The PI zero then no longer cancels the motor pole;
the acceleration loop leaves the disturbance a real pole at -(1 + g)/(T_m + g T_A), the time
constant (T_m + g T_A)/(1 + g), between T_A and T_m (-> T_A for g >> 1).  Measured with the study's
sensors (4096-count encoder, 16-bit DAC) at rest, step disturbance, recovery = until abs(e) stays
below 5 % of its peak (:func:`.disturbance_run`).  SVF ω_f = 150 rad/s at 10 ms and 300 rad/s
(15 ω_n) at 1 ms: at 1000 rad/s the encoder steps through the filter saturate the g = 4 loop (the
sample-period table's X_R = -33 row).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

from ..core.config import Limit, SVFConfig
from ..design.gains import Drive, predict
from ..design.sampled import sampled_loop
from .compare_linear import Setup, config_for, disturbance_run, gains_for
from .tables import md_table

#: (T [s], SVF ω_f [rad/s]) of the two periods
PERIODS = ((0.01, 150.0), (0.001, 300.0))


def recovery_study(s: Setup | None = None, ta_fraction: float = 0.5, gain: float = 4.0,
                   periods: tuple[tuple[float, float], ...] = PERIODS) -> dict[str, Any]:
    """Schemes 1, 2, 3 (T_A = T_m, the study's g), 3 (T_A = T_m, g = ``gain``) and 3 (T_A =
    ta_fraction T_m, g = ``gain``) at each period: predicted and measured recovery;
    ``{'data': {T: {label: metrics}}, 'table': md}``."""
    s = s or Setup()
    rows, data = [], {}
    for T, wf in periods:
        s2 = Setup(**{**s.__dict__, "T": T, "svf_wn": wf})
        drv = Drive(s2.drive.k_m, s2.drive.T_m)
        g3 = gains_for(s2, "scheme3")
        s3 = Setup(**{**s2.__dict__, "accel_gain": gain})
        g3g = gains_for(s3, "scheme3")
        g3b = dataclasses.replace(g3g, T_A=ta_fraction * drv.T_m)
        cfg3b = g3b.servo_config(T=T, sat_u=Limit.symmetric(s2.sat_u), aw="clamp",
                                 svf=SVFConfig(wn=min(wf, 0.9 * math.pi / T), zeta=s2.svf_zeta3), ff_mode="none")
        cases = [("scheme 1", config_for(s2, "scheme1", False), False),
                 ("scheme 2", config_for(s2, "scheme2", False), False),
                 ("scheme 3, T_A = T_m", config_for(s2, "scheme3", False), False),
                 (f"scheme 3, g = {gain:g}, T_A = T_m", config_for(s3, "scheme3", False), False),
                 (f"scheme 3, g = {gain:g}, T_A = {ta_fraction:g} T_m", cfg3b, False)]
        gains = [gains_for(s2, "scheme1"), gains_for(s2, "scheme2"), g3, g3g, g3b]
        res = disturbance_run(s2, cases)
        data[T] = {}
        for (lab, cfg, _), G, m in zip(cases, gains, res):
            g = drv.k_m * G.K_A * G.k_ta
            zn = 1.0 / (G.zeta * G.omega_n)
            if G.scheme == "scheme1":
                tr = max(G.T_P, zn)
            elif G.scheme == "scheme2":
                tr = max(drv.T_m, zn)
            else:
                tr = max((drv.T_m + g * G.T_A) / (1.0 + g), zn)   # the real disturbance pole, exact
            poles = predict(G).poles
            slow = float(min(-p.real for p in poles))
            loop = sampled_loop(cfg, drv.k_m, drv.T_m)
            d = {"T_R_paper": G.T_R if G.scheme != "scheme3" else max(G.T_A, zn), "T_R_pole": tr,
                 "slowest_pole": slow, "t_recovery": m["t_recovery"], "peak": m["peak_dist_err"],
                 "X_R_meas": m["X_R_meas"], "X_R_pred": G.X_R, "t_sat": m["time_in_sat"],
                 "min_damping": loop.min_damping}
            data[T][lab] = d
            d["g"], d["gTA_over_Tm"] = g, g * G.T_A / drv.T_m
            rows.append([f"{T * 1e3:g}", lab, G.X_R, d["X_R_meas"], d["T_R_paper"], tr, 1.0 / slow,
                         d["t_recovery"], d["peak"], d["t_sat"], d["min_damping"]])
    head = ["T [ms]", "design", "X_R pred", "X_R meas", "T_R (eqs. 12/19/23) [s]",
            "T_R from the real disturbance pole [s]", "1/(slowest continuous pole) [s]",
            "recovery (5 %) meas [s]", "peak dist err [rad]", "t_sat [s]", "least discrete ζ"]
    return {"data": data, "table": md_table(rows, head), "ta_fraction": ta_fraction, "gain": gain,
            "lt": f"scheme 3, g = {gain:g}, T_A = {ta_fraction:g} T_m"}


def ta_sweep(s: Setup | None = None, fractions: tuple[float, ...] = (1.0, 0.75, 0.5, 0.25),
             gain: float = 4.0) -> tuple[str, dict[tuple[float, float], float]]:
    """Sensitivity of the scheme-3 recovery to T_A/T_m (ω_n, ζ, g kept) at both periods, against
    scheme 2; Markdown table and ``{(T, fraction): recovery [s]}``."""
    rows, out = [], {}
    for f in fractions:
        r = recovery_study(s, ta_fraction=f, gain=gain)
        for T, d in r["data"].items():
            x = d[r["lt"]]
            out[(T, f)] = x["t_recovery"]
            rows.append([f"{T * 1e3:g}", f"{f:g}", f"{x['gTA_over_Tm']:.3g}", x["T_R_pole"], x["t_recovery"],
                         d["scheme 2"]["t_recovery"], x["peak"], x["min_damping"]])
    return md_table(rows, ["T [ms]", "T_A / T_m", "g T_A / T_m (paper: > 1)", "T_R from the disturbance pole [s]",
                           "recovery scheme 3 [s]", "recovery scheme 2 [s]", "peak dist err [rad]",
                           "least discrete ζ"]), out
