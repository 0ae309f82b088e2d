"""Issue 11, defects 1-3: validation checks the DERIVED coefficients ("whatever
validates must step"), a faulting adaptive step is transactional, and the
covariance trace bound holds exactly."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ijc_rt
from ijc_rt.core.adaptive import AdaptiveConfig
from ijc_rt.core.config import Limit, ServoConfig, SVFConfig
from ijc_rt.core.constants import St
from ijc_rt.core.errors import IjcConfigError
from ijc_rt.core.rls import RLS
from ijc_rt.core.servo import IN_FIELDS, ServoBank

PRECISIONS = ["double", "float"]


def _benign_run(bank: ServoBank, n: int = 300) -> int:
    """Zeros, then a 1e-3 step, then a unit step, then unit set-point derivatives
    and feedforward voltage; returns the OR of the status words."""
    x = np.zeros((1, len(IN_FIELDS)))
    acc = 0
    bank.reset(0.0)
    for k in range(n):
        if k == 20:
            x[0, 2] = 1e-3
        if k == 120:
            x[0, 2] = 1.0
        if k == 200:
            x[0, 3] = x[0, 4] = x[0, 6] = 1.0
        out, s = bank.step(x)
        acc |= int(s[0])
        assert np.isfinite(out).all()
    return acc


# --- reproducers of the issue ---------------------------------------------------
@pytest.mark.parametrize("precision", PRECISIONS)
def test_zoh_large_zeta_wn_T_steps(precision):
    """SVFConfig(wn=300, zeta=30, disc='zoh') at T = 0.01: validates AND steps (the
    overdamped ZOH is now computed from its two real modes, no exp*cosh overflow)."""
    cfg = ServoConfig(svf=SVFConfig(wn=300, zeta=30, disc="zoh")).validate(precision)
    assert _benign_run(ServoBank(cfg, precision=precision)) & St.FAULT_ANY == 0


@pytest.mark.parametrize("precision", PRECISIONS)
def test_svf_zoh_100_100_matches_closed_form(precision):
    f = ijc_rt.StateVariableFilter(100, 100, T=0.01, disc="zoh", precision=precision)
    y = f.run(np.ones(200))
    assert np.isfinite(y).all()
    # independent: scipy-free closed form of exp(A T) in double
    wn, z, T = 100.0, 100.0, 0.01
    mu, r = -z * wn, wn * math.sqrt(z * z - 1)
    ad00 = math.exp(mu * T) * (math.cosh(r * T) - mu * math.sinh(r * T) / r)
    Ad = f.matrices[0]
    assert Ad[0, 0] == pytest.approx(ad00, rel=1e-5 if precision == "float" else 1e-12)
    # a constant input: the filtered value approaches it monotonically from below
    assert np.all(np.diff(y[1:, 0]) >= 0) and 0 < y[-1, 0] <= 1.0


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("disc", ["zoh", "tustin"])
def test_overflowing_discretisation_rejected(precision, disc):
    zeta = 1e37 if precision == "float" else 1e306
    with pytest.raises(IjcConfigError) as ei:
        ijc_rt.StateVariableFilter(100, zeta, T=0.01, disc=disc, precision=precision)
    assert ei.value.field == "svf.zeta"


# --- whatever validates must step: random raw configs ------------------------------
def _mag(precision: str):
    top = 30 if precision == "float" else 200
    return st.one_of(st.floats(-6, 6), st.floats(-top, top)).map(lambda e: 10.0 ** e)


@st.composite
def raw_configs(draw, precision):
    m = _mag(precision)
    scheme = draw(st.sampled_from(["scheme1", "scheme2", "scheme3", "pi", "pid", "pidd2", "adaptive"]))
    T = 10.0 ** draw(st.floats(-5, 0))
    kw = {k: draw(m) for k in ("k_tp", "k_tv", "k_ta", "K_P", "T_P", "K_V", "T_V", "K_A", "T_A",
                               "ff_k_m", "ff_T_m")}
    wn = 10.0 ** draw(st.floats(-3, math.log10(3.1))) / T
    svf = SVFConfig(wn=wn, zeta=draw(m), disc=draw(st.sampled_from(["zoh", "tustin"])),
                    input=draw(st.sampled_from(["position", "velocity"])))
    sat_u = draw(st.sampled_from([None, Limit(-10.0, 10.0), Limit(-1e30, 1e30) if precision == "double"
                                  else Limit(-1e20, 1e20)]))
    ad = None
    if scheme == "adaptive":
        ad = AdaptiveConfig(model=draw(st.sampled_from([1, 2, 3])), n_joints=3, joint=1,
                            J=draw(m), K_t=draw(m), sigma=10.0 ** draw(st.floats(-3, 30)),
                            bound=draw(st.sampled_from(["none", "reset", "scale"])),
                            trace_max=10.0 ** draw(st.floats(0, 35)))
    return ServoConfig(scheme=scheme, T=T, svf=svf, sat_u=sat_u,
                       aw=draw(st.sampled_from(["clamp", "backcalc", "none"])), Tt=T * 10,
                       disc=draw(st.sampled_from(["tustin", "backward_euler"])),
                       vel_source=draw(st.sampled_from(["svf", "tach"])),
                       ff_mode=draw(st.sampled_from(["none", "decentralized"])), adaptive=ad, **kw)


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=300)
@given(data=st.data())
def test_whatever_validates_steps(precision, data):
    cfg = data.draw(raw_configs(precision))
    try:
        cfg.validate(precision)
    except IjcConfigError:
        return
    bank = ServoBank(cfg, precision=precision)
    assert _benign_run(bank) & St.FAULT_ANY == 0, cfg


# --- transactional adaptive step ---------------------------------------------------
@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("model", [1, 2, 3])
def test_faulting_adaptive_step_leaves_estimator_bytes(precision, model):
    big = 3e38 if precision == "float" else 1e308
    cfg = ServoConfig(scheme="adaptive", K_P=5.0, input_max=big,
                      adaptive=AdaptiveConfig(model=model, n_joints=3, joint=0))
    bank = ServoBank(cfg, precision=precision)
    be = bank._be
    x = np.zeros((1, len(IN_FIELDS)))
    for k in range(40):
        x[0, 2] = 0.1 * math.sin(0.3 * k)
        x[0, 0] = 0.09 * math.sin(0.3 * k - 0.2)
        x[0, 8] = 0.05 * k
        bank.step(x)
    s = bank._servos[0]
    n_before = int(s.ad.rls.st.n_updates)
    assert n_before > 0
    snap_ad = bytes(be.ffi.buffer(s.ad, be.ffi.sizeof("ijc_adapt_t")))
    snap_st = bytes(be.ffi.buffer(be.ffi.addressof(s, "st"), be.ffi.sizeof("ijc_servo_state_t")))
    # in-range, finite inputs whose error overflows: non-finite intermediate
    x[0, 2] = 0.97 * big
    x[0, 0] = -0.97 * big
    _, status = bank.step(x)
    assert status[0] & St.FAULT_NUMERIC
    assert bytes(be.ffi.buffer(s.ad, be.ffi.sizeof("ijc_adapt_t"))) == snap_ad
    after_st = bytes(be.ffi.buffer(be.ffi.addressof(s, "st"), be.ffi.sizeof("ijc_servo_state_t")))
    # everything but the latched fault word is unchanged
    off = be.ffi.offsetof("ijc_servo_state_t", "fault")
    assert after_st[:off] == snap_st[:off]


# --- covariance trace ----------------------------------------------------------------
@pytest.mark.parametrize("precision", PRECISIONS)
def test_bound_none_rejects_overflowing_n_sigma(precision):
    sigma = 1e38 if precision == "float" else 1e308
    with pytest.raises(IjcConfigError) as ei:
        RLS(n=11, bound="none", sigma=sigma, b0_index=-1, precision=precision)
    assert ei.value.field == "sigma"
    assert math.isfinite(RLS(n=11, bound="none", sigma=sigma / 100, b0_index=-1,
                             precision=precision).trace)


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=40)
@given(n=st.integers(1, 12), tmax=st.floats(1.0, 1e6), seed=st.integers(0, 2**31),
       lam=st.floats(0.5, 1.0))
def test_scale_bound_is_exact(precision, n, tmax, seed, lam):
    rng = np.random.default_rng(seed)
    sigma = tmax / n / 2
    r = RLS(n=n, bound="scale", sigma=sigma, reset_sigma=sigma, trace_max=tmax, lam=lam,
            b0_index=-1, precision=precision)
    tmax_stored = float(r._r.cfg.trace_max)          # trace_max as the C core holds it
    phi = rng.normal(size=(200, n)) * np.where(rng.random((200, 1)) < 0.8, 1e-3, 1.0)
    for k in range(200):
        r.update(phi[k], float(rng.normal()))
        assert r.trace <= tmax_stored
