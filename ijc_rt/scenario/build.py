"""Design glue: a :class:`Scenario` to per-joint servo configs, plant, references and feedforward."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from firmware_sim.drives import DriveParams
from firmware_sim.plant import ManipulatorPlant
from firmware_sim.rig import Reference

from ..design import defaults as design_defaults
from ..core.config import Limit, ServoConfig, SVFConfig, scheme_base
from ..control.centralized import CentralizedController
from ..control.feedforward import computed_torque_voltage
from ..design.gains import DesignError, Drive, Gains, design
from ..design.remedy import suggest
from ..core.errors import IjcConfigError
from .joint_models import effective_inertia as _inertia
from .model import Scenario
from .reader import ScenarioError
from .schema import N_JOINTS


@dataclass
class Built:
    """A scenario instantiated for ``batch`` copies: what :func:`ijc_rt.scenario.run` steps.

    Attributes
    ----------
    plant, servos : the plant and the servo bank (or centralized controller)
    ref : motor-side references (steps, batch, joints)
    q_d, qd_d, qdd_d : desired joint trajectory (steps, joints), joint side
    v_ff : computed-torque voltage [V] (steps, batch, joints)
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


def effective_inertia(s: Scenario, q_d: np.ndarray) -> np.ndarray:
    """b_ii per joint [kg m^2 or kg] for the design: ``controller.inertia_average`` of ``s``
    over the desired joint path ``q_d`` (steps, joints), times ``controller.design_inertia_scale``."""
    mode = s.controller.inertia_average
    if mode == "start":
        b = _inertia(s.arm, q=q_d[0])
    else:
        b = _inertia(s.arm, average=mode, q_traj=q_d)
    return b * s.controller.design_inertia_scale


def drive_model(d: DriveParams, b_bar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Motor-side ``(k_m [rad/(V s)], T_m [s])`` per joint of THEORY (B6.8) at link inertia
    ``b_bar``, keeping the viscous friction B_v that (B6.8) neglects
    (:meth:`firmware_sim.drives.DriveParams.first_order`)."""
    return d.first_order(b_bar, friction=True)


def _pj(x: Any, j: int) -> float:
    return float(np.broadcast_to(np.asarray(x, float), (N_JOINTS,))[j])


def _adaptive_config(s: Scenario, j: int, b_bar: np.ndarray) -> ServoConfig:
    """Adaptive velocity loop (THEORY 7) for joint j: crude initial model from the
    drive data at b_bar (motor side, T4.2.4-7), the other joints on the bus."""
    from ..core.adaptive import AdaptiveConfig

    c, d = s.controller, s.drives
    a = c.adaptive
    assert a is not None and d is not None
    gear = _pj(d.gear, j)
    J = _pj(d.J_m, j) + float(b_bar[j]) / gear**2
    ad = AdaptiveConfig(
        model=int(a.model), n_joints=N_JOINTS, joint=j, c_R1=a.c_R1, lam=a.lam, sigma=a.sigma,
        form=a.form, bound=a.bound, trace_max=a.trace_max, reset_sigma=a.reset_sigma,
        dead_zone=a.dead_zone, init=a.init, J=J, B_v=_pj(d.B_v, j), K_t=_pj(d.K_t, j), K_B=_pj(d.K_B, j),
        R_m=_pj(d.R_a, j), n_gear=gear, learn_amp=float(a.learn_amp[j]), learn_time=a.learn_time,
        learn_hold=a.learn_hold, learn_closed=a.learn_closed, learn_seed=0xACE1 + 7 * j)
    a1, b0 = ad.crude(s.T)
    ad = ad.replace(b0_min=b0 / a.b0_range, b0_max=b0 * a.b0_range, J=J * float(a.init_J_scale[j]))
    v_sup = _pj(d.v_supply, j) / _pj(d.G_v, j)
    sat_u = float(c.sat_u[j]) if c.sat_u is not None else v_sup
    extra: dict[str, Any] = {}
    if c.sat_v is not None:
        extra["sat_v"] = Limit.symmetric(float(c.sat_v[j]) * gear)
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
            fix = suggest(_maker(s, j, k_m, T_m), wn, c.svf_zeta, drv.k_m, drv.T_m,
                          s.sensors.delay if s.sensors else False, c.min_damping,
                          "controller.svf_zeta", f"controller.omega_n (joint {j + 1})")
            raise ScenarioError(f"controller (joint {j + 1})", {"scheme": scheme, "omega_n": wn},
                                f"sampled-data check failed: {exc}; "
                                f"{fix + ' to pass' if fix else 'neither a larger svf_zeta nor a lower omega_n passes'}"
                                f" (or set controller.sampled_check = 'warn' to run anyway)", s.source) from None
    return cfg, g


def fixed_config(s: Scenario, j: int, k_m: float, T_m: float) -> tuple[ServoConfig, Gains | None]:
    """Fixed-gain servo of joint ``j`` (from 0) designed by the scenario's rules on the drive
    ``(k_m [rad/(V s)], T_m [s])`` instead of the scenario's own drive model (``ijc-rt tune``
    designs on an identified drive this way).  Same checks as :func:`servo_configs`."""
    return _fixed_config(s, j, k_m, T_m)


def _maker(s: Scenario, j: int, k_m: float, T_m: float) -> Callable[[float, float], ServoConfig]:
    """``(omega_n, svf_zeta) -> ServoConfig`` of joint j with those two changed (for :func:`suggest`)."""
    def make(w: float, z: float) -> ServoConfig:
        om = np.array(s.controller.omega_n, float)
        om[j] = w
        c2 = s.controller.replace(omega_n=om, svf_zeta=z, sampled_check="off")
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


def build(s: Scenario, batch: int = 1, servo_factory: Callable[..., Any] | None = None) -> Built:
    """Instantiate plant, servos, references and feedforward for ``batch`` copies of ``s``.

    Parameters
    ----------
    s : Scenario
    batch : int
        Copies run side by side.
    servo_factory : callable, optional
        ``factory(configs) -> bank`` (e.g. the PIL bank); default :class:`ijc_rt.core.servo.ServoBank`.
    """
    assert s.drives is not None and s.trajectory is not None and s.sensors is not None
    N = s.steps
    t = np.arange(N) * s.T
    q_d, qd_d, qdd_d, jerk_d = s.trajectory.sample(t)
    gear = np.asarray(s.drives.gear, float)
    b_bar = effective_inertia(s, q_d)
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
        servos.reset(np.tile(gear * q_d[0], batch))
    else:
        cfgs, gains = [], [None] * N_JOINTS
        servos = CentralizedController(c.type, s.arm, s.drives, batch, c.Kp, c.Kd, c.sat_u)

    def tile(x: np.ndarray) -> np.ndarray:
        return np.repeat((x * gear)[:, None, :], batch, axis=1)

    ref = Reference(tile(q_d), tile(qd_d), tile(qdd_d), tile(jerk_d))
    v_ff = computed_torque_voltage(s.arm, s.drives, b_bar, q_d, qd_d, qdd_d, c.computed_torque)
    v_ff = np.repeat(v_ff[:, None, :], batch, axis=1)
    dist = None
    if s.disturbances:
        dist = np.zeros((N, batch, N_JOINTS))
        for d in s.disturbances:
            on = (t >= d.time) & (t < d.until)
            dist[on, :, d.joint] += -d.torque / gear[d.joint]   # joint torque -> motor load
    return Built(s, plant, servos, ref, q_d, qd_d, qdd_d, v_ff, dist, gains, b_bar, cfgs, batch)
