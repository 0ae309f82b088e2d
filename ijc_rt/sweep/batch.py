"""One sweep task: a chunk of scenarios through the batched rig (runs on a Dask worker).

Points with the same batch signature (:meth:`ijc_rt.sweep.plan.Point.signature`) share ONE
batched run: one plant of B copies (payload masses per copy), one ServoBank holding every
copy's own servo configs, references and feedforward stacked along the batch axis -- the
same loop as :func:`ijc_rt.scenario.run`, so a copy's numbers equal a single run's.
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
import traceback
import warnings
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from firmware_sim.plant import ManipulatorPlant
from firmware_sim.rig import Reference, run_loop
from firmware_sim.stanford import stanford_cube_payload
from firmware_sim.timing import sample_count, sample_index, sample_window

from ..control.feedforward import computed_torque_voltage
from ..design.metrics import FAULT_MASK, SAT_MASK
from ..scenario import Scenario, ScenarioError, effective_inertia, from_dict, run, servo_configs
from ..scenario import meaning
from ..scenario.parse import parse_controller, parse_payload
from ..scenario.schema import N_JOINTS
from .plan import Point, apply, batchable


class Memo:
    """A process-wide cache (a Dask worker keeps it across the chunks it runs) keyed by the
    inputs of what it holds; emptied when it reaches ``size`` entries.  A raised
    :class:`ScenarioError` is cached like a value and raised again (unless ``errors=False``)."""

    def __init__(self, size: int = 4096, errors: bool = True) -> None:
        self.size, self.data, self.errors = size, {}, errors  # type: ignore[var-annotated]
        self.hits = self.misses = 0

    def get(self, key: Any, make: Any) -> Any:
        """``make()`` once per ``key``; its ScenarioError is re-raised on every later call."""
        try:
            got = self.data[key]
            self.hits += 1
        except KeyError:
            self.misses += 1
            if len(self.data) >= self.size:
                self.data.clear()
            try:
                got = make()
            except ScenarioError as exc:
                if not self.errors:
                    raise
                got = exc
            self.data[key] = got
        if isinstance(got, ScenarioError):
            raise got
        return got


#: the caches of this process: group scenarios, tables re-read per point, meaning checks (the
#: payload's apart),
#: effective inertias, servo designs (with their sampled-data checks) and feedforward voltages
MEMOS = {name: Memo() for name in ("controller", "payload", "meaning", "meaning_payload", "b_bar", "design", "ff")}
#: a group's key leaves out its first point's own controller/payload values, which may be
#: what makes that point invalid: a failed group is not cached (the next first point may pass)
MEMOS["group"] = Memo(errors=False)


#: scenarios run by each rig path in this process (``fused``, ``reference``): what the bench prints
PATHS: Counter[str] = Counter()


def clear_caches() -> None:
    """Empty every cache of this process and the path counts (tests; results never depend on them)."""
    for m in MEMOS.values():
        m.data.clear()
        m.hits = m.misses = 0
    PATHS.clear()


#: the rig path of a batched run (:func:`firmware_sim.rig.run_loop`): ``auto`` takes the fused C
#: period where the loop allows it; ``reference`` forces the numpy loop (the tests compare both)
RIG_MODE = "auto"
#: the signals :func:`metric_table` and :func:`_finish` read (the rig records nothing else)
SIGNALS = ("pos", "u_applied", "status")

_ENC = json.JSONEncoder(sort_keys=True, default=repr)


def _key(x: Any) -> str:
    """A canonical text of a TOML value (dicts sorted), the content key of the caches."""
    return _ENC.encode(x)


def where(exc: BaseException) -> str:
    """Where ``exc`` was raised: ``package/module.py:line in function`` of its innermost frame."""
    tb = traceback.extract_tb(exc.__traceback__)
    if not tb:
        return "unknown place"
    fr = tb[-1]
    p = Path(fr.filename)
    return f"{p.parent.name}/{p.name}:{fr.lineno} in {fr.name}"


def describe(exc: BaseException) -> str:
    """An error row's reason: the exception's type, its message and where it was raised."""
    return f"{type(exc).__name__}: {str(exc) or '(no message)'} (at {where(exc)})"


@dataclass
class Task:
    """What a worker needs: the chunk index, its points, the base documents, metric names
    (``spec.metrics``) and ``metrics_from`` ([s] or ``"learn_time"``)."""

    index: int
    points: list[Point]
    bases: dict[str, dict[str, Any]]
    metrics: list[str]
    metrics_from: float | str


def _row(p: Point, status: str, reason: str = "", joint: int = -1, t: float = math.nan) -> dict[str, Any]:
    return {"point": p.id, "status": status, "reason": reason, "fault_joint": joint, "fault_time": t}


@dataclass
class Group:
    """The part of a batched run that the points of one signature share: the scenario ``s0``
    parsed from the group's first point (its tables other than ``[controller]`` and
    ``[payload]`` are every point's), the sampled desired path, the cache key ``key``."""

    key: str
    s0: Scenario
    t: np.ndarray
    q_d: np.ndarray
    qd_d: np.ndarray
    qdd_d: np.ndarray
    jerk_d: np.ndarray


def point_doc(task: Task, p: Point) -> dict[str, Any]:
    """The scenario document of point ``p``: its base with every override set (what the user
    would write in one scenario file)."""
    return apply(task.bases[p.base], p.overrides)


def base_keys(task: Task) -> dict[str, str]:
    """A content hash of every base document of ``task`` (the caches key on content, not names)."""
    return {name: hashlib.sha256(_key(doc).encode()).hexdigest() for name, doc in task.bases.items()}


def group_of(task: Task, p0: Point, bkeys: dict[str, str]) -> Group:
    """The shared part of ``p0``'s group (cached per base content and fixed overrides).

    Raises
    ------
    ScenarioError
        When ``p0``'s own scenario is invalid (the caller then reads every point in full).
    """
    fixed = {k: v for k, v in p0.overrides.items() if not batchable(k)}
    key = f"{bkeys[p0.base]}:{p0.base}:{_key(sorted(fixed.items()))}"

    def make() -> Group:
        s0 = from_dict(point_doc(task, p0), source=p0.base)
        if s0.plant.type != "rigid" or s0.drives is None or s0.trajectory is None:
            return Group(key, s0, *(np.zeros(0),) * 5)
        t = np.arange(s0.steps) * s0.T
        return Group(key, s0, t, *s0.trajectory.sample(t))

    return MEMOS["group"].get(key, make)  # type: ignore[no-any-return]


def point_scenario(task: Task, g: Group, p: Point) -> Scenario:
    """Point ``p``'s scenario: equal to ``from_dict(point_doc(task, p))`` (the property
    ``tests/test_sweep_compose.py`` checks), computed by re-reading only ``[controller]`` and
    ``[payload]`` (the only tables points of one group differ in) over the group's scenario.

    Raises
    ------
    ScenarioError
        As :func:`ijc_rt.scenario.from_dict` would for that document.
    """
    return _point(task, g, p)[0]


def _table_key(g: Group, p: Point, table: str) -> str:
    """What determines ``table`` of ``p``'s document: its base (by content) and, in order, the
    overrides whose path is in that table (``apply`` sets them in order; no other changes it)."""
    ov = [(k, v) for k, v in p.overrides.items() if k == table or k.startswith(table + ".")]
    # repr of TOML values (str, int, float, bool, lists, tables) is exact: equal texts, equal values
    return f"{g.key.split(':', 1)[0]}:{p.base}:{ov!r}"


def _point(task: Task, g: Group, p: Point) -> tuple[Scenario, str]:
    """:func:`point_scenario` and the content key of the point's ``[controller]`` table.  The
    point's document is only built when one of its two tables is not in the cache yet."""
    src = g.s0.source
    doc: list[dict[str, Any]] = []

    def table(name: str) -> Any:
        if not doc:
            doc.append(point_doc(task, p))
        return doc[0].get(name)

    ck = _table_key(g, p, "controller")
    c = MEMOS["controller"].get((src, ck), lambda: parse_controller(table("controller") or {}, src))
    pk = _table_key(g, p, "payload")
    pay = MEMOS["payload"].get((src, pk, g.s0.duration),
                               lambda: None if table("payload") is None else
                               parse_payload(table("payload"), g.s0.duration, src))
    s = copy.copy(g.s0)      # = s0.replace(controller=c, payload=pay): Scenario has no __post_init__
    s.controller, s.payload = c, pay
    if s.plant.type != "vsa":
        sat = None if c.sat_u is None else tuple(np.asarray(c.sat_u, float).tolist())
        # meaning.check(s) in two parts: what the payload does not change once per group and
        # [controller.sat_u], the payload's own check once per payload (it is the last check made)
        t_q = MEMOS["meaning"].get((g.key, sat), lambda: meaning.check_unloaded(s))
        if pay is not None:
            MEMOS["meaning_payload"].get((g.key, pay.time, pay.mass), lambda: meaning.check_payload(s, *t_q))
    return s, ck


def families(metrics: list[str]) -> set[str]:
    """The metric families behind metric names (``max_err_j2`` -> ``max_err``)."""
    from .spec import METRICS
    return {m if m in METRICS else m.rpartition("_j")[0] for m in metrics}


def metric_table(s0: Scenario, scs: list[Scenario], log: Any, q_d: np.ndarray, t_from: np.ndarray,
                 want: set[str] | None = None) -> dict[str, np.ndarray]:
    """The metric families ``want`` (default: all) per batch copy (B,) or per copy and joint
    (B, J), vectorized over the batch; each copy's window is ``t >= t_from[b]``."""
    from .spec import METRICS
    want = set(METRICS) if want is None else want
    gear = np.asarray(s0.drives.gear, float)
    t = log.t
    err = (log.pos_d - log.pos) / gear                    # (steps, B, J) joint side
    m = (t[:, None] >= t_from[None, :] - 1e-12)          # (steps, B)
    out: dict[str, np.ndarray] = {}
    if want & {"max_err", "rms_err"}:
        n = np.maximum(m.sum(axis=0), 1)[:, None]
        ae = np.where(m[..., None], np.abs(err), 0.0)
        out["max_err"] = ae.max(axis=0)
        if "rms_err" in want:
            out["rms_err"] = np.sqrt((ae ** 2).sum(axis=0) / n)
    out["final_err"] = err[-1]
    if "peak_voltage" in want:
        out["peak_voltage"] = np.abs(log.u_applied).max(axis=0)
    if "sat_time" in want:
        out["sat_time"] = ((log.status & SAT_MASK) != 0).sum(axis=0) * s0.T
    if "faults" in want:
        out["faults"] = ((log.status & FAULT_MASK) != 0).sum(axis=0).astype(float)
    cart = np.full(err.shape[1], math.nan)
    if s0.cartesian and "cart_max_err" in want:
        cart = cartesian_max_err(s0.arm, log.pos, gear, q_d, m)
    out["cart_max_err"] = cart
    xr = np.full(err.shape[1:], math.nan)
    R_a = np.broadcast_to(np.asarray(s0.drives.R_a, float), (N_JOINTS,))
    K_t = np.broadcast_to(np.asarray(s0.drives.K_t, float), (N_JOINTS,))
    for d in s0.disturbances if "x_r_meas" in want else []:
        j = d.joint
        V = R_a[j] / K_t[j] * d.torque / gear[j]           # disturbance voltage (docs/theory.md §2: (R_a/k_t) d)
        k0 = sample_index(d.time, s0.T)
        before = slice(max(k0 - sample_count(0.2, s0.T), 0), k0)
        on = sample_window(d.time, d.until, s0.T)
        if len(t[before]) == 0 or len(t[on]) == 0:
            continue
        pre = err[before, :, j].mean(axis=0)
        area = s0.T * ((err[on, :, j] - pre) * gear[j]).sum(axis=0)
        with np.errstate(divide="ignore"):
            xr[:, j] = np.where(area != 0, np.abs(V) / np.abs(area), math.inf)
    out["x_r_meas"] = xr
    out["err_trace"] = err.transpose(1, 2, 0)             # (B, J, steps): every sample, from t = 0
    return out


#: poses per block of :func:`cartesian_max_err_all` (its temporaries stay in the CPU caches)
POSE_BLOCK = 8192


def cartesian_max_err_all(arm: Any, pos: np.ndarray, gear: np.ndarray, q_d: np.ndarray,
                          m: np.ndarray) -> np.ndarray:
    """Largest gripper position error [m] of each batch copy over the samples where ``m``
    (steps, B) holds (0 where it never does): ``|fkine(pos / gear) - fkine(q_d)|`` with ``pos``
    the motor-side positions (steps, B, 3), ``q_d`` the desired joint path (steps, 3); every pose
    evaluated, in blocks of whole samples (each pose, norm and maximum is the same operation as
    over the whole array at once: the same bits)."""
    n, B = pos.shape[:2]
    p_d = arm.fkine(q_d)                                   # (steps, 3)
    step = max(1, POSE_BLOCK // max(B, 1))
    out = np.zeros(B)
    for i in range(0, n, step):
        p = arm.fkine(pos[i:i + step] / gear)              # (block, B, 3)
        e = np.where(m[i:i + step], np.linalg.norm(p - p_d[i:i + step, None, :], axis=-1), 0.0)
        np.maximum(out, e.max(axis=0), out=out)
    return out


def reach_bound(arm: Any, q_abs: np.ndarray) -> float:
    """An upper bound [m] of the distance from the tool point to any joint axis, for every
    configuration whose joint ``i`` stays within ``|q_i| <= q_abs[i]``: the sum over links of
    ``|a| + |d|`` (a prismatic ``d`` at its largest) plus the tool offset."""
    r = float(np.linalg.norm(arm.tool))
    for i, lk in enumerate(arm.links):
        r += abs(lk.a) + abs(lk.d) + (float(q_abs[i]) if lk.joint == "P" else 0.0)
    return r


def cartesian_max_err(arm: Any, pos: np.ndarray, gear: np.ndarray, q_d: np.ndarray, m: np.ndarray) -> np.ndarray:
    """:func:`cartesian_max_err_all`, bit for bit, with ``fkine`` evaluated only at the samples
    that can hold each copy's maximum.

    With ``dq = q - q_d`` the tracking error, the linearised error ``|J(q_d) dq|`` differs from
    the true ``|p(q) - p(q_d)|`` by at most ``H |dq|_1^2 / 2`` (Taylor along the segment), where
    ``H = max(R, 1)`` bounds every second derivative of the tool point of a DH chain
    (``z_i x (z_j x (p - o_k))`` for two revolute joints, ``z_i x z_j`` with a prismatic one, 0
    for two prismatic ones; ``R`` = :func:`reach_bound`), plus rounding (``1e-12 (1 + R)(1 + |dq|_1)``:
    over a hundred times the few-ulp errors of either evaluation).  A sample whose upper bound is
    below another sample's lower bound cannot hold the maximum; the others (one or a few per copy)
    are evaluated exactly, pose by pose as in the whole-array call.  Non-finite positions: every
    pose evaluated."""
    q = pos / gear                                         # the same division as the whole-array call
    if not np.all(np.isfinite(q)):
        return cartesian_max_err_all(arm, pos, gear, q_d, m)
    B = pos.shape[1]
    dq = q - q_d[:, None, :]
    J = arm.jacobian(q_d)                                  # (steps, 3, n)
    lin = np.linalg.norm(np.matmul(dq, J.transpose(0, 2, 1)), axis=-1)        # |J(q_d) dq| (steps, B)
    l1 = np.abs(dq).sum(axis=-1)
    R = reach_bound(arm, np.maximum(np.abs(q).max(axis=(0, 1)), np.abs(q_d).max(axis=0)))
    slack = 0.5 * max(R, 1.0) * l1 ** 2 + 1e-12 * (1.0 + R) * (1.0 + l1)
    lo = np.where(m, lin - slack, -np.inf).max(axis=0)     # (B,) no copy's maximum is below this
    t_i, b_i = np.nonzero(m & (lin + slack >= lo[None, :]))
    out = np.zeros(B)
    if t_i.size:
        p_d = arm.fkine(q_d)
        e = np.linalg.norm(arm.fkine(q[t_i, b_i]) - p_d[t_i], axis=-1)
        np.maximum.at(out, b_i, e)
    return out


def _finish(task: Task, pts: list[Point], mt: dict[str, np.ndarray], status: np.ndarray,
            t: np.ndarray) -> list[dict[str, Any]]:
    """The rows of a batched run: status and fault of each copy, then its metric values (Python
    floats, or lists of them for the traces), in the order of ``task.metrics``."""
    cols: dict[str, list[Any]] = {}                        # column -> value per copy (tolist: exact floats)
    for name in task.metrics:
        if name in mt:
            v = np.asarray(mt[name], float)
            if v.ndim > 1:                                 # per joint: (B, J) or (B, J, steps)
                cols.update({f"{name}_j{i + 1}": v[:, i].tolist() for i in range(v.shape[1])})
            else:
                cols[name] = v.tolist()
        else:
            fam, _, jj = name.rpartition("_j")
            cols[name] = np.asarray(mt[fam], float)[:, int(jj) - 1].tolist()
    fault = (status & FAULT_MASK) != 0                     # (steps, B, J)
    hit = fault.any(axis=(0, 2))
    rows = []
    for b, p in enumerate(pts):
        if hit[b]:
            f = fault[:, b, :]
            k = np.argmax(f.any(axis=1))
            j = int(np.argmax(f[k]))
            r = _row(p, "faulted", f"fault bit on joint {j + 1} at t = {t[k]:.4g} s", j + 1, float(t[k]))
        else:
            r = _row(p, "ok")
        for name, col in cols.items():
            r[name] = col[b]
        rows.append(r)
    return rows


def _t_from(task: Task, s: Scenario) -> float:
    if task.metrics_from == "learn_time":
        a = s.controller.adaptive
        return float(a.learn_time) if a is not None and "adaptive" in s.controller.scheme else 0.0
    return float(task.metrics_from)


def _invalid(p: Point, exc: ScenarioError) -> dict[str, Any]:
    return _row(p, "error", f"invalid scenario: {exc} (ScenarioError, reading the point's scenario)")


def run_group(task: Task, pts: list[Point], bkeys: dict[str, str] | None = None) -> list[dict[str, Any]]:
    """One batched run of points sharing a signature (see the module docstring)."""
    bkeys = bkeys if bkeys is not None else base_keys(task)
    rows: list[dict[str, Any]] = []
    scs: list[tuple[Point, Scenario]] = []
    ckeys: dict[int, str] = {}
    try:
        g = group_of(task, pts[0], bkeys)
    except ScenarioError:              # the first point is invalid: read every point in full
        g = None
        for p in pts:
            try:
                s_full = from_dict(point_doc(task, p), source=p.base)
            except ScenarioError as exc:
                rows.append(_invalid(p, exc))
                continue
            if g is None:
                g = group_of(task, p, bkeys)
            scs.append((p, s_full))
            ckeys[p.id] = _key(point_doc(task, p).get("controller", {}))
        if g is None:
            return rows
    else:
        for p in pts:
            try:
                s_p, ckeys[p.id] = _point(task, g, p)
                scs.append((p, s_p))
            except ScenarioError as exc:
                rows.append(_invalid(p, exc))
    if not scs:
        return rows
    s0 = g.s0
    c0 = s0.controller
    if s0.plant.type != "rigid":
        return rows + [_row(p, "error", f"plant.type = {s0.plant.type!r}: sweeps run rigid-arm scenarios only "
                                        f"(at sweep/batch.py in run_group)") for p, _ in scs]
    if c0.target != "host":
        return rows + [_row(p, "error", "controller.target = 'pil' is not run by sweeps (host only)")
                       for p, _ in scs]
    if c0.type != "decentralized":                         # centralized laws: one run each
        for p, s in scs:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = run(s, progress=False)
            mt = metric_table(s, [s], res.log, res.built.q_d, np.array([_t_from(task, s)]), families(task.metrics))
            rows += _finish(task, [p], mt, res.log.status, res.log.t)
        return rows
    assert s0.drives is not None and s0.trajectory is not None and s0.sensors is not None
    N = s0.steps
    t, q_d, qd_d, qdd_d, jerk_d = g.t, g.q_d, g.qd_d, g.qdd_d, g.jerk_d
    gear = np.asarray(s0.drives.gear, float)
    ok: list[tuple[Point, Scenario]] = []
    cfgs: list[Any] = []
    ffs: list[np.ndarray] = []
    for p, s in scs:
        c = s.controller
        kb = (g.key, c.inertia_average, c.design_inertia_scale.tobytes())
        b_bar = MEMOS["b_bar"].get(kb, lambda: effective_inertia(s, q_d))
        kc = (g.key, ckeys[p.id], b_bar.tobytes())
        try:
            got = MEMOS["design"].get(kc, lambda: servo_configs(s, b_bar)[0])
            if any(cf.scheme == "adaptive" for cf in got) and s.sensors.tach is None:
                raise ScenarioError("sensors.tach_bits", 0, "the adaptive loop needs a tachometer")
        except ScenarioError as exc:
            rows.append(_row(p, "refused", f"design check: [{exc.key}] {exc.why}"))
            continue
        kf = (g.key, b_bar.tobytes(), c.computed_torque)
        ffs.append(MEMOS["ff"].get(kf, lambda: computed_torque_voltage(s.arm, s.drives, b_bar, q_d, qd_d, qdd_d,
                                                                       c.computed_torque)))
        ok.append((p, s))
        cfgs += got
    if not ok:
        return rows
    from ..core.servo import ServoBank
    from ..scenario.coordinates import in_coordinates

    B = len(ok)
    plant = ManipulatorPlant(s0.arm, s0.drives, batch=B, dt_control=s0.T, substep=s0.substep, q0=q_d[0],
                             warn_limits=False)
    servos = in_coordinates([s for _, s in ok], ServoBank(cfgs, precision=c0.precision), gear)
    servos.reset(np.tile(gear * q_d[0], B))

    def tile(x: np.ndarray) -> np.ndarray:
        # every copy follows the same path: a read-only view with batch stride 0 (as scenario.build)
        return np.broadcast_to((x * gear)[:, None, :], (N, B, N_JOINTS))

    ref = Reference(tile(q_d), tile(qd_d), tile(qdd_d), tile(jerk_d))
    # copies designed at one inertia share one feedforward (the memo returns the same array)
    v_ff = (np.broadcast_to(ffs[0][:, None, :], (N, B, N_JOINTS)) if all(f is ffs[0] for f in ffs)
            else np.stack(ffs, axis=1))
    dist = None
    if s0.disturbances:
        dist = np.zeros((N, B, N_JOINTS))
        for d in s0.disturbances:
            on = sample_window(d.time, d.until, s0.T)           # integer sample indices
            dist[on, :, d.joint] += -d.torque / gear[d.joint]
    arms: list[tuple[int, Any]] = []
    if s0.payload is not None:     # the grasp: the loaded arm (each copy its own mass) from period k_pay on
        masses = np.array([s.payload.mass for _, s in ok])
        arms.append((sample_index(s0.payload.time, s0.T),
                     stanford_cube_payload(s0.arm, masses if B > 1 else masses[0], s0.payload.side)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log = run_loop(servos, plant, ref, s0.T, sensors=s0.sensors, v_ff=v_ff, disturbance=dist,
                       arms=arms, progress=False, mode=RIG_MODE, signals=SIGNALS)
    PATHS[log.path] += B
    t_from = np.array([_t_from(task, s) for _, s in ok])
    mt = metric_table(s0, [s for _, s in ok], log, q_d, t_from, families(task.metrics))
    return rows + _finish(task, [p for p, _ in ok], mt, log.status, log.t)


def run_chunk(task: Task) -> list[dict[str, Any]]:
    """Run a chunk: one batched run per signature group; a group that raises becomes error
    rows carrying the exception's type, message and where it was raised (:func:`describe`),
    the other groups still run.  Rows are ordered by point id."""
    groups: dict[str, list[Point]] = {}
    for p in task.points:
        groups.setdefault(p.signature(), []).append(p)
    bkeys = base_keys(task)
    rows: list[dict[str, Any]] = []
    for pts in groups.values():
        try:
            rows += run_group(task, pts, bkeys)
        except Exception as exc:  # noqa: BLE001 - recorded per row, the sweep goes on
            rows += [_row(p, "error", describe(exc)) for p in pts]
    return sorted(rows, key=lambda r: r["point"])
