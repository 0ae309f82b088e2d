"""Typed scenario objects: one dataclass per TOML table, defaults and units from the schema.

Each field that mirrors a file key is declared with :func:`spec`, which takes its
default and unit from :data:`ijc_rt.scenario.schema.KEYS` (``field.metadata['key']`` is
the key's name in the file, ``metadata['unit']`` its unit).  Per-joint values are
``numpy`` arrays of one value per joint, joint side.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from firmware_sim.drives import DriveParams
from firmware_sim.rig import SensorSuite
from firmware_sim.trajectory import Trajectory

from .schema import N_JOINTS, REQUIRED, key


def spec(path: str) -> Any:
    """A dataclass field for the scenario key at ``path`` (default and unit from the schema).

    A ``REQUIRED`` key becomes a field with default ``None`` (the parser always supplies it
    when the file needs it); a per-joint default is broadcast to one value per joint.
    """
    k = key(path)
    meta = {"key": k.name, "unit": k.unit, "path": k.path}
    d = None if k.default is REQUIRED else k.default
    if k.kind == "joint" and d is not None:
        return field(default_factory=lambda d=d: np.full(N_JOINTS, float(d)), metadata=meta)
    if isinstance(d, list):
        return field(default_factory=lambda d=d: np.array(d, float), metadata=meta)
    if k.kind == "schemes":
        return field(default_factory=lambda d=d: [d] * N_JOINTS, metadata=meta)
    return field(default=d, metadata=meta)


class _Replace:
    def replace(self, **changes: Any) -> Any:
        """A copy with ``changes`` (:func:`dataclasses.replace`)."""
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]


@dataclass(kw_only=True)
class PlantSpec(_Replace):
    """``[plant]``: the Stanford arm's geometry options."""

    arm: str = spec("plant.arm")
    d2: float = spec("plant.d2")
    inertia_ref: str = spec("plant.inertia_ref")
    stroke: np.ndarray = spec("plant.stroke")
    gravity: bool = spec("plant.gravity")
    tool_offset: float = spec("plant.tool_offset")
    # soft joints: plant.type elastic or vsa (soft_parse reads the keys below)
    type: str = spec("plant.type")
    stiffness: np.ndarray | None = spec("plant.stiffness")
    spring_damping: np.ndarray = spec("plant.spring_damping")
    motor_reference: str = spec("plant.motor_reference")
    baseline: bool = spec("plant.baseline")


@dataclass(kw_only=True)
class VsaSpec(_Replace):
    """``[vsa]``: the antagonistic VSA bench study (``plant.type = "vsa"``; docs/theory.md §9)."""

    study: str = spec("vsa.study")
    law: str = spec("vsa.law")
    k: float = spec("vsa.k")
    a: float = spec("vsa.a")
    defl_max: float = spec("vsa.defl_max")
    eta: float = spec("vsa.eta")
    presets: int = spec("vsa.presets")
    preset_max: float = spec("vsa.preset_max")
    link_inertia: float = spec("vsa.link_inertia")
    link_viscous: float = spec("vsa.link_viscous")
    gravity_torque: float = spec("vsa.gravity_torque")
    omega_n: float = spec("vsa.omega_n")
    zeta: float = spec("vsa.zeta")
    x_span: float = spec("vsa.x_span")
    points: int = spec("vsa.points")
    x_probe: float = spec("vsa.x_probe")
    step: float = spec("vsa.step")
    time: float = spec("vsa.time")
    torque: float = spec("vsa.torque")
    width: float = spec("vsa.width")
    band: float = spec("vsa.band")


@dataclass(kw_only=True)
class DrivesSpec(_Replace):
    """``[drives]``: the file's drive settings (``Scenario.drives`` is the DriveParams built from them)."""

    R_a: np.ndarray = spec("drives.R_a")
    v_supply: np.ndarray = spec("drives.v_supply")
    G_v: np.ndarray = spec("drives.G_v")
    L_a: np.ndarray = spec("drives.L_a")
    coulomb: np.ndarray = spec("drives.coulomb")
    control: str = spec("drives.control")
    G_i: np.ndarray = spec("drives.G_i")
    i_max: np.ndarray = spec("drives.i_max")


@dataclass(kw_only=True)
class SensorsSpec(_Replace):
    """``[sensors]``: the file's sensor settings (``Scenario.sensors`` is the SensorSuite built from them)."""

    encoder_cpr: np.ndarray = spec("sensors.encoder_cpr")
    tach_bits: int = spec("sensors.tach_bits")
    tach_range: np.ndarray = spec("sensors.tach_range")
    dac_bits: int = spec("sensors.dac_bits")
    dac_range: np.ndarray = spec("sensors.dac_range")
    pos_noise: float = spec("sensors.pos_noise")
    vel_noise: float = spec("sensors.vel_noise")
    seed: int = spec("sensors.seed")
    delay: bool = spec("sensors.delay")


@dataclass(kw_only=True)
class ExplicitGains(_Replace):
    """``[controller.gains]``: explicit nested-scheme gains per joint (``None``: not given)."""

    K_P: np.ndarray | None = spec("controller.gains.K_P")
    T_P: np.ndarray | None = spec("controller.gains.T_P")
    K_V: np.ndarray | None = spec("controller.gains.K_V")
    T_V: np.ndarray | None = spec("controller.gains.T_V")
    K_A: np.ndarray | None = spec("controller.gains.K_A")
    T_A: np.ndarray | None = spec("controller.gains.T_A")

    def given(self) -> dict[str, np.ndarray]:
        """The gains the file gave, by name."""
        return {f.name: v for f in dataclasses.fields(self) if (v := getattr(self, f.name)) is not None}


@dataclass(kw_only=True)
class AdaptiveSpec(_Replace):
    """``[controller.adaptive]``: the adaptive velocity loop (docs/theory.md §7)."""

    model: int = spec("controller.adaptive.model")
    lam: float = spec("controller.adaptive.lam")
    sigma: float = spec("controller.adaptive.sigma")
    c: np.ndarray = spec("controller.adaptive.c")
    c_R1: float = spec("controller.adaptive.c_R1")
    form: str = spec("controller.adaptive.form")
    fact: str = spec("controller.adaptive.fact")
    bound: str = spec("controller.adaptive.bound")
    trace_max: float = spec("controller.adaptive.trace_max")
    reset_sigma: float = spec("controller.adaptive.reset_sigma")
    dead_zone: float = spec("controller.adaptive.dead_zone")
    init: str = spec("controller.adaptive.init")
    learn_amp: np.ndarray = spec("controller.adaptive.learn_amp")
    learn_time: float = spec("controller.adaptive.learn_time")
    learn_hold: int = spec("controller.adaptive.learn_hold")
    learn_closed: bool = spec("controller.adaptive.learn_closed")
    b0_range: float = spec("controller.adaptive.b0_range")
    init_J_scale: np.ndarray = spec("controller.adaptive.init_J_scale")
    coordinates: str = spec("controller.adaptive.coordinates")


@dataclass(kw_only=True)
class Controller(_Replace):
    """``[controller]``: decentralized design request, or a centralized reference law."""

    type: str = spec("controller.type")
    scheme: list[str] = spec("controller.scheme")
    ff: str = spec("controller.ff")
    computed_torque: str = spec("controller.computed_torque")
    inertia_average: str = spec("controller.inertia_average")
    omega_n: np.ndarray | None = spec("controller.omega_n")
    zeta: np.ndarray = spec("controller.zeta")
    X_R: np.ndarray | None = spec("controller.X_R")
    accel_gain: np.ndarray = spec("controller.accel_gain")
    k_tp: np.ndarray = spec("controller.k_tp")
    k_tv: np.ndarray = spec("controller.k_tv")
    k_ta: np.ndarray = spec("controller.k_ta")
    svf_wn: np.ndarray | None = spec("controller.svf_wn")
    svf_zeta: float = spec("controller.svf_zeta")
    svf_disc: str = spec("controller.svf_disc")
    vel_source: str = spec("controller.vel_source")
    aw: str = spec("controller.aw")
    disc: str = spec("controller.disc")
    Tt: float = spec("controller.Tt")
    sampled_check: str = spec("controller.sampled_check")
    min_damping: float = spec("controller.min_damping")
    sat_u: np.ndarray | None = spec("controller.sat_u")
    sat_v: np.ndarray | None = spec("controller.sat_v")
    sat_a: np.ndarray | None = spec("controller.sat_a")
    precision: str = spec("controller.precision")
    target: str = spec("controller.target")
    Kp: np.ndarray | None = spec("controller.Kp")
    Kd: np.ndarray | None = spec("controller.Kd")
    gains: ExplicitGains | None = spec("controller.gains")
    adaptive: AdaptiveSpec | None = spec("controller.adaptive")
    design_inertia_scale: np.ndarray = spec("controller.design_inertia_scale")
    schedule: str = spec("controller.schedule")
    schedule_time: float = spec("controller.schedule_time")
    schedule_omega_n: np.ndarray | None = spec("controller.schedule_omega_n")
    schedule_transfer: str = spec("controller.schedule_transfer")


@dataclass(kw_only=True)
class SegmentSpec(_Replace):
    """``[[trajectory.segment]]``: one piece of the path (``from_`` is the file's ``from``)."""

    kind: str = spec("trajectory.segment.kind")
    from_: np.ndarray | None = spec("trajectory.segment.from")
    to: np.ndarray | None = spec("trajectory.segment.to")
    t0: float | None = spec("trajectory.segment.t0")
    t1: float | None = spec("trajectory.segment.t1")
    blend: float = spec("trajectory.segment.blend")
    joint: int | None = spec("trajectory.segment.joint")
    pieces: list[tuple[float, float, float]] | None = spec("trajectory.segment.pieces")


@dataclass(kw_only=True)
class TrajectorySpec(_Replace):
    """``[trajectory]``: the file's path (``Scenario.trajectory`` is the Trajectory built from it)."""

    start: np.ndarray | None = spec("trajectory.start")
    start_cartesian: np.ndarray | None = spec("trajectory.start_cartesian")
    segment: list[SegmentSpec] = field(default_factory=list, metadata={"key": "segment", "unit": "-",
                                                                       "path": "trajectory.segment"})


@dataclass(kw_only=True)
class Payload(_Replace):
    """``[payload]``: a cube grasped at ``time``."""

    time: float = spec("payload.time")
    mass: float = spec("payload.mass")
    side: float = spec("payload.side")


@dataclass(kw_only=True)
class Disturbance(_Replace):
    """``[[disturbance]]``: a joint-side torque step on ``[time, until)``; ``joint`` counts from 0 here."""

    joint: int = spec("disturbance.joint")
    time: float = spec("disturbance.time")
    torque: float = spec("disturbance.torque")
    until: float = spec("disturbance.until")


@dataclass(kw_only=True)
class Scenario(_Replace):
    """A loaded, validated scenario: the ``[scenario]`` keys, the typed tables and the
    objects built from them (arm, drives, sensors, trajectory) -- all that building and
    running it needs."""

    name: str = spec("scenario.name")
    description: str = spec("scenario.description")
    duration: float = spec("scenario.duration")
    T: float = spec("scenario.T")
    substep: float = spec("scenario.substep")
    variant: str | None = spec("scenario.variant")
    source: str = "<dict>"
    plant: PlantSpec = field(default_factory=PlantSpec)
    controller: Controller = field(default_factory=Controller)
    payload: Payload | None = None
    disturbances: list[Disturbance] = field(default_factory=list)
    drive_spec: DrivesSpec = field(default_factory=DrivesSpec)
    sensor_spec: SensorsSpec = field(default_factory=SensorsSpec)
    trajectory_spec: TrajectorySpec = field(default_factory=TrajectorySpec)
    drives: DriveParams | None = None
    sensors: SensorSuite | None = None
    trajectory: Trajectory | None = None
    arm: Any = None
    cartesian: bool = False
    vsa: VsaSpec | None = None

    @property
    def steps(self) -> int:
        """Number of control periods in the run."""
        return int(round(self.duration / self.T))


CLASSES: dict[str, type] = {
    "scenario": Scenario, "plant": PlantSpec, "drives": DrivesSpec, "sensors": SensorsSpec,
    "controller": Controller, "controller.gains": ExplicitGains, "controller.adaptive": AdaptiveSpec,
    "trajectory": TrajectorySpec, "trajectory.segment": SegmentSpec, "payload": Payload,
    "disturbance": Disturbance, "vsa": VsaSpec,
}
"""The dataclass of each schema table."""
