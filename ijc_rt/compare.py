"""The scheme comparison study (issue 4): the ten controllers of the lecture's
overview table on one linear joint drive and on the Stanford arm, under the
same reference and disturbance, with measured-vs-predicted X_R and T_R, the
effect of feedforward, saturation, sample period and quantisation.  Writes a
Markdown report with tables and plots (``ijc-rt compare``, ``make compare``).

Measured X_R.  For a step disturbance voltage V_d = (R_a/k_t) d every scheme's
Theta/D (THEORY S1-S3) has the DC gain of its integral equal to -1/X_R:
int_0^inf theta dt = -V_d / X_R.  The same holds exactly for the discrete loop
(the integrator must end at V_d; the sums of the velocity and acceleration
estimates vanish), so X_R_measured = V_d / (T sum_k e_k) over the disturbance
response.  Measured recovery time: from the disturbance instant until |e|
stays below 5 % of its peak.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from firmware_sim.linear_joint import LinearDrive, LinearJointPlant
from firmware_sim.rig import Reference, SensorSuite, run_loop
from firmware_sim.sensors import Quantizer

from .config import Limit, SVFConfig, ServoConfig
from .design import Drive, Gains, design, predict
from .metrics import SAT_MASK
from .sampled import sampled_loop
from .servo import ServoBank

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
T_DIST_ARM = 2.5   # arm study: step torque on joint 2 [s]
BASE = {"scheme1": "scheme1", "pi": "scheme1", "scheme2": "scheme2", "pid": "scheme2",
        "scheme3": "scheme3", "pidd2": "scheme3"}


@dataclass
class Setup:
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
    drv = Drive(s.drive.k_m, s.drive.T_m)
    base = BASE[scheme]
    wn = s.omega1 if base == "scheme1" else s.omega
    X_R = wn * wn * (1 + s.accel_gain) / drv.k_m if base == "scheme3" else None
    return design(base, drv, wn, s.zeta, X_R=X_R)


def config_for(s: Setup, scheme: str, ff: bool, sat_u: float | None = None, aw: str = "clamp") -> ServoConfig:
    g = gains_for(s, scheme)
    cfg = g.servo_config(T=s.T, sat_u=Limit.symmetric(sat_u or s.sat_u), aw=aw,
                         svf=SVFConfig(wn=min(s.svf_wn, 0.9 * math.pi / s.T),
                                       zeta=s.svf_zeta3 if BASE[scheme] == "scheme3" else s.svf_zeta),
                         ff="decentralized" if ff else "none")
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


def _tab(rows: list[list[Any]], head: list[str]) -> str:
    def f(x: Any) -> str:
        if isinstance(x, float):
            return f"{x:.4g}"
        return str(x)
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(f(x) for x in r) + " |" for r in rows]
    return "\n".join(out)


def linear_study(s: Setup) -> tuple[str, dict[str, Any]]:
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
    return _tab(rows, head), {"rows": data, "res": res}


def effects(s: Setup) -> dict[str, str]:
    out: dict[str, str] = {}
    # saturation
    rows = []
    for sat in (10.0, 1.5):
        for aw in ("clamp", "backcalc", "none"):
            cases = [(f"S2 ff sat {sat} {aw}", config_for(s, "scheme2", True, sat_u=sat, aw=aw), False),
                     (f"S3 ff sat {sat} {aw}", config_for(s, "scheme3", True, sat_u=sat, aw=aw), False)]
            r = run_linear(s, cases)
            for b, c in enumerate(cases):
                m = linear_metrics(s, r, b)
                rows.append([c[0], m["max_track_err"], m["peak_dist_err"], m["t_recovery"], m["time_in_sat"]])
    out["saturation"] = _tab(rows, ["case", "max track err [rad]", "peak dist err [rad]",
                                    "recovery [s]", "t_sat [s]"])
    # sample period
    rows = []
    for T, wf, zf, g, cpr in ((0.01, 150.0, 1.5, 1.0, 4096), (0.001, 1000.0, 1.5, 1.0, 4096),
                              (0.001, 1000.0, 3.0, 4.0, 4096), (0.001, 1000.0, 3.0, 4.0, None)):
        s2 = Setup(**{**s.__dict__, "T": T, "svf_wn": wf, "svf_zeta3": zf, "accel_gain": g, "encoder_cpr": cpr})
        cases = [(f"S{k} T={T}", config_for(s2, f"scheme{k}", True), False) for k in (1, 2, 3)]
        r = run_linear(s2, cases)
        dr = disturbance_run(s2, cases)
        for b, c in enumerate(cases):
            m = linear_metrics(s2, r, b)
            gg = gains_for(s2, f"scheme{b + 1}")
            rows.append([c[0] + f" (ω_f {wf:g}, ζ_f {zf}, g {g if b == 2 else '-'}, cpr {cpr})", gg.X_R,
                         dr[b]["X_R_meas"], gg.T_R, dr[b]["t_recovery"], dr[b]["peak_dist_err"],
                         m["max_track_err"], m["time_in_sat"] + dr[b]["time_in_sat"]])
    out["sample_period"] = _tab(rows, ["case", "X_R pred", "X_R meas", "T_R pred", "recovery meas",
                                       "peak dist err", "max track err", "t_sat [s]"])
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
    out["quantisation"] = _tab(rows, ["case", "rms track err [rad]", "X_R meas", "voltage ripple std [V]"])
    # the largest omega_n each sample period allows (sampled-data check)
    from .sampled import max_omega_n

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
    out["max_omega"] = _tab(rows, ["scheme, period", "largest stable ω_n [rad/s]",
                                   "largest ω_n with every mode damped ≥ 0.3 [rad/s]"])
    return out


def arm_study(progress: bool = False) -> tuple[str, dict[str, Any], Any]:
    """The ten controllers on the Stanford arm, thesis 5.2 path, one batch,
    plus a 10 N m step torque on joint 2 at 1.7 s (measured X_R of joint 2)."""
    from pathlib import Path

    from firmware_sim import scenario as S

    path = Path(__file__).resolve().parents[1] / "firmware_sim" / "scenarios" / "thesis_5_2.toml"
    builts = []
    for lab, sch, ff, ct in CONTROLLERS:
        sc = S.load(path)
        sc.duration = 4.0
        c = sc.controller
        c["scheme"] = [sch] * 3
        c["ff"] = "decentralized" if ff else "none"
        c["computed_torque"] = "full" if ct else "none"
        c["sampled_check"] = "warn"
        if BASE[sch] == "scheme1":
            b_bar = S.effective_inertia(sc, sc.trajectory.sample(np.arange(sc.steps) * sc.T)[0])
            _, T_m = S.drive_model(sc.drives, b_bar)
            c["omega_n"] = np.minimum(20.0, 0.7 / (2 * c["zeta"] * T_m))
        sc.disturbances = [{"joint": 1, "time": T_DIST_ARM, "torque": 10.0, "until": math.inf}]
        builts.append(S.build(sc))
    B = len(builts)
    b0 = builts[0]
    sc0 = b0.scenario
    from firmware_sim.plant import ManipulatorPlant

    plant = ManipulatorPlant(sc0.arm, sc0.drives, batch=B, dt_control=sc0.T, substep=sc0.substep,
                             q0=b0.q_d[0], warn_limits=False)
    bank = ServoBank([cfg for b in builts for cfg in b.configs])
    gear = np.asarray(sc0.drives.gear)
    bank.reset(np.tile(gear * b0.q_d[0], B))
    cat = lambda f: np.concatenate([f(b) for b in builts], axis=1)  # noqa: E731
    ref = Reference(cat(lambda b: b.ref.pos), cat(lambda b: b.ref.vel), cat(lambda b: b.ref.acc),
                    cat(lambda b: b.ref.jerk))
    v_ff = cat(lambda b: b.v_ff)
    dist = cat(lambda b: b.dist)
    log = run_loop(bank, plant, ref, sc0.T, sensors=sc0.sensors, v_ff=v_ff, disturbance=dist,
                   progress="arm study" if progress else False)
    t = log.t
    err = (log.pos_d - log.pos) / gear
    rows, data = [], {}
    move = t < T_DIST_ARM
    R_a = np.broadcast_to(np.asarray(sc0.drives.R_a, float), (3,))
    K_t = np.broadcast_to(np.asarray(sc0.drives.K_t, float), (3,))
    V = R_a[1] / K_t[1] * 10.0 / gear[1]      # disturbance voltage of the 10 N m joint torque
    for i, (lab, sch, ff, ct) in enumerate(CONTROLLERS):
        e = err[:, i, :]
        pre = np.mean(e[(t >= T_DIST_ARM - 0.2) & move, 1])
        ed = (e[~move, 1] - pre) * gear[1]
        Xm = V / abs(sc0.T * float(np.sum(ed))) if abs(np.sum(ed)) > 0 else float("inf")
        g = builts[i].gains[1]
        st = log.status[:, i, :]
        p = sc0.arm.fkine(log.pos[:, i, :] / gear)
        cart = float(np.max(np.linalg.norm(p[move] - sc0.arm.fkine(b0.q_d[move]), axis=-1)))
        mx = np.max(np.abs(e[move]), axis=0)
        data[lab] = {"max_err": mx.tolist(), "gripper_err": cart, "X_R2_meas": Xm,
                     "X_R2_pred": g.X_R if g else float("nan"),
                     "peak_dist_err2": float(np.max(np.abs(ed)) / gear[1]),
                     "t_sat": float(((st & SAT_MASK) != 0).any(axis=1).sum() * sc0.T)}
        rows.append([lab, *mx.tolist(), cart, data[lab]["X_R2_pred"], Xm, data[lab]["peak_dist_err2"],
                     data[lab]["t_sat"]])
    head = ["controller", "max e1 [rad]", "max e2 [rad]", "max e3 [m]", "gripper [m]", "X_R j2 pred",
            "X_R j2 meas", "peak dist err j2 [rad]", "t_sat [s]"]
    return _tab(rows, head), data, log


def _verdicts(lin: dict[str, Any], arm: dict[str, Any]) -> list[str]:
    r = lin["rows"]
    L = [k for k, _, _, _ in CONTROLLERS]
    out = []
    x = [r[L[i]]["X_R_meas"] for i in range(3)]
    pk = [r[L[i]]["peak_dist_err"] for i in range(3)]
    ok = x[2] > x[1] > x[0] and pk[2] < pk[1] < pk[0]
    out.append(f"- **Scheme 3 rejects disturbances best** (linear drive, measured X_R "
               f"{x[0]:.3g} / {x[1]:.3g} / {x[2]:.3g}, peak error {pk[0]:.3g} / {pk[1]:.3g} / {pk[2]:.3g} rad "
               f"for schemes 1/2/3): {'confirmed' if ok else 'NOT confirmed'}. At T = 10 ms its margin "
               f"over scheme 2 is only the factor 1 + k_m K_A k_TA allowed by the sampled-data damping.")
    tr = [r[L[i]]["t_recovery"] for i in range(3)]
    ok = tr[2] < tr[1] < tr[0]
    out.append(f"- **Scheme 3 recovers fastest** (measured recovery {tr[0]:.3g} / {tr[1]:.3g} / {tr[2]:.3g} s; "
               f"predicted T_R {r[L[0]]['T_R_pred']:.3g} / {r[L[1]]['T_R_pred']:.3g} / {r[L[2]]['T_R_pred']:.3g} s): "
               f"{'confirmed' if ok else 'NOT confirmed'}"
               + ("" if ok else " for scheme 3 against scheme 2: they share ω_n, ζ and T_m here, so "
                  "T_R = max(T_m, 1/(ζω_n)) is the same by design and so is the measured recovery; scheme 3 "
                  "recovers from a smaller peak") + ".")
    imp = [(r[L[i]]["max_track_err"], r[L[i + 3]]["max_track_err"]) for i in range(3)]
    ok = all(b < a for a, b in imp)
    out.append("- **Feedforward improves tracking** (max tracking error without -> with decentralized ff: "
               + ", ".join(f"S{i + 1} {a:.3g} -> {b:.3g} rad" for i, (a, b) in enumerate(imp))
               + f"): {'confirmed' if ok else 'NOT confirmed'}.")
    ud = [float(np.max(np.abs(r[L[i + 3]]["u_dist"] - r[L[i + 6]]["u_dist"])) /
                max(float(np.max(np.abs(r[L[i + 3]]["u_dist"]))), 1e-300)) for i in range(3)]
    eq = [abs(r[L[i + 3]]["max_track_err"] - r[L[i + 6]]["max_track_err"]) / r[L[i + 3]]["max_track_err"]
          for i in range(3)]
    ok = max(ud) < 1e-6
    out.append(f"- **The equivalent regulators match their nested forms**: in the disturbance response the "
               f"commands of scheme k and its PI/PID/PIDD2 differ by at most {max(ud):.2g} of the peak "
               f"(rounding, and the encoder quantisation acting on rounding-level differences) -- "
               f"{'confirmed' if ok else 'NOT confirmed'}. With feedforward the max tracking errors differ by "
               f"{', '.join(f'{100 * v:.2g} %' for v in eq)}: the regulator's voltage feedforward "
               f"(θ̇_d + T θ̈_d)/k_m replaces the nested form's discrete integral of θ̈_d, and the two "
               f"differ by the Tustin integration error of the reference.")
    a6, a10 = arm[L[5]]["gripper_err"], arm[L[9]]["gripper_err"]
    out.append(f"- **The inverse model (computed torque) improves tracking on the arm** (gripper error "
               f"{a6:.3g} -> {a10:.3g} m): {'confirmed' if a10 < a6 else 'NOT confirmed'}.")
    a_no, a_ff = arm[L[2]]["gripper_err"], arm[L[5]]["gripper_err"]
    out.append(f"- On the arm, decentralized feedforward (scheme 3) cuts the gripper error {a_no:.3g} -> "
               f"{a_ff:.3g} m: {'confirmed' if a_ff < a_no else 'NOT confirmed'}.")
    return out


def _plot_linear(res: dict[str, Any], path: str, s: Setup) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log, t = res["log"], res["t"]
    fig, ax = plt.subplots(2, 2, figsize=(13, 8))
    for b, lab in enumerate(res["labels"]):
        ls = "-" if b < 6 else "--"
        if b < 3 or b >= 3:
            ax[0, 0 if b < 3 else 1].plot(t, log.err[:, b, 0], ls, label=lab)
        ax[1, 0].plot(t, log.err[:, b, 0], ls, label=lab)
        ax[1, 1].plot(t, log.u_applied[:, b, 0], ls, label=lab)
    ax[0, 0].set_title("regulation (no feedforward): error [rad]")
    ax[0, 1].set_title("tracking (feedforward): error [rad]")
    ax[0, 1].set_ylim(-0.05, 0.05)
    ax[1, 0].set_xlim(s.dist_time - 0.1, s.duration)
    ax[1, 0].set_ylim(-0.15, 0.15)
    ax[1, 0].set_title("disturbance response: error [rad]")
    ax[1, 1].set_title("applied voltage [V]")
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
        a.set_xlabel("t [s]")
    ax[0, 1].legend(fontsize=7)
    ax[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _plot_arm(log: Any, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gear = np.array([100.0, 100.0, 82.9])
    err = (log.pos_d - log.pos) / gear
    fig, ax = plt.subplots(3, 1, figsize=(11, 9), sharex=True)
    for i, (lab, *_r) in enumerate(CONTROLLERS):
        for j in range(3):
            ax[j].plot(log.t, err[:, i, j], "-" if i < 6 else "--", label=lab)
    for j, u in enumerate(("rad", "rad", "m")):
        ax[j].set_ylabel(f"joint {j + 1} error [{u}]")
        ax[j].grid(True, alpha=0.3)
    ax[0].set_ylim(-0.3, 0.3)
    ax[0].legend(fontsize=6, ncol=2)
    ax[2].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run_compare(outdir: str = "out/compare", plots: bool = True, progress: bool = False,
                arm: bool = True) -> str:
    """Run the whole study; write ``outdir/report.md`` (+ PNGs); return the report text."""
    os.makedirs(outdir, exist_ok=True)
    s = Setup()
    lin_tab, lin = linear_study(s)
    eff = effects(s)
    arm_tab, arm_data, arm_log = arm_study(progress) if arm else ("(skipped)", {}, None)
    g3 = gains_for(s, "scheme3")
    pred = predict(g3)
    lines = [
        "# Scheme comparison: the ten controllers of the overview table",
        "",
        "Generated by `ijc-rt compare` (`make compare`). Every number below was measured in this run.",
        "",
        "## Linear joint drive",
        "",
        f"Drive k_m = {s.drive.k_m} rad/(V s), T_m = {s.drive.T_m} s, R_a/k_t = {s.drive.Ra_over_kt} V/(N m); "
        f"T = {s.T} s, encoder {s.encoder_cpr} counts/rev, 16-bit DAC ±10 V, sat_u ±{s.sat_u} V. "
        f"Design ζ = {s.zeta}; ω_n = {s.omega1} rad/s for scheme 1 (its limit 1/(2ζT_m) = "
        f"{1 / (2 * s.zeta * s.drive.T_m):.3g}), {s.omega} rad/s for schemes 2 and 3; scheme 3 with "
        f"k_m K_A k_TA = {s.accel_gain} (X_R = {g3.X_R:.4g}), SVF ω_f = {s.svf_wn} rad/s, ζ_f = {s.svf_zeta} "
        f"(scheme 3: {s.svf_zeta3}). "
        f"Reference: quintic move of {s.move} rad on 0.1-1.1 s. Load: a known torque "
        f"{s.load} sin θ N m (what controller 10's inverse model compensates) and an unknown step "
        f"{s.dist} N m (= {s.dist * s.drive.Ra_over_kt:g} V) at {s.dist_time} s.",
        "",
        lin_tab,
        "",
        f"Scheme-3 continuous prediction: poles {np.round(pred.poles, 3).tolist()}, bandwidth "
        f"{pred.bandwidth:.3g} rad/s.",
        "",
        "![linear](linear.png)",
        "",
        "### Effect of saturation (sat_u), anti-windup",
        "",
        eff["saturation"],
        "",
        "### Effect of the sample period (10 ms vs 1 ms)",
        "",
        eff["sample_period"],
        "",
        "### Effect of encoder quantisation",
        "",
        eff["quantisation"],
        "",
        "### The largest ω_n a sample period allows (ζ = 0.7, SVF ω_f = min(7.5 ω_n, 0.9 π/T), scheme-3 "
        "gain fixed; scheme 1 is bounded by its design limit 1/(2ζT_m) first)",
        "",
        eff["max_omega"],
        "",
        f"## Stanford arm (thesis 5.2 path, then a 10 N m step torque on joint 2 at {T_DIST_ARM} s)",
        "",
        "Each joint designed on its own drive (THEORY (B6.8) with viscous friction, b̄ averaged along "
        "the path), ω_n = 20 rad/s (scheme 1: 0.7/(2ζT_m) where lower), ζ = 0.8, scheme-3 gain 0.25, "
        "tachometer velocity, 4096-count encoders, 16-bit DAC ±150 V.",
        "",
        arm_tab,
        "",
        "![arm](arm.png)",
        "",
        "## Where the measurements confirm the sources, and where they do not",
        "",
        *(_verdicts(lin, arm_data) if arm else []),
        "",
    ]
    text = "\n".join(lines)
    with open(os.path.join(outdir, "report.md"), "w", encoding="utf-8") as fh:
        fh.write(text)
    if plots:
        _plot_linear(lin["res"], os.path.join(outdir, "linear.png"), s)
        if arm_log is not None:
            _plot_arm(arm_log, os.path.join(outdir, "arm.png"))
    return text
