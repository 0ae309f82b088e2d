"""The PI block (ijc_pi_*, ``ijc_rt.PI``): every test of it, both precisions.

* equals scipy: C(s) = K (1 + s Ti)/s = (K Ti s + K)/s, Tustin = scipy
  ``bilinear([K Ti, K], [1, 0], fs=1/T)``, backward Euler = the z-domain TF
  K Ti + K T z/(z - 1) written out by hand, both run with ``lfilter`` from rest
  (tolerance 1e-9 double, 1e-4 float, of max |c - ref| / max |ref|);
* hand-computed steps of each discretisation and anti-windup (1e-14 double, 2e-6 float);
* properties: output within limits, integrator inside [u_min, u_max] however long
  the saturation (clamp, backcalc); the documented recovery bound -- once the error has
  the sign that leaves the limit the output is strictly inside after at most 2 samples
  (Tustin) / 1 sample (backward Euler); aw='none' winds up; non-finite or overflowing
  inputs -> FAULT, previous output held, state finite;
* validation: each bad field -> its ijc_err_t code, field and value named.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings, strategies as st
from scipy import signal

from ijc_rt import IjcConfigError, PI
from ijc_rt.core.constants import SatFlag

from helpers import (DT, PRECISIONS, TOL_EXACT, approx, check_error, finite_inputs, r, rel_err,
                     signal_for)


# --------------------------------------------------------------------------
# equal an independent scipy.signal computation of the same transfer function
# --------------------------------------------------------------------------
TOL = {"double": 1e-9, "float": 1e-4}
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
# hand-computed steps (arithmetic written next to each expectation)
# --------------------------------------------------------------------------
@pytest.mark.parametrize("precision", PRECISIONS)
def test_pi_tustin_steps(precision):
    # K=2, Ti=0.5, T=0.01:  kp = K Ti = 1,  ki = K T / 2 = 0.01
    # e=1: u = kp e + I + ki (e + e_prev) = 1 + 0    + 0.01 (1 + 0) = 1.01,  I = 0.01
    # e=1: u =                             1 + 0.01 + 0.01 (1 + 1) = 1.03,  I = 0.03
    # e=1: u =                             1 + 0.03 + 0.02         = 1.05,  I = 0.05
    # e=0: u =                             0 + 0.05 + 0.01 (0 + 1) = 0.06,  I = 0.06
    pi = PI(K=2.0, Ti=0.5, T=0.01, disc="tustin", precision=precision)
    u, fl = pi.run([1.0, 1.0, 1.0, 0.0])
    assert list(u) == approx([1.01, 1.03, 1.05, 0.06], precision)
    assert not fl.any()
    assert pi.integrator == approx(0.06, precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_pi_backward_euler_steps(precision):
    # K=2, Ti=0.5, T=0.01:  kp = 1, ki = K T = 0.02
    # e=1: u = 1 + 0 + 0.02 = 1.02;  e=1: 1 + 0.02 + 0.02 = 1.04;  e=1: 1.06
    # e=-1: u = -1 + 0.06 - 0.02 = -0.96
    pi = PI(K=2.0, Ti=0.5, T=0.01, disc="backward_euler", precision=precision)
    u, _ = pi.run([1.0, 1.0, 1.0, -1.0])
    assert list(u) == approx([1.02, 1.04, 1.06, -0.96], precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_pi_pure_integrator_and_reset(precision):
    # Ti = 0 -> pure integrator K/s; Tustin K=4, T=0.25: ki = 0.5
    # e = 1, 1, 1 -> u = 0.5, 1.5, 2.5   (trapezoids of height 1, width 0.25, times 4)
    pi = PI(K=4.0, Ti=0.0, T=0.25, precision=precision)
    assert [pi.step(1.0) for _ in range(3)] == [0.5, 1.5, 2.5]
    pi.reset(-3.0)
    # I0 = -3, e_prev = 0: e=2 -> u = -3 + 0.5 (2 + 0) = -2
    assert pi.step(2.0) == -2.0


@pytest.mark.parametrize("precision", PRECISIONS)
def test_pi_clamping_steps(precision):
    # Tustin K=10, Ti=0.1, T=0.1, limits [-1, 1]: kp = 1, ki = 0.5
    # e=1   : u = 1 + 0 + 0.5 (1 + 0)       = 1.5 -> 1 (HI); dI = 0.5 pushes up: dropped, I = 0
    # e=1   : u = 1 + 0 + 0.5 (1 + 1)       = 2   -> 1 (HI); I = 0
    # e=-0.2: u = -0.2 + 0 + 0.5 (-0.2 + 1) = 0.2  inside;  I = 0.4
    # e=-0.2: u = -0.2 + 0.4 + 0.5 (-0.4)   = 0.0  inside;  I = 0.2
    pi = PI(K=10.0, Ti=0.1, T=0.1, aw="clamp", limits=(-1.0, 1.0), precision=precision)
    u, fl = pi.run([1.0, 1.0])
    assert list(u) == [1.0, 1.0] and list(fl) == [SatFlag.HI, SatFlag.HI]
    assert pi.integrator == 0.0
    assert pi.step(-0.2) == approx(0.2, precision)
    assert pi.integrator == approx(0.4, precision)
    assert abs(pi.step(-0.2)) <= TOL_EXACT[precision]
    assert pi.integrator == approx(0.2, precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_pi_backcalc_steps(precision):
    # backward Euler K=10, Ti=0.1, T=0.1, Tt=0.2, limits [-1, 1]: kp = 1, ki = 1, T/Tt = 0.5
    # e=1 : u = 1 + 0 + 1      = 2     -> 1  (HI), I = 0 + 1 + 0.5 (1 - 2)       = 0.5
    # e=1 : u = 1 + 0.5 + 1    = 2.5   -> 1  (HI), I = 0.5 + 1 + 0.5 (1 - 2.5)   = 0.75
    # e=-1: u = -1 + 0.75 - 1  = -1.25 -> -1 (LO), I = 0.75 - 1 + 0.5 (-1 + 1.25) = -0.125
    # e=0 : u = 0 - 0.125 + 0  = -0.125
    pi = PI(K=10.0, Ti=0.1, T=0.1, disc="backward_euler", aw="backcalc", Tt=0.2,
            limits=(-1.0, 1.0), precision=precision)
    u, fl = pi.run([1.0, 1.0, -1.0, 0.0])
    assert list(u) == approx([1.0, 1.0, -1.0, -0.125], precision)
    assert list(fl) == [SatFlag.HI, SatFlag.HI, SatFlag.LO, 0]
    assert pi.integrator == approx(-0.125, precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_pi_no_antiwindup_winds_up_exact_steps(precision):
    # same but aw='none': I = 1, 2, 3 while the output sits at 1
    pi = PI(K=10.0, Ti=0.1, T=0.1, disc="backward_euler", aw="none", limits=(-1.0, 1.0),
            precision=precision)
    u, _ = pi.run([1.0, 1.0, 1.0])
    assert list(u) == [1.0, 1.0, 1.0]
    assert pi.integrator == approx(3.0, precision)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_pi_fault_holds(precision):
    pi = PI(K=2.0, Ti=0.5, T=0.01, precision=precision)
    u, fl = pi.run([1.0, math.nan, math.inf, 1.0])
    # NaN and Inf hold 1.01 and leave the state alone, so the 4th sample is the 2nd step
    assert list(u) == approx([1.01, 1.01, 1.01, 1.03], precision)
    assert list(fl) == [0, SatFlag.FAULT, SatFlag.FAULT, 0]


# --------------------------------------------------------------------------
# properties (hypothesis), both precisions
# --------------------------------------------------------------------------
pi_gains = st.tuples(st.floats(0.05, 100.0), st.one_of(st.just(0.0), st.floats(1e-3, 2.0)),
                     st.floats(1e-3, 0.05))


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("aw", ["clamp", "backcalc"])
@pytest.mark.parametrize("disc", ["tustin", "backward_euler"])
@settings(max_examples=50)
@given(g=pi_gains, lim=st.tuples(st.floats(-50, 0.0, exclude_max=True), st.floats(0.0, 50, exclude_min=True)),
       tt=st.floats(1.0, 20.0), data=st.data())
def test_pi_limits_and_integrator_bounded(precision, aw, disc, g, lim, tt, data):
    K, Ti, T = g
    umin, umax = r(lim[0], precision), r(lim[1], precision)
    assume(umin < umax)
    pi = PI(K=K, Ti=Ti, T=T, disc=disc, aw=aw, Tt=T * tt, limits=(umin, umax), precision=precision)
    # long saturation: a long run of one-signed errors, then arbitrary ones
    n_sat = data.draw(st.integers(0, 400))
    sign = data.draw(st.sampled_from([-1.0, 1.0]))
    tail = data.draw(finite_inputs(precision, max_size=60, bound=1e6))
    e = [sign * 1e3] * n_sat + tail
    for ek in e:
        u = pi.step(ek)
        assert math.isfinite(u) and umin <= u <= umax
        assert umin <= pi.integrator <= umax, (pi.integrator, umin, umax)


def _recovery(precision, disc, aw, K, Ti, T, umin, umax, n_sat, e_sat, e_leave, Tt=None):
    """Saturate high with n_sat samples of e_sat > 0, then feed e_leave (< 0).
    Returns (#samples of the leaving phase before the output is strictly below umax,
    outputs of the leaving phase)."""
    pi = PI(K=K, Ti=Ti, T=T, disc=disc, aw=aw, Tt=Tt if Tt else 5 * T, limits=(umin, umax),
            precision=precision)
    u_sat, _ = pi.run(e_sat * np.ones(n_sat))
    u, _ = pi.run(e_leave)
    inside = np.nonzero(u < umax)[0]
    return (int(inside[0]) if inside.size else len(u)), u, u_sat


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("aw", ["clamp", "backcalc"])
@pytest.mark.parametrize("disc", ["tustin", "backward_euler"])
@settings(max_examples=60)
@given(g=pi_gains, umax=st.floats(0.1, 20.0), span=st.floats(0.1, 40.0), tt=st.floats(1.0, 20.0),
       n_sat=st.integers(1, 300), e_sat=st.floats(1e-2, 1e4), data=st.data())
def test_pi_recovery_bound(precision, aw, disc, g, umax, span, tt, n_sat, e_sat, data):
    """The documented bound, proven over random gains, limits and error sequences:
    after saturating high, once e < 0 for consecutive samples the output is strictly
    below u_max from the 2nd (Tustin) / 1st (backward Euler) such sample on.

    The leaving errors are bounded away from zero relative to the output scale
    (K T |e| >= 1e-3 (|u_min| + |u_max|)): a decrement below the rounding unit of
    u_max cannot move a floating-point output off the limit (see the report)."""
    K, Ti, T = g
    umax = r(umax, precision)
    umin = r(umax - span, precision)
    assume(umin < umax)
    scale = abs(umin) + abs(umax)
    emin = 1e-3 * scale / (K * T)
    mags = data.draw(st.lists(st.floats(1.0, 1e3), min_size=3, max_size=30))
    e_leave = -emin * np.asarray(mags)
    k, u, u_sat = _recovery(precision, disc, aw, K, Ti, T, umin, umax, n_sat, e_sat, e_leave, T * tt)
    bound = 2 if disc == "tustin" else 1
    assert k < bound, (k, u[:4], umax)
    # and it stays strictly below the limit for the rest of the leaving phase
    assert np.all(u[bound - 1:] < umax), u
    assert np.all(u >= umin)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("disc", ["tustin", "backward_euler"])
@settings(max_examples=30)
@given(K=st.floats(0.5, 20.0), Ti=st.floats(0.0, 0.5), n_sat=st.integers(200, 600),
       e_sat=st.floats(5.0, 50.0))
def test_pi_no_antiwindup_winds_up(precision, disc, K, Ti, n_sat, e_sat):
    """Contrast: without anti-windup the same recovery takes many more samples."""
    T, umin, umax = 0.01, -1.0, 1.0
    e_leave = -1.0 * np.ones(3000)
    k_none, _, _ = _recovery(precision, disc, "none", K, Ti, T, umin, umax, n_sat, e_sat, e_leave)
    k_clamp, _, _ = _recovery(precision, disc, "clamp", K, Ti, T, umin, umax, n_sat, e_sat, e_leave)
    # the unclamped integrator holds ~ n_sat K T e_sat and unwinds at K T per sample
    assert k_clamp <= 1
    assert k_none >= 50 * max(k_clamp, 1), (k_none, k_clamp)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("aw", ["clamp", "backcalc", "none"])
@pytest.mark.parametrize("disc", ["tustin", "backward_euler"])
@pytest.mark.parametrize("limits", [None, (-5.0, 5.0)])
@settings(max_examples=40)
@given(K=st.floats(0.5, 100.0), Ti=st.floats(2.0 / 0.5, 10.0),
       x=st.lists(st.one_of(st.floats(-100, 100),
                            st.sampled_from(["nan", "inf", "-inf", "big", "-big"])),
                  min_size=1, max_size=60))
def test_pi_nonfinite_and_huge_inputs(precision, aw, disc, limits, K, Ti, x):
    """NaN / Inf / overflowing inputs (K Ti >= 2 makes K Ti * BIG overflow): FAULT set,
    the previous output held, the state untouched and finite."""
    big = {"double": 1e308, "float": 3e38}[precision]
    vals = [{"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "big": big, "-big": -big}.get(v, v)
            if isinstance(v, str) else v for v in x]
    pi = PI(K=K, Ti=Ti, T=0.01, disc=disc, aw=aw, Tt=0.05, limits=limits, precision=precision)
    u, fl = pi.run(vals)
    prev = 0.0
    for v, ui, fi in zip(vals, u, fl):
        assert math.isfinite(ui)
        bad = not math.isfinite(v) or abs(v) >= big
        if bad:
            assert fi == SatFlag.FAULT and ui == prev, (v, ui, prev, fi)
        else:
            assert not fi & SatFlag.FAULT
        prev = ui
    assert math.isfinite(pi.integrator)
    st_ = pi._c.st
    assert math.isfinite(st_.e_prev) and math.isfinite(st_.u_prev)


# --------------------------------------------------------------------------
# validation: every ijc_err_t code, the field and the value named
# --------------------------------------------------------------------------
NAN, INF = math.nan, math.inf


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("kw,code,field,value", [
    (dict(K=0.0), 20, "K", 0.0),
    (dict(K=-2.0), 20, "K", -2.0),
    (dict(K=NAN), 20, "K", NAN),
    (dict(K=1.0, Ti=-0.1), 21, "Ti", -0.1),
    (dict(K=1.0, T=0.0), 2, "T", 0.0),
    (dict(K=1.0, T=-0.01), 2, "T", -0.01),
    (dict(K=1.0, T=0.01, aw="backcalc", Tt=0.005), 24, "Tt", 0.005),
    (dict(K=1.0, limits=(1.0, 1.0)), 25, "u_min/u_max", (1.0, 1.0)),
    (dict(K=1.0, limits=(2.0, -2.0)), 25, "u_min/u_max", (2.0, -2.0)),
    (dict(K=1.0, limits=(-INF, 1.0)), 25, "u_min/u_max", (-INF, 1.0)),
])
def test_pi_codes(kw, code, field, value, precision):
    with pytest.raises(IjcConfigError) as ei:
        PI(precision=precision, **kw)
    check_error(ei.value, code, field, value)
    assert str(ei.value).startswith("PI:")


@pytest.mark.parametrize("kw,field,value", [
    (dict(K=1.0, disc="trapezoid"), "disc", "trapezoid"),
    (dict(K=1.0, aw="integrate"), "aw", "integrate"),
])
def test_pi_python_enum(kw, field, value):
    with pytest.raises(IjcConfigError) as ei:
        PI(**kw)
    check_error(ei.value, 0, field, value)
