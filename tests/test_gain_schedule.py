"""Bumpless gain changes (``ijc_servo_set_gains``, the set_K! of DiscretePIDs.jl) and the
``controller.schedule`` scenario keys (shipped scenario ``gain_schedule``).

* the next period's command before sat_u is the one the old gains would give (the integrator
  re-scaled), for every fixed scheme and equivalent regulator, in both precisions;
* a rejected change (bad gain, more than the gains changed, adaptive) changes nothing, and a
  bank changes all its servos or none;
* the shipped scenario: at the payload grasp the bumpless switch moves the command by less
  than one DAC step, a plain re-initialisation by hundreds.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from ijc_rt import IjcConfigError
from ijc_rt import scenario as S
from ijc_rt.core.config import Limit, ServoConfig
from ijc_rt.core.constants import Err
from ijc_rt.core.servo import IN, ServoBank

PRECS = ("double", "float")
SCHEMES = {"scheme1": dict(K_P=40.0, T_P=0.2), "scheme2": dict(K_P=20.0, K_V=0.8, T_V=0.05),
           "scheme3": dict(K_P=20.0, K_V=30.0, K_A=0.01, T_A=0.02)}
NEW = {"scheme1": dict(K_P=55.0, T_P=0.15), "scheme2": dict(K_P=25.0, K_V=1.2, T_V=0.04),
       "scheme3": dict(K_P=22.0, K_V=36.0, K_A=0.015, T_A=0.03)}


def _cfg(scheme: str, gains: dict, equivalent: bool = False) -> ServoConfig:
    c = ServoConfig(scheme=scheme, T=0.01, sat_u=Limit.symmetric(10.0), **gains)
    return c.equivalent if equivalent else c


def _drive(bank: ServoBank, k: int) -> None:
    """A ramp reference and a lagging measured position: the integrators are well off 0."""
    t = 0.01 * k
    bank.inputs[:, IN.pos_d] = 0.5 * t
    bank.inputs[:, IN.vel_d] = 0.5
    bank.inputs[:, IN.pos] = 0.5 * t - 0.02 * np.sin(3 * t) - 0.01
    bank.inputs[:, IN.vel] = 0.5 - 0.06 * np.cos(3 * t)


@pytest.mark.parametrize("precision", PRECS)
@pytest.mark.parametrize("scheme", list(SCHEMES))
@pytest.mark.parametrize("equivalent", [False, True])
def test_next_command_is_the_old_gains_command(precision, scheme, equivalent):
    """u_unsat of the period after set_gains = that of the old gains for the same input, to
    rounding: the integrator enters u_unsat with weight 1, so the error is that of a few
    additions of terms |.| <= 10 V (double 1e-12 V, float 1e-5 V)."""
    old, new = _cfg(scheme, SCHEMES[scheme], equivalent), _cfg(scheme, NEW[scheme], equivalent)
    a, b = ServoBank(old, precision=precision), ServoBank(old, precision=precision)
    for k in range(40):
        _drive(a, k), _drive(b, k)
        a.step(), b.step()
    _drive(a, 40), _drive(b, 40)
    b.set_gains(new)
    ua, _ = a.step()
    ub, _ = b.step()
    tol = 1e-12 if precision == "double" else 1e-5
    assert abs(float(ub[0, 6]) - float(ua[0, 6])) <= tol
    assert abs(float(b.state_snapshot(0)["I"]) - float(a.state_snapshot(0)["I"])) > 1e-3  # re-scaled
    # and the new gains act from then on
    _drive(a, 41), _drive(b, 41)
    assert abs(float(b.step()[0][0, 6]) - float(a.step()[0][0, 6])) > 1e-4


def _state_bytes(bank: ServoBank) -> list[dict[str, float]]:
    return [bank.state_snapshot(i) for i in range(bank.n)]


@pytest.mark.parametrize("precision", PRECS)
def test_rejected_change_leaves_every_servo_untouched(precision):
    old = _cfg("scheme2", SCHEMES["scheme2"])
    bank = ServoBank([old, old], precision=precision)
    ref = ServoBank([old, old], precision=precision)            # never offered a change
    for k in range(10):
        _drive(bank, k), _drive(ref, k)
        bank.step(), ref.step()
    _drive(bank, 10), _drive(ref, 10)
    before = _state_bytes(bank)
    cases = [
        ([_cfg("scheme2", NEW["scheme2"]), _cfg("scheme2", dict(NEW["scheme2"], K_V=-1.0))], Err.K_V),
        ([_cfg("scheme2", NEW["scheme2"]), old.replace(T=0.02)], Err.GAINS),           # the period
        ([old, old.replace(sat_u=Limit.symmetric(5.0))], Err.GAINS),                    # a limit
        ([old, old.replace(safe_mode="value", safe_value=1.0)], Err.GAINS),             # the safe output
        ([old, _cfg("scheme3", SCHEMES["scheme3"])], Err.GAINS),                         # the scheme
    ]
    for cfgs, code in cases:
        with pytest.raises(IjcConfigError) as ei:
            bank.set_gains(cfgs)
        assert ei.value.code == code and "set_gains" in str(ei.value)
        assert _state_bytes(bank) == before                 # neither servo changed
    probe = ServoBank([old, old], precision=precision)
    for k in range(10):
        _drive(probe, k)
        probe.step()
    _drive(probe, 10)
    probe.set_gains([_cfg("scheme2", NEW["scheme2"])] * 2)
    assert _state_bytes(probe) != before                         # an accepted change does change it
    # gains and state as they were: the rejected bank steps bit-identically to the untouched one
    out, st = bank.step()
    rout, rst = ref.step()
    assert np.array_equal(out, rout) and np.array_equal(st, rst)


def test_adaptive_servo_refuses_a_gain_change():
    from ijc_rt.core.adaptive import AdaptiveConfig, adaptive_servo
    cfg = adaptive_servo(AdaptiveConfig(model=2), T=0.01)
    bank = ServoBank(cfg)
    with pytest.raises(IjcConfigError) as ei:
        bank.set_gains(cfg)
    assert ei.value.code == Err.GAINS


# ------------------------------------------------------------------ the scenario
def _u(variant: str, precision: str) -> tuple[np.ndarray, S.Scenario]:
    s = S.load(S.resolve("gain_schedule"), variant=variant)
    s.controller.precision = precision
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return S.run(s, progress=False).log.u_cmd[:, 0, :], s


@pytest.mark.parametrize("precision", PRECS)
def test_shipped_gain_schedule_is_bumpless_where_a_reinit_bumps(precision):
    """Until the grasp (period 75) all three variants command the same; at the grasp the
    bumpless switch commands what the old gains would (within one DAC step, measured 1e-8 V
    in float), the plain re-initialisation is off by more than 100 DAC steps (measured 1.9 V
    on joint 2: its integrator restarts at 0)."""
    ub, s = _u("bumpless", precision)
    ur, _ = _u("reinit", precision)
    uo, _ = _u("unscheduled", precision)
    k = int(np.ceil(s.payload.time / s.T - 1e-9))
    dac = float(np.min(s.sensor_spec.dac_range)) / 2 ** int(np.max(s.sensor_spec.dac_bits))  # one DAC step [V]
    assert np.array_equal(ub[:k], uo[:k]) and np.array_equal(ur[:k], uo[:k])
    assert np.max(np.abs(ub[k] - uo[k])) < dac
    assert np.max(np.abs(ur[k] - uo[k])) > 100 * dac
    assert np.max(np.abs(ub[k + 5:] - uo[k + 5:])) > 10 * dac          # the new gains do act


def test_schedule_keys_refuse_careless_input():
    base = {"scenario": {"name": "x", "duration": 1.0, "T": 0.01}, "plant": {"arm": "stanford"},
            "controller": {"scheme": "scheme3", "omega_n": 20.0, "zeta": 0.8, "accel_gain": 0.25,
                           "svf_zeta": 0.7, "svf_wn": 150.0, "vel_source": "tach"},
            "sensors": {"tach_bits": 14, "tach_range": 1000.0},
            "trajectory": {"start_cartesian": [0.0, -0.5, -0.5],
                           "segment": [{"kind": "line", "to": [0.325, 0.4, 0.5], "t0": 0.0, "t1": 1.0}]}}
    for ctl, match in (({"schedule": "payload"}, "needs a \\[payload\\]"),
                       ({"schedule": "time", "schedule_time": 5.0}, "after the run"),
                       ({"schedule": "sometimes"}, "schedule")):
        d = {**base, "controller": {**base["controller"], **ctl}}
        with pytest.raises(S.ScenarioError, match=match):
            S.run(S.from_dict(d, "<t>"), progress=False)


# ------------------------------------------------------------------ on the emulated MCU
def test_pil_set_gains_frame_bit_identical_and_transactional():
    """SET_GAINS on the target: the shipped schedule runs bit-identically to the host float
    build; a change the target refuses (one joint with a bad gain) leaves every joint's
    commands bit-identical to a bank never offered it."""
    from ijc_rt import pil
    if not pil.toolchain_available():
        import subprocess
        subprocess.run(["make", "-C", str(Path(__file__).resolve().parents[1]), "-s", "cross-toolchain"],
                       capture_output=True)
    assert pil.toolchain_available(), "arm-none-eabi-gcc / qemu-system-arm missing (make cross-toolchain)"
    pil.ensure_built()
    s = S.load(S.resolve("gain_schedule"), variant="bumpless")
    s.controller.precision = "float"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        host = S.run(s, progress=False).log
        tgt = S.run(s, progress=False, servo_factory=pil.servo_factory).log
    assert np.array_equal(host.u_cmd.astype(np.float32).view(np.uint32),
                          tgt.u_cmd.astype(np.float32).view(np.uint32))
    assert np.array_equal(host.status, tgt.status)
    old = _cfg("scheme2", SCHEMES["scheme2"])
    with pil.PilServoBank([old, old]) as b, pil.PilServoBank([old, old]) as ref:
        for k in range(10):
            _drive(b, k), _drive(ref, k)
            b.step(), ref.step()
        _drive(b, 10), _drive(ref, 10)
        with pytest.raises(IjcConfigError) as ei:
            b.set_gains([_cfg("scheme2", NEW["scheme2"]), _cfg("scheme2", dict(NEW["scheme2"], K_V=-1.0))])
        assert ei.value.code == Err.K_V and "servo 1" in str(ei.value) and "on target" in str(ei.value)
        with pytest.raises(IjcConfigError) as ei:
            b.set_gains([_cfg("scheme2", NEW["scheme2"]), old.replace(T=0.02)])
        assert ei.value.code == Err.GAINS
        for k in range(10, 14):
            _drive(b, k), _drive(ref, k)
            ob, sb = b.step()
            orf, srf = ref.step()
            assert np.array_equal(ob, orf) and np.array_equal(sb, srf)
    assert pil.live_emulators() == []
