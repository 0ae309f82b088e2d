"""Drives and the complete plant (ZOH + RK4) of firmware_sim."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from firmware_sim import stanford as S
from firmware_sim.arm import Link, SerialArm
from firmware_sim.drives import DriveParams, mean_effective_inertia
from firmware_sim.plant import ManipulatorPlant, PlantLimitWarning, motor_side_disturbance, validate_substeps

ARM = S.stanford_arm()
DRIVES = S.stanford_drives()
Q_HOME = np.array([0.2, np.pi / 2 - 0.3, 1.0])


def one_joint(b_v: float = 0.0, **drive_kw) -> tuple[SerialArm, DriveParams]:
    """A single vertical-axis revolute link (gravity along its axis): linear plant."""
    arm = SerialArm([Link("R", a=0.5, mass=4.0, com=(-0.2, 0.0, 0.0), inertia=(0.01, 0.2, 0.2))])
    kw = dict(R_a=1.5, K_t=0.1, K_B=0.1, J_m=2e-4, B_v=b_v, gear=100.0)
    kw.update(drive_kw)
    return arm, DriveParams(**kw)


# ---------------------------------------------------------------- ZOH / RK4 mechanics
@pytest.mark.parametrize(
    "dt, h, match",
    [(0.01, 0.003, "not an integer multiple"), (0.01, 0.02, "not an integer multiple"),
     (-0.01, 0.0025, "dt_control"), (0.01, 0.0, "substep"), (0.01, np.nan, "substep")],
)
def test_substep_validation(dt, h, match) -> None:
    with pytest.raises(ValueError, match=match):
        validate_substeps(dt, h)
    with pytest.raises(ValueError, match=match):
        ManipulatorPlant(ARM, DRIVES, dt_control=dt, substep=h)


def test_substep_tolerance_and_count() -> None:
    assert validate_substeps(0.01, 0.0025) == 4
    assert validate_substeps(0.01, 0.01 / 3) == 3
    assert validate_substeps(0.01 + 5e-12, 0.0025) == 4
    with pytest.raises(ValueError):
        validate_substeps(0.01 + 1e-7, 0.0025)
    p = ManipulatorPlant(ARM, DRIVES, q0=Q_HOME)
    p.step(np.zeros(3))
    assert p.t == pytest.approx(0.01, abs=1e-15)
    with pytest.raises(ValueError, match="integer multiple"):
        p.step(np.zeros(3), dt_control=0.011)


def test_batch_of_identical_scenarios_is_bit_identical_to_single_run() -> None:
    rng = np.random.default_rng(3)
    volts = rng.uniform(-20, 20, (30, 3))
    single = ManipulatorPlant(ARM, DRIVES, batch=1, q0=Q_HOME)
    quad = ManipulatorPlant(ARM, DRIVES, batch=4, q0=Q_HOME)
    for k, v in enumerate(volts):
        if k == 15:
            single.set_payload(S.CUBE_MASS, S.cube_inertia(S.CUBE_MASS, S.CUBE_SIDE))
            quad.set_payload(S.CUBE_MASS, S.cube_inertia(S.CUBE_MASS, S.CUBE_SIDE))
        single.step(v)
        quad.step(np.tile(v, (4, 1)))
    for b in range(4):
        np.testing.assert_array_equal(quad.q[b], single.q[0])
        np.testing.assert_array_equal(quad.qd[b], single.qd[0])
    assert not np.allclose(single.q[0], Q_HOME, atol=1e-3)  # it actually moved


def test_energy_conserved_by_rk4_pure_arm() -> None:
    """No drives, zero torque, no friction: 5 s of free motion under gravity."""
    links = [
        Link("R", 0.1, 0.3, 0.05, np.pi / 2, 3.0, (0.02, -0.1, 0.03), (0.06, 0.05, 0.04)),
        Link("R", -0.2, 0.05, 0.45, 0.3, 2.0, (-0.2, 0.01, 0.02), (0.01, 0.05, 0.05)),
        Link("R", 0.0, 0.02, 0.35, -np.pi / 3, 1.2, (-0.15, 0.0, 0.01), (0.008, 0.02, 0.02)),
    ]
    arm = SerialArm(links)
    p = ManipulatorPlant(arm, None, batch=2, q0=[[0.3, 1.0, -0.5], [1.0, -0.4, 2.0]], qd0=[[1.0, 0.0, 2.0], [0, 0, 0]])
    e0 = p.energy()
    swing = []
    for _ in range(500):
        p.step(np.zeros(3))
        swing.append(p.arm.kinetic_energy(p.q, p.qd))
    scale = np.ptp(np.array(swing), axis=0)  # energy exchanged between kinetic and potential
    assert np.all(scale > 1.0)
    np.testing.assert_array_less(np.abs(p.energy() - e0) / scale, 1e-5)


def test_energy_drift_grows_with_step_size() -> None:
    """Sanity of the previous tolerance: the check detects integration error."""
    arm = S.stanford_arm(gravity=(0, 0, 0))
    drifts = []
    for h in (0.01, 0.0025):
        p = ManipulatorPlant(arm, None, dt_control=0.01, substep=h, q0=[0, 1.2, 0.9], qd0=[3.0, 2.0, 0.0],
                             warn_limits=False)
        e0 = p.energy()
        for _ in range(100):
            p.step(np.zeros(3))
        drifts.append(abs(p.energy()[0] - e0[0]) / e0[0])
    assert drifts[0] > 20 * drifts[1]


# ---------------------------------------------------------------- drive models
@pytest.mark.parametrize("b_v", [0.0, 5e-3])
def test_single_joint_step_matches_first_order_motor_model(b_v: float) -> None:
    """docs/theory.md §1 M(s) = k_m / (s (1 + s T_m)) (exact for B_v = 0); thesis (A.10) for B_v > 0.

    RK4 error is 4th order: halving the substep must shrink it ~16x.
    """
    volts = 6.0
    t = np.arange(1, 101) * 0.01
    errors = []
    for h in (0.0025, 0.00125):
        arm, dr = one_joint(b_v)
        p = ManipulatorPlant(arm, dr, q0=[0.0], substep=h)
        d11 = arm.mass_matrix(np.zeros(1))[0, 0]
        alpha, beta = dr.subsystem_alpha_beta(d11)
        q = np.array([p.step([volts])[0][0, 0] for _ in t])
        exact = alpha[0] / beta[0] * volts * (t - (1 - np.exp(-beta[0] * t)) / beta[0])  # joint side
        np.testing.assert_allclose(q, exact, rtol=1e-5, atol=1e-12)
        errors.append(np.abs(q - exact).max())
        if b_v == 0.0:
            k_m, t_m = (x[0] for x in dr.first_order(d11))
            theta = dr.gear[0] * q  # motor side
            np.testing.assert_allclose(theta, k_m * volts * (t - t_m * (1 - np.exp(-t / t_m))), rtol=1e-5)
            np.testing.assert_allclose(p.motor_velocity()[0, 0], k_m * volts * (1 - np.exp(-1.0 / t_m)), rtol=1e-7)
    assert errors[0] > 10 * errors[1]


def test_inductance_adds_current_state_and_converges_to_quasi_static() -> None:
    arm, dr0 = one_joint(1e-3)
    _, dr1 = one_joint(1e-3, L_a=5e-4)
    p0, p1 = ManipulatorPlant(arm, dr0), ManipulatorPlant(arm, dr1, substep=2.5e-4)
    assert p1.inductive and not p0.inductive
    for _ in range(30):
        p0.step([5.0])
        p1.step([5.0])
    np.testing.assert_allclose(p1.qd, p0.qd, rtol=2e-3)
    np.testing.assert_allclose(p1.armature_current(), p0.armature_current(), rtol=2e-3)
    with pytest.raises(ValueError, match="too large for the stiffest drive mode"):
        ManipulatorPlant(arm, dr1, substep=0.0025)
    with pytest.raises(ValueError, match="L_a must be zero for all joints or positive"):
        S.stanford_drives(L_a=[1e-3, 0.0, 1e-3])


def test_current_control_is_torque_control_and_saturates() -> None:
    arm, dr = one_joint(0.0, control="current", G_i=2.0, i_max=3.0)
    p = ManipulatorPlant(arm, dr)
    inertia = arm.mass_matrix(np.zeros(1))[0, 0] + dr.reflected_inertia[0]
    p.step([1.0])
    np.testing.assert_allclose(p.qd[0, 0], 100 * 0.1 * 2.0 / inertia * 0.01, rtol=1e-12)
    p.step([10.0])  # 20 A requested, 3 A delivered
    np.testing.assert_allclose(p.armature_current(), [[3.0]])


def test_voltage_saturation_limits_stall_current() -> None:
    dr = S.stanford_drives(v_supply=24.0)
    p = ManipulatorPlant(ARM, dr, q0=Q_HOME)
    np.testing.assert_allclose(dr.armature_voltage([100.0, -100.0, 3.0]), [24.0, -24.0, 3.0])
    p.step([1e4, -1e4, 0.0])
    p.reset(Q_HOME)
    p._last_input = dr.armature_voltage(np.array([[1e4, -1e4, 0.0]]))
    np.testing.assert_allclose(p.armature_current(), [[24.0, -24.0, 0.0]])


def test_gravity_holding_voltage_keeps_arm_still() -> None:
    """Drive/plant sign conventions agree with required_voltage (inverse of the plant)."""
    v, i = DRIVES.required_voltage(ARM.gravity(Q_HOME), np.zeros(3), np.zeros(3))
    assert abs(v[1]) > 1.0
    p = ManipulatorPlant(ARM, DRIVES, q0=Q_HOME)
    for _ in range(50):
        p.step(v)
    np.testing.assert_allclose(p.q[0], Q_HOME, atol=1e-9)
    np.testing.assert_allclose(p.armature_current()[0], i, atol=1e-9)
    p.step(v * 0.9)
    assert p.qd[0, 1] * ARM.gravity(Q_HOME)[1] < 0  # less holding torque: sags (g is the holding torque)


def test_required_voltage_inverts_plant_acceleration() -> None:
    rng = np.random.default_rng(5)
    dr = S.stanford_drives(coulomb=[0.02, 0.03, 0.05], coulomb_speed=2.0)
    p = ManipulatorPlant(ARM, dr, batch=5, q0=Q_HOME + rng.uniform(-0.2, 0.2, (5, 3)), qd0=rng.uniform(-1, 1, (5, 3)))
    qdd = rng.uniform(-5, 5, (5, 3))
    v, _ = dr.required_voltage(ARM.rne(p.q, p.qd, qdd), p.qd, qdd)
    np.testing.assert_allclose(p.joint_acceleration(v), qdd, atol=1e-9)


def test_theory_helpers() -> None:
    arm, dr = one_joint(0.0)
    b = arm.mass_matrix(np.zeros(1))[0, 0]
    k_m, T_m = dr.first_order(b, friction=False)
    assert k_m[0] == pytest.approx(10.0)
    assert T_m[0] == pytest.approx(1.5 * (2e-4 + b / 1e4) / 0.01)
    # with viscous friction (the default) the common denominator is R_a B_v + K_B K_t
    _, dr_f = one_joint(0.003)
    k_f, T_f = dr_f.first_order(b)
    den = 1.5 * 0.003 + 0.1 * 0.1
    assert k_f[0] == pytest.approx(0.1 / den) and T_f[0] == pytest.approx(1.5 * (2e-4 + b / 1e4) / den)
    bbar = mean_effective_inertia(ARM, [-np.pi, 0.0, 0.1], [np.pi, np.pi, 1.27], samples=500)
    assert bbar[2] == pytest.approx(4.25)  # the boom's effective mass is constant
    assert 0.5 < bbar[0] < 2.9 and 1.0 < bbar[1] < 3.0
    with pytest.raises(ValueError, match="R_a must be > 0"):
        S.stanford_drives(R_a=0.0)
    with pytest.raises(ValueError, match="3 entries"):
        S.stanford_drives(R_a=[1.0, 2.0])
    q = np.stack([Q_HOME, Q_HOME])
    d = motor_side_disturbance(ARM, DRIVES.gear, q, 0 * q, 0 * q, bbar)
    np.testing.assert_allclose(d, ARM.gravity(q) / DRIVES.gear)


# ---------------------------------------------------------------- payload, sensors, limits
def test_masked_payload_applies_to_selected_scenarios_only() -> None:
    v, _ = DRIVES.required_voltage(ARM.gravity(Q_HOME), np.zeros(3), np.zeros(3))
    both = ManipulatorPlant(ARM, DRIVES, batch=2, q0=Q_HOME)
    loaded = ManipulatorPlant(ARM, DRIVES, batch=1, q0=Q_HOME)
    both.set_payload(S.CUBE_MASS, S.cube_inertia(S.CUBE_MASS, S.CUBE_SIDE), mask=[True, False])
    loaded.set_payload(S.CUBE_MASS, S.cube_inertia(S.CUBE_MASS, S.CUBE_SIDE))
    for _ in range(20):
        both.step(v)
        loaded.step(v)
    np.testing.assert_allclose(both.q[1], Q_HOME, atol=1e-9)  # unloaded: still held
    np.testing.assert_allclose(both.q[0], loaded.q[0], rtol=1e-12, atol=1e-12)
    assert both.q[0, 1] - Q_HOME[1] > 1e-3  # loaded boom droops (q2 grows towards horizontal-down)
    both.clear_payload()
    assert both.arm is both.base_arm


def test_motor_side_disturbance_is_a_load_torque() -> None:
    """``step(v, d)``: d at the motor shaft acts like −n·d at the joint (rig protocol)."""
    d = np.array([0.05, -0.02, 0.1])
    a = ManipulatorPlant(ARM, DRIVES, q0=Q_HOME)
    b = ManipulatorPlant(ARM, DRIVES, q0=Q_HOME)
    a.step(np.ones(3), d)
    b.step(np.ones(3), tau_ext=-DRIVES.gear * d)
    np.testing.assert_array_equal(a.q, b.q)
    c = ManipulatorPlant(ARM, DRIVES, q0=Q_HOME)
    c.step(np.ones(3))
    assert np.all((a.qd - c.qd) * d < 0)


def test_motor_side_sensors() -> None:
    p = ManipulatorPlant(ARM, DRIVES, q0=Q_HOME, qd0=[0.1, -0.2, 0.3])
    assert p.n_joints == 3
    np.testing.assert_array_equal(p.motor_state()[0], p.motor_position())
    np.testing.assert_allclose(p.motor_position(), [[20.0, 100 * Q_HOME[1], 82.9 * 1.0]])
    np.testing.assert_allclose(p.motor_velocity(), [[10.0, -20.0, 82.9 * 0.3]])


def test_limits_warn_but_do_not_clip() -> None:
    p = ManipulatorPlant(ARM, None, q0=[0.0, np.pi / 2, 0.11], qd0=[0.0, 0.0, -1.0])
    with pytest.warns(PlantLimitWarning, match="joint 3 left its stroke"):
        for _ in range(5):
            p.step(np.zeros(3))
    assert p.q[0, 2] < 0.1 - 0.03
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p.step(np.zeros(3))  # warned once per joint only


def test_input_shape_errors() -> None:
    p = ManipulatorPlant(ARM, DRIVES, batch=2)
    with pytest.raises(ValueError, match=r"u must have shape \(3,\) or \(2, 3\)"):
        p.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="drives have 1 joints but the arm has 3"):
        ManipulatorPlant(ARM, one_joint()[1])


# ---------------------------------------------------------------- thesis feasibility
def _minjerk(duration: float, t: np.ndarray):
    s = np.clip(t / duration, 0, 1)
    return 10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4) / duration, (
        60 * s - 180 * s**2 + 120 * s**3
    ) / duration**2


def _line(arm, p0, p1, duration):
    t = np.arange(0, duration + 1e-9, 0.0025)
    s, sd, sdd = _minjerk(duration, t)
    d = np.asarray(p1) - np.asarray(p0)
    q = S.ikine(np.asarray(p0) + s[:, None] * d, arm, continuous=True)
    jac = arm.jacobian(q)
    qd = np.linalg.solve(jac, (sd[:, None] * d)[..., None])[..., 0]
    qdd = np.linalg.solve(jac, (sdd[:, None] * d - arm.jacobian_dot_qd(q, qd))[..., None])[..., 0]
    return q, qd, qdd


def test_thesis_trajectories_feasible_with_default_drives() -> None:
    """Peak |v_a| along 5.2, 5.3 (both legs, loaded return) and 5.4.1 stays below 85 % of the supply."""
    cases = [
        (ARM, _line(ARM, (0.0, -0.5, -0.5), (0.325, 0.4, 0.5), 1.5), 113.4),
        (ARM, _line(ARM, (0.1, -0.5, -0.5), (1.1, 0.1, 0.0), 0.65), 74.6),
        (S.stanford_cube_payload(ARM), _line(ARM, (1.1, 0.1, 0.0), (0.1, -0.5, -0.5), 0.65), 77.1),
    ]
    t = np.arange(0, 0.6 + 1e-9, 0.0025)
    acc = np.where((t >= 0.2) & (t < 0.4), 39.3, np.where(t >= 0.4, -39.3, 0.0))
    vel = np.where(t < 0.2, 0, np.where(t < 0.4, 39.3 * (t - 0.2), 39.3 * (0.6 - t)))
    z = 0 * t
    q541 = np.stack([z, z + np.pi / 2, z + 1.27], -1)
    cases.append((ARM, (q541, np.stack([vel, z, z], -1), np.stack([acc, z, z], -1)), 64.9))
    for arm, (q, qd, qdd), expected_peak in cases:
        v, _ = DRIVES.required_voltage(arm.rne(q, qd, qdd), qd, qdd)
        peak = np.abs(v).max()
        assert peak == pytest.approx(expected_peak, abs=0.1)
        assert peak < 0.85 * S.V_SUPPLY_DEFAULT
    # with the classic shoulder offset the 5.2 line passes near the singular cylinder: infeasible
    classic = S.stanford_arm(d2=S.D2_CLASSIC)
    q, qd, qdd = _line(classic, (0.0, -0.5, -0.5), (0.325, 0.4, 0.5), 1.5)
    v, _ = DRIVES.required_voltage(classic.rne(q, qd, qdd), qd, qdd)
    assert np.abs(v).max() > S.V_SUPPLY_DEFAULT
