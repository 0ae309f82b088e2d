"""One sweep task: a chunk of scenarios through the batched rig (runs on a Dask worker).

Points with the same batch signature (:meth:`ijc_rt.sweep.plan.Point.signature`) share ONE
batched run: one plant of B copies (payload masses per copy), one ServoBank holding every
copy's own servo configs, references and feedforward stacked along the batch axis -- the
same loop as :func:`ijc_rt.scenario.run`, so a copy's numbers equal a single run's.
"""
from __future__ import annotations

import math
import pickle
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from firmware_sim.plant import ManipulatorPlant
from firmware_sim.rig import Reference, run_loop
from firmware_sim.stanford import stanford_cube_payload
from firmware_sim.timing import sample_count, sample_index, sample_window

from ..control.feedforward import computed_torque_voltage
from ..design.metrics import FAULT_MASK, SAT_MASK
from ..scenario import Scenario, ScenarioError, effective_inertia, from_dict, run, servo_configs
from ..scenario.model import Payload
from ..scenario.parse import _controller
from ..scenario.reader import Table
from ..scenario.schema import N_JOINTS
from .plan import Point, apply, batchable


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


def _scenario(p: Point, raw0: dict[str, Any], s0: Scenario) -> Scenario:
    """The group's parsed scenario with ``p``'s batchable overrides (controller, payload mass)."""
    ov = {k: v for k, v in p.overrides.items() if batchable(k)}
    if not ov:
        return s0
    raw = apply(raw0, ov)
    src = s0.source
    c = _controller(raw.get("controller", {}), src)
    pay = s0.payload
    if "payload" in raw:
        pay = Payload(**Table(raw["payload"], "payload", src).read())
    return s0.replace(controller=c, payload=pay)


def metric_table(s0: Scenario, scs: list[Scenario], log: Any, q_d: np.ndarray, t_from: np.ndarray) -> dict[str, np.ndarray]:
    """Every metric family per batch copy (B,) or per copy and joint (B, J), vectorized over
    the batch; each copy's window is ``t >= t_from[b]``."""
    gear = np.asarray(s0.drives.gear, float)
    t = log.t
    err = (log.pos_d - log.pos) / gear                    # (steps, B, J) joint side
    m = (t[:, None] >= t_from[None, :] - 1e-12)          # (steps, B)
    n = np.maximum(m.sum(axis=0), 1)[:, None]
    ae = np.where(m[..., None], np.abs(err), 0.0)
    out: dict[str, np.ndarray] = {
        "max_err": ae.max(axis=0), "rms_err": np.sqrt((ae ** 2).sum(axis=0) / n), "final_err": err[-1],
        "peak_voltage": np.abs(log.u_applied).max(axis=0),
        "sat_time": ((log.status & SAT_MASK) != 0).sum(axis=0) * s0.T,
        "faults": ((log.status & FAULT_MASK) != 0).sum(axis=0).astype(float)}
    cart = np.full(err.shape[1], math.nan)
    if s0.cartesian:
        p = s0.arm.fkine(log.pos / gear)                   # (steps, B, 3)
        p_d = s0.arm.fkine(q_d)[:, None, :]
        cart = np.where(m, np.linalg.norm(p - p_d, axis=-1), 0.0).max(axis=0)
    out["cart_max_err"] = cart
    xr = np.full(err.shape[1:], math.nan)
    R_a = np.broadcast_to(np.asarray(s0.drives.R_a, float), (N_JOINTS,))
    K_t = np.broadcast_to(np.asarray(s0.drives.K_t, float), (N_JOINTS,))
    for d in s0.disturbances:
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


def _finish(task: Task, pts: list[Point], mt: dict[str, np.ndarray], status: np.ndarray,
            t: np.ndarray) -> list[dict[str, Any]]:
    rows = []
    fault = (status & FAULT_MASK) != 0                     # (steps, B, J)
    for b, p in enumerate(pts):
        f = fault[:, b, :]
        if f.any():
            k = np.argmax(f.any(axis=1))
            j = int(np.argmax(f[k]))
            r = _row(p, "faulted", f"fault bit on joint {j + 1} at t = {t[k]:.4g} s", j + 1, float(t[k]))
        else:
            r = _row(p, "ok")
        for name in task.metrics:
            fam, _, jj = name.rpartition("_j")
            if name in mt:
                v = mt[name][b]
                if np.ndim(v):
                    r.update({f"{name}_j{i + 1}": _value(x) for i, x in enumerate(v)})
                else:
                    r[name] = float(v)
            else:
                r[name] = _value(mt[fam][b, int(jj) - 1])
        rows.append(r)
    return rows


def _value(x: Any) -> float | list[float]:
    """A metric value of one row: a float, or a list of floats (``err_trace``)."""
    return [float(y) for y in x] if np.ndim(x) else float(x)


def _t_from(task: Task, s: Scenario) -> float:
    if task.metrics_from == "learn_time":
        a = s.controller.adaptive
        return float(a.learn_time) if a is not None and "adaptive" in s.controller.scheme else 0.0
    return float(task.metrics_from)


def run_group(task: Task, pts: list[Point]) -> list[dict[str, Any]]:
    """One batched run of points sharing a signature (see the module docstring)."""
    p0 = pts[0]
    raw0 = apply(task.bases[p0.base], {k: v for k, v in p0.overrides.items() if not batchable(k)})
    try:
        s0 = from_dict(raw0, source=p0.base)
    except ScenarioError as exc:
        return [_row(p, "error", f"invalid scenario: {exc}") for p in pts]
    rows: list[dict[str, Any]] = []
    scs: list[tuple[Point, Scenario]] = []
    for p in pts:
        try:
            scs.append((p, _scenario(p, raw0, s0)))
        except ScenarioError as exc:
            rows.append(_row(p, "error", f"invalid scenario: {exc}"))
    if not scs:
        return rows
    c0 = s0.controller
    if c0.target != "host":
        return rows + [_row(p, "error", "controller.target = 'pil' is not run by sweeps (host only)")
                       for p, _ in scs]
    if c0.type != "decentralized":                         # centralized laws: one run each
        for p, s in scs:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = run(s, progress=False)
            mt = metric_table(s, [s], res.log, res.built.q_d, np.array([_t_from(task, s)]))
            rows += _finish(task, [p], mt, res.log.status, res.log.t)
        return rows
    assert s0.drives is not None and s0.trajectory is not None and s0.sensors is not None
    N = s0.steps
    t = np.arange(N) * s0.T
    q_d, qd_d, qdd_d, jerk_d = s0.trajectory.sample(t)
    gear = np.asarray(s0.drives.gear, float)
    cache_b: dict[Any, np.ndarray] = {}
    cache_cfg: dict[Any, Any] = {}
    cache_ff: dict[Any, np.ndarray] = {}
    ok: list[tuple[Point, Scenario]] = []
    cfgs: list[Any] = []
    ffs: list[np.ndarray] = []
    for p, s in scs:
        c = s.controller
        kb = (c.inertia_average, c.design_inertia_scale.tobytes())
        if kb not in cache_b:
            cache_b[kb] = effective_inertia(s, q_d)
        b_bar = cache_b[kb]
        kc = (pickle.dumps(c), b_bar.tobytes())
        try:
            if kc not in cache_cfg:
                try:
                    cache_cfg[kc] = servo_configs(s, b_bar)[0]
                except ScenarioError as exc:
                    cache_cfg[kc] = exc
            got = cache_cfg[kc]
            if isinstance(got, ScenarioError):
                raise got
            if any(cf.scheme == "adaptive" for cf in got) and s.sensors.tach is None:
                raise ScenarioError("sensors.tach_bits", 0, "the adaptive loop needs a tachometer")
        except ScenarioError as exc:
            rows.append(_row(p, "refused", f"design check: [{exc.key}] {exc.why}"))
            continue
        kf = (b_bar.tobytes(), c.computed_torque)
        if kf not in cache_ff:
            cache_ff[kf] = computed_torque_voltage(s.arm, s.drives, b_bar, q_d, qd_d, qdd_d, c.computed_torque)
        ok.append((p, s))
        cfgs += got
        ffs.append(cache_ff[kf])
    if not ok:
        return rows
    from ..core.servo import ServoBank

    B = len(ok)
    plant = ManipulatorPlant(s0.arm, s0.drives, batch=B, dt_control=s0.T, substep=s0.substep, q0=q_d[0],
                             warn_limits=False)
    servos = ServoBank(cfgs, precision=c0.precision)
    servos.reset(np.tile(gear * q_d[0], B))

    def tile(x: np.ndarray) -> np.ndarray:
        return np.repeat((x * gear)[:, None, :], B, axis=1)

    ref = Reference(tile(q_d), tile(qd_d), tile(qdd_d), tile(jerk_d))
    v_ff = np.stack(ffs, axis=1)
    dist = None
    if s0.disturbances:
        dist = np.zeros((N, B, N_JOINTS))
        for d in s0.disturbances:
            on = sample_window(d.time, d.until, s0.T)           # integer sample indices
            dist[on, :, d.joint] += -d.torque / gear[d.joint]
    on_tick = None
    if s0.payload is not None:
        k_pay = sample_index(s0.payload.time, s0.T)
        masses = np.array([s.payload.mass for _, s in ok])
        loaded = stanford_cube_payload(s0.arm, masses if B > 1 else masses[0], s0.payload.side)

        def on_tick(k: int) -> None:
            if k == k_pay:
                plant.set_arm(loaded)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log = run_loop(servos, plant, ref, s0.T, sensors=s0.sensors, v_ff=v_ff, disturbance=dist,
                       on_tick=on_tick, progress=False)
    t_from = np.array([_t_from(task, s) for _, s in ok])
    mt = metric_table(s0, [s for _, s in ok], log, q_d, t_from)
    return rows + _finish(task, [p for p, _ in ok], mt, log.status, log.t)


def run_chunk(task: Task) -> list[dict[str, Any]]:
    """Run a chunk: one batched run per signature group; a group that raises becomes error
    rows carrying the exception, the other groups still run.  Rows are ordered by point id."""
    groups: dict[str, list[Point]] = {}
    for p in task.points:
        groups.setdefault(p.signature(), []).append(p)
    rows: list[dict[str, Any]] = []
    for pts in groups.values():
        try:
            rows += run_group(task, pts)
        except Exception as exc:  # noqa: BLE001 - recorded per row, the sweep goes on
            rows += [_row(p, "error", f"{type(exc).__name__}: {exc}") for p in pts]
    return sorted(rows, key=lambda r: r["point"])
