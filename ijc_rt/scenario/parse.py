"""Scenario files (TOML) to typed :class:`~ijc_rt.scenario.model.Scenario` objects.

Every key is checked: an unknown key, a wrong type or an impossible value raises
:class:`ScenarioError` naming the table, the key, the value and why.  Per-joint values
are a scalar (all joints) or a list of one value per joint; joints are numbered from 1 in
files.  See ``firmware_sim/scenarios/*.toml`` and ``docs/scenarios.md``.
"""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from firmware_sim.rig import SensorSuite
from firmware_sim.sensors import Quantizer
from firmware_sim.stanford import ikine as stanford_ikine
from firmware_sim.stanford import stanford_arm, stanford_drives
from firmware_sim.trajectory import CartesianLine, JointAccelProfile, JointQuintic, JointTrapezoid, Trajectory

from .model import (AdaptiveSpec, Controller, Disturbance, DrivesSpec, ExplicitGains, Payload, PlantSpec,
                    Scenario, SegmentSpec, SensorsSpec, TrajectorySpec)
from . import meaning
from .reader import ScenarioError, Table, finite_number
from .schema import N_JOINTS, SCHEMES, TABLES

TOP = {t for t in TABLES if "." not in t}
PIECE_MAX = 1e6    # largest |entry| of an accel piece: [s, s, rad/s² or m/s²]
SEGMENT_KEYS = {"line": {"kind", "from", "to", "t0", "t1"}, "joint_quintic": {"kind", "to", "t0", "t1"},
                "joint_trapezoid": {"kind", "to", "t0", "t1", "blend"}, "accel": {"kind", "joint", "pieces"}}


def load(path: str | Path, variant: str | None = None) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        A TOML scenario file.
    variant : str, optional
        Name of one of the file's ``[variants.NAME]`` tables to merge over it (see
        :func:`merge_variant`); default: the file's ``scenario.variant``, else none.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Naming the key, the value and why (``key = "file"`` for a missing or malformed file).
    """
    p = Path(path)
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError("file", str(p), "no such scenario file") from None
    except IsADirectoryError:
        raise ScenarioError("file", str(p), "is a folder, not a scenario file") from None
    except UnicodeDecodeError:
        raise ScenarioError("file", str(p), "not a text (UTF-8 TOML) file") from None
    except OSError as exc:
        raise ScenarioError("file", str(p), f"cannot be read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("file", str(p), f"not valid TOML: {exc}") from None
    s = from_dict(raw, source=str(p), variant=variant)
    check_variants(raw, str(p), skip=s.variant)
    return s


def _in_table(doc: Any, dotted: str) -> bool:
    """Whether the dotted key ``a.b.c`` is written in the nested table ``doc``."""
    for part in dotted.split("."):
        if not isinstance(doc, dict) or part not in doc:
            return False
        doc = doc[part]
    return True


def check_variants(raw: dict[str, Any], source: str = "<dict>", skip: str | None = None) -> None:
    """Validate every ``[variants.NAME]`` of the document merged over it (all but ``skip``), so
    that a bad value in a variant nobody selected is refused when the file is read, not when
    someone first runs that variant.

    Raises
    ------
    ScenarioError
        The first variant that does not validate: the key is ``variants.NAME.<key>`` when the
        variant writes the offending key, else the merged key with the variant named in the reason.
    """
    vs = raw.get("variants", {})
    if not isinstance(vs, dict):
        return                                # from_dict has refused it already
    for name, over in vs.items():
        if name == skip:
            continue
        try:
            from_dict(raw, source=source, variant=name)
        except ScenarioError as exc:
            if _in_table(over, exc.key):
                raise ScenarioError(f"variants.{name}.{exc.key}", exc.value, exc.why, source) from None
            raise ScenarioError(exc.key, exc.value, f"{exc.why} (with [variants.{name}] merged)", source) from None


def deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` merged into a copy of ``base``: tables key by key (recursively), other values replaced."""
    out = dict(base)
    for k, v in over.items():
        out[k] = deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def merge_variant(raw: dict[str, Any], variant: str | None = None, source: str = "<dict>") -> dict[str, Any]:
    """The document with its ``[variants.NAME]`` table merged over it (``variants`` then holds
    only that name, empty, so that merging again changes nothing).

    A variant is a partial scenario document: its tables are merged key by key into the
    file's (recursively), any other value replaces the file's.  ``variant`` (default: the
    file's ``scenario.variant``) names it; ``None`` with no ``scenario.variant`` gives the
    file as written.

    Raises
    ------
    ScenarioError
        ``variants`` not a table of tables, or no variant of that name (the message lists them).
    """
    raw = dict(raw)
    vs = raw.pop("variants", {})
    if not isinstance(vs, dict) or not all(isinstance(t, dict) for t in vs.values()):
        raise ScenarioError("variants", vs, "must be tables [variants.NAME] of scenario keys", source)
    if variant is None:
        sc = raw.get("scenario", {})
        variant = sc.get("variant") if isinstance(sc, dict) else None
    if variant is None:
        return raw
    if variant not in vs:
        raise ScenarioError("scenario.variant", variant, f"no [variants.{variant}] table in the file (variants: "
                                                         f"{', '.join(sorted(vs)) or 'none'})", source)
    over = vs[variant]
    if "variants" in over:
        raise ScenarioError(f"variants.{variant}.variants", "{...}", "variants do not nest", source)
    merged = deep_merge(raw, over)
    merged["scenario"] = {**merged.get("scenario", {}), "variant": variant}
    merged["variants"] = {variant: {}}     # merging again is a no-op
    return merged


def variant_names(path: str | Path) -> list[str]:
    """The names of the ``[variants.NAME]`` tables of a scenario file, in file order."""
    raw = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    vs = raw.get("variants", {})
    return list(vs) if isinstance(vs, dict) else []


def from_dict(raw: dict[str, Any], source: str = "<dict>", variant: str | None = None) -> Scenario:
    """Validate an already parsed TOML document (see :func:`load`)."""
    src = source
    raw = merge_variant(raw, variant, src)
    raw.pop("variants", None)
    Table(raw, "", src, "scenario", allowed=TOP)
    sc = Table(raw.get("scenario", {}), "scenario", src)
    v = sc.read("description", "duration", "T", "substep", "variant")
    duration, T, substep = v["duration"], v["T"], v["substep"]
    k = T / substep
    if abs(k - round(k)) > 1e-9 * k or round(k) < 1:
        raise sc.err("substep", f"the control period T = {T} s must be an integer multiple of it")
    if duration < 2 * T:
        raise sc.err("duration", f"must cover at least two control periods (T = {T} s)")

    pl = Table(raw.get("plant", {}), "plant", src)
    plant = PlantSpec(**pl.read())
    if plant.type == "vsa" or "vsa" in raw:   # soft joints: the VSA bench has its own reader
        from .soft_parse import vsa_scenario
        return vsa_scenario(raw, v, plant, src, sc.get("name", Path(source).stem))
    if not (0 <= plant.stroke[0] < plant.stroke[1]):
        raise pl.err("stroke", "must be [low, high] with 0 <= low < high (m)")
    arm = stanford_arm(d2=plant.d2, inertia_ref=plant.inertia_ref, stroke=tuple(plant.stroke),
                       tool_offset=plant.tool_offset,
                       gravity=(0.0, 0.0, -9.81) if plant.gravity else (0.0, 0.0, 0.0))

    dr = Table(raw.get("drives", {}), "drives", src)
    dspec = DrivesSpec(**dr.read())
    try:
        drives = stanford_drives(
            R_a=tuple(dspec.R_a), v_supply=tuple(dspec.v_supply), G_v=tuple(dspec.G_v), L_a=tuple(dspec.L_a),
            coulomb=tuple(dspec.coulomb), control=dspec.control, G_i=tuple(dspec.G_i),
            i_max=tuple(dspec.i_max) if dr.has("i_max") else float(dspec.i_max[0]))
    except (TypeError, ValueError) as exc:
        raise ScenarioError("drives", raw.get("drives"), str(exc), src) from None

    se = Table(raw.get("sensors", {}), "sensors", src)
    sspec = SensorsSpec(**se.read())
    sensors = SensorSuite(
        encoder_cpr=[float(c) if c > 0 else None for c in sspec.encoder_cpr],  # type: ignore[misc]
        tach=[Quantizer(sspec.tach_bits, float(r)) for r in sspec.tach_range] if sspec.tach_bits else None,
        dac=[Quantizer(sspec.dac_bits, float(r)) for r in sspec.dac_range] if sspec.dac_bits else None,
        pos_noise=sspec.pos_noise, vel_noise=sspec.vel_noise, seed=sspec.seed, delay=sspec.delay)

    tspec, traj, cartesian = _trajectory(raw.get("trajectory"), arm, duration, src)
    controller = parse_controller(raw.get("controller", {}), src)
    payload = parse_payload(raw["payload"], duration, src) if "payload" in raw else None
    dists = []
    dlist = raw.get("disturbance", [])
    if not isinstance(dlist, list):
        raise ScenarioError("disturbance", dlist, "must be an array of tables [[disturbance]]", src)
    for i, d in enumerate(dlist):
        dt = Table(d, f"disturbance[{i}]", src, "disturbance")
        dv = dt.read()
        dists.append(Disturbance(**{**dv, "joint": dv["joint"] - 1}))
        if dists[-1].until <= dists[-1].time:
            raise dt.err("until", f"must be after time = {dists[-1].time} s")
    from .soft_parse import check_elastic
    check_elastic(plant, pl)
    s = Scenario(name=sc.get("name", Path(source).stem), source=src, plant=plant, controller=controller,
                 payload=payload, disturbances=dists, drive_spec=dspec, sensor_spec=sspec,
                 trajectory_spec=tspec, drives=drives, sensors=sensors, trajectory=traj, arm=arm,
                 cartesian=cartesian, **v)
    if plant.type != "vsa":           # the VSA bench is checked by its own study (soft_parse)
        meaning.check(s)
    return s


def _trajectory(raw: Any, arm: Any, duration: float, src: str) -> tuple[TrajectorySpec, Trajectory, bool]:
    if raw is None:
        raise ScenarioError("trajectory", None, "a [trajectory] table is required", src)
    tt = Table(raw, "trajectory", src)
    if tt.has("start") == tt.has("start_cartesian"):
        raise tt.err("start", "give exactly one of start (joint) or start_cartesian (gripper point)")

    def ik(p: np.ndarray, continuous: bool = True) -> np.ndarray:
        return stanford_ikine(p, arm, continuous=continuous)

    spec = TrajectorySpec(**tt.read("start" if tt.has("start") else "start_cartesian"))
    if spec.start is not None:
        q_start = spec.start
    else:
        try:
            q_start = ik(spec.start_cartesian[None, :], continuous=False)[0]
        except ValueError as exc:
            raise tt.err("start_cartesian", str(exc)) from None
    segs_raw = raw.get("segment", [])
    if not isinstance(segs_raw, list) or not segs_raw:
        raise tt.err("segment", "needs at least one [[trajectory.segment]]")
    segments: list[Any] = []
    q_prev = q_start
    cartesian = False
    t_prev = 0.0
    for i, s in enumerate(segs_raw):
        name = f"trajectory.segment[{i}]"
        kind = Table(s, name, src, "trajectory.segment").get("kind")
        st = Table(s, name, src, "trajectory.segment", allowed=SEGMENT_KEYS[kind])
        seg: Any
        if kind == "accel":
            sp = SegmentSpec(kind=kind, joint=st.get("joint"))
            pieces = s.get("pieces")
            if not isinstance(pieces, list) or not pieces:
                raise st.err("pieces", "must be a list of [t_start, t_end, acceleration]")
            if not all(isinstance(p, list) and len(p) == 3 and all(finite_number(x) and abs(x) <= PIECE_MAX for x in p)
                       for p in pieces):
                raise st.err("pieces", f"must be a list of [t_start, t_end, acceleration], each a finite number "
                                       f"of magnitude <= {PIECE_MAX:g} (s, s, rad/s² or m/s²)")
            try:
                sp.pieces = [tuple(map(float, p)) for p in pieces]  # type: ignore[misc]
                seg = JointAccelProfile(q_prev, sp.joint - 1, sp.pieces)
            except (TypeError, ValueError) as exc:
                raise st.err("pieces", str(exc)) from None
        else:
            t0, t1 = st.get("t0"), st.get("t1")
            if not t1 > t0:
                raise st.err("t1", f"must be > t0 = {t0}")
            if kind == "line":
                cartesian = True
                p_from = st.get("from") if st.has("from") else arm.fkine(q_prev[None])[0]
                p_to = st.get("to")
                sp = SegmentSpec(kind=kind, from_=p_from, to=p_to, t0=t0, t1=t1)
                try:
                    ik(p_from[None, :], continuous=False)
                    ik(np.linspace(p_from, p_to, 50))
                except ValueError as exc:
                    raise st.err("to", f"line not feasible: {exc}") from None
                if np.linalg.norm(arm.fkine(q_prev[None])[0] - p_from) > 1e-6:
                    raise st.err("from", f"line must start where the arm is at t0 "
                                         f"({np.round(arm.fkine(q_prev[None])[0], 4).tolist()})")
                seg = CartesianLine(p_from, p_to, t0, t1, ik=ik, jac=arm.jacobian, jdot_qd=arm.jacobian_dot_qd)
            elif kind == "joint_quintic":
                sp = SegmentSpec(kind=kind, to=st.get("to"), t0=t0, t1=t1)
                seg = JointQuintic(q_prev, sp.to, t0, t1)
            else:
                sp = SegmentSpec(kind=kind, to=st.get("to"), t0=t0, t1=t1, blend=st.get("blend"))
                seg = JointTrapezoid(q_prev, sp.to, t0, t1, sp.blend)
        if seg.t0 < t_prev - 1e-12:
            raise ScenarioError(f"{name}.t0", seg.t0, f"segments must not overlap (previous ends at {t_prev})", src)
        if seg.t1 > duration + 1e-12:
            raise ScenarioError(f"{name}.t1", seg.t1, f"ends after the run (duration {duration} s)", src)
        t_prev = seg.t1
        q_prev = seg.end(N_JOINTS)
        segments.append(seg)
        spec.segment.append(sp)
    return spec, Trajectory(N_JOINTS, q_start, segments, duration), cartesian


def parse_payload(raw: Any, duration: float, src: str) -> Payload:
    """The ``[payload]`` table of a scenario of ``duration`` [s] (the grasp must be inside the run).

    Public for :mod:`ijc_rt.sweep.batch`, which re-reads only the tables a sweep point changes.

    Raises
    ------
    ScenarioError
        Naming the key, the value and why, as :func:`from_dict` does.
    """
    pt = Table(raw, "payload", src)
    payload = Payload(**pt.read())
    if payload.time >= duration:
        raise pt.err("time", f"must be inside the run (duration {duration} s)")
    return payload


def parse_controller(raw: Any, src: str) -> Controller:
    """The ``[controller]`` table (with ``[controller.gains]``/``[controller.adaptive]``) of a scenario.

    Depends on no other table, so :mod:`ijc_rt.sweep.batch` re-reads only this one for points
    that differ in controller keys; :func:`from_dict` calls it for every scenario.

    Raises
    ------
    ScenarioError
        Naming the key, the value and why.
    """
    ct = Table(raw, "controller", src)
    head = ct.read("type", "target", "precision", "computed_torque")
    if head["target"] == "pil":
        if ct.has("precision") and head["precision"] != "float":
            raise ct.err("precision", "the emulated Cortex-M4F (target = 'pil') runs the float build of the "
                                      "C core: use 'float' or leave it out")
        head["precision"] = "float"
    if head["type"] != "decentralized":
        return Controller(**head, Kp=ct.get("Kp"), Kd=ct.get("Kd"), sat_u=ct.get("sat_u", 150.0))
    sch = raw.get("scheme", "scheme3")
    schemes = sch if isinstance(sch, list) else [sch] * N_JOINTS
    if len(schemes) != N_JOINTS or not all(isinstance(s, str) and s in SCHEMES for s in schemes):
        raise ct.err("scheme", f"must be one of {list(SCHEMES)} or a list of {N_JOINTS} of them")
    names = [n for n, s in ct.schema.items() if s.kind in ("num", "str", "joint")
             and n not in head and n not in ("Kp", "Kd", "omega_n")]
    c = Controller(**head, scheme=list(schemes), omega_n=ct.get("omega_n", 10.0 if ct.has("gains") else None),
                   **ct.read(*names))
    if ct.has("gains"):
        c.gains = ExplicitGains(**ct.sub("gains").read())
    if ct.has("adaptive") and "adaptive" not in schemes:
        raise ct.err("adaptive", "an [controller.adaptive] table, but no joint has scheme = 'adaptive'")
    for j, sch_j in enumerate(schemes):
        if ct.has("sat_v") and sch_j not in ("scheme2", "scheme3", "adaptive"):
            raise ct.err("sat_v", f"joint {j + 1} ({sch_j}) has no velocity reference to limit "
                                  f"(schemes 2, 3 and adaptive do)")
        if ct.has("sat_a") and sch_j != "scheme3":
            raise ct.err("sat_a", f"joint {j + 1} ({sch_j}) has no acceleration reference to limit (scheme 3 has)")
    if "adaptive" in schemes and ct.has("vel_source") and c.vel_source != "tach":
        raise ct.err("vel_source", "the adaptive loop feeds back the measured velocity: use 'tach'")
    if "adaptive" in schemes:
        c.adaptive = AdaptiveSpec(**ct.sub("adaptive").read())
    return c
