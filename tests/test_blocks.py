"""The C blocks equal an independent computation of the same transfer functions.

References are built with scipy.signal (bilinear / cont2discrete / lfilter /
dlsim) from the continuous-time definitions in csrc/ijc_rt.h, never from the
C code's own coefficient formulas:

* PI  C(s) = K (1 + s Ti)/s = (K Ti s + K)/s:
  Tustin = scipy ``bilinear([K Ti, K], [1, 0], fs=1/T)``;
  backward Euler = the z-domain TF  K Ti + K T z/(z - 1)  written out by hand,
  both run with ``lfilter`` from rest;
* SVF  A = [[0, 1], [-wn^2, -2 zeta wn]], B = [0, wn^2],
  C = [[1, 0], [0, 1], [-wn^2, -2 zeta wn]], D = [0, 0, wn^2],
  ``cont2discrete`` 'bilinear' and 'zoh', ``dlsim`` from the steady state,
  all three outputs compared; discrete poles checked against exp(s_i T) (ZOH)
  and the Tustin map (1 + s T/2)/(1 - s T/2); the derivative outputs of a slow
  sinusoid checked against the continuous TF's gain/phase at that frequency.

Error measure: max |c - ref| / max |ref| per output.  Tolerances: 1e-9 in
double, 1e-4 in float (precision='float').
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scipy import signal

from ijc_rt import PI, StateVariableFilter

PRECISIONS = ["double", "float"]
TOL = {"double": 1e-9, "float": 1e-4}
DT = {"double": np.float64, "float": np.float32}

# the smallest wn*T used per precision: the float state-space filter's poles sit within
# ~wn T of z = 1 and its error grows roughly like eps/(wn T); measured: ~3e-5 at
# wn T = 3e-3 and zeta = 0.7, but over the 1e-4 budget at wn T = 5e-3 with zeta = 3 (the
# slow real pole then sits at 0.17 wn T), so the float comparison starts at wn T = 0.02.
WNT_MIN = {"double": 1e-3, "float": 0.02}


def rel_err(c: np.ndarray, ref: np.ndarray) -> float:
    scale = float(np.max(np.abs(ref)))
    assert scale > 0
    return float(np.max(np.abs(np.asarray(c, dtype=float) - ref))) / scale


def signal_for(seed: int, n: int, precision: str) -> np.ndarray:
    """A random test signal: white noise plus steps plus a ramp, as the C build sees it."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n)
    x += np.repeat(rng.uniform(-3, 3, n // 50 + 1), 50)[:n]
    x += np.linspace(0, rng.uniform(-2, 2), n)
    return x.astype(DT[precision]).astype(np.float64)


# --------------------------------------------------------------------------
# PI
# --------------------------------------------------------------------------
gain = st.floats(0.05, 200.0)
tzero = st.one_of(st.just(0.0), st.floats(1e-3, 3.0))
period = st.floats(1e-4, 0.1)


def pi_reference(K: float, Ti: float, T: float, disc: str, e: np.ndarray) -> np.ndarray:
    if disc == "tustin":
        b, a = signal.bilinear([K * Ti, K], [1.0, 0.0], fs=1.0 / T)
    else:
        # K Ti + K T z/(z - 1) = ((K Ti + K T) - K Ti z^-1) / (1 - z^-1)
        b, a = np.array([K * Ti + K * T, -K * Ti]), np.array([1.0, -1.0])
    return signal.lfilter(b, a, e)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("disc", ["tustin", "backward_euler"])
@settings(max_examples=40)
@given(K=gain, Ti=tzero, T=period, seed=st.integers(0, 2**32 - 1))
@example(K=2.0, Ti=0.5, T=0.01, seed=1)
@example(K=7.3, Ti=0.0, T=1e-4, seed=2)
@example(K=0.37, Ti=2.9, T=0.0123456789, seed=3)
@example(K=150.0, Ti=1e-3, T=0.1, seed=4)
def test_pi_matches_scipy(precision, disc, K, Ti, T, seed):
    dt = DT[precision]
    K, Ti, T = (float(dt(v)) for v in (K, Ti, T))       # the values the C build holds
    e = signal_for(seed, 1500, precision)
    u, fl = PI(K=K, Ti=Ti, T=T, disc=disc, precision=precision).run(e)
    assert not fl.any()
    ref = pi_reference(K, Ti, T, disc, e)
    assert rel_err(u, ref) <= TOL[precision], (K, Ti, T)


def test_pi_reference_is_not_trivially_equal():
    """The comparison discriminates: Tustin and backward Euler differ by far more
    than the tolerance, and so does a 1 % gain error."""
    e = signal_for(7, 500, "double")
    u, _ = PI(K=3.0, Ti=0.2, T=0.01, disc="tustin").run(e)
    assert rel_err(u, pi_reference(3.0, 0.2, 0.01, "backward_euler", e)) > 1e-4
    assert rel_err(u, pi_reference(3.03, 0.2, 0.01, "tustin", e)) > 1e-4


# --------------------------------------------------------------------------
# SVF
# --------------------------------------------------------------------------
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
@settings(max_examples=40)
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


# ---- poles -----------------------------------------------------------------
@pytest.mark.parametrize("disc", ["tustin", "zoh"])
@settings(max_examples=60)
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


# ---- frequency response: derivative outputs of a slow sinusoid --------------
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
