/*
 * tests/c/test_mutants_core.c -- exact-value cases for csrc/ijc_rls.c, csrc/ijc_servo.c and
 * csrc/ijc_adaptive.c, written because mutants of them survived the other drivers
 * (`make mutate-c`, tools/mutation/).  Each case names the behaviour it pins; the comment above
 * it names the mutant(s) it kills.
 *
 * The hand-computed numbers are exact in both precisions (sums and products of small dyadic
 * rationals), so most checks are equalities, not tolerances.
 * Built and run by `make sanitize` (ASan + UBSan, double and float; mk/mutate.mk) and linked
 * without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 */
#include <stdio.h>
#include <stdlib.h>
#include <float.h>
#include <math.h>
#include <string.h>
#include "ijc_rt.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#define EPS_R FLT_EPSILON
#define MAX_R FLT_MAX
#define TINY_R ((real_t)ldexp(1.0, -149))     /* the smallest subnormal */
#else
#define PREC_NAME "double"
#define EPS_R DBL_EPSILON
#define MAX_R DBL_MAX
#define TINY_R ((real_t)ldexp(1.0, -1074))
#endif

/* n parameters, lambda 1, sigma = reset_sigma = s, no projection, no bound, given factorisation */
static void rls_cfg(ijc_rls_cfg_t *c, uint32_t n, real_t s, ijc_rls_fact_t fact)
{
    ijc_rls_cfg_default(c);
    c->n = n;
    c->lambda = (real_t)1.0;
    c->sigma = s;
    c->reset_sigma = s;
    c->b0_index = -1;
    c->bound = IJC_RLS_BOUND_NONE;
    c->trace_max = (real_t)1e4;
    c->dead_zone = (real_t)0.0;
    c->fact = fact;
}

/* validate: n max(sigma, reset_sigma) overflowing names the larger field, sigma on a tie
 * (kills `sigma >= reset_sigma` -> `>` of the overflow branch) */
static void test_rls_validate_overflow_tie(void)
{
    ijc_rls_cfg_t c;
    rls_cfg(&c, 3u, MAX_R / (real_t)2.0, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_validate(&c) == IJC_E_RLS_SIGMA, "sigma = reset_sigma = max/2, n 3: %d",
          (int)ijc_rls_validate(&c));
    c.sigma = (real_t)1.0;
    CHECK(ijc_rls_validate(&c) == IJC_E_RLS_RESET, "reset_sigma max/2 alone: %d",
          (int)ijc_rls_validate(&c));
}

/* validate: trace_max must hold both n * smax and the trace as summed; a smax whose sum
 * (rounded n - 1 times) is below the product n * smax (rounded once), trace_max = the sum
 * is rejected (kills `n * smax` -> `n / smax`) */
static void test_rls_validate_trace_product(void)
{
    ijc_rls_cfg_t c;
    const uint32_t n = (uint32_t)IJC_RLS_MAX;
    real_t s = (real_t)0.0, t = (real_t)0.0, p = (real_t)0.0;
    int k, found = 0;
    uint32_t i;
    for (k = 1; k < 4000 && !found; ++k) {
        volatile real_t vs = (real_t)1.0 + (real_t)k * (real_t)1.234567e-4, vt = (real_t)0.0, vp;
        for (i = 0; i < n; ++i) vt += vs;
        vp = (real_t)n * vs;
        if (vt < vp) { s = vs; t = vt; p = vp; found = 1; }
    }
    CHECK(found, "a sigma in [1, 1.5) whose %u-fold sum is below the product", (unsigned)n);
    if (!found) return;
    rls_cfg(&c, n, s, IJC_RLS_FACT_FULL);
    c.bound = IJC_RLS_BOUND_RESET;
    c.trace_max = t;
    CHECK(ijc_rls_validate(&c) == IJC_E_RLS_TRACE, "trace_max = sum %.9g < n sigma %.9g: %d",
          (double)t, (double)p, (int)ijc_rls_validate(&c));
    c.trace_max = p;
    CHECK(ijc_rls_validate(&c) == IJC_OK, "trace_max = n sigma %.9g: %d", (double)p,
          (int)ijc_rls_validate(&c));
}

/* the a priori error is y - theta^T phi (kills `theta * phi` -> `theta - phi` and the
 * dropped `st->eps = u->eps`) */
static void test_rls_apriori_error(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_t r;
    const real_t th0[2] = {(real_t)2.0, (real_t)3.0};
    const real_t phi[2] = {(real_t)0.5, (real_t)4.0};
    real_t e = (real_t)99.0;
    rls_cfg(&c, 2u, (real_t)1.0, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_init(&r, &c, th0) == IJC_OK, "init");
    (void)ijc_rls_update(&r, phi, (real_t)1.0, &e);
    CHECK(e == (real_t)-12.0, "eps = 1 - (2*0.5 + 3*4) = -12: %.9g", (double)e);
    CHECK(r.st.eps == (real_t)-12.0, "st.eps = -12: %.9g", (double)r.st.eps);
}

/* dead zone: |eps| < dead_zone and |eps| == dead_zone freeze, just above updates (kills
 * `<=` -> `==`) */
static void test_rls_dead_zone_threshold(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_t r;
    const real_t phi[2] = {(real_t)1.0, (real_t)0.0};
    real_t e;
    uint32_t f;
    rls_cfg(&c, 2u, (real_t)1.0, IJC_RLS_FACT_FULL);
    c.dead_zone = (real_t)0.5;
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
    f = ijc_rls_update(&r, phi, (real_t)0.25, &e);
    CHECK(f == IJC_RLS_DEADZONE && e == (real_t)0.25 && r.st.theta[0] == (real_t)0.0,
          "eps 0.25 < 0.5: flags 0x%x eps %.9g", (unsigned)f, (double)e);
    f = ijc_rls_update(&r, phi, (real_t)-0.5, &e);
    CHECK(f == IJC_RLS_DEADZONE, "eps -0.5 = -dead_zone: flags 0x%x", (unsigned)f);
    f = ijc_rls_update(&r, phi, (real_t)0.75, &e);
    CHECK(f == IJC_RLS_UPDATED && r.st.theta[0] == (real_t)0.375,
          "eps 0.75: flags 0x%x theta0 %.9g (0.75 / 2)", (unsigned)f, (double)r.st.theta[0]);
    CHECK(r.st.n_deadzone == 2u && r.st.n_updates == 1u, "counters %u %u",
          (unsigned)r.st.n_deadzone, (unsigned)r.st.n_updates);
}

/* the U-D update on a hand-computed case: sigma 3, phi (1, 2), lambda 1: beta = 1, 4, 16,
 * D = (0.75, 0.75), u01 = -1.5, F = 3 I - 9 phi phi^T / 16, theta = (3, 6) for y = 16.
 * The FULL form gives the same F and theta; the trace is 3.1875 either way */
static void test_rls_ud_hand_2x2(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_t r;
    const real_t phi[2] = {(real_t)1.0, (real_t)2.0};
    const real_t Fx[4] = {(real_t)2.4375, (real_t)-1.125, (real_t)-1.125, (real_t)0.75};
    real_t F[4], e;
    uint32_t f;
    int fact, i;
    for (fact = 0; fact < 2; ++fact) {
        rls_cfg(&c, 2u, (real_t)3.0, fact ? IJC_RLS_FACT_UD : IJC_RLS_FACT_FULL);
        CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
        f = ijc_rls_update(&r, phi, (real_t)16.0, &e);
        CHECK(f == IJC_RLS_UPDATED, "fact %d flags 0x%x", fact, (unsigned)f);
        CHECK(r.st.theta[0] == (real_t)3.0 && r.st.theta[1] == (real_t)6.0,
              "fact %d theta (%.9g, %.9g) = (3, 6)", fact, (double)r.st.theta[0],
              (double)r.st.theta[1]);
        ijc_rls_covariance(&r, F);
        for (i = 0; i < 4; ++i)
            CHECK(F[i] == Fx[i], "fact %d F[%d] %.9g = %.9g", fact, i, (double)F[i], (double)Fx[i]);
        CHECK(ijc_rls_trace(&r) == (real_t)3.1875, "fact %d trace %.9g", fact,
              (double)ijc_rls_trace(&r));
        if (fact) {
            CHECK(r.st.F[0] == (real_t)0.75 && r.st.F[3] == (real_t)0.75 &&
                  r.st.F[1] == (real_t)-1.5 && r.st.F[2] == (real_t)0.0,
                  "UD factors d (%.9g, %.9g) u01 %.9g", (double)r.st.F[0], (double)r.st.F[3],
                  (double)r.st.F[1]);
        }
    }
}

/* projection clamps above b0_max (kills the dropped upper clamp) */
static void test_rls_project_upper(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_t r;
    const real_t phi[2] = {(real_t)1.0, (real_t)2.0};
    const real_t th0[2] = {(real_t)0.0, (real_t)0.0};
    uint32_t f;
    rls_cfg(&c, 2u, (real_t)3.0, IJC_RLS_FACT_FULL);
    c.b0_index = 0;
    c.b0_min = (real_t)-2.0;
    c.b0_max = (real_t)-1.0;
    CHECK(ijc_rls_init(&r, &c, th0) == IJC_OK, "init");
    CHECK(r.st.theta[0] == (real_t)-1.0, "theta0 0 projected to b0_max -1: %.9g",
          (double)r.st.theta[0]);
    /* from theta (-1, 0): eps = 16 + 1 = 17, q = 17/16, theta = (-1 + 3 q, 6 q) */
    f = ijc_rls_update(&r, phi, (real_t)16.0, NULL);
    CHECK(f == (IJC_RLS_UPDATED | IJC_RLS_PROJECTED), "flags 0x%x", (unsigned)f);
    CHECK(r.st.theta[0] == (real_t)-1.0 && r.st.theta[1] == (real_t)6.375,
          "theta (%.9g, %.9g) = (-1, 6.375)", (double)r.st.theta[0], (double)r.st.theta[1]);
    CHECK(r.st.n_projected == 1u, "n_projected %u", (unsigned)r.st.n_projected);
}

/* the certificate's growth bound: 2 for n = 1, 2; (n + 1) / 2 from n = 3.  n = 2 and a growth
 * (1 + s) = 1.8125 < 2: no certificate yet (pd_age 1); n = 3 and growth 3 > 2: certified
 * (pd_age 0) (kills `n < 3` -> `n == 3` and 0.5 -> 1.5) */
static void test_rls_pd_growth_bound(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_t r;
    const real_t phi2[2] = {(real_t)0.5, (real_t)0.75};
    const real_t phi3[3] = {(real_t)1.0, (real_t)1.0, (real_t)0.0};
    uint32_t f;
    rls_cfg(&c, 2u, (real_t)1.0, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
    f = ijc_rls_update(&r, phi2, (real_t)1.8125, NULL);
    CHECK(f == IJC_RLS_UPDATED && r.st.pd_age == 1u && r.st.pd_growth == (real_t)1.8125,
          "n 2 growth 1.8125: flags 0x%x pd_age %u pd_growth %.9g", (unsigned)f,
          (unsigned)r.st.pd_age, (double)r.st.pd_growth);
    /* theta = phi * eps / (1 + s) = phi exactly */
    CHECK(r.st.theta[0] == (real_t)0.5 && r.st.theta[1] == (real_t)0.75,
          "theta (%.9g, %.9g) = phi", (double)r.st.theta[0], (double)r.st.theta[1]);
    rls_cfg(&c, 3u, (real_t)1.0, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
    f = ijc_rls_update(&r, phi3, (real_t)3.0, NULL);
    CHECK(f == IJC_RLS_UPDATED && r.st.pd_age == 0u && r.st.pd_growth == (real_t)1.0,
          "n 3 growth 3: flags 0x%x pd_age %u pd_growth %.9g", (unsigned)f,
          (unsigned)r.st.pd_age, (double)r.st.pd_growth);
}

/* the certificate's shift 2 (n + 1) eps tr: F = diag(~1, sigma) after phi = (1, 0) with
 * sigma = 0.1875 / eps: the first pivot ~1 is below the shift 6 eps tr = 1.125 (not PD:
 * reset), above 4 eps tr = 0.75 and far from 0 (kills (n + 1) -> (n * 1) and `- sh` ->
 * `/ sh`); with sigma = 0.125 / eps (shift 0.75) the same F is certified */
static void test_rls_certificate_shift(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_t r;
    const real_t phi[2] = {(real_t)1.0, (real_t)0.0};
    uint32_t f;
    rls_cfg(&c, 2u, (real_t)0.1875 / (real_t)EPS_R, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
    f = ijc_rls_update(&r, phi, (real_t)1.0, NULL);
    CHECK(f == (IJC_RLS_UPDATED | IJC_RLS_NOT_PD | IJC_RLS_COV_RESET),
          "sigma 0.1875/eps: flags 0x%x", (unsigned)f);
    CHECK(r.st.F[0] == c.reset_sigma && r.st.F[1] == (real_t)0.0, "F reset: %.9g",
          (double)r.st.F[0]);
    rls_cfg(&c, 2u, (real_t)0.125 / (real_t)EPS_R, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
    f = ijc_rls_update(&r, phi, (real_t)1.0, NULL);
    CHECK(f == IJC_RLS_UPDATED && r.st.pd_age == 0u, "sigma 0.125/eps: flags 0x%x", (unsigned)f);
}

/* bound SCALE: F = I, lambda 0.5, phi = 0 gives F = 2 I (trace 4 > 2.5): scaled by 0.625 to
 * 1.25 I, trace 2.5 (both factorisations; kills the FULL scale loop over n / n and n % n
 * entries, the trace of the UD factors skipping its terms, and the RESET branch run after
 * SCALE) */
static void test_rls_scale_bound(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_t r;
    const real_t phi[2] = {(real_t)0.0, (real_t)0.0};
    real_t F[4];
    uint32_t f;
    int fact;
    for (fact = 0; fact < 2; ++fact) {
        rls_cfg(&c, 2u, (real_t)1.0, fact ? IJC_RLS_FACT_UD : IJC_RLS_FACT_FULL);
        c.lambda = (real_t)0.5;
        c.bound = IJC_RLS_BOUND_SCALE;
        c.trace_max = (real_t)2.5;
        CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
        f = ijc_rls_update(&r, phi, (real_t)1.0, NULL);
        CHECK(f == (IJC_RLS_UPDATED | IJC_RLS_COV_RESET), "fact %d flags 0x%x", fact, (unsigned)f);
        ijc_rls_covariance(&r, F);
        CHECK(F[0] == (real_t)1.25 && F[3] == (real_t)1.25 && F[1] == (real_t)0.0,
              "fact %d F = 1.25 I: (%.9g, %.9g)", fact, (double)F[0], (double)F[3]);
        CHECK(ijc_rls_trace(&r) == (real_t)2.5, "fact %d trace %.9g", fact,
              (double)ijc_rls_trace(&r));
        /* bound RESET: the same growth resets F to reset_sigma I */
        c.bound = IJC_RLS_BOUND_RESET;
        CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
        f = ijc_rls_update(&r, phi, (real_t)1.0, NULL);
        ijc_rls_covariance(&r, F);
        CHECK(f == (IJC_RLS_UPDATED | IJC_RLS_COV_RESET) && F[0] == (real_t)1.0 &&
              F[3] == (real_t)1.0, "fact %d RESET: flags 0x%x F (%.9g, %.9g)", fact,
              (unsigned)f, (double)F[0], (double)F[3]);
        /* bound NONE: F = 2 I stays, whatever trace_max says (kills `bound != NONE` -> 1) */
        c.bound = IJC_RLS_BOUND_NONE;
        c.trace_max = (real_t)1.0;
        CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
        f = ijc_rls_update(&r, phi, (real_t)1.0, NULL);
        ijc_rls_covariance(&r, F);
        CHECK(f == IJC_RLS_UPDATED && F[0] == (real_t)2.0 && F[3] == (real_t)2.0 &&
              ijc_rls_trace(&r) == (real_t)4.0, "fact %d NONE: flags 0x%x F (%.9g, %.9g)", fact,
              (unsigned)f, (double)F[0], (double)F[3]);
    }
}

/* bound SCALE when scaling cannot reach trace_max: subnormal F = 4u I (u the smallest
 * subnormal; sigma 2u, lambda 0.5), trace_max 7u: 4u * 7/8 = 3.5u rounds (to even) to 4u and
 * the 1 - 2 eps shrinks leave a subnormal unchanged, so the trace stays 8u > 7u and F is reset
 * to reset_sigma I (kills the dropped `tr > trace_max ||` of the SCALE branch) */
static void test_rls_scale_unreachable_resets(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_t r;
    const real_t phi[2] = {(real_t)0.0, (real_t)0.0};
    const real_t u = TINY_R;
    real_t F[4];
    uint32_t f;
    rls_cfg(&c, 2u, (real_t)2.0 * u, IJC_RLS_FACT_FULL);
    c.lambda = (real_t)0.5;
    c.bound = IJC_RLS_BOUND_SCALE;
    c.trace_max = (real_t)7.0 * u;
    CHECK(u > (real_t)0.0 && ijc_rls_init(&r, &c, NULL) == IJC_OK, "init (subnormal sigma)");
    f = ijc_rls_update(&r, phi, (real_t)1.0, NULL);
    ijc_rls_covariance(&r, F);
    CHECK(f == (IJC_RLS_UPDATED | IJC_RLS_COV_RESET), "flags 0x%x", (unsigned)f);
    CHECK(F[0] == (real_t)2.0 * u && F[3] == (real_t)2.0 * u, "F reset to 2u I: (%g, %g) u",
          (double)(F[0] / u), (double)(F[3] / u));
    CHECK(ijc_rls_trace(&r) <= c.trace_max, "trace %g u <= 7u", (double)(ijc_rls_trace(&r) / u));
}

/* n = 1 through ijc_rls_apply and ijc_rls_run: sigma 1, phi 1: y 2 -> theta 1, F 0.5; y 2.5 ->
 * eps 1.5, theta 1.5 (kills `n < 1` -> `n == 1` in apply and the skipped apply of run) */
static void test_rls_n1_apply_run(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_t r;
    const real_t phi[2] = {(real_t)1.0, (real_t)1.0};
    const real_t y[2] = {(real_t)2.0, (real_t)2.5};
    real_t eps[2] = {(real_t)0.0, (real_t)0.0}, th[2] = {(real_t)0.0, (real_t)0.0};
    uint32_t fl[2] = {0u, 0u}, f;
    size_t rej;
    rls_cfg(&c, 1u, (real_t)1.0, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
    f = ijc_rls_apply(&r, &r.st, phi, (real_t)2.0);
    CHECK(f == IJC_RLS_UPDATED && r.st.theta[0] == (real_t)1.0 && r.st.F[0] == (real_t)0.5,
          "apply n 1: flags 0x%x theta %.9g F %.9g", (unsigned)f, (double)r.st.theta[0],
          (double)r.st.F[0]);
    ijc_rls_reset(&r, NULL);
    rej = ijc_rls_run(&r, phi, y, 2u, eps, fl, th);
    CHECK(rej == 0u && fl[0] == IJC_RLS_UPDATED && fl[1] == IJC_RLS_UPDATED,
          "run: rej %u flags 0x%x 0x%x", (unsigned)rej, (unsigned)fl[0], (unsigned)fl[1]);
    CHECK(eps[0] == (real_t)2.0 && eps[1] == (real_t)1.5, "run eps (%.9g, %.9g)",
          (double)eps[0], (double)eps[1]);
    CHECK(th[0] == (real_t)1.0 && th[1] == (real_t)1.5, "run theta (%.9g, %.9g)",
          (double)th[0], (double)th[1]);
}

/* NULL arguments are rejected, not dereferenced (kills the dropped NULL tests of commit and
 * update) */
static void test_rls_null_args(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_t r;
    ijc_rls_upd_t u;
    const real_t phi[2] = {(real_t)1.0, (real_t)2.0};
    real_t e = (real_t)7.0;
    rls_cfg(&c, 2u, (real_t)3.0, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init");
    (void)ijc_rls_prepare(&r, &r.st, phi, (real_t)16.0, &u);
    CHECK(ijc_rls_commit(NULL, &r.st, &u) == IJC_RLS_REJECTED, "commit(NULL r)");
    CHECK(ijc_rls_commit(&r, NULL, &u) == IJC_RLS_REJECTED, "commit(NULL st)");
    CHECK(ijc_rls_commit(&r, &r.st, NULL) == IJC_RLS_REJECTED, "commit(NULL upd)");
    CHECK(r.st.n_updates == 0u && r.st.theta[0] == (real_t)0.0, "state untouched");
    CHECK(ijc_rls_update(NULL, phi, (real_t)1.0, &e) == IJC_RLS_REJECTED && e == (real_t)7.0,
          "update(NULL r): eps untouched %.9g", (double)e);
}

/* ---------------------------------------------------------------- adaptive */

#if IJC_REAL_IS_FLOAT
/* ijc_exp and the few float operations of the crude model: a few ulps (6e-8 each);
 * 2e-6 allowed, 150x below the 3e-4 a wrong series term gives at x = 5e-5 */
#define CRUDE_TOL 2e-6
#else
#define CRUDE_TOL 1e-13   /* a few double ulps, 3e9 x below a wrong series term */
#endif

/* ijc_adapt_cfg_default: no learning signal by default (kills learn_time 0 -> 0.1) */
static void test_adapt_defaults(void)
{
    ijc_adapt_cfg_t c;
    ijc_adapt_cfg_default(&c);
    CHECK(c.learn_time == (real_t)0.0 && c.learn_amp == (real_t)0.0 && c.learn_hold == 1u,
          "learn_time %.9g learn_amp %.9g hold %u", (double)c.learn_time, (double)c.learn_amp,
          (unsigned)c.learn_hold);
}

/* the crude model with alpha = beta = 1 (K_t = K_B = R_m = J = 1, B_v = 0): a1 = -e^-T and
 * b0 = 1 - e^-T, against libm's expm1 (independent of ijc_exp); T = 5e-5 takes the series
 * 1 - x (1/2 - x/6), T = 1 the closed form (kills `x / 6` -> `x - 6` and the inverted
 * branch test) */
static void test_adapt_crude_branches(void)
{
    ijc_adapt_cfg_t c;
    const double Ts[2] = {5e-5, 1.0};
    int i;
    ijc_adapt_cfg_default(&c);
    c.K_t = c.K_B = c.R_m = c.J = (real_t)1.0;
    c.B_v = (real_t)0.0;
    for (i = 0; i < 2; ++i) {
        real_t a1 = (real_t)0.0, b0 = (real_t)0.0;
        const real_t T = (real_t)Ts[i];
        const double b0x = -expm1(-(double)T), a1x = -exp(-(double)T);
        ijc_adapt_crude(&c, T, &a1, &b0);
        CHECK(fabs((double)b0 - b0x) <= CRUDE_TOL * b0x, "T %g: b0 %.17g, 1 - e^-T %.17g", Ts[i],
              (double)b0, b0x);
        CHECK(fabs((double)a1 - a1x) <= CRUDE_TOL, "T %g: a1 %.17g, -e^-T %.17g", Ts[i],
              (double)a1, a1x);
    }
}

/* (1 - e^-x) / x, the crude model's b0 / (alpha T), within 4 ulps of long double libm
 * (-expm1l(-x) / x, independent of ijc_exp) on 2 000 log-spaced x from 1e-9 to 30, both
 * sides of the series / closed-form switch at 1/2 included (ulp = DBL_ / FLT_EPSILON).
 * Measured: 1.24 ulps (double), 1.17 (float).  The old switch at 1e-4 left the closed
 * form's cancellation just above it (about eps / (2x): 2 400 ulps at x = 1.0002e-4 in both
 * precisions). */
static void test_adapt_crude_accuracy(void)
{
    ijc_adapt_cfg_t c;
    const double eps = sizeof(real_t) == sizeof(float) ? (double)FLT_EPSILON : DBL_EPSILON;
    double worst = 0.0, wx = 0.0;
    int i;
    ijc_adapt_cfg_default(&c);
    c.K_t = c.K_B = c.R_m = c.J = (real_t)1.0;
    c.B_v = (real_t)0.0;
    for (i = 0; i <= 2000; ++i) {
        const real_t x = (real_t)pow(10.0, -9.0 + 10.4771212547 * i / 2000.0);   /* to 30 */
        real_t b0 = (real_t)0.0;
        long double ref, rel;
        ijc_adapt_crude(&c, x, NULL, &b0);          /* alpha = beta = 1: b0 = x f(x) */
        ref = -expm1l(-(long double)x);
        rel = fabsl(((long double)b0 - ref) / ref);
        if ((double)rel > worst) { worst = (double)rel; wx = (double)x; }
    }
    CHECK(worst <= 4.0 * eps, "crude b0: worst relative error %.3g = %.2f ulps at x = %.9g", worst,
          worst / eps, wx);
    {   /* at the switch itself, both branches: the series at x = 0.5 - 1 ulp, closed form at 0.5 */
        real_t lo = (real_t)(0.5 - 0.25 * eps), b_lo = (real_t)0.0, b_hi = (real_t)0.0;
        ijc_adapt_crude(&c, lo, NULL, &b_lo);
        ijc_adapt_crude(&c, (real_t)0.5, NULL, &b_hi);
        CHECK(fabsl((long double)b_lo + expm1l(-(long double)lo)) <= 4.0L * eps * (long double)b_lo &&
              fabsl((long double)b_hi + expm1l(-0.5L)) <= 4.0L * eps * (long double)b_hi,
              "crude b0 at the switch: %.17g / %.17g", (double)b_lo, (double)b_hi);
    }
}

/* validation at the bounds of joint and learn_amp (kills the dropped `joint >= n_joints` and
 * the dropped learn_amp test) */
static void test_adapt_validate_bounds(void)
{
    ijc_adapt_cfg_t c;
    const real_t T = (real_t)0.001;
    ijc_adapt_cfg_default(&c);
    CHECK(ijc_adapt_validate(&c, T) == IJC_OK, "defaults: %d", (int)ijc_adapt_validate(&c, T));
    c.n_joints = 2u;
    c.joint = 1u;
    CHECK(ijc_adapt_validate(&c, T) == IJC_OK, "joint 1 of 2: %d", (int)ijc_adapt_validate(&c, T));
    c.joint = 2u;
    CHECK(ijc_adapt_validate(&c, T) == IJC_E_AD_JOINT, "joint 2 of 2: %d",
          (int)ijc_adapt_validate(&c, T));
    ijc_adapt_cfg_default(&c);
    c.learn_amp = (real_t)-0.5;
    CHECK(ijc_adapt_validate(&c, T) == IJC_E_AD_LEARN_AMP, "learn_amp -0.5: %d",
          (int)ijc_adapt_validate(&c, T));
    c.learn_amp = (real_t)NAN;
    CHECK(ijc_adapt_validate(&c, T) == IJC_E_AD_LEARN_AMP, "learn_amp NaN: %d",
          (int)ijc_adapt_validate(&c, T));
}

/* fill the stack below the caller with a non-zero pattern, so that a value the code under test
 * forgets to set reads as garbage and not as a lucky 0 */
static void dirty_stack(void)
{
    volatile unsigned char junk[8192];
    size_t i;
    for (i = 0; i < sizeof junk; ++i) junk[i] = 0x5Au;
}

/* init = ZERO: the crude model is not used, a1 = b0 = 0 as documented, theta0[0] = b0_min
 * (kills the dropped `*b0 = 0`) */
static void test_adapt_init_zero(void)
{
    static ijc_adapt_t a;
    ijc_adapt_cfg_t c;
    ijc_err_t e;
    ijc_adapt_cfg_default(&c);
    c.init = IJC_AD_INIT_ZERO;
    c.b0_min = (real_t)0.5;
    c.b0_max = (real_t)2.0;
    dirty_stack();
    e = ijc_adapt_init(&a, &c, (real_t)0.001);
    CHECK(e == IJC_OK, "init ZERO: %d", (int)e);
    CHECK(a.b0 == (real_t)0.0 && a.a1 == (real_t)0.0, "a1 %.9g b0 %.9g (0 for ZERO)",
          (double)a.a1, (double)a.b0);
    CHECK(a.rls.st.theta[0] == (real_t)0.5, "theta0[0] = b0_min: %.9g",
          (double)a.rls.st.theta[0]);
}

/* init = DRIVE: theta0 = (b0, c_R1 - a1, 0) of the crude model, the loop state reset even
 * when the caller's struct holds garbage; reset(NULL) is a no-op (kills the inverted init
 * test, the dropped th[0] = b0, the dropped ijc_adapt_reset and its NULL test) */
static void test_adapt_init_drive(void)
{
    static ijc_adapt_t a;
    ijc_adapt_cfg_t c;
    ijc_err_t e;
    ijc_adapt_cfg_default(&c);
    c.c_R1 = (real_t)0.25;
    memset(&a, 0x5A, sizeof a);
    e = ijc_adapt_init(&a, &c, (real_t)0.001);
    CHECK(e == IJC_OK, "init DRIVE: %d", (int)e);
    CHECK(a.np == 3u && a.b0 > (real_t)0.0 && a.a1 < (real_t)0.0, "np %u a1 %.9g b0 %.9g",
          (unsigned)a.np, (double)a.a1, (double)a.b0);
    CHECK(a.rls.st.theta[0] == a.b0 && a.rls.st.theta[1] == (real_t)0.25 - a.a1 &&
          a.rls.st.theta[2] == (real_t)0.0, "theta0 (%.9g, %.9g, %.9g) = (b0, c_R1 - a1, 0)",
          (double)a.rls.st.theta[0], (double)a.rls.st.theta[1], (double)a.rls.st.theta[2]);
    CHECK(a.st.k == 0u && a.st.lfsr == 0xACE1u && a.st.prbs == (real_t)1.0 && !a.st.primed &&
          a.st.flags == 0u && a.st.w_prev == (real_t)0.0 && a.st.wd_prev == (real_t)0.0,
          "state after init: k %u lfsr 0x%x prbs %.9g primed %d", (unsigned)a.st.k,
          (unsigned)a.st.lfsr, (double)a.st.prbs, (int)a.st.primed);
    ijc_adapt_reset(NULL);
}

/* the first sample of model 2 (unprimed: wd_prev = w): u = (wd + c_R1 w - r0 w - 0 * 1) / b0,
 * the regressor (0, w, 1), no learning: the PRBS state carried unchanged (kills `num -=` ->
 * `num =-` and the dropped upd->lfsr = st->lfsr) */
static void test_adapt_first_sample_model2(void)
{
    static ijc_adapt_t a;
    ijc_adapt_cfg_t c;
    ijc_adapt_upd_t upd;
    const real_t bus[1] = {(real_t)0.0};
    volatile real_t num;
    real_t u, ux;
    uint32_t fl = 99u;
    ijc_adapt_cfg_default(&c);
    c.c_R1 = (real_t)0.25;
    CHECK(ijc_adapt_init(&a, &c, (real_t)0.001) == IJC_OK, "init");
    memset(&upd, 0x5A, sizeof upd);
    u = ijc_adapt_output(&a, &upd, (real_t)0.0, (real_t)2.0, bus, bus, (real_t)3.0, &fl);
    num = (real_t)3.0 + (real_t)0.25 * (real_t)2.0;
    num = num - a.rls.st.theta[1] * (real_t)2.0;
    num = num - a.rls.st.theta[2] * (real_t)1.0;
    ux = num / a.rls.st.theta[0];
    CHECK(u == ux, "u %.9g = (3 + 0.5 - 2 r0) / b0 = %.9g", (double)u, (double)ux);
    CHECK(fl == 0u && upd.flags == 0u, "flags 0x%x", (unsigned)fl);
    CHECK(upd.phi[0] == (real_t)0.0 && upd.phi[1] == (real_t)2.0 && upd.phi[2] == (real_t)1.0,
          "phi (%.9g, %.9g, %.9g) = (0, 2, 1)", (double)upd.phi[0], (double)upd.phi[1],
          (double)upd.phi[2]);
    CHECK(upd.lfsr == 0xACE1u && upd.prbs == (real_t)1.0 && upd.wd == (real_t)3.0,
          "lfsr 0x%x prbs %.9g wd %.9g", (unsigned)upd.lfsr, (double)upd.prbs, (double)upd.wd);
}

/* the second sample of model 2 (primed): the control law of T4.3.10 solves theta(k)^T phi(k) =
 * C_R wd(k+1) with the estimate updated in this very sample (the a posteriori theta of the
 * prepared record, docs/theory.md section 7), not the one of the sample before: u = (wd +
 * c_R1 wd_prev - th1 w - th2) / th0 with th = upd.rls.th, and th differs from the stored
 * theta (a nonzero a priori error, no dead zone; kills the dropped `theta = upd->rls.th`) */
static void test_adapt_law_uses_the_updated_estimate(void)
{
    static ijc_adapt_t a;
    ijc_adapt_cfg_t c;
    ijc_adapt_upd_t upd;
    const real_t bus[1] = {(real_t)0.0};
    volatile real_t num;
    real_t u, ux, uold;
    ijc_adapt_cfg_default(&c);
    c.c_R1 = (real_t)0.25;
    c.learn_amp = (real_t)0.0;
    c.rls.dead_zone = (real_t)0.0;
    CHECK(ijc_adapt_init(&a, &c, (real_t)0.001) == IJC_OK, "init");
    u = ijc_adapt_output(&a, &upd, (real_t)0.0, (real_t)2.0, bus, bus, (real_t)3.0, NULL);
    (void)ijc_adapt_commit(&a, &upd, u);
    CHECK(a.st.primed, "primed after the first committed sample");
    u = ijc_adapt_output(&a, &upd, (real_t)0.0, (real_t)1.5, bus, bus, (real_t)4.0, NULL);
    CHECK(upd.rls.flags & IJC_RLS_UPDATED, "second sample updates (flags 0x%x)", (unsigned)upd.rls.flags);
    CHECK(upd.rls.th[0] != a.rls.st.theta[0] || upd.rls.th[1] != a.rls.st.theta[1] ||
              upd.rls.th[2] != a.rls.st.theta[2], "the update moves theta");
    num = (real_t)4.0 + (real_t)0.25 * (real_t)3.0;
    num = num - upd.rls.th[1] * (real_t)1.5;
    num = num - upd.rls.th[2] * (real_t)1.0;
    ux = num / upd.rls.th[0];
    num = (real_t)4.0 + (real_t)0.25 * (real_t)3.0;
    num = num - a.rls.st.theta[1] * (real_t)1.5;
    num = num - a.rls.st.theta[2] * (real_t)1.0;
    uold = num / a.rls.st.theta[0];
    CHECK(u == ux && u != uold, "u %.9g = law with theta(k) %.9g (theta(k-1) gives %.9g)", (double)u,
          (double)ux, (double)uold);
}

/* model 3, two joints, own index 0: phi = (0, w, w1, w1 (history = current before the first
 * sample), 1) (kills the dropped history entry of model 3) */
static void test_adapt_first_sample_model3(void)
{
    static ijc_adapt_t a;
    ijc_adapt_cfg_t c;
    ijc_adapt_upd_t upd;
    const real_t pos[2] = {(real_t)0.0, (real_t)0.5}, vel[2] = {(real_t)9.0, (real_t)-1.5};
    ijc_adapt_cfg_default(&c);
    c.model = IJC_AD_MODEL3;
    c.n_joints = 2u;
    c.joint = 0u;
    CHECK(ijc_adapt_init(&a, &c, (real_t)0.001) == IJC_OK, "init model 3");
    CHECK(a.np == 5u, "np %u = 2 N + 1", (unsigned)a.np);
    memset(&upd, 0x5A, sizeof upd);
    (void)ijc_adapt_output(&a, &upd, (real_t)0.0, (real_t)2.0, pos, vel, (real_t)1.0, NULL);
    CHECK(upd.phi[1] == (real_t)2.0 && upd.phi[2] == (real_t)-1.5 && upd.phi[3] == (real_t)-1.5 &&
          upd.phi[4] == (real_t)1.0, "phi (%.9g, %.9g, %.9g, %.9g) = (2, -1.5, -1.5, 1)",
          (double)upd.phi[1], (double)upd.phi[2], (double)upd.phi[3], (double)upd.phi[4]);
}

/* one output + commit of the adaptive loop with the applied input u_share = its output */
static real_t adapt_sample(ijc_adapt_t *a, ijc_adapt_upd_t *upd, const real_t *pos,
                           const real_t *vel, real_t wd)
{
    real_t u = ijc_adapt_output(a, upd, pos[a->cfg.joint], vel[a->cfg.joint], pos, vel, wd, NULL);
    (void)ijc_adapt_commit(a, upd, u);
    return u;
}

/* the histories kept by commit: model 1 (N 2, own 0) keeps y(k-1), y(k-2) per joint, model 3
 * (N 4, own 1) w(k-1) of the other joints; the third sample's regressor shows them; commit
 * stores phi(k) with phi[0] = u_share and counts k (kills the commit's model tests, loops,
 * indices and the k increment) */
static void test_adapt_commit_histories(void)
{
    static ijc_adapt_t a;
    ijc_adapt_cfg_t c;
    ijc_adapt_upd_t upd;
    const real_t P[3][3] = {{1, 0, 2}, {3, 0, 4}, {5, 0, 6}};
    const real_t p1x[8] = {0, 0, 5, 3, 1, 6, 4, 2};          /* model 1, (pos joint 0, 2 -> 1) */
    real_t pos[4], vel[4];
    int k, i;
    ijc_adapt_cfg_default(&c);
    c.model = IJC_AD_MODEL1;
    c.n_joints = 2u;
    CHECK(ijc_adapt_init(&a, &c, (real_t)0.001) == IJC_OK && a.np == 8u, "init model 1");
    for (k = 0; k < 3; ++k) {
        pos[0] = P[k][0];
        pos[1] = P[k][2];
        vel[0] = vel[1] = vel[2] = (real_t)0.0;
        if (k < 2) (void)adapt_sample(&a, &upd, pos, vel, (real_t)0.0);
        else (void)ijc_adapt_output(&a, &upd, pos[0], vel[0], pos, vel, (real_t)0.0, NULL);
    }
    for (i = 2; i < 8; ++i)
        CHECK(upd.phi[i] == p1x[i], "model 1 sample 3: phi[%d] %.9g = %.9g", i,
              (double)upd.phi[i], (double)p1x[i]);
    CHECK(a.st.k == 2u && a.st.yh[0][0] == (real_t)3.0 && a.st.yh[0][1] == (real_t)1.0 &&
          a.st.yh[1][0] == (real_t)4.0 && a.st.yh[1][1] == (real_t)2.0,
          "model 1 after 2 samples: k %u yh0 (%.9g, %.9g) yh1 (%.9g, %.9g)", (unsigned)a.st.k,
          (double)a.st.yh[0][0], (double)a.st.yh[0][1], (double)a.st.yh[1][0],
          (double)a.st.yh[1][1]);

    ijc_adapt_cfg_default(&c);
    c.model = IJC_AD_MODEL3;
    c.n_joints = 4u;
    c.joint = 1u;
    CHECK(ijc_adapt_init(&a, &c, (real_t)0.001) == IJC_OK && a.np == 9u, "init model 3");
    for (k = 0; k < 3; ++k) {
        for (i = 0; i < 4; ++i) { vel[i] = (real_t)(10 * k + i); pos[i] = (real_t)0.0; }
        vel[1] = (real_t)0.5;
        if (k < 2) {
            real_t u = adapt_sample(&a, &upd, pos, vel, (real_t)0.0);
            CHECK(a.st.phi[0] == u && a.st.phi[1] == (real_t)0.5 && a.st.phi[2] == vel[0] &&
                  a.st.phi[4] == vel[2] && a.st.phi[6] == vel[3] && a.st.phi[8] == (real_t)1.0,
                  "model 3 sample %d: stored phi (%.9g, %.9g, %.9g, _, %.9g, _, %.9g, _, %.9g)",
                  k + 1, (double)a.st.phi[0], (double)a.st.phi[1], (double)a.st.phi[2],
                  (double)a.st.phi[4], (double)a.st.phi[6], (double)a.st.phi[8]);
        } else {
            (void)ijc_adapt_output(&a, &upd, pos[1], vel[1], pos, vel, (real_t)0.0, NULL);
        }
    }
    /* sample 3: (w0, w0(k-1), w2, w2(k-1), w3, w3(k-1), 1) = (20, 10, 22, 12, 23, 13, 1) */
    CHECK(upd.phi[2] == (real_t)20.0 && upd.phi[3] == (real_t)10.0 && upd.phi[4] == (real_t)22.0 &&
          upd.phi[5] == (real_t)12.0 && upd.phi[6] == (real_t)23.0 && upd.phi[7] == (real_t)13.0 &&
          upd.phi[8] == (real_t)1.0,
          "model 3 sample 3: phi (%.9g, %.9g, %.9g, %.9g, %.9g, %.9g, %.9g)",
          (double)upd.phi[2], (double)upd.phi[3], (double)upd.phi[4], (double)upd.phi[5],
          (double)upd.phi[6], (double)upd.phi[7], (double)upd.phi[8]);
    CHECK(a.st.k == 2u && a.st.wh[0] == (real_t)10.0 && a.st.wh[2] == (real_t)12.0 &&
          a.st.wh[3] == (real_t)13.0, "model 3 after 2 samples: k %u wh (%.9g, %.9g, %.9g)",
          (unsigned)a.st.k, (double)a.st.wh[0], (double)a.st.wh[2], (double)a.st.wh[3]);
}

/* the PRBS learning signal: learn_amp 0.5 for 10 samples (learn_time 0.01 s at T 1 ms), hold 1,
 * seed 0xACE1; the level follows bit 0 of the 16-bit Galois LFSR (taps 0xB400), re-implemented
 * here: -1 four times, then +1 twice.  Open loop: u = 0.5 prbs; closed loop: u = law + 0.5 prbs
 * (kills the PRBS level 1 -> 0 and the dropped closed-loop branch) */
static void test_adapt_learning_signal(void)
{
    static ijc_adapt_t a;
    ijc_adapt_cfg_t c;
    ijc_adapt_upd_t upd;
    const real_t pos[1] = {(real_t)0.0}, vel[1] = {(real_t)0.0};
    uint32_t l = 0xACE1u, fl = 0u;
    real_t u, ux;
    volatile real_t num;
    int k;
    /* the RLS flags of the primed samples ride in the low byte: only the IJC_AD_* bits here */
    ijc_adapt_cfg_default(&c);
    c.learn_amp = (real_t)0.5;
    c.learn_time = (real_t)0.01;
    CHECK(ijc_adapt_init(&a, &c, (real_t)0.001) == IJC_OK && a.learn_n == 10u, "init learning");
    for (k = 0; k < 6; ++k) {
        real_t lvl;
        l = (l >> 1) ^ ((l & 1u) ? 0xB400u : 0u);
        lvl = (l & 1u) ? (real_t)1.0 : (real_t)-1.0;
        u = ijc_adapt_output(&a, &upd, (real_t)0.0, (real_t)0.0, pos, vel, (real_t)0.0, &fl);
        CHECK(u == (real_t)0.5 * lvl && upd.prbs == lvl && upd.lfsr == l &&
              (fl & ~(uint32_t)0xFFu) == (IJC_AD_LEARNING | IJC_AD_OPEN), "open sample %d: u %.9g lfsr 0x%x (0x%x) flags 0x%x",
              k, (double)u, (unsigned)upd.lfsr, (unsigned)l, (unsigned)fl);
        (void)ijc_adapt_commit(&a, &upd, u);
    }
    CHECK(l == 0xB313u, "the reference LFSR after 6 steps: 0x%x", (unsigned)l);
    c.learn_closed = true;
    c.c_R1 = (real_t)0.25;
    CHECK(ijc_adapt_init(&a, &c, (real_t)0.001) == IJC_OK, "init closed-loop learning");
    u = ijc_adapt_output(&a, &upd, (real_t)0.0, (real_t)2.0, pos, vel, (real_t)3.0, &fl);
    num = (real_t)3.0 + (real_t)0.25 * (real_t)2.0;
    num = num - a.rls.st.theta[1] * (real_t)2.0;
    num = num - a.rls.st.theta[2] * (real_t)1.0;
    ux = num / a.rls.st.theta[0];
    ux = ux + (real_t)0.5 * (real_t)-1.0;
    CHECK(u == ux && fl == IJC_AD_LEARNING, "closed: u %.9g = law - 0.5 = %.9g flags 0x%x",
          (double)u, (double)ux, (unsigned)fl);
}

/* ---------------------------------------------------------------- servo */

#if IJC_REAL_IS_FLOAT
#define SERVO_TOL 1e-5   /* a handful of float roundings (6e-8 each) on O(1..100) values */
#else
#define SERVO_TOL 1e-12
#endif
#define NEAR(a, b) (fabs((double)(a) - (double)(b)) <= SERVO_TOL * (1.0 + fabs((double)(b))))

/* the fixed-gain first step of schemes 2 and 3 from rest, tachometer feedback, decentralized
 * feedforward, no limits: ref_v = K_P k_tp e + ff_p vel_d; scheme 2: x = ref_v - k_tv vel +
 * ff_v acc_d; scheme 3: ref_a = K_V (ref_v - k_tv vel) + ff_a acc_d; the integrator stage from
 * I = 0, e_prev = 0 (Tustin): v = kp x + ki x.  The filter: x(1) = Ad x(0) + Bd w with x(0) = 0,
 * acc_est = Cd[2] x(0) + Dd[2] w (kills the sign and rate-flag mutants of the reference chain
 * and the filter's Dd / Bd mutants) */
static void test_servo_s2_s3_first_step(void)
{
    static ijc_servo_t s;
    ijc_servo_cfg_t c;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    int sch;
    for (sch = 2; sch <= 3; ++sch) {
        real_t e, refv, x, v, refa = (real_t)0.0;
        uint32_t st;
        ijc_servo_cfg_default(&c);
        c.scheme = sch == 2 ? IJC_SCHEME_2 : IJC_SCHEME_3;
        c.vel_source = IJC_VEL_TACH;
        c.ff_mode = IJC_FF_DECENTRALIZED;
        c.aw = IJC_AW_NONE;
        c.sat_v.enabled = false;
        c.sat_a.enabled = false;
        c.sat_u.enabled = false;
        CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init scheme %d", sch);
        ijc_servo_reset(&s, (real_t)0.0);
        CHECK(s.ff_p != (real_t)0.0 && (sch == 2 ? s.ff_v : s.ff_a) != (real_t)0.0,
              "scheme %d: feedforward gains on", sch);
        memset(&in, 0, sizeof in);
        in.pos = (real_t)0.1;
        in.vel = (real_t)2.0;
        in.pos_d = (real_t)0.25;
        in.vel_d = (real_t)1.5;
        in.acc_d = (real_t)4.0;
        memset(&out, 0x5A, sizeof out);
        st = ijc_servo_step(&s, &in, &out);
        e = in.pos_d - in.pos;
        refv = s.p.kpp * e + s.ff_p * in.vel_d;
        if (sch == 2) {
            x = refv - s.p.k_tv * in.vel + s.ff_v * in.acc_d;
        } else {
            refa = s.p.K_V * (refv - s.p.k_tv * in.vel) + s.ff_a * in.acc_d;
            x = refa - s.p.k_ta * out.acc_est;
        }
        v = s.kp * x + s.ki * x;
        CHECK((st & (IJC_ST_FAULT_ANY | IJC_ST_SAT_ANY)) == 0u, "scheme %d status 0x%x", sch,
              (unsigned)st);
        CHECK(NEAR(out.ref_v, refv), "scheme %d ref_v %.9g = %.9g", sch, (double)out.ref_v,
              (double)refv);
        CHECK(NEAR(out.ref_a, refa), "scheme %d ref_a %.9g = %.9g", sch, (double)out.ref_a,
              (double)refa);
        CHECK(NEAR(out.u_unsat, v) && out.u == out.u_unsat, "scheme %d u %.9g = kp x + ki x = %.9g",
              sch, (double)out.u_unsat, (double)v);
        CHECK(NEAR(out.vel_est, in.vel), "scheme %d vel_est %.9g = tach", sch, (double)out.vel_est);
        CHECK(NEAR(out.acc_est, s.Dd[2] * in.pos) && s.Dd[2] != s.Dd[1],
              "scheme %d acc_est %.9g = Dd[2] w %.9g", sch, (double)out.acc_est,
              (double)(s.Dd[2] * in.pos));
        CHECK(NEAR(s.st.svf.x[0], s.Bd[0] * in.pos) && s.Bd[0] != (real_t)0.0,
              "scheme %d svf x0 %.9g = Bd[0] w %.9g", sch, (double)s.st.svf.x[0],
              (double)(s.Bd[0] * in.pos));
    }
}

/* a latched fault writes the safe output: every reference and estimate 0, pos_est the last
 * good one; an unconfigured servo writes zeros and FAULT_CONFIG; a failed init latches
 * FAULT_CONFIG (kills the fault / unconfigured output mutants and the dropped latch) */
static void test_servo_fault_outputs(void)
{
    static ijc_servo_t s;
    ijc_servo_cfg_t c;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    uint32_t st;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_3;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init");
    memset(&in, 0, sizeof in);
    in.pos = (real_t)NAN;
    memset(&out, 0x5A, sizeof out);
    st = ijc_servo_step(&s, &in, &out);
    CHECK((st & IJC_ST_FAULT_INPUT) && (st & IJC_ST_FAULT), "NaN input: status 0x%x", (unsigned)st);
    CHECK(out.u == (real_t)0.0 && out.vel_est == (real_t)0.0 && out.acc_est == (real_t)0.0 &&
          out.ref_v == (real_t)0.0 && out.ref_a == (real_t)0.0 && out.u_unsat == (real_t)0.0 &&
          out.b0_est == (real_t)0.0 && out.eps == (real_t)0.0 && out.trace_f == (real_t)0.0 &&
          out.pos_est == (real_t)0.0, "faulted outputs: ref_v %.9g ref_a %.9g b0 %.9g eps %.9g",
          (double)out.ref_v, (double)out.ref_a, (double)out.b0_est, (double)out.eps);
    memset(&out, 0x5A, sizeof out);
    st = ijc_servo_step(NULL, &in, &out);
    CHECK(st == (IJC_ST_FAULT_CONFIG | IJC_ST_FAULT), "NULL servo: 0x%x", (unsigned)st);
    CHECK(out.u == (real_t)0.0 && out.pos_est == (real_t)0.0 && out.vel_est == (real_t)0.0 &&
          out.acc_est == (real_t)0.0 && out.ref_v == (real_t)0.0 && out.ref_a == (real_t)0.0 &&
          out.u_unsat == (real_t)0.0 && out.b0_est == (real_t)0.0 && out.eps == (real_t)0.0 &&
          out.trace_f == (real_t)0.0, "unconfigured outputs all 0 (ref_a %.9g)", (double)out.ref_a);
    c.T = (real_t)-1.0;
    memset(&s, 0, sizeof s);
    CHECK(ijc_servo_init(&s, &c) != IJC_OK, "init with T -1 fails");
    CHECK(s.st.fault == IJC_ST_FAULT_CONFIG, "failed init latches FAULT_CONFIG: 0x%x",
          (unsigned)s.st.fault);
}

/* reset: a start position exactly at input_max is kept (|pos0| <= input_max), just beyond it
 * is replaced by 0 (kills `<=` -> `<`) */
static void test_servo_reset_at_input_max(void)
{
    static ijc_servo_t s;
    ijc_servo_cfg_t c;
    ijc_servo_cfg_default(&c);
    c.input_max = (real_t)8.0;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init");
    ijc_servo_reset(&s, (real_t)-8.0);
    CHECK(s.st.pos_last == (real_t)-8.0, "reset(-input_max): pos_last %.9g", (double)s.st.pos_last);
    ijc_servo_reset(&s, (real_t)8.0 * ((real_t)1.0 + (real_t)EPS_R));
    CHECK(s.st.pos_last == (real_t)0.0, "reset(input_max + ulp): pos_last %.9g",
          (double)s.st.pos_last);
}

/* the adaptive scheme's first step (unprimed estimator): the velocity demand is
 * wd = K_P k_tp e + w_r(k+1), w_r(k+1) = vel_d + T acc_d + T^2 jerk_d / 2 (docs/theory.md §7),
 * reported as ref_v; b0_est is theta0[0] = the crude b0, eps 0 (no update yet), trace_f the
 * trace of sigma I (kills the dropped adaptive branch of the references) */
static void test_servo_adaptive_first_step(void)
{
    static ijc_servo_t s;
    static ijc_adapt_t ad;
    ijc_servo_cfg_t c;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    real_t wd;
    uint32_t st;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_ADAPTIVE;
    c.sat_v.enabled = false;
    c.sat_u.enabled = false;
    ijc_servo_attach_adaptive(&s, &ad);
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init adaptive");
    memset(&in, 0, sizeof in);
    in.pos_d = (real_t)0.25;
    in.vel_d = (real_t)1.5;
    in.acc_d = (real_t)4.0;
    in.jerk_d = (real_t)8.0;
    memset(&out, 0x5A, sizeof out);
    st = ijc_servo_step(&s, &in, &out);
    wd = s.p.kpp * (real_t)0.25 +
         ((real_t)1.5 + c.T * (real_t)4.0 + (real_t)0.5 * c.T * c.T * (real_t)8.0);
    CHECK((st & IJC_ST_FAULT_ANY) == 0u, "status 0x%x", (unsigned)st);
    CHECK(NEAR(out.ref_v, wd), "ref_v %.9g = K_P k_tp e + w_r(k+1) = %.9g", (double)out.ref_v,
          (double)wd);
    CHECK(out.b0_est == ad.b0 && out.b0_est > (real_t)0.0 && out.eps == (real_t)0.0,
          "b0_est %.9g = crude b0 %.9g, eps %.9g", (double)out.b0_est, (double)ad.b0,
          (double)out.eps);
    CHECK(NEAR(out.trace_f, (real_t)3.0 * c.adaptive.rls.sigma), "trace_f %.9g = 3 sigma",
          (double)out.trace_f);
}

/* clamping anti-windup: saturated from above with a positive integrator increment, the
 * integrator holds (scheme 1, sat_u +-1 V, a large position error) (kills aw == CLAMP -> <) */
static void test_servo_clamping_holds_integrator(void)
{
    static ijc_servo_t s;
    ijc_servo_cfg_t c;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    uint32_t st;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_1;
    c.aw = IJC_AW_CLAMP;
    c.sat_u.enabled = true;
    c.sat_u.lo = (real_t)-1.0;
    c.sat_u.hi = (real_t)1.0;
    c.sat_u.rate = (real_t)0.0;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init");
    memset(&in, 0, sizeof in);
    in.pos_d = (real_t)5.0;
    st = ijc_servo_step(&s, &in, &out);
    CHECK((st & IJC_ST_SAT_U_HI) && out.u == (real_t)1.0 && out.u_unsat > (real_t)1.0,
          "saturated: status 0x%x u %.9g v %.9g", (unsigned)st, (double)out.u, (double)out.u_unsat);
    CHECK(s.st.pi.I == (real_t)0.0, "clamped integrator stays 0: %.9g", (double)s.st.pi.I);
}

/* a fixed-gain scheme reads no bus: a NaN bus entry does not fault it, even with an adaptive
 * sub-config of model 1 left in cfg (kills `scheme == ADAPTIVE &&` -> 1 of n_bus) */
static void test_servo_fixed_gain_ignores_bus(void)
{
    static ijc_servo_t s;
    ijc_servo_cfg_t c;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    uint32_t st;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_2;
    c.adaptive.model = IJC_AD_MODEL1;
    c.adaptive.n_joints = 2u;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK && s.p.n_bus == 0u, "init: n_bus %u",
          (unsigned)s.p.n_bus);
    memset(&in, 0, sizeof in);
    in.bus_pos[1] = (real_t)NAN;
    in.bus_vel[1] = (real_t)NAN;
    st = ijc_servo_step(&s, &in, &out);
    CHECK((st & IJC_ST_FAULT_ANY) == 0u, "NaN bus entry, scheme 2: status 0x%x", (unsigned)st);
}

/* set_gains keeps the structure: another scheme of the same control law (scheme 1 -> its
 * equivalent REG_PI), switching the feedforward on (set-point derivatives enter e') or another
 * safe mode is
 * IJC_E_GAINS, the servo unchanged; new gains alone are accepted (kills the dropped scheme
 * test and sp_d != -> >) */
static void test_servo_set_gains_structure(void)
{
    static ijc_servo_t s, s0;
    ijc_servo_cfg_t c, c2;
    ijc_servo_in_t in;
    ijc_err_t e;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_1;
    c.ff_mode = IJC_FF_NONE;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init");
    memset(&in, 0, sizeof in);
    s0 = s;
    c2 = c;
    c2.scheme = IJC_REG_PI;
    e = ijc_servo_set_gains(&s, &c2, &in);
    CHECK(e == IJC_E_GAINS, "scheme 1 -> REG_PI: %d", (int)e);
    c2 = c;
    c2.ff_mode = IJC_FF_DECENTRALIZED;
    e = ijc_servo_set_gains(&s, &c2, &in);
    CHECK(e == IJC_E_GAINS, "feedforward off -> on: %d", (int)e);
    c2 = c;
    c2.safe_mode = IJC_SAFE_HOLD;
    e = ijc_servo_set_gains(&s, &c2, &in);
    CHECK(e == IJC_E_GAINS, "safe_mode ZERO -> HOLD: %d", (int)e);
    CHECK(s.kp == s0.kp && s.ki == s0.ki && s.pg_e == s0.pg_e && s.pg_de == s0.pg_de &&
          s.sp_d == s0.sp_d && s.p.scheme == s0.p.scheme && s.p.kpp == s0.p.kpp,
          "servo unchanged after the refusals");
    c2 = c;
    c2.K_P = c.K_P * (real_t)2.0;
    e = ijc_servo_set_gains(&s, &c2, &in);
    CHECK(e == IJC_OK, "K_P x 2: %d", (int)e);
}

/* set_gains refuses another period or another safe value (the period/safe-value line of the
 * structure comparison: its mutants survived, the Python binding checks T before the C call),
 * and any change of an unconfigured servo (the init check) */
static void test_servo_set_gains_period_safe_value_unconfigured(void)
{
    static ijc_servo_t s, z;
    ijc_servo_cfg_t c, c2;
    ijc_servo_in_t in;
    ijc_err_t e;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_2;
    c.safe_mode = IJC_SAFE_VALUE;
    c.safe_value = (real_t)0.5;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init");
    memset(&in, 0, sizeof in);
    c2 = c;
    c2.T = c.T * (real_t)2.0;
    e = ijc_servo_set_gains(&s, &c2, &in);
    CHECK(e == IJC_E_GAINS, "T x 2: %d", (int)e);
    c2 = c;
    c2.safe_value = (real_t)0.25;
    e = ijc_servo_set_gains(&s, &c2, &in);
    CHECK(e == IJC_E_GAINS, "safe_value 0.5 -> 0.25: %d", (int)e);
    memset(&z, 0, sizeof z);
    e = ijc_servo_set_gains(&z, &c, &in);
    CHECK(e == IJC_E_GAINS, "unconfigured servo: %d", (int)e);
    c2 = c;
    c2.K_V = c.K_V * (real_t)1.5;
    e = ijc_servo_set_gains(&s, &c2, &in);
    CHECK(e == IJC_OK, "K_V x 1.5 after the refusals: %d", (int)e);
}

/* benign_bounds, the velocity-reference bound 2 K_P k_tp + |ff_p| of schemes 2/3 against
 * IJC_SIG_MAX = REAL_MAX / 2^24 (ijc_internal.h; a limited sat_v keeps every later bound
 * small): K_P = SIG_MAX / 4 with k_tp = 1 gives SIG_MAX / 2 (accepted), with k_tp = 4 gives
 * 2 SIG_MAX (IJC_E_COEFF) (kills `K_P * k_tp` -> `K_P - k_tp`) */
static void test_servo_benign_bound_velocity_reference(void)
{
    ijc_servo_cfg_t c;
    const real_t sig = MAX_R * (real_t)5.9604645e-8;
    ijc_err_t e;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_2;
    c.sat_v.enabled = true;
    c.sat_v.lo = (real_t)-10.0;
    c.sat_v.hi = (real_t)10.0;
    c.K_P = sig / (real_t)4.0;
    c.k_tp = (real_t)1.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_OK, "2 K_P k_tp = SIG_MAX / 2: %d", (int)e);
    c.k_tp = (real_t)4.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_E_COEFF, "2 K_P k_tp = 2 SIG_MAX: %d", (int)e);
}

/* benign_bounds, scheme 1: the integrator-stage input bound X = 2 |pg_e| + ... (pg_e = k_tp for
 * the PI on the position error; sat_u on with clamping bounds the integrator, kp = K_P T_P =
 * 0.5 keeps kp X small): k_tp = SIG_MAX / 4 is accepted, k_tp = SIG_MAX gives X = 2 SIG_MAX
 * (IJC_E_COEFF) (kills `|pg_e| * 2` -> `|pg_e| / 2`) */
static void test_servo_benign_bound_scheme1(void)
{
    ijc_servo_cfg_t c;
    const real_t sig = MAX_R * (real_t)5.9604645e-8;
    ijc_err_t e;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_1;
    c.K_P = (real_t)1.0;
    c.T_P = (real_t)0.5;
    c.aw = IJC_AW_CLAMP;
    c.sat_u.enabled = true;
    c.sat_u.lo = (real_t)-10.0;
    c.sat_u.hi = (real_t)10.0;
    c.k_tp = sig / (real_t)4.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_OK, "scheme 1, k_tp = SIG_MAX / 4: %d", (int)e);
    c.k_tp = sig;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_E_COEFF, "scheme 1, k_tp = SIG_MAX: %d", (int)e);
}

/* NULL arguments of the adaptive period: ijc_adapt_output with no estimator (or no bus) returns
 * 0 and a cleared update record (flags 0: no LEARNING / OPEN bit for a caller that reads it);
 * ijc_adapt_commit with no record returns 0 and leaves the estimator as it was (kills
 * `upd->flags = 1` on the early return and `!a && !upd`, which would read a NULL record) */
static void test_adapt_null_arguments(void)
{
    static ijc_adapt_t a;
    static ijc_adapt_upd_t upd;
    ijc_adapt_cfg_t c;
    real_t bus[IJC_MAX_JOINTS] = {0};
    uint32_t fl = 7u;
    ijc_adapt_cfg_default(&c);
    CHECK(ijc_adapt_init(&a, &c, (real_t)0.001) == IJC_OK, "init");
    memset(&upd, 0xA5, sizeof upd);
    CHECK(ijc_adapt_output(NULL, &upd, (real_t)0.0, (real_t)1.0, bus, bus, (real_t)1.0, &fl) ==
              (real_t)0.0 && fl == 0u, "output(NULL adapt): 0, flags 0");
    CHECK(upd.flags == 0u && upd.rls.flags == 0u && upd.rls.eps == (real_t)0.0,
          "output(NULL adapt): record cleared (flags %u, rls.flags %u)", (unsigned)upd.flags,
          (unsigned)upd.rls.flags);
    memset(&upd, 0xA5, sizeof upd);
    CHECK(ijc_adapt_output(&a, &upd, (real_t)0.0, (real_t)1.0, NULL, bus, (real_t)1.0, NULL) ==
              (real_t)0.0 && upd.flags == 0u, "output(NULL bus_pos): 0, flags 0");
    {
        ijc_adapt_state_t st0 = a.st;
        ijc_rls_state_t r0 = a.rls.st;
        CHECK(ijc_adapt_commit(&a, NULL, (real_t)1.0) == 0u, "commit(NULL record): 0");
        CHECK(memcmp(&st0, &a.st, sizeof st0) == 0 && memcmp(&r0, &a.rls.st, sizeof r0) == 0,
              "commit(NULL record): state untouched");
        CHECK(ijc_adapt_commit(NULL, &upd, (real_t)1.0) == 0u, "commit(NULL adapt): 0");
    }
}

/* ijc_adapt_state_finite: true for a fresh state; false for NULL arguments and for one
 * non-finite entry of theta, phi, the last covariance entry, a history or w_prev (kills the
 * dropped NULL test, the inverted entry tests and the always-false history test) */
static void test_adapt_state_finite(void)
{
    static ijc_adapt_t a;
    ijc_adapt_state_t st;
    ijc_adapt_cfg_t c;
    ijc_adapt_cfg_default(&c);
    CHECK(ijc_adapt_init(&a, &c, (real_t)0.001) == IJC_OK && a.np == 3u, "init");
    CHECK(ijc_adapt_state_finite(&a, &a.st), "fresh state is finite");
    CHECK(!ijc_adapt_state_finite(NULL, &a.st) && !ijc_adapt_state_finite(&a, NULL), "NULL: false");
    st = a.st;
    st.phi[2] = (real_t)NAN;
    CHECK(!ijc_adapt_state_finite(&a, &st), "phi[2] NaN: false");
    st = a.st;
    st.yh[0][1] = (real_t)INFINITY;
    CHECK(!ijc_adapt_state_finite(&a, &st), "yh[0][1] inf: false");
    st = a.st;
    st.w_prev = (real_t)NAN;
    CHECK(!ijc_adapt_state_finite(&a, &st), "w_prev NaN: false");
    a.rls.st.F[8] = (real_t)NAN;
    CHECK(!ijc_adapt_state_finite(&a, &a.st), "F[8] NaN: false");
    a.rls.st.F[8] = (real_t)1.0;
    a.rls.st.theta[2] = (real_t)-INFINITY;
    CHECK(!ijc_adapt_state_finite(&a, &a.st), "theta[2] -inf: false");
}

int main(void)
{
    test_rls_validate_overflow_tie();
    test_rls_validate_trace_product();
    test_rls_apriori_error();
    test_rls_dead_zone_threshold();
    test_rls_ud_hand_2x2();
    test_rls_project_upper();
    test_rls_pd_growth_bound();
    test_rls_certificate_shift();
    test_rls_scale_bound();
    test_rls_scale_unreachable_resets();
    test_rls_n1_apply_run();
    test_rls_null_args();
    test_adapt_defaults();
    test_adapt_crude_branches();
    test_adapt_crude_accuracy();
    test_adapt_validate_bounds();
    test_adapt_init_zero();
    test_adapt_init_drive();
    test_adapt_first_sample_model2();
    test_adapt_law_uses_the_updated_estimate();
    test_adapt_first_sample_model3();
    test_adapt_commit_histories();
    test_adapt_learning_signal();
    test_adapt_state_finite();
    test_adapt_null_arguments();
    test_servo_s2_s3_first_step();
    test_servo_fault_outputs();
    test_servo_reset_at_input_max();
    test_servo_adaptive_first_step();
    test_servo_clamping_holds_integrator();
    test_servo_fixed_gain_ignores_bus();
    test_servo_set_gains_structure();
    test_servo_set_gains_period_safe_value_unconfigured();
    test_servo_benign_bound_velocity_reference();
    test_servo_benign_bound_scheme1();
    printf("test_mutants_core (%s): %ld passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
