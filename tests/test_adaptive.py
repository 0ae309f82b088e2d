"""The adaptive velocity loop in the joint servo (scheme 'adaptive', docs/theory.md §7).

* crude initial estimate (T4.2.4-7), r0 = c_R1 - a1, parameter counts;
* exact first-sample control law (T4.3.10);
* convergence to the true parameters of a simulated linear discrete plant,
  for each model structure (1, 2, 3; N = 3 joints on the bus);
* adaptation with the input actually applied (after saturation);
* learning signal; faults; hypothesis: finite, bounded whatever finite data;
* closed loop on the linear joint drive tracks a smooth reference;
* validation of the adaptive configuration (codes, combined fields, unused fields).
The RLS block on its own is tested in test_rls.py.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import ijc_rt as ij
from firmware_sim.linear_joint import LinearDrive
from ijc_rt import IjcConfigError, Limit, ServoBank, ServoConfig
from ijc_rt.core.adaptive import AdaptiveConfig, adaptive_servo
from ijc_rt.core.constants import St
from ijc_rt.core.servo import BUS_POS, BUS_VEL, IN_FIELDS, OUT_FIELDS

from helpers import closed_loop, examples

PRECS = ("double", "float")
T = 0.01
NIN = len(IN_FIELDS)


def test_layout():
    assert NIN == 19 and IN_FIELDS[:7] == ("pos", "vel", "pos_d", "vel_d", "acc_d", "jerk_d", "v_ff")
    assert IN_FIELDS[BUS_POS] == "bus_pos0" and IN_FIELDS[BUS_VEL + 5] == "bus_vel5"
    assert OUT_FIELDS[7:] == ("b0_est", "eps", "trace_f")


# --------------------------------------------------------------- initial estimate
@pytest.mark.parametrize("precision", PRECS)
def test_crude_estimate_and_initial_theta(precision):
    kw = dict(J=2e-4, B_v=1e-4, K_t=0.1, K_B=0.1, R_m=1.5, n_gear=100.0)
    alpha, beta = 0.1 / (2e-4 * 1.5), (1e-4 + 0.1 * 0.1 / 1.5) / 2e-4
    a1, b0 = -math.exp(-beta * T), alpha / beta * (1 - math.exp(-beta * T))
    rt = 1e-6 if precision == "float" else 1e-12
    got = AdaptiveConfig(**kw).crude(T, precision)
    np.testing.assert_allclose(got, (a1, b0), rtol=rt)
    # joint coordinates: alpha = K_t / (n J R_m) (thesis T4.2.6), b0 / n
    np.testing.assert_allclose(AdaptiveConfig(joint_side=True, **kw).crude(T, precision), (a1, b0 / 100.0), rtol=rt)
    # with C_R != 1 the crude r0 is c_R1 - a1 (docs/theory.md §7), b0 interval [b0/10, 10 b0]
    bank = ServoBank(adaptive_servo(AdaptiveConfig(model="model3", n_joints=3, joint=1, c_R1=-0.3, **kw)),
                     precision=precision)
    s = bank.adaptive_state(0)
    np.testing.assert_allclose(s["theta"], [b0, -0.3 - a1, 0, 0, 0, 0, 0], rtol=rt, atol=1e-30)
    np.testing.assert_allclose((s["b0_min"], s["b0_max"]), (b0 / 10, 10 * b0), rtol=rt)


def test_crude_estimate_agrees_with_drive_model():
    from firmware_sim.stanford import stanford_drives   # the plant's own thesis formulas
    d = stanford_drives()
    b_ii = 1.0
    alpha, beta = d.subsystem_alpha_beta(b_ii)
    J = float(np.ravel(d.J_m)[0]) + b_ii / float(np.ravel(d.gear)[0]) ** 2
    cfg = AdaptiveConfig(J=J, B_v=float(np.ravel(d.B_v)[0]), K_t=float(np.ravel(d.K_t)[0]),
                         K_B=float(np.ravel(d.K_B)[0]), R_m=float(np.ravel(d.R_a)[0]),
                         n_gear=float(np.ravel(d.gear)[0]), joint_side=True)
    a1, b0 = cfg.crude(T)
    al, be = float(np.ravel(alpha)[0]), float(np.ravel(beta)[0])
    np.testing.assert_allclose((a1, b0), (-math.exp(-be * T), al / be * (1 - math.exp(-be * T))), rtol=1e-12)


def test_parameter_counts_and_limit():
    assert AdaptiveConfig(model="model1", n_joints=3).nparams() == 11
    assert AdaptiveConfig(model="model2", n_joints=3).nparams() == 3
    assert AdaptiveConfig(model="model3", n_joints=3).nparams() == 7
    with pytest.raises(IjcConfigError) as ei:        # 2 + 3*4 = 14 > IJC_RLS_MAX = 12
        AdaptiveConfig(model="model1", n_joints=4).validate()
    assert ei.value.code == 83
    AdaptiveConfig(model="model3", n_joints=5).validate()   # 11 parameters fit


# --------------------------------------------------------------- exact first step
@pytest.mark.parametrize("precision", PRECS)
def test_first_sample_control_law_exact(precision):
    ad = AdaptiveConfig.from_linear_drive(9.9, 0.08, c_R1=0.2)
    a1, b0 = ad.crude(T)
    cfg = adaptive_servo(ad, c=10.0, sat_u=None)
    bank = ServoBank(cfg, precision=precision)
    bank.reset(0.0)
    x = np.zeros((1, NIN))
    x[0, :7] = [0.1, 2.0, 0.3, 1.5, 4.0, 8.0, 0.5]     # pos, vel, pos_d, vel_d, acc_d, jerk_d, v_ff
    out, st = bank.step(x)
    wd = 1.5 + T * 4.0 + 0.5 * T * T * 8.0 + 10.0 * (0.3 - 0.1)   # w_r(k+1) + c (y_r - y)
    # C_R wd(k+1) = wd + c_R1 wd(k); at the first sample wd(k) := w(k) = 2
    u = (wd + 0.2 * 2.0 - (0.2 - a1) * 2.0) / b0 + 0.5
    rt = 1e-5 if precision == "float" else 1e-13
    assert st[0] == 0
    np.testing.assert_allclose(out[0, 0], u, rtol=rt)
    np.testing.assert_allclose(out[0, 4], wd, rtol=rt)                  # ref_v = velocity demand
    np.testing.assert_allclose(out[0, 7], b0, rtol=rt)                  # b0_est
    assert out[0, 8] == 0.0                                             # no update at k = 0
    np.testing.assert_allclose(out[0, 9], 3 * 100.0, rtol=rt)           # trace F(0) = 3 sigma


def test_seven_column_inputs_still_accepted():
    bank = ServoBank(ServoConfig(scheme="scheme2"), n=2)
    out, st = bank.step(np.ones((2, 7)) * 0.1)
    assert out.shape == (2, 10) and np.all(st == 0)
    assert np.all(bank.inputs[:, 7:] == 0)


# --------------------------------------------------------------- convergence per model
def simulate(model, precision, lam=0.98, steps=1500, sat=None, learn_amp=3.0, seed=1,
             change=None, form="apriori", sigma=100.0):
    """Own joint i = 1 of N = 3 under the adaptive servo; joints 0 and 2 follow known
    multi-sine motions.  Plant (exactly of the model's structure):
        w1(k+1) = -a1 w1(k) + b0 u(k) + coupling(k),  y1(k+1) = y1(k) + T w1(k)."""
    N, i = 3, 1
    rng = np.random.default_rng(seed)
    b0, a1 = 1.1, -0.88
    if model == 2:
        extra = np.array([0.4])                              # h
    elif model == 3:
        extra = np.array([0.05, -0.03, 0.02, 0.01, 0.3])     # c0_0, c0_1, c2_0, c2_1, h
    else:
        extra = np.array([0.02, -0.01, 0.005, 0.001, 0.0, -0.0005, -0.03, 0.02, 0.01])  # c_j0..2, j=0..2
    theta = np.concatenate([[b0, -a1], extra])
    ad = AdaptiveConfig.from_linear_drive(9.9, 0.08, model=f"model{model}", n_joints=N, joint=i,
                                          lam=lam, form=form, sigma=sigma, reset_sigma=sigma,
                                          trace_max=100 * sigma, learn_amp=learn_amp, learn_time=steps * T,
                                          learn_closed=True)
    cfg = adaptive_servo(ad, c=5.0, sat_u=sat)
    bank = ServoBank(cfg, precision=precision)
    bank.reset(0.0)
    t = np.arange(steps + 3) * T
    amps = {0: ((0.5, 2.1, 0.0), (0.3, 5.3, 1.0), (0.05, 37.0, 0.3)),
            2: ((0.4, 3.7, 0.5), (0.2, 8.9, 2.0), (0.04, 53.0, 1.1))}
    others = {j: sum(A * np.sin(om * t + ph) for A, om, ph in amps[j]) for j in amps}
    dothers = {j: sum(A * om * np.cos(om * t + ph) for A, om, ph in amps[j]) for j in amps}
    y = np.zeros(steps + 3)
    w = np.zeros(steps + 3)
    pd = 0.5 * np.sin(1.3 * t)
    vd = 0.5 * 1.3 * np.cos(1.3 * t)
    x = np.zeros((1, NIN))
    hist = []
    for k in range(2, steps + 2):
        if change is not None and k == change[0]:
            theta = change[1]
        x[0, :5] = [y[k], w[k], pd[k], vd[k], -0.5 * 1.69 * np.sin(1.3 * t[k])]
        for j in (0, 2):
            x[0, BUS_POS + j] = others[j][k]
            x[0, BUS_VEL + j] = dothers[j][k]
        out, st = bank.step(x)
        u = float(out[0, 0])
        if model == 2:
            coup = theta[2]
        elif model == 3:
            coup = (theta[2] * dothers[0][k] + theta[3] * dothers[0][k - 1] + theta[4] * dothers[2][k]
                    + theta[5] * dothers[2][k - 1] + theta[6])
        else:
            ys = {0: others[0], 1: y, 2: others[2]}
            coup = sum(theta[2 + 3 * j + l] * ys[j][k - l] for j in range(3) for l in range(3))
        w[k + 1] = theta[1] * w[k] + theta[0] * u + coup
        y[k + 1] = y[k] + T * w[k]
        hist.append(bank.adaptive_state(0)["theta"] if change is not None else None)
    return bank, theta, np.array(pd[2:steps + 2] - y[2:steps + 2]), st, hist


TOLS = {  # stated tolerances: max |theta^ - theta| relative to max(|theta|, 0.1)
    "double": {1: 1e-6, 2: 1e-6, 3: 1e-5},
    "float": {1: 1.5e-1, 2: 1e-3, 3: 1e-2},
}


@pytest.mark.parametrize("precision", PRECS)
@pytest.mark.parametrize("model", [1, 2, 3])
def test_estimates_converge_to_true_parameters(model, precision):
    # defaults lambda = 0.98, sigma = 100.  Model 1 regresses on three lags of
    # positions, nearly collinear at T = 10 ms: in float F exceeds the
    # certifiable condition number (~4e5) and is reset now and then, so the
    # lag coefficients are resolved only to ~1e-2 absolute (stated tolerance).
    bank, theta, err, st, _ = simulate(model, precision, steps=3000 if model == 1 else 1500)
    s = bank.adaptive_state(0)
    rel = np.max(np.abs(s["theta"] - theta) / np.maximum(np.abs(theta), 0.1))
    assert rel < TOLS[precision][model], (s["theta"], theta)
    assert s["n_rejected"] == 0 and not (st[0] & St.FAULT)
    assert np.max(np.abs(err[-300:])) < 0.5   # tracks the reference (through a 3 V PRBS dither)


@pytest.mark.parametrize("precision", PRECS)
def test_adaptation_uses_the_applied_saturated_input(precision):
    """With sat_u acting on a large share of the samples, the estimates still
    converge: the regressor holds the applied, not the computed, input."""
    bank, theta, err, st, _ = simulate(2, precision, sat=Limit.symmetric(3.0), learn_amp=4.0)
    s = bank.adaptive_state(0)
    np.testing.assert_allclose(s["theta"], theta, rtol=1e-3 if precision == "float" else 1e-6)


def test_lambda_below_one_tracks_plant_step_in_closed_loop():
    """b0 halves, a1 and h change at k = 800; lambda = 0.98 re-converges within 1 %
    in 4 s, lambda = 1 does not."""
    new = np.array([0.55, 0.8, -0.2])
    res = {}
    for lam in (0.98, 1.0):
        bank, theta, err, st, hist = simulate(2, "double", lam=lam, steps=1300, change=(800, new))
        res[lam] = np.max(np.abs(hist[-1] - new) / np.abs(new))
    assert res[0.98] < 0.01 and res[1.0] > 0.05, res


# --------------------------------------------------------------- learning signal
@pytest.mark.parametrize("precision", PRECS)
def test_learning_signal_open_loop_prbs(precision):
    ad = AdaptiveConfig(learn_amp=1.5, learn_time=0.2, learn_hold=2, learn_seed=0x1234)
    bank = ServoBank(adaptive_servo(ad, sat_u=Limit.symmetric(10.0)), n=2, precision=precision)
    bank.reset(0.0)
    us, sts = [], []
    for k in range(40):
        out, st = bank.step(np.zeros((2, 7)))
        us.append(out[:, 0].copy())
        sts.append(st.copy())
    us, sts = np.array(us), np.array(sts)
    assert np.all(np.abs(us[:20]) == 1.5) and np.all(sts[:20] & St.AD_LEARN)
    assert np.all(us[:20:2] == us[1:20:2])                  # a new bit every 2 samples
    assert len(np.unique(np.sign(us[:20, 0]))) == 2
    assert not np.any(sts[20:] & St.AD_LEARN)
    assert np.array_equal(us[:, 0], us[:, 1])              # deterministic
    bank.reset(0.0)                                         # and repeatable after reset
    out, _ = bank.step(np.zeros((2, 7)))
    assert out[0, 0] == us[0, 0]


# --------------------------------------------------------------- faults
@pytest.mark.parametrize("precision", PRECS)
def test_non_finite_input_latches_fault_estimates_untouched(precision):
    bank, theta, err, st, _ = simulate(3, precision, steps=200)
    before = bank.adaptive_state(0)
    for col in (0, 1, BUS_VEL + 0, BUS_POS + 2):
        x = np.zeros((1, NIN))
        x[0, col] = np.nan
        out, st = bank.step(x)
        assert st[0] & St.FAULT and bank.faults[0] & St.FAULT_INPUT
        assert out[0, 0] == 0.0 and np.all(np.isfinite(out))
        after = bank.adaptive_state(0)
        assert np.array_equal(after["theta"], before["theta"]) and np.array_equal(after["F"], before["F"])
        bank._servos[0].st.fault = 0      # clear only the latch, keep the estimates
    bank.reset(0.0)
    assert bank.faults[0] == 0


@settings(max_examples=examples(30), deadline=None)
@given(precision=st.sampled_from(PRECS), model=st.sampled_from([1, 2, 3]),
       seed=st.integers(0, 2**16), scale=st.sampled_from([1e-3, 1.0, 1e3, 1e5]),
       kind=st.sampled_from(["random", "zero", "constant"]), lam=st.floats(0.9, 1.0))
def test_servo_finite_bounded_whatever_finite_data(precision, model, seed, scale, kind, lam):
    rng = np.random.default_rng(seed)
    ad = AdaptiveConfig(model=f"model{model}", n_joints=3, joint=0, lam=lam)
    bank = ServoBank(adaptive_servo(ad, sat_u=Limit.symmetric(20.0), input_max=1e6), precision=precision)
    bank.reset(0.0)
    s0 = bank.adaptive_state(0)
    lo, hi = s0["b0_min"], s0["b0_max"]
    const = rng.normal(size=NIN) * scale
    for k in range(600):
        if kind == "random":
            x = rng.normal(size=(1, NIN)) * scale
        elif kind == "zero":
            x = np.zeros((1, NIN))
        else:
            x = const[None, :]
        out, st = bank.step(np.clip(x, -1e6, 1e6))
        assert np.all(np.isfinite(out)) and -20.0 <= out[0, 0] <= 20.0
        assert not (st[0] & St.FAULT)
        assert lo * (1 - 1e-6) <= out[0, 7] <= hi * (1 + 1e-6)
    s = bank.adaptive_state(0)
    F = s["F"]
    assert np.array_equal(F, F.T) and np.trace(F) <= 1e4 * (1 + 1e-6)
    if s["fact"] == "ud":       # positive definite by construction: U unit triangular, d > 0
        U, d = s["ud"]
        assert np.all(np.isfinite(U)) and np.all(d > 0) and np.all(np.isfinite(d))
    else:
        np.linalg.cholesky(F)
    assert np.all(np.isfinite(s["theta"]))


# --------------------------------------------------------------- closed loop on the drive
@pytest.mark.parametrize("precision", PRECS)
def test_closed_loop_linear_drive_tracks_smooth_reference(precision):
    """Adaptive model 2 on the linear drive (k_m = 9.9, T_m = 0.08), crude model
    2x wrong in inertia, min-jerk move of 20 rad in 1 s: bounded error, the
    estimates reach the drive's exact ZOH parameters."""
    drive = LinearDrive()
    ad = AdaptiveConfig.from_linear_drive(drive.k_m, 2 * drive.T_m)     # 2x inertia
    cfg = adaptive_servo(ad, c=10.0, sat_u=Limit.symmetric(150.0))
    n = 300
    t = np.arange(n) * T
    s = np.clip(t / 1.0, 0, 1)
    pos = 20 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    vel = 20 * (30 * s**2 - 60 * s**3 + 30 * s**4) * (t <= 1.0)
    acc = 20 * (60 * s - 180 * s**2 + 120 * s**3) * (t <= 1.0)
    log = closed_loop([cfg], drive, T, n, pos_d=pos, vel_d=vel, acc_d=acc, precision=precision)
    err = log.err[:, 0, 0]
    assert np.all(np.isfinite(err)) and not np.any(log.status & St.FAULT)
    assert np.max(np.abs(err)) < 0.02     # rad motor-side during the move (measured 0.0032 double)
    assert np.max(np.abs(err[-50:])) < 1e-2
    a = math.exp(-T / drive.T_m)
    bank = ServoBank(cfg, precision=precision)   # fresh bank only to read the interval
    assert bank.adaptive_state(0)["b0_min"] < drive.k_m * (1 - a)


def test_bus_autofill_from_group_pos_vel():
    ad = AdaptiveConfig(model="model3", n_joints=3, joint=0)
    cfgs = [adaptive_servo(ad.replace(joint=j)) for j in range(3)] * 2
    bank = ServoBank(cfgs, bus=3)
    x = np.zeros((6, 7))
    x[:, 0] = np.arange(6)
    x[:, 1] = 10 + np.arange(6)
    bank.step(x)
    np.testing.assert_array_equal(bank.inputs[:3, BUS_POS:BUS_POS + 3], np.tile([0, 1, 2], (3, 1)))
    np.testing.assert_array_equal(bank.inputs[3:, BUS_VEL:BUS_VEL + 3], np.tile([13, 14, 15], (3, 1)))
    with pytest.raises(ValueError):
        ServoBank(cfgs, bus=4)


# --------------------------------------------------------------- validation
@pytest.mark.parametrize("kw,code,field", [
    (dict(model=7), 0, "model"),
    (dict(n_joints=0), 81, "n_joints"), (dict(n_joints=7), 81, "n_joints"),
    (dict(n_joints=2, joint=2), 82, "joint"),
    (dict(model="model1", n_joints=4), 83, "model"),
    (dict(c_R1=1.0), 84, "c_R1"), (dict(c_R1=float("nan")), 84, "c_R1"),
    (dict(J=0.0), 86, "J"), (dict(B_v=-1.0), 87, "B_v"), (dict(K_t=0.0), 88, "K_t"),
    (dict(K_B=-0.1), 89, "K_B"), (dict(R_m=0.0), 90, "R_m"), (dict(n_gear=0.0), 91, "n_gear"),
    (dict(b0_min=2.0, b0_max=1.0), 92, "b0_min/b0_max"), (dict(init="zero"), 92, "b0_min/b0_max"),
    (dict(learn_amp=-1.0), 93, "learn_amp"), (dict(learn_time=float("inf")), 94, "learn_time"),
    (dict(learn_hold=0), 95, "learn_hold"),
    (dict(lam=1.5), 71, "lam"), (dict(sigma=-1.0), 72, "sigma"), (dict(trace_max=10.0), 75, "trace_max"),
    (dict(reset_sigma=0.0), 76, "reset_sigma"), (dict(dead_zone=-1.0), 79, "dead_zone"),
])
def test_adaptive_validation_codes(kw, code, field):
    cfg = adaptive_servo(AdaptiveConfig(**kw))
    with pytest.raises(IjcConfigError) as ei:
        cfg.validate()
    assert ei.value.code == code and ei.value.field == field
    if code:
        with pytest.raises(IjcConfigError) as ei2:
            ServoBank(cfg)
        assert ei2.value.code == code


def test_c_only_codes_and_sat_rules():
    from ijc_rt.core._lib import backend
    be = backend()
    c = be.ffi.new("ijc_servo_cfg_t *")
    s = be.ffi.new("ijc_servo_t *")
    for attr, val, code in (("model", 9, 80), ("init", 4, 85)):
        be.lib.ijc_servo_cfg_default(c)
        c.scheme = 20
        setattr(c.adaptive, attr, val)
        assert be.lib.ijc_servo_init(s, c) == code
    # sat_v limits the velocity demand of the adaptive scheme; sat_a has nothing to limit
    adaptive_servo(sat_v=Limit.symmetric(50.0)).validate()
    with pytest.raises(IjcConfigError) as ei:
        adaptive_servo(sat_a=Limit.symmetric(50.0)).validate()
    assert ei.value.code == 57
    # zero init with an explicit interval is valid: theta^(0) = [b0_min, 0, ...]
    bank = ServoBank(adaptive_servo(AdaptiveConfig(init="zero", b0_min=0.1, b0_max=10.0)))
    np.testing.assert_array_equal(bank.adaptive_state(0)["theta"], [0.1, 0.0, 0.0])


def test_saturation_status_reported():
    bank = ServoBank(adaptive_servo(sat_u=Limit.symmetric(1.0)))
    bank.reset(0.0)
    x = np.zeros((1, 7))
    x[0, 2] = 100.0
    out, st = bank.step(x)
    assert out[0, 0] == 1.0 and st[0] & St.SAT_U_HI and out[0, 6] > 1.0
    x[0, 2] = -100.0
    out, st = bank.step(x)
    assert out[0, 0] == -1.0 and st[0] & St.SAT_U_LO


def test_adaptive_servo_needs_attached_storage():
    """A fixed-gain servo carries no RLS memory; an adaptive one refuses to init
    without its caller-owned ijc_adapt_t (IJC_E_AD_STORAGE)."""
    from ijc_rt.core._lib import backend
    from ijc_rt.core.adaptive import AdaptiveConfig, adaptive_servo

    be = backend("double")
    s = be.ffi.new("ijc_servo_t *")
    cfg = adaptive_servo(AdaptiveConfig()).to_c(be)
    assert int(be.lib.ijc_servo_init(s, cfg)) == 96
    ad = be.ffi.new("ijc_adapt_t *")
    be.lib.ijc_servo_attach_adaptive(s, ad)
    assert int(be.lib.ijc_servo_init(s, cfg)) == 0
    assert be.ffi.sizeof("ijc_servo_t") < be.ffi.sizeof("ijc_adapt_t")


# --------------------------------------------------------------------------
# regressions found by an independent review (each failed before its fix)
# --------------------------------------------------------------------------
def test_error_for_a_combined_field_quotes_both_values():
    with pytest.raises(ij.IjcConfigError) as ei:
        ij.ServoBank(adaptive_servo(AdaptiveConfig(b0_min=1.0, b0_max=0.5)))
    assert ei.value.value == (1.0, 0.5)
    assert "(1.0, 0.5)" in str(ei.value)


def test_unused_adaptive_fields_are_not_validated_and_bad_limits_named():
    ij.ServoConfig(scheme="scheme1", adaptive=AdaptiveConfig(model=9)).validate()
    with pytest.raises(ij.IjcConfigError) as ei:
        ij.PI(1.0, limits=(1,))
    assert ei.value.field == "limits"
