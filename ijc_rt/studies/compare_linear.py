"""The comparison study, linear part: the ten controllers of the lecture's overview table on one
linear joint drive, and the effects of saturation, sample period and quantisation
(see :mod:`ijc_rt.studies.compare`)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from firmware_sim.linear_joint import LinearDrive, LinearJointPlant
from firmware_sim.rig import Reference, SensorSuite, run_loop
from firmware_sim.sensors import Quantizer

from ..core.config import Limit, SVFConfig, ServoConfig, scheme_base
from ..design.gains import Drive, Gains, design
from ..design.metrics import SAT_MASK
from ..design.sampled import max_omega_n, sampled_loop
from ..core.servo import ServoBank
from .tables import md_table

# (label, scheme, feedforward, computed torque)
CONTROLLERS: list[tuple[str, str, bool, bool]] = [
    ("1 regulation PI (position)", "scheme1", False, False),
    ("2 regulation PI (velocity)", "scheme2", False, False),
    ("3 regulation PI (acceleration)", "scheme3", False, False),
    ("4 tracking PI (position) + ff", "scheme1", True, False),
    ("5 tracking PI (velocity) + ff", "scheme2", True, False),
    ("6 tracking PI (acceleration) + ff", "scheme3", True, False),
    ("7 tracking PI on position error + ff", "pi", True, False),
    ("8 tracking PID on position error + ff", "pid", True, False),
    ("9 tracking PIDD2 on position error + ff", "pidd2", True, False),
    ("10 PIDD2 (acceleration) + ff + inverse model", "scheme3", True, True),
]


def base_of(scheme: str) -> str:
    """Nested scheme a controller is designed on (``pid`` -> ``scheme2``): :func:`ijc_rt.core.config.scheme_base`."""
    return f"scheme{scheme_base(scheme)}"


@dataclass
class Setup:
    """The linear study's drive, design requests, reference, load and sensors (units in the comments)."""

    drive: LinearDrive = LinearDrive(k_m=9.9, T_m=0.1, Ra_over_kt=20.0)
    T: float = 0.01
    zeta: float = 0.7
    omega: float = 20.0            # schemes 2, 3 [rad/s]
    omega1: float = 4.0            # scheme 1 (limited to 1/(2 zeta T_m) = 7.1 rad/s)
    accel_gain: float = 1.0        # scheme 3: k_m K_A k_TA (X_R = (1+g) omega^2/k_m)
    svf_wn: float = 150.0
    svf_zeta: float = 0.7          # schemes 1, 2 (velocity from the SVF)
    svf_zeta3: float = 1.5         # scheme 3: accel-loop damping ~ zeta_f / sqrt(1 + g): see decisions.md
    move: float = 2.0              # quintic move [motor rad] on [0.1, 1.1] s
    load: float = 0.02             # known load torque d = load * sin(theta) [N m] (inverse model)
    dist: float = 0.05             # unknown step disturbance at dist_time [N m] (V_d = 1 V)
    dist_time: float = 1.6
    duration: float = 3.2
    encoder_cpr: float | None = 4096
    dac: Quantizer | None = Quantizer(16, 10.0)
    sat_u: float = 10.0


def gains_for(s: Setup, scheme: str) -> Gains:
    """Design of ``scheme`` (or its nested base) on the study's drive."""
    drv = Drive(s.drive.k_m, s.drive.T_m)
    base = base_of(scheme)
    wn = s.omega1 if base == "scheme1" else s.omega
    X_R = wn * wn * (1 + s.accel_gain) / drv.k_m if base == "scheme3" else None
    return design(base, drv, wn, s.zeta, X_R=X_R)


def config_for(s: Setup, scheme: str, ff: bool, sat_u: float | None = None, aw: str = "clamp") -> ServoConfig:
    """Servo config of ``scheme`` (equivalent regulators from their nested base), feedforward on or off."""
    g = gains_for(s, scheme)
    cfg = g.servo_config(T=s.T, sat_u=Limit.symmetric(sat_u or s.sat_u), aw=aw,
                         svf=SVFConfig(wn=min(s.svf_wn, 0.9 * math.pi / s.T),
                                       zeta=s.svf_zeta3 if base_of(scheme) == "scheme3" else s.svf_zeta),
                         ff_mode="decentralized" if ff else "none")
    return cfg if scheme.startswith("scheme") else cfg.equivalent


def _reference(s: Setup, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.arange(n) * s.T
    u = np.clip((t - 0.1) / 1.0, 0, 1)
    on = ((t >= 0.1) & (t <= 1.1)).astype(float)
    pos = s.move * (10 * u**3 - 15 * u**4 + 6 * u**5)
    vel = s.move * (30 * u**2 - 60 * u**3 + 30 * u**4) * on
    acc = s.move * (60 * u - 180 * u**2 + 120 * u**3) * on
    return pos, vel, acc


def disturbance_run(s: Setup, cases: list[tuple[str, ServoConfig, bool]], duration: float = 8.0,
                    t_d: float = 0.2) -> list[dict[str, float]]:
    """At rest, unknown step torque s.dist at t_d only: measured X_R = V_d/(T sum e),
    recovery time (|e| below 5 % of its peak for good), peak error, and the command
    sequence (for the nested-vs-equivalent comparison)."""
    s2 = Setup(**{**s.__dict__, "move": 0.0, "load": 0.0, "dist_time": t_d, "duration": duration})
    r = run_linear(s2, cases)
    out = []
    for b in range(len(cases)):
        m = linear_metrics(s2, r, b)
        m["u"] = r["log"].u_cmd[:, b, 0].copy()
        out.append(m)
    return out


def run_linear(s: Setup, cases: list[tuple[str, ServoConfig, bool]]) -> dict[str, Any]:
    """Run cases [(label, cfg, inverse_model)] in one batch on the linear drive."""
    n = int(round(s.duration / s.T))
    B = len(cases)
    pos, vel, acc = _reference(s, n)
    t = np.arange(n) * s.T
    tile = lambda x: np.repeat(x[:, None, None], B, axis=1)  # noqa: E731
    ref = Reference(tile(pos), tile(vel), tile(acc))
    plant = LinearJointPlant(s.drive, T=s.T, batch=B)
    bank = ServoBank([c[1] for c in cases])
    bank.reset(0.0)
    inv = np.array([c[2] for c in cases], float)[None, :, None]
    v_ff = s.drive.Ra_over_kt * s.load * np.sin(tile(pos)) * inv
    step = np.where(t >= s.dist_time, s.dist, 0.0)

    def dist(k: int) -> np.ndarray:
        return s.load * np.sin(plant.theta) + step[k]

    sens = SensorSuite(encoder_cpr=s.encoder_cpr, dac=s.dac)
    log = run_loop(bank, plant, ref, s.T, sensors=sens, v_ff=v_ff, disturbance=dist)
    return {"t": t, "log": log, "pos": pos}


def linear_metrics(s: Setup, res: dict[str, Any], b: int) -> dict[str, float]:
    """Tracking errors [rad] before the disturbance, measured X_R, recovery time [s], peak disturbance
    error [rad] and time in saturation [s] of batch column ``b`` of :func:`run_linear`."""
    t, log = res["t"], res["log"]
    e = log.err[:, b, 0]
    move = t < s.dist_time
    after = t >= s.dist_time
    pre = (t >= s.dist_time - 0.2) & move
    ed = e[after] - (np.mean(e[pre]) if pre.any() else 0.0)
    V = s.drive.Ra_over_kt * s.dist
    peak = float(np.max(np.abs(ed)))
    X_meas = V / (s.T * float(np.sum(ed))) if abs(np.sum(ed)) > 0 else float("inf")
    above = np.nonzero(np.abs(ed) > 0.05 * peak)[0]
    t_rec = float((above[-1] + 1) * s.T) if above.size else 0.0
    st = log.status[:, b, 0]
    return {"max_track_err": float(np.max(np.abs(e[move]))),
            "rms_track_err": float(np.sqrt(np.mean(e[move] ** 2))),
            "peak_dist_err": peak, "X_R_meas": X_meas, "t_recovery": t_rec,
            "time_in_sat": float(((st & SAT_MASK) != 0).sum() * s.T)}


def linear_study(s: Setup) -> tuple[str, dict[str, Any]]:
    """The ten controllers on the linear drive: the Markdown table and ``{'rows': per controller, 'res': run}``."""
    cases = [(lab, config_for(s, sch, ff), ct) for lab, sch, ff, ct in CONTROLLERS]
    res = run_linear(s, cases)
    dist = disturbance_run(s, cases)
    rows, data = [], {}
    for b, (lab, sch, ff, ct) in enumerate(CONTROLLERS):
        m = linear_metrics(s, res, b)
        for k in ("X_R_meas", "t_recovery", "peak_dist_err"):
            m[k] = dist[b][k]
        m["u_dist"] = dist[b]["u"]
        g = gains_for(s, sch)
        loop = sampled_loop(cases[b][1], s.drive.k_m, s.drive.T_m)
        data[lab] = dict(m, X_R_pred=g.X_R, T_R_pred=g.T_R, scheme=sch, ff=ff, ct=ct,
                         discrete_damping=loop.min_damping)
        rows.append([lab, f"{g.omega_n:g}", g.X_R, m["X_R_meas"], g.T_R, m["t_recovery"],
                     m["peak_dist_err"], m["max_track_err"], m["rms_track_err"], m["time_in_sat"],
                     loop.min_damping])
    head = ["controller", "ω_n", "X_R pred", "X_R meas", "T_R pred [s]", "recovery (5 %) meas [s]",
            "peak dist err [rad]", "max track err [rad]", "rms track err [rad]", "t_sat [s]",
            "least discrete ζ"]
    res["labels"] = [c[0] for c in CONTROLLERS]
    return md_table(rows, head), {"rows": data, "res": res}


def effects(s: Setup) -> dict[str, str]:
    """Markdown tables of the saturation, sample-period, quantisation and largest-ω_n studies."""
    out: dict[str, str] = {}
    # saturation: 0.6 V acts during the move (peak ~0.8 V with the load), 1.5 V only in the
    # disturbance transient (the 1 V step plus the loop's overshoot); time in sat split by phase
    rows = []
    v_ss = s.drive.Ra_over_kt * (s.dist + s.load * abs(math.sin(s.move)))   # steady voltage after the step
    for sat in (0.6, 1.5):
        for aw in ("clamp", "backcalc", "none"):
            cases = [(f"S2 ff sat {sat} {aw}", config_for(s, "scheme2", True, sat_u=sat, aw=aw), False),
                     (f"S3 ff sat {sat} {aw}", config_for(s, "scheme3", True, sat_u=sat, aw=aw), False)]
            r = run_linear(s, cases)
            for b, c in enumerate(cases):
                m = linear_metrics(s, r, b)
                on = (r["log"].status[:, b, 0] & SAT_MASK) != 0
                mv = r["t"] < s.dist_time
                if sat >= v_ss:
                    dcols: list[Any] = [m["peak_dist_err"], m["t_recovery"]]
                else:
                    dcols = [f"not rejectable: needs {v_ss:.3g} V > {sat:g} V", "-"]
                rows.append([c[0], m["max_track_err"], *dcols, float(on[mv].sum() * s.T),
                             float(on[~mv].sum() * s.T)])
    out["saturation"] = md_table(rows, ["case", "max track err [rad]", "peak dist err [rad]",
                                    "recovery [s]", "t_sat in the move [s]", "t_sat after the disturbance [s]"])
    # sample period; the scheme-3 rows with g = 4 isolate the quantisation-driven limit cycle of the
    # 1 ms, ω_f = 1000 rad/s design (encoder on / off) and its fix (ω_f = 300 rad/s = 15 ω_n)
    rows = []
    for T, wf, zf, g, cpr, ks in ((0.01, 150.0, 1.5, 1.0, 4096, (1, 2, 3)), (0.001, 1000.0, 1.5, 1.0, 4096, (1, 2, 3)),
                                  (0.001, 1000.0, 3.0, 4.0, 4096, (3,)), (0.001, 1000.0, 3.0, 4.0, None, (3,)),
                                  (0.001, 300.0, 3.0, 4.0, 4096, (3,))):
        s2 = Setup(**{**s.__dict__, "T": T, "svf_wn": wf, "svf_zeta3": zf, "accel_gain": g, "encoder_cpr": cpr})
        cases = [(f"S{k} T={T}", config_for(s2, f"scheme{k}", True), False) for k in ks]
        r = run_linear(s2, cases)
        dr = disturbance_run(s2, cases)
        hold = (r["t"] >= 1.2) & (r["t"] < s2.dist_time)
        for b, (c, k) in enumerate(zip(cases, ks)):
            m = linear_metrics(s2, r, b)
            gg = gains_for(s2, f"scheme{k}")
            rows.append([c[0] + f" (ω_f {wf:g}, ζ_f {zf if k == 3 else s2.svf_zeta}, g {g if k == 3 else '-'}, "
                         f"cpr {cpr})", gg.X_R, dr[b]["X_R_meas"], gg.T_R, dr[b]["t_recovery"],
                         dr[b]["peak_dist_err"], m["max_track_err"], m["time_in_sat"] + dr[b]["time_in_sat"],
                         float(np.std(r["log"].acc_est[hold, b, 0])), float(np.std(r["log"].u_cmd[hold, b, 0]))])
    out["sample_period"] = md_table(rows, ["case", "X_R pred", "X_R meas", "T_R pred", "recovery meas",
                                       "peak dist err", "max track err", "t_sat [s]",
                                       "acc estimate std at rest [rad/s²]", "voltage std at rest [V]"])
    # quantisation
    rows = []
    for cpr in (None, 4096, 1024, 256):
        s3 = Setup(**{**s.__dict__, "encoder_cpr": cpr})
        cases = [(f"S{k} cpr={cpr}", config_for(s3, f"scheme{k}", True), False) for k in (2, 3)]
        r = run_linear(s3, cases)
        dr = disturbance_run(s3, cases)
        t = r["t"]
        for b, c in enumerate(cases):
            m = linear_metrics(s3, r, b)
            tail = t > s3.duration - 0.5
            ripple = float(np.std(r["log"].u_cmd[tail, b, 0]))
            rows.append([c[0], m["rms_track_err"], dr[b]["X_R_meas"], ripple])
    out["quantisation"] = md_table(rows, ["case", "rms track err [rad]", "X_R meas", "voltage ripple std [V]"])
    # the largest omega_n each sample period allows (sampled-data check)
    rows = []
    drv = Drive(s.drive.k_m, s.drive.T_m)
    for T in (0.01, 0.001):
        for sch in ("scheme1", "scheme2", "scheme3"):
            def mk(w: float, sch: str = sch, T: float = T) -> ServoConfig:
                X_R = w * w * (1 + s.accel_gain) / drv.k_m if sch == "scheme3" else None
                zf = s.svf_zeta3 if sch == "scheme3" else s.svf_zeta
                return design(sch, drv, w, s.zeta, X_R=X_R).servo_config(
                    T=T, sat_u=None, svf=SVFConfig(wn=min(7.5 * w, 0.9 * math.pi / T), zeta=zf))
            rows.append([f"{sch}, T = {T * 1e3:g} ms", max_omega_n(mk, drv.k_m, drv.T_m),
                         max_omega_n(mk, drv.k_m, drv.T_m, min_damping=0.3)])
    out["max_omega"] = md_table(rows, ["scheme, period", "largest stable ω_n [rad/s]",
                                   "largest ω_n with every mode damped ≥ 0.3 [rad/s]"])
    return out
