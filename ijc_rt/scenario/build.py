"""Design glue: a :class:`Scenario` to per-joint servo configs, plant, references and feedforward."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from firmware_sim.drives import DriveParams
from firmware_sim.plant import ManipulatorPlant
from firmware_sim.rig import Reference
from firmware_sim.timing import sample_index, sample_window
from firmware_sim.stanford import stanford_cube_payload

from ..design import defaults as design_defaults
from ..core.config import Limit, ServoConfig, SVFConfig, scheme_base
from ..control.centralized import CentralizedController
from ..control.feedforward import computed_torque_voltage
from ..design.gains import DesignError, Drive, Gains, design
from ..design.remedy import Knob, nothing_passes, suggest
from ..core.errors import IjcConfigError
from .coordinates import in_coordinates
from .joint_models import effective_inertia as _inertia
from .model import Scenario
from .reader import ScenarioError
from .schema import N_JOINTS, keys


@dataclass
class Built:
    """A scenario instantiated for ``batch`` copies: what :func:`ijc_rt.scenario.run` steps.

    Attributes
    ----------
    plant, servos : the plant and the servo bank (or centralized controller)
    ref : motor-side references (steps, batch, joints): read-only views, one path shared by the copies
    q_d, qd_d, qdd_d : desired joint trajectory (steps, joints), joint side
    v_ff : computed-torque voltage [V] (steps, batch, joints), a read-only view like ``ref``
    dist : motor-side load torque of the disturbances [N m] (steps, batch, joints) or None
    gains : designed gains per joint (None for explicit gains or adaptive joints)
    b_bar : link inertia per joint used for the design [kg m^2 or kg]
    configs : per-joint servo configs (empty for centralized controllers)
    """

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


#: samples per chunk of the per-sample work of :func:`build` (the progress line moves per chunk,
#: and the arm dynamics' temporaries stay a few MB instead of growing with the run)
CHUNK = 16384


def _per_sample(fn: Callable[..., np.ndarray], arrays: tuple[np.ndarray, ...], progress: Any) -> np.ndarray:
    """``fn(*arrays)`` evaluated over the leading (sample) axis in chunks of :data:`CHUNK`; ``fn``
    must act on each sample alone (the result is then the one of a single call, bit for bit)."""
    n = arrays[0].shape[0]
    out: np.ndarray | None = None
    for i in range(0, n, CHUNK):
        part = fn(*(a[i:i + CHUNK] for a in arrays))
        if out is None:
            out = np.empty((n,) + part.shape[1:], part.dtype)
        out[i:i + CHUNK] = part
        if progress is not None:
            progress.advance(part.shape[0])
    assert out is not None
    return out


def effective_inertia(s: Scenario, q_d: np.ndarray, progress: Any = None) -> np.ndarray:
    """b_ii per joint [kg m^2 or kg] for the design: ``controller.inertia_average`` of ``s``
    over the desired joint path ``q_d`` (steps, joints), times ``controller.design_inertia_scale``.
    ``progress`` (a :class:`~ijc_rt.scenario.progress.RunProgress`) counts the samples done."""
    mode = s.controller.inertia_average
    if mode == "start":
        b = _inertia(s.arm, q=q_d[0])
    elif mode == "trajectory":
        if progress is not None:
            progress.phase("inertia along the path", q_d.shape[0])
        diag = _per_sample(lambda q: np.diagonal(s.arm.mass_matrix(q), axis1=-2, axis2=-1), (q_d,), progress)
        # mean along each joint's own contiguous row: numpy then sums pairwise along the path, as it
        # does for the strided diagonal of one big mass-matrix call (same bits as joint_models)
        b = np.ascontiguousarray(diag.T).mean(axis=1)
    else:
        b = _inertia(s.arm, average=mode, q_traj=q_d)
    return b * s.controller.design_inertia_scale


def drive_model(d: DriveParams, b_bar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Motor-side ``(k_m [rad/(V s)], T_m [s])`` per joint of docs/theory.md §1 (B6.8) at link inertia
    ``b_bar``, keeping the viscous friction B_v that (B6.8) neglects
    (:meth:`firmware_sim.drives.DriveParams.first_order`)."""
    return d.first_order(b_bar, friction=True)


def _pj(x: Any, j: int) -> float:
    return float(np.broadcast_to(np.asarray(x, float), (N_JOINTS,))[j])


def _adaptive_config(s: Scenario, j: int, b_bar: np.ndarray) -> ServoConfig:
    """Adaptive velocity loop (docs/theory.md §7) for joint j: crude initial model from the
    drive data at b_bar (motor side, T4.2.4-7), the other joints on the bus."""
    from ..core.adaptive import AdaptiveConfig

    c, d = s.controller, s.drives
    a = c.adaptive
    assert a is not None and d is not None
    gear = _pj(d.gear, j)
    joint_side = a.coordinates == "joint"      # the loop fed q = θ/n (JointCoordinates), crude α/n
    J = _pj(d.J_m, j) + float(b_bar[j]) / gear**2
    ad = AdaptiveConfig(joint_side=joint_side,
        model=int(a.model), n_joints=N_JOINTS, joint=j, c_R1=a.c_R1, lam=a.lam, sigma=a.sigma,
        form=a.form, fact=a.fact, bound=a.bound, trace_max=a.trace_max, reset_sigma=a.reset_sigma,
        dead_zone=a.dead_zone, init=a.init, J=J, B_v=_pj(d.B_v, j), K_t=_pj(d.K_t, j), K_B=_pj(d.K_B, j),
        R_m=_pj(d.R_a, j), n_gear=gear, learn_amp=float(a.learn_amp[j]), learn_time=a.learn_time,
        learn_hold=a.learn_hold, learn_closed=a.learn_closed, learn_seed=0xACE1 + 7 * j)
    a1, b0 = ad.crude(s.T)
    ad = ad.replace(b0_min=b0 / a.b0_range, b0_max=b0 * a.b0_range, J=J * float(a.init_J_scale[j]))
    v_sup = _pj(d.v_supply, j) / _pj(d.G_v, j)
    sat_u = float(c.sat_u[j]) if c.sat_u is not None else v_sup
    extra: dict[str, Any] = {}
    if c.sat_v is not None:            # sat_v is joint side [rad/s or m/s]: motor side times n
        extra["sat_v"] = Limit.symmetric(float(c.sat_v[j]) * (1.0 if joint_side else gear))
    cfg = ServoConfig(scheme="adaptive", T=s.T, K_P=float(a.c[j]), k_tp=1.0, vel_source="tach",
                      sat_u=Limit.symmetric(sat_u), adaptive=ad, input_max=1e7, **extra)
    try:
        cfg.validate(c.precision)
    except IjcConfigError as exc:
        raise ScenarioError(f"controller.adaptive (joint {j + 1})", exc.value, str(exc), s.source) from None
    return cfg


def _fixed_config(s: Scenario, j: int, k_m: float, T_m: float) -> tuple[ServoConfig, Gains | None]:
    """Fixed-gain servo of joint j: designed on the drive (k_m, T_m), or explicit gains."""
    c, d = s.controller, s.drives
    assert d is not None and c.omega_n is not None
    scheme = c.scheme[j]
    base = f"scheme{scheme_base(scheme)}"
    gear = _pj(d.gear, j)
    wn = float(c.omega_n[j])
    svf_wn = float(c.svf_wn[j]) if c.svf_wn is not None else design_defaults.svf_wn(wn, s.T)
    drv = Drive(k_m, T_m)
    X_R = None
    if base == "scheme3":
        X_R = float(c.X_R[j]) if c.X_R is not None else wn * wn * (1 + c.accel_gain[j]) / drv.k_m
    g: Gains | None = None
    kw: dict[str, float] = {}
    if c.gains is not None:
        kw = {k_: float(v[j]) for k_, v in c.gains.given().items()}
    else:
        try:
            g = design(base, drv, wn, float(c.zeta[j]), X_R=X_R, k_tp=float(c.k_tp[j]),
                       k_tv=float(c.k_tv[j]), k_ta=float(c.k_ta[j]))
        except DesignError as exc:
            raise ScenarioError(f"controller (joint {j + 1})", {"scheme": scheme, "omega_n": wn}, str(exc),
                                s.source) from None
    v_sup = _pj(d.v_supply, j) / _pj(d.G_v, j)
    sat_u = float(c.sat_u[j]) if c.sat_u is not None else v_sup
    extra: dict[str, Any] = dict(
        T=s.T, sat_u=Limit.symmetric(sat_u), svf=SVFConfig(wn=svf_wn, zeta=c.svf_zeta, disc=c.svf_disc),
        vel_source=c.vel_source, aw=c.aw, disc=c.disc, Tt=max(c.Tt, s.T), ff_mode=c.ff,
        ff_k_m=drv.k_m, ff_T_m=drv.T_m, input_max=1e7)
    nested = scheme.startswith("scheme")
    if base in ("scheme2", "scheme3") and nested and c.sat_v is not None:
        extra["sat_v"] = Limit.symmetric(float(c.sat_v[j]) * gear)
    if base == "scheme3" and nested and c.sat_a is not None:
        extra["sat_a"] = Limit.symmetric(float(c.sat_a[j]) * gear)
    if g is not None:
        cfg = g.servo_config(**extra)
        if not nested:
            cfg = cfg.equivalent
    else:
        cfg = ServoConfig(scheme=scheme, k_tp=float(c.k_tp[j]), k_tv=float(c.k_tv[j]),
                          k_ta=float(c.k_ta[j]), **kw, **extra)
    try:
        cfg.validate(c.precision)
    except IjcConfigError as exc:
        raise ScenarioError(f"controller (joint {j + 1})", exc.value, str(exc), s.source) from None
    if c.sampled_check != "off":
        from ..design.sampled import UnstableDesignError, check
        try:
            check(cfg, drv.k_m, drv.T_m, delay=s.sensors.delay if s.sensors else False,
                  min_damping=c.min_damping, on_fail="raise" if c.sampled_check == "error" else "warn")
        except UnstableDesignError as exc:
            kn = _knobs(s, j)
            fix = suggest(_maker(s, j, k_m, T_m), kn, drv.k_m, drv.T_m, s.sensors.delay if s.sensors else False,
                          c.min_damping)
            raise ScenarioError(f"controller (joint {j + 1})", {"scheme": scheme, "omega_n": wn},
                                f"sampled-data check failed: {exc}; "
                                f"{fix + ' to pass' if fix else nothing_passes(kn)}"
                                f" (or set controller.sampled_check = 'warn' to run anyway)", s.source) from None
    return cfg, g


def fixed_config(s: Scenario, j: int, k_m: float, T_m: float) -> tuple[ServoConfig, Gains | None]:
    """Fixed-gain servo of joint ``j`` (from 0) designed by the scenario's rules on the drive
    ``(k_m [rad/(V s)], T_m [s])`` instead of the scenario's own drive model (``ijc-rt tune``
    designs on an identified drive this way).  Same checks as :func:`servo_configs`."""
    return _fixed_config(s, j, k_m, T_m)


def _knobs(s: Scenario, j: int) -> list[Knob]:
    """The settings of joint j a refusal may suggest changing, with their schema domains."""
    def kn(key: str, name: str, value: float) -> Knob:
        k = keys("controller")[key]
        return Knob(key, name, value, float(k.lo), float(k.hi))   # (lo, hi]: every one of them is POS
    c = s.controller
    assert c.omega_n is not None
    return [kn("svf_zeta", "controller.svf_zeta", float(c.svf_zeta)),
            kn("omega_n", f"controller.omega_n (joint {j + 1})", float(c.omega_n[j])),
            kn("zeta", f"controller.zeta (joint {j + 1})", float(c.zeta[j]))]


def _maker(s: Scenario, j: int, k_m: float, T_m: float) -> Callable[..., ServoConfig]:
    """``make(omega_n=, svf_zeta=, zeta=) -> ServoConfig`` of joint j with those changed (for
    :func:`~ijc_rt.design.remedy.suggest`)."""
    def make(omega_n: float | None = None, svf_zeta: float | None = None, zeta: float | None = None) -> ServoConfig:
        c = s.controller
        om, ze = np.array(c.omega_n, float), np.array(c.zeta, float)
        if omega_n is not None:
            om[j] = omega_n
        if zeta is not None:
            ze[j] = zeta
        c2 = c.replace(omega_n=om, zeta=ze, svf_zeta=c.svf_zeta if svf_zeta is None else svf_zeta,
                       sampled_check="off")
        return _fixed_config(s.replace(controller=c2), j, k_m, T_m)[0]
    return make


def servo_configs(s: Scenario, b_bar: np.ndarray) -> tuple[list[ServoConfig], list[Gains | None]]:
    """Per-joint servo configs: gains designed from the drive model at ``b_bar``
    (or taken from ``[controller.gains]``); limits in motor-side units.

    Raises
    ------
    ScenarioError
        When a design is infeasible, a config invalid or the sampled-data check fails.
    """
    assert s.drives is not None
    k_m, T_m = drive_model(s.drives, b_bar)
    cfgs: list[ServoConfig] = []
    gains: list[Gains | None] = []
    for j in range(N_JOINTS):
        if s.controller.scheme[j] == "adaptive":
            cfgs.append(_adaptive_config(s, j, b_bar))
            gains.append(None)
        else:
            cfg, g = _fixed_config(s, j, float(k_m[j]), float(T_m[j]))
            cfgs.append(cfg)
            gains.append(g)
    return cfgs, gains


def payload_tick(s: Scenario) -> int:
    """The control period at which the payload is grasped (the first tick at or after its time)."""
    assert s.payload is not None
    return sample_index(s.payload.time, s.T)


class GainSchedule:
    """A servo bank whose gains change once, at period ``k_switch``: ``set_gains`` (bumpless,
    the integrators re-scaled) or a plain re-initialisation (``transfer = 'reinit'``).  Everything
    else is the wrapped bank's (``inputs``, ``outputs``, ``reset``, ...)."""

    #: no C batch step of its own: the fused rig period would step the wrapped bank and skip the switch
    batch_step_pointer = None

    def __init__(self, bank: Any, configs: Sequence[ServoConfig], k_switch: int, transfer: str) -> None:
        self.bank, self.configs_after, self.k_switch, self.transfer = bank, list(configs), k_switch, transfer
        self.k = 0

    def __len__(self) -> int:
        return len(self.bank)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.bank, name)

    def reset(self, pos0: Any = 0.0) -> None:
        """Reset the wrapped bank and restart the period count."""
        self.k = 0
        self.bank.reset(pos0)

    def step(self, inputs: Any = None) -> Any:
        """One period; at ``k_switch`` the gains change first, with this period's inputs."""
        if self.k == self.k_switch:
            if self.transfer == "bumpless":
                self.bank.set_gains(self.configs_after)
            else:
                self.bank.reinit(self.configs_after, self.bank.inputs[:, 0].copy())
        self.k += 1
        return self.bank.step(inputs)


def _schedule(s: Scenario, servos: Any, batch: int, q_d: np.ndarray) -> Any:
    """Wrap ``servos`` in the gain schedule of ``controller.schedule`` (or return them)."""
    c = s.controller
    if c.schedule == "none":
        return servos
    if "adaptive" in c.scheme:
        raise ScenarioError("controller.schedule", c.schedule, "a gain schedule changes fixed gains: no joint "
                            "may have scheme = 'adaptive'", s.source)
    if c.schedule == "payload":
        if s.payload is None:
            raise ScenarioError("controller.schedule", c.schedule, "needs a [payload] to be grasped", s.source)
        k = payload_tick(s)
        s2 = s.replace(arm=stanford_cube_payload(s.arm, s.payload.mass, s.payload.side))
    else:
        k = sample_index(c.schedule_time, s.T)
        s2 = s
    if k >= s.steps:
        raise ScenarioError("controller.schedule_time" if c.schedule == "time" else "payload.time",
                            c.schedule_time if c.schedule == "time" else s.payload.time,  # type: ignore[union-attr]
                            f"the switch would come after the run ({s.duration} s)", s.source)
    if c.schedule_transfer == "reinit" and not hasattr(servos, "reinit"):
        raise ScenarioError("controller.schedule_transfer", c.schedule_transfer, "a plain re-initialisation "
                            "is a host-only comparison: use 'bumpless' on this target", s.source)
    om = c.schedule_omega_n if c.schedule_omega_n is not None else c.omega_n
    s2 = s2.replace(controller=c.replace(omega_n=np.array(om, float)))
    cfgs2, _ = servo_configs(s2, effective_inertia(s2, q_d))
    return GainSchedule(servos, cfgs2 * batch, k, c.schedule_transfer)


def build(s: Scenario, batch: int = 1, servo_factory: Callable[..., Any] | None = None,
          progress: Any = None) -> Built:
    """Instantiate plant, servos, references and feedforward for ``batch`` copies of ``s``.

    Parameters
    ----------
    s : Scenario
    batch : int
        Copies run side by side.
    servo_factory : callable, optional
        ``factory(configs) -> bank`` (e.g. the PIL bank); default :class:`ijc_rt.core.servo.ServoBank`.
    progress : RunProgress, optional
        Told each phase of the build (:mod:`ijc_rt.scenario.progress`).
    """
    assert s.drives is not None and s.trajectory is not None and s.sensors is not None
    N = s.steps
    t = np.arange(N) * s.T
    if progress is not None:
        progress.phase("desired path")
    q_d, qd_d, qdd_d, jerk_d = s.trajectory.sample(t)   # one call: a Cartesian path is unwrapped along it
    gear = np.asarray(s.drives.gear, float)
    b_bar = effective_inertia(s, q_d, progress)
    if progress is not None:
        progress.phase("plant and servos")
    try:
        plant = ManipulatorPlant(s.arm, s.drives, batch=batch, dt_control=s.T, substep=s.substep,
                                 q0=q_d[0], warn_limits=True)
    except ValueError as exc:        # the RK4 step against the drives' stiffest mode
        raise ScenarioError("scenario.substep", s.substep, str(exc), s.source) from None
    c = s.controller
    servos: Any
    if c.type == "decentralized":
        cfgs, gains = servo_configs(s, b_bar)
        if any(cf.scheme == "adaptive" for cf in cfgs) and s.sensors.tach is None:
            raise ScenarioError("sensors.tach_bits", 0, "the adaptive loop feeds back measured velocity: "
                                "configure a tachometer (tach_bits > 0)", s.source)
        flat = cfgs * batch
        if servo_factory is not None:
            servos = servo_factory(flat)
        else:
            from ..core.servo import ServoBank
            servos = ServoBank(flat, precision=c.precision)
        servos = _schedule(s, servos, batch, q_d)
        servos = in_coordinates([s] * batch, servos, gear)      # coordinates = 'joint': q = θ/n
        servos.reset(np.tile(gear * q_d[0], batch))
    else:
        cfgs, gains = [], [None] * N_JOINTS
        servos = CentralizedController(c.type, s.arm, s.drives, batch, c.Kp, c.Kd, c.sat_u)

    def tile(x: np.ndarray) -> np.ndarray:
        # every copy follows the same path: a read-only view with batch stride 0, not batch copies
        return np.broadcast_to(x[:, None, :], (N, batch, x.shape[-1]))

    if progress is not None:
        progress.phase("feedforward", N)
    drives, mode = s.drives, c.computed_torque
    v_ff = _per_sample(lambda q, qd, qdd: computed_torque_voltage(s.arm, drives, b_bar, q, qd, qdd, mode),
                       (q_d, qd_d, qdd_d), progress)
    if progress is not None:
        progress.phase("allocating")
    ref = Reference(tile(q_d * gear), tile(qd_d * gear), tile(qdd_d * gear), tile(jerk_d * gear))
    v_ff = tile(v_ff)
    dist = None
    if s.disturbances:
        dist = np.zeros((N, batch, N_JOINTS))
        for d in s.disturbances:
            on = sample_window(d.time, d.until, s.T)            # integer sample indices
            dist[on, :, d.joint] += -d.torque / gear[d.joint]   # joint torque -> motor load
    return Built(s, plant, servos, ref, q_d, qd_d, qdd_d, v_ff, dist, gains, b_bar, cfgs, batch)


def largest_omega_n(s: Scenario, j: int, hi: float = 1e3) -> float:
    """The largest ``controller.omega_n`` of joint ``j`` (0-based) that passes the sampled-data
    check of ``s`` with every other setting kept (:func:`ijc_rt.design.sampled.max_omega_n` on
    this joint's drive model, scanned from 0.1 rad/s up to ``hi``) [rad/s]; 0 when none does.
    ``docs/scenarios.md`` tabulates it for the defaults (``docs/gen_scenarios_md.py``)."""
    from ..design.sampled import max_omega_n

    assert s.drives is not None and s.trajectory is not None
    q_d = s.trajectory.sample(np.arange(s.steps) * s.T)[0] if s.controller.inertia_average == "trajectory" \
        else np.asarray(s.trajectory.q_start, float)[None, :]
    k_m, T_m = drive_model(s.drives, effective_inertia(s, q_d))
    make = _maker(s, j, float(k_m[j]), float(T_m[j]))
    return max_omega_n(lambda w: make(omega_n=w), float(k_m[j]), float(T_m[j]),
                       bool(s.sensors.delay) if s.sensors else False, min_damping=s.controller.min_damping, hi=hi)
