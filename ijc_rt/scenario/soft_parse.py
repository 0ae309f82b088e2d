"""Soft-joint scenario files: the ``[plant]`` elastic keys and the ``[vsa]`` bench.

``plant.type = "elastic"`` is a Stanford-arm scenario whose joints with ``stiffness > 0``
are series-elastic (:class:`firmware_sim.elastic.ElasticJointPlant`); the rest of the file
is the rigid one's.  ``plant.type = "vsa"`` is the single-joint antagonistic VSA bench:
only ``[scenario]``, ``[plant]`` (``type``) and ``[vsa]`` are read.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from firmware_sim.elastic import STANFORD_JOINT_STIFFNESS

from .model import PlantSpec, Scenario, VsaSpec
from .reader import ScenarioError, Table

__all__ = ["check_elastic", "vsa_scenario", "elastic_stiffness"]

#: default ``plant.stiffness``: Stanford elastic joints 1, 2 (docs/decisions.md), joint 3 rigid
DEFAULT_STIFFNESS = (*STANFORD_JOINT_STIFFNESS, 0.0)
_RIGID_ONLY = ("stiffness", "spring_damping", "motor_reference", "baseline")


def elastic_stiffness(plant: PlantSpec) -> np.ndarray:
    """Per-joint K [N·m/rad | N/m] with ``inf`` on rigid joints (file value 0)."""
    k = np.asarray(plant.stiffness if plant.stiffness is not None else DEFAULT_STIFFNESS, float)
    return np.where(k > 0, k, np.inf)


def check_elastic(plant: PlantSpec, pl: Table) -> None:
    """Cross-key checks of an elastic plant; a rigid plant refuses the elastic keys
    (raises :class:`ScenarioError` naming the key)."""
    if plant.type != "elastic":
        _refuse_rigid_keys(pl, plant.type)
        return
    k = elastic_stiffness(plant)
    if not np.any(np.isfinite(k)):
        raise pl.err("stiffness", 'plant.type = "elastic" needs at least one joint with stiffness > 0')
    bad = np.flatnonzero(~np.isfinite(k) & (plant.spring_damping != 0))
    if bad.size:
        raise pl.err("spring_damping", f"joint {int(bad[0]) + 1} is rigid (stiffness 0): its damping must be 0")


def _refuse_rigid_keys(pl: Table, kind: str) -> None:
    for name in _RIGID_ONLY:
        if pl.has(name):
            raise pl.err(name, f'only for plant.type = "elastic" (this plant is "{kind}")')


def _check_motor_servos(T: float, spec: VsaSpec, src: str) -> None:
    """The bench's motor servos must exist at this period, in both precisions: a refusal is the
    period's (``[scenario] T``), since the bench has no servo keys of its own but ``vsa.omega_n``,
    ``vsa.zeta``."""
    from ..core.errors import IjcConfigError
    from ..design import DesignError
    from firmware_sim.vsa import vsa_bench_drives
    from .vsa_bench import motor_servo_config
    try:
        cfg = motor_servo_config(vsa_bench_drives(), T, spec.omega_n, spec.zeta)
        for precision in ("double", "float"):
            cfg.validate(precision)
    except DesignError as exc:
        raise ScenarioError("vsa.omega_n", spec.omega_n, f"no motor-servo design: {exc}", src) from None
    except IjcConfigError as exc:
        raise ScenarioError("scenario.T", T, f"the bench's motor servos (scheme 2, vsa.omega_n = {spec.omega_n} "
                                             f"rad/s) cannot run at this period: {exc}", src) from None


def vsa_scenario(raw: dict[str, Any], v: dict[str, Any], plant: PlantSpec, src: str, name: str) -> Scenario:
    """The ``[vsa]`` bench scenario (``plant.type = "vsa"``); ``v`` are the ``[scenario]`` keys."""
    pl = Table(raw.get("plant", {}), "plant", src)
    if plant.type != "vsa":
        raise ScenarioError("vsa", "{...}", f'a [vsa] table needs plant.type = "vsa" (got "{plant.type}")', src)
    _refuse_rigid_keys(pl, "vsa")
    for t in raw:
        if t not in ("scenario", "plant", "vsa"):
            raise ScenarioError(t, "{...}", 'not used by the VSA bench (plant.type = "vsa" reads [scenario], '
                                            '[plant] type and [vsa])', src)
    vt = Table(raw.get("vsa", {}), "vsa", src)
    spec = VsaSpec(**vt.read())
    if spec.preset_max > spec.defl_max:
        raise vt.err("preset_max", f"must be <= defl_max = {spec.defl_max} rad")
    if spec.study == "static" and spec.preset_max + spec.x_span > spec.defl_max + 1e-12:
        raise vt.err("x_span", f"preset_max + x_span must stay within defl_max = {spec.defl_max} rad "
                               f"(preset_max = {spec.preset_max})")
    if spec.study == "static" and spec.x_probe > spec.x_span:
        raise vt.err("x_probe", f"must be <= x_span = {spec.x_span} rad")
    if spec.study in ("step", "impact") and spec.time >= v["duration"]:
        raise vt.err("time", f"must be inside the run (duration {v['duration']} s)")
    if spec.law == "sinh" and vt.has("eta"):
        raise vt.err("eta", 'only the exp law has the η q̇ term (law = "exp")')
    _check_motor_servos(v["T"], spec, src)
    return Scenario(name=name, source=src, plant=plant, vsa=spec, **v)
