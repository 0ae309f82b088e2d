"""The saturation / rate-limit block (ijc_sat_*, ``ijc_rt.Saturation``), both precisions.

* hand-computed clamp and rate-limit sequences;
* properties: output in [lo, hi] for any finite input sequence; per-sample change
  <= rate*T (+ rounding) from the reset value 0 on; non-finite input -> FAULT, hold;
* validation: each bad field -> its ijc_err_t code, field and value named.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

from ijc_rt import IjcConfigError, Saturation
from ijc_rt.core.constants import SatFlag

from helpers import DT, PRECISIONS, TOL_EXACT, check_error, finite_inputs, r


# --------------------------------------------------------------------------
# hand-computed steps (arithmetic written next to each expectation)
# --------------------------------------------------------------------------
@pytest.mark.parametrize("precision", PRECISIONS)
def test_saturation_rate_sequence(precision):
    # [-1, 1], rate 10 /s, T = 0.01: at most 0.1 per sample, from the reset value 0
    #  x=5    -> 0.1   (HI|RATE)      x=5   -> 0.2 (HI|RATE)
    #  x=0.15 -> 0.15  (|0.15-0.2| <= 0.1)
    #  x=-5   -> clamp -1, rate-limited to 0.15 - 0.1 = 0.05 (LO|RATE)
    #  x=nan  -> hold 0.05 (FAULT)    x=0.1 -> 0.1
    #  x=2,2,2,... climbs 0.2, 0.3, ... and stops at 1 (limit wins over rate)
    s = Saturation(-1.0, 1.0, rate=10.0, T=0.01, precision=precision)
    x = [5, 5, 0.15, -5, math.nan, 0.1] + [2] * 10
    y, fl = s.run(x)
    exp_y = [0.1, 0.2, 0.15, 0.05, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.0]
    assert list(y) == pytest.approx(exp_y, abs=10 * TOL_EXACT[precision])
    hr, lr = SatFlag.HI | SatFlag.RATE, SatFlag.LO | SatFlag.RATE
    assert list(fl[:6]) == [hr, hr, 0, lr, SatFlag.FAULT, 0]
    assert y[-1] == 1.0 and fl[-1] == SatFlag.HI


@pytest.mark.parametrize("precision", PRECISIONS)
def test_saturation_clamp_sequence(precision):
    s = Saturation(-2.0, 3.0, precision=precision)
    y, fl = s.run([0.0, 5.0, -7.0, 2.5, -2.0, 3.0, 1e30])
    assert list(y) == [0.0, 3.0, -2.0, 2.5, -2.0, 3.0, 3.0]
    assert list(fl) == [0, SatFlag.HI, SatFlag.LO, 0, 0, 0, SatFlag.HI]
    s.reset(10.0)              # reset clamps: next rate-free step unaffected
    assert s.step(1.0) == 1.0


# --------------------------------------------------------------------------
# properties (hypothesis), both precisions
# --------------------------------------------------------------------------
EPS = {"double": float(np.finfo(np.float64).eps), "float": float(np.finfo(np.float32).eps)}
limit_pair = st.tuples(st.floats(-1e4, 1e4), st.floats(-1e4, 1e4)).map(sorted)


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=100)
@given(lim=limit_pair, rate=st.one_of(st.just(0.0), st.floats(1e-3, 1e5)),
       T=st.floats(1e-4, 0.1), data=st.data())
def test_saturation_bounds_and_rate(precision, lim, rate, T, data):
    lo, hi = r(lim[0], precision), r(lim[1], precision)
    assume(lo < hi)
    x = data.draw(st.one_of(finite_inputs(precision),
                            finite_inputs(precision, bound=3 * max(abs(lo), abs(hi), 1.0))))
    s = Saturation(lo, hi, rate=rate, T=T, precision=precision)
    y, fl = s.run(x)
    assert np.all(np.isfinite(y))
    assert np.all(y >= lo) and np.all(y <= hi), (y.min(), y.max(), lo, hi)
    assert not np.any(fl & SatFlag.FAULT)
    xr = np.asarray(x, dtype=DT[precision]).astype(float)
    # flags: HI set iff the output is below the input, LO iff above
    yv = y.astype(float)
    assert np.all(((fl & SatFlag.HI) != 0) == (yv < xr)), "HI flag"
    assert np.all(((fl & SatFlag.LO) != 0) == (yv > xr)), "LO flag"
    if rate > 0:
        dmax = r(r(rate, precision) * r(T, precision), precision)
        prev = np.concatenate([[min(max(0.0, lo), hi)], yv[:-1]])     # reset value 0, clamped
        tol = dmax * (1 + 4 * EPS[precision]) + 4 * EPS[precision] * np.maximum(abs(yv), abs(prev))
        assert np.all(np.abs(yv - prev) <= tol), np.max(np.abs(yv - prev) - tol)
    else:
        np.testing.assert_array_equal(yv, np.clip(xr, lo, hi))


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=60)
@given(x=st.lists(st.one_of(st.floats(-10, 10), st.sampled_from([math.nan, math.inf, -math.inf])),
                  min_size=1, max_size=80),
       rate=st.one_of(st.just(0.0), st.floats(1.0, 1e3)))
def test_saturation_nonfinite_holds(precision, x, rate):
    s = Saturation(-2.0, 3.0, rate=rate, T=0.01, precision=precision)
    y, fl = s.run(x)
    prev = 0.0
    for xi, yi, fi in zip(x, y, fl):
        assert math.isfinite(yi)
        if not math.isfinite(xi):
            assert fi == SatFlag.FAULT and yi == prev
        else:
            assert not fi & SatFlag.FAULT
        prev = yi


# --------------------------------------------------------------------------
# validation: every ijc_err_t code, the field and the value named
# --------------------------------------------------------------------------
NAN, INF = math.nan, math.inf


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("args,kw,code,field,value", [
    ((1.0, -1.0), {}, 10, "lo/hi", (1.0, -1.0)),
    ((1.0, 1.0), {}, 10, "lo/hi", (1.0, 1.0)),
    ((-1.0, INF), {}, 10, "lo/hi", (-1.0, INF)),
    ((-1.0, 1.0), dict(rate=-1.0), 11, "rate", -1.0),
    ((-1.0, 1.0), dict(rate=INF), 11, "rate", INF),
    ((-1.0, 1.0), dict(T=0.0), 2, "T", 0.0),
    ((-1.0, 1.0), dict(T=-0.01), 2, "T", -0.01),
])
def test_saturation_codes(args, kw, code, field, value, precision):
    with pytest.raises(IjcConfigError) as ei:
        Saturation(*args, precision=precision, **kw)
    check_error(ei.value, code, field, value)
    assert str(ei.value).startswith("Saturation:")
