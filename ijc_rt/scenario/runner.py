"""Running a scenario: build, step the rig loop, metrics."""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from firmware_sim.plant import PlantLimitWarning
from firmware_sim.rig import LogBuffers, RunLog, run_loop
from firmware_sim.stanford import stanford_cube_payload

from ..design.metrics import tracking_metrics
from .build import Built, build, payload_tick
from .model import Scenario
from .progress import RunProgress
from .resources import check_memory

JOINT_UNITS = ("rad", "rad", "m")
#: control periods (times the batch) from which the progress line is drawn from the first phase on
LONG_RUN_STEPS = 100_000


@dataclass
class Result:
    """A finished run.

    Attributes
    ----------
    scenario, built, log : what ran and its recorded signals
    metrics : per-joint :func:`ijc_rt.design.metrics.tracking_metrics` of batch copy 0, joint side
    cartesian_max_err : max gripper position error [m] when the path is Cartesian, else None
    """

    scenario: Scenario
    built: Built
    log: RunLog
    metrics: list[dict[str, Any]]
    cartesian_max_err: float | None


def run(s: Scenario, batch: int = 1, progress: bool = True,
        servo_factory: Callable[..., Any] | None = None, record_theta: bool = False,
        max_memory: float | None = None, mode: str = "auto", signals: Sequence[str] | None = None,
        buffers: LogBuffers | None = None) -> Result:
    """Build and run ``s``.

    Parameters
    ----------
    s : Scenario
    batch : int
        Copies run side by side (metrics are of copy 0).
    progress : bool
        Show one progress line on stderr from the start of the build to the metrics
        (:class:`~ijc_rt.scenario.progress.RunProgress`: phase, fraction, time left).
    servo_factory : callable, optional
        See :func:`ijc_rt.scenario.build`.
    record_theta : bool
        Record the adaptive estimates as ``log.extra['theta_j<joint>']``.
    max_memory : float, optional
        Refuse the run (:class:`ScenarioError` naming ``duration``) when its recording would
        exceed this many bytes; default half of MemAvailable (:mod:`.resources`).
    mode : {'auto', 'fused', 'reference'}
        The rig path (:func:`firmware_sim.rig.run_loop`): ``auto`` runs the fused C period when the
        scenario allows it (decentralized servos on the compiled rigid plant), else the numpy loop.
    signals, buffers : optional
        Record only these signals (the metrics need ``pos``, ``u_applied``, ``status``) into a
        reused :class:`firmware_sim.rig.LogBuffers` pool (see :func:`firmware_sim.rig.run_loop`).

    Returns
    -------
    Result
        Metrics are joint side (rad, rad, m) per joint.
    """
    check_memory(s.duration, s.T, batch, max_memory)
    if s.plant.type != "rigid":      # soft joints: elastic arm or VSA bench (their own runners)
        from .soft_run import run_soft
        return run_soft(s, batch, progress, servo_factory)  # type: ignore[return-value]
    if not progress:
        return _run_rigid(s, batch, servo_factory, record_theta, None, mode, signals, buffers)
    # a run this long takes seconds whatever the machine: its line starts at once, before the path
    with RunProgress(s.name, min_time=0.0 if s.steps * batch >= LONG_RUN_STEPS else 0.5) as bar:
        return _run_rigid(s, batch, servo_factory, record_theta, bar, mode, signals, buffers)


def _run_rigid(s: Scenario, batch: int, servo_factory: Callable[..., Any] | None, record_theta: bool,
               bar: RunProgress | None, mode: str, signals: Sequence[str] | None,
               buffers: LogBuffers | None) -> Result:
    b = build(s, batch, servo_factory, progress=bar)
    assert s.drives is not None
    gear = np.asarray(s.drives.gear, float)
    if signals is not None:          # what the metrics below read
        signals = sorted(({signals} if isinstance(signals, str) else set(signals)) | {"pos", "u_applied", "status"})
    arms: list[tuple[int, Any]] = []
    if s.payload is not None:      # the grasp: the loaded arm from period k_pay on
        arms.append((payload_tick(s), stanford_cube_payload(s.arm, s.payload.mass, s.payload.side)))

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("once", PlantLimitWarning)
            rec = None
            if record_theta and hasattr(b.servos, "adaptive_state"):
                ad = [i for i, cf in enumerate(b.configs) if cf.scheme == "adaptive"]

                def rec(k: int) -> dict[str, np.ndarray]:
                    return {f"theta_j{i + 1}": b.servos.adaptive_state(i)["theta"] for i in ad}
            if bar is not None:
                bar.phase("running", s.steps)
            log = run_loop(b.servos, b.plant, b.ref, s.T, sensors=s.sensors, v_ff=b.v_ff,
                           disturbance=b.dist, arms=arms, record_extra=rec,
                           progress=bar if bar is not None else False, mode=mode, signals=signals,
                           buffers=buffers)
    finally:
        close = getattr(b.servos, "close", None)
        if close is not None:
            close()
    if bar is not None:
        bar.phase("metrics")
    err = (log.pos_d - log.pos)[:, 0, :] / gear
    metrics = tracking_metrics(err, log.u_applied[:, 0, :], log.status[:, 0, :], s.T, JOINT_UNITS)
    cart = None
    if s.cartesian:
        p = s.arm.fkine(log.pos[:, 0, :] / gear)
        p_d = s.arm.fkine(b.q_d)
        cart = float(np.max(np.linalg.norm(p - p_d, axis=-1)))
    return Result(s, b, log, metrics, cart)
