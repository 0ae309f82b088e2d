"""The joint servo (ijc_servo_*, ``ijc_rt.ServoBank``): schemes, feedforward, faults,
closed-loop equivalents (docs/theory.md §2, 5).

* hand-computed steps of every scheme (all-zero case, zero error at an offset,
  scheme 1 = hand PI, schemes 2 and 3, voltage limit, decentralized feedforward);
* properties (hypothesis): any scheme, random valid configs, random finite inputs ->
  finite output within sat_u; any non-finite or |x| > input_max input -> fault bit
  St.FAULT, the documented safe output, finite state, latched until reset;
* fault corner cases (reset values, latch, hold);
* closed loop on the linear drive: nested schemes equal their equivalent regulators,
  zero steady-state error for a constant disturbance, the 1/X_R scaling of the peak
  disturbance error, the voltage limit respected.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy import signal

import ijc_rt as ij
from firmware_sim.linear_joint import LinearDrive
from ijc_rt import Limit, SVFConfig, ServoBank, ServoConfig
from ijc_rt.core.constants import St
from ijc_rt.design.gains import Drive, design
from ijc_rt.core.servo import IN, IN_BASE, IN_FIELDS

from helpers import DT, PRECISIONS, TOL_EXACT, approx, closed_loop, r, examples


# --------------------------------------------------------------------------
# hand-computed steps (arithmetic written next to each expectation)
# --------------------------------------------------------------------------
ALL_SCHEMES = ["scheme1", "scheme2", "scheme3", "pi", "pid", "pidd2"]


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("scheme", ALL_SCHEMES)
@pytest.mark.parametrize("ff", ["none", "decentralized"])
def test_servo_all_zero(scheme, ff, precision):
    """AllZeroCase: zero error, zero references, zero feedforward -> exactly 0 V."""
    kw = dict(sat_v=Limit(-5, 5, rate=100), sat_a=Limit(-50, 50)) if scheme == "scheme3" else {}
    if scheme == "scheme2":
        kw = dict(sat_v=Limit(-5, 5))
    cfg = ServoConfig(scheme=scheme, ff_mode=ff, **kw)
    bank = ServoBank(cfg, n=3, precision=precision)
    for _ in range(50):
        out, st = bank.step(np.zeros((3, 7)))
        assert (out == 0.0).all(), out
        assert (st == 0).all()


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("scheme", ALL_SCHEMES)
def test_servo_zero_error_at_offset(scheme, precision):
    """At rest at pos = pos_d = 0.3 rad (filter reset there) the command stays ~0."""
    bank = ServoBank(ServoConfig(scheme=scheme), precision=precision)
    bank.reset(0.3)
    x = np.zeros((1, 7))
    x[0, 0] = x[0, 2] = 0.3
    for _ in range(30):
        out, st = bank.step(x)
        assert abs(out[0, 0]) <= 1e3 * TOL_EXACT[precision]
        assert out[0, 1] == pytest.approx(0.3, rel=1e2 * TOL_EXACT[precision])
        assert st[0] == 0


@pytest.mark.parametrize("precision", PRECISIONS)
def test_servo_scheme1_equals_hand_pi(precision):
    # scheme 1, K_P=2, T_P=0.5, k_tp=1, T=0.01, pos = 0, pos_d = 1: the PI sees k_tp e = 1
    # -> the PI steps above: 1.01, 1.03, 1.05
    bank = ServoBank(ServoConfig(scheme="scheme1", K_P=2.0, T_P=0.5, T=0.01), precision=precision)
    x = np.zeros((1, 7))
    x[0, 2] = 1.0
    u = [float(bank.step(x)[0][0, 0]) for _ in range(3)]
    assert u == approx([1.01, 1.03, 1.05], precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_servo_scheme2_steps(precision):
    # scheme 2, K_P=3, k_tp=1, K_V=2, T_V=0.5, T=0.01; pos = 0 (estimates 0), pos_d = 1:
    # u_P = K_P k_tp e = 3 -> velocity PI input 3 - k_tv * 0 = 3 -> u = 3 (1.01, 1.03, 1.05)
    cfg = ServoConfig(scheme="scheme2", K_P=3.0, K_V=2.0, T_V=0.5, T=0.01)
    bank = ServoBank(cfg, precision=precision)
    x = np.zeros((1, 7))
    x[0, 2] = 1.0
    rows = [bank.step(x)[0][0].copy() for _ in range(3)]
    assert [r[0] for r in rows] == approx([3.03, 3.09, 3.15], precision)
    assert [r[4] for r in rows] == approx([3.0] * 3, precision)        # ref_v
    # with sat_v = [-2, 2]: u_P = 3 limited to 2 -> u = 2 (1.01, 1.03, 1.05), sat_v_hi bit
    bank = ServoBank(cfg.replace(sat_v=Limit(-2, 2)), precision=precision)
    rows, sts = [], []
    for _ in range(3):
        out, st = bank.step(x)
        rows.append(out[0].copy())
        sts.append(int(st[0]))
    assert [r[0] for r in rows] == approx([2.02, 2.06, 2.10], precision)
    assert all(s & St.SAT_V_HI for s in sts)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_servo_scheme3_steps(precision):
    # scheme 3, K_P=3, K_V=2, K_A=2, T_A=0.5: u_P = 3, u_V = K_V (3 - 0) = 6,
    # acceleration PI input 6 - k_ta * 0 = 6 -> u = 6 (1.01, 1.03, 1.05) = 6.06, 6.18, 6.30
    cfg = ServoConfig(scheme="scheme3", K_P=3.0, K_V=2.0, K_A=2.0, T_A=0.5, T=0.01)
    bank = ServoBank(cfg, precision=precision)
    x = np.zeros((1, 7))
    x[0, 2] = 1.0
    rows = [bank.step(x)[0][0].copy() for _ in range(3)]
    assert [r[0] for r in rows] == approx([6.06, 6.18, 6.30], precision)
    assert [r[5] for r in rows] == approx([6.0] * 3, precision)        # ref_a


@pytest.mark.parametrize("precision", PRECISIONS)
def test_servo_voltage_limit_and_fault(precision):
    # scheme 1 with K_P=2, T_P=0.5 and pos_d = 10: PI input 10 -> u = 10.1 -> sat_u 10 V
    bank = ServoBank(ServoConfig(scheme="scheme1", K_P=2.0, T_P=0.5), precision=precision)
    x = np.zeros((1, 7))
    x[0, 2] = 10.0
    out, st = bank.step(x)
    assert out[0, 0] == 10.0 and out[0, 6] == approx(10.1, precision)
    assert st[0] & St.SAT_U_HI
    x[0, 1] = math.nan                       # the (unused) tachometer column still counts
    out, st = bank.step(x)
    assert out[0, 0] == 0.0 and st[0] & St.FAULT and st[0] & St.FAULT_INPUT


@pytest.mark.parametrize("precision", PRECISIONS)
def test_servo_feedforward_scheme2(precision):
    # scheme 2 with feedforward, k_tv=1, K_P=3, K_V=2, T_V=0.5, ff_k_m=4, T=0.01; zero error,
    # estimates 0 (pos = 0), vel_d = 0.5, acc_d = 8:
    # u_P = 0 + k_tv vel_d = 0.5;  PI input = 0.5 - 0 + acc_d/(k_m K_V) = 0.5 + 8/8 = 1.5
    # -> u = 1.5 * 1.01 = 1.515
    cfg = ServoConfig(scheme="scheme2", K_P=3.0, K_V=2.0, T_V=0.5, ff_mode="decentralized",
                      ff_k_m=4.0, T=0.01, svf=SVFConfig())
    bank = ServoBank(cfg, precision=precision)
    x = np.zeros((1, 7))
    x[0, 3], x[0, 4] = 0.5, 8.0
    out, _ = bank.step(x)
    assert out[0, 0] == approx(1.515, precision)
    assert out[0, 4] == approx(0.5, precision)


# --------------------------------------------------------------------------
# properties (hypothesis), both precisions
# --------------------------------------------------------------------------
BIG = {"double": 1e300, "float": 1e30}          # finite, huge for the precision
SCHEMES = ["scheme1", "scheme2", "scheme3", "pi", "pid", "pidd2"]


@st.composite
def servo_config(draw, scheme):
    T = draw(st.floats(1e-3, 0.02))
    lo = -draw(st.floats(0.5, 24.0))
    hi = draw(st.floats(0.5, 24.0))
    sat_u = draw(st.sampled_from([None, Limit(lo, hi), Limit(lo, hi, rate=draw(st.floats(10.0, 1e4)))]))
    kw = {}
    if scheme in ("scheme2", "scheme3") and draw(st.booleans()):
        kw["sat_v"] = Limit(-draw(st.floats(1, 100)), draw(st.floats(1, 100)),
                            rate=draw(st.sampled_from([0.0, 500.0])))
    if scheme == "scheme3" and draw(st.booleans()):
        kw["sat_a"] = Limit(-draw(st.floats(10, 1e4)), draw(st.floats(10, 1e4)))
    safe = draw(st.sampled_from(["zero", "hold", "value"]))
    safe_value = draw(st.floats(lo, hi)) if sat_u is not None else draw(st.floats(-5, 5))
    return ServoConfig(
        scheme=scheme, T=T,
        k_tp=draw(st.floats(0.5, 2.0)), k_tv=draw(st.floats(0.5, 2.0)), k_ta=draw(st.floats(0.01, 1.0)),
        K_P=draw(st.floats(0.5, 200.0)), T_P=draw(st.floats(0.01, 2.0)),
        K_V=draw(st.floats(0.1, 50.0)), T_V=draw(st.floats(0.0, 1.0)),
        K_A=draw(st.floats(1e-3, 1.0)), T_A=draw(st.floats(0.0, 1.0)),
        disc=draw(st.sampled_from(["tustin", "backward_euler"])),
        aw=draw(st.sampled_from(["clamp", "backcalc", "none"])), Tt=T * draw(st.floats(1.0, 50.0)),
        sat_u=sat_u,
        svf=SVFConfig(wn=draw(st.floats(0.05, 3.0)) / T, zeta=draw(st.floats(0.3, 2.0)),
                      disc=draw(st.sampled_from(["tustin", "zoh"])),
                      input=draw(st.sampled_from(["position", "velocity"]))),
        vel_source=draw(st.sampled_from(["svf", "tach"])),
        ff_mode=draw(st.sampled_from(["none", "decentralized"])),
        ff_k_m=draw(st.floats(0.1, 10.0)), ff_T_m=draw(st.floats(0.01, 1.0)),
        safe_mode=safe, safe_value=safe_value,
        input_max=draw(st.sampled_from([1e3, 1e6])), **kw)


bank_configs = st.tuples(*[servo_config(s) for s in SCHEMES])


def _check_limits(out, cfgs, precision):
    for i, c in enumerate(cfgs):
        if c.sat_u is not None:
            assert r(c.sat_u.lo, precision) <= out[i, 0] <= r(c.sat_u.hi, precision), (i, out[i, 0])


def _state_finite(bank):
    for i in range(bank.n):
        snap = bank.state_snapshot(i)
        assert all(math.isfinite(v) for k, v in snap.items() if k != "fault"), snap


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=examples(15))
@given(cfgs=bank_configs, seed=st.integers(0, 2**32 - 1), scale=st.sampled_from([1e-3, 1.0, 100.0, 1.0]))
def test_servo_finite_inputs_finite_bounded_output(precision, cfgs, seed, scale):
    bank = ServoBank(list(cfgs), precision=precision)
    rng = np.random.default_rng(seed)
    lim = np.array([c.input_max for c in cfgs])[:, None]
    for k in range(150):
        x = rng.standard_normal((bank.n, len(IN_FIELDS))) * scale
        if k % 37 == 5:                           # occasional full-range samples
            x = rng.uniform(-1, 1, x.shape) * lim
        x = np.clip(x, -lim, lim)
        out, st_ = bank.step(x)
        assert np.all(np.isfinite(out))
        assert not np.any(st_ & St.FAULT_ANY), [hex(s) for s in st_]
        _check_limits(out, cfgs, precision)
    _state_finite(bank)


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=examples(15))
@given(cfgs=bank_configs, seed=st.integers(0, 2**32 - 1), n_good=st.integers(1, 40),
       col=st.integers(0, len(IN_BASE) - 1),    # the columns every fixed-gain scheme reads
       bad=st.sampled_from(["nan", "inf", "-inf", "over", "-over", "huge"]))
def test_servo_fault_latch_and_safe_output(precision, cfgs, seed, n_good, col, bad):
    bank = ServoBank(list(cfgs), precision=precision)
    rng = np.random.default_rng(seed)
    n = bank.n
    last = np.zeros(n)
    for _ in range(n_good):
        out, st_ = bank.step(rng.standard_normal((n, len(IN_FIELDS))))
        assert not np.any(st_ & St.FAULT_ANY)
        last = out[:, 0].astype(float).copy()
    x = rng.standard_normal((n, len(IN_FIELDS)))
    for i, c in enumerate(cfgs):
        x[i, col] = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf,
                     "over": 1.5 * c.input_max, "-over": -1.5 * c.input_max,
                     "huge": BIG[precision]}[bad]
    expected = np.array([0.0 if c.safe_mode == "zero" else (last[i] if c.safe_mode == "hold" else r(c.safe_value, precision))
                         for i, c in enumerate(cfgs)])
    out, st_ = bank.step(x)
    assert np.all(st_ & St.FAULT) and np.all(st_ & St.FAULT_INPUT), [hex(s) for s in st_]
    np.testing.assert_array_equal(out[:, 0], expected)
    assert np.all(np.isfinite(out))
    _state_finite(bank)
    # latched: good inputs keep the safe output until reset
    for _ in range(5):
        out, st_ = bank.step(rng.standard_normal((n, len(IN_FIELDS))))
        assert np.all(st_ & St.FAULT)
        np.testing.assert_array_equal(out[:, 0], expected)
    assert np.all(bank.faults & St.FAULT_INPUT)
    bank.reset(0.0)
    assert not np.any(bank.faults)
    out, st_ = bank.step(rng.standard_normal((n, len(IN_FIELDS))))
    assert not np.any(st_ & St.FAULT_ANY)
    assert np.all(np.isfinite(out))
    _check_limits(out, cfgs, precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_servo_reads_and_checks_only_its_columns(precision):
    """A fixed-gain scheme does not read the bus: garbage there changes nothing
    (outputs bit-identical to a clean bus).  The adaptive scheme with model 1
    (bus_pos) / 3 (bus_vel) checks the first n_joints bus entries it reads."""
    from ijc_rt.core.adaptive import AdaptiveConfig
    rng = np.random.default_rng(3)
    x = rng.standard_normal((6, len(IN_FIELDS))) * 0.1
    dirty = x.copy()
    dirty[:, IN.bus_pos0:] = np.nan
    cfgs = [servo_config_fixed(s) for s in SCHEMES]
    a, b = ServoBank(cfgs, precision=precision), ServoBank(cfgs, precision=precision)
    for _ in range(5):
        oa, sa = a.step(x)
        ob, sb = b.step(dirty)
        assert np.array_equal(oa, ob) and np.array_equal(sa, sb) and not (sa & St.FAULT_ANY).any()
    for model, first in ((1, int(IN.bus_pos0)), (3, int(IN.bus_vel0))):
        cfg = ServoConfig(scheme="adaptive", adaptive=AdaptiveConfig(model=model, n_joints=3, joint=0))
        for col, faults in ((first + 1, True), (first + 2, True), (first + 4, False)):
            bank = ServoBank(cfg, precision=precision)
            y = np.zeros((1, len(IN_FIELDS)))
            y[0, col] = np.nan
            assert bool(bank.step(y)[1][0] & St.FAULT_INPUT) == faults, (model, col)


def servo_config_fixed(scheme):
    """A valid fixed-gain config of ``scheme`` (velocity limit where the scheme has one)."""
    return ServoConfig(scheme=scheme, sat_v=Limit(-5, 5) if scheme in ("scheme2", "scheme3") else None)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_servo_input_max_boundary(precision):
    """|x| == input_max is accepted, the next representable value above is a fault."""
    cfg = ServoConfig(input_max=1e3)
    for col in range(len(IN_BASE)):          # the seven columns every scheme reads
        bank = ServoBank(cfg, precision=precision)
        x = np.zeros((1, len(IN_FIELDS)))
        x[0, col] = -1e3
        assert not bank.step(x)[1][0] & St.FAULT_ANY
        dt = DT[precision]
        x[0, col] = float(np.nextafter(dt(1e3), dt(np.inf)))
        assert bank.step(x)[1][0] & St.FAULT_INPUT


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("safe", ["zero", "hold", "value"])
def test_servo_numeric_fault_latched_until_reset(precision, safe):
    """In-range inputs whose intermediates overflow: FAULT_NUMERIC | FAULT, the sample is
    discarded (state finite and unchanged), the safe output is held until reset."""
    kp = 1e30 if precision == "float" else 1e300   # largest accepted scale (IJC_SIG_MAX)
    cfg = ServoConfig(scheme="scheme1", K_P=kp, input_max=1e12, safe_mode=safe, safe_value=-1.5)
    bank = ServoBank(cfg, precision=precision)
    x = np.zeros((1, 7))
    x[0, 2] = 1e-30                                  # tiny error: u = K_P * 1e-30 * ... finite
    out, st_ = bank.step(x)
    assert not st_[0] & St.FAULT_ANY
    good_u = float(out[0, 0])
    snap = bank.state_snapshot()
    x[0, 2] = 1e11
    out, st_ = bank.step(x)
    assert st_[0] & St.FAULT and st_[0] & St.FAULT_NUMERIC and not st_[0] & St.FAULT_INPUT
    expected = {"zero": 0.0, "hold": good_u, "value": -1.5}[safe]
    assert out[0, 0] == expected
    after = bank.state_snapshot()
    assert after["I"] == snap["I"] and after["svf_x0"] == snap["svf_x0"]
    x[0, 2] = 0.0
    for _ in range(3):
        out, st_ = bank.step(x)
        assert st_[0] & St.FAULT_NUMERIC and out[0, 0] == expected
    bank.reset(0.0)
    out, st_ = bank.step(x)
    assert not st_[0] & St.FAULT_ANY and np.isfinite(out).all()


# --------------------------------------------------------------------------
# fault corner cases: reset values, latch, safe output
# --------------------------------------------------------------------------
@pytest.mark.parametrize("precision,bad", [("double", 1e300), ("double", float("nan")),
                                           ("float", -3e38), ("float", float("inf"))])
def test_reset_outside_input_range_starts_at_zero_and_stays_healthy(precision, bad):
    bank = ServoBank(ServoConfig(scheme="scheme3", input_max=1e6), precision=precision)
    bank.reset(bad)
    out, st = bank.step(np.zeros(7))
    assert st[0] == 0                       # no numeric fault from an absurd filter start
    assert np.all(np.isfinite(out))
    assert out[0, 1] == 0.0                 # position estimate started at 0, not at the bad value


def test_fault_latches_until_reset_and_holds_last_good_when_asked():
    bank = ServoBank(ServoConfig(scheme="scheme2", safe_mode="hold"))
    bank.reset(0.0)
    u_good = None
    for k in range(5):
        out, st = bank.step([0.0, 0, 0.1 * (k + 1), 0, 0, 0, 0])
        u_good = float(out[0, 0])
    out, st = bank.step([np.nan, 0, 0.5, 0, 0, 0, 0])
    assert st[0] & St.FAULT and st[0] & St.FAULT_INPUT
    assert out[0, 0] == u_good
    out, st = bank.step([0.0, 0, 0.5, 0, 0, 0, 0])     # valid again: still latched
    assert st[0] & St.FAULT and out[0, 0] == u_good
    bank.reset(0.0)
    out, st = bank.step([0.0, 0, 0.5, 0, 0, 0, 0])
    assert st[0] == 0 and out[0, 0] != u_good


# --------------------------------------------------------------------------
# closed loop on the linear drive: equivalents, disturbance rejection, limits
# --------------------------------------------------------------------------
DRIVE = LinearDrive(k_m=9.9, T_m=0.1, Ra_over_kt=20.0)
DRV = Drive(DRIVE.k_m, DRIVE.T_m)
T = 0.01


def cfg_for(scheme: str, wn: float, zeta: float = 0.7, g: float = 0.5, **kw) -> ServoConfig:
    X_R = wn * wn * (1.0 + g) / DRV.k_m if scheme == "scheme3" else None
    gains = design(scheme, DRV, wn, zeta, X_R=X_R)
    return gains.servo_config(T=T, sat_u=None, svf=SVFConfig(wn=min(10 * wn, 250.0)), **kw)


@pytest.mark.parametrize("precision,tol", [("double", 1e-9), ("float", 1e-4)])
@pytest.mark.parametrize("scheme,wn", [("scheme1", 4.0), ("scheme2", 20.0), ("scheme3", 15.0)])
def test_nested_equals_equivalent_regulator_open_loop(scheme, wn, precision, tol):
    """Fed the same measurements and references, both forms output the same
    voltages when nothing saturates (feedforward off: derivative on measurement)."""
    rng = np.random.default_rng(1)
    n = 400
    cfg = cfg_for(scheme, wn)
    bank = ServoBank([cfg, cfg.equivalent], precision=precision)
    bank.reset(0.0)
    pos = np.cumsum(rng.normal(0, 0.01, n))
    pos_d = np.where(np.arange(n) > 50, 1.0, 0.0) + 0.1 * np.sin(np.arange(n) * 0.05)
    u = np.empty((n, 2))
    for k in range(n):
        bank.inputs[:, 0] = pos[k]
        bank.inputs[:, 2] = pos_d[k]
        out, status = bank.step()
        assert not status.any()
        u[k] = out[:, 0]
    scale = np.max(np.abs(u[:, 0]))
    assert scale > 0.1
    np.testing.assert_allclose(u[:, 1], u[:, 0], rtol=0, atol=tol * scale)


@pytest.mark.parametrize("scheme,wn", [("scheme1", 4.0), ("scheme2", 20.0), ("scheme3", 15.0)])
def test_nested_equals_equivalent_regulator_closed_loop_with_feedforward(scheme, wn):
    """Closed loop with decentralized feedforward on a smooth (quintic) move:
    scheme 1 and PI are the same law exactly; for schemes 2 and 3 the
    regulator's voltage feedforward (vel_d + T acc_d)/k_m replaces the PI's
    discrete integral of acc_d, so they agree to the Tustin integration
    error of the reference (bounded here by 1e-3 of the peak voltage)."""
    n = 200
    t = np.arange(n) * T
    tf = 1.0
    s = np.clip(t / tf, 0, 1)
    pos_d = 2.0 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    vel_d = 2.0 * (30 * s**2 - 60 * s**3 + 30 * s**4) / tf
    acc_d = 2.0 * (60 * s - 180 * s**2 + 120 * s**3) / tf**2
    cfg = cfg_for(scheme, wn, ff_mode="decentralized")
    log = closed_loop([cfg, cfg.equivalent], DRIVE, T, n, pos_d, vel_d, acc_d)
    u = log.u_cmd[:, :, 0]
    scale = np.max(np.abs(u))
    tol = 1e-12 if scheme == "scheme1" else 1e-3
    np.testing.assert_allclose(u[:, 1], u[:, 0], rtol=0, atol=tol * scale)
    # and the feedforward does what it is for: tracking error far below the move
    assert np.max(np.abs(log.err[:, 0, 0])) < 0.05 * 2.0


def disturbance_peak_prediction(gains, d: float) -> float:
    """Peak |theta| of the continuous disturbance response (docs/theory.md §2 S1/S2/S3)
    to a step torque d, computed independently with scipy.signal."""
    km, Tm, c = DRV.k_m, DRV.T_m, DRIVE.Ra_over_kt
    if gains.scheme == "scheme1":
        X = gains.K_P * gains.k_tp
        den = [Tm, 1.0, km * X * gains.T_P, km * X]
    elif gains.scheme == "scheme2":
        den = np.polymul([Tm, 1.0], [1.0, km * gains.K_V * gains.k_tv, km * gains.K_P * gains.k_tp * gains.K_V])
    else:
        g = km * gains.K_A * gains.k_ta
        den = np.polymul([Tm, 1.0], [1.0 + g, km * gains.K_A * gains.K_V * gains.k_tv,
                                     km * gains.K_A * gains.K_V * gains.K_P * gains.k_tp])
    sys = signal.lti([-c * km, 0.0], den)
    tt = np.linspace(0, 5.0, 20001)
    _, y = signal.step(sys, T=tt)
    return float(np.max(np.abs(y)) * d)


@settings(max_examples=examples(25))
@given(scheme=st.sampled_from(["scheme1", "scheme2", "scheme3"]),
       frac=st.floats(0.2, 1.0), zeta=st.floats(0.6, 1.2), g=st.floats(0.1, 0.6),
       d=st.floats(0.01, 0.2))
def test_constant_disturbance_rejected_with_zero_steady_state_error(scheme, frac, zeta, g, d):
    wn = {"scheme1": 0.8 / (2 * zeta * DRV.T_m), "scheme2": 25.0, "scheme3": 18.0}[scheme] * frac
    wn = max(wn, 1.5)
    cfg = cfg_for(scheme, wn, zeta=zeta, g=g)
    slowest = min(wn * (zeta - np.sqrt(max(zeta * zeta - 1.0, 0.0))), 1 / DRV.T_m)
    if scheme == "scheme1":      # third closed-loop pole -p = -(1/T_m - 2 zeta wn)
        slowest = min(slowest, 1 / DRV.T_m - 2 * zeta * wn)
    n = int(22.0 / slowest / T) + 100
    dist = np.where(np.arange(n) >= 50, d, 0.0)
    log = closed_loop([cfg], DRIVE, T, n, dist=dist)
    e = log.err[:, 0, 0]
    peak = np.max(np.abs(e))
    assert peak > 0
    assert abs(e[-1]) < 1e-6 * peak, (scheme, wn, e[-1], peak)


@pytest.mark.parametrize("g", [0.1, 0.3, 0.6])
def test_scheme3_peak_disturbance_error_scales_like_one_over_XR(g):
    """At fixed (omega_n, zeta), scheme 3 sets X_R freely: peak * X_R is constant."""
    wn, d = 15.0, 0.05
    ref = None
    for gg in (g, 2 * g):
        cfg = cfg_for("scheme3", wn, g=gg)
        X_R = wn * wn * (1 + gg) / DRV.k_m
        log = closed_loop([cfg], DRIVE, T, 300, dist=np.where(np.arange(300) >= 20, d, 0.0))
        prod = np.max(np.abs(log.err)) * X_R
        if ref is None:
            ref = prod
        else:
            assert prod == pytest.approx(ref, rel=0.08)


@pytest.mark.parametrize("scheme,wn", [("scheme1", 2.0), ("scheme1", 4.0), ("scheme2", 10.0),
                                       ("scheme2", 20.0), ("scheme3", 10.0), ("scheme3", 15.0)])
def test_peak_disturbance_error_matches_continuous_prediction(scheme, wn):
    """The measured peak equals the continuous-time prediction (R_a/k_t) d
    shaped by 1/X_R, within the effect of 10 ms sampling (15 %)."""
    d = 0.05
    X_R = wn * wn * 1.5 / DRV.k_m if scheme == "scheme3" else None
    gains = design(scheme, DRV, wn, 0.7, X_R=X_R)
    cfg = gains.servo_config(T=T, sat_u=None, svf=SVFConfig(wn=min(10 * wn, 250.0)))
    log = closed_loop([cfg], DRIVE, T, 600, dist=np.where(np.arange(600) >= 20, d, 0.0))
    measured = float(np.max(np.abs(log.err)))
    predicted = disturbance_peak_prediction(gains, d)
    assert measured == pytest.approx(predicted, rel=0.15)


def test_voltage_limit_respected_and_integrator_bounded_in_closed_loop():
    """A large step drives sat_u for a long time; the output never leaves the
    limits and the loop settles without windup overshoot beyond the linear one."""
    cfg = cfg_for("scheme2", 20.0).replace(sat_u=Limit.symmetric(2.0))
    n = 400
    log = closed_loop([cfg, cfg.replace(aw="none")], DRIVE, T, n,
                      pos_d=np.where(np.arange(n) >= 10, 20.0, 0.0))
    u = log.u_cmd[:, :, 0]
    assert np.all(np.abs(u) <= 2.0 + 1e-12)
    assert ((log.status[:, 0, 0] & St.SAT_U_HI) != 0).sum() > 50      # saturated a long time
    over_aw = np.max(log.pos[:, 0, 0]) - 20.0
    over_none = np.max(log.pos[:, 1, 0]) - 20.0
    assert over_aw < 0.05 * 20.0
    assert over_none > 2 * max(over_aw, 0.01)                  # windup without anti-windup


# --------------------------------------------------------------------------
# regressions found by an independent review (each failed before its fix)
# --------------------------------------------------------------------------
def test_position_estimate_while_faulted_is_the_last_good_one():
    bank = ij.ServoBank(ij.ServoConfig(scheme="scheme2", svf=ij.SVFConfig(input="velocity")))
    bank.reset(5.0)
    out, _ = bank.step([5.0, 2.0, 5.0, 0, 0, 0, 0])
    good = float(out[0, 1])
    out, st = bank.step([np.nan, 2.0, 5.0, 0, 0, 0, 0])
    assert st[0] & St.FAULT
    assert out[0, 1] == good == 5.0


@pytest.mark.parametrize("shape", [(4, 7), (3, 5), (3, 19, 1), (2, 7), (6,), ()])
def test_step_with_inputs_of_a_wrong_shape_names_the_shape(shape):
    # (4, 7) for 3 servos used to broadcast-fail inside numpy without naming ServoBank.step;
    # (2, 7) for 3 servos and (6,) must not be broadcast either
    bank = ServoBank(ServoConfig(), n=3)
    with pytest.raises(ValueError, match=re.escape(f"inputs of shape {shape}")):
        bank.step(np.zeros(shape))


def test_step_with_non_numbers_names_the_call():
    bank = ServoBank(ServoConfig(), n=2)
    with pytest.raises(ValueError, match="ServoBank.step: inputs must be numbers"):
        bank.step([["a"] * 7] * 2)


def test_step_with_one_row_gives_it_to_every_servo():
    bank = ServoBank(ServoConfig(), n=3)
    row = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0])
    out_row = bank.step(row)[0].copy()
    bank.reset()
    out_full = bank.step(np.tile(row, (3, 1)))[0]
    assert np.array_equal(out_row, out_full) and out_row[0, 0] == out_row[2, 0] != 0.0
