"""Bierman's U-D factorised RLS update (csrc/ijc_rls.c, docs/theory.md section 11).

* U-D and the full-covariance form agree in double over random regressor sequences whose
  condition number reaches 1e8 (hypothesis), and in float the U-D form is the one that stays
  close to the double reference;
* the defaults of the Python configs are the C core's, per build (U-D in float);
* every thesis run (chapter 5, every variant): covariance resets in float <= double + 2, the
  float tracking errors within 5 % of double or within the double build's own spread under
  half-ulp input perturbations (the quantised adaptive loop amplifies them), the float and
  double ensembles alike, float = double within 5 % with ideal quantisers, and every thesis
  claim has the same verdict in both precisions.
"""
from __future__ import annotations

import tomllib
import warnings
from dataclasses import fields
from functools import lru_cache

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from ijc_rt import IjcConfigError
from ijc_rt.core.adaptive import AdaptiveConfig
from ijc_rt.core.constants import RlsFact, St
from ijc_rt.core.rls import RLS, RLSConfig, c_defaults


def _ill_conditioned(seed: int, n: int, m: int, cond: float) -> tuple[np.ndarray, np.ndarray]:
    """m regressors whose sample covariance has condition number ~cond (random rotation of
    log-spaced scales), and targets from a fixed theta plus small noise."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    scale = np.logspace(0.0, -0.5 * np.log10(cond), n)
    P = (rng.normal(size=(m, n)) * scale) @ Q.T
    th = rng.normal(size=n)
    return P, P @ th + 1e-3 * rng.normal(size=m)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**16), n=st.integers(1, 11), log_cond=st.floats(0.0, 8.0),
       lam=st.floats(0.95, 1.0), form=st.sampled_from(["apriori", "exact"]))
def test_ud_equals_full_in_double(seed, n, log_cond, lam, form):
    """Tolerance: both are backward stable; their difference is bounded by a few eps times
    cond(F) relative to |F| (Bierman 1977, ch. VI; Verhaegen and Van Dooren 1986), with
    cond(F) <= cond of the data ~ 1e8 here: 1e-16 * 1e8 * 100 = 1e-6 relative.  Measured worst
    over 2000 examples: 3e-9 (covariance), 2e-10 (theta)."""
    P, Y = _ill_conditioned(seed, n, 60, 10.0**log_cond)
    cfg = dict(n=n, lam=lam, form=form, sigma=100.0, bound="none", b0_index=-1)
    a = RLS(RLSConfig(**cfg, fact="full"), precision="double")
    b = RLS(RLSConfig(**cfg, fact="ud"), precision="double")
    ha, hb = a.run(P, Y)["theta"], b.run(P, Y)["theta"]
    assert a.counters["n_resets"] == b.counters["n_resets"] == 0
    Fa, Fb = a.F, b.F
    assert np.max(np.abs(Fa - Fb)) <= 1e-6 * np.max(np.abs(Fa))
    assert np.max(np.abs(ha - hb)) <= 1e-6 * max(1.0, np.max(np.abs(ha)))


def test_ud_in_float_stays_near_the_double_reference():
    """An 11-parameter (model 1 size) sequence whose F reaches cond 1e6: the float U-D covariance
    stays within 1e-4 of the double one relative to its largest entry (measured 1.4e-6: float
    eps 1.2e-7 times a growth of ~10) and never resets; the float full form, whose certificate
    refuses a cond F beyond ~4e5 in float, resets and ends 98 % off (measured)."""
    P, Y = _ill_conditioned(3, 11, 400, 1e6)
    cfg = dict(n=11, lam=0.98, sigma=100.0, b0_index=-1, trace_max=1e8)
    ref = RLS(RLSConfig(**cfg, fact="full"), precision="double")
    ref.run(P, Y)
    ud = RLS(RLSConfig(**cfg, fact="ud"), precision="float")
    ud.run(P, Y)
    full = RLS(RLSConfig(**cfg, fact="full"), precision="float")
    full.run(P, Y)
    assert ref.counters["n_resets"] == ud.counters["n_resets"] == 0 < full.counters["n_resets"]
    assert np.linalg.cond(ref.F) > 1e6
    assert np.max(np.abs(ud.F - ref.F)) <= 1e-4 * np.max(np.abs(ref.F))
    assert np.max(np.abs(ud.theta - ref.theta)) <= 1e-4
    assert np.max(np.abs(full.F - ref.F)) > 0.5 * np.max(np.abs(ref.F))


def test_factors_and_trace():
    r = RLS(RLSConfig(n=3, b0_index=-1, fact="ud"), precision="double")
    r.update([1.0, 2.0, 3.0], 1.0)
    U, d = r.factors
    np.testing.assert_allclose(U @ np.diag(d) @ U.T, r.F, rtol=1e-14)
    # exact rank-one update, numpy: F = (F - F phi phi^T F / (lam + phi^T F phi)) / lam
    phi, F0 = np.array([1.0, 2.0, 3.0]), 100.0 * np.eye(3)
    g = F0 @ phi
    np.testing.assert_allclose(r.F, (F0 - np.outer(g, g) / (0.98 + phi @ g)) / 0.98, rtol=1e-12)
    assert r.trace == pytest.approx(np.trace(r.F), rel=1e-14)
    with pytest.raises(ValueError, match="full covariance"):
        _ = RLS(RLSConfig(n=3, b0_index=-1, fact="full")).factors


def test_unknown_factorisation_is_refused():
    with pytest.raises(IjcConfigError, match="fact"):
        RLS(RLSConfig(n=3, fact="cholesky"))


@pytest.mark.parametrize("precision", ["double", "float"])
def test_python_defaults_are_the_c_defaults(precision):
    """One source of truth: every RLSConfig / AdaptiveConfig default equals the C
    ``*_cfg_default`` value of that build, and 'auto' picks the build's factorisation."""
    from ijc_rt.core._lib import backend
    be = backend(precision)
    for cls, ctype, fn in ((RLSConfig, "ijc_rls_cfg_t", "ijc_rls_cfg_default"),
                           (AdaptiveConfig, "ijc_adapt_cfg_t", "ijc_adapt_cfg_default")):
        c = be.ffi.new(ctype + " *")
        getattr(be.lib, fn)(c)
        py = be.ffi.new(ctype + " *")            # zeroed: only what fill() writes is set ...
        if cls is AdaptiveConfig:                # ... plus what it leaves to the model / the build
            for k in ("n", "b0_index", "b0_min", "b0_max", "fact"):
                setattr(py.rls, k, getattr(c.rls, k))
        else:
            py.fact = c.fact
        cls().fill(py)
        assert bytes(be.ffi.buffer(c)) == bytes(be.ffi.buffer(py)), cls.__name__
    want = RlsFact.ud if precision == "float" else RlsFact.full
    assert RLS(RLSConfig(n=2, b0_index=-1), precision=precision).fact == want.name
    assert c_defaults("ijc_rls_cfg_t", "ijc_rls_cfg_default").fact == RlsFact.full   # double build
    assert {f.name for f in fields(RLSConfig)} >= {"fact"}


# ------------------------------------------------------------------ the thesis runs
def _variants(exp: str) -> list[str]:
    from ijc_rt.studies import thesis_runs as TR
    raw = tomllib.loads((TR.S.SCENARIO_DIR / TR.FILES[exp]).read_text(encoding="utf-8"))
    return list(raw.get("variants", {}))


def _measure(exp: str, variant: str, precision: str) -> tuple[list[int], list[float]]:
    from ijc_rt.studies import thesis_runs as TR
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # stroke warnings of the 5.4 runs: not the point here
        r = TR.run(exp, variant, {"controller": {"precision": precision}})
    status = np.asarray(r.log.status)[:, 0, :]
    resets = [int(np.count_nonzero(status[:, j] & int(St.AD_COV))) for j in range(3)]
    e = TR.errors(r)
    return resets, [e.max(j + 1, 0.0) for j in range(3)]


RUNS = [(exp, v) for exp in ("5.2", "5.3", "5.4.1", "5.4.2") for v in _variants(exp)]
# Tolerances (docs/theory.md section 11, docs/decisions.md "issue 21 item 1"): 5 % of double plus
# one encoder count where the loop is smooth.  Where it is not, a single float run cannot be
# held closer to the double run than the double build is to itself: the double build with its
# inputs multiplied by (1 + d), |d| <= 2^-24 (half a float ulp: what rounding the inputs to
# float does), 16 members plus the unperturbed run, spreads over (max - min) / double =
# ENVELOPE (measured and printed in this form by .venv/bin/python bench/rls_precision.py
# --ensemble 16: 2 decimals, rounded up; only runs with a joint above 5 %).  The spread comes
# from the loop, not from the float arithmetic: with ideal quantisers the float run is within
# 1.1 % of double or one count (test_float_matches_double_with_ideal_quantisers), and over an
# ensemble the float and double medians agree within 1.4 %
# (test_sensitive_runs_float_and_double_ensembles_agree).
ENVELOPE = {("5.2", "control1"): (0.31, 0.09, 0.14), ("5.2", "control2"): (0.0, 0.0, 0.15),
            ("5.2", "control3"): (0.17, 0.0, 0.0), ("5.3", "control1"): (0.33, 0.14, 0.0),
            ("5.3", "control3"): (0.0, 0.10, 0.07), ("5.4.1", "fixed"): (0.0, 0.32, 0.0),
            ("5.4.1", "control1"): (0.06, 0.0, 0.0), ("5.4.1", "control3"): (0.0, 0.0, 0.07),
            ("5.4.2", "control1"): (0.06, 0.0, 0.0), ("5.4.2", "control3"): (0.06, 0.0, 0.0)}
#: the runs whose float-double gap exceeds 5 % for some joint (measured 9.3 %, 9.4 %, 11 %)
BEYOND_5 = [("5.2", "control1"), ("5.2", "control2"), ("5.3", "control1")]


def _count(exp: str, variant: str) -> np.ndarray:
    """One encoder count, joint side (4096 counts per motor revolution / gear) [rad or m]."""
    from ijc_rt.studies import thesis_runs as TR
    return 2 * np.pi / 4096 / np.asarray(TR.scenario(exp, variant).drives.gear, float)


@pytest.mark.parametrize("exp,variant", RUNS)
def test_thesis_run_float_resets_and_errors_match_double(exp, variant):
    """Resets per joint in float <= double + 2; max joint errors within max(5 %, ENVELOPE) of
    double plus one encoder count (joint-side quantisation, which is what a 0.02 mrad error of
    a fixed-gain joint consists of)."""
    rd, ed = _measure(exp, variant, "double")
    rf, ef = _measure(exp, variant, "float")
    assert all(f <= d + 2 for f, d in zip(rf, rd)), (rf, rd)
    count = _count(exp, variant)
    env = ENVELOPE.get((exp, variant), (0.0, 0.0, 0.0))
    for j in range(3):
        assert abs(ef[j] - ed[j]) <= max(0.05, env[j]) * ed[j] + count[j], (j, ef[j], ed[j])


@lru_cache(maxsize=1)
def _bench() -> object:
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / "bench" / "rls_precision.py"
    spec = importlib.util.spec_from_file_location("rls_precision", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("exp,variant", BEYOND_5)
def test_sensitive_runs_float_and_double_ensembles_agree(exp, variant):
    """Where one float run misses double by more than 5 %, the double build misses itself by
    as much: 24 double runs with inputs perturbed by half a float ulp spread by more than 5 %
    (measured 9-35 %) on every joint ENVELOPE exempts, and the float build's ensemble (the same
    perturbations) has the same median within 5 % plus one count (measured <= 1.4 %).  Fails if
    the float build drifts (its distribution moves) or if the loop stops being sensitive (then
    the exemption in ENVELOPE must go)."""
    rp = _bench()
    D = rp.ensemble(exp, variant, "double", 24)
    F = rp.ensemble(exp, variant, "float", 24)
    md, mf = np.median(D, 0), np.median(F, 0)
    count = 1e3 * _count(exp, variant)
    for j, w in enumerate(ENVELOPE[(exp, variant)]):
        if w > 0.05:
            assert (D[:, j].max() - D[:, j].min()) / md[j] > 0.05, (j, D[:, j])
        assert abs(mf[j] - md[j]) <= 0.05 * md[j] + count[j], (j, mf[j], md[j])


@pytest.mark.parametrize("exp,variant", RUNS)
def test_float_matches_double_with_ideal_quantisers(exp, variant):
    """The same runs with an ideal encoder and DAC and a 32-bit tachometer (no quantiser in
    the loop): the float build's max errors are within 5 % of double plus one count (measured
    <= 1.1 %, or below one count: 0.005 vs 0.006 mrad; docs/theory.md section 11) and neither
    resets.  So the float arithmetic of the
    core is not what moves the quantised runs (the float full-covariance form fails this:
    8.24 vs 3.55 mrad on 5.2 control 1, 149 resets per joint)."""
    rp = _bench()
    d = rp.measure(exp, variant, "double", ideal=True)
    f = rp.measure(exp, variant, "float", ideal=True)
    assert d["resets"] == f["resets"] == [0, 0, 0]
    count = 1e3 * _count(exp, variant)
    for j in range(3):
        ed, ef = d["err_mrad"][j], f["err_mrad"][j]
        assert abs(ef - ed) <= 0.05 * ed + count[j], (j, ef, ed)


def test_every_thesis_claim_has_the_same_verdict_in_float_and_double():
    """Pinned verdicts (measured on both builds): the float build (U-D RLS) reaches the same
    verdict as the double build on every chapter-5 claim."""
    from ijc_rt.studies.thesis_claims import all_claims
    expected = {"5.2-best": False, "5.2-general": False, "5.3-recovery": False, "5.4.1-disc": True,
                "5.4.1-runsAB": True, "5.4.1-runsAB-crude": False, "5.4.1-learn": False, "5.4.2-best": False,
                "5.4.2-learn": True, "5.5-order": False, "5.5-model3": False}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        got = {p: {c.key: c.ok for c in all_claims({"controller": {"precision": p}})}
               for p in ("double", "float")}
    assert got["double"] == expected
    assert got["float"] == expected


@pytest.mark.parametrize("precision,T", [("double", 1e-310), ("float", 1e-45), ("double", 5e-10),
                                         ("float", 5e-10)])
def test_tiny_period_is_blamed_on_the_period(precision, T):
    """T = 1e-310 (double) or 1e-45 (float) once failed as 'svf.wn below Nyquist' (wn^2 T^2
    underflows): the period's own domain, T >= 1e-9 s, now catches it first."""
    from ijc_rt.core.config import ServoConfig
    from ijc_rt.core.constants import Err
    with pytest.raises(IjcConfigError) as ei:
        ServoConfig(T=T).validate(precision)
    assert ei.value.code == Err.T and ei.value.field == "T"
    ServoConfig(T=1e-9, svf=ServoConfig().svf.__class__(wn=1e3)).validate(precision)   # the edge passes


def test_learning_count_rounds_the_same_in_both_precisions():
    """learn_n = learn_time / T rounded to nearest, ties up, identical in float and double on a
    4000-pair decimal grid (was: 213 pairs differ, each a decimal tie such as 0.0025 s / 1 ms)
    and equal to the exact decimal quotient rounded half up (fractions.Fraction)."""
    import math
    from fractions import Fraction

    from ijc_rt.core._lib import backend

    def learn_n(p: str, lt: float, T: float) -> int:
        be = backend(p)
        c = be.ffi.new("ijc_adapt_cfg_t *")
        be.lib.ijc_adapt_cfg_default(c)
        AdaptiveConfig(learn_amp=1.0, learn_time=lt).fill(c)
        a = be.ffi.new("ijc_adapt_t *")
        assert be.lib.ijc_adapt_init(a, c, T) == 0
        return int(a.learn_n)

    Ts = ["0.001", "0.002", "0.0025", "0.004", "0.005", "0.008", "0.01", "0.02", "0.025", "0.05"]
    for k in range(1, 401):
        lt = Fraction(k, 2000)
        for Ts_ in Ts:
            T = Fraction(Ts_)
            want = math.floor(lt / T + Fraction(1, 2))
            got = {p: learn_n(p, float(lt), float(T)) for p in ("double", "float")}
            assert got["double"] == got["float"] == want, (float(lt), Ts_, got, want)
