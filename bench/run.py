#!/usr/bin/env python3
"""ijc_rt benchmark suite: every figure measured in ONE run, side by side with
the tools a user would pick instead.  ``make bench`` (full sizes, installs the
optional peers) or ``make bench-smoke`` (tiny sizes; checks that it runs).

    python bench/run.py [--smoke] [--out bench/results.json] [--no-peers]

Figures (see bench/README.md):
  1. servo step cost, ns per joint-step through ServoBank.step() (ONE C call per
     period for the whole batch) -- PI, scheme 3 + SVF + feedforward, the adaptive
     loop with each model -- batch 1, 3, 100, 10 000; the cffi per-call overhead.
     Peers: simple-pid (per call), a plain-Python PI.
  2. closed-loop throughput on the single linear joint: our rig (run_loop) vs a
     python-control ``nlsys`` + ``input_output_response`` discrete loop (same PI,
     same saturation).
  3. Stanford arm, thesis scenario 5.2 shortened to 1.5 s: wall time and simulated
     seconds per wall second, single and batches of 10/100/1000.  Peer: the Robotics
     Toolbox for Python (C ``rne`` based ``accel``), same arm parameters, same RK4,
     a Python PID.
  4. cost growth: time per simulated second vs duration, vs batch size, vs the RLS
     parameter count.
  5. sweep throughput in one process: N Stanford 5.2 scenarios as chunks of B through
     the batched rig (bench/sweep_speed.py), scenarios per second -- the reference for a
     distributed sweep.

Timings are the best of ``repeat`` runs (min wall time).  Peers that are not
installed are reported as unavailable with the reason; nothing here asserts a
timing.  The JSON has the machine's CPU and the Python/numpy versions.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
import tomllib
import traceback
import warnings
from pathlib import Path
from typing import Any, Callable

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ijc_rt import scenario as sc  # noqa: E402
from firmware_sim.linear_joint import LinearDrive, LinearJointPlant  # noqa: E402
from firmware_sim.rig import Reference, run_loop  # noqa: E402
from ijc_rt.core.config import Limit, ServoConfig, SVFConfig  # noqa: E402
from ijc_rt.core.servo import ServoBank  # noqa: E402

SCEN_52 = ROOT / "firmware_sim" / "scenarios" / "thesis_5_2.toml"

FULL = dict(batches=(1, 3, 100, 10_000), target_s=0.25, repeat=3, lin_steps=2000, lin_batch=1000,
            arm_duration=1.5, arm_batches=(1, 10, 100, 1000), arm_repeat=3, peer_duration=1.5,
            durations=(0.5, 1.0, 2.0, 4.0), rls_batch=1000, sweep_n=2000, sweep_chunks=(100, 500, 1000))
SMOKE = dict(batches=(1, 3), target_s=0.002, repeat=1, lin_steps=20, lin_batch=4,
             arm_duration=0.05, arm_batches=(1, 2), arm_repeat=1, peer_duration=0.02,
             durations=(0.03, 0.06), rls_batch=3, sweep_n=5, sweep_chunks=(2,))


# ----------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------
def loadavg() -> list[str]:
    """The 1/5/15-minute load averages (``/proc/loadavg``; empty where there is none)."""
    try:
        return Path("/proc/loadavg").read_text().split()[:3]
    except OSError:
        return []


def machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "machine": platform.machine(),
            "system": f"{platform.system()} {platform.release()}", "python": sys.version.split()[0],
            "python_impl": platform.python_implementation(), "numpy": np.__version__,
            "time": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


def per_call(fn: Callable[[], Any], target_s: float, repeat: int) -> float:
    """Best-of-``repeat`` seconds per call of ``fn`` (loop sized to ~target_s)."""
    fn()
    t0 = time.perf_counter()
    fn()
    one = max(time.perf_counter() - t0, 1e-7)
    n = max(1, int(target_s / one))
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def wall(fn: Callable[[], Any], repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def peer_version(mod: str) -> str | None:
    try:
        from importlib.metadata import version
        return version(mod)
    except Exception:  # noqa: BLE001
        return None


def unavailable(exc: BaseException) -> dict[str, Any]:
    return {"available": False, "reason": f"{type(exc).__name__}: {exc}"}


def ratio(a: float | None, b: float | None) -> float | None:
    if a is None or b is None or not b:
        return None
    return a / b


# ----------------------------------------------------------------------------
# 1. servo step cost
# ----------------------------------------------------------------------------
T = 0.01


def cfg_pi() -> ServoConfig:
    return ServoConfig(scheme="scheme1", T=T, K_P=8.0, T_P=0.2, sat_u=Limit.symmetric(10.0))


def cfg_s3() -> ServoConfig:
    return ServoConfig(scheme="scheme3", T=T, K_P=5.0, K_V=20.0, K_A=0.05, T_A=0.05, vel_source="svf",
                       svf=SVFConfig(wn=150.0), ff_mode="decentralized", ff_k_m=9.9, ff_T_m=0.08,
                       sat_u=Limit.symmetric(10.0))


def cfgs_adaptive(model: str, joints: int = 1) -> list[ServoConfig]:
    from ijc_rt.core.adaptive import AdaptiveConfig, adaptive_servo
    return [adaptive_servo(AdaptiveConfig(model=model, n_joints=joints, joint=j), c=10.0, T=T,
                           sat_u=Limit.symmetric(10.0)) for j in range(joints)]


def make_bank(kind: str, n: int) -> tuple[ServoBank, int]:
    """A bank of ``n`` servos (rounded up to whole arms for multi-joint adaptive)."""
    if kind == "pi":
        bank, nparam = ServoBank(cfg_pi(), n=n), 0
    elif kind == "scheme3_svf_ff":
        bank, nparam = ServoBank(cfg_s3(), n=n), 0
    else:
        model, joints = kind.split(":") if ":" in kind else (kind, "1")
        J = int(joints)
        arms = max(1, -(-n // J))
        bank = ServoBank(cfgs_adaptive(model, J) * arms, bus=J)
        nparam = int(bank.adaptive_state(0)["theta"].size)
    bank.reset(0.0)
    rng = np.random.default_rng(0)
    x = bank.inputs
    x[:, 0] = rng.uniform(-0.05, 0.05, len(bank))     # pos
    x[:, 1] = rng.uniform(-0.5, 0.5, len(bank))       # vel
    x[:, 2] = 0.1                                     # pos_d
    x[:, 3] = 0.2                                     # vel_d
    return bank, nparam


def fig_servo(P: dict[str, Any], peers: bool) -> dict[str, Any]:
    out: dict[str, Any] = {"unit": "ns per joint-step (ServoBank.step, one C call per period)", "rows": []}
    kinds = ["pi", "scheme3_svf_ff", "model1", "model2", "model3"]
    for kind in kinds:
        for n in P["batches"]:
            try:
                bank, nparam = make_bank(kind, n)
                s = per_call(bank.step, P["target_s"], P["repeat"])
                out["rows"].append({"servo": kind, "batch": len(bank), "rls_params": nparam,
                                    "ns_per_joint_step": s / len(bank) * 1e9, "us_per_call": s * 1e6})
            except Exception as exc:  # noqa: BLE001  (e.g. the adaptive loop not built yet)
                out["rows"].append({"servo": kind, "batch": n, "pending": f"{type(exc).__name__}: {exc}"})
    # cffi crossing: the bare batch call with n = 0, and ServoBank.step() at n = 1
    bank, _ = make_bank("pi", 1)
    lib = bank._be.lib
    args = (bank._servos, 0, bank._in_c, bank._out_c, bank._st_c)
    f = lib.ijc_servo_step_batch
    out["cffi_call_ns"] = per_call(lambda: f(*args), P["target_s"], P["repeat"]) * 1e9
    out["servobank_step_n1_ns"] = per_call(bank.step, P["target_s"], P["repeat"]) * 1e9

    # peers: simple-pid and a plain-Python PI (Tustin integrator, clamp anti-windup)
    pi = plain_pi(8.0, 0.2, T, 10.0)
    out["plain_python_pi_ns"] = per_call(lambda: pi(0.1, 0.02), P["target_s"], P["repeat"]) * 1e9
    if peers:
        try:
            from simple_pid import PID
            pid = PID(8.0 * 0.2, 8.0, 0.0, setpoint=0.1, sample_time=None, output_limits=(-10.0, 10.0))
            out["simple_pid"] = {"available": True, "version": peer_version("simple-pid"),
                                 "ns_per_call": per_call(lambda: pid(0.02, dt=T), P["target_s"],
                                                         P["repeat"]) * 1e9}
        except Exception as exc:  # noqa: BLE001
            out["simple_pid"] = unavailable(exc)
    else:
        out["simple_pid"] = {"available": False, "reason": "--no-peers"}
    return out


def plain_pi(K: float, Ti: float, Ts: float, umax: float) -> Callable[[float, float], float]:
    st = {"I": 0.0, "e": 0.0}
    kp, ki = K * Ti, K * Ts * 0.5

    def step(r: float, y: float) -> float:
        e = r - y
        inc = ki * (e + st["e"])
        u = kp * e + st["I"] + inc
        us = umax if u > umax else (-umax if u < -umax else u)
        if us == u or (u > umax and inc < 0) or (u < -umax and inc > 0):
            st["I"] += inc
        st["e"] = e
        return us
    return step


# ----------------------------------------------------------------------------
# 2. linear joint closed loop
# ----------------------------------------------------------------------------
def lin_ref(N: int, B: int) -> Reference:
    pos = np.zeros((N, B, 1))
    pos[5:] = 1.0
    z = np.zeros_like(pos)
    return Reference(pos, z, z)


def ours_linear(N: int, B: int) -> tuple[float, np.ndarray]:
    drive = LinearDrive()
    bank = ServoBank(cfg_pi(), n=B)
    bank.reset(0.0)
    plant = LinearJointPlant(drive, T=T, batch=B)
    ref = lin_ref(N, B)
    t0 = time.perf_counter()
    log = run_loop(bank, plant, ref, T)
    return time.perf_counter() - t0, log.pos[:, 0, 0].copy()


def peer_control(N: int) -> tuple[float, np.ndarray]:
    import control as ct
    drive = LinearDrive()
    Ad, Bd = drive.zoh(T)
    a00, a01, a11, b0, b1 = Ad[0, 0], Ad[0, 1], Ad[1, 1], Bd[0], Bd[1]
    K, Ti, umax = 8.0, 0.2, 10.0
    kp, ki = K * Ti, K * T * 0.5

    def upd(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        th, om, I, ep = x
        e = u[0] - th
        inc = ki * (e + ep)
        v = kp * e + I + inc
        vs = min(max(v, -umax), umax)
        if vs == v or (v > umax and inc < 0) or (v < -umax and inc > 0):
            I = I + inc
        return np.array([a00 * th + a01 * om + b0 * vs, a11 * om + b1 * vs, I, e])

    sys_ = ct.nlsys(upd, lambda t, x, u, params: x[:2], inputs=1, outputs=2, states=4, dt=T,
                    name="pi_loop")
    tp = np.arange(N) * T
    r = np.zeros(N)
    r[5:] = 1.0
    t0 = time.perf_counter()
    resp = ct.input_output_response(sys_, tp, r, X0=np.zeros(4))
    return time.perf_counter() - t0, np.asarray(resp.outputs)[0]


def fig_linear(P: dict[str, Any], peers: bool) -> dict[str, Any]:
    N, R = P["lin_steps"], P["repeat"]
    best, th = math.inf, None
    for _ in range(R):
        t, th = ours_linear(N, 1)
        best = min(best, t)
    out: dict[str, Any] = {"steps": N, "ours_steps_per_s": N / best, "ours_wall_s": best}
    bb = min(ours_linear(N, P["lin_batch"])[0] for _ in range(R))
    out["ours_batch"] = {"batch": P["lin_batch"], "scenario_steps_per_s": N * P["lin_batch"] / bb}
    if peers:
        try:
            pb, pth = math.inf, None
            for _ in range(R):
                t, pth = peer_control(N)
                pb = min(pb, t)
            out["python_control"] = {"available": True, "version": peer_version("control"),
                                     "steps_per_s": N / pb, "wall_s": pb,
                                     "max_abs_theta_diff_vs_ours": float(np.max(np.abs(pth - th)))}
        except Exception as exc:  # noqa: BLE001
            out["python_control"] = unavailable(exc)
    else:
        out["python_control"] = {"available": False, "reason": "--no-peers"}
    return out


# ----------------------------------------------------------------------------
# 3. Stanford arm, scenario 5.2
# ----------------------------------------------------------------------------
def scenario_52(duration: float) -> sc.Scenario:
    raw = tomllib.loads(SCEN_52.read_text())
    raw["scenario"]["duration"] = float(duration)
    for seg in raw["trajectory"].get("segment", []):     # shorter runs: the same line, faster
        seg["t1"] = min(seg["t1"], float(duration))
    return sc.from_dict(raw, str(SCEN_52))


def ours_arm(s: sc.Scenario, B: int) -> tuple[float, float, float, sc.Result]:
    """(total wall of scenario.run incl. build, loop-only wall, total process CPU time of the
    same scenario.run, result).  The CPU time (``time.process_time``) does not count the time
    the process waits for a core, so on a loaded machine it is the load-independent figure."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b = sc.build(s, batch=B)
        t0 = time.perf_counter()
        run_loop(b.servos, b.plant, b.ref, s.T, sensors=s.sensors, v_ff=b.v_ff, disturbance=b.dist)
        loop = time.perf_counter() - t0
        t0, c0 = time.perf_counter(), time.process_time()
        r = sc.run(s, batch=B, progress=False)
        total, cpu = time.perf_counter() - t0, time.process_time() - c0
    return total, loop, cpu, r


def rtb_robot(arm: Any, drives: Any) -> Any:
    import roboticstoolbox as rtb
    links = []
    for i, lk in enumerate(arm.links):
        kw = dict(a=lk.a, alpha=lk.alpha, m=float(arm.masses[i]), r=list(map(float, arm.coms[i])),
                  I=np.asarray(arm.inertias_com[i], float), Jm=float(drives.J_m[i]), G=float(drives.gear[i]),
                  B=0.0, Tc=[0.0, 0.0])
        if lk.joint == "R":
            links.append(rtb.RevoluteDH(d=lk.d, offset=lk.theta, **kw))
        else:
            links.append(rtb.PrismaticDH(theta=lk.theta, offset=lk.d, **kw))
    return rtb.DHRobot(links, gravity=list(map(float, arm.gravity_vector)), name="stanford3")


def peer_rtb(s: sc.Scenario) -> dict[str, Any]:
    """RTB accel + the same fixed-step RK4 + a Python PID (motor side, per joint)."""
    b = sc.build(s, batch=1)
    arm, d = s.arm, s.drives
    robot = rtb_robot(arm, d)
    gear, Kt, KB, Ra = (np.asarray(x, float) for x in (d.gear, d.K_t, d.K_B, d.R_a))
    visc = np.asarray(d.reflected_viscous, float)
    vmax = float(np.max(d.v_supply))
    # model agreement with our plant at a moving state (relative, max over joints)
    q_t, qd_t, v_t = b.q_d[len(b.q_d) // 2], b.qd_d[len(b.q_d) // 2], np.array([5.0, -3.0, 4.0])
    tau_t = gear * Kt * (v_t - KB * gear * qd_t) / Ra - visc * qd_t
    a_rtb = robot.accel(q_t, qd_t, tau_t)
    b.plant.reset(q_t, qd_t)
    a_ours = b.plant.joint_acceleration(v_t)[0]
    agree = float(np.max(np.abs(a_rtb - a_ours)) / np.max(np.abs(a_ours)))
    # PID gains from the decentralized drive model (omega_n 20 rad/s, zeta 0.8)
    from ijc_rt.scenario import drive_model
    k_m, T_m = drive_model(d, b.b_bar)
    wn, z = 20.0, 0.8
    Kp = wn * wn * T_m / k_m
    Kd = np.maximum(2 * z * wn * T_m - 1.0, 0.0) / k_m
    Ki = Kp * wn / 10.0
    h = s.substep
    nsub = int(round(s.T / h))
    N = s.steps
    qdes, qddes = b.q_d, b.qd_d

    def f(q: np.ndarray, qd: np.ndarray, v: np.ndarray) -> np.ndarray:
        tau = gear * Kt * (v - KB * gear * qd) / Ra - visc * qd
        return robot.accel(q, qd, tau)

    def run() -> np.ndarray:
        q, qd = qdes[0].copy(), np.zeros(3)
        integ = np.zeros(3)
        err = np.zeros((N, 3))
        for k in range(N):
            e = gear * (qdes[k] - q)
            ed = gear * (qddes[k] - qd)
            integ += e * s.T
            v = np.clip(Kp * e + Ki * integ + Kd * ed, -vmax, vmax)
            err[k] = qdes[k] - q
            for _ in range(nsub):
                a1 = f(q, qd, v)
                a2 = f(q + 0.5 * h * qd, qd + 0.5 * h * a1, v)
                a3 = f(q + 0.5 * h * (qd + 0.5 * h * a1), qd + 0.5 * h * a2, v)
                a4 = f(q + h * (qd + 0.5 * h * a2), qd + h * a3, v)
                q = q + (h / 6.0) * (qd + 2 * (qd + 0.5 * h * a1) + 2 * (qd + 0.5 * h * a2) + (qd + h * a3))
                qd = qd + (h / 6.0) * (a1 + 2 * a2 + 2 * a3 + a4)
        return err

    t0 = time.perf_counter()
    err = run()
    wall_s = time.perf_counter() - t0
    return {"available": True, "version": peer_version("roboticstoolbox-python"), "wall_s": wall_s,
            "sim_s_per_wall_s": s.duration / wall_s, "model_rel_diff_vs_ours": agree,
            "max_abs_err_joint": [float(x) for x in np.max(np.abs(err), axis=0)]}


def fig_arm(P: dict[str, Any], peers: bool) -> dict[str, Any]:
    s = scenario_52(P["arm_duration"])
    out: dict[str, Any] = {"scenario": "thesis_5_2", "duration_s": s.duration, "rows": []}
    single_err = None
    for B in P["arm_batches"]:
        best_total, best_loop, best_cpu, r = math.inf, math.inf, math.inf, None
        for _ in range(P["arm_repeat"]):
            tot, loop, cpu, r = ours_arm(s, B)
            best_total, best_loop, best_cpu = min(best_total, tot), min(best_loop, loop), min(best_cpu, cpu)
        assert r is not None
        if B == 1:
            single_err = [m["max_abs_err"] for m in r.metrics]
        out["rows"].append({"batch": B, "wall_s": best_total, "loop_wall_s": best_loop,
                            "sim_s_per_wall_s": B * s.duration / best_total,
                            "cpu_s": best_cpu, "sim_s_per_cpu_s": B * s.duration / best_cpu,
                            "loadavg": loadavg(),
                            "loop_sim_s_per_wall_s": B * s.duration / best_loop})
    out["ours_max_abs_err_joint"] = single_err
    if peers:
        try:
            ps = scenario_52(P["peer_duration"])
            res = peer_rtb(ps)
            # the peer may run a shorter horizon in smoke mode: compare per simulated second
            res["wall_s_for_duration"] = res["wall_s"] * s.duration / ps.duration
            out["rtb"] = res
        except Exception as exc:  # noqa: BLE001
            out["rtb"] = unavailable(exc)
    else:
        out["rtb"] = {"available": False, "reason": "--no-peers"}
    return out


# ----------------------------------------------------------------------------
# 4. growth
# ----------------------------------------------------------------------------
def fig_growth(P: dict[str, Any], arm: dict[str, Any], servo: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"vs_duration": [], "vs_batch": [], "vs_rls_params": []}
    for dur in P["durations"]:
        s = scenario_52(dur)
        best = min(ours_arm(s, 1)[1] for _ in range(P["arm_repeat"]))
        out["vs_duration"].append({"duration_s": dur, "loop_wall_s": best, "wall_per_sim_s": best / dur})
    for row in arm["rows"]:
        out["vs_batch"].append({"batch": row["batch"],
                                "wall_per_sim_s_per_scenario": row["loop_wall_s"] / (arm["duration_s"] * row["batch"])})
    n = P["rls_batch"]
    for kind in ("model1", "model2", "model3", "model3:2", "model3:3"):
        try:
            bank, nparam = make_bank(kind, n)
            t = per_call(bank.step, P["target_s"], P["repeat"])
            out["vs_rls_params"].append({"servo": kind, "rls_params": nparam, "batch": len(bank),
                                         "ns_per_joint_step": t / len(bank) * 1e9})
        except Exception as exc:  # noqa: BLE001
            out["vs_rls_params"].append({"servo": kind, "pending": f"{type(exc).__name__}: {exc}"})
    return out


# ----------------------------------------------------------------------------
# targets, table
# ----------------------------------------------------------------------------
def row(servo: dict[str, Any], kind: str, batch: int) -> dict[str, Any] | None:
    for r in servo["rows"]:
        if r["servo"] == kind and r["batch"] == batch and "ns_per_joint_step" in r:
            return r
    return None


def targets(res: dict[str, Any]) -> list[dict[str, Any]]:
    sv, lin, arm = res["servo"], res["linear_joint"], res["stanford"]
    big = max(r["batch"] for r in sv["rows"] if "ns_per_joint_step" in r)
    pi_big, s3_big = row(sv, "pi", big), row(sv, "scheme3_svf_ff", big)
    spid = sv["simple_pid"].get("ns_per_call") if sv["simple_pid"].get("available") else None
    pc = lin["python_control"].get("steps_per_s") if lin["python_control"].get("available") else None
    rtb = arm["rtb"].get("wall_s_for_duration") if arm["rtb"].get("available") else None
    single = next(r for r in arm["rows"] if r["batch"] == 1)
    bmax = max(arm["rows"], key=lambda r: r["batch"])
    pi_rows = [r for r in sv["rows"] if r["servo"] == "pi" and "ns_per_joint_step" in r]
    pi_best = min(pi_rows, key=lambda r: r["ns_per_joint_step"])
    lin_b = lin["ours_batch"]
    out = [
        {"target": f"PI through the batch call (batch {big}): >= 20x fewer ns/joint-step than simple-pid",
         "measured": ratio(spid, pi_big and pi_big["ns_per_joint_step"]), "goal": 20.0, "kind": ">="},
        {"target": f"  same, at the fastest batch size ({pi_best['batch']})",
         "measured": ratio(spid, pi_best["ns_per_joint_step"]), "goal": 20.0, "kind": ">=", "informational": True},
        {"target": f"scheme 3 + SVF + ff at batch {big}: < 100 ns per joint-step",
         "measured": s3_big and s3_big["ns_per_joint_step"], "goal": 100.0, "kind": "<"},
        {"target": "linear-joint rig: >= 100x the control-step rate of python-control (one loop each)",
         "measured": ratio(lin["ours_steps_per_s"], pc), "goal": 100.0, "kind": ">="},
        {"target": f"  same, our batch of {lin_b['batch']} (scenario-steps/s) vs one python-control loop",
         "measured": ratio(lin_b["scenario_steps_per_s"], pc), "goal": 100.0, "kind": ">=", "informational": True},
        {"target": "Stanford 5.2 single scenario: faster than the RTB peer (wall ratio peer/ours)",
         "measured": ratio(rtb, single["wall_s"]), "goal": 1.0, "kind": ">"},
        {"target": f"Stanford 5.2 batch of {bmax['batch']}: >= 2000 simulated s per wall s",
         "measured": bmax["sim_s_per_wall_s"], "goal": 2000.0, "kind": ">="},
        {"target": f"  same, issue 15 goal: >= 6000 simulated s per wall s (batch {bmax['batch']})",
         "measured": bmax["sim_s_per_wall_s"], "goal": 6000.0, "kind": ">=", "informational": True},
        {"target": f"  same, per CPU second (load-independent): >= 6000 simulated s per CPU s (batch {bmax['batch']})",
         "measured": bmax["sim_s_per_cpu_s"], "goal": 6000.0, "kind": ">=", "informational": True},
    ]
    for t in out:
        m = t["measured"]
        t["met"] = None if m is None else {">=": m >= t["goal"], ">": m > t["goal"], "<": m < t["goal"]}[t["kind"]]
    return out


def fmt(x: Any, spec: str = ".3g") -> str:
    return "n/a" if x is None else format(x, spec)


def table(res: dict[str, Any]) -> str:
    L: list[str] = []
    m = res["machine"]
    L.append(f"ijc_rt bench ({res['mode']}) -- {m['cpu']}, {m['cores']} cores, Python {m['python']}, numpy {m['numpy']}")
    sv = res["servo"]
    L.append("\n1. servo step cost (ns per joint-step, ONE C call per period for the batch)")
    batches = sorted({r["batch"] for r in sv["rows"]})
    L.append(f"   {'servo':<16}" + "".join(f"{'n=' + str(b):>12}" for b in batches) + f"{'RLS params':>12}")
    for kind in dict.fromkeys(r["servo"] for r in sv["rows"]):
        cells, npar = [], ""
        for b in batches:
            r = next((r for r in sv["rows"] if r["servo"] == kind and r["batch"] == b), None)
            if r is None:
                cells.append(f"{'':>12}")
            elif "pending" in r:
                cells.append(f"{'pending':>12}")
            else:
                cells.append(f"{r['ns_per_joint_step']:>12.1f}")
                npar = str(r["rls_params"] or "")
        L.append(f"   {kind:<16}" + "".join(cells) + f"{npar:>12}")
    L.append(f"   cffi call (n=0) {sv['cffi_call_ns']:.0f} ns; ServoBank.step() n=1 {sv['servobank_step_n1_ns']:.0f} ns; "
             f"plain-Python PI {sv['plain_python_pi_ns']:.0f} ns/call")
    sp = sv["simple_pid"]
    L.append(f"   simple-pid: " + (f"{sp['ns_per_call']:.0f} ns/call (v{sp['version']})" if sp.get("available")
                                   else f"unavailable ({sp['reason']})"))
    lin = res["linear_joint"]
    L.append("\n2. linear joint closed loop (control steps per second, single loop)")
    L.append(f"   ours (run_loop + ServoBank + LinearJointPlant): {lin['ours_steps_per_s']:.3g} steps/s; "
             f"batch {lin['ours_batch']['batch']}: {lin['ours_batch']['scenario_steps_per_s']:.3g} scenario-steps/s")
    pc = lin["python_control"]
    L.append("   python-control nlsys/input_output_response: " + (
        f"{pc['steps_per_s']:.3g} steps/s (v{pc['version']}; max |theta diff| vs ours {pc['max_abs_theta_diff_vs_ours']:.2g} rad)"
        if pc.get("available") else f"unavailable ({pc['reason']})"))
    arm = res["stanford"]
    L.append(f"\n3. Stanford arm, scenario 5.2 ({arm['duration_s']} s simulated)")
    L.append(f"   {'batch':>6} {'wall [s]':>10} {'sim-s/wall-s':>13} {'loop wall [s]':>14} {'loop sim-s/s':>13} "
             f"{'CPU [s]':>9} {'sim-s/CPU-s':>12}  loadavg")
    for r in arm["rows"]:
        L.append(f"   {r['batch']:>6} {r['wall_s']:>10.4f} {r['sim_s_per_wall_s']:>13.1f} {r['loop_wall_s']:>14.4f} "
                 f"{r['loop_sim_s_per_wall_s']:>13.1f} {r['cpu_s']:>9.4f} {r['sim_s_per_cpu_s']:>12.1f}  "
                 f"{' '.join(r['loadavg'])}")
    rt = arm["rtb"]
    L.append("   RTB peer (C rne accel + RK4 + Python PID), single: " + (
        f"{rt['wall_s_for_duration']:.3f} s wall ({arm['duration_s'] / rt['wall_s_for_duration']:.2f} sim-s/s; "
        f"v{rt['version']}; model rel diff vs ours {rt['model_rel_diff_vs_ours']:.1e})"
        if rt.get("available") else f"unavailable ({rt['reason']})"))
    g = res["growth"]
    L.append("\n4. growth")
    L.append("   vs duration (single, loop): " + ", ".join(
        f"{r['duration_s']} s -> {1e3 * r['wall_per_sim_s']:.1f} ms/sim-s" for r in g["vs_duration"]))
    L.append("   vs batch (loop, per scenario): " + ", ".join(
        f"B={r['batch']} -> {1e3 * r['wall_per_sim_s_per_scenario']:.3f} ms/sim-s" for r in g["vs_batch"]))
    L.append("   vs RLS parameter count (ns/joint-step): " + ", ".join(
        f"{r['servo']} (np={r['rls_params']}) {r['ns_per_joint_step']:.0f}" if "ns_per_joint_step" in r
        else f"{r['servo']} pending" for r in g["vs_rls_params"]))
    sw = res.get("sweep")
    if sw:
        L.append(f"\n5. sweep throughput, one process: {sw[0]['scenarios']} Stanford 5.2 scenarios "
                 f"({sw[0]['duration_s']} s each) in chunks of B")
        L.append("   " + ", ".join(f"B={r['chunk']}: {r['scenarios_per_s']:.0f} scenarios/s "
                                   f"({r['wall_s'] / r['chunks']:.3f} s/chunk)" for r in sw))
    L.append("\ntargets")
    for t in res["targets"]:
        met = {True: "MET", False: "MISSED", None: "n/a"}[t["met"]]
        L.append(f"   [{met:>6}] {t['target']}: measured {fmt(t['measured'])} (goal {t['kind']} {t['goal']:g})")
    return "\n".join(L)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--smoke", action="store_true", help="tiny sizes (checks that the suite runs)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results.json"), help="JSON output path")
    ap.add_argument("--no-peers", action="store_true", help="skip the peer tools")
    a = ap.parse_args(argv)
    P = SMOKE if a.smoke else FULL
    peers = not a.no_peers
    res: dict[str, Any] = {"mode": "smoke" if a.smoke else "full", "machine": machine(), "params": P}
    t0 = time.perf_counter()
    res["servo"] = fig_servo(P, peers)
    res["linear_joint"] = fig_linear(P, peers)
    res["stanford"] = fig_arm(P, peers)
    res["growth"] = fig_growth(P, res["stanford"], res["servo"])
    from sweep_speed import sweep_in_process
    res["sweep"] = [sweep_in_process(P["sweep_n"], c, P["arm_duration"]) for c in P["sweep_chunks"]]
    res["targets"] = targets(res)
    res["bench_wall_s"] = time.perf_counter() - t0
    print(table(res))
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2, default=lambda o: list(o) if isinstance(o, tuple) else str(o)) + "\n")
    print(f"\nwrote {out} ({res['bench_wall_s']:.1f} s)")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Exception:  # pragma: no cover
        traceback.print_exc()
        sys.exit(1)
