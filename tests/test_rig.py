"""The fixed-rate rig: zero-order hold, one-sample delay, quantisation bounds,
batch independence, seeded noise."""
from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.linear_joint import LinearDrive, LinearJointPlant
from firmware_sim.plant import ManipulatorPlant
from firmware_sim.rig import Reference, SensorSuite, run_loop
from firmware_sim.sensors import Encoder, Quantizer
from firmware_sim.stanford import stanford_arm, stanford_drives
from ijc_rt import Limit, ServoBank, ServoConfig, SVFConfig
from ijc_rt.design.gains import Drive, design

T = 0.01
DRIVE = LinearDrive(k_m=9.9, T_m=0.1, Ra_over_kt=20.0)


def scheme2_cfg(zeta=0.8, **kw):
    g = design("scheme2", Drive(DRIVE.k_m, DRIVE.T_m), 15.0, zeta)
    return g.servo_config(T=T, svf=SVFConfig(wn=150.0), **kw)


def step_ref(n, B, J=1, amp=1.0):
    pos = np.zeros((n, B, J))
    pos[10:] = amp
    z = np.zeros_like(pos)
    return Reference(pos, z, z)


def test_command_changes_only_at_control_instants():
    """Inside every control period the RK4 sees one and the same drive input."""
    arm, drives = stanford_arm(), stanford_drives()
    plant = ManipulatorPlant(arm, drives, batch=1, dt_control=T, substep=0.0025,
                             q0=[0.0, 1.2, 0.6], warn_limits=False)
    seen: list[np.ndarray] = []
    orig = plant._derivatives

    def spy(q, qd, cur, drive_in, ext):
        seen.append(np.array(drive_in, copy=True))
        return orig(q, qd, cur, drive_in, ext)

    plant._derivatives = spy  # type: ignore[method-assign]
    cfg = ServoConfig(scheme="scheme2", K_P=10.0, K_V=0.5, T_V=0.05, sat_u=Limit.symmetric(150.0))
    bank = ServoBank(cfg, n=3)
    gear = np.asarray(drives.gear)
    bank.reset(gear * plant.q[0])
    n = 12
    q_d = np.tile(gear * np.array([0.05, 1.25, 0.62]), (n, 1, 1))
    z = np.zeros_like(q_d)
    log = run_loop(bank, plant, Reference(q_d, z, z), T)
    per = len(seen) // n
    assert per == 16          # 4 RK4 substeps x 4 stages per 10 ms period
    for k in range(n):
        block = np.stack(seen[k * per:(k + 1) * per])
        assert np.all(block == block[0])
        np.testing.assert_array_equal(block[0][0], np.clip(log.u_applied[k, 0], -150, 150))
    assert len(np.unique(log.u_applied[:, 0, 0])) > 5    # and it does change between periods


def test_delay_option_delays_by_exactly_one_period():
    n, B = 200, 1
    cfg = scheme2_cfg(zeta=0.5)
    logs = {}
    for delay in (False, True):
        bank = ServoBank(cfg, n=B)
        bank.reset(0.0)
        plant = LinearJointPlant(DRIVE, T=T, batch=B)
        logs[delay] = run_loop(bank, plant, step_ref(n, B), T, sensors=SensorSuite(delay=delay))
    d = logs[True]
    assert d.u_applied[0, 0, 0] == 0.0
    np.testing.assert_array_equal(d.u_applied[1:], d.u_cmd[:-1])
    np.testing.assert_array_equal(logs[False].u_applied, logs[False].u_cmd)
    # the delayed loop is a different (less damped) loop: it overshoots more
    assert d.pos.max() > logs[False].pos.max()


@pytest.mark.parametrize("cpr", [512, 4096, 1000.5])
def test_encoder_quantisation_bounded_by_half_a_count(cpr):
    n, B = 300, 2
    bank = ServoBank(scheme2_cfg(), n=B)
    bank.reset(0.0)
    plant = LinearJointPlant(DRIVE, T=T, batch=B)
    log = run_loop(bank, plant, step_ref(n, B, amp=3.3), T, sensors=SensorSuite(encoder_cpr=cpr))
    q = 2 * math.pi / cpr
    err = np.abs(log.pos_meas - log.pos)
    assert err.max() <= q / 2 * (1 + 1e-12)
    assert err.max() > q / 4                       # it does quantise
    counts = log.pos_meas / q
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)


def test_dac_and_tach_quantisation():
    n, B = 300, 1
    dac, tach = Quantizer(10, 5.0), Quantizer(8, 50.0)
    bank = ServoBank(scheme2_cfg(sat_u=Limit.symmetric(10.0)), n=B)
    bank.reset(0.0)
    plant = LinearJointPlant(DRIVE, T=T, batch=B)
    log = run_loop(bank, plant, step_ref(n, B, amp=20.0), T, sensors=SensorSuite(dac=dac, tach=tach))
    ideal = np.clip(log.u_cmd, -5.0, 5.0)
    assert np.all(np.abs(log.u_applied - ideal) <= dac.lsb / 2 + 1e-12)
    assert np.all(np.abs(log.u_applied) <= 5.0)
    v_ideal = np.clip(log.vel, -50.0, 50.0)
    assert np.all(np.abs(log.vel_meas - v_ideal) <= tach.lsb / 2 + 1e-12)
    assert (np.abs(log.u_cmd) > 5.0).any()         # the DAC range acted


def test_quantizer_rejects_bad_parameters():
    with pytest.raises(ValueError, match="bits"):
        Quantizer(0, 1.0)
    with pytest.raises(ValueError, match="full_scale"):
        Quantizer(12, -1.0)
    with pytest.raises(ValueError, match="counts_per_rev"):
        Encoder(0)


def test_scenarios_in_a_batch_are_independent_and_bit_identical():
    n = 150
    cfgs = [scheme2_cfg(), scheme2_cfg(sat_u=Limit.symmetric(1.0)), scheme2_cfg()]
    amps = np.array([1.0, 2.0, 0.5])
    pos = np.zeros((n, 3, 1))
    pos[10:] = amps[None, :, None]
    z = np.zeros_like(pos)
    bank = ServoBank(cfgs)
    bank.reset(0.0)
    batch = run_loop(bank, LinearJointPlant(DRIVE, T=T, batch=3), Reference(pos, z, z), T,
                     sensors=SensorSuite(encoder_cpr=2048))
    for b in range(3):
        one = ServoBank([cfgs[b]])
        one.reset(0.0)
        single = run_loop(one, LinearJointPlant(DRIVE, T=T, batch=1),
                          Reference(pos[:, b:b + 1], z[:, b:b + 1], z[:, b:b + 1]), T,
                          sensors=SensorSuite(encoder_cpr=2048))
        np.testing.assert_array_equal(single.u_cmd[:, 0], batch.u_cmd[:, b])
        np.testing.assert_array_equal(single.pos[:, 0], batch.pos[:, b])


def test_measurement_noise_is_seeded():
    n = 100

    def go(seed):
        bank = ServoBank(scheme2_cfg())
        bank.reset(0.0)
        return run_loop(bank, LinearJointPlant(DRIVE, T=T), step_ref(n, 1), T,
                        sensors=SensorSuite(pos_noise=1e-3, seed=seed))

    a, b, c = go(1), go(1), go(2)
    np.testing.assert_array_equal(a.pos_meas, b.pos_meas)
    assert not np.array_equal(a.pos_meas, c.pos_meas)
    assert np.std(a.pos_meas[:10] - a.pos[:10]) == pytest.approx(1e-3, rel=0.5)


def test_progress_bar_draws_on_a_terminal_or_a_given_stream_only(monkeypatch):
    import io
    import sys
    from firmware_sim.rig import Progress

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    for stream, drawn in ((io.StringIO(), False), (Tty(), True)):
        monkeypatch.setattr(sys, "stderr", stream)
        p = Progress(10, "run", min_time=0.0)
        p.update(4)
        p.close()
        assert bool(stream.getvalue()) is drawn, stream.getvalue()
    given = io.StringIO()                  # an explicit stream is the caller's choice: always drawn
    p = Progress(10, "run", stream=given, min_time=0.0)
    p.update(4)
    assert "50.0%" in given.getvalue()      # update(k): steps 0..k done, 5 of 10
