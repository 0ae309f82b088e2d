"""The C recursive-least-squares block (csrc/ijc_rls.c, docs/theory.md §7).

* lambda = 1: equals the batch least-squares solution regularized by F(0)^-1 (numpy);
* lambda < 1: the EXACT form equals exponentially weighted batch LS, the
  APRIORI (Landau) form equals the documented recursion T4.3.14-15 (numpy);
* exact values of single steps, validation codes, rejection of non-finite
  data, dead zone, projection, covariance bound;
* hypothesis: long non-exciting runs and arbitrary finite data keep F
  symmetric, positive definite and bounded, b0 in its interval, all finite.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from ijc_rt import IjcConfigError
from ijc_rt.core.rls import RLS, RLSConfig
from ijc_rt.core.constants import RlsFlag
from helpers import examples

PRECS = ("double", "float")
TOL = {"double": 1e-9, "float": 2e-3}


def batch_ls(P, Y, theta0, sigma, lam):
    """argmin sum_j lam^(m-1-j) (y_j - theta^T phi_j)^2 + lam^m (theta-theta0)^T (sigma I)^-1 (theta-theta0)."""
    m, n = P.shape
    w = lam ** np.arange(m - 1, -1, -1, dtype=float)
    A = (P * w[:, None]).T @ P + lam**m * np.eye(n) / sigma
    b = (P * w[:, None]).T @ Y + lam**m * np.asarray(theta0) / sigma
    return np.linalg.solve(A, b), np.linalg.inv(A)


def landau_recursion(P, Y, theta0, sigma, lam):
    """The a priori form exactly as docs/theory.md §7 writes it (T4.3.14-15), in numpy."""
    n = P.shape[1]
    th = np.array(theta0, float)
    F = sigma * np.eye(n)
    for phi, y in zip(P, Y):
        eps = y - th @ phi
        g = F @ phi
        s = phi @ g
        th = th + g * eps / (1.0 + s)
        F = (F - np.outer(g, g) / (lam + s)) / lam
    return th, F


def data(seed, m, n, noise=0.1):
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(m, n))
    th = rng.normal(size=n)
    Y = P @ th + noise * rng.normal(size=m)
    return P, Y, rng.normal(size=n), th


def plain(n, **kw):
    """No projection, no bound, no dead zone: the textbook recursion."""
    base = dict(n=n, b0_index=-1, bound="none", dead_zone=0.0)
    base.update(kw)
    return RLSConfig(**base)


# --------------------------------------------------------------- vs numpy
@pytest.mark.parametrize("precision", PRECS)
@pytest.mark.parametrize("form", ["apriori", "exact"])
@pytest.mark.parametrize("seed,n", [(0, 3), (1, 7), (2, 12)])
def test_lambda_one_equals_regularized_batch_least_squares(precision, form, seed, n):
    P, Y, th0, _ = data(seed, 300, n)
    r = RLS(plain(n, lam=1.0, sigma=10.0, form=form), theta0=th0, precision=precision)
    r.run(P, Y)
    ref, Finv = batch_ls(P, Y, th0, 10.0, 1.0)
    np.testing.assert_allclose(r.theta, ref, atol=TOL[precision], rtol=TOL[precision])
    np.testing.assert_allclose(r.F, Finv, atol=TOL[precision] * 1e-2 if precision == "double" else 1e-5)


@pytest.mark.parametrize("precision", PRECS)
@pytest.mark.parametrize("lam", [0.8, 0.95, 0.99])
def test_exact_form_equals_weighted_batch_least_squares(precision, lam):
    P, Y, th0, _ = data(3, 250, 5)
    r = RLS(plain(5, lam=lam, sigma=10.0, form="exact"), theta0=th0, precision=precision)
    hist = r.run(P, Y)["theta"]
    for m in (10, 60, 250):   # at every stage, not only at the end
        ref, _ = batch_ls(P[:m], Y[:m], th0, 10.0, lam)
        np.testing.assert_allclose(hist[m - 1], ref, atol=TOL[precision], rtol=TOL[precision])


@pytest.mark.parametrize("precision", PRECS)
@pytest.mark.parametrize("lam", [0.8, 0.95])
def test_apriori_form_equals_documented_recursion_and_differs_from_weighted_ls(precision, lam):
    P, Y, th0, _ = data(4, 250, 5)
    r = RLS(plain(5, lam=lam, sigma=10.0, form="apriori"), theta0=th0, precision=precision)
    r.run(P, Y)
    th, F = landau_recursion(P, Y, th0, 10.0, lam)
    np.testing.assert_allclose(r.theta, th, atol=TOL[precision], rtol=TOL[precision])
    np.testing.assert_allclose(r.F, F, atol=1e-12 if precision == "double" else 1e-5, rtol=TOL[precision])
    if lam == 0.8 and precision == "double":   # docs/theory.md §7: ~1e-3 apart at lambda = 0.8
        ref, _ = batch_ls(P, Y, th0, 10.0, lam)
        assert 1e-5 < np.max(np.abs(th - ref)) < 1e-1


def test_run_equals_repeated_update():
    P, Y, th0, _ = data(5, 50, 4)
    a = RLS(RLSConfig(n=4, b0_min=0.01, b0_max=10.0, dead_zone=0.05), theta0=np.abs(th0))
    b = RLS(RLSConfig(n=4, b0_min=0.01, b0_max=10.0, dead_zone=0.05), theta0=np.abs(th0))
    out = a.run(P, Y)
    for k in range(50):
        e, f = b.update(P[k], Y[k])
        assert e == out["eps"][k] and f == out["flags"][k]
    assert np.array_equal(a.theta, b.theta) and np.array_equal(a.F, b.F)


# --------------------------------------------------------------- exact values
@pytest.mark.parametrize("precision", PRECS)
def test_exact_values_one_step(precision):
    phi, y = np.array([1.0, 2.0]), 3.0
    g = np.array([1.0, 2.0])                     # F(0) = I
    r = RLS(plain(2, lam=1.0, sigma=1.0), precision=precision)
    e, f = r.update(phi, y)
    assert e == 3.0 and f == RlsFlag.UPDATED
    np.testing.assert_allclose(r.theta, g * 3.0 / 6.0, rtol=1e-7)          # [0.5, 1]
    np.testing.assert_allclose(r.F, np.eye(2) - np.outer(g, g) / 6.0, rtol=1e-6)
    assert r.F[0, 1] == r.F[1, 0]
    # lambda = 1/2: a priori gain 1/(1 + s), exact gain 1/(lambda + s); same F
    for form, den in (("apriori", 6.0), ("exact", 5.5)):
        r = RLS(plain(2, lam=0.5, sigma=1.0, form=form), precision=precision)
        r.update(phi, y)
        np.testing.assert_allclose(r.theta, g * 3.0 / den, rtol=1e-6)
        np.testing.assert_allclose(r.F, (np.eye(2) - np.outer(g, g) / 5.5) / 0.5, rtol=1e-6)
    assert r.predict([1.0, 1.0]) == pytest.approx(3.0 * 3.0 / 5.5, rel=1e-6)


def test_defaults_documented():
    c = RLSConfig()
    assert (c.lam, c.sigma, c.form, c.bound, c.trace_max, c.reset_sigma) == (0.98, 100.0, "apriori", "reset", 1e4, 100.0)
    assert (c.b0_index, c.b0_min, c.b0_max, c.dead_zone) == (0, 1e-6, 1e6, 0.0)
    r = RLS(c)
    np.testing.assert_array_equal(r.F, 100.0 * np.eye(3))
    np.testing.assert_array_equal(r.theta, [1e-6, 0, 0])          # theta0 = 0 projected
    assert r.trace == 300.0


# --------------------------------------------------------------- safety
@pytest.mark.parametrize("precision", PRECS)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_data_rejected_state_untouched(precision, bad):
    P, Y, th0, _ = data(6, 20, 3)
    r = RLS(RLSConfig(n=3), theta0=[1.0, 0.0, 0.0], precision=precision)
    r.run(P, Y)
    th, F, cnt = r.theta, r.F, r.counters
    for phi, y in (([bad, 1.0, 1.0], 1.0), ([1.0, 1.0, 1.0], bad), ([0.0, bad, 0.0], 0.0)):
        e, f = r.update(phi, y)
        assert f == RlsFlag.REJECTED and e == 0.0
        assert np.array_equal(r.theta, th) and np.array_equal(r.F, F)
    assert r.counters["n_rejected"] == cnt["n_rejected"] + 3
    assert r.counters["n_updates"] == cnt["n_updates"]


def test_overflowing_finite_data_rejected_or_contained():
    r = RLS(RLSConfig(n=2, b0_index=-1))
    th, F = r.theta, r.F
    e, f = r.update([1e300, 1e300], 1.0)      # phi^T F phi overflows
    assert f & RlsFlag.REJECTED and np.array_equal(r.theta, th) and np.array_equal(r.F, F)
    e, f = r.update([1.0, 0.0], 1e300)        # finite but huge target: update, contained
    assert np.all(np.isfinite(r.theta)) and np.all(np.isfinite(r.F))


def test_dead_zone_freezes_estimate_and_covariance():
    r = RLS(plain(2, lam=0.9, dead_zone=0.5), theta0=[1.0, 1.0])
    th, F = r.theta, r.F
    e, f = r.update([1.0, 0.0], 1.4)          # eps = 0.4 <= 0.5
    assert f == RlsFlag.DEADZONE and e == pytest.approx(0.4)
    assert np.array_equal(r.theta, th) and np.array_equal(r.F, F)   # no lambda^-k growth either
    e, f = r.update([1.0, 0.0], 1.6)
    assert f == RlsFlag.UPDATED and r.counters == {"n_updates": 1, "n_deadzone": 1, "n_rejected": 0,
                                                "n_projected": 0, "n_resets": 0}


@pytest.mark.parametrize("precision", PRECS)
def test_projection_keeps_b0_in_interval(precision):
    r = RLS(RLSConfig(n=2, b0_index=0, b0_min=0.5, b0_max=2.0, bound="none"), theta0=[1.0, 0.0],
            precision=precision)
    e, f = r.update([1.0, 0.0], -100.0)       # pulls b0 far below
    assert f & RlsFlag.PROJECTED and r.theta[0] == 0.5
    e, f = r.update([1.0, 0.0], 1e4)
    assert f & RlsFlag.PROJECTED and r.theta[0] == 2.0
    # a negative-gain interval is allowed; one containing 0 is not
    RLS(RLSConfig(n=2, b0_min=-2.0, b0_max=-0.5))
    with pytest.raises(IjcConfigError) as ei:
        RLS(RLSConfig(n=2, b0_min=-1.0, b0_max=1.0))
    assert ei.value.code == 78


@pytest.mark.parametrize("bound", ["reset", "scale"])
def test_trace_bound_under_zero_regressor(bound):
    """lambda < 1 and phi = 0: F grows like lambda^-k without the bound (wind-up)."""
    m = 2000
    free = RLS(plain(3, lam=0.95, sigma=1.0))
    free.run(np.zeros((m // 10, 3)), np.ones(m // 10))
    assert free.trace == pytest.approx(3.0 * 0.95 ** -(m // 10), rel=1e-9)     # the wind-up
    r = RLS(RLSConfig(n=3, lam=0.95, sigma=1.0, bound=bound, trace_max=50.0, reset_sigma=2.0,
                      b0_index=-1))
    out = r.run(np.zeros((m, 3)), np.ones(m))
    assert np.any(out["flags"] & RlsFlag.COV_RESET)
    assert r.trace <= 50.0
    assert r.counters["n_resets"] > 0


# --------------------------------------------------------------- properties
def _check_cov(r, trace_max):
    F = r.F
    assert np.array_equal(F, F.T)                                  # bitwise symmetric
    assert np.all(np.isfinite(F)) and np.all(np.isfinite(r.theta))
    if r.fact == "ud":
        # positive definite by construction: F = U diag(d) U^T with U unit upper
        # triangular and every d_j > 0 (the product formed in float may be
        # numerically singular when cond F is beyond 1/eps; the factors are not)
        U, d = r.factors
        assert np.all(np.isfinite(U)) and np.all(d > 0) and np.all(np.isfinite(d))
        assert np.array_equal(np.diag(U), np.ones(r.n)) and not np.any(np.tril(U, -1))
        assert r.trace <= trace_max                                   # exactly, as the C core sums it
        return
    # positive definite, certified as the C core certifies it: a Cholesky
    # factorization succeeds (eigvalsh cannot resolve eigenvalues below
    # ~eps * |F|, which a legitimately converged F may have)
    np.linalg.cholesky(F.astype(float))
    assert np.all(np.diag(F) > 0)
    assert np.trace(F) <= trace_max * (1 + 1e-6)                     # bounded


@settings(max_examples=examples(25), deadline=None)
@given(precision=st.sampled_from(PRECS), form=st.sampled_from(["apriori", "exact"]),
       bound=st.sampled_from(["reset", "scale"]),
       lam=st.floats(0.5, 1.0), kind=st.sampled_from(["zero", "constant"]),
       n=st.integers(1, 12), seed=st.integers(0, 2**16),
       level=st.floats(-1e3, 1e3, allow_nan=False), fact=st.sampled_from(["ud", "full"]))
def test_long_non_exciting_runs_stay_symmetric_pd_bounded(precision, form, bound, lam, kind, n, seed, level, fact):
    rng = np.random.default_rng(seed)
    m = 3000
    if kind == "zero":
        P = np.zeros((m, n))
    else:
        P = np.tile(rng.normal(size=n) * level, (m, 1))
    Y = rng.normal(size=m) * abs(level) + level
    cfg = RLSConfig(n=n, lam=lam, sigma=100.0, form=form, bound=bound, trace_max=1e4,
                    reset_sigma=100.0, b0_index=0, b0_min=0.1, b0_max=10.0, fact=fact)
    r = RLS(cfg, theta0=np.ones(n), precision=precision)
    out = r.run(P, Y)
    _check_cov(r, 1e4)
    assert 0.1 <= out["theta"][:, 0].min() and out["theta"][:, 0].max() <= 10.0
    assert np.all(np.isfinite(out["eps"])) and np.all(np.isfinite(out["theta"]))


finite_any = st.floats(allow_nan=False, allow_infinity=False, width=32)


@settings(max_examples=examples(40), deadline=None)
@given(precision=st.sampled_from(PRECS), form=st.sampled_from(["apriori", "exact"]),
       lam=st.floats(0.5, 1.0), n=st.integers(1, 6),
       rows=st.lists(st.lists(finite_any, min_size=7, max_size=7), min_size=1, max_size=60),
       fact=st.sampled_from(["ud", "full"]))
def test_whatever_finite_data_nothing_non_finite(precision, form, lam, n, rows, fact):
    """Arbitrary finite data (up to +-3.4e38, in float too): estimates and F stay
    finite, F symmetric PD with trace <= trace_max, b0 inside its interval."""
    A = np.array(rows, dtype=float)
    P, Y = A[:, :n], A[:, 6]
    r = RLS(RLSConfig(n=n, lam=lam, form=form, b0_min=0.01, b0_max=100.0, fact=fact), precision=precision)
    out = r.run(np.tile(P, (5, 1)), np.tile(Y, 5))
    _check_cov(r, 1e4)
    assert np.all(np.isfinite(out["eps"])) and np.all(np.isfinite(out["theta"]))
    assert 0.01 <= out["theta"][:, 0].min() and out["theta"][:, 0].max() <= 100.0


# --------------------------------------------------------------- convergence / tracking
@pytest.mark.parametrize("precision", PRECS)
@pytest.mark.parametrize("form", ["apriori", "exact"])
def test_lambda_below_one_tracks_a_parameter_step(precision, form):
    """ydot(k+1) = -a1 ydot(k) + b0 u(k) + h; (a1, b0, h) jump at k = 1000.
    lambda = 0.98 recovers within 1 % in 500 samples (5 s at 10 ms); lambda = 1
    is still > 5 % off then."""
    rng = np.random.default_rng(7)
    m = 2000
    u = rng.choice([-1.0, 1.0], size=m) * 2.0
    th1, th2 = np.array([1.2, 0.9, 0.5]), np.array([0.6, 0.7, -0.3])  # [b0, -a1, h]
    w = np.zeros(m + 1)
    for k in range(m):
        th = th1 if k < 1000 else th2
        w[k + 1] = th[1] * w[k] + th[0] * u[k] + th[2]
    P = np.column_stack([u, w[:-1], np.ones(m)])
    Y = w[1:]
    errs = {}
    for lam in (0.98, 1.0):
        r = RLS(RLSConfig(n=3, lam=lam, form=form, b0_min=0.01, b0_max=100.0), theta0=[1.0, 0.5, 0.0],
                precision=precision)
        hist = r.run(P, Y)["theta"]
        np.testing.assert_allclose(hist[999], th1, rtol=1e-3 if precision == "float" else 1e-4)
        errs[lam] = np.max(np.abs(hist[1500] - th2) / np.abs(th2))
    assert errs[0.98] < 0.01
    assert errs[1.0] > 0.05


# --------------------------------------------------------------- validation
@pytest.mark.parametrize("kw,code,field", [
    (dict(n=0), 70, "n"), (dict(n=13), 70, "n"),
    (dict(lam=0.0), 71, "lam"), (dict(lam=1.01), 71, "lam"), (dict(lam=float("nan")), 71, "lam"),
    (dict(sigma=0.0), 72, "sigma"), (dict(sigma=float("inf")), 72, "sigma"),
    (dict(form=5), 0, "form"), (dict(bound=9), 0, "bound"),
    (dict(trace_max=200.0), 75, "trace_max"),            # < n sigma = 300
    (dict(reset_sigma=0.0), 76, "reset_sigma"),
    (dict(reset_sigma=1e4), 75, "trace_max"),            # n reset_sigma > trace_max
    (dict(b0_index=3), 77, "b0_index"), (dict(b0_index=-2), 77, "b0_index"),
    (dict(b0_min=2.0, b0_max=1.0), 78, "b0_min/b0_max"), (dict(b0_min=0.0), 78, "b0_min/b0_max"),
    (dict(dead_zone=-1.0), 79, "dead_zone"), (dict(dead_zone=float("nan")), 79, "dead_zone"),
])
def test_validation_codes_name_the_field(kw, code, field):
    with pytest.raises(IjcConfigError) as ei:
        RLS(RLSConfig(**kw))
    assert ei.value.code == code and ei.value.field == field


def test_enum_codes_from_c():
    """Unknown form / bound reach the C validation when forced past the Python enum check."""
    from ijc_rt.core._lib import backend
    be = backend()
    c = be.ffi.new("ijc_rls_cfg_t *")
    r = be.ffi.new("ijc_rls_t *")
    for field, code in (("form", 73), ("bound", 74)):
        be.lib.ijc_rls_cfg_default(c)
        setattr(c, field, 7)
        assert be.lib.ijc_rls_init(r, c, be.ffi.NULL) == code
    be.lib.ijc_rls_cfg_default(c)
    c.bound = 0                      # bound none: trace_max is not checked
    c.trace_max = -1.0
    assert be.lib.ijc_rls_init(r, c, be.ffi.NULL) == 0
