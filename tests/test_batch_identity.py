"""Batched simulation: the closed-form Stanford dynamics equal the generic RNE to
rounding, and a scenario's results are bit-identical alone or inside a batch."""
import warnings

import numpy as np
import pytest

from ijc_rt import scenario as sc
from firmware_sim.arm import Link, SerialArm
from firmware_sim.plant import ManipulatorPlant
from firmware_sim.rig import Reference, SensorSuite, run_loop
from firmware_sim.sensors import Quantizer
from firmware_sim.stanford import (ClosedFormDynamics, closed_form_dynamics, stanford_arm,
                                   stanford_cube_payload, stanford_drives)
from ijc_rt.core.servo import ServoBank

SCEN = "firmware_sim/scenarios/thesis_5_2.toml"


def rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("variant", ["origin", "com_tilted_gravity", "batched_payload", "cube"])
def test_closed_form_matches_generic_rne(variant):
    rng = np.random.default_rng(3)
    B = 400
    q = rng.uniform(-np.pi, np.pi, (B, 3))
    q[:, 2] = rng.uniform(0.05, 1.4, B)
    qd = rng.uniform(-4.0, 4.0, (B, 3))
    pay = rng.uniform(0.0, 8.0, B)
    arm = {"origin": lambda: stanford_arm(),
           "com_tilted_gravity": lambda: stanford_arm(inertia_ref="com", gravity=(1.5, -2.0, -9.5), d2=0.154),
           "batched_payload": lambda: stanford_cube_payload(stanford_arm(), pay),
           "cube": lambda: stanford_cube_payload(stanford_arm(tool_offset=0.05))}[variant]()
    cf = closed_form_dynamics(arm)
    assert isinstance(cf, ClosedFormDynamics)
    if variant == "batched_payload":   # the generic RNE stacks its own axis first: one arm per scenario
        parts = [stanford_cube_payload(stanford_arm(), m).dynamics_terms(q[i], qd[i]) for i, m in enumerate(pay)]
        M, h = np.stack([p[0] for p in parts]), np.stack([p[1] for p in parts])
    else:
        M, h = arm.dynamics_terms(q, qd)
    M2, h2 = cf.dynamics_terms(q, qd)
    assert rel(M2, M) <= 1e-12
    # h relative to each scenario's own magnitude (gravity + velocity terms)
    assert float(np.max(np.abs(h2 - h) / np.max(np.abs(h), axis=-1, keepdims=True))) <= 1e-12
    if variant != "batched_payload":    # single configuration, no batch axis
        M1, h1 = cf.dynamics_terms(q[0], qd[0])
        Mr, hr = arm.dynamics_terms(q[0], qd[0])
        assert M1.shape == (3, 3) and h1.shape == (3,)
        assert rel(M1, Mr) <= 1e-12 and rel(h1, hr) <= 1e-12


def test_closed_form_only_for_the_stanford_structure():
    two_r = SerialArm([Link("R", a=0.5, mass=1.0, com=(-0.25, 0, 0), inertia=(0.01, 0.02, 0.02)),
                       Link("R", a=0.4, mass=0.8, com=(-0.2, 0, 0), inertia=(0.01, 0.02, 0.02))])
    assert closed_form_dynamics(two_r) is None
    links = list(stanford_arm().links)
    links[0] = Link("R", 0.0, 0.0, 0.1, -np.pi / 2, 9.29, links[0].com, links[0].inertia)   # a != 0
    assert closed_form_dynamics(SerialArm(links)) is None


def test_plant_fast_path_matches_generic_path():
    """The fast RK4 (closed form, static drive) vs the generic RNE path of the plant."""
    arm, drives = stanford_arm(), stanford_drives()
    q0 = np.array([[0.1, 1.0, 0.6], [-0.4, 0.7, 0.9]])
    fast = ManipulatorPlant(arm, drives, batch=2, q0=q0, warn_limits=False)
    slow = ManipulatorPlant(arm, drives, batch=2, q0=q0, warn_limits=False)
    slow._cf_plain = None
    slow._derivatives = slow._derivatives   # an instance hook selects the generic path
    assert fast._fast_terms() is not None and slow._fast_terms() is None
    rng = np.random.default_rng(0)
    for _ in range(30):
        u = rng.uniform(-60, 60, (2, 3))
        fast.step(u)
        slow.step(u)
    assert rel(fast.q, slow.q) <= 1e-12 and rel(fast.qd, slow.qd) <= 1e-10
    np.testing.assert_allclose(fast.joint_acceleration(), slow.joint_acceleration(), rtol=1e-9, atol=1e-9)


# ----------------------------------------------------------------------------
# bit identity: alone vs inside a (heterogeneous) batch
# ----------------------------------------------------------------------------
N_STEPS = 60
K_PAY = 25
FIELDS = ("pos", "vel", "pos_meas", "vel_meas", "u_cmd", "u_unsat", "u_applied", "pos_est", "vel_est",
          "acc_est", "status")


def _variants():
    """Four different scenarios sharing plant type, drives and T: other gains, start
    offsets, disturbances and payloads."""
    s = sc.load(SCEN)
    b = sc.build(s, batch=1)
    gear = np.asarray(s.drives.gear, float)
    out = []
    for i in range(4):
        cfgs = [c.replace(K_P=c.K_P * (1.0 + 0.1 * i)) for c in b.configs]
        off = np.array([0.02 * i, -0.01 * i, 0.005 * i])
        ref = Reference(*(x[:N_STEPS] + (gear * off if j == 0 else 0.0) for j, x in
                          enumerate((b.ref.pos, b.ref.vel, b.ref.acc, b.ref.jerk))))
        dist = np.zeros((N_STEPS, 1, 3))
        dist[10 + 5 * i:, 0, i % 3] = 0.002 * (i + 1)
        out.append(dict(cfgs=cfgs, q0=b.q_d[0] + off, ref=ref, v_ff=b.v_ff[:N_STEPS], dist=dist,
                        payload=(2.0 * i, i % 2 == 1)))
    return s, out


def _run(s, vs):
    B = len(vs)
    plant = ManipulatorPlant(s.arm, s.drives, batch=B, dt_control=s.T, substep=s.substep,
                             q0=np.stack([v["q0"] for v in vs]), warn_limits=False)
    gear = np.asarray(s.drives.gear, float)
    bank = ServoBank([c for v in vs for c in v["cfgs"]])
    bank.reset(np.concatenate([gear * v["q0"] for v in vs]))
    cat = lambda x: np.concatenate(x, axis=1)  # noqa: E731
    ref = Reference(cat([v["ref"].pos for v in vs]), cat([v["ref"].vel for v in vs]),
                    cat([v["ref"].acc for v in vs]), cat([v["ref"].jerk for v in vs]))
    mass = np.array([v["payload"][0] for v in vs])
    mask = np.array([v["payload"][1] for v in vs])
    inertia = np.eye(3) * (mass[:, None, None] * 0.1 ** 2 / 6.0)

    def on_tick(k):
        if k == K_PAY:
            plant.set_payload(mass, inertia=inertia, mask=mask)

    sens = SensorSuite(encoder_cpr=4096, tach=Quantizer(14, 1000.0), dac=Quantizer(16, 150.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return run_loop(bank, plant, ref, s.T, sensors=sens, v_ff=cat([v["v_ff"] for v in vs]),
                        disturbance=cat([v["dist"] for v in vs]), on_tick=on_tick)


def test_scenario_alone_equals_its_slot_in_a_heterogeneous_batch():
    s, vs = _variants()
    batch = _run(s, vs)
    for i, v in enumerate(vs):
        alone = _run(s, [v])
        for f in FIELDS:
            a, b = getattr(alone, f)[:, 0], getattr(batch, f)[:, i]
            assert np.array_equal(a, b), f"scenario {i}: {f} differs alone vs in the batch"
    # the variants really are different runs
    assert not np.array_equal(batch.pos[:, 0], batch.pos[:, 3])


def test_scenario_run_batch_replicates_the_single_run():
    s = sc.load("firmware_sim/scenarios/thesis_5_3.toml")      # payload grasped mid-run
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        one = sc.run(s, batch=1, progress=False)
        many = sc.run(s, batch=3, progress=False)
    for f in FIELDS:
        for i in range(3):
            assert np.array_equal(getattr(one.log, f)[:, 0], getattr(many.log, f)[:, i]), f
    assert one.metrics == many.metrics
