"""The state variable filter (ijc_svf_*, ``ijc_rt.StateVariableFilter``), both precisions.

* equals scipy: A = [[0, 1], [-wn^2, -2 zeta wn]], B = [0, wn^2],
  C = [[1, 0], [0, 1], [-wn^2, -2 zeta wn]], D = [0, 0, wn^2],
  ``cont2discrete`` 'bilinear' and 'zoh', ``dlsim`` from the steady state,
  all three outputs compared (1e-9 double, 1e-4 float, of max |c - ref| / max |ref|);
  discrete poles checked against exp(s_i T) (ZOH) and the Tustin map
  (1 + s T/2)/(1 - s T/2); the derivative outputs of a slow sinusoid checked against
  the continuous TF's gain/phase at that frequency -- references built from the
  continuous-time definitions in csrc/ijc_rt.h, never from the C coefficient formulas;
* hand-computed steps and steady state (1e-14 double, 2e-6 float);
* properties: a non-finite input is replaced by the last finite one, outputs finite;
* validation: each bad field -> its ijc_err_t code, field and value named;
* review regressions: exact rest state for any wn T, underflowing wn^2 rejected.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st
from scipy import signal

import ijc_rt as ij
from ijc_rt import IjcConfigError, StateVariableFilter

from helpers import DT, PRECISIONS, TOL_EXACT, approx, check_error, rel_err, signal_for, examples


# --------------------------------------------------------------------------
# equal an independent scipy.signal computation of the same transfer function
# --------------------------------------------------------------------------
TOL = {"double": 1e-9, "float": 1e-4}

# the smallest wn*T used per precision: the float state-space filter's poles sit within
# ~wn T of z = 1 and its error grows roughly like eps/(wn T); measured: ~3e-5 at
# wn T = 3e-3 and zeta = 0.7, but over the 1e-4 budget at wn T = 5e-3 with zeta = 3 (the
# slow real pole then sits at 0.17 wn T), so the float comparison starts at wn T = 0.02.
WNT_MIN = {"double": 1e-3, "float": 0.02}
period = st.floats(1e-4, 0.1)


def svf_continuous(wn: float, zeta: float):
    A = np.array([[0.0, 1.0], [-wn**2, -2 * zeta * wn]])
    B = np.array([[0.0], [wn**2]])
    C = np.array([[1.0, 0.0], [0.0, 1.0], [-wn**2, -2 * zeta * wn]])
    D = np.array([[0.0], [0.0], [wn**2]])
    return A, B, C, D


def svf_reference(wn, zeta, T, disc, w):
    method = {"tustin": "bilinear", "zoh": "zoh"}[disc]
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete(svf_continuous(wn, zeta), T, method=method)
    x0 = np.linalg.solve(np.eye(2) - Ad, Bd[:, 0] * w[0])       # at rest at w[0]
    _, y, _ = signal.dlsim((Ad, Bd, Cd, Dd, T), w, x0=x0)
    return y, Ad


def svf_params(precision):
    """(wn, zeta, T) with wn*T in [WNT_MIN, 3.1], zeta in [0.2, 3] incl. the critical region."""
    zeta = st.one_of(
        st.floats(0.2, 3.0),
        st.sampled_from([1.0, 1.0 - 1e-6, 1.0 + 1e-6, 0.2, 3.0, 0.7071067811865476]),
    )
    return st.tuples(st.floats(WNT_MIN[precision], 3.1), zeta, period)


def check_svf(precision, disc, wnT, zeta, T, seed, n=1200):
    dt = DT[precision]
    wn = float(dt(wnT / T))
    zeta, T = float(dt(zeta)), float(dt(T))
    assert wn * T < math.pi * (1 - 1e-6)
    w = signal_for(seed, n, precision)
    f = StateVariableFilter(wn=wn, zeta=zeta, T=T, disc=disc, precision=precision)
    f.reset(w[0])
    y = f.run(w)
    ref, _ = svf_reference(wn, zeta, T, disc, w)
    for i, name in enumerate(("w~", "w~'", "w~''")):
        err = rel_err(y[:, i], ref[:, i])
        assert err <= TOL[precision], (name, err, wn, zeta, T)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("disc", ["tustin", "zoh"])
@settings(max_examples=examples(40))
@given(p=st.data(), seed=st.integers(0, 2**32 - 1))
def test_svf_matches_scipy(precision, disc, p, seed):
    wnT, zeta, T = p.draw(svf_params(precision))
    check_svf(precision, disc, wnT, zeta, T, seed)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("disc", ["tustin", "zoh"])
@pytest.mark.parametrize("wnT,zeta,T", [
    (1.0, 0.7, 0.01), (0.3, 1.0, 0.001), (0.3, 1.0 - 1e-6, 0.0037), (0.3, 1.0 + 1e-6, 0.0037),
    (3.1, 0.2, 0.1), (3.1, 3.0, 1e-4), (0.05, 3.0, 0.0731), (0.05, 0.2, 1.7e-4),
    (0.02, 3.0, 0.001), (0.02, 1.0, 0.0999),
])
def test_svf_matches_scipy_corners(precision, disc, wnT, zeta, T):
    check_svf(precision, disc, wnT, zeta, T, seed=11)


@pytest.mark.parametrize("disc", ["tustin", "zoh"])
@pytest.mark.parametrize("wnT,zeta,T", [(1e-3, 3.0, 1e-4), (1e-3, 0.2, 0.0999), (1e-3, 1.0, 0.01)])
def test_svf_matches_scipy_slow_double(disc, wnT, zeta, T):
    check_svf("double", disc, wnT, zeta, T, seed=12)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("wnT", [0.2, 1.0, 2.5])
@pytest.mark.parametrize("side", [-1, 1])
@pytest.mark.parametrize("factor", [1 - 1e-6, 1 + 1e-6, 0.5, 2.0])
def test_svf_zoh_series_branch_boundary(precision, wnT, side, factor):
    """The closed-form expm switches to a series for |(zeta^2 - 1)(wn T)^2| < 1e-3:
    straddle that boundary on both sides (under- and over-damped)."""
    q = side * 1e-3 * factor
    zeta2 = 1 + q / wnT**2
    assert zeta2 > 0.04
    check_svf(precision, "zoh", wnT, math.sqrt(zeta2), 0.01, seed=5, n=600)


@pytest.mark.parametrize("disc", ["tustin", "zoh"])
@settings(max_examples=examples(60))
@given(wnT=st.floats(1e-3, 3.1), zeta=st.one_of(st.floats(0.2, 3.0), st.sampled_from([1.0, 1 - 1e-6, 1 + 1e-6])),
       T=period)
def test_svf_discrete_poles(disc, wnT, zeta, T):
    wn = wnT / T
    assume(wn * T < math.pi * (1 - 1e-9))
    f = StateVariableFilter(wn=wn, zeta=zeta, T=T, disc=disc)
    Ad = f.matrices[0]
    s = np.roots([1.0, 2 * zeta * wn, wn**2]).astype(complex)
    z = np.exp(s * T) if disc == "zoh" else (1 + s * T / 2) / (1 - s * T / 2)
    # the characteristic polynomial is well conditioned even at a double pole
    assert np.trace(Ad) == pytest.approx(np.sum(z).real, rel=1e-10, abs=1e-12)
    assert np.linalg.det(Ad) == pytest.approx(np.prod(z).real, rel=1e-10, abs=1e-13)
    if abs(zeta - 1) > 0.02:          # the roots themselves, away from the double pole
        ev = np.sort_complex(np.linalg.eigvals(Ad))
        np.testing.assert_allclose(ev, np.sort_complex(z), rtol=1e-8, atol=1e-10)
    # and scipy's own discretization has the same poles
    Ad_ref = signal.cont2discrete(svf_continuous(wn, zeta), T,
                                  method={"tustin": "bilinear", "zoh": "zoh"}[disc])[0]
    np.testing.assert_allclose(Ad, Ad_ref, rtol=1e-9, atol=1e-9 * np.abs(Ad_ref).max())


def fit_phasor(y: np.ndarray, t: np.ndarray, w: float) -> complex:
    """y ~ a sin(w t) + b cos(w t) -> a + j b (the complex gain for input sin(w t))."""
    M = np.column_stack([np.sin(w * t), np.cos(w * t)])
    (a, b), *_ = np.linalg.lstsq(M, y, rcond=None)
    return complex(a, b)


def sinusoid_gains(wn, zeta, T, disc, ratio):
    w = wn * ratio
    slow = wn * (zeta - math.sqrt(zeta**2 - 1)) if zeta > 1 else zeta * wn
    n_settle = int(math.ceil(40.0 / slow / T))
    n_fit = int(math.ceil(3 * 2 * math.pi / w / T))
    t = T * np.arange(n_settle + n_fit)
    f = StateVariableFilter(wn=wn, zeta=zeta, T=T, disc=disc)
    y = f.run(np.sin(w * t))
    sl = slice(n_settle, None)
    return w, [fit_phasor(y[sl, i], t[sl], w) for i in range(3)]


@pytest.mark.parametrize("disc", ["tustin", "zoh"])
@pytest.mark.parametrize("wn,zeta,T", [(100.0, 0.7, 2e-4), (40.0, 1.0, 5e-4),
                                       (250.0, 0.3, 1e-4), (60.0, 2.5, 5e-4)])
def test_svf_slow_sinusoid_matches_continuous_tf(disc, wn, zeta, T):
    """At w = wn/20 the three outputs have the gain and phase of H(jw), jw H(jw),
    (jw)^2 H(jw), H = wn^2/(s^2 + 2 zeta wn s + wn^2) (ZOH: plus its half-sample delay).

    Discretization error budget: Tustin O((w T)^2) (frequency warping); ZOH also
    O((wn T)^2) from the staircase ripple at 1/T that the derivative outputs pass."""
    w, G = sinusoid_gains(wn, zeta, T, disc, 1 / 20)
    s = 1j * w
    H = wn**2 / (s**2 + 2 * zeta * wn * s + wn**2)
    delay = np.exp(-s * T / 2) if disc == "zoh" else 1.0
    wT = w * T
    tol = 2 * wT**2 + (0.15 * (wn * T) ** 2 if disc == "zoh" else 0.0) + 1e-7
    refs = [H * delay, s * H * delay, s**2 * H * delay]
    if disc == "zoh":
        # y2 = wn^2 (w(k) - x1(k)) - 2 zeta wn x2(k) mixes the undelayed input with the
        # half-sample-delayed states (Dd2 = wn^2, as cont2discrete 'zoh' gives): its phasor
        # is wn^2 (1 - H d) - 2 zeta wn s H d, NOT s^2 H d.  See test_svf_zoh_acceleration_lag.
        refs[2] = wn**2 * (1 - H * delay) - 2 * zeta * wn * s * H * delay
    for k in range(3):
        ref = refs[k]
        # ZOH y2 is a difference of terms of size wn^2 |1 - H d|: measure against those
        scale = wn**2 * abs(1 - H * delay) if (disc == "zoh" and k == 2) else abs(ref)
        err = abs(G[k] - ref) / scale
        assert err <= tol, (k, err, G[k], ref)
    # and without the delay correction ZOH would be visibly off: the check is sharp
    if disc == "zoh":
        assert abs(G[1] - s * H) / abs(s * H) > max(0.2 * wT, 5 * tol)


@pytest.mark.parametrize("disc", ["tustin", "zoh"])
@pytest.mark.parametrize("zeta", [0.7, 1.0, 2.0])
def test_svf_derivatives_approach_true_derivatives(disc, zeta):
    """For w << wn the filter outputs tend to sin, w cos, -w^2 sin: the relative
    error of the derivative estimates shrinks in proportion to w/wn."""
    wn, T = 200.0, 1e-4
    errs = []
    for ratio in (1 / 10, 1 / 100):
        w, G = sinusoid_gains(wn, zeta, T, disc, ratio)
        true = [1.0, 1j * w, -(w**2)]          # d^k/dt^k sin(w t) as phasors for sin input
        errs.append([abs(G[k] - true[k]) / abs(true[k]) for k in range(3)])
    for k in (range(3) if disc == "tustin" else range(2)):   # ZOH y2: see below
        assert errs[1][k] < errs[0][k] / 5, (k, errs)
        assert errs[1][k] <= 2.2 * zeta / 100 + 0.5 * wn * T / 100, (k, errs)


def test_svf_zoh_acceleration_lag():
    """Known limitation (reported): with ZOH the acceleration output mixes w(k) with
    states that lag it by ~T/2, so its error relative to the true w'' is about
    wn^2 T / (2 w) and GROWS as the signal gets slower -- unlike Tustin's.  This pins
    the current behaviour (it is what cont2discrete 'zoh' with D = [0, 0, wn^2] gives);
    a fix (e.g. using the held input w(k-1) in y2) must update this test."""
    wn, zeta, T = 200.0, 0.7, 1e-4
    errs = []
    for ratio in (1 / 10, 1 / 100):
        w, G = sinusoid_gains(wn, zeta, T, "zoh", ratio)
        errs.append(abs(G[2] + w**2) / w**2)
        _, Gt = sinusoid_gains(wn, zeta, T, "tustin", ratio)
        assert abs(Gt[2] + w**2) / w**2 < errs[-1] / 1.5
    w = wn / 100
    assert errs[1] > errs[0]                                  # slower signal, worse estimate
    assert errs[1] >= 0.7 * wn**2 * T / (2 * w)               # ~100 % error at w = wn/100


# --------------------------------------------------------------------------
# hand-computed steps (arithmetic written next to each expectation)
# --------------------------------------------------------------------------
@pytest.mark.parametrize("precision", PRECISIONS)
def test_svf_tustin_step(precision):
    # wn=10, zeta=0.5, T=0.1: h = 0.05, k0 = 100, k1 = 10, det = 1 + k1 h + k0 h^2 = 1.75
    # Bd = k0 T (h, 1)/det = (2/7, 40/7); Dd = (Bd/2, k0 - (k0 Bd0 + k1 Bd1)/2) = (1/7, 20/7, 400/7)
    # unit step from rest: y(0) = Dd;  y(1) = Cd Bd + Dd with Cd = [[6/7, 1/35], [-20/7, 4/7], ..]
    #   = (27/49, 260/49, 100 (1 - 27/49) - 10 * 260/49 = -400/49)
    f = StateVariableFilter(wn=10.0, zeta=0.5, T=0.1, disc="tustin", precision=precision)
    y = f.run([1.0, 1.0])
    assert list(y[0]) == approx([1 / 7, 20 / 7, 400 / 7], precision)
    assert list(y[1]) == approx([27 / 49, 260 / 49, -400 / 49], precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_svf_zoh_step_samples_the_step_response(precision):
    # exact ZOH: y(k) = (s(kT), s'(kT), wn^2 (1 - s) - 2 zeta wn s') with the textbook
    # s(t) = 1 - e^{-zeta wn t} (cos wd t + zeta/sqrt(1 - zeta^2) sin wd t)
    wn, z, T = 10.0, 0.5, 0.1
    f = StateVariableFilter(wn=wn, zeta=z, T=T, disc="zoh", precision=precision)
    y = f.run(np.ones(10))
    t = T * np.arange(10)
    wd = wn * math.sqrt(1 - z * z)
    s = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    ds = wn / math.sqrt(1 - z * z) * np.exp(-z * wn * t) * np.sin(wd * t)
    tol = 20 * TOL_EXACT[precision]
    np.testing.assert_allclose(y[:, 0], s, atol=tol)
    np.testing.assert_allclose(y[:, 1] / wn, ds / wn, atol=tol)
    np.testing.assert_allclose(y[:, 2] / wn**2, (wn**2 * (1 - s) - 2 * z * wn * ds) / wn**2, atol=tol)
    assert y[0, 0] == 0.0 and y[0, 1] == 0.0        # one-sample lag, no feed-through


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("disc", ["tustin", "zoh"])
def test_svf_steady_state(precision, disc):
    f = StateVariableFilter(wn=80.0, zeta=0.7, T=0.01, disc=disc, precision=precision)
    f.reset(2.5)
    y = f.run(np.full(20, 2.5))
    tol = 50 * TOL_EXACT[precision]
    np.testing.assert_allclose(y[:, 0], 2.5, rtol=tol)
    np.testing.assert_allclose(y[:, 1] / 80, 0.0, atol=tol * 2.5)
    np.testing.assert_allclose(y[:, 2] / 80**2, 0.0, atol=tol * 2.5)


# --------------------------------------------------------------------------
# properties (hypothesis), both precisions
# --------------------------------------------------------------------------
@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("disc", ["tustin", "zoh"])
@settings(max_examples=examples(60))
@given(x=st.lists(st.one_of(st.floats(-1e3, 1e3), st.sampled_from([math.nan, math.inf, -math.inf])),
                  min_size=1, max_size=80),
       wnT=st.floats(0.01, 3.0), zeta=st.floats(0.2, 3.0))
def test_svf_nonfinite_holds_last_input(precision, disc, x, wnT, zeta):
    T = 0.01
    f = StateVariableFilter(wn=wnT / T, zeta=zeta, T=T, disc=disc, precision=precision)
    g = StateVariableFilter(wn=wnT / T, zeta=zeta, T=T, disc=disc, precision=precision)
    y = f.run(x)
    assert np.all(np.isfinite(y))
    held, last = [], 0.0
    for v in x:
        last = v if math.isfinite(v) else last
        held.append(last)
    np.testing.assert_array_equal(y, g.run(held))     # bit-identical to the held signal


# --------------------------------------------------------------------------
# validation: every ijc_err_t code, the field and the value named
# --------------------------------------------------------------------------
@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("kw,code,field,value", [
    (dict(wn=0.0), 30, "svf.wn", 0.0),
    (dict(wn=-5.0), 30, "svf.wn", -5.0),
    (dict(wn=400.0, T=0.01), 30, "svf.wn", 400.0),          # wn T = 4 >= pi
    (dict(wn=32.0, T=0.1), 30, "svf.wn", 32.0),             # wn T = 3.2 >= pi
    (dict(wn=100.0, zeta=0.0), 31, "svf.zeta", 0.0),
    (dict(wn=100.0, zeta=-0.7), 31, "svf.zeta", -0.7),
    (dict(wn=100.0, T=0.0), 2, "T", 0.0),
])
def test_svf_codes(kw, code, field, value, precision):
    with pytest.raises(IjcConfigError) as ei:
        StateVariableFilter(precision=precision, **kw)
    check_error(ei.value, code, field, value)
    assert str(ei.value).startswith("StateVariableFilter:")


@pytest.mark.parametrize("kw,field,value", [
    (dict(wn=100.0, disc="foh"), "svf.disc", "foh"),
    (dict(wn=100.0, input="torque"), "svf.input", "torque"),
])
def test_svf_python_enum(kw, field, value):
    with pytest.raises(IjcConfigError) as ei:
        StateVariableFilter(**kw)
    check_error(ei.value, 0, field, value)


# --------------------------------------------------------------------------
# regressions found by an independent review (each failed before its fix)
# --------------------------------------------------------------------------
@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("disc", ["tustin", "zoh"])
@pytest.mark.parametrize("wnT", [1e-6, 1e-4, 1e-2, 1.0, 3.0])
def test_svf_rest_state_is_exact_for_any_wn_T(precision, disc, wnT):
    """At rest on a constant input the filter outputs (w, 0, 0) -- the rest state is
    (1, 0) per unit input in closed form, not a cancelling 2x2 solve."""
    T = 1e-3
    f = ij.StateVariableFilter(wnT / T, 0.7, T, disc=disc, precision=precision)
    w0 = 1234.5
    f.reset(w0)
    y = f.run(np.full(5, w0))
    eps = 1.2e-7 if precision == "float" else 2.3e-16
    wn = wnT / T
    # rounding floor of each output: eps times the size of its terms (w0, wn w0, wn^2 w0)
    np.testing.assert_allclose(y[:, 0], w0, rtol=20 * eps)
    assert np.all(np.abs(y[:, 1]) <= 20 * eps * wn * w0)
    assert np.all(np.abs(y[:, 2]) <= 20 * eps * wn * wn * w0)


def test_svf_frequency_whose_square_underflows_is_rejected():
    with pytest.raises(ij.IjcConfigError) as ei:
        ij.StateVariableFilter(1e-200, 0.7, 0.01)
    assert ei.value.field == "svf.wn"
