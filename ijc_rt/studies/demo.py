"""Single-joint demo: the three nested schemes and their equivalent regulators
on the linear drive M(s) = k_m/(s(1 + s T_m)), against a step reference and a
step disturbance, with encoder and DAC quantisation (docs/theory.md §1–5)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from firmware_sim.linear_joint import LinearDrive, LinearJointPlant
from firmware_sim.rig import Reference, RunLog, SensorSuite, run_loop
from firmware_sim.sensors import Quantizer
from firmware_sim.timing import sample_count, sample_index

from ..core.config import Limit, ServoConfig, SVFConfig
from ..design.gains import Drive, Gains, design
from ..design.metrics import FAULT_MASK, SAT_MASK, step_metrics
from ..design.sampled import sampled_loop
from ..core.servo import ServoBank


@dataclass
class DemoSetup:
    """The demo's drive, design requests, reference, disturbance and sensors (units in the comments)."""

    drive: LinearDrive = field(default_factory=lambda: LinearDrive(k_m=9.9, T_m=0.1, Ra_over_kt=20.0))
    T: float = 0.01                 # control period [s]
    duration: float = 5.0           # [s]
    step_time: float = 0.1          # reference step instant [s]
    step: float = 1.0               # reference step [motor rad]
    dist_time: float = 2.5          # disturbance step instant [s]
    dist: float = 0.05              # disturbance torque [N m] (= 1 V at R_a/k_t = 20)
    zeta: float = 0.7
    omega: dict[str, float] = field(default_factory=lambda: {"scheme1": 4.0, "scheme2": 20.0, "scheme3": 20.0})
    X_R3: float = 80.8              # scheme-3 X_R = (1 + 1.0) omega_n^2/k_m: accel-loop gain 1.0
    svf_wn: float = 150.0           # SVF natural frequency [rad/s]
    svf_zeta: float = 0.7           # schemes 1, 2
    svf_zeta3: float = 1.5          # scheme 3: accel-loop damping ~ zeta_f/sqrt(1 + gain) (decisions.md)
    encoder_cpr: float | None = 4096
    dac: Quantizer | None = field(default_factory=lambda: Quantizer(12, 10.0))
    delay: bool = False
    precision: str = "double"


def demo_configs(s: DemoSetup) -> list[tuple[str, ServoConfig, Gains]]:
    """The three nested schemes and their equivalent regulators: ``(name, config, gains)`` each."""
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
                             svf=SVFConfig(wn=s.svf_wn, zeta=s.svf_zeta3 if name == "scheme3" else s.svf_zeta),
                             **extra)
        out.append((name, cfg, g))
        out.append((cfg.equivalent.scheme, cfg.equivalent, g))
    return out


def run_demo(s: DemoSetup | None = None) -> tuple[list[dict[str, Any]], RunLog, list[str]]:
    """Run every demo controller in one batch.

    Returns
    -------
    rows : list of dict
        Per controller: design, overshoot [%], settling time [s], peak disturbance error and steady-state
        error [motor rad], time in saturation [s], fault samples, least discrete damping.
    log : RunLog
    names : list of str
        Controller of each batch column.
    """
    s = s or DemoSetup()
    cases = demo_configs(s)
    names = [c[0] for c in cases]
    B = len(cases)
    N = int(round(s.duration / s.T))
    t = np.arange(N) * s.T
    k = np.arange(N)                               # windows as integer sample indices (docs/theory.md §10)
    k_step, k_dist = sample_index(s.step_time, s.T), sample_index(s.dist_time, s.T)
    pos_d = np.where(k >= k_step, s.step, 0.0)[:, None, None] * np.ones((1, B, 1))
    zeros = np.zeros_like(pos_d)
    ref = Reference(pos_d, zeros, zeros)
    dist = np.where(k >= k_dist, s.dist, 0.0)[:, None, None] * np.ones((1, B, 1))
    bank = ServoBank([c[1] for c in cases], precision=s.precision)
    bank.reset(0.0)
    plant = LinearJointPlant(s.drive, T=s.T, batch=B)
    sensors = SensorSuite(encoder_cpr=s.encoder_cpr, dac=s.dac, delay=s.delay)
    log = run_loop(bank, plant, ref, s.T, sensors=sensors, disturbance=dist)
    rows = []
    for b, (name, cfg, g) in enumerate(cases):
        y = log.pos[:, b, 0]
        sm = step_metrics(t, y, s.step, s.step_time, s.dist_time)
        after = k >= k_dist
        e = s.step - y
        tail = k >= N - sample_count(0.2, s.T)
        loop = sampled_loop(cfg, s.drive.k_m, s.drive.T_m, delay=s.delay)
        rows.append({
            "controller": name,
            "discrete_damping": loop.min_damping,
            "omega_n": g.omega_n, "zeta": g.zeta, "X_R": g.X_R,
            "overshoot_pct": sm["overshoot_pct"],
            "settling_time_s": sm["settling_time"],
            "peak_dist_err_rad": float(np.max(np.abs(e[after]))),
            "ss_err_rad": float(abs(np.mean(e[tail]))),
            "time_in_sat_s": float(((log.status[:, b, 0] & SAT_MASK) != 0).sum() * s.T),
            "faults": int(((log.status[:, b, 0] & FAULT_MASK) != 0).sum()),
        })
    return rows, log, names


def format_table(rows: list[dict[str, Any]]) -> str:
    """The rows of :func:`run_demo` as a text table."""
    hdr = ("controller", "wn", "X_R", "overshoot%", "t_settle[s]", "peak_dist_err[rad]",
           "ss_err[rad]", "t_sat[s]", "discrete_ζ")
    lines = ["  ".join(f"{h:>18}" if i == 5 else f"{h:>11}" for i, h in enumerate(hdr))]
    for r in rows:
        vals = (r["controller"], f"{r['omega_n']:.3g}", f"{r['X_R']:.4g}",
                f"{r['overshoot_pct']:.2f}",
                f"{r['settling_time_s']:.3f}" if r["settling_time_s"] != float("inf") else "not settled",
                f"{r['peak_dist_err_rad']:.3e}", f"{r['ss_err_rad']:.2e}", f"{r['time_in_sat_s']:.2f}",
                f"{r['discrete_damping']:.2f}")
        lines.append("  ".join(f"{v:>18}" if i == 5 else f"{v:>11}" for i, v in enumerate(vals)))
    return "\n".join(lines)


def plot_demo(log: RunLog, names: list[str], s: DemoSetup, path: str) -> None:
    """Write a PNG of positions, errors and voltages of the demo run to ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 2, figsize=(13, 10), sharex=True)
    for b, n in enumerate(names):
        col = 0 if n in ("scheme1", "pi") else 1
        ls = "-" if n.startswith("scheme") else "--"
        ax[0, col].plot(log.t, log.pos[:, b, 0], ls, label=n)
        ax[1, col].plot(log.t, (log.pos_d - log.pos)[:, b, 0], ls, label=n)
        ax[2, col].plot(log.t, log.u_applied[:, b, 0], ls, label=n)
    for col, title in enumerate(("scheme 1 / PI (omega_n limited to 1/(2 zeta T_m))",
                                 "schemes 2, 3 / PID, PIDD2")):
        ax[0, col].plot(log.t, log.pos_d[:, 0, 0], "k:", label="reference")
        ax[0, col].set_title(title)
        ax[2, col].set_xlabel("time [s]")
        for a in ax[:, col]:
            a.axvline(s.dist_time, color="grey", lw=0.7, ls=":", label=f"disturbance {s.dist} N m")
            a.grid(True, alpha=0.3)
            a.legend(fontsize=7)
    ax[1, 1].set_ylim(-0.2, 0.2)
    ax[1, 1].set_title("error, axis clipped to ±0.2 rad (the step itself is off scale)", fontsize=9)
    ax[0, 0].set_ylabel("motor position [rad]")
    ax[1, 0].set_ylabel("error [rad]")
    ax[2, 0].set_ylabel("applied voltage [V]")
    for r, u in enumerate(("motor position [rad]", "error [rad]", "applied voltage [V]")):
        ax[r, 1].set_ylabel(u)
    fig.suptitle(f"single joint k_m={s.drive.k_m} rad/(V s), T_m={s.drive.T_m} s, T={s.T} s: step at "
                 f"{s.step_time} s, disturbance {s.dist} N m at {s.dist_time} s (dashed: equivalent regulators)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
