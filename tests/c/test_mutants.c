/*
 * tests/c/test_mutants.c -- exact-value cases written because a mutant of csrc/ survived the
 * other drivers (`make mutate-c`, tools/mutation/).  Each case names the code it pins down.
 *
 * Built and run by `make sanitize` (ASan + UBSan, double and float; hook in mk/mutate.mk) and
 * linked without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 * Returns nonzero on any failure; prints a one-line summary.
 */
#include <stdio.h>
#include <math.h>
#include <string.h>
#include <float.h>
#include "ijc_rt.h"

#if IJC_REAL_IS_FLOAT
#define R(x) x##f
#else
#define R(x) x
#endif

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#define REAL_MAX_T FLT_MAX
#define REL_T 2e-6 /* a few float ulps of O(1) coefficients */
#else
#define PREC_NAME "double"
#define REAL_MAX_T DBL_MAX
#define REL_T 1e-11 /* series truncation 2e-12 + rounding */
#endif



/* ------------------------------------------------------------------------ */
/* ijc_sat.c                                                                 */
/* ------------------------------------------------------------------------ */
static void sat_cfg(ijc_sat_cfg_t *c, real_t rate)
{
    ijc_sat_cfg_default(c);
    c->enabled = true;
    c->lo = R(-1.0);
    c->hi = R(1.0);
    c->rate = rate;
}

/* NULL guards: default/reset/run/step with NULL pointers are no-ops, init names IJC_E_NULL */
static void test_sat_null_guards(void)
{
    ijc_sat_t s;
    ijc_sat_cfg_t c;
    real_t x[2] = {R(0.5), R(0.5)}, y[2] = {R(7.0), R(7.0)};
    uint32_t f[2] = {99u, 99u};
    ijc_sat_cfg_default(NULL);
    ijc_sat_reset(NULL, R(0.5));
    sat_cfg(&c, R(0.0));
    CHECK(ijc_sat_init(&s, NULL, R(0.01)) == IJC_E_NULL, "sat_init(s, NULL) must be IJC_E_NULL");
    CHECK(ijc_sat_init(NULL, &c, R(0.01)) == IJC_E_NULL, "sat_init(NULL, cfg) must be IJC_E_NULL");
    CHECK(ijc_sat_init(&s, &c, R(0.01)) == IJC_OK, "sat_init ok");
    ijc_sat_run(NULL, x, y, f, 2);
    ijc_sat_run(&s, NULL, y, f, 2);
    ijc_sat_run(&s, x, NULL, f, 2);
    CHECK_EQ(y[0], 7.0, "sat_run with a NULL argument writes nothing (y[0])");
    CHECK(f[0] == 99u, "sat_run with a NULL argument writes no flags");
    CHECK_EQ(ijc_sat_step(&s, R(2.0), NULL), 1.0, "sat_step(flags = NULL) clamps");
}

/* run writes exactly n outputs (y[n] untouched) */
static void test_sat_run_bounds(void)
{
    ijc_sat_t s;
    ijc_sat_cfg_t c;
    real_t x[4] = {R(0.5), R(2.0), R(-3.0), R(0.25)}, y[4] = {R(9.0), R(9.0), R(9.0), R(9.0)};
    uint32_t f[4] = {7u, 7u, 7u, 7u};
    sat_cfg(&c, R(0.0));
    CHECK(ijc_sat_init(&s, &c, R(0.01)) == IJC_OK, "sat_init ok");
    ijc_sat_run(&s, x, y, f, 3);
    CHECK_EQ(y[0], 0.5, "run y[0]");
    CHECK_EQ(y[1], 1.0, "run y[1]");
    CHECK_EQ(y[2], -1.0, "run y[2]");
    CHECK_EQ(y[3], 9.0, "run must not write y[n]");
    CHECK(f[3] == 7u, "run must not write flags[n]");
}

/* init and reset start from 0 (a non-finite reset value also means 0) */
static void test_sat_reset_value(void)
{
    ijc_sat_t s;
    ijc_sat_cfg_t c;
    sat_cfg(&c, R(25.0)); /* dmax = 25 * 0.01 = 0.25 */
    CHECK(ijc_sat_init(&s, &c, R(0.01)) == IJC_OK, "sat_init ok");
    CHECK_EQ(s.st.y_prev, 0.0, "init leaves y_prev = 0");
    CHECK_EQ(ijc_sat_step(&s, R(1.0), NULL), 0.25, "first rate-limited step from 0");
    ijc_sat_reset(&s, (real_t)NAN);
    CHECK_EQ(s.st.y_prev, 0.0, "reset(NaN) means reset(0)");
    ijc_sat_reset(&s, (real_t)INFINITY);
    CHECK_EQ(s.st.y_prev, 0.0, "reset(inf) means reset(0)");
}

/* a value exactly on a limit passes unflagged; exactly one rate step is not rate-limited */
static void test_sat_boundaries(void)
{
    ijc_sat_t s;
    ijc_sat_cfg_t c;
    uint32_t f = 99u;
    sat_cfg(&c, R(0.0));
    CHECK(ijc_sat_init(&s, &c, R(0.01)) == IJC_OK, "sat_init ok");
    CHECK_EQ(ijc_sat_step(&s, R(1.0), &f), 1.0, "x = hi");
    CHECK(f == 0u, "x = hi exactly: no flag (got %u)", (unsigned)f);
    CHECK_EQ(ijc_sat_step(&s, R(-1.0), &f), -1.0, "x = lo");
    CHECK(f == 0u, "x = lo exactly: no flag (got %u)", (unsigned)f);
    sat_cfg(&c, R(25.0)); /* dmax = 0.25 */
    CHECK(ijc_sat_init(&s, &c, R(0.01)) == IJC_OK, "sat_init ok");
    CHECK_EQ(ijc_sat_step(&s, R(0.25), &f), 0.25, "up by exactly dmax");
    CHECK(f == 0u, "a step of exactly dmax up is not rate-limited (got %u)", (unsigned)f);
    CHECK_EQ(ijc_sat_step(&s, R(0.0), &f), 0.0, "down by exactly dmax");
    CHECK(f == 0u, "a step of exactly dmax down is not rate-limited (got %u)", (unsigned)f);
}

/* limits have priority over the rate: a state above hi (apply() on a caller's state) comes
 * back to hi at once, not by dmax per sample */
static void test_sat_limits_over_rate(void)
{
    ijc_sat_t s;
    ijc_sat_cfg_t c;
    ijc_sat_state_t st;
    uint32_t f = 0u;
    sat_cfg(&c, R(25.0)); /* dmax = 0.25 */
    CHECK(ijc_sat_init(&s, &c, R(0.01)) == IJC_OK, "sat_init ok");
    st.y_prev = R(5.0);
    CHECK_EQ(ijc_sat_apply(&s, &st, R(0.0), &f), 1.0, "state 5 above hi = 1: output hi");
    CHECK_EQ(st.y_prev, 1.0, "the state follows the output");
    st.y_prev = R(-5.0);
    CHECK_EQ(ijc_sat_apply(&s, &st, R(0.0), &f), -1.0, "state -5 below lo = -1: output lo");
}

/* ------------------------------------------------------------------------ */
/* cfg_default: every field of the documented defaults (ijc_rt.h), on a     */
/* struct filled with garbage first                                         */
/* ------------------------------------------------------------------------ */
static void test_documented_defaults(void)
{
    ijc_sat_cfg_t sc;
    ijc_pi_cfg_t pc;
    ijc_svf_cfg_t fc;
    memset(&sc, 0x5a, sizeof sc);
    ijc_sat_cfg_default(&sc);
    CHECK(!sc.enabled, "sat default: disabled");
    CHECK_EQ(sc.lo, -1.0, "sat default lo");
    CHECK_EQ(sc.hi, 1.0, "sat default hi");
    CHECK_EQ(sc.rate, 0.0, "sat default rate");
    memset(&pc, 0x5a, sizeof pc);
    ijc_pi_cfg_default(&pc);
    CHECK_EQ(pc.K, 1.0, "pi default K");
    CHECK_EQ(pc.Ti, 0.0, "pi default Ti");
    CHECK_EQ(pc.T, (real_t)0.01, "pi default T");
    CHECK(pc.disc == IJC_DISC_TUSTIN, "pi default disc");
    CHECK(pc.aw == IJC_AW_CLAMP, "pi default aw");
    CHECK_EQ(pc.Tt, (real_t)0.1, "pi default Tt");
    CHECK(!pc.limit, "pi default: no limits");
    CHECK_EQ(pc.u_min, -1.0, "pi default u_min");
    CHECK_EQ(pc.u_max, 1.0, "pi default u_max");
    memset(&fc, 0x5a, sizeof fc);
    ijc_svf_cfg_default(&fc);
    CHECK_EQ(fc.wn, 100.0, "svf default wn");
    CHECK_EQ(fc.zeta, (real_t)0.7, "svf default zeta");
    CHECK_EQ(fc.T, (real_t)0.01, "svf default T");
    CHECK(fc.disc == IJC_SVF_TUSTIN, "svf default disc");
    CHECK(fc.input == IJC_SVF_POSITION, "svf default input");
    ijc_pi_cfg_default(NULL);
    ijc_svf_cfg_default(NULL);
}

/* ------------------------------------------------------------------------ */
/* ijc_pi.c                                                                  */
/* ------------------------------------------------------------------------ */
/* NULL guards and run bounds; a non-finite error holds the previous output with flags NULL */
static void test_pi_null_and_bounds(void)
{
    ijc_pi_t p;
    ijc_pi_cfg_t c;
    real_t e[4] = {R(1.0), R(1.0), R(1.0), R(1.0)}, u[4] = {R(9.0), R(9.0), R(9.0), R(9.0)};
    uint32_t f[4] = {7u, 7u, 7u, 7u};
    ijc_pi_cfg_default(&c);
    c.K = R(2.0);
    c.Ti = R(0.5);
    c.T = R(0.25);
    c.disc = IJC_DISC_BACKWARD_EULER;
    CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi_init ok");
    ijc_pi_reset(NULL, R(1.0));
    ijc_pi_run(NULL, e, u, f, 3);
    ijc_pi_run(&p, NULL, u, f, 3);
    ijc_pi_run(&p, e, NULL, f, 3);
    CHECK_EQ(u[0], 9.0, "pi_run with a NULL argument writes nothing");
    CHECK(f[0] == 7u, "pi_run with a NULL argument writes no flags");
    /* kp = K Ti = 1, ki = K T = 0.5 (backward Euler): u = e + I + 0.5 e, I += 0.5 e */
    ijc_pi_run(&p, e, u, f, 3);
    CHECK_EQ(u[0], 1.5, "pi_run u[0]");
    CHECK_EQ(u[1], 2.0, "pi_run u[1]");
    CHECK_EQ(u[2], 2.5, "pi_run u[2]");
    CHECK_EQ(u[3], 9.0, "pi_run must not write u[n]");
    CHECK(f[3] == 7u, "pi_run must not write flags[n]");
    CHECK_EQ(ijc_pi_step(&p, (real_t)NAN, NULL), 2.5, "pi_step(NaN, flags NULL) holds");
    CHECK_EQ(ijc_pi_step(&p, R(1.0), NULL), 3.0, "pi_step(flags NULL) steps");
    ijc_pi_reset(&p, (real_t)NAN);
    CHECK_EQ(p.st.I, 0.0, "pi_reset(NaN) means reset(0)");
    CHECK_EQ(p.st.u_prev, 0.0, "pi_reset(NaN): held output 0");
}

/* "whatever validates must step": an unlimited integrator must stay below IJC_SIG_MAX =
 * REAL_MAX / 2^24 over 2 * 65536 increments of K T; K T = 0.75 SIG_MAX / 65536 fails,
 * 0.25 SIG_MAX / 65536 passes (both exact powers-of-two scalings of REAL_MAX) */
static void test_pi_benign_bound(void)
{
    ijc_pi_cfg_t c;
    real_t sig_max = REAL_MAX_T * R(5.9604645e-8);
    ijc_pi_cfg_default(&c);
    c.T = R(1.0);
    c.Tt = R(1.0);
    c.K = R(0.75) * sig_max / R(65536.0);
    CHECK(ijc_pi_validate(&c) == IJC_E_PI_K, "pi: 2*65536*K*T = 1.5 SIG_MAX must be IJC_E_PI_K (got %d)",
          (int)ijc_pi_validate(&c));
    c.limit = true; /* clamped integrator: the bound does not apply */
    CHECK(ijc_pi_validate(&c) == IJC_OK, "pi: the same gain with limits (clamp) is valid (got %d)",
          (int)ijc_pi_validate(&c));
    c.limit = false;
    c.K = R(0.25) * sig_max / R(65536.0);
    CHECK(ijc_pi_validate(&c) == IJC_OK, "pi: 2*65536*K*T = 0.5 SIG_MAX is valid (got %d)",
          (int)ijc_pi_validate(&c));
}

/* ijc_pi_update's inhibit argument (used by the servo's inner-limit signal): +1 freezes only a
 * positive increment, -1 only a negative one. aw NONE, kp = 0, ki = K T = 0.5 (backward Euler),
 * u_sat = u (no output limit involved). */
static void test_pi_inhibit(void)
{
    static const struct { int inhibit; double e, I; } cases[] = {
        {+1, 1.0, 0.0}, {+1, -1.0, -0.5}, {-1, -1.0, 0.0}, {-1, 1.0, 0.5}, {0, 1.0, 0.5}, {0, -1.0, -0.5},
    };
    ijc_pi_t p;
    ijc_pi_cfg_t c;
    size_t i;
    ijc_pi_cfg_default(&c);
    c.T = R(0.5);
    c.disc = IJC_DISC_BACKWARD_EULER;
    c.aw = IJC_AW_NONE;
    CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi_init ok");
    for (i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        ijc_pi_state_t st = p.st;
        real_t e = (real_t)cases[i].e;
        real_t u = ijc_pi_output(&p, &st, e);
        ijc_pi_update(&p, &st, e, u, u, cases[i].inhibit);
        CHECK(st.I == (real_t)cases[i].I, "pi inhibit %d, e %g: I = %g, expected %g", cases[i].inhibit,
              cases[i].e, (double)st.I, cases[i].I);
    }
}

/* clamping anti-windup: the integrator freezes when the output is limited and the increment
 * pushes further into the limit (from above and from below, also for a small excess
 * 0 < u_sat - u <= 1). kp = K Ti = 2, ki = K T = 0.5 (backward Euler), limits [-1, 1]. */
static void test_pi_clamp_direction(void)
{
    static const struct { double e, y, I; } cases[] = {
        {1.0, 1.0, 0.0},     /* u = 2.5: limited from above, inc 0.5 > 0: frozen */
        {-1.0, -1.0, 0.0},   /* u = -2.5: limited from below, inc -0.5 < 0: frozen */
        {-0.5, -1.0, 0.0},   /* u = -1.25: u_sat - u = 0.25, inc -0.25 < 0: frozen */
        {0.25, 0.625, 0.125} /* u = 0.625 inside the limits: integrates */
    };
    ijc_pi_t p;
    ijc_pi_cfg_t c;
    size_t i;
    uint32_t f;
    ijc_pi_cfg_default(&c);
    c.K = R(1.0);
    c.Ti = R(2.0);
    c.T = R(0.5);
    c.disc = IJC_DISC_BACKWARD_EULER;
    c.aw = IJC_AW_CLAMP;
    c.limit = true;
    for (i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        real_t y;
        CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi_init ok");
        y = ijc_pi_step(&p, (real_t)cases[i].e, &f);
        CHECK(y == (real_t)cases[i].y, "pi clamp e %g: y = %g, expected %g", cases[i].e, (double)y, cases[i].y);
        CHECK(p.st.I == (real_t)cases[i].I, "pi clamp e %g: I = %g, expected %g", cases[i].e,
              (double)p.st.I, cases[i].I);
    }
}

/* an output that overflows is a fault: the previous output is held, also with flags NULL */
static void test_pi_overflow_fault_flags_null(void)
{
    ijc_pi_t p;
    ijc_pi_cfg_t c;
    uint32_t f = 0u;
    ijc_pi_cfg_default(&c);
    c.Ti = R(1.0); /* kp = 1, ki = K T / 2 = 0.005 (Tustin) */
    CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi_init ok");
    CHECK_EQ(ijc_pi_step(&p, REAL_MAX_T, NULL), 0.0, "pi: u = MAX + 0.005 MAX overflows, flags NULL: hold 0");
    CHECK_EQ(ijc_pi_step(&p, REAL_MAX_T, &f), 0.0, "pi: overflow holds 0");
    CHECK(f == IJC_SAT_FAULT, "pi: overflow raises IJC_SAT_FAULT (got %u)", (unsigned)f);
    CHECK_EQ(p.st.I, 0.0, "pi: a faulting step leaves the integrator");
}

/* clamping anti-windup freezes only an increment that pushes INTO the limit: with Tustin the
 * increment ki (e + e_prev) can have the other sign than e, and then the integrator moves
 * (out of the limit) although the output is limited. K = 1, Ti = 2 (kp = 2), T = 0.5
 * (ki = K T / 2 = 0.25), limits [-1, 1]. */
static void test_pi_clamp_tustin_sign(void)
{
    static const struct { double e1, e2, I1, I2; } cases[] = {
        /* e = 3: u = 6.75 above, inc 0.75 frozen; e = -2: u = -3.75 below, inc +0.25 integrates */
        {3.0, -2.0, 0.0, 0.25},
        /* mirror: e = -3 frozen below; e = 2: u = 3.75 above, inc -0.25 integrates */
        {-3.0, 2.0, 0.0, -0.25},
    };
    ijc_pi_t p;
    ijc_pi_cfg_t c;
    size_t i;
    ijc_pi_cfg_default(&c);
    c.K = R(1.0);
    c.Ti = R(2.0);
    c.T = R(0.5);
    c.Tt = R(0.5);
    c.disc = IJC_DISC_TUSTIN;
    c.aw = IJC_AW_CLAMP;
    c.limit = true;
    for (i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi_init ok");
        (void)ijc_pi_step(&p, (real_t)cases[i].e1, NULL);
        CHECK(p.st.I == (real_t)cases[i].I1, "pi tustin clamp e1 %g: I = %g, expected %g", cases[i].e1,
              (double)p.st.I, cases[i].I1);
        (void)ijc_pi_step(&p, (real_t)cases[i].e2, NULL);
        CHECK(p.st.I == (real_t)cases[i].I2, "pi tustin clamp e2 %g: I = %g, expected %g", cases[i].e2,
              (double)p.st.I, cases[i].I2);
    }
}

/* ------------------------------------------------------------------------ */
/* ijc_svf.c                                                                 */
/* ------------------------------------------------------------------------ */
/* ZOH near critical damping (|delta T^2| < 1e-3: the series branch of expm_svf): Ad = exp(A T)
 * for A = [[0, 1], [-k0, -k1]] against the closed form e^{mu T} (c I + s (A - mu I)) with
 * c = cosh(sqrt(delta) T), s = sinh(sqrt(delta) T) / sqrt(delta) computed here in double
 * (delta = 0: c = 1, s = T).  Series truncation q^3/720 < 2e-12 relative. */
static void test_svf_zoh_near_critical(void)
{
    static const double zetas[] = {1.0, 1.0002, 1.025}; /* q = 0, 4e-4 (series), 0.05 (cosh) */
    ijc_svf_t f;
    ijc_svf_cfg_t c;
    size_t i;
    for (i = 0; i < 3; ++i) {
        double wn = 100.0, z = zetas[i], T = 0.01;
        double k0 = wn * wn, k1 = 2.0 * z * wn, mu = -0.5 * k1, delta = mu * mu - k0;
        double r = sqrt(delta > 0.0 ? delta : 0.0);
        double cc = r > 0.0 ? cosh(r * T) : 1.0, ss = r > 0.0 ? sinh(r * T) / r : T, em = exp(mu * T);
        double E[2][2];
        int a, b;
        E[0][0] = em * (cc - ss * mu);
        E[0][1] = em * ss;
        E[1][0] = em * (-k0 * ss);
        E[1][1] = em * (cc + ss * (-k1 - mu));
        ijc_svf_cfg_default(&c);
        c.wn = (real_t)wn;
        c.zeta = (real_t)z;
        c.T = (real_t)T;
        c.disc = IJC_SVF_ZOH;
        CHECK(ijc_svf_init(&f, &c) == IJC_OK, "svf_init zoh zeta %g", z);
        for (a = 0; a < 2; ++a)
            for (b = 0; b < 2; ++b) {
                double scale = fabs(E[a][b]) > 1.0 ? fabs(E[a][b]) : 1.0;
                CHECK(fabs((double)f.Ad[a][b] - E[a][b]) <= REL_T * scale,
                      "svf zoh zeta %g: Ad[%d][%d] = %.17g, expected %.17g", z, a, b, (double)f.Ad[a][b],
                      E[a][b]);
            }
    }
}

/* a non-finite input is replaced by the last finite one (w_prev), which each step updates */
static void test_svf_holds_last_input(void)
{
    ijc_svf_t f, g;
    ijc_svf_cfg_t c;
    real_t yf[3], yg[3];
    int i;
    ijc_svf_cfg_default(&c);
    CHECK(ijc_svf_init(&f, &c) == IJC_OK && ijc_svf_init(&g, &c) == IJC_OK, "svf_init ok");
    (void)ijc_svf_step(&f, R(1.0), yf);
    (void)ijc_svf_step(&g, R(1.0), yg);
    CHECK(!ijc_svf_step(&f, (real_t)NAN, yf), "svf_step(NaN) reports the bad input");
    (void)ijc_svf_step(&g, R(1.0), yg);
    for (i = 0; i < 3; ++i) CHECK(yf[i] == yg[i], "svf NaN -> last input 1: y[%d] %g vs %g", i, (double)yf[i], (double)yg[i]);
    CHECK(f.st.w_prev == R(1.0), "svf: w_prev is the last finite input");
}

/* ------------------------------------------------------------------------ */
/* ijc_rls.c                                                                 */
/* ------------------------------------------------------------------------ */
/* the forgetting factor: 0 < lambda <= 1 (lambda = 1: no forgetting, valid) */
static void test_rls_lambda_range(void)
{
    ijc_rls_cfg_t c;
    ijc_rls_cfg_default(&c);
    c.lambda = R(1.0);
    CHECK(ijc_rls_validate(&c) == IJC_OK, "rls: lambda = 1 is valid (got %d)", (int)ijc_rls_validate(&c));
    c.lambda = R(1.0) + R(1.0) / R(1024.0);
    CHECK(ijc_rls_validate(&c) == IJC_E_RLS_LAMBDA, "rls: lambda > 1 is IJC_E_RLS_LAMBDA");
    c.lambda = R(0.0);
    CHECK(ijc_rls_validate(&c) == IJC_E_RLS_LAMBDA, "rls: lambda = 0 is IJC_E_RLS_LAMBDA");
}

/* reset restores theta0 and zeroes the counters, also for the largest n = IJC_RLS_MAX */
static void test_rls_reset_restores(void)
{
    static const uint32_t ns[] = {1u, (uint32_t)IJC_RLS_MAX};
    ijc_rls_t r;
    ijc_rls_cfg_t c;
    real_t th0[IJC_RLS_MAX];
    size_t k;
    uint32_t i;
    for (i = 0; i < (uint32_t)IJC_RLS_MAX; ++i) th0[i] = R(0.5) + (real_t)i;
    for (k = 0; k < 2; ++k) {
        ijc_rls_cfg_default(&c);
        c.n = ns[k];
        c.b0_min = R(1e-6);
        c.b0_max = R(1e6);
        CHECK(ijc_rls_init(&r, &c, th0) == IJC_OK, "rls_init n=%u", (unsigned)ns[k]);
        for (i = 0; i < ns[k]; ++i) r.st.theta[i] = R(-7.0);
        r.st.n_updates = r.st.n_deadzone = r.st.n_rejected = 5u;
        r.st.n_projected = r.st.n_resets = 5u;
        ijc_rls_reset(&r, NULL);
        for (i = 0; i < ns[k]; ++i)
            CHECK(r.st.theta[i] == th0[i], "rls n=%u reset: theta[%u] = %g, expected %g", (unsigned)ns[k],
                  (unsigned)i, (double)r.st.theta[i], (double)th0[i]);
        CHECK(r.st.n_updates == 0u && r.st.n_deadzone == 0u && r.st.n_rejected == 0u &&
              r.st.n_projected == 0u && r.st.n_resets == 0u, "rls n=%u reset zeroes the counters", (unsigned)ns[k]);
    }
}

/* predict = theta . phi, exactly (small dyadic numbers) */
static void test_rls_predict_dot(void)
{
    ijc_rls_t r;
    ijc_rls_cfg_t c;
    const real_t th0[3] = {R(0.5), R(1.5), R(2.5)}, phi[3] = {R(1.0), R(2.0), R(4.0)};
    ijc_rls_cfg_default(&c);
    CHECK(ijc_rls_init(&r, &c, th0) == IJC_OK, "rls_init n=3");
    CHECK_EQ(ijc_rls_predict(&r, phi), 13.5, "rls predict = 0.5*1 + 1.5*2 + 2.5*4");
}

/* ------------------------------------------------------------------------ */
/* ijc_servo.c                                                               */
/* ------------------------------------------------------------------------ */
/* the adaptive-only outputs of a fixed-gain servo are 0 (ijc_rt.h: "adaptive: ... (else 0)") */
static void test_servo_fixed_gain_adaptive_outputs_zero(void)
{
    static const int schemes[] = {IJC_SCHEME_1, IJC_SCHEME_2, IJC_SCHEME_3};
    ijc_servo_t s;
    ijc_servo_cfg_t c;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    size_t i;
    for (i = 0; i < 3; ++i) {
        ijc_servo_cfg_default(&c);
        c.scheme = (ijc_scheme_t)schemes[i];
        CHECK(ijc_servo_init(&s, &c) == IJC_OK, "servo_init scheme %d", schemes[i]);
        memset(&in, 0, sizeof in);
        in.pos_d = R(0.25);
        memset(&out, 0x5a, sizeof out);
        (void)ijc_servo_step(&s, &in, &out);
        CHECK_EQ(out.b0_est, 0.0, "fixed-gain servo: b0_est = 0");
        CHECK_EQ(out.eps, 0.0, "fixed-gain servo: eps = 0");
        CHECK_EQ(out.trace_f, 0.0, "fixed-gain servo: trace_f = 0");
    }
}

/* ------------------------------------------------------------------------ */
/* ijc_adaptive.c                                                            */
/* ------------------------------------------------------------------------ */
/* parameter counts of the three models (ijc_rt.h): 2 + 3N, 3, 2N + 1 (N >= 1) */
static void test_adapt_nparams(void)
{
    CHECK(ijc_adapt_nparams(IJC_AD_MODEL1, 2u, 0u) == 8u, "model 1, N = 2: 2 + 3N = 8");
    CHECK(ijc_adapt_nparams(IJC_AD_MODEL2, 2u, 0u) == 3u, "model 2: 3 parameters");
    CHECK(ijc_adapt_nparams(IJC_AD_MODEL3, 2u, 0u) == 5u, "model 3, N = 2: 2N + 1 = 5");
    CHECK(ijc_adapt_nparams(IJC_AD_MODEL3, 0u, 0u) == 0u, "model 3, N = 0: none");
    CHECK(ijc_adapt_nparams((ijc_ad_model_t)7, 2u, 0u) == 0u, "unknown model: 0");
}

/* learn_n = round(learn_time / T), 0 without a learning amplitude; reset clears the state */
static void test_adapt_learn_n_and_reset(void)
{
    ijc_adapt_t a;
    ijc_adapt_cfg_t c;
    uint32_t i;
    ijc_adapt_cfg_default(&c);
    c.learn_amp = R(0.5);
    c.learn_time = R(0.5);
    CHECK(ijc_adapt_init(&a, &c, R(0.01)) == IJC_OK, "adapt_init with learning");
    CHECK(a.learn_n == 50u, "learn_n = round(0.5 / 0.01) = 50 (got %u)", (unsigned)a.learn_n);
    for (i = 0; i < (uint32_t)IJC_MAX_JOINTS; ++i) a.st.wh[i] = R(3.0);
    a.st.flags = 0xFFu;
    ijc_adapt_reset(&a);
    for (i = 0; i < (uint32_t)IJC_MAX_JOINTS; ++i) CHECK_EQ(a.st.wh[i], 0.0, "adapt reset: wh = 0");
    CHECK(a.st.flags == 0u, "adapt reset: flags = 0 (got %#x)", (unsigned)a.st.flags);
    c.learn_amp = R(0.0);
    CHECK(ijc_adapt_init(&a, &c, R(0.01)) == IJC_OK, "adapt_init without learning");
    CHECK(a.learn_n == 0u, "no amplitude: learn_n = 0 (got %u)", (unsigned)a.learn_n);
}

int main(void)
{
    test_adapt_nparams();
    test_adapt_learn_n_and_reset();
    test_servo_fixed_gain_adaptive_outputs_zero();
    test_rls_predict_dot();
    test_rls_reset_restores();
    test_rls_lambda_range();
    test_svf_zoh_near_critical();
    test_svf_holds_last_input();
    test_pi_clamp_tustin_sign();
    test_pi_overflow_fault_flags_null();
    test_pi_inhibit();
    test_pi_clamp_direction();
    test_pi_benign_bound();
    test_documented_defaults();
    test_pi_null_and_bounds();
    test_sat_null_guards();
    test_sat_run_bounds();
    test_sat_reset_value();
    test_sat_boundaries();
    test_sat_limits_over_rate();
    printf("test_mutants (%s): %ld checks passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
