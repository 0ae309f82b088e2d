"""Scenario files (TOML): plant, drives, sensors, controller, trajectory,
payload, disturbances, duration -- loaded, validated, built and run.

Every key is checked: an unknown key, a wrong type or an impossible value
raises ``ScenarioError`` naming the table, the key, the value and why.
Per-joint values are a scalar (all joints) or a list of one value per joint.
Joints are numbered from 1 in files.  See ``firmware_sim/scenarios/*.toml``
for commented examples and ``docs/scenarios.md`` for the reference.
"""
from __future__ import annotations

import math
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ijc_rt.config import Limit, ServoConfig, SVFConfig
from ijc_rt.design import DesignError, Drive, Gains, design
from ijc_rt.errors import IjcConfigError
from ijc_rt.metrics import FAULT_MASK, SAT_MASK

from .centralized import CentralizedController
from .drives import DriveParams, mean_effective_inertia
from .feedforward import MODES as CT_MODES
from .feedforward import computed_torque_voltage
from .plant import ManipulatorPlant, PlantLimitWarning
from .rig import Reference, RunLog, SensorSuite, run_loop
from .sensors import Quantizer
from .stanford import (CUBE_SIDE, D2_THESIS, STROKE_DEFAULT, stanford_arm, stanford_cube_payload,
                       stanford_drives)
from .stanford import ikine as stanford_ikine
from .trajectory import CartesianLine, JointAccelProfile, JointQuintic, JointTrapezoid, Trajectory

N_JOINTS = 3


class ScenarioError(ValueError):
    """A scenario file problem: ``key`` is the dotted key, ``value`` what was given."""

    def __init__(self, key: str, value: Any, why: str, source: str = "") -> None:
        self.key, self.value, self.why = key, value, why
        where = f"{source}: " if source else ""
        super().__init__(f"{where}[{key}] = {value!r}: {why}")


# ----------------------------------------------------------------------------
# schema helpers
# ----------------------------------------------------------------------------
_MISSING = object()


class _Table:
    def __init__(self, data: dict[str, Any], name: str, src: str, allowed: set[str]) -> None:
        if not isinstance(data, dict):
            raise ScenarioError(name, data, "must be a table", src)
        self.data, self.name, self.src = data, name, src
        for k in data:
            if k not in allowed:
                v = data[k]
                raise ScenarioError(self.key(k), "{...}" if isinstance(v, dict) else v,
                                    f"unknown {'table' if isinstance(v, dict) else 'key'} "
                                    f"(allowed: {', '.join(sorted(allowed))})", src)

    def key(self, k: str) -> str:
        return f"{self.name}.{k}" if self.name else k

    def err(self, k: str, why: str) -> ScenarioError:
        return ScenarioError(self.key(k), self.data.get(k), why, self.src)

    def has(self, k: str) -> bool:
        return k in self.data

    def num(self, k: str, default: Any = _MISSING, lo: float | None = None, lo_open: bool = False,
            hi: float | None = None) -> float:
        v = self.data.get(k, default)
        if v is _MISSING:
            raise self.err(k, "required number is missing")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.err(k, "must be a finite number")
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise self.err(k, f"must be {'>' if lo_open else '>='} {lo}")
        if hi is not None and v > hi:
            raise self.err(k, f"must be <= {hi}")
        return float(v)

    def int_(self, k: str, default: Any = _MISSING, lo: int | None = None, hi: int | None = None) -> int:
        v = self.data.get(k, default)
        if v is _MISSING:
            raise self.err(k, "required integer is missing")
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.err(k, "must be an integer")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise self.err(k, f"must be in [{lo}, {hi}]")
        return int(v)

    def str_(self, k: str, default: Any = _MISSING, choices: tuple[str, ...] | None = None) -> str:
        v = self.data.get(k, default)
        if v is _MISSING:
            raise self.err(k, "required string is missing")
        if not isinstance(v, str):
            raise self.err(k, "must be a string")
        if choices is not None and v not in choices:
            raise self.err(k, f"must be one of {list(choices)}")
        return v

    def bool_(self, k: str, default: bool) -> bool:
        v = self.data.get(k, default)
        if not isinstance(v, bool):
            raise self.err(k, "must be true or false")
        return v

    def per_joint(self, k: str, default: Any = _MISSING, n: int = N_JOINTS, lo: float | None = None,
                  lo_open: bool = False, allow_none: bool = False) -> np.ndarray | None:
        v = self.data.get(k, default)
        if v is _MISSING:
            raise self.err(k, f"required (a number or a list of {n})")
        if v is None and allow_none:
            return None
        vals = v if isinstance(v, list) else [v] * n
        if len(vals) != n:
            raise self.err(k, f"needs {n} values (one per joint), got {len(vals)}")
        out = []
        for x in vals:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise self.err(k, "every entry must be a finite number")
            if lo is not None and (x <= lo if lo_open else x < lo):
                raise self.err(k, f"every entry must be {'>' if lo_open else '>='} {lo}")
            out.append(float(x))
        return np.array(out)

    def vec(self, k: str, size: int, default: Any = _MISSING) -> np.ndarray:
        v = self.data.get(k, default)
        if v is _MISSING:
            raise self.err(k, f"required list of {size} numbers is missing")
        if not isinstance(v, list) or len(v) != size or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v):
            raise self.err(k, f"must be a list of {size} finite numbers")
        return np.array(v, float)

    def sub(self, k: str, allowed: set[str]) -> "_Table":
        return _Table(self.data.get(k, {}), self.key(k), self.src, allowed)


# ----------------------------------------------------------------------------
# the scenario
# ----------------------------------------------------------------------------
@dataclass
class Scenario:
    """A loaded, validated scenario: everything needed to build and run it."""

    name: str
    description: str
    source: str
    duration: float
    T: float
    substep: float
    plant: dict[str, Any]
    drives: DriveParams
    sensors: SensorSuite
    controller: dict[str, Any]
    trajectory: Trajectory
    payload: dict[str, Any] | None
    disturbances: list[dict[str, Any]] = field(default_factory=list)
    arm: Any = None
    cartesian: bool = False

    @property
    def steps(self) -> int:
        return int(round(self.duration / self.T))


TOP = {"scenario", "plant", "drives", "sensors", "controller", "trajectory", "payload", "disturbance"}


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    p = Path(path)
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError("file", str(p), "no such scenario file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("file", str(p), f"not valid TOML: {exc}") from None
    return from_dict(raw, source=str(p))


def from_dict(raw: dict[str, Any], source: str = "<dict>") -> Scenario:
    top = _Table(raw, "", source, TOP)
    src = source
    sc = _Table(raw.get("scenario", {}), "scenario", src,
                {"name", "description", "duration", "T", "substep"})
    duration = sc.num("duration", lo=0, lo_open=True)
    T = sc.num("T", 0.01, lo=0, lo_open=True)
    substep = sc.num("substep", 0.0025, lo=0, lo_open=True)
    k = T / substep
    if abs(k - round(k)) > 1e-9 * k or round(k) < 1:
        raise sc.err("substep", f"the control period T = {T} s must be an integer multiple of it")
    if duration < 2 * T:
        raise sc.err("duration", f"must cover at least two control periods (T = {T} s)")

    pl = _Table(raw.get("plant", {}), "plant", src,
                {"arm", "d2", "inertia_ref", "stroke", "gravity", "tool_offset"})
    pl.str_("arm", "stanford", ("stanford",))
    plant = {
        "d2": pl.num("d2", D2_THESIS, lo=0),
        "inertia_ref": pl.str_("inertia_ref", "origin", ("origin", "com")),
        "stroke": tuple(pl.vec("stroke", 2, list(STROKE_DEFAULT))),
        "gravity": pl.bool_("gravity", True),
        "tool_offset": pl.num("tool_offset", 0.0),
    }
    if not (0 <= plant["stroke"][0] < plant["stroke"][1]):
        raise pl.err("stroke", "must be [low, high] with 0 <= low < high (m)")
    arm = stanford_arm(d2=plant["d2"], inertia_ref=plant["inertia_ref"], stroke=plant["stroke"],
                       tool_offset=plant["tool_offset"],
                       gravity=(0.0, 0.0, -9.81) if plant["gravity"] else (0.0, 0.0, 0.0))

    dr = _Table(raw.get("drives", {}), "drives", src,
                {"R_a", "v_supply", "G_v", "L_a", "coulomb", "control", "G_i", "i_max"})
    try:
        drives = stanford_drives(
            R_a=tuple(dr.per_joint("R_a", 1.0, lo=0, lo_open=True)),
            v_supply=tuple(dr.per_joint("v_supply", 150.0, lo=0, lo_open=True)),
            G_v=tuple(dr.per_joint("G_v", 1.0, lo=0, lo_open=True)),
            L_a=tuple(dr.per_joint("L_a", 0.0, lo=0)),
            coulomb=tuple(dr.per_joint("coulomb", 0.0, lo=0)),
            control=dr.str_("control", "voltage", ("voltage", "current")),
            G_i=tuple(dr.per_joint("G_i", 1.0, lo=0, lo_open=True)),
            i_max=tuple(dr.per_joint("i_max", lo=0, lo_open=True)) if dr.has("i_max") else math.inf,
        )
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise ScenarioError("drives", raw.get("drives"), str(exc), src) from None

    se = _Table(raw.get("sensors", {}), "sensors", src,
                {"encoder_cpr", "tach_bits", "tach_range", "dac_bits", "dac_range", "pos_noise",
                 "vel_noise", "seed", "delay"})
    cpr = se.per_joint("encoder_cpr", 0.0, lo=0)
    tach_bits = se.int_("tach_bits", 0, 0, 32)
    dac_bits = se.int_("dac_bits", 0, 0, 32)
    tach_range = se.per_joint("tach_range", 1000.0, lo=0, lo_open=True)
    dac_range = se.per_joint("dac_range", 150.0, lo=0, lo_open=True)
    sensors = SensorSuite(
        encoder_cpr=[float(c) if c > 0 else None for c in cpr],  # type: ignore[misc]
        tach=[Quantizer(tach_bits, float(r)) for r in tach_range] if tach_bits else None,
        dac=[Quantizer(dac_bits, float(r)) for r in dac_range] if dac_bits else None,
        pos_noise=se.num("pos_noise", 0.0, lo=0), vel_noise=se.num("vel_noise", 0.0, lo=0),
        seed=se.int_("seed", 0, 0), delay=se.bool_("delay", False))

    traj, cartesian = _trajectory(raw.get("trajectory"), arm, duration, src)
    controller = _controller(raw.get("controller", {}), src)

    payload = None
    if "payload" in raw:
        pt = _Table(raw["payload"], "payload", src, {"time", "mass", "side"})
        payload = {"time": pt.num("time", lo=0), "mass": pt.num("mass", lo=0, lo_open=True),
                   "side": pt.num("side", CUBE_SIDE, lo=0, lo_open=True)}
        if payload["time"] >= duration:
            raise pt.err("time", f"must be inside the run (duration {duration} s)")
    dists = []
    dlist = raw.get("disturbance", [])
    if not isinstance(dlist, list):
        raise ScenarioError("disturbance", dlist, "must be an array of tables [[disturbance]]", src)
    for i, d in enumerate(dlist):
        dt = _Table(d, f"disturbance[{i}]", src, {"joint", "time", "torque", "until"})
        dists.append({"joint": dt.int_("joint", lo=1, hi=N_JOINTS) - 1, "time": dt.num("time", lo=0),
                      "torque": dt.num("torque"), "until": dt.num("until", math.inf, lo=0)})
        if dists[-1]["until"] <= dists[-1]["time"]:
            raise dt.err("until", f"must be after time = {dists[-1]['time']} s")
    _ = top
    return Scenario(name=sc.str_("name", Path(source).stem), description=sc.str_("description", ""),
                    source=src, duration=duration, T=T, substep=substep, plant=plant, drives=drives,
                    sensors=sensors, controller=controller, trajectory=traj, payload=payload,
                    disturbances=dists, arm=arm, cartesian=cartesian)


def _trajectory(raw: Any, arm: Any, duration: float, src: str) -> tuple[Trajectory, bool]:
    if raw is None:
        raise ScenarioError("trajectory", None, "a [trajectory] table is required", src)
    tt = _Table(raw, "trajectory", src, {"start", "start_cartesian", "segment"})
    if tt.has("start") == tt.has("start_cartesian"):
        raise tt.err("start", "give exactly one of start (joint) or start_cartesian (gripper point)")

    def ik(p: np.ndarray, continuous: bool = True) -> np.ndarray:
        return stanford_ikine(p, arm, continuous=continuous)

    if tt.has("start"):
        q_start = tt.vec("start", N_JOINTS)
    else:
        try:
            q_start = ik(tt.vec("start_cartesian", 3)[None, :], continuous=False)[0]
        except ValueError as exc:
            raise tt.err("start_cartesian", str(exc)) from None
    segs_raw = raw.get("segment", [])
    if not isinstance(segs_raw, list) or not segs_raw:
        raise tt.err("segment", "needs at least one [[trajectory.segment]]")
    segments: list[Any] = []
    q_prev = q_start
    cartesian = False
    t_prev = 0.0
    kinds = ("line", "joint_quintic", "joint_trapezoid", "accel")
    for i, s in enumerate(segs_raw):
        name = f"trajectory.segment[{i}]"
        kind = _Table(s, name, src, {"kind", "from", "to", "t0", "t1", "blend", "joint", "pieces"}).str_(
            "kind", choices=kinds)
        allowed = {"line": {"kind", "from", "to", "t0", "t1"},
                   "joint_quintic": {"kind", "to", "t0", "t1"},
                   "joint_trapezoid": {"kind", "to", "t0", "t1", "blend"},
                   "accel": {"kind", "joint", "pieces"}}[kind]
        st = _Table(s, name, src, allowed)
        if kind == "accel":
            joint = st.int_("joint", lo=1, hi=N_JOINTS) - 1
            pieces = s.get("pieces")
            if not isinstance(pieces, list) or not pieces:
                raise st.err("pieces", "must be a list of [t_start, t_end, acceleration]")
            try:
                seg: Any = JointAccelProfile(q_prev, joint, [tuple(map(float, p)) for p in pieces])
            except (TypeError, ValueError) as exc:
                raise st.err("pieces", str(exc)) from None
        else:
            t0, t1 = st.num("t0", lo=0), st.num("t1", lo=0)
            if not t1 > t0:
                raise st.err("t1", f"must be > t0 = {t0}")
            if kind == "line":
                cartesian = True
                p_from = st.vec("from", 3, None) if st.has("from") else arm.fkine(q_prev[None])[0]
                p_to = st.vec("to", 3)
                try:
                    q_from = ik(p_from[None, :], continuous=False)[0]
                    ik(np.linspace(p_from, p_to, 50))
                except ValueError as exc:
                    raise st.err("to", f"line not feasible: {exc}") from None
                if np.linalg.norm(arm.fkine(q_prev[None])[0] - p_from) > 1e-6:
                    raise st.err("from", f"line must start where the arm is at t0 "
                                         f"({np.round(arm.fkine(q_prev[None])[0], 4).tolist()})")
                seg = CartesianLine(p_from, p_to, t0, t1, ik=ik, jac=arm.jacobian,
                                    jdot_qd=arm.jacobian_dot_qd)
            elif kind == "joint_quintic":
                seg = JointQuintic(q_prev, st.vec("to", N_JOINTS), t0, t1)
            else:
                seg = JointTrapezoid(q_prev, st.vec("to", N_JOINTS), t0, t1, st.num("blend", 0.25, lo=0, lo_open=True, hi=0.5))
        if seg.t0 < t_prev - 1e-12:
            raise ScenarioError(f"{name}.t0", seg.t0, f"segments must not overlap (previous ends at {t_prev})", src)
        if seg.t1 > duration + 1e-12:
            raise ScenarioError(f"{name}.t1", seg.t1, f"ends after the run (duration {duration} s)", src)
        t_prev = seg.t1
        q_prev = seg.end(N_JOINTS)
        segments.append(seg)
    return Trajectory(N_JOINTS, q_start, segments, duration), cartesian


CTRL_KEYS = {"type", "scheme", "ff", "computed_torque", "inertia_average", "omega_n", "zeta", "X_R",
             "accel_gain", "k_tp", "k_tv", "k_ta", "svf_wn", "svf_zeta", "svf_disc", "vel_source", "aw",
             "disc", "Tt", "sat_u", "sat_v", "sat_a", "precision", "gains", "Kp", "Kd", "target",
             "sampled_check", "min_damping", "adaptive"}
ADAPT_KEYS = {"model", "lam", "sigma", "c", "c_R1", "form", "bound", "trace_max", "reset_sigma",
              "dead_zone", "init", "learn_amp", "learn_time", "learn_hold", "learn_closed", "b0_range"}


def _controller(raw: Any, src: str) -> dict[str, Any]:
    ct = _Table(raw, "controller", src, CTRL_KEYS)
    c: dict[str, Any] = {}
    c["type"] = ct.str_("type", "decentralized", ("decentralized", "pd_gravity", "op_space_pd"))
    c["target"] = ct.str_("target", "host", ("host", "pil"))
    c["precision"] = ct.str_("precision", "double", ("double", "float"))
    c["computed_torque"] = ct.str_("computed_torque", "none", CT_MODES)
    if c["type"] != "decentralized":
        c["Kp"] = ct.per_joint("Kp", lo=0, lo_open=True)
        c["Kd"] = ct.per_joint("Kd", lo=0)
        c["sat_u"] = ct.per_joint("sat_u", 150.0, lo=0, lo_open=True)
        return c
    sch = raw.get("scheme", "scheme3")
    schemes = sch if isinstance(sch, list) else [sch] * N_JOINTS
    valid = ("scheme1", "scheme2", "scheme3", "pi", "pid", "pidd2", "adaptive")
    if len(schemes) != N_JOINTS or not all(isinstance(s, str) and s in valid for s in schemes):
        raise ct.err("scheme", f"must be one of {list(valid)} or a list of {N_JOINTS} of them")
    c["scheme"] = schemes
    c["ff"] = ct.str_("ff", "decentralized", ("none", "decentralized"))
    c["inertia_average"] = ct.str_("inertia_average", "workspace", ("workspace", "trajectory", "start"))
    c["omega_n"] = ct.per_joint("omega_n", lo=0, lo_open=True) if not ct.has("gains") else ct.per_joint("omega_n", 10.0, lo=0, lo_open=True)
    c["zeta"] = ct.per_joint("zeta", 0.8, lo=0, lo_open=True)
    c["X_R"] = ct.per_joint("X_R", None, lo=0, lo_open=True, allow_none=True)
    c["accel_gain"] = ct.per_joint("accel_gain", 0.5, lo=0, lo_open=True)
    for k_ in ("k_tp", "k_tv", "k_ta"):
        c[k_] = ct.per_joint(k_, 1.0, lo=0, lo_open=True)
    c["svf_wn"] = ct.per_joint("svf_wn", None, lo=0, lo_open=True, allow_none=True)
    c["svf_zeta"] = ct.num("svf_zeta", 0.7, lo=0, lo_open=True)
    c["svf_disc"] = ct.str_("svf_disc", "tustin", ("tustin", "zoh"))
    c["vel_source"] = ct.str_("vel_source", "svf", ("svf", "tach"))
    c["aw"] = ct.str_("aw", "clamp", ("clamp", "backcalc", "none"))
    c["disc"] = ct.str_("disc", "tustin", ("tustin", "backward_euler"))
    c["Tt"] = ct.num("Tt", 0.1, lo=0, lo_open=True)
    c["sampled_check"] = ct.str_("sampled_check", "error", ("error", "warn", "off"))
    c["min_damping"] = ct.num("min_damping", 0.3, lo=0, hi=1)
    c["sat_u"] = ct.per_joint("sat_u", None, lo=0, lo_open=True, allow_none=True)
    c["sat_v"] = ct.per_joint("sat_v", None, lo=0, lo_open=True, allow_none=True)
    c["sat_a"] = ct.per_joint("sat_a", None, lo=0, lo_open=True, allow_none=True)
    if ct.has("gains"):
        g = ct.sub("gains", {"K_P", "T_P", "K_V", "T_V", "K_A", "T_A"})
        c["gains"] = {k_: g.per_joint(k_, lo=0) for k_ in g.data}
    if ct.has("adaptive") and "adaptive" not in schemes:
        raise ct.err("adaptive", "an [controller.adaptive] table, but no joint has scheme = 'adaptive'")
    for j, sch_j in enumerate(schemes):
        if ct.has("sat_v") and sch_j not in ("scheme2", "scheme3", "adaptive"):
            raise ct.err("sat_v", f"joint {j + 1} ({sch_j}) has no velocity reference to limit "
                                  f"(schemes 2, 3 and adaptive do)")
        if ct.has("sat_a") and sch_j != "scheme3":
            raise ct.err("sat_a", f"joint {j + 1} ({sch_j}) has no acceleration reference to limit (scheme 3 has)")
    if "adaptive" in schemes and ct.has("vel_source") and c["vel_source"] != "tach":
        raise ct.err("vel_source", "the adaptive loop feeds back the measured velocity: use 'tach'")
    if "adaptive" in schemes or ct.has("adaptive"):
        a = ct.sub("adaptive", ADAPT_KEYS)
        c["adaptive"] = {
            "model": a.int_("model", 2, 1, 3), "lam": a.num("lam", 0.98, lo=0, lo_open=True, hi=1.0),
            "sigma": a.num("sigma", 100.0, lo=0, lo_open=True), "c": a.per_joint("c", 10.0, lo=0, lo_open=True),
            "c_R1": a.num("c_R1", 0.0), "form": a.str_("form", "apriori", ("apriori", "exact")),
            "bound": a.str_("bound", "reset", ("none", "reset", "scale")),
            "trace_max": a.num("trace_max", 1e4, lo=0, lo_open=True),
            "reset_sigma": a.num("reset_sigma", 100.0, lo=0, lo_open=True),
            "dead_zone": a.num("dead_zone", 0.0, lo=0), "init": a.str_("init", "drive", ("drive", "zero")),
            "learn_amp": a.per_joint("learn_amp", 0.0, lo=0), "learn_time": a.num("learn_time", 0.0, lo=0),
            "learn_hold": a.int_("learn_hold", 1, 1, 1000), "learn_closed": a.bool_("learn_closed", False),
            "b0_range": a.num("b0_range", 10.0, lo=1.0, lo_open=True),
        }
    return c


# ----------------------------------------------------------------------------
# build and run
# ----------------------------------------------------------------------------
@dataclass
class Built:
    scenario: Scenario
    plant: ManipulatorPlant
    servos: Any
    ref: Reference
    q_d: np.ndarray
    qd_d: np.ndarray
    qdd_d: np.ndarray
    v_ff: np.ndarray
    dist: np.ndarray | None
    gains: list[Gains | None]
    b_bar: np.ndarray
    configs: list[ServoConfig]
    batch: int


def effective_inertia(s: Scenario, q_d: np.ndarray) -> np.ndarray:
    """b_ii per joint for the design: controller.inertia_average of the scenario."""
    from .joint_models import effective_inertia as eff

    mode = s.controller.get("inertia_average", "workspace")
    if mode == "start":
        return eff(s.arm, q=q_d[0])
    return eff(s.arm, average=mode, q_traj=q_d)


def drive_model(d: DriveParams, b_bar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Motor-side (k_m, T_m) of THEORY (B6.8) from v_c, keeping the viscous
    friction F_m = B_v that (B6.8) neglects (it is 36 % of k_v k_t / R_a on
    joint 3 of the Stanford arm):

        k_m = G_v k_t / (R_a B_v + k_v k_t),   T_m = R_a I / (R_a B_v + k_v k_t),
        I = J_m + b_ii / n^2.
    """
    R, kt, kv = (np.asarray(x, float) for x in (d.R_a, d.K_t, d.K_B))
    Bv, Jm, n, Gv = (np.asarray(x, float) for x in (d.B_v, d.J_m, d.gear, d.G_v))
    den = R * Bv + kv * kt
    inertia = Jm + np.asarray(b_bar, float) / n**2
    return Gv * kt / den, R * inertia / den


def _adaptive_config(s: Scenario, j: int, b_bar: np.ndarray) -> ServoConfig:
    """Adaptive velocity loop (THEORY 7) for joint j: crude initial model from the
    drive data at b_bar (motor side, T4.2.4-7), the other joints on the bus."""
    from ijc_rt.adaptive import AdaptiveConfig

    c, d = s.controller, s.drives
    a = c["adaptive"]
    pj = lambda x: float(np.broadcast_to(np.asarray(x, float), (N_JOINTS,))[j])  # noqa: E731
    gear = pj(d.gear)
    J = pj(d.J_m) + float(b_bar[j]) / gear**2
    ad = AdaptiveConfig(
        model=int(a["model"]), n_joints=N_JOINTS, joint=j, c_R1=a["c_R1"], lam=a["lam"], sigma=a["sigma"],
        form=a["form"], bound=a["bound"], trace_max=a["trace_max"], reset_sigma=a["reset_sigma"],
        dead_zone=a["dead_zone"], init=a["init"], J=J, B_v=pj(d.B_v), K_t=pj(d.K_t), K_B=pj(d.K_B),
        R_m=pj(d.R_a), n_gear=gear, learn_amp=float(a["learn_amp"][j]), learn_time=a["learn_time"],
        learn_hold=a["learn_hold"], learn_closed=a["learn_closed"], learn_seed=0xACE1 + 7 * j)
    a1, b0 = ad.crude(s.T)
    ad = ad.replace(b0_min=b0 / a["b0_range"], b0_max=b0 * a["b0_range"])
    v_sup = pj(d.v_supply) / pj(d.G_v)
    sat_u = float(c["sat_u"][j]) if c["sat_u"] is not None else v_sup
    extra: dict[str, Any] = {}
    if c["sat_v"] is not None:
        extra["sat_v"] = Limit.symmetric(float(c["sat_v"][j]) * gear)
    cfg = ServoConfig(scheme="adaptive", T=s.T, K_P=float(a["c"][j]), k_tp=1.0, vel_source="tach",
                      sat_u=Limit.symmetric(sat_u), adaptive=ad, input_max=1e7, **extra)
    try:
        cfg.validate(c["precision"])
    except IjcConfigError as exc:
        raise ScenarioError(f"controller.adaptive (joint {j + 1})", exc.value, str(exc), s.source) from None
    return cfg


def servo_configs(s: Scenario, b_bar: np.ndarray) -> tuple[list[ServoConfig], list[Gains | None]]:
    """Per-joint servo configs: gains designed from the drive model at b_bar
    (or taken from [controller.gains]); limits in motor-side units."""
    c, d = s.controller, s.drives
    gear = np.asarray(d.gear, float)
    k_m, T_m = drive_model(d, b_bar)
    cfgs, gains = [], []
    for j in range(N_JOINTS):
        scheme = c["scheme"][j]
        if scheme == "adaptive":
            cfgs.append(_adaptive_config(s, j, b_bar))
            gains.append(None)
            continue
        base = {"scheme1": "scheme1", "pi": "scheme1", "scheme2": "scheme2", "pid": "scheme2",
                "scheme3": "scheme3", "pidd2": "scheme3"}[scheme]
        wn = float(c["omega_n"][j])
        svf_wn = float(c["svf_wn"][j]) if c["svf_wn"] is not None else min(10 * wn, 0.8 * math.pi / s.T)
        drv = Drive(float(k_m[j]), float(T_m[j]))
        X_R = None
        if base == "scheme3":
            X_R = float(c["X_R"][j]) if c["X_R"] is not None else wn * wn * (1 + c["accel_gain"][j]) / drv.k_m
        g: Gains | None
        if "gains" in c:
            g = None
            kw = {k_: float(v[j]) for k_, v in c["gains"].items()}
        else:
            try:
                g = design(base, drv, wn, float(c["zeta"][j]), X_R=X_R, k_tp=float(c["k_tp"][j]),
                           k_tv=float(c["k_tv"][j]), k_ta=float(c["k_ta"][j]))
            except DesignError as exc:
                raise ScenarioError(f"controller (joint {j + 1})", {"scheme": scheme, "omega_n": wn}, str(exc),
                                    s.source) from None
            kw = {}
        v_sup = float(np.broadcast_to(np.asarray(d.v_supply, float), (N_JOINTS,))[j] /
                      np.broadcast_to(np.asarray(d.G_v, float), (N_JOINTS,))[j])
        sat_u = float(c["sat_u"][j]) if c["sat_u"] is not None else v_sup
        extra: dict[str, Any] = dict(
            T=s.T, sat_u=Limit.symmetric(sat_u),
            svf=SVFConfig(wn=svf_wn, zeta=c["svf_zeta"], disc=c["svf_disc"]),
            vel_source=c["vel_source"], aw=c["aw"], disc=c["disc"], Tt=max(c["Tt"], s.T), ff=c["ff"],
            ff_k_m=drv.k_m, ff_T_m=drv.T_m, input_max=1e7)
        if base in ("scheme2", "scheme3") and scheme.startswith("scheme") and c["sat_v"] is not None:
            extra["sat_v"] = Limit.symmetric(float(c["sat_v"][j]) * gear[j])
        if base == "scheme3" and scheme.startswith("scheme") and c["sat_a"] is not None:
            extra["sat_a"] = Limit.symmetric(float(c["sat_a"][j]) * gear[j])
        if g is not None:
            cfg = g.servo_config(**extra)
            if not scheme.startswith("scheme"):
                cfg = cfg.equivalent
        else:
            cfg = ServoConfig(scheme=scheme, k_tp=float(c["k_tp"][j]), k_tv=float(c["k_tv"][j]),
                              k_ta=float(c["k_ta"][j]), **kw, **extra)
        try:
            cfg.validate(c["precision"])
        except IjcConfigError as exc:
            raise ScenarioError(f"controller (joint {j + 1})", exc.value, str(exc), s.source) from None
        if c["sampled_check"] != "off":
            from ijc_rt.sampled import UnstableDesignError, check
            try:
                check(cfg, drv.k_m, drv.T_m, delay=s.sensors.delay, min_damping=c["min_damping"],
                      on_fail="raise" if c["sampled_check"] == "error" else "warn")
            except UnstableDesignError as exc:
                raise ScenarioError(f"controller (joint {j + 1})", {"scheme": scheme, "omega_n": wn},
                                    f"sampled-data check failed: {exc} (set controller.sampled_check = "
                                    f"'warn' to run anyway)", s.source) from None
        cfgs.append(cfg)
        gains.append(g)
    return cfgs, gains


def build(s: Scenario, batch: int = 1, servo_factory: Callable[..., Any] | None = None) -> Built:
    """Instantiate plant, servos, references and feedforward for ``batch`` copies."""
    N = s.steps
    t = np.arange(N) * s.T
    q_d, qd_d, qdd_d, jerk_d = s.trajectory.sample(t)
    gear = np.asarray(s.drives.gear, float)
    b_bar = effective_inertia(s, q_d)
    plant = ManipulatorPlant(s.arm, s.drives, batch=batch, dt_control=s.T, substep=s.substep,
                             q0=q_d[0], warn_limits=True)
    c = s.controller
    if c["type"] == "decentralized":
        cfgs, gains = servo_configs(s, b_bar)
        if any(cf.scheme == "adaptive" for cf in cfgs) and s.sensors.tach is None:
            raise ScenarioError("sensors.tach_bits", 0, "the adaptive loop feeds back measured velocity: "
                                "configure a tachometer (tach_bits > 0)", s.source)
        flat = cfgs * batch
        if servo_factory is not None:
            servos = servo_factory(flat)
        else:
            from ijc_rt.servo import ServoBank
            servos = ServoBank(flat, precision=c["precision"])
        servos.reset(np.tile(gear * q_d[0], batch))
    else:
        cfgs, gains = [], [None] * N_JOINTS
        servos = CentralizedController(c["type"], s.arm, s.drives, batch, c["Kp"], c["Kd"], c["sat_u"])

    def tile(x: np.ndarray) -> np.ndarray:
        return np.repeat((x * gear)[:, None, :], batch, axis=1)

    ref = Reference(tile(q_d), tile(qd_d), tile(qdd_d), tile(jerk_d))
    v_ff = computed_torque_voltage(s.arm, s.drives, b_bar, q_d, qd_d, qdd_d, c["computed_torque"])
    v_ff = np.repeat(v_ff[:, None, :], batch, axis=1)
    dist = None
    if s.disturbances:
        dist = np.zeros((N, batch, N_JOINTS))
        for d in s.disturbances:
            on = (t >= d["time"]) & (t < d["until"])
            dist[on, :, d["joint"]] += -d["torque"] / gear[d["joint"]]   # joint torque -> motor load
    return Built(s, plant, servos, ref, q_d, qd_d, qdd_d, v_ff, dist, gains, b_bar, cfgs, batch)


def linear_prediction(b: Built) -> np.ndarray:
    """Tracking error (steps, joints), joint side, predicted by the exact
    sampled-data LINEAR model of each joint (ijc_rt.sampled: ZOH drive
    k_m/(s(1+sT_m)), the servo's discretization, SVF, feedforward, delay) driven
    by the desired trajectory, the computed-torque voltage and the disturbance
    voltage (R_a/k_t) d of THEORY section 1 evaluated along the desired path
    (payload included once grasped).  What the plant adds on top is the
    nonlinearity the decentralized model leaves out (d evaluated on the actual
    path, configuration-dependent inertia) and quantisation."""
    from ijc_rt.sampled import sampled_loop

    from .plant import motor_side_disturbance

    s = b.scenario
    d = s.drives
    gear = np.asarray(d.gear, float)
    dist = motor_side_disturbance(s.arm, gear, b.q_d, b.qd_d, b.qdd_d, b.b_bar)
    if s.payload is not None:
        k = int(math.ceil(s.payload["time"] / s.T - 1e-9))
        loaded = stanford_cube_payload(s.arm, s.payload["mass"], s.payload["side"])
        dist[k:] = motor_side_disturbance(loaded, gear, b.q_d[k:], b.qd_d[k:], b.qdd_d[k:], b.b_bar)
    v_dist = np.asarray(d.R_a, float) / np.asarray(d.K_t, float) * dist / np.asarray(d.G_v, float)
    k_m, T_m = drive_model(d, b.b_bar)
    out = np.full(b.q_d.shape, np.nan)
    for j, cfg in enumerate(b.configs):
        loop = sampled_loop(cfg, float(k_m[j]), float(T_m[j]), delay=s.sensors.delay)
        th_d = (b.q_d[:, j] - b.q_d[0, j]) * gear[j]
        w = np.c_[th_d, v_dist[:, j], b.qd_d[:, j] * gear[j], b.qdd_d[:, j] * gear[j], b.v_ff[:, 0, j]]
        th, _ = loop.simulate(w)
        out[:, j] = (th_d - th) / gear[j]
    return out


def error_bound(b: Built, slack: float = 1.5) -> np.ndarray:
    """Upper estimate of the max tracking error per joint (joint side):
    ``slack`` x the max of the linear sampled-data prediction, plus two
    encoder counts and one tachometer LSB through the velocity gain."""
    s = b.scenario
    gear = np.asarray(s.drives.gear, float)
    pred = np.max(np.abs(linear_prediction(b)), axis=0)
    cpr = s.sensors.encoder_cpr if isinstance(s.sensors.encoder_cpr, list) else [s.sensors.encoder_cpr] * N_JOINTS
    tach = s.sensors.tach if isinstance(s.sensors.tach, list) else [s.sensors.tach] * N_JOINTS
    out = slack * pred
    for j, cfg in enumerate(b.configs):
        q = 0.0
        if cpr[j]:
            q += 4 * math.pi / cpr[j]
        if tach[j] is not None and cfg.vel_source == "tach":
            q += cfg.k_tv * tach[j].lsb / (cfg.K_P * cfg.k_tp)
        out[j] += q / gear[j]
    return out


@dataclass
class Result:
    scenario: Scenario
    built: Built
    log: RunLog
    metrics: list[dict[str, float]]
    cartesian_max_err: float | None


JOINT_UNITS = ("rad", "rad", "m")


def run(s: Scenario, batch: int = 1, progress: bool = True,
        servo_factory: Callable[..., Any] | None = None, record_theta: bool = False) -> Result:
    """Build and run ``s``; metrics are joint side (rad, rad, m) per joint."""
    b = build(s, batch, servo_factory)
    gear = np.asarray(s.drives.gear, float)
    on_tick = None
    if s.payload is not None:
        k_pay = int(math.ceil(s.payload["time"] / s.T - 1e-9))
        loaded = stanford_cube_payload(s.arm, s.payload["mass"], s.payload["side"])

        def on_tick(k: int) -> None:
            if k == k_pay:
                b.plant.set_arm(loaded)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("once", PlantLimitWarning)
            rec = None
            if record_theta and hasattr(b.servos, "adaptive_state"):
                ad = [i for i, cf in enumerate(b.configs) if cf.scheme == "adaptive"]

                def rec(k: int) -> dict[str, np.ndarray]:
                    return {f"theta_j{i + 1}": b.servos.adaptive_state(i)["theta"] for i in ad}
            log = run_loop(b.servos, b.plant, b.ref, s.T, sensors=s.sensors, v_ff=b.v_ff,
                           disturbance=b.dist, on_tick=on_tick, record_extra=rec,
                           progress=f"{s.name}" if progress else False)
    finally:
        close = getattr(b.servos, "close", None)
        if close is not None:
            close()
    err = (log.pos_d - log.pos)[:, 0, :] / gear
    metrics = []
    for j in range(N_JOINTS):
        st = log.status[:, 0, j]
        metrics.append({
            "joint": j + 1, "unit": JOINT_UNITS[j],
            "max_abs_err": float(np.max(np.abs(err[:, j]))),
            "rms_err": float(np.sqrt(np.mean(err[:, j] ** 2))),
            "final_err": float(err[-1, j]),
            "peak_voltage": float(np.max(np.abs(log.u_applied[:, 0, j]))),
            "time_in_saturation": float(((st & SAT_MASK) != 0).sum() * s.T),
            "faults": int(((st & FAULT_MASK) != 0).sum()),
        })
    cart = None
    if s.cartesian:
        p = s.arm.fkine(log.pos[:, 0, :] / gear)
        p_d = s.arm.fkine(b.q_d)
        cart = float(np.max(np.linalg.norm(p - p_d, axis=-1)))
    return Result(s, b, log, metrics, cart)


def format_metrics(r: Result) -> str:
    s = r.scenario
    c = s.controller
    head = (f"scenario {s.name!r}: {s.duration} s at T = {s.T} s, controller {c['type']}"
            + (f" {c['scheme']} ff={c['ff']} ct={c['computed_torque']}" if c["type"] == "decentralized"
               else f" ct={c['computed_torque']}"))
    lines = [head, f"{'joint':>5} {'unit':>4} {'max|e|':>11} {'rms e':>11} {'final e':>11} "
                   f"{'peak V':>8} {'t_sat[s]':>8} {'faults':>6}"]
    for m in r.metrics:
        lines.append(f"{m['joint']:>5} {m['unit']:>4} {m['max_abs_err']:>11.3e} {m['rms_err']:>11.3e} "
                     f"{m['final_err']:>11.3e} {m['peak_voltage']:>8.2f} {m['time_in_saturation']:>8.2f} "
                     f"{m['faults']:>6d}")
    if r.cartesian_max_err is not None:
        lines.append(f"gripper: max position error {r.cartesian_max_err:.3e} m")
    return "\n".join(lines)


def plot(r: Result, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log, s = r.log, r.scenario
    gear = np.asarray(s.drives.gear, float)
    err = (log.pos_d - log.pos)[:, 0, :] / gear
    sat = (log.status[:, 0, :] & SAT_MASK) != 0
    fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for j in range(N_JOINTS):
        ax[0].plot(log.t, err[:, j], label=f"joint {j + 1} [{JOINT_UNITS[j]}]")
        ax[1].plot(log.t, log.u_applied[:, 0, j], label=f"joint {j + 1}")
        ax[2].fill_between(log.t, j + 0.1, j + 0.1 + 0.8 * sat[:, j], step="post", alpha=0.6,
                           label=f"joint {j + 1}")
    ax[0].set_ylabel("tracking error (joint side)")
    ax[1].set_ylabel("applied voltage [V]")
    ax[2].set_ylabel("saturated")
    if not sat.any():
        ax[2].text(0.5, 0.5, "no limit active", transform=ax[2].transAxes, ha="center", color="grey")
    ax[2].set_yticks([0.5, 1.5, 2.5], ["j1", "j2", "j3"])
    ax[2].set_xlabel("time [s]")
    ax[0].set_title(f"{s.name}: {s.description}"[:110])
    for a in ax[:2]:
        a.legend(fontsize=8)
        a.grid(True, alpha=0.3)
    if s.payload is not None:
        for a in ax:
            a.axvline(s.payload["time"], color="grey", lw=0.6, ls="--")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
