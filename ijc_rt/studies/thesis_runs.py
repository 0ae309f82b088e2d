"""Running the thesis experiments (chapter 5) exactly as the shipped files describe them.

Every run is a shipped file ``firmware_sim/scenarios/thesis_*.toml`` with one of its
``[variants.NAME]`` (``fixed``, ``control1/2/3``, ``control1_runA/B``) merged over it,
plus -- for the sensitivity studies only -- an explicit override document merged the
same way (its keys are printed in the report).  Fig. 5.10's runs A/B as the thesis words
them (θ̂(0) of joint 3 perturbed from the vector control 1 has learned) are
:func:`run_learned`.  Nothing about the controllers lives here.
"""
from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from firmware_sim.timing import sample_index

from .. import scenario as S
from ..design.metrics import LEARN_FRACTION, RECOVERY_BAND
from ..design.metrics import learning_time as _learning_time
from ..design.metrics import recovery_time as _recovery_time

FILES = {"5.2": "thesis_5_2.toml", "5.3": "thesis_5_3.toml", "5.4.1": "thesis_5_4_1.toml",
         "5.4.2": "thesis_5_4_2.toml"}
CONTROLS = ("fixed", "control1", "control2", "control3")
LABELS = {"fixed": "fixed scheme 3", "control1": "control 1", "control2": "control 2", "control3": "control 3",
          "control1_runA": "control 1 run A (inertia x 1.2)", "control1_runB": "control 1 run B (inertia x 4)",
          "learned_A": "control 1 run A (learned θ̂, b̂0 / 1.2)",
          "learned_B": "control 1 run B (learned θ̂, b̂0 / 4)"}
#: Fig. 5.10 as the thesis words it: θ̂(0) of joint 3 is the vector control 1 has learned in 5.4.1
#: (at the end of its run), with b̂0 divided by these factors (the inertia error of the file's
#: ``control1_runA/B``, which perturb the crude inertia instead: a different experiment)
LEARNED_PERTURBATION = {"learned_A": 1.2, "learned_B": 4.0}


def scenario(exp: str, variant: str, override: dict[str, Any] | None = None) -> S.Scenario:
    """The scenario of experiment ``exp`` with ``variant`` and an optional override document."""
    path = S.SCENARIO_DIR / FILES[exp]
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    vs = raw.get("variants", {})
    if variant not in vs:
        raise S.ScenarioError("scenario.variant", variant, f"no such variant (variants: {', '.join(vs)})", str(path))
    over = dict(override or {})
    adaptive = vs[variant].get("controller", {}).get("scheme") == "adaptive"
    if not adaptive and "controller" in over:     # adaptive settings do not apply to the fixed gains
        ctl = {k: v for k, v in over["controller"].items() if k != "adaptive"}
        over = {**over, "controller": ctl} if ctl else {k: v for k, v in over.items() if k != "controller"}
    raw["variants"] = {variant: S.deep_merge(vs[variant], over)}
    return S.from_dict(raw, source=str(path), variant=variant)


#: structural alternatives on the coupling signals the adaptive models 1/3 read (the shared bus), which
#: no scenario key reaches: ``delay`` gives every bus column one sample late, ``noise`` adds seeded
#: Gaussian noise of one sensor quantum rms (encoder 2π/4096 rad, tachometer 2·1000/2^14 rad/s)
BUS_ALTERNATIVES = {"delay": "bus signals one sample late", "noise": "bus signals + 1 quantum rms noise"}


def _bus_factory(mode: str, precision: str) -> Any:
    from ..core.constants import MAX_JOINTS
    from ..core.servo import BUS_POS, BUS_VEL, ServoBank

    cols = np.r_[BUS_POS:BUS_POS + MAX_JOINTS, BUS_VEL:BUS_VEL + MAX_JOINTS]
    q = np.r_[np.full(MAX_JOINTS, 2 * np.pi / 4096), np.full(MAX_JOINTS, 2 * 1000.0 / 2 ** 14)]

    class _Bus(ServoBank):
        def reset(self, pos0: Any = 0.0) -> None:
            super().reset(pos0)
            self._prev: np.ndarray | None = None
            self._rng = np.random.default_rng(20)

        def step(self, inputs: Any = None) -> Any:
            a = self.inputs if inputs is None else np.array(inputs, float, copy=True)   # the rig fills in place
            now = a[:, cols].copy()
            if mode == "delay":
                a[:, cols] = now if self._prev is None else self._prev
                self._prev = now
            else:
                a[:, cols] = now + q * self._rng.standard_normal(now.shape)
            return super().step(None if inputs is None else a)

    return lambda cfgs: _Bus(cfgs, precision=precision)


@lru_cache(maxsize=256)
def _run(exp: str, variant: str, frozen: str, bus: str | None = None) -> Any:
    s = scenario(exp, variant, json.loads(frozen))
    factory = _bus_factory(bus, s.controller.precision) if bus else None
    return S.run(s, progress=False, record_theta=s.controller.adaptive is not None, servo_factory=factory)


def run(exp: str, variant: str, override: dict[str, Any] | None = None, bus: str | None = None) -> Any:
    """Run (cached per process) experiment ``exp`` with ``variant``, an override document and optionally
    a bus alternative (:data:`BUS_ALTERNATIVES`)."""
    if bus is not None and bus not in BUS_ALTERNATIVES:
        raise ValueError(f"bus = {bus!r}: one of {', '.join(BUS_ALTERNATIVES)}")
    return _run(exp, variant, json.dumps(override or {}, sort_keys=True), bus)


@dataclass
class Errors:
    """Joint-side position errors of one run: ``t`` [s], ``e`` (n, 3) [rad, rad, m], period ``T`` [s].

    Windows are integer sample indices (:func:`firmware_sim.timing.sample_index`): ``[t0, t1]``
    is samples ``k(t0) .. k(t1)`` inclusive, never a comparison of float times."""

    t: np.ndarray
    e: np.ndarray
    T: float

    def k(self, t: float) -> int:
        """Sample index of time ``t`` [s] (clipped to the run)."""
        return min(sample_index(t, self.T), len(self.t) - 1) if math.isfinite(t) else len(self.t) - 1

    def max(self, joint: int, t0: float, t1: float = np.inf) -> float:
        """max |e| of ``joint`` (from 1) on t0 <= t <= t1 (samples k(t0)..k(t1))."""
        return float(np.max(np.abs(self.e[self.k(t0):self.k(t1) + 1, joint - 1])))

    def at(self, joint: int, t: float) -> float:
        """|e| of ``joint`` at sample k(t)."""
        return float(abs(self.e[self.k(t), joint - 1]))

    def learning_time(self, joint: int, t0: float, t1: float, fraction: float = LEARN_FRACTION) -> float:
        """Learning time [s] of ``joint`` on the window [t0, t1) (:func:`ijc_rt.design.metrics.learning_time`)."""
        return float(_learning_time(self.e[:, joint - 1], self.T, self.k(t0), self.k(t1), fraction))

    def recovery(self, joint: int, t_event: float, t_peak: float, t_end: float,
                 band: float = RECOVERY_BAND) -> tuple[float, float]:
        """(recovery time [s], droop [joint unit]) of ``joint`` after the event at ``t_event``
        (:func:`ijc_rt.design.metrics.recovery_time`)."""
        rec, pk = _recovery_time(self.e[:, joint - 1], self.T, self.k(t_event), self.k(t_peak), self.k(t_end), band)
        return float(rec), float(pk)


def errors(r: Any) -> Errors:
    """The joint-side position errors (desired minus actual) of a run."""
    g = np.asarray(r.scenario.drives.gear, float)
    return Errors(np.asarray(r.log.t, float), (r.log.pos_d - r.log.pos)[:, 0, :] / g, float(r.scenario.T))


def gripper_max(r: Any, t0: float = 0.0) -> float:
    """Max gripper-point error [m] from sample k(t0) on."""
    k0 = sample_index(t0, float(r.scenario.T))
    g = np.asarray(r.scenario.drives.gear, float)
    arm = r.scenario.arm
    p = arm.fkine(r.log.pos[k0:, 0, :] / g)
    return float(np.max(np.linalg.norm(p - arm.fkine(r.built.q_d[k0:]), axis=-1)))


@lru_cache(maxsize=64)
def _run_learned(name: str, frozen: str) -> Any:
    from ..core.servo import ServoBank

    override = json.loads(frozen)
    learned = run("5.4.1", "control1", override or None).log.extra["theta_j3"][-1].copy()
    theta0 = learned.copy()
    theta0[0] = learned[0] / LEARNED_PERTURBATION[name]
    s = scenario("5.4.1", "control1", override)

    class _FromLearned(ServoBank):
        def reset(self, pos0: Any = 0.0) -> None:
            super().reset(pos0)
            st = self.adaptive_state(2)                 # joint 3 of the single scenario
            theta0[0] = min(max(theta0[0], st["b0_min"]), st["b0_max"])   # b̂0 kept in its interval
            self.set_adaptive_theta(2, theta0)

    def factory(cfgs: Any) -> ServoBank:
        return _FromLearned(cfgs, precision=s.controller.precision)

    r = S.run(s, progress=False, record_theta=True, servo_factory=factory)
    r.log.extra["theta0_j3"] = theta0
    return r


def run_learned(name: str, override: dict[str, Any] | None = None) -> Any:
    """Fig. 5.10 run ``learned_A`` / ``learned_B`` of 5.4.1 (cached per process): control 1
    whose joint-3 estimate starts from the vector control 1 learned by the end of its own run,
    b̂0 divided by :data:`LEARNED_PERTURBATION` (the other entries as learned) and clipped to
    the b̂0 interval of the run (``log.extra['theta0_j3']`` is the vector it started from)."""
    if name not in LEARNED_PERTURBATION:
        raise ValueError(f"run {name!r}: one of {', '.join(LEARNED_PERTURBATION)}")
    return _run_learned(name, json.dumps(override or {}, sort_keys=True))


def faults(r: Any) -> int:
    """Fault count summed over the joints."""
    return int(sum(m["faults"] for m in r.metrics))
