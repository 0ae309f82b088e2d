"""The thesis measures (ijc_rt.design.metrics.learning_time / recovery_time) against a brute-force
reading of their definitions (docs/theory.md §7), on random traces."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ijc_rt.design.metrics import learning_time, recovery_time

traces = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=4, max_size=60)


def _learn_brute(e, T, k0, k1, f):
    w = [abs(x) for x in e[k0:k1]]
    p = max(w)
    if p == 0:
        return math.nan
    for k in range(len(w) + 1):                         # first k after which every sample is below f p
        if all(x < f * p for x in w[k:]):
            return math.inf if k >= len(w) else k * T
    return math.inf


@given(traces, st.data(), st.sampled_from([0.1, 0.5, 0.9]))
def test_learning_time_is_its_definition(e, data, f):
    n = len(e)
    k0 = data.draw(st.integers(0, n - 2))
    k1 = data.draw(st.integers(k0 + 1, n))
    got = float(learning_time(np.array(e), 0.01, k0, k1, f))
    want = _learn_brute(e, 0.01, k0, k1, f)
    assert (math.isnan(got) and math.isnan(want)) or got == pytest.approx(want, abs=1e-12)


def _recover_brute(e, T, ke, kp, kend, band):
    d = [abs(x - e[ke - 1]) for x in e[ke:kend]]
    p = max(range(kp - ke), key=lambda i: (d[i], -i))   # first index of the peak
    if d[p] == 0:
        return math.nan
    for k in range(p, len(d) + 1):
        if all(x < band * d[p] for x in d[k:]):
            return math.inf if k >= len(d) else (k - p) * T
    return math.inf


@given(traces, st.data(), st.sampled_from([0.2, 0.5]))
def test_recovery_time_is_its_definition(e, data, band):
    n = len(e)
    ke = data.draw(st.integers(1, n - 1))
    kp = data.draw(st.integers(ke + 1, n))
    kend = data.draw(st.integers(kp, n))
    rec, peak = recovery_time(np.array(e), 0.01, ke, kp, kend, band)
    want = _recover_brute(e, 0.01, ke, kp, kend, band)
    assert (math.isnan(float(rec)) and math.isnan(want)) or float(rec) == pytest.approx(want, abs=1e-12)


def test_named_cases_and_refusals():
    e = np.array([0.0, 1.0, 0.8, 0.4, 0.2, 0.1])
    assert float(learning_time(e, 0.01, 0, 6, 0.5)) == pytest.approx(0.03)      # below 0.5 from sample 3 on
    assert math.isinf(float(learning_time(e[:3], 0.01, 0, 3, 0.5)))             # still above at the end
    assert math.isnan(float(learning_time(np.zeros(5), 0.01, 0, 5)))
    rec, pk = recovery_time(np.array([0.0, 0.0, 1.0, 0.6, 0.3, 0.0]), 0.01, 1, 4, 6, 0.5)
    assert float(rec) == pytest.approx(0.02) and float(pk) == 1.0
    with pytest.raises(ValueError, match="k0"):
        learning_time(e, 0.01, 3, 3)
    with pytest.raises(ValueError, match="fraction"):
        learning_time(e, 0.01, 0, 6, 1.5)
    with pytest.raises(ValueError, match="k_event"):
        recovery_time(e, 0.01, 0, 3, 6)
    # vectorised over trailing axes: every column its own answer
    two = np.stack([e, 2 * e], axis=1)
    assert learning_time(two, 0.01, 0, 6, 0.5).tolist() == pytest.approx([0.03, 0.03])
