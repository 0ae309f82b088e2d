"""Checks that a scenario whose every key is inside its domain still describes a meaningful run.

Each raises :class:`~ijc_rt.scenario.reader.ScenarioError` naming the key to change and why:

* the trajectory keeps the prismatic joint inside ``plant.stroke`` (start, every segment);
* a tachometer or DAC quantiser is not coarser than the signal it converts (every reading or
  command would be quantised to 0);
* the arm's own weight, a payload or a disturbance is within what the drives can hold: the joint-side stall torque
  ``n K_t min(v_supply / R_a, i_max)`` (force for the prismatic joint).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .model import Scenario
from .reader import ScenarioError
from .schema import N_JOINTS

#: trajectory samples per segment for the stroke check, and over the run for speeds and loads
SEG_SAMPLES = 200
RUN_SAMPLES = 2000


def holding_capacity(drives: Any) -> np.ndarray:
    """Joint-side stall torque per joint [N m, or N for the prismatic joint]:
    ``n K_t min(v_supply / R_a, i_max)`` (the largest steady current times the torque constant,
    through the gear)."""
    i_stall = np.minimum(np.asarray(drives.v_supply, float) / np.asarray(drives.R_a, float),
                         np.asarray(drives.i_max, float))
    return np.asarray(drives.gear, float) * np.asarray(drives.K_t, float) * i_stall


def check(s: Scenario) -> None:
    """Refuse a scenario that would run but mean nothing (see the module docstring).

    Raises
    ------
    ScenarioError
        Naming the key, its value and the reason.
    """
    t, q = check_unloaded(s)
    check_payload(s, t, q)


def check_unloaded(s: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Every check of :func:`check` but the payload's (the last one it makes), so that
    ``check_payload(s, *check_unloaded(s))`` raises what ``check(s)`` raises.

    Returns
    -------
    t, q : numpy.ndarray
        The run samples (RUN_SAMPLES,) [s] and the desired joint path at them (RUN_SAMPLES, 3).
    """
    _stroke(s)
    t = np.linspace(0.0, s.duration, min(s.steps + 1, RUN_SAMPLES))
    assert s.trajectory is not None and s.drives is not None
    q, qd, _, _ = s.trajectory.sample(t)
    _quantisers(s, qd)
    _loads(s, t, q)
    return t, q


def check_payload(s: Scenario, t: np.ndarray, q: np.ndarray) -> None:
    """The payload's check of :func:`check`: the drives hold the loaded arm along the path
    (``t``, ``q`` from :func:`check_unloaded`).  It reads only the arm, the drives, ``plant.gravity``
    and ``[payload]``: a sweep runs it once per payload, the other checks once per scenario."""
    assert s.drives is not None
    _payload_load(s, holding_capacity(s.drives), t, q)


def _stroke(s: Scenario) -> None:
    assert s.trajectory is not None
    lo, hi = (float(x) for x in s.plant.stroke)
    tol = 1e-9

    def outside(x: np.ndarray) -> float | None:
        bad = x[(x < lo - tol) | (x > hi + tol)]
        return None if bad.size == 0 else float(bad[np.argmax(np.abs(bad - 0.5 * (lo + hi)))])

    q3 = outside(np.atleast_1d(s.trajectory.q_start[2]))
    if q3 is not None:
        key = "trajectory.start" if s.trajectory_spec.start is not None else "trajectory.start_cartesian"
        val = s.trajectory_spec.start if s.trajectory_spec.start is not None else s.trajectory_spec.start_cartesian
        raise ScenarioError(key, np.asarray(val).tolist(), f"puts the prismatic joint at q3 = {q3:.4g} m, outside "
                            f"plant.stroke [{lo:g}, {hi:g}] m", s.source)
    for i, seg in enumerate(s.trajectory.segments):
        tt = np.linspace(seg.t0, seg.t1, SEG_SAMPLES)
        q3 = outside(seg.eval(tt, N_JOINTS)[0][:, 2])
        if q3 is not None:
            accel = s.trajectory_spec.segment[i].kind == "accel"
            k = "pieces" if accel else "to"
            sp = s.trajectory_spec.segment[i]
            val = sp.pieces if accel else np.asarray(sp.to).tolist()
            raise ScenarioError(f"trajectory.segment[{i}].{k}", val, f"drives the prismatic joint to q3 = "
                                f"{q3:.4g} m, outside plant.stroke [{lo:g}, {hi:g}] m (an unreachable target)",
                                s.source)


def _quantisers(s: Scenario, qd: np.ndarray) -> None:
    assert s.drives is not None
    gear = np.asarray(s.drives.gear, float)
    sp = s.sensor_spec
    peak = np.max(np.abs(qd), axis=0) * gear            # motor-side peak speed per joint [rad/s]
    if sp.tach_bits:
        for j in range(N_JOINTS):
            lsb = 2.0 * float(sp.tach_range[j]) / 2 ** sp.tach_bits
            if peak[j] > 0 and lsb / 2 >= peak[j]:
                raise ScenarioError("sensors.tach_range", float(sp.tach_range[j]),
                                    f"joint {j + 1}: a {sp.tach_bits}-bit tachometer over ±{sp.tach_range[j]:g} "
                                    f"rad/s has an LSB of {lsb:.4g} rad/s, coarser than the path's peak motor "
                                    f"speed {peak[j]:.4g} rad/s: every reading would be 0 (lower tach_range to "
                                    f"<= {peak[j] * 2 ** sp.tach_bits:.4g} or raise tach_bits)", s.source)
    if sp.dac_bits:
        c, d = s.controller, s.drives
        for j in range(N_JOINTS):
            if c.sat_u is not None:
                u_max = float(np.broadcast_to(c.sat_u, (N_JOINTS,))[j])
            else:
                u_max = float(d.v_supply[j] / d.G_v[j])
            lsb = 2.0 * float(sp.dac_range[j]) / 2 ** sp.dac_bits
            if lsb / 2 >= u_max:
                raise ScenarioError("sensors.dac_range", float(sp.dac_range[j]),
                                    f"joint {j + 1}: a {sp.dac_bits}-bit DAC over ±{sp.dac_range[j]:g} V has an "
                                    f"LSB of {lsb:.4g} V, coarser than the largest command {u_max:g} V: every "
                                    f"command would be quantised to 0 V (lower dac_range to <= "
                                    f"{u_max * 2 ** sp.dac_bits:.4g} or raise dac_bits)", s.source)


def _loads(s: Scenario, t: np.ndarray, q: np.ndarray) -> None:
    assert s.drives is not None
    cap = holding_capacity(s.drives)
    unit = ["N m", "N m", "N"]
    for i, d in enumerate(s.disturbances):
        if abs(d.torque) > cap[d.joint]:
            raise ScenarioError(f"disturbance[{i}].torque", d.torque,
                                f"beyond what joint {d.joint + 1}'s drive can hold: its stall torque n K_t "
                                f"min(v_supply/R_a, i_max) is {cap[d.joint]:.4g} {unit[d.joint]}", s.source)
    if s.plant.gravity:
        need = np.max(np.abs(s.arm.gravity(q)), axis=0)
        j = int(np.argmax(need / cap))
        if need[j] > cap[j]:
            d = s.drives
            key = "drives.i_max" if d.i_max[j] < d.v_supply[j] / d.R_a[j] else "drives.v_supply"
            val = (s.drive_spec.i_max if key == "drives.i_max" else s.drive_spec.v_supply).tolist()
            raise ScenarioError(key, val, f"the drives cannot hold the arm: gravity needs {need[j]:.4g} "
                                f"{unit[j]} at joint {j + 1} along the path, more than its stall torque n K_t "
                                f"min(v_supply/R_a, i_max) = {cap[j]:.4g} {unit[j]}", s.source)


def _payload_load(s: Scenario, cap: np.ndarray, t: np.ndarray, q: np.ndarray) -> None:
    unit = ["N m", "N m", "N"]
    if s.payload is not None and s.plant.gravity:
        after = t >= s.payload.time
        loaded = s.arm.with_payload(s.payload.mass)
        g = np.abs(loaded.gravity(q[after] if after.any() else q[-1:]))
        need = np.max(g, axis=0)
        j = int(np.argmax(need / cap))
        if need[j] > cap[j]:
            raise ScenarioError("payload.mass", s.payload.mass,
                                f"beyond what the drives can hold: with it, gravity needs {need[j]:.4g} "
                                f"{unit[j]} at joint {j + 1} along the path, more than its stall torque n K_t "
                                f"min(v_supply/R_a, i_max) = {cap[j]:.4g} {unit[j]}", s.source)
