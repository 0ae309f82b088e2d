"""Single-joint demo: the three nested schemes and their equivalent regulators
on the linear drive M(s) = k_m/(s(1 + s T_m)), against a step reference and a
step disturbance, with encoder and DAC quantisation (THEORY sections 1-5)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from firmware_sim.linear_joint import LinearDrive, LinearJointPlant
from firmware_sim.rig import Reference, RunLog, SensorSuite, run_loop
from firmware_sim.sensors import Quantizer

from .config import Limit, ServoConfig, SVFConfig
from .design import Drive, Gains, design
from .metrics import SAT_MASK, step_metrics
from .servo import ServoBank


@dataclass
class DemoSetup:
    drive: LinearDrive = field(default_factory=lambda: LinearDrive(k_m=9.9, T_m=0.1, Ra_over_kt=20.0))
    T: float = 0.01                 # control period [s]
    duration: float = 3.0           # [s]
    step_time: float = 0.1          # reference step instant [s]
    step: float = 1.0               # reference step [motor rad]
    dist_time: float = 1.5          # disturbance step instant [s]
    dist: float = 0.05              # disturbance torque [N m] (= 1 V at R_a/k_t = 20)
    zeta: float = 0.7
    omega: dict[str, float] = field(default_factory=lambda: {"scheme1": 4.0, "scheme2": 20.0, "scheme3": 20.0})
    X_R3: float = 70.0              # scheme-3 X_R: 1.73 omega_n^2/k_m (accel-loop gain 0.73, stable at T = 10 ms)
    svf_wn: float = 200.0           # SVF a decade above the servo bandwidth [rad/s]
    encoder_cpr: float | None = 4096
    dac: Quantizer | None = field(default_factory=lambda: Quantizer(12, 10.0))
    delay: bool = False
    precision: str = "double"


def demo_configs(s: DemoSetup) -> list[tuple[str, ServoConfig, Gains]]:
    drv = Drive(s.drive.k_m, s.drive.T_m)
    out: list[tuple[str, ServoConfig, Gains]] = []
    for name in ("scheme1", "scheme2", "scheme3"):
        g = design(name, drv, s.omega[name], s.zeta, X_R=s.X_R3 if name == "scheme3" else None)
        extra: dict[str, Any] = {}
        if name in ("scheme2", "scheme3"):
            extra["sat_v"] = Limit.symmetric(30.0)
        if name == "scheme3":
            extra["sat_a"] = Limit.symmetric(1000.0)
        cfg = g.servo_config(T=s.T, sat_u=Limit.symmetric(10.0),
                             svf=SVFConfig(wn=s.svf_wn, zeta=0.7), **extra)
        out.append((name, cfg, g))
        out.append((cfg.equivalent.scheme, cfg.equivalent, g))
    return out


def run_demo(s: DemoSetup | None = None) -> tuple[list[dict[str, Any]], RunLog, list[str]]:
    s = s or DemoSetup()
    cases = demo_configs(s)
    names = [c[0] for c in cases]
    B = len(cases)
    N = int(round(s.duration / s.T))
    t = np.arange(N) * s.T
    pos_d = np.where(t >= s.step_time, s.step, 0.0)[:, None, None] * np.ones((1, B, 1))
    zeros = np.zeros_like(pos_d)
    ref = Reference(pos_d, zeros, zeros)
    dist = np.where(t >= s.dist_time, s.dist, 0.0)[:, None, None] * np.ones((1, B, 1))
    bank = ServoBank([c[1] for c in cases], precision=s.precision)
    bank.reset(0.0)
    plant = LinearJointPlant(s.drive, T=s.T, batch=B)
    sensors = SensorSuite(encoder_cpr=s.encoder_cpr, dac=s.dac, delay=s.delay)
    log = run_loop(bank, plant, ref, s.T, sensors=sensors, disturbance=dist)
    rows = []
    for b, (name, cfg, g) in enumerate(cases):
        y = log.pos[:, b, 0]
        sm = step_metrics(t, y, s.step, s.step_time, s.dist_time)
        after = t >= s.dist_time
        e = s.step - y
        tail = t >= s.duration - 0.2
        rows.append({
            "controller": name,
            "omega_n": g.omega_n, "zeta": g.zeta, "X_R": g.X_R,
            "overshoot_pct": sm["overshoot_pct"],
            "settling_time_s": sm["settling_time"],
            "peak_dist_err_rad": float(np.max(np.abs(e[after]))),
            "ss_err_rad": float(abs(np.mean(e[tail]))),
            "time_in_sat_s": float(((log.status[:, b, 0] & SAT_MASK) != 0).sum() * s.T),
            "faults": int(((log.status[:, b, 0] & 0xF0000) != 0).sum()),
        })
    return rows, log, names


def format_table(rows: list[dict[str, Any]]) -> str:
    hdr = ("controller", "wn", "X_R", "overshoot%", "t_settle[s]", "peak_dist_err[rad]",
           "ss_err[rad]", "t_sat[s]")
    lines = ["  ".join(f"{h:>18}" if i == 5 else f"{h:>11}" for i, h in enumerate(hdr))]
    for r in rows:
        vals = (r["controller"], f"{r['omega_n']:.3g}", f"{r['X_R']:.4g}",
                f"{r['overshoot_pct']:.2f}", f"{r['settling_time_s']:.3f}",
                f"{r['peak_dist_err_rad']:.3e}", f"{r['ss_err_rad']:.2e}", f"{r['time_in_sat_s']:.2f}")
        lines.append("  ".join(f"{v:>18}" if i == 5 else f"{v:>11}" for i, v in enumerate(vals)))
    return "\n".join(lines)


def plot_demo(log: RunLog, names: list[str], s: DemoSetup, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(10, 10), sharex=True)
    for b, n in enumerate(names):
        ls = "-" if n.startswith("scheme") else "--"
        ax[0].plot(log.t, log.pos[:, b, 0], ls, label=n)
        ax[1].plot(log.t, (log.pos_d - log.pos)[:, b, 0], ls, label=n)
        ax[2].plot(log.t, log.u_applied[:, b, 0], ls, label=n)
    ax[0].plot(log.t, log.pos_d[:, 0, 0], "k:", label="reference")
    ax[0].set_ylabel("motor position [rad]")
    ax[1].set_ylabel("error [rad]")
    ax[1].set_ylim(-0.05, 0.05)
    ax[1].axvline(s.dist_time, color="grey", lw=0.5)
    ax[2].set_ylabel("applied voltage [V]")
    ax[2].set_xlabel("time [s]")
    ax[0].legend(ncol=4, fontsize=8)
    ax[0].set_title(f"single joint, k_m={s.drive.k_m}, T_m={s.drive.T_m} s, T={s.T} s: "
                    f"step at {s.step_time} s, disturbance {s.dist} N m at {s.dist_time} s")
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
