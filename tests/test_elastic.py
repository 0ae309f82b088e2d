"""Series-elastic plants (firmware_sim.elastic): energy, statics, limits, reduced model, rig."""
from __future__ import annotations

import numpy as np
import pytest

from firmware_sim.elastic import (
    REDUCTION_RATIO, ElasticJointPlant, ElasticParams, ReducedElasticPlant, reduction_check,
    reduction_error, stanford_elastic_params,
)
from firmware_sim.plant import ManipulatorPlant
from firmware_sim.rig import Reference, run_loop
from firmware_sim.stanford import stanford_arm, stanford_drives
from ijc_rt import Limit, ServoBank, ServoConfig

ARM = stanford_arm()
DRIVES = stanford_drives()
J_REFL = np.asarray(DRIVES.reflected_inertia)          # (0.565, 2.33, 1.41)
Q0 = np.array([0.3, 1.0, 0.6])


def _max_energy_error(make, steps: int, u) -> float:
    p = make()
    e0 = p.energy()
    worst = 0.0
    for _ in range(steps):
        p.step(u)
        worst = max(worst, float(np.max(np.abs(p.energy() - e0))))
    return worst


@pytest.mark.parametrize("case", ["all_elastic_torque", "mixed_current_drive"])
def test_energy_conserved_to_rk4_order(case):
    """Unforced, undamped: E = link kinetic + gravity + rotor kinetic + spring is conserved;
    the error falls by >= 2^3.8 per halving of the step (RK4: order 4)."""
    def make(h):
        if case == "all_elastic_torque":
            el = ElasticParams(stiffness=(1e4, 1e4, 1e5), motor_inertia=J_REFL)
            return lambda: ElasticJointPlant(ARM, None, el, dt_control=0.01, substep=h, q0=Q0,
                                             qd0=[1.0, -0.5, 0.2], theta0=[0.31, 1.02, 0.601],
                                             thetad0=[0.5, 0.3, -0.1])
        drives = stanford_drives(B_v=0.0, control="current")      # zero current = zero torque
        el = ElasticParams(stiffness=(1e4, 1e4, np.inf))
        return lambda: ElasticJointPlant(ARM, drives, el, batch=2, dt_control=0.01, substep=h, q0=Q0,
                                         qd0=[[1.0, -0.5, 0.2], [0.0, 0.4, -0.3]],
                                         theta0=[0.31, 1.02], thetad0=[0.5, 0.3])
    errs = [_max_energy_error(make(h), 30, np.zeros(3)) for h in (2e-3, 1e-3, 5e-4)]
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert errs[-1] < 1e-4
    assert all(r >= 2**3.8 for r in ratios), (errs, ratios)


def test_reduced_model_energy_conserved():
    el = ElasticParams(stiffness=(1e4, 1e4, 1e5))
    u = Q0 + np.array([0.01, -0.02, 0.003])
    errs = []
    for h in (1e-3, 5e-4):
        p = ReducedElasticPlant(ARM, el, dt_control=0.01, substep=h, q0=Q0, qd0=[0.5, 0.2, -0.1])
        e0 = p.energy(u)
        worst = 0.0
        for _ in range(30):
            p.step(u)
            worst = max(worst, float(np.abs(p.energy(u) - e0).max()))
        errs.append(worst)
    assert errs[1] < 1e-5 and errs[0] / errs[1] >= 2**3.8, errs


def test_static_hold_is_an_exact_equilibrium():
    """θ = q + K⁻¹ g(q) with motor torque g(q): nothing moves (closed form of docs/theory.md §9)."""
    el = ElasticParams(stiffness=(1e4, 2e4, 1e5), motor_inertia=J_REFL)
    p = ElasticJointPlant(ARM, None, el, dt_control=0.01, substep=0.001, q0=Q0)
    g = ARM.gravity(Q0)
    np.testing.assert_allclose(p.theta[0], Q0 + g / np.array([1e4, 2e4, 1e5]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(p.spring_torque()[0], g, rtol=1e-12)
    for _ in range(100):
        p.step(g)
    np.testing.assert_allclose(p.q[0], Q0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(p.theta[0], Q0 + g / np.array([1e4, 2e4, 1e5]), rtol=0, atol=1e-9)


def test_very_stiff_springs_converge_to_the_rigid_arm():
    """Elastic joints 1, 2 with K -> inf follow ManipulatorPlant (same drives, voltages);
    the trajectory difference shrinks about like 1/K."""
    v = np.array([3.0, -2.0, 5.0])
    rigid = ManipulatorPlant(ARM, DRIVES, dt_control=0.01, substep=2.5e-4, q0=Q0, warn_limits=False)
    for _ in range(30):
        rigid.step(v)
    errs = []
    for K in (1e4, 1e5, 1e6):
        p = ElasticJointPlant(ARM, DRIVES, ElasticParams(stiffness=(K, K, np.inf)),
                              dt_control=0.01, substep=2.5e-4, q0=Q0)
        for _ in range(30):
            p.step(v)
        errs.append(float(np.max(np.abs(p.q - rigid.q))))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 2e-4 and errs[1] / errs[2] > 5.0, errs


def _reduction_setup():
    K = np.array([1e4, 1e4, 1e5])
    b = np.diagonal(ARM.mass_matrix(Q0))
    el = ElasticParams(stiffness=K, damping=0.1 * np.sqrt(K * b), motor_inertia=J_REFL)
    wa = reduction_check(ARM, Q0, el, J_REFL, 1.0)["omega_a"]
    amp = np.array([0.2, 0.2, 0.05])
    wu = 0.1 * wa.min()
    u0 = Q0 + ARM.gravity(Q0) / K
    return el, wa, amp, (lambda t: u0 + amp * (1.0 - np.cos(wu * t))), (lambda t: amp * wu * np.sin(wu * t))


#: The corrected reduced-vs-full table (issue 20 item 7): max link gap / motion (2 amp) at motor-loop bandwidths
#: 1, 2, 5, 10, 20 ω_a, the step-converged limit.  Both models hold their inputs over the step, so the entries
#: move at first order in it (halving 2.5e-4 -> 1.25e-4 -> 6.25e-5 -> 3.125e-5 s: 0.4482, 0.4817, 0.4985,
#: 0.5069 % at 20 ω_a, each step moving half the previous); Richardson's limit 2 x(h/2) - x(h) from the pair
#: (2.5e-4, 1.25e-4) equals the one from (6.25e-5, 3.125e-5) within 1e-6 (as a fraction): tolerance 5e-6.
REDUCTION_TABLE = [0.101949, 0.052012, 0.020883, 0.010375, 0.005152]


def test_reduced_model_converges_to_full_as_the_motor_loop_gets_fast():
    el, wa, amp, u, ud = _reduction_setup()
    ratios = np.array([1.0, 2.0, 5.0, 10.0, 20.0])
    rel = {h: (reduction_error(ARM, el, ratios[:, None] * wa, u, 0.3, Q0, step=h, ud_of_t=ud) / (2 * amp)).max(axis=1)
           for h in (2.5e-4, 1.25e-4)}
    lim = 2 * rel[1.25e-4] - rel[2.5e-4]
    assert lim == pytest.approx(REDUCTION_TABLE, abs=5e-6), lim
    assert np.all(np.diff(lim) < 0) and lim[-1] < lim[0] / 15, lim
    # the criterion (docs/decisions.md): the reduced model holds within 2 % from REDUCTION_RATIO x ω_a on
    assert lim[ratios == REDUCTION_RATIO][0] < 0.02 < lim[ratios == REDUCTION_RATIO / 2][0], lim
    with pytest.raises(ValueError, match="ud_of_t"):             # with spring damping u̇ is required
        reduction_error(ARM, el, wa[None, :], u, 0.01, Q0)
    chk = reduction_check(ARM, Q0, el, J_REFL, REDUCTION_RATIO * wa)
    assert np.all(chk["holds"]) and not np.any(reduction_check(ARM, Q0, el, J_REFL, wa)["holds"])
    np.testing.assert_allclose(chk["omega_r"], wa * np.sqrt(1 + np.diagonal(ARM.mass_matrix(Q0)) / J_REFL))
    # decisions.md: Stanford arm at Q0, joints 1, 2 and the prismatic spring
    c = reduction_check(ARM, Q0, stanford_elastic_params(True), J_REFL, 1.0)
    assert list(np.round(c["omega_a"])) == [105, 112, 153] and list(np.round(c["omega_r"])) == [170, 130, 307]


def test_rig_servos_the_motor_position_of_an_elastic_arm():
    """The existing rig and ServoBank run on the elastic plant unchanged: scheme 2 on the
    motor position brings n θ to the reference; the link sits at θ − K⁻¹ g (spring statics)."""
    el = stanford_elastic_params(prismatic_spring=True, damping=20.0)
    plant = ElasticJointPlant(ARM, DRIVES, el, dt_control=0.01, substep=0.0025, q0=Q0)
    gear = np.asarray(DRIVES.gear)
    bank = ServoBank(ServoConfig(scheme="scheme2", K_P=10.0, K_V=0.5, T_V=0.05, sat_u=Limit.symmetric(150.0)), n=3)
    bank.reset(plant.motor_state()[0][0])
    N = 400
    target = gear * (Q0 + np.array([0.2, -0.1, 0.05]))
    pos = np.broadcast_to(target, (N, 1, 3)).copy()
    z = np.zeros_like(pos)
    log = run_loop(bank, plant, Reference(pos, z, z), 0.01)
    # joints 1, 2 settle; the generic gains leave joint 3 (prismatic) lightly damped, as on
    # the rigid arm, so only its bound is checked
    np.testing.assert_allclose(log.pos[-1, 0, :2], target[:2], atol=2e-3 * np.abs(target).max())
    assert abs(log.pos[-1, 0, 2] - target[2]) < 0.5
    np.testing.assert_allclose(plant.motor_state()[0][0], gear * plant.motor_positions()[0])
    g = ARM.gravity(plant.q)[0]
    np.testing.assert_allclose(plant.q[0, :2], plant.theta[0, :2] - g[:2] / el.stiffness[:2], atol=1e-4)


@pytest.mark.parametrize("kwargs, field", [
    ({"stiffness": (-1.0, 1.0)}, "stiffness"),
    ({"stiffness": (1.0, 1.0), "damping": (np.nan, 0.0)}, "damping"),
    ({"stiffness": (1.0, np.inf), "damping": (0.0, 1.0)}, "damping"),
    ({"stiffness": (1.0, 1.0), "link_viscous": -1.0}, "link_viscous"),
    ({"stiffness": (1.0, 1.0), "motor_inertia": (0.0, 1.0)}, "motor_inertia"),
])
def test_elastic_params_errors_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ElasticParams(**kwargs)


def test_plant_refuses_a_step_too_large_for_the_spring():
    with pytest.raises(ValueError, match=r"stiffness\[0\]"):
        ElasticJointPlant(ARM, DRIVES, ElasticParams(stiffness=(1e7, 1e4, np.inf)), substep=0.0025, q0=Q0)
    with pytest.raises(ValueError, match="motor_inertia"):
        ElasticJointPlant(ARM, None, ElasticParams(stiffness=(1e4, 1e4, np.inf)), q0=Q0)
    with pytest.raises(ValueError, match="theta0"):
        ElasticJointPlant(ARM, DRIVES, stanford_elastic_params(), q0=Q0, theta0=[0.0, 0.0, 0.0])
