"""Elastic-joint scenarios (``plant.type = "elastic"``, issue 14): the Stanford arm with
series-elastic joints, its motors servoed by the same joint servos as the rigid arm.

Motor references (``plant.motor_reference``), per elastic joint, from the desired link path::

    link    θ_d = q_d                                   (motor-side control alone)
    static  θ_d = q_d + K⁻¹ g(q_d)
    full    θ_d = q_d + K⁻¹ (B(q_d) q̈_d + C(q_d, q̇_d) q̇_d + F_v q̇_d + g(q_d))

(static-plus-dynamic feedforward; θ̇_d, θ̈_d and the jerk of the correction term by
differences of its samples).  Tracking is measured on the LINK side (q_d − q).  With
``plant.baseline`` the rigid arm and the other two reference modes run beside, each a
batch of one, and :meth:`ElasticResult.format` prints them as one table.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from firmware_sim.elastic import ElasticJointPlant, ElasticParams
from firmware_sim.plant import PlantLimitWarning
from firmware_sim.rig import Reference, run_loop

from ..design.metrics import tracking_metrics
from .build import Built, build
from .model import Scenario
from .soft_parse import elastic_stiffness

__all__ = ["MODES", "motor_references", "run_elastic", "ElasticResult"]

MODES = ("link", "static", "full")
UNITS = ("rad", "rad", "m")


def _diff(x: np.ndarray, T: float) -> np.ndarray:
    return np.gradient(x, T, axis=0) if x.shape[0] > 2 else np.zeros_like(x)


def motor_references(arm: Any, K: np.ndarray, Fv: np.ndarray, q_d: np.ndarray, qd_d: np.ndarray,
                     qdd_d: np.ndarray, jerk_d: np.ndarray, T: float, mode: str) -> tuple[np.ndarray, ...]:
    """Gearbox-output references (θ_d, θ̇_d, θ̈_d, jerk), each (steps, n), joint side.

    K [N·m/rad | N/m] per joint, ``inf`` = rigid (reference q_d); Fv link viscous friction;
    mode one of :data:`MODES` (module docstring)."""
    if mode not in MODES:
        raise ValueError(f"motor_reference must be one of {MODES}, got {mode!r}")
    e = np.isfinite(K)
    if mode == "link":
        tau = np.zeros_like(q_d)
    elif mode == "static":
        tau = arm.gravity(q_d)
    else:
        mass, bias = arm.dynamics_terms(q_d, qd_d)
        tau = np.einsum("kij,kj->ki", mass, qdd_d) + bias + Fv * qd_d
    corr = np.where(e, tau / np.where(e, K, 1.0), 0.0)
    c1 = _diff(corr, T)
    c2 = _diff(c1, T)
    return q_d + corr, qd_d + c1, qdd_d + c2, jerk_d + _diff(c2, T)


@dataclass
class ElasticResult:
    """An elastic-arm run: the file's reference mode plus (``baseline``) the others and the rigid arm.

    ``rows``: one dict per run (``label``, link-side per-joint metrics, gripper error).
    ``logs``: label -> (t, q_d, q link, motor θ (joint side), spring torque)."""

    scenario: Scenario
    built: Built
    metrics: list[dict[str, Any]]
    cartesian_max_err: float | None
    rows: list[dict[str, Any]] = field(default_factory=list)
    logs: dict[str, tuple[np.ndarray, ...]] = field(default_factory=dict)

    def format(self) -> str:
        """The result as a text table (used by :func:`ijc_rt.scenario.format_metrics`)."""
        s = self.scenario
        head = (f"scenario {s.name!r}: {s.duration} s at T = {s.T} s, elastic joints "
                f"{[int(j) + 1 for j in np.flatnonzero(np.isfinite(elastic_stiffness(s.plant)))]}, "
                f"stiffness {elastic_stiffness(s.plant).tolist()}; link-side tracking")
        lines = [head, f"{'run':<22} " + " ".join(f"{'max|e' + str(j + 1) + '|':>11} {'rms e' + str(j + 1):>10}"
                                                 for j in range(3)) + f" {'gripper max':>12}"]
        for r in self.rows:
            cells = " ".join(f"{m['max_abs_err']:>11.3e} {m['rms_err']:>10.3e}" for m in r["joints"])
            g = r["gripper_max_err_m"]
            lines.append(f"{r['label']:<22} {cells} {g if g is None else format(g, '12.3e')}")
        for m in (self.rows[-1]["link_mode"] if self.rows else []):
            lines.append(f"joint {m['joint']} link mode: anti-resonance {m['omega_a']:.4g} rad/s, resonance "
                         f"{m['omega_r']:.4g} rad/s, motor-loop bandwidth {m['bandwidth']:.4g} rad/s "
                         f"(ratio {m['ratio']:.3g}: {m['regime']}), least damping with the spring "
                         f"{m['min_damping']:.3f}")
        return "\n".join(lines)

    def as_json(self) -> dict[str, Any]:
        """The result as a JSON-able dict (``ijc-rt run --json``)."""
        s = self.scenario
        return {"scenario": s.name, "source": s.source, "plant": "elastic", "duration_s": s.duration, "T_s": s.T,
                "stiffness": elastic_stiffness(s.plant).tolist(), "motor_reference": s.plant.motor_reference,
                "joints": self.metrics, "gripper_max_err_m": self.cartesian_max_err, "runs": self.rows}

    def plot(self, path: str) -> None:
        """Write the study's PNG to ``path`` (:mod:`ijc_rt.scenario.soft_plots`)."""
        from .soft_plots import plot_elastic
        plot_elastic(self, path)


def _one(s: Scenario, mode: str | None, progress: bool, factory: Callable[..., Any] | None
         ) -> tuple[Built, dict[str, Any], tuple[np.ndarray, ...]]:
    """One run of ``s``: rigid arm when ``mode`` is None, else elastic with that reference mode."""
    b = build(s.replace(plant=s.plant.replace(type="rigid")), 1, factory)
    assert s.drives is not None and s.trajectory is not None
    gear = np.asarray(s.drives.gear, float)
    t = np.arange(s.steps) * s.T
    q_d, qd_d, qdd_d, jerk_d = s.trajectory.sample(t)
    K = elastic_stiffness(s.plant)
    if mode is not None:
        ep = ElasticParams(stiffness=K, damping=s.plant.spring_damping)
        b.plant = ElasticJointPlant(s.arm, s.drives, ep, batch=1, dt_control=s.T, substep=s.substep, q0=q_d[0])
        refs = motor_references(s.arm, K, ep.link_viscous, q_d, qd_d, qdd_d, jerk_d, s.T, mode)
        b.ref = Reference(*(np.repeat((x * gear)[:, None, :], 1, axis=1) for x in refs))
        b.servos.reset(gear * refs[0][0])
    plant = b.plant
    link_mode = _link_mode(s, b, K) if mode is not None else []

    def rec(k: int) -> dict[str, np.ndarray]:
        out = {"q": plant.q[0].copy()}
        if mode is not None:
            out["spring"] = plant.spring_torque()[0].copy()
        return out

    label = "rigid arm" if mode is None else f"elastic, ref={mode}"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("once", PlantLimitWarning)
            log = run_loop(b.servos, plant, b.ref, s.T, sensors=s.sensors, v_ff=b.v_ff, disturbance=b.dist,
                           record_extra=rec, progress=f"{s.name} ({label})" if progress else False)
    finally:
        close = getattr(b.servos, "close", None)
        if close is not None:
            close()
    q = np.vstack((q_d[:1], log.extra["q"][:-1]))       # link position at t_k
    err = q_d - q
    metrics = tracking_metrics(err, log.u_applied[:, 0, :], log.status[:, 0, :], s.T, UNITS)
    cart = float(np.max(np.linalg.norm(s.arm.fkine(q) - s.arm.fkine(q_d), axis=-1))) if s.cartesian else None
    row = {"label": label, "motor_reference": mode, "joints": metrics, "gripper_max_err_m": cart,
           "link_mode": link_mode}
    spring = log.extra.get("spring", np.zeros((s.steps, 0)))
    return b, row, (log.t, q_d, q, log.pos[:, 0, :] / gear, spring)


def _link_mode(s: Scenario, b: Built, K: np.ndarray) -> list[dict[str, Any]]:
    """The sampled-data check with the link mode (:func:`ijc_rt.design.sampled_elastic.check_elastic`)
    of every elastic joint's motor servo, at the design inertia b̄ (warns when near)."""
    from ..design.sampled_elastic import check_elastic
    from .build import drive_model

    assert s.drives is not None
    k_m, T_m = drive_model(s.drives, b.b_bar)
    out = []
    for j in np.flatnonzero(np.isfinite(K)):
        cfg = b.configs[j] if b.configs else None
        if cfg is None or cfg.scheme == "adaptive":
            continue
        bj = float(b.b_bar[j])
        wa = float(np.sqrt(K[j] / bj))
        ratio = bj / float(s.drives.reflected_inertia[j])
        zeta_s = float(s.plant.spring_damping[j]) / (2.0 * bj * wa)
        v = check_elastic(cfg, float(k_m[j]), float(T_m[j]), wa, ratio, zeta_s,
                          delay=bool(s.sensors.delay) if s.sensors else False)
        out.append({"joint": int(j) + 1, "omega_a": v.omega_a, "omega_r": v.omega_r, "bandwidth": v.bandwidth,
                    "ratio": v.ratio, "regime": v.regime, "stable": v.stable, "min_damping": v.min_damping})
    return out


def run_elastic(s: Scenario, batch: int = 1, progress: bool = True,
                servo_factory: Callable[..., Any] | None = None) -> ElasticResult:
    """Run an elastic scenario (and, with ``plant.baseline``, the rigid arm and the other modes)."""
    if batch != 1:
        raise ValueError(f"elastic scenarios run one copy per reference mode (batch = 1), got {batch}")
    main = s.plant.motor_reference
    modes: list[str | None] = [main]
    if s.plant.baseline:
        modes = [None] + [m for m in MODES if m != main] + [main]
    res: ElasticResult | None = None
    rows, logs = [], {}
    for m in modes:
        b, row, lg = _one(s, m, progress, servo_factory)
        rows.append(row)
        logs[row["label"]] = lg
        if m == main:
            res = ElasticResult(s, b, row["joints"], row["gripper_max_err_m"])
    assert res is not None
    res.rows, res.logs = rows, logs
    return res
