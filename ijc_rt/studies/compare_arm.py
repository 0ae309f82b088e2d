"""The comparison study, arm part: the ten controllers on the Stanford arm (thesis 5.2 path)
with a step torque on joint 2 (see :mod:`ijc_rt.studies.compare`)."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from firmware_sim.plant import ManipulatorPlant
from firmware_sim.rig import Reference, run_loop
from firmware_sim.stanford import stanford_drives

from .. import scenario as S
from ..design.metrics import SAT_MASK
from ..design.sampled import sampled_loop
from ..core.servo import ServoBank
from .compare_linear import CONTROLLERS, base_of
from .tables import md_table

T_DIST_ARM = 2.5   # arm study: step torque on joint 2 [s]


def _build(sch: str, ff: bool, ct: bool, T: float | None = None, omega_n: float | None = None,
           accel_gain: float | None = None, check: str = "warn") -> Any:
    """One controller on the thesis 5.2 path with the joint-2 step torque (optional T, ω_n, scheme-3 gain)."""
    sc = S.load(S.SCENARIO_DIR / "thesis_5_2.toml")
    sc.duration = 4.0
    if T is not None:
        sc.T, sc.substep = T, min(sc.substep, T)
    c = sc.controller
    c.scheme = [sch] * 3
    c.ff = "decentralized" if ff else "none"
    c.computed_torque = "full" if ct else "none"
    c.sampled_check = check
    if omega_n is not None:     # SVF ω_f by the max-ω_n table's rule min(7.5 ω_n, 0.9 π/T) (150 at the defaults)
        c.omega_n = np.full(3, float(omega_n))
        c.svf_wn = np.full(3, min(7.5 * omega_n, 0.9 * math.pi / sc.T))
    if accel_gain is not None:
        c.accel_gain = np.full(3, float(accel_gain))
    if base_of(sch) == "scheme1":
        b_bar = S.effective_inertia(sc, sc.trajectory.sample(np.arange(sc.steps) * sc.T)[0])
        _, T_m = S.drive_model(sc.drives, b_bar)
        c.omega_n = np.minimum(20.0, 0.7 / (2 * c.zeta * T_m))
    sc.disturbances = [S.Disturbance(joint=1, time=T_DIST_ARM, torque=10.0, until=math.inf)]
    return S.build(sc)


def _run(builts: list[Any], progress: bool = False) -> Any:
    """Run built scenarios (same T) in one batch; the RunLog."""
    B = len(builts)
    b0 = builts[0]
    sc0 = b0.scenario
    plant = ManipulatorPlant(sc0.arm, sc0.drives, batch=B, dt_control=sc0.T, substep=sc0.substep,
                             q0=b0.q_d[0], warn_limits=False)
    bank = ServoBank([cfg for b in builts for cfg in b.configs])
    gear = np.asarray(sc0.drives.gear)
    bank.reset(np.tile(gear * b0.q_d[0], B))
    cat = lambda f: np.concatenate([f(b) for b in builts], axis=1)  # noqa: E731
    ref = Reference(cat(lambda b: b.ref.pos), cat(lambda b: b.ref.vel), cat(lambda b: b.ref.acc),
                    cat(lambda b: b.ref.jerk))
    return run_loop(bank, plant, ref, sc0.T, sensors=sc0.sensors, v_ff=cat(lambda b: b.v_ff),
                    disturbance=cat(lambda b: b.dist), progress="arm study" if progress else False)


def _gripper_err(builts: list[Any], log: Any, i: int) -> float:
    """Max Cartesian gripper error [m] of batch column ``i`` before the step torque."""
    sc0, b0 = builts[0].scenario, builts[0]
    gear = np.asarray(sc0.drives.gear)
    move = log.t < T_DIST_ARM
    p = sc0.arm.fkine(log.pos[:, i, :] / gear)
    return float(np.max(np.linalg.norm(p[move] - sc0.arm.fkine(b0.q_d[move]), axis=-1)))


def model_gap_sensitivity(settings: tuple[tuple[float, float, float], ...] = (
        (0.01, 20.0, 0.25), (0.01, 20.0, 1.0), (0.001, 20.0, 0.25), (0.001, 40.0, 0.25),
        (0.001, 40.0, 4.0))) -> tuple[str, list[dict[str, float]]]:
    """Gripper error of scheme 3 + ff against scheme 3 + ff + inverse model for (T, ω_n, scheme-3 gain)
    settings, one at a time from the study's (10 ms, 20 rad/s, 0.25): the gap of the paper's
    "comparable with a model-based scheme" claim."""
    rows, out = [], []
    for T, wn, g in settings:
        builts = [_build("scheme3", True, ct, T=T, omega_n=wn, accel_gain=g, check="off") for ct in (False, True)]
        log = _run(builts)
        e_ff, e_ct = _gripper_err(builts, log, 0), _gripper_err(builts, log, 1)
        zmin = min(sampled_loop(cfg, G.drive.k_m, G.drive.T_m).min_damping
                   for cfg, G in zip(builts[0].configs, builts[0].gains) if G is not None and G.drive is not None)
        d = {"T": T, "omega_n": wn, "accel_gain": g, "ff": e_ff, "ct": e_ct, "ratio": e_ff / e_ct,
             "min_damping": zmin}
        out.append(d)
        rows.append([f"{T * 1e3:g}", f"{wn:g}", f"{g:g}", zmin, e_ff, e_ct, d["ratio"]])
    return md_table(rows, ["T [ms]", "ω_n [rad/s]", "k_m K_A k_TA", "least discrete ζ (3 joints)",
                           "gripper err S3 + ff [m]", "gripper err S3 + ff + inverse model [m]", "ratio"]), out


def arm_study(progress: bool = False) -> tuple[str, dict[str, Any], Any]:
    """The ten controllers on the Stanford arm, thesis 5.2 path, one batch,
    plus a 10 N m step torque on joint 2 at T_DIST_ARM (measured X_R of joint 2)."""
    builts = [_build(sch, ff, ct) for _lab, sch, ff, ct in CONTROLLERS]
    log = _run(builts, progress)
    b0 = builts[0]
    sc0 = b0.scenario
    gear = np.asarray(sc0.drives.gear)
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
        cart = _gripper_err(builts, log, i)
        mx = np.max(np.abs(e[move]), axis=0)
        data[lab] = {"max_err": mx.tolist(), "gripper_err": cart, "X_R2_meas": Xm,
                     "X_R2_pred": g.X_R if g else float("nan"),
                     "peak_dist_err2": float(np.max(np.abs(ed)) / gear[1]),
                     "t_sat": float(((st & SAT_MASK) != 0).any(axis=1).sum() * sc0.T)}
        rows.append([lab, *mx.tolist(), cart, data[lab]["X_R2_pred"], Xm, data[lab]["peak_dist_err2"],
                     data[lab]["t_sat"]])
    head = ["controller", "max e1 [rad]", "max e2 [rad]", "max e3 [m]", "gripper [m]", "X_R j2 pred",
            "X_R j2 meas", "peak dist err j2 [rad]", "t_sat [s]"]
    return md_table(rows, head), data, log


def plot_arm(log: Any, path: str) -> None:
    """Write a PNG of the arm study's joint errors (one line per controller) to ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gear = np.asarray(stanford_drives().gear, float)
    err = (log.pos_d - log.pos) / gear
    fig, ax = plt.subplots(3, 1, figsize=(11, 9), sharex=True)
    for i, (lab, *_r) in enumerate(CONTROLLERS):
        for j in range(3):
            ax[j].plot(log.t, err[:, i, j], "-" if i < 6 else "--", label=lab)
    for j, u in enumerate(("rad", "rad", "m")):
        ax[j].set_ylabel(f"joint {j + 1} error [{u}]")
        ax[j].grid(True, alpha=0.3)
    ax[0].set_ylim(-0.3, 0.3)
    ax[0].set_title("joint 1 axis clipped to ±0.3 rad", fontsize=9)
    for a in ax:
        a.axvline(T_DIST_ARM, color="grey", lw=0.7, ls=":", label=f"10 N m step on joint 2 at {T_DIST_ARM} s")
    ax[0].legend(fontsize=6, ncol=2)
    ax[2].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
