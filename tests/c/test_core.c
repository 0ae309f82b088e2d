/*
 * tests/c/test_core.c -- C-level test driver for the ijc_rt core.
 *
 * Built and run by `make sanitize` (ASan + UBSan) in double and in float
 * (-DIJC_REAL_FLOAT).  Covers:
 *   1. exact-value steps of every block, hand-computed (PX4 lib/pid style),
 *   2. every validation code of ijc_sat / ijc_pi / ijc_svf / ijc_servo,
 *   3. a randomized robustness loop (xorshift PRNG, fixed seed, ~200k steps)
 *      over every scheme / feedforward / velocity source / anti-windup mode,
 *      with NaN, +-Inf, huge, out-of-range and denormal inputs,
 *   4. ijc_servo_step_batch == stepping the servos one by one.
 * Returns nonzero on any failure; prints a one-line summary.
 */
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <string.h>
#include "ijc_rt.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define REL_TOL 2e-6      /* a few float ulps */
#define HUGE_IN 1e30      /* finite, far above any input_max */
#define VERY_HUGE_NEG (-3e38)
#define DENORM 1e-40      /* a float denormal */
#define PREC_NAME "float"
#else
#define REL_TOL 1e-13
#define HUGE_IN 1e30
#define VERY_HUGE_NEG (-1e300)
#define DENORM 1e-310     /* a double denormal */
#define PREC_NAME "double"
#endif

static int close_to(double a, double b, double rel)
{
    double scale = fabs(b) > 1.0 ? fabs(b) : 1.0;
    return isfinite(a) && fabs(a - b) <= rel * scale;
}

#define CHECK_CLOSE(a, b, what)                                                     \
    do {                                                                            \
        double a_ = (double)(a), b_ = (double)(b);                                  \
        CHECK(close_to(a_, b_, REL_TOL), "%s: got %.17g, expected %.17g", what, a_, \
              b_);                                                                  \
    } while (0)

static int is_finite_r(real_t x) { return isfinite(x) != 0; }

/* ------------------------------------------------------------------------ */
/* 1. exact values                                                           */
/* ------------------------------------------------------------------------ */
static void test_sat_exact(void)
{
    ijc_sat_t s;
    ijc_sat_cfg_t c;
    uint32_t f = 0u;
    real_t y;

    ijc_sat_cfg_default(&c);
    CHECK(!c.enabled && c.lo == -1 && c.hi == 1 && c.rate == 0, "sat default cfg");

    /* plain clamp to [-1, 1] */
    c.enabled = true;
    CHECK(ijc_sat_init(&s, &c, (real_t)0.01) == IJC_OK, "sat init");
    y = ijc_sat_step(&s, (real_t)2.0, &f);
    CHECK(y == 1 && f == IJC_SAT_HI, "clamp hi: y=%g f=%u", (double)y, f);
    y = ijc_sat_step(&s, (real_t)-3.0, &f);
    CHECK(y == -1 && f == IJC_SAT_LO, "clamp lo: y=%g f=%u", (double)y, f);
    y = ijc_sat_step(&s, (real_t)0.5, &f);
    CHECK(y == (real_t)0.5 && f == 0u, "inside: y=%g f=%u", (double)y, f);
    y = ijc_sat_step(&s, (real_t)HUGE_IN, &f);
    CHECK(y == 1 && f == IJC_SAT_HI, "huge finite input clamps: y=%g", (double)y);
    y = ijc_sat_step(&s, (real_t)NAN, &f);
    CHECK(y == 1 && f == IJC_SAT_FAULT, "NaN holds: y=%g f=%u", (double)y, f);
    CHECK(s.st.y_prev == 1, "NaN leaves state unchanged");
    y = ijc_sat_step(&s, (real_t)-INFINITY, &f);
    CHECK(y == 1 && f == IJC_SAT_FAULT, "-Inf holds");

    /* rate limit: lo=-1, hi=1, rate=10/s, T=0.01 -> dmax = 0.1 per sample.
     * From reset value 0:   x=5    -> 0 + 0.1            = 0.1   (HI|RATE)
     *                       x=5    -> 0.1 + 0.1          = 0.2   (HI|RATE)
     *                       x=0.15 -> |0.15-0.2| < 0.1   = 0.15  (none)
     *                       x=-5   -> clamp -1, rate 0.15-0.1 = 0.05 (LO|RATE)
     *                       x=NaN  -> hold 0.05          (FAULT)
     *                       x=0.1  -> 0.1                (none) */
    c.rate = (real_t)10.0;
    CHECK(ijc_sat_init(&s, &c, (real_t)0.01) == IJC_OK, "sat rate init");
    CHECK_CLOSE(s.dmax, 0.1, "dmax = rate*T");
    {
        const real_t x[6] = { 5, 5, (real_t)0.15, -5, (real_t)NAN, (real_t)0.1 };
        const double ye[6] = { 0.1, 0.2, 0.15, 0.05, 0.05, 0.1 };
        const uint32_t fe[6] = { IJC_SAT_HI | IJC_SAT_RATE, IJC_SAT_HI | IJC_SAT_RATE, 0u,
                                 IJC_SAT_LO | IJC_SAT_RATE, IJC_SAT_FAULT, 0u };
        real_t yr[6];
        uint32_t fr[6];
        int k;
        ijc_sat_reset(&s, 0);
        ijc_sat_run(&s, x, yr, fr, 6);
        for (k = 0; k < 6; ++k) {
            char what[64];
            sprintf(what, "rate-limit sample %d", k);
            CHECK_CLOSE(yr[k], ye[k], what);
            CHECK(fr[k] == fe[k], "rate-limit flags sample %d: %u != %u", k, fr[k], fe[k]);
        }
    }
    /* reset clamps into the limits (and a non-finite reset value is safe) */
    ijc_sat_reset(&s, (real_t)7.0);
    CHECK(s.st.y_prev == 1, "reset clamps to hi");
    ijc_sat_reset(&s, (real_t)NAN);
    CHECK(is_finite_r(s.st.y_prev) && s.st.y_prev >= c.lo && s.st.y_prev <= c.hi,
          "reset(NaN) gives a finite state inside the limits: %g", (double)s.st.y_prev);
    /* limits [1, 2]: reset(NaN) must still land inside the limits */
    c.lo = 1; c.hi = 2; c.rate = 1;
    CHECK(ijc_sat_init(&s, &c, (real_t)0.01) == IJC_OK, "sat [1,2] init");
    CHECK(s.st.y_prev == 1, "init at 0 clamps to lo=1");
    ijc_sat_reset(&s, (real_t)NAN);
    CHECK(s.st.y_prev >= 1 && s.st.y_prev <= 2, "reset(NaN) inside [1,2]: %g",
          (double)s.st.y_prev);

    /* disabled block passes everything finite through, holds on NaN */
    c.enabled = false;
    CHECK(ijc_sat_init(&s, &c, (real_t)0.01) == IJC_OK, "sat disabled init");
    y = ijc_sat_step(&s, (real_t)HUGE_IN, &f);
    CHECK(y == (real_t)HUGE_IN && f == 0u, "disabled passes through");
    y = ijc_sat_step(&s, (real_t)NAN, NULL);
    CHECK(y == (real_t)HUGE_IN, "disabled holds on NaN (flags NULL ok)");
}

static void test_pi_exact(void)
{
    ijc_pi_t p;
    ijc_pi_cfg_t c;
    uint32_t f = 0u;
    real_t u;

    ijc_pi_cfg_default(&c);
    CHECK(c.K == 1 && c.Ti == 0 && c.T == (real_t)0.01 && c.disc == IJC_DISC_TUSTIN &&
          c.aw == IJC_AW_CLAMP && c.Tt == (real_t)0.1 && !c.limit, "pi default cfg");

    /* Tustin K=2, Ti=0.5, T=0.01: kp = K Ti = 1, ki = K T / 2 = 0.01.
     * e=1: u = 1*1 + 0    + 0.01*(1+0) = 1.01, I = 0.01
     * e=1: u = 1*1 + 0.01 + 0.01*(1+1) = 1.03, I = 0.03
     * e=1: u = 1*1 + 0.03 + 0.02       = 1.05, I = 0.05 */
    c.K = 2; c.Ti = (real_t)0.5; c.T = (real_t)0.01;
    CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi init");
    CHECK_CLOSE(p.kp, 1.0, "kp");
    CHECK_CLOSE(p.ki, 0.01, "ki tustin");
    CHECK_CLOSE(ijc_pi_step(&p, 1, &f), 1.01, "tustin e1");
    CHECK(f == 0u, "no flags without limits");
    CHECK_CLOSE(ijc_pi_step(&p, 1, &f), 1.03, "tustin e2");
    CHECK_CLOSE(ijc_pi_step(&p, 1, &f), 1.05, "tustin e3");
    CHECK_CLOSE(p.st.I, 0.05, "tustin I");
    /* e=0 after that: u = 0 + 0.05 + 0.01*(0+1) = 0.06 */
    CHECK_CLOSE(ijc_pi_step(&p, 0, &f), 0.06, "tustin e4");

    /* backward Euler, same gains: ki = K T = 0.02: 1.02, 1.04, 1.06 */
    c.disc = IJC_DISC_BACKWARD_EULER;
    CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi BE init");
    CHECK_CLOSE(p.ki, 0.02, "ki BE");
    CHECK_CLOSE(ijc_pi_step(&p, 1, NULL), 1.02, "BE e1");
    CHECK_CLOSE(ijc_pi_step(&p, 1, NULL), 1.04, "BE e2");
    CHECK_CLOSE(ijc_pi_step(&p, 1, NULL), 1.06, "BE e3");
    /* reset to I0 = 0.5: e=0 gives u = 0.5 */
    ijc_pi_reset(&p, (real_t)0.5);
    CHECK_CLOSE(ijc_pi_step(&p, 0, NULL), 0.5, "BE after reset(0.5)");

    /* Clamping, Tustin K=10, Ti=0.1, T=0.1, limits [-1, 1]: kp=1, ki=0.5.
     * e=1   : u = 1 + 0 + 0.5*(1+0)     = 1.5 -> 1  (HI), inc 0.5 > 0 dropped: I = 0
     * e=1   : u = 1 + 0 + 0.5*(1+1)     = 2   -> 1  (HI), I = 0
     * e=-0.2: u = -0.2 + 0 + 0.5*(0.8)  = 0.2       inside, I = 0.4
     * e=-0.2: u = -0.2 + 0.4 + 0.5*(-0.4) = 0.0     inside, I = 0.2 */
    ijc_pi_cfg_default(&c);
    c.K = 10; c.Ti = (real_t)0.1; c.T = (real_t)0.1; c.limit = true; c.u_min = -1; c.u_max = 1;
    CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi clamp init");
    u = ijc_pi_step(&p, 1, &f);
    CHECK(u == 1 && f == IJC_SAT_HI, "clamp e1 u=%g f=%u", (double)u, f);
    CHECK(p.st.I == 0, "clamp e1 I frozen");
    u = ijc_pi_step(&p, 1, &f);
    CHECK(u == 1 && f == IJC_SAT_HI && p.st.I == 0, "clamp e2");
    CHECK_CLOSE(ijc_pi_step(&p, (real_t)-0.2, &f), 0.2, "clamp e3");
    CHECK(f == 0u, "clamp e3 inside");
    CHECK_CLOSE(p.st.I, 0.4, "clamp e3 I");
    CHECK_CLOSE(ijc_pi_step(&p, (real_t)-0.2, &f) + 1.0, 1.0, "clamp e4 (u = 0)");
    CHECK_CLOSE(p.st.I, 0.2, "clamp e4 I");

    /* Back-calculation, backward Euler K=10, Ti=0.1, T=0.1, Tt=0.2: kp=1, ki=1, kt=0.5.
     * e=1 : u = 1 + 0 + 1     = 2    -> 1 (HI), I = 0 + 1 + 0.5*(1-2)      = 0.5
     * e=1 : u = 1 + 0.5 + 1   = 2.5  -> 1 (HI), I = 0.5 + 1 + 0.5*(1-2.5)  = 0.75
     * e=-1: u = -1 + 0.75 - 1 = -1.25 -> -1 (LO), I = 0.75 - 1 + 0.5*0.25 = -0.125
     * e=0 : u = 0 - 0.125 + 0 = -0.125, I = -0.125 */
    c.disc = IJC_DISC_BACKWARD_EULER; c.aw = IJC_AW_BACKCALC; c.Tt = (real_t)0.2;
    CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi backcalc init");
    CHECK_CLOSE(p.kt, 0.5, "kt = T/Tt");
    u = ijc_pi_step(&p, 1, &f);
    CHECK(u == 1 && f == IJC_SAT_HI, "bc e1");
    CHECK_CLOSE(p.st.I, 0.5, "bc e1 I");
    u = ijc_pi_step(&p, 1, &f);
    CHECK(u == 1 && f == IJC_SAT_HI, "bc e2");
    CHECK_CLOSE(p.st.I, 0.75, "bc e2 I");
    u = ijc_pi_step(&p, -1, &f);
    CHECK(u == -1 && f == IJC_SAT_LO, "bc e3 u=%g", (double)u);
    CHECK_CLOSE(p.st.I, -0.125, "bc e3 I");
    CHECK_CLOSE(ijc_pi_step(&p, 0, &f), -0.125, "bc e4");
    /* Tt = T (kt = 1): I = u_sat - kp e = 1 - 100 = -99 -> clamped into [-1, 1] */
    c.Tt = c.T;
    CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi backcalc Tt=T init");
    u = ijc_pi_step(&p, 100, &f);
    CHECK(u == 1 && p.st.I == -1, "bc integrator clamped: u=%g I=%g", (double)u,
          (double)p.st.I);

    /* no anti-windup: BE, ki = 1, e = 1 three times: output 1, I = 1, 2, 3 */
    c.aw = IJC_AW_NONE;
    CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi aw none init");
    (void)ijc_pi_step(&p, 1, NULL);
    (void)ijc_pi_step(&p, 1, NULL);
    u = ijc_pi_step(&p, 1, &f);
    CHECK(u == 1 && f == IJC_SAT_HI && p.st.I == 3, "aw none winds up: I=%g", (double)p.st.I);

    /* faults: NaN holds the previous output and the state */
    {
        ijc_pi_state_t before;
        c.aw = IJC_AW_CLAMP;
        CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi fault init");
        u = ijc_pi_step(&p, (real_t)0.25, NULL);
        before = p.st;
        CHECK(ijc_pi_step(&p, (real_t)NAN, &f) == u && f == IJC_SAT_FAULT, "pi NaN holds");
        CHECK(memcmp(&before, &p.st, sizeof before) == 0, "pi NaN keeps state");
        CHECK(ijc_pi_step(&p, (real_t)INFINITY, &f) == u && f == IJC_SAT_FAULT, "pi Inf holds");
        /* overflow: kp = 1e10, e huge -> kp e = inf: fault, held */
        c.K = (real_t)1e10; c.Ti = 1; c.limit = false;
        CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi overflow init");
        u = ijc_pi_step(&p, 1, NULL);
        before = p.st;
        CHECK(ijc_pi_step(&p, (real_t)(IJC_REAL_IS_FLOAT ? 1e30 : 1e300), &f) == u &&
              f == IJC_SAT_FAULT, "pi overflow holds, f=%u", f);
        CHECK(memcmp(&before, &p.st, sizeof before) == 0, "pi overflow keeps state");
    }
    /* reset clamps I0 into the limits and ignores non-finite I0 */
    ijc_pi_cfg_default(&c);
    c.limit = true; c.u_min = 1; c.u_max = 2;
    CHECK(ijc_pi_init(&p, &c) == IJC_OK, "pi [1,2] init");
    CHECK(p.st.I == 1, "init I clamped to u_min");
    ijc_pi_reset(&p, (real_t)NAN);
    CHECK(p.st.I >= 1 && p.st.I <= 2, "reset(NaN) inside limits");
    ijc_pi_reset(&p, 5);
    CHECK(p.st.I == 2 && p.st.u_prev == 2, "reset(5) clamped to u_max");
}

/* textbook unit-step response of wn^2/(s^2 + 2 zeta wn s + wn^2), 0 < zeta < 1 */
static void step2(double wn, double zeta, double t, double *x1, double *x2)
{
    double wd = wn * sqrt(1.0 - zeta * zeta);
    double ex = exp(-zeta * wn * t);
    *x1 = 1.0 - ex * (cos(wd * t) + zeta / sqrt(1.0 - zeta * zeta) * sin(wd * t));
    *x2 = wn / sqrt(1.0 - zeta * zeta) * ex * sin(wd * t);
}

static void test_svf_exact(void)
{
    ijc_svf_t f;
    ijc_svf_cfg_t c;
    real_t y[3];
    int k, d;

    ijc_svf_cfg_default(&c);
    CHECK(c.wn == 100 && c.zeta == (real_t)0.7 && c.T == (real_t)0.01 &&
          c.disc == IJC_SVF_TUSTIN && c.input == IJC_SVF_POSITION, "svf default cfg");

    /* Tustin, wn=10, zeta=0.5, T=0.1: h = T/2 = 0.05, k0 = 100, k1 = 10,
     * det = 1 + k1 h + k0 h^2 = 1.75, Bd = k0 T (h, 1)/det = (2/7, 40/7),
     * Dd = (Bd0/2, Bd1/2, k0 - (k0 Bd0 + k1 Bd1)/2) = (1/7, 20/7, 400/7).
     * Unit step from rest: y(0) = Dd = (1/7, 20/7, 400/7);
     * x(1) = Bd, Cd = [[6/7, 1/35], [-20/7, 4/7], ...]:
     * y0(1) = 6/7*2/7 + 1/35*40/7 + 1/7 = 27/49,
     * y1(1) = -20/7*2/7 + 4/7*40/7 + 20/7 = 260/49,
     * y2(1) = 100 (1 - 27/49) - 10 * 260/49 = -400/49. */
    c.wn = 10; c.zeta = (real_t)0.5; c.T = (real_t)0.1;
    CHECK(ijc_svf_init(&f, &c) == IJC_OK, "svf tustin init");
    CHECK(ijc_svf_step(&f, 1, y), "svf finite input returns true");
    CHECK_CLOSE(y[0], 1.0 / 7, "tustin y0(0)");
    CHECK_CLOSE(y[1], 20.0 / 7, "tustin y1(0)");
    CHECK_CLOSE(y[2], 400.0 / 7, "tustin y2(0)");
    (void)ijc_svf_step(&f, 1, y);
    CHECK_CLOSE(y[0], 27.0 / 49, "tustin y0(1)");
    CHECK_CLOSE(y[1], 260.0 / 49, "tustin y1(1)");
    CHECK_CLOSE(y[2], -400.0 / 49, "tustin y2(1)");

    /* ZOH, same filter: an exact discretization samples the step response.
     * y(k) = (s(kT), s'(kT), wn^2 (1 - s(kT)) - 2 zeta wn s'(kT)) with the textbook
     * s(t) = 1 - e^{-zeta wn t}(cos wd t + zeta/sqrt(1-zeta^2) sin wd t). */
    c.disc = IJC_SVF_ZOH;
    CHECK(ijc_svf_init(&f, &c) == IJC_OK, "svf zoh init");
    for (k = 0; k < 8; ++k) {
        double x1, x2;
        char what[64];
        step2(10.0, 0.5, 0.1 * k, &x1, &x2);
        (void)ijc_svf_step(&f, 1, y);
        sprintf(what, "zoh step y0(%d)", k);
        CHECK(close_to((double)y[0], x1, 20 * REL_TOL), "%s: %.17g vs %.17g", what,
              (double)y[0], x1);
        sprintf(what, "zoh step y1(%d)", k);
        CHECK(close_to((double)y[1] / 10.0, x2 / 10.0, 20 * REL_TOL), "%s: %.17g vs %.17g",
              what, (double)y[1], x2);
        sprintf(what, "zoh step y2(%d)", k);
        CHECK(close_to((double)y[2] / 100.0, (100.0 * (1.0 - x1) - 10.0 * x2) / 100.0,
                       20 * REL_TOL), "%s: %.17g", what, (double)y[2]);
    }

    /* steady state (both discretizations, several damping values incl. the
     * closed-form series branch at zeta = 1): reset at w0, constant input w0 gives
     * (w0, 0, 0) for ever, and the state does not move. */
    for (d = 0; d < 2; ++d) {
        const real_t zetas[5] = { (real_t)0.2, (real_t)0.7, 1, (real_t)1.000001, 3 };
        int z;
        for (z = 0; z < 5; ++z) {
            ijc_svf_cfg_default(&c);
            c.disc = d ? IJC_SVF_ZOH : IJC_SVF_TUSTIN;
            c.zeta = zetas[z];
            c.wn = 150; c.T = (real_t)0.01;
            CHECK(ijc_svf_init(&f, &c) == IJC_OK, "svf ss init");
            ijc_svf_reset(&f, (real_t)2.5);
            for (k = 0; k < 50; ++k) (void)ijc_svf_step(&f, (real_t)2.5, y);
            CHECK(fabs((double)y[0] - 2.5) <= 2.5 * 50 * REL_TOL &&
                  fabs((double)y[1]) <= 150 * 2.5 * 50 * REL_TOL &&
                  fabs((double)y[2]) <= 150 * 150 * 2.5 * 50 * REL_TOL,
                  "svf steady state d=%d zeta=%g: %g %g %g", d, (double)zetas[z],
                  (double)y[0], (double)y[1], (double)y[2]);
            /* ZOH steady state is x = (w0, 0) by construction */
            if (d) CHECK_CLOSE(f.xss[0], 1.0, "zoh xss0 = 1");
        }
    }

    /* non-finite input: replaced by the last finite input, returns false */
    ijc_svf_cfg_default(&c);
    CHECK(ijc_svf_init(&f, &c) == IJC_OK, "svf init");
    ijc_svf_reset(&f, 1);
    CHECK(!ijc_svf_step(&f, (real_t)NAN, y), "svf NaN returns false");
    CHECK(is_finite_r(y[0]) && is_finite_r(y[1]) && is_finite_r(y[2]), "svf NaN finite out");
    CHECK(fabs((double)y[0] - 1.0) < 1e-5 && f.st.w_prev == 1, "svf NaN holds the last input");
    {
        const real_t w[4] = { 1, (real_t)INFINITY, (real_t)-INFINITY, 1 };
        real_t yy[12];
        CHECK(ijc_svf_run(&f, w, yy, 4) == 2, "svf_run counts the replaced inputs");
        for (k = 0; k < 12; ++k) CHECK(is_finite_r(yy[k]), "svf_run finite out %d", k);
    }
    ijc_svf_reset(&f, (real_t)NAN);
    CHECK(f.st.x[0] == 0 && f.st.x[1] == 0 && f.st.w_prev == 0, "svf reset(NaN) = reset(0)");
}

/* ------------------------------------------------------------------------ */
/* 2. validation codes                                                       */
/* ------------------------------------------------------------------------ */
static void test_sat_validation(void)
{
    ijc_sat_cfg_t c;
    ijc_sat_t s;
    CHECK(ijc_sat_validate(NULL) == IJC_E_NULL, "sat NULL");
    ijc_sat_cfg_default(&c);
    CHECK(ijc_sat_init(NULL, &c, (real_t)0.01) == IJC_E_NULL, "sat init NULL s");
    CHECK(ijc_sat_init(&s, NULL, (real_t)0.01) == IJC_E_NULL, "sat init NULL cfg");
    CHECK(ijc_sat_init(&s, &c, 0) == IJC_E_T, "sat T=0");
    CHECK(ijc_sat_init(&s, &c, (real_t)-0.01) == IJC_E_T, "sat T<0");
    CHECK(ijc_sat_init(&s, &c, (real_t)NAN) == IJC_E_T, "sat T NaN");
    CHECK(ijc_sat_init(&s, &c, (real_t)INFINITY) == IJC_E_T, "sat T Inf");
    /* disabled: the limits are not validated */
    c.lo = (real_t)NAN; c.rate = -1;
    CHECK(ijc_sat_validate(&c) == IJC_OK, "disabled sat not validated");
    ijc_sat_cfg_default(&c);
    c.enabled = true;
    CHECK(ijc_sat_validate(&c) == IJC_OK, "enabled default ok");
    c.lo = 1; c.hi = 1;
    CHECK(ijc_sat_validate(&c) == IJC_E_SAT_LIMITS, "lo == hi");
    c.lo = 2; c.hi = 1;
    CHECK(ijc_sat_validate(&c) == IJC_E_SAT_LIMITS, "lo > hi");
    c.lo = (real_t)NAN; c.hi = 1;
    CHECK(ijc_sat_validate(&c) == IJC_E_SAT_LIMITS, "lo NaN");
    c.lo = -1; c.hi = (real_t)INFINITY;
    CHECK(ijc_sat_validate(&c) == IJC_E_SAT_LIMITS, "hi Inf");
    c.lo = (real_t)-INFINITY; c.hi = 1;
    CHECK(ijc_sat_validate(&c) == IJC_E_SAT_LIMITS, "lo -Inf");
    c.lo = -1; c.hi = 1; c.rate = (real_t)-0.5;
    CHECK(ijc_sat_validate(&c) == IJC_E_SAT_RATE, "rate < 0");
    c.rate = (real_t)NAN;
    CHECK(ijc_sat_validate(&c) == IJC_E_SAT_RATE, "rate NaN");
    c.rate = (real_t)INFINITY;
    CHECK(ijc_sat_validate(&c) == IJC_E_SAT_RATE, "rate Inf");
    CHECK(ijc_sat_init(&s, &c, (real_t)0.01) == IJC_E_SAT_RATE, "sat init forwards the code");
}

static void test_pi_validation(void)
{
    ijc_pi_cfg_t c;
    ijc_pi_t p;
    CHECK(ijc_pi_validate(NULL) == IJC_E_NULL, "pi NULL");
    ijc_pi_cfg_default(&c);
    CHECK(ijc_pi_init(NULL, &c) == IJC_E_NULL && ijc_pi_init(&p, NULL) == IJC_E_NULL,
          "pi init NULL");
    CHECK(ijc_pi_validate(&c) == IJC_OK, "pi default ok");
#define PI_BAD(stmt, code, what)                                   \
    do {                                                           \
        ijc_pi_cfg_default(&c);                                    \
        stmt;                                                      \
        CHECK(ijc_pi_validate(&c) == (code), "pi %s: got %d", what, \
              (int)ijc_pi_validate(&c));                           \
        CHECK(ijc_pi_init(&p, &c) == (code), "pi init %s", what);  \
    } while (0)
    PI_BAD(c.T = 0, IJC_E_T, "T=0");
    PI_BAD(c.T = (real_t)NAN, IJC_E_T, "T=NaN");
    PI_BAD(c.K = 0, IJC_E_PI_K, "K=0");
    PI_BAD(c.K = -1, IJC_E_PI_K, "K<0");
    PI_BAD(c.K = (real_t)NAN, IJC_E_PI_K, "K NaN");
    PI_BAD(c.K = (real_t)INFINITY, IJC_E_PI_K, "K Inf");
    PI_BAD(c.Ti = (real_t)-0.1, IJC_E_PI_TI, "Ti<0");
    PI_BAD(c.Ti = (real_t)NAN, IJC_E_PI_TI, "Ti NaN");
    PI_BAD(c.disc = (ijc_disc_t)2, IJC_E_PI_DISC, "disc=2");
    PI_BAD(c.aw = (ijc_aw_t)3, IJC_E_PI_AW, "aw=3");
    PI_BAD((c.aw = IJC_AW_BACKCALC, c.Tt = (real_t)0.005), IJC_E_PI_TT, "Tt < T");
    PI_BAD((c.aw = IJC_AW_BACKCALC, c.Tt = (real_t)NAN), IJC_E_PI_TT, "Tt NaN");
    PI_BAD((c.aw = IJC_AW_BACKCALC, c.Tt = (real_t)INFINITY), IJC_E_PI_TT, "Tt Inf");
    PI_BAD((c.aw = IJC_AW_BACKCALC, c.Tt = c.T), IJC_OK, "Tt == T ok");
    PI_BAD((c.aw = IJC_AW_CLAMP, c.Tt = (real_t)0.001), IJC_OK, "Tt ignored for clamp");
    PI_BAD((c.limit = true, c.u_min = 1, c.u_max = 1), IJC_E_PI_LIMITS, "u_min == u_max");
    PI_BAD((c.limit = true, c.u_min = 1, c.u_max = 0), IJC_E_PI_LIMITS, "u_min > u_max");
    PI_BAD((c.limit = true, c.u_min = (real_t)NAN), IJC_E_PI_LIMITS, "u_min NaN");
    PI_BAD((c.limit = true, c.u_max = (real_t)INFINITY), IJC_E_PI_LIMITS, "u_max Inf");
    PI_BAD((c.limit = false, c.u_min = 1, c.u_max = 0), IJC_OK, "limits ignored when off");
#undef PI_BAD
}

static void test_svf_validation(void)
{
    ijc_svf_cfg_t c;
    ijc_svf_t f;
    CHECK(ijc_svf_validate(NULL) == IJC_E_NULL, "svf NULL");
    ijc_svf_cfg_default(&c);
    CHECK(ijc_svf_init(NULL, &c) == IJC_E_NULL && ijc_svf_init(&f, NULL) == IJC_E_NULL,
          "svf init NULL");
    CHECK(ijc_svf_validate(&c) == IJC_OK, "svf default ok");
#define SVF_BAD(stmt, code, what)                                    \
    do {                                                             \
        ijc_svf_cfg_default(&c);                                     \
        stmt;                                                        \
        CHECK(ijc_svf_validate(&c) == (code), "svf %s: got %d", what, \
              (int)ijc_svf_validate(&c));                            \
        CHECK(ijc_svf_init(&f, &c) == (code), "svf init %s", what);  \
    } while (0)
    SVF_BAD(c.T = 0, IJC_E_T, "T=0");
    SVF_BAD(c.T = (real_t)-1, IJC_E_T, "T<0");
    SVF_BAD(c.wn = 0, IJC_E_SVF_WN, "wn=0");
    SVF_BAD(c.wn = (real_t)NAN, IJC_E_SVF_WN, "wn NaN");
    SVF_BAD(c.wn = (real_t)INFINITY, IJC_E_SVF_WN, "wn Inf");
    SVF_BAD(c.wn = (real_t)315, IJC_E_SVF_WN, "wn T > pi");   /* 3.15 > pi */
    SVF_BAD(c.wn = (real_t)314, IJC_OK, "wn T just below pi");
    SVF_BAD(c.zeta = 0, IJC_E_SVF_ZETA, "zeta=0");
    SVF_BAD(c.zeta = (real_t)-0.7, IJC_E_SVF_ZETA, "zeta<0");
    SVF_BAD(c.zeta = (real_t)NAN, IJC_E_SVF_ZETA, "zeta NaN");
    SVF_BAD(c.disc = (ijc_svf_disc_t)2, IJC_E_SVF_DISC, "disc=2");
    SVF_BAD(c.input = (ijc_svf_input_t)2, IJC_E_SVF_INPUT, "input=2");
#undef SVF_BAD
}

static void test_servo_validation(void)
{
    ijc_servo_cfg_t c;
    ijc_servo_t s;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    uint32_t st;
    memset(&in, 0, sizeof in);
    CHECK(ijc_servo_validate(NULL) == IJC_E_NULL, "servo NULL");
    ijc_servo_cfg_default(&c);
    CHECK(ijc_servo_validate(&c) == IJC_OK, "servo default ok");
    CHECK(ijc_servo_init(NULL, &c) == IJC_E_NULL, "servo init NULL s");
    CHECK(ijc_servo_init(&s, NULL) == IJC_E_NULL, "servo init NULL cfg");
#define SV_BAD(stmt, code, what)                                          \
    do {                                                                  \
        ijc_servo_cfg_default(&c);                                        \
        stmt;                                                             \
        CHECK(ijc_servo_validate(&c) == (code), "servo %s: got %d want %d", \
              what, (int)ijc_servo_validate(&c), (int)(code));            \
        CHECK(ijc_servo_init(&s, &c) == (code), "servo init %s", what);   \
    } while (0)
    SV_BAD(c.T = 0, IJC_E_T, "T=0");
    SV_BAD(c.T = (real_t)NAN, IJC_E_T, "T NaN");
    SV_BAD(c.scheme = (ijc_scheme_t)4, IJC_E_SCHEME, "scheme=4");
    SV_BAD(c.scheme = (ijc_scheme_t)0, IJC_E_SCHEME, "scheme=0");
    /* the validator's scheme mask has 32 bits: a shift by 33, 52 (= 1, 20 + 32: the bits of
     * scheme 1 and the adaptive scheme on a target that wraps the count) or 255 without the
     * scheme < 32 guard would be undefined (UBSan fails `make sanitize`) */
    SV_BAD(c.scheme = (ijc_scheme_t)33, IJC_E_SCHEME, "scheme=33");
    SV_BAD(c.scheme = (ijc_scheme_t)52, IJC_E_SCHEME, "scheme=52");
    SV_BAD(c.scheme = (ijc_scheme_t)255, IJC_E_SCHEME, "scheme=255");
    SV_BAD(c.k_tp = 0, IJC_E_K_TP, "k_tp=0");
    SV_BAD(c.k_tv = 0, IJC_E_K_TV, "k_tv=0 scheme2");
    SV_BAD((c.scheme = IJC_REG_PID, c.k_tv = (real_t)NAN), IJC_E_K_TV, "k_tv NaN pid");
    SV_BAD((c.scheme = IJC_SCHEME_1, c.k_tv = 0), IJC_OK, "k_tv unused scheme1");
    SV_BAD((c.scheme = IJC_SCHEME_3, c.k_ta = 0), IJC_E_K_TA, "k_ta=0 scheme3");
    SV_BAD((c.scheme = IJC_REG_PIDD2, c.k_ta = -1), IJC_E_K_TA, "k_ta<0 pidd2");
    SV_BAD(c.k_ta = 0, IJC_OK, "k_ta unused scheme2");
    SV_BAD(c.K_P = 0, IJC_E_K_P, "K_P=0");
    SV_BAD(c.K_P = (real_t)NAN, IJC_E_K_P, "K_P NaN");
    SV_BAD((c.scheme = IJC_SCHEME_1, c.T_P = 0), IJC_E_T_P, "T_P=0 scheme1");
    SV_BAD((c.scheme = IJC_REG_PI, c.T_P = (real_t)INFINITY), IJC_E_T_P, "T_P Inf pi");
    SV_BAD(c.T_P = 0, IJC_OK, "T_P unused scheme2");
    SV_BAD(c.K_V = 0, IJC_E_K_V, "K_V=0");
    SV_BAD((c.scheme = IJC_SCHEME_3, c.K_V = -2), IJC_E_K_V, "K_V<0 scheme3");
    SV_BAD(c.T_V = (real_t)-0.1, IJC_E_T_V, "T_V<0 scheme2");
    SV_BAD(c.T_V = 0, IJC_OK, "T_V = 0 ok (P velocity)");
    SV_BAD((c.scheme = IJC_SCHEME_3, c.K_A = 0), IJC_E_K_A, "K_A=0 scheme3");
    SV_BAD((c.scheme = IJC_SCHEME_3, c.T_A = -1), IJC_E_T_A, "T_A<0 scheme3");
    SV_BAD(c.disc = (ijc_disc_t)2, IJC_E_PI_DISC, "disc=2");
    SV_BAD(c.aw = (ijc_aw_t)3, IJC_E_PI_AW, "aw=3");
    SV_BAD((c.aw = IJC_AW_BACKCALC, c.Tt = (real_t)0.001), IJC_E_PI_TT, "Tt<T backcalc");
    SV_BAD((c.scheme = IJC_SCHEME_1, c.sat_v.enabled = true), IJC_E_SAT_V_UNUSED,
           "sat_v on scheme1");
    SV_BAD((c.scheme = IJC_REG_PID, c.sat_v.enabled = true), IJC_E_SAT_V_UNUSED,
           "sat_v on pid");
    SV_BAD((c.sat_v.enabled = true, c.sat_v.lo = 1, c.sat_v.hi = -1), IJC_E_SAT_V,
           "sat_v lo>hi");
    SV_BAD((c.sat_v.enabled = true, c.sat_v.rate = -1), IJC_E_SAT_V, "sat_v rate<0");
    SV_BAD(c.sat_a.enabled = true, IJC_E_SAT_A_UNUSED, "sat_a on scheme2");
    SV_BAD((c.scheme = IJC_SCHEME_3, c.sat_a.enabled = true, c.sat_a.hi = (real_t)NAN),
           IJC_E_SAT_A, "sat_a NaN");
    SV_BAD((c.sat_u.lo = 1, c.sat_u.hi = -1), IJC_E_SAT_U, "sat_u lo>hi");
    SV_BAD(c.sat_u.rate = (real_t)NAN, IJC_E_SAT_U, "sat_u rate NaN");
    SV_BAD((c.sat_u.enabled = false, c.sat_u.lo = 1, c.sat_u.hi = -1), IJC_OK,
           "sat_u off not validated");
    SV_BAD(c.svf.wn = 0, IJC_E_SVF_WN, "svf.wn=0");
    SV_BAD(c.svf.wn = 400, IJC_E_SVF_WN, "svf.wn*T > pi");
    SV_BAD((c.svf.T = 1000, c.svf.wn = 300), IJC_OK, "svf.T overwritten by T");
    SV_BAD(c.svf.zeta = 0, IJC_E_SVF_ZETA, "svf.zeta=0");
    SV_BAD(c.svf.disc = (ijc_svf_disc_t)2, IJC_E_SVF_DISC, "svf.disc");
    SV_BAD(c.svf.input = (ijc_svf_input_t)2, IJC_E_SVF_INPUT, "svf.input");
    SV_BAD(c.vel_source = (ijc_vel_source_t)2, IJC_E_VEL_SOURCE, "vel_source");
    SV_BAD(c.ff_mode = (ijc_ff_mode_t)2, IJC_E_FF_MODE, "ff_mode");
    SV_BAD((c.ff_mode = IJC_FF_DECENTRALIZED, c.ff_k_m = 0), IJC_E_FF_KM, "ff_k_m=0");
    SV_BAD((c.ff_mode = IJC_FF_NONE, c.ff_k_m = 0), IJC_OK, "ff_k_m unused");
    SV_BAD((c.scheme = IJC_SCHEME_1, c.ff_mode = IJC_FF_DECENTRALIZED, c.ff_T_m = -1),
           IJC_E_FF_TM, "ff_T_m<0 scheme1");
    SV_BAD((c.scheme = IJC_REG_PI, c.ff_mode = IJC_FF_DECENTRALIZED, c.ff_T_m = (real_t)NAN),
           IJC_E_FF_TM, "ff_T_m NaN pi");
    SV_BAD((c.ff_mode = IJC_FF_DECENTRALIZED, c.ff_T_m = -1), IJC_OK, "ff_T_m unused scheme2");
    SV_BAD(c.safe_mode = (ijc_safe_mode_t)3, IJC_E_SAFE_MODE, "safe_mode");
    SV_BAD((c.safe_mode = IJC_SAFE_VALUE, c.safe_value = 20), IJC_E_SAFE_VALUE,
           "safe_value outside sat_u");
    SV_BAD((c.safe_mode = IJC_SAFE_VALUE, c.safe_value = (real_t)NAN), IJC_E_SAFE_VALUE,
           "safe_value NaN");
    SV_BAD((c.safe_mode = IJC_SAFE_VALUE, c.safe_value = 10), IJC_OK, "safe_value == hi ok");
    SV_BAD((c.safe_mode = IJC_SAFE_ZERO, c.safe_value = (real_t)NAN), IJC_OK,
           "safe_value unused");
    SV_BAD(c.input_max = 0, IJC_E_INPUT_MAX, "input_max=0");
    SV_BAD(c.input_max = (real_t)INFINITY, IJC_E_INPUT_MAX, "input_max Inf");
#undef SV_BAD

    /* an unconfigured servo outputs 0 V with CONFIG | FAULT */
    ijc_servo_cfg_default(&c);
    c.K_P = -1;
    CHECK(ijc_servo_init(&s, &c) == IJC_E_K_P, "init bad");
    out.u = 5;
    st = ijc_servo_step(&s, &in, &out);
    CHECK(st == (IJC_ST_FAULT_CONFIG | IJC_ST_FAULT) && out.u == 0,
          "unconfigured servo: st=%#x u=%g", st, (double)out.u);
    ijc_servo_reset(&s, 0);
    st = ijc_servo_step(&s, &in, &out);
    CHECK(st == (IJC_ST_FAULT_CONFIG | IJC_ST_FAULT), "reset does not configure");
    st = ijc_servo_step(NULL, &in, &out);
    CHECK(st == (IJC_ST_FAULT_CONFIG | IJC_ST_FAULT) && out.u == 0, "NULL servo");
    ijc_servo_cfg_default(&c);
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init ok");
    st = ijc_servo_step(&s, NULL, &out);
    CHECK(st == (IJC_ST_FAULT_CONFIG | IJC_ST_FAULT), "NULL input");
    st = ijc_servo_step(&s, &in, NULL);
    CHECK(st == 0u, "out may be NULL: st=%#x", st);
}

/* ------------------------------------------------------------------------ */
/* 3. randomized robustness                                                  */
/* ------------------------------------------------------------------------ */
static unsigned long long rng_state = 0x9E3779B97F4A7C15ull;
static unsigned long long xorshift64(void)
{
    unsigned long long x = rng_state;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    rng_state = x;
    return x;
}
static double urand(void) { return (double)(xorshift64() >> 11) * (1.0 / 9007199254740992.0); }
static double uniform(double a, double b) { return a + (b - a) * urand(); }
static double loguniform(double a, double b) { return a * pow(b / a, urand()); }
static int irand(int n) { return (int)(xorshift64() % (unsigned long long)n); }

static real_t good_value(real_t input_max)
{
    switch (irand(8)) {
    case 0: return 0;
    case 1: return (real_t)(DENORM * (irand(2) ? 1 : -1));
    case 2: return (real_t)uniform(-1e-3, 1e-3);
    case 3: return input_max * (irand(2) ? 1 : -1);           /* exactly at the bound: ok */
    case 4: return (real_t)uniform(-(double)input_max, (double)input_max);
    default: return (real_t)uniform(-2.0, 2.0);
    }
}

static real_t next_up(real_t x)
{
#if IJC_REAL_IS_FLOAT
    return nextafterf(x, INFINITY);
#else
    return nextafter(x, INFINITY);
#endif
}

static real_t bad_value(real_t input_max)
{
    switch (irand(7)) {
    case 0: return (real_t)NAN;
    case 1: return (real_t)INFINITY;
    case 2: return (real_t)-INFINITY;
    case 3: return (real_t)HUGE_IN;
    case 4: return (real_t)VERY_HUGE_NEG;
    case 5: return (real_t)(2.0 * (double)input_max) * (irand(2) ? 1 : -1);
    default: return next_up(input_max) * (irand(2) ? 1 : -1);  /* just above */
    }
}

static int state_finite(const ijc_servo_state_t *st)
{
    return is_finite_r(st->pi.I) && is_finite_r(st->pi.e_prev) &&
           is_finite_r(st->sat_v.y_prev) && is_finite_r(st->sat_a.y_prev) &&
           is_finite_r(st->sat_u.y_prev) && is_finite_r(st->svf.x[0]) &&
           is_finite_r(st->svf.x[1]) && is_finite_r(st->u_last) && is_finite_r(st->pos_last);
}

static void random_config(ijc_servo_cfg_t *c, int scheme, int ff, int tach, int aw, int disc)
{
    ijc_servo_cfg_default(c);
    c->scheme = (ijc_scheme_t)scheme;
    c->ff_mode = ff ? IJC_FF_DECENTRALIZED : IJC_FF_NONE;
    c->vel_source = tach ? IJC_VEL_TACH : IJC_VEL_SVF;
    c->aw = (ijc_aw_t)aw;
    c->disc = disc ? IJC_DISC_BACKWARD_EULER : IJC_DISC_TUSTIN;
    c->T = (real_t)loguniform(1e-3, 2e-2);
    c->k_tp = (real_t)loguniform(0.5, 2.0);
    c->k_tv = (real_t)loguniform(0.5, 2.0);
    c->k_ta = (real_t)loguniform(0.01, 1.0);
    c->K_P = (real_t)loguniform(0.5, 200.0);
    c->T_P = (real_t)loguniform(0.01, 2.0);
    c->K_V = (real_t)loguniform(0.1, 50.0);
    c->T_V = irand(4) ? (real_t)loguniform(0.005, 1.0) : 0;
    c->K_A = (real_t)loguniform(0.001, 1.0);
    c->T_A = irand(4) ? (real_t)loguniform(0.005, 1.0) : 0;
    c->Tt = c->T * (real_t)loguniform(1.0, 50.0);
    c->svf.wn = (real_t)(loguniform(0.05, 3.0) / (double)c->T);
    c->svf.zeta = irand(5) ? (real_t)uniform(0.3, 2.0) : 1;
    c->svf.disc = irand(2) ? IJC_SVF_ZOH : IJC_SVF_TUSTIN;
    c->svf.input = irand(4) ? IJC_SVF_POSITION : IJC_SVF_VELOCITY;
    c->sat_u.enabled = irand(5) != 0;
    c->sat_u.lo = (real_t)-loguniform(0.5, 24.0);
    c->sat_u.hi = (real_t)loguniform(0.5, 24.0);
    c->sat_u.rate = irand(3) ? 0 : (real_t)loguniform(10.0, 1e4);
    if (scheme == IJC_SCHEME_2 || scheme == IJC_SCHEME_3) {
        c->sat_v.enabled = irand(2) != 0;
        c->sat_v.lo = (real_t)-loguniform(1.0, 100.0);
        c->sat_v.hi = (real_t)loguniform(1.0, 100.0);
        c->sat_v.rate = irand(2) ? 0 : (real_t)loguniform(10.0, 1e4);
    }
    if (scheme == IJC_SCHEME_3) {
        c->sat_a.enabled = irand(2) != 0;
        c->sat_a.lo = (real_t)-loguniform(10.0, 1e4);
        c->sat_a.hi = (real_t)loguniform(10.0, 1e4);
        c->sat_a.rate = irand(2) ? 0 : (real_t)loguniform(1e3, 1e6);
    }
    c->ff_k_m = (real_t)loguniform(0.1, 10.0);
    c->ff_T_m = (real_t)loguniform(0.01, 1.0);
    c->safe_mode = (ijc_safe_mode_t)irand(3);
    c->safe_value = c->sat_u.enabled ? (real_t)uniform((double)c->sat_u.lo, (double)c->sat_u.hi)
                                     : (real_t)uniform(-5.0, 5.0);
    c->input_max = irand(2) ? (real_t)1e6 : (real_t)1e3;
}

static void random_input(ijc_servo_in_t *in, real_t input_max, int bad)
{
    real_t *v = (real_t *)in;   /* the struct is an array of IJC_SERVO_IN_N real_t */
    int i;
    for (i = 0; i < IJC_SERVO_IN_N; ++i) v[i] = good_value(input_max);
    /* mostly modest signals, occasionally full-range ones */
    if (irand(4)) for (i = 0; i < IJC_SERVO_IN_N; ++i) v[i] = v[i] / input_max * 3;
    if (bad) v[irand(IJC_SERVO_IN_N)] = bad_value(input_max);
}

/* a column the servo reads is non-finite or beyond input_max: the 7 main
 * columns always, the first n_bus bus entries (adaptive models 1 and 3) */
static int input_bad(const ijc_servo_in_t *in, real_t input_max, unsigned n_bus)
{
    const real_t *v = (const real_t *)in;
    unsigned i;
    for (i = 0; i < 7u; ++i)
        if (!is_finite_r(v[i]) || fabs((double)v[i]) > (double)input_max) return 1;
    for (i = 0; i < n_bus; ++i)
        if (!is_finite_r(in->bus_pos[i]) || fabs((double)in->bus_pos[i]) > (double)input_max ||
            !is_finite_r(in->bus_vel[i]) || fabs((double)in->bus_vel[i]) > (double)input_max)
            return 1;
    return 0;
}

static long robust_steps = 0;

/* diagnostics for a failing random case (printed only on failure) */
static void dump_case(const ijc_servo_cfg_t *c, const ijc_servo_in_t *in,
                      const ijc_servo_state_t *st, const ijc_servo_out_t *out)
{
    const real_t *v = (const real_t *)in;
    int i;
    printf("  cfg: scheme %d T %.9g k_tp %.9g k_tv %.9g k_ta %.9g K_P %.9g T_P %.9g K_V %.9g "
           "T_V %.9g K_A %.9g T_A %.9g disc %d aw %d Tt %.9g ff %d vel_source %d\n",
           (int)c->scheme, (double)c->T, (double)c->k_tp, (double)c->k_tv, (double)c->k_ta,
           (double)c->K_P, (double)c->T_P, (double)c->K_V, (double)c->T_V, (double)c->K_A,
           (double)c->T_A, (int)c->disc, (int)c->aw, (double)c->Tt, (int)c->ff_mode,
           (int)c->vel_source);
    printf("  svf wn %.9g zeta %.9g disc %d input %d; sat_u %d [%.9g, %.9g] rate %.9g; "
           "input_max %.9g\n", (double)c->svf.wn, (double)c->svf.zeta, (int)c->svf.disc,
           (int)c->svf.input, (int)c->sat_u.enabled, (double)c->sat_u.lo,
           (double)c->sat_u.hi, (double)c->sat_u.rate, (double)c->input_max);
    printf("  in:");
    for (i = 0; i < IJC_SERVO_IN_N; ++i) printf(" %.9g", (double)v[i]);
    printf("\n  state before: I %.9g e_prev %.9g u_last %.9g svf %.9g %.9g\n",
           (double)st->pi.I, (double)st->pi.e_prev, (double)st->u_last,
           (double)st->svf.x[0], (double)st->svf.x[1]);
    printf("  out u %.9g\n", (double)out->u);
}

static void run_one_config(const ijc_servo_cfg_t *c, int nsteps)
{
    ijc_servo_t s;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    ijc_servo_state_t before;
    real_t u_last = 0, sat_prev;
    double dmax = (double)c->sat_u.rate * (double)c->T;
    int k, latched = 0;
    long fails0 = n_fail;

    CHECK(ijc_servo_init(&s, c) == IJC_OK, "random config invalid: scheme %d",
          (int)c->scheme);
    if (!s.ok) return;
    sat_prev = s.st.sat_u.y_prev;
    for (k = 0; k < nsteps && n_fail - fails0 < 5; ++k) {
        int bad = irand(40) == 0;
        uint32_t st;
        real_t safe;
        const real_t *o = (const real_t *)&out;
        int i, fin = 1;
        random_input(&in, c->input_max, bad);
        bad = input_bad(&in, c->input_max, s.p.n_bus);
        safe = c->safe_mode == IJC_SAFE_HOLD ? u_last
             : c->safe_mode == IJC_SAFE_VALUE ? c->safe_value : 0;
        before = s.st;
        st = ijc_servo_step(&s, &in, &out);
        ++robust_steps;
        for (i = 0; i < IJC_SERVO_OUT_N; ++i) fin = fin && is_finite_r(o[i]);
        CHECK(fin, "non-finite output, scheme %d step %d", (int)c->scheme, k);
        CHECK(state_finite(&s.st), "non-finite state, scheme %d step %d", (int)c->scheme, k);
        if (c->sat_u.enabled)
            CHECK(out.u >= c->sat_u.lo && out.u <= c->sat_u.hi,
                  "u=%g outside sat_u [%g, %g]", (double)out.u, (double)c->sat_u.lo,
                  (double)c->sat_u.hi);
        if (latched) {
            CHECK((st & IJC_ST_FAULT) && (s.st.fault & IJC_ST_FAULT_INPUT),
                  "fault must stay latched, st=%#x", st);
            CHECK(out.u == safe, "latched: u=%g safe=%g", (double)out.u, (double)safe);
            /* reset clears the latch; next good sample is accepted.  (Only reset at an
             * in-range position: ijc_servo_reset accepts any finite pos0, e.g. -3e38,
             * and the SVF then overflows on the next sample -- reported.) */
            ijc_servo_reset(&s, fabs((double)in.pos) <= (double)c->input_max ? in.pos : 0);
            CHECK(s.st.fault == 0u, "reset clears the latch");
            sat_prev = s.st.sat_u.y_prev;
            u_last = 0;
            latched = 0;
            continue;
        }
        if (bad) {
            CHECK((st & IJC_ST_FAULT) && (st & IJC_ST_FAULT_INPUT) &&
                  !(st & IJC_ST_FAULT_NUMERIC),
                  "bad input must fault (st=%#x) scheme %d", st, (int)c->scheme);
            CHECK(out.u == safe, "fault output u=%g, safe %g (mode %d)", (double)out.u,
                  (double)safe, (int)c->safe_mode);
            CHECK(out.u_unsat == safe && out.vel_est == 0 && out.acc_est == 0,
                  "fault outputs are the safe ones");
            latched = 1;
        } else {
            if (st & IJC_ST_FAULT_ANY) dump_case(c, &in, &before, &out);
            CHECK((st & IJC_ST_FAULT_ANY) == 0u,
                  "good input must not fault: st=%#x scheme %d ff %d aw %d step %d", st,
                  (int)c->scheme, (int)c->ff_mode, (int)c->aw, k);
            if (c->sat_u.enabled && dmax > 0) {
                double du = fabs((double)out.u - (double)sat_prev);
                CHECK(du <= dmax * (1 + 4 * REL_TOL) + 4 * REL_TOL * fabs((double)out.u),
                      "sat_u rate: |du|=%g > %g", du, dmax);
            }
            if (!(st & IJC_ST_FAULT_ANY)) {
                u_last = out.u;
                sat_prev = out.u;
            }
        }
    }
}

static void test_robustness(void)
{
    const int schemes[6] = { IJC_SCHEME_1, IJC_SCHEME_2, IJC_SCHEME_3,
                             IJC_REG_PI, IJC_REG_PID, IJC_REG_PIDD2 };
    int si, ff, tach, aw, disc, rep;
    ijc_servo_cfg_t c;
    for (rep = 0; rep < 2; ++rep)
        for (si = 0; si < 6; ++si)
            for (ff = 0; ff < 2; ++ff)
                for (tach = 0; tach < 2; ++tach)
                    for (aw = 0; aw < 3; ++aw)
                        for (disc = 0; disc < 2; ++disc) {
                            random_config(&c, schemes[si], ff, tach, aw, disc);
                            run_one_config(&c, 700);
                        }
}

/* a numeric fault (overflowing intermediate with in-range inputs) latches
 * FAULT_NUMERIC, discards the sample, and is cleared by reset like an input fault */
static void test_numeric_fault(void)
{
    ijc_servo_cfg_t c;
    ijc_servo_t s;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    uint32_t st;
    ijc_servo_state_t before;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_1;
    c.K_P = (real_t)(IJC_REAL_IS_FLOAT ? 1e30 : 1e300);   /* largest accepted scale */
    c.input_max = (real_t)1e12;
    c.safe_mode = IJC_SAFE_VALUE;
    c.safe_value = (real_t)-1.5;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "numeric-fault config valid");
    memset(&in, 0, sizeof in);
    st = ijc_servo_step(&s, &in, &out);
    CHECK(st == 0u && out.u == 0, "zero input ok");
    in.pos_d = (real_t)1e11;                    /* K_P * 1e11 overflows */
    before = s.st;
    st = ijc_servo_step(&s, &in, &out);
    CHECK((st & IJC_ST_FAULT) && (st & IJC_ST_FAULT_NUMERIC) && !(st & IJC_ST_FAULT_INPUT),
          "overflow -> FAULT_NUMERIC, st=%#x", st);
    CHECK(out.u == (real_t)-1.5 && is_finite_r(out.u_unsat), "numeric fault: safe value out");
    CHECK(state_finite(&s.st) && s.st.pi.I == before.pi.I, "numeric fault: sample discarded");
    in.pos_d = 0;
    st = ijc_servo_step(&s, &in, &out);
    CHECK((st & IJC_ST_FAULT_NUMERIC) && out.u == (real_t)-1.5, "numeric fault latched");
    ijc_servo_reset(&s, 0);
    CHECK(s.st.fault == 0u, "reset clears a numeric fault: %#x", s.st.fault);
    st = ijc_servo_step(&s, &in, &out);
    CHECK(st == 0u && out.u == 0, "after reset: ok, st=%#x", st);
}

/* 4. batch step == one by one (identical bits, with good and bad inputs) */
static void test_batch(void)
{
    enum { N = 12, STEPS = 400 };
    static ijc_servo_t a[N], b[N];
    ijc_servo_cfg_t c;
    ijc_servo_in_t in[N];
    ijc_servo_out_t oa[N], ob[N];
    uint32_t sa[N], sb[N];
    const int schemes[6] = { IJC_SCHEME_1, IJC_SCHEME_2, IJC_SCHEME_3,
                             IJC_REG_PI, IJC_REG_PID, IJC_REG_PIDD2 };
    real_t pos0[N];
    int i, k, same = 1;
    for (i = 0; i < N; ++i) {
        random_config(&c, schemes[i % 6], i % 2, (i / 2) % 2, i % 3, (i / 3) % 2);
        CHECK(ijc_servo_init(&a[i], &c) == IJC_OK && ijc_servo_init(&b[i], &c) == IJC_OK,
              "batch init %d", i);
        pos0[i] = (real_t)uniform(-1, 1);
    }
    ijc_servo_reset_batch(b, N, pos0);
    for (i = 0; i < N; ++i) ijc_servo_reset(&a[i], pos0[i]);
    for (k = 0; k < STEPS; ++k) {
        for (i = 0; i < N; ++i) random_input(&in[i], a[i].p.input_max, irand(100) == 0);
        if (k % 97 == 96) {           /* periodic reset clears latched faults */
            ijc_servo_reset_batch(b, N, NULL);
            for (i = 0; i < N; ++i) ijc_servo_reset(&a[i], 0);
        }
        for (i = 0; i < N; ++i) sa[i] = ijc_servo_step(&a[i], &in[i], &oa[i]);
        ijc_servo_step_batch(b, N, in, ob, sb);
        same = same && memcmp(oa, ob, sizeof oa) == 0 && memcmp(sa, sb, sizeof sa) == 0;
        for (i = 0; i < N; ++i)
            same = same && memcmp(&a[i].st, &b[i].st, sizeof a[i].st) == 0;
    }
    CHECK(same, "step_batch differs from one-by-one stepping");
    /* NULL out / status are allowed */
    ijc_servo_step_batch(b, N, in, NULL, NULL);
    ijc_servo_step_batch(b, N, in, ob, NULL);
    ijc_servo_step_batch(NULL, N, in, ob, sb);
    CHECK(1, "batch NULL arguments do not crash");
}

/* ------------------------------------------------------------------------ */
/* 5. derived-coefficient validation, transactional adaptive step, trace     */
/* ------------------------------------------------------------------------ */
static int servo_runs_benign(ijc_servo_t *s)
{
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    int k, ok = 1;
    memset(&in, 0, sizeof in);
    ijc_servo_reset(s, 0);
    for (k = 0; k < 300; ++k) {
        uint32_t st;
        if (k == 20) in.pos_d = (real_t)1e-3;   /* a small step */
        if (k == 120) in.pos_d = (real_t)1.0;   /* a unit step */
        if (k == 200) { in.vel_d = (real_t)1.0; in.acc_d = (real_t)1.0; in.v_ff = (real_t)1.0; }
        st = ijc_servo_step(s, &in, &out);
        if ((st & IJC_ST_FAULT_ANY) || !is_finite_r(out.u)) { ok = 0; break; }
    }
    return ok;
}

static void test_derived_validation(void)
{
    ijc_svf_cfg_t f;
    ijc_svf_t svf;
    ijc_servo_cfg_t c;
    static ijc_servo_t s;
    static ijc_adapt_t ad;
    int i, n_ok = 0, n_bad = 0;
    real_t y[3];
    /* issue 11 reproducers: ZOH with a large zeta wn T */
    ijc_svf_cfg_default(&f);
    f.wn = 100; f.zeta = 100; f.T = (real_t)0.01; f.disc = IJC_SVF_ZOH;
    CHECK(ijc_svf_init(&svf, &f) == IJC_OK, "ZOH wn=100 zeta=100 computed in closed form");
    for (i = 0; i < 50; ++i) {
        CHECK(ijc_svf_step(&svf, 1, y) && is_finite_r(y[0]) && is_finite_r(y[1]) &&
              is_finite_r(y[2]), "ZOH wn=100 zeta=100 steps finite (sample %d)", i);
    }
    {   /* exp(A T)[0][0] = e^{mu T} (cosh(r T) - mu sinh(r T) / r), in double */
        double mu = -100.0 * 100.0, r = 100.0 * sqrt(100.0 * 100.0 - 1.0);
        CHECK_CLOSE(svf.Ad[0][0], exp(mu * 0.01) * (cosh(r * 0.01) - mu * sinh(r * 0.01) / r),
                    "overdamped ZOH Ad00");
    }
    f.zeta = (real_t)(IJC_REAL_IS_FLOAT ? 1e37 : 1e306);
    CHECK(ijc_svf_validate(&f) == IJC_E_SVF_ZETA, "ZOH zeta wn overflow rejected");
    f.disc = IJC_SVF_TUSTIN;
    CHECK(ijc_svf_validate(&f) == IJC_E_SVF_ZETA, "Tustin 2 zeta wn overflow rejected");
    ijc_servo_cfg_default(&c);
    c.svf.wn = 300; c.svf.zeta = 30; c.svf.disc = IJC_SVF_ZOH;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK && servo_runs_benign(&s), "servo ZOH wn=300 zeta=30 steps");
    /* whatever validates must step: random raw configs */
    for (i = 0; i < 4000; ++i) {
        static const ijc_scheme_t sc[7] = { IJC_SCHEME_1, IJC_SCHEME_2, IJC_SCHEME_3, IJC_REG_PI,
                                            IJC_REG_PID, IJC_REG_PIDD2, IJC_SCHEME_ADAPTIVE };
        /* mostly moderate, sometimes extreme magnitudes */
        double ext = irand(4) == 0 ? (IJC_REAL_IS_FLOAT ? 1e30 : 1e200) : 1e6;
        double lo = 1.0 / ext, hi = ext;
        ijc_servo_cfg_default(&c);
        c.scheme = sc[irand(7)];
        c.T = (real_t)loguniform(1e-6, 1);
        c.k_tp = (real_t)loguniform(lo, hi); c.k_tv = (real_t)loguniform(lo, hi);
        c.k_ta = (real_t)loguniform(lo, hi);
        c.K_P = (real_t)loguniform(lo, hi); c.T_P = (real_t)loguniform(lo, hi);
        c.K_V = (real_t)loguniform(lo, hi); c.T_V = (real_t)loguniform(lo, hi);
        c.K_A = (real_t)loguniform(lo, hi); c.T_A = (real_t)loguniform(lo, hi);
        c.svf.wn = (real_t)(loguniform(1e-3, 3.1) / c.T);
        c.svf.zeta = (real_t)loguniform(1e-6, hi);
        c.svf.disc = irand(2) ? IJC_SVF_ZOH : IJC_SVF_TUSTIN;
        c.svf.input = irand(3) == 0 ? IJC_SVF_VELOCITY : IJC_SVF_POSITION;
        c.vel_source = irand(2) ? IJC_VEL_TACH : IJC_VEL_SVF;
        c.disc = irand(2) ? IJC_DISC_TUSTIN : IJC_DISC_BACKWARD_EULER;
        c.aw = (ijc_aw_t)irand(3);
        c.Tt = c.T * (real_t)loguniform(1, 1e6);
        c.sat_u.enabled = irand(3) != 0;
        c.ff_mode = irand(2) ? IJC_FF_DECENTRALIZED : IJC_FF_NONE;
        c.ff_k_m = (real_t)loguniform(lo, hi); c.ff_T_m = (real_t)loguniform(lo, hi);
        c.adaptive.model = (ijc_ad_model_t)(1 + irand(3));
        c.adaptive.n_joints = 3u; c.adaptive.joint = 1u;
        c.adaptive.J = (real_t)loguniform(lo, hi); c.adaptive.K_t = (real_t)loguniform(lo, hi);
        c.adaptive.rls.sigma = (real_t)loguniform(1e-3, hi);
        c.adaptive.rls.bound = (ijc_rls_bound_t)irand(3);
        c.adaptive.rls.trace_max = (real_t)loguniform(1, hi);
        c.adaptive.rls.reset_sigma = (real_t)loguniform(1e-3, 1e3);
        ijc_servo_attach_adaptive(&s, &ad);
        if (ijc_servo_init(&s, &c) != IJC_OK) { ++n_bad; continue; }
        ++n_ok;
        CHECK(servo_runs_benign(&s), "config %d (scheme %d) validates but faults on benign input", i,
              (int)c.scheme);
    }
    CHECK(n_ok > 300 && n_bad > 300, "random configs: %d accepted, %d rejected", n_ok, n_bad);
}

/* an adaptive servo whose step faults numerically leaves its estimator (theta,
 * F, counters) and histories bit-identical */
static void test_adaptive_transactional(void)
{
    ijc_servo_cfg_t c;
    static ijc_servo_t s;
    static ijc_adapt_t ad, before_ad;
    ijc_servo_state_t before_st;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    uint32_t st = 0;
    int k, m;
    for (m = 1; m <= 3; ++m) {
        ijc_servo_cfg_default(&c);
        c.scheme = IJC_SCHEME_ADAPTIVE;
        c.K_P = 5;
        c.input_max = (real_t)(IJC_REAL_IS_FLOAT ? 3e38 : 1e308);
        c.adaptive.model = (ijc_ad_model_t)m;
        c.adaptive.n_joints = 3u;
        c.adaptive.joint = 0u;
        ijc_servo_attach_adaptive(&s, &ad);
        CHECK(ijc_servo_init(&s, &c) == IJC_OK, "adaptive model %d init", m);
        memset(&in, 0, sizeof in);
        for (k = 0; k < 40; ++k) {            /* excite the estimator */
            in.pos_d = (real_t)(0.1 * sin(0.3 * k));
            in.pos = (real_t)(0.09 * sin(0.3 * k - 0.2));
            in.bus_pos[1] = (real_t)(0.05 * k); in.bus_vel[2] = (real_t)(0.01 * k);
            st = ijc_servo_step(&s, &in, &out);
        }
        CHECK(!(st & IJC_ST_FAULT_ANY) && ad.rls.st.n_updates > 0u, "model %d runs: %#x", m, st);
        before_ad = ad;
        before_st = s.st;
        /* finite in-range inputs whose position error overflows: a non-finite
         * intermediate after the estimator has decided its update */
        in.pos_d = (real_t)(IJC_REAL_IS_FLOAT ? 2.9e38 : 0.9e308);
        in.pos = -in.pos_d;
        st = ijc_servo_step(&s, &in, &out);
        CHECK((st & IJC_ST_FAULT_NUMERIC) && !(st & IJC_ST_FAULT_INPUT), "model %d: numeric fault %#x", m, st);
        CHECK(memcmp(&before_ad.rls.st, &ad.rls.st, sizeof ad.rls.st) == 0,
              "model %d: faulting step left theta, F, counters untouched", m);
        CHECK(memcmp(&before_ad.st, &ad.st, sizeof ad.st) == 0, "model %d: histories untouched", m);
        CHECK(memcmp(&before_st.svf, &s.st.svf, sizeof s.st.svf) == 0 &&
              before_st.u_last == s.st.u_last, "model %d: servo state untouched", m);
    }
}

/* covariance trace: NONE rejects an overflowing n sigma; SCALE keeps trace <= trace_max exactly */
static void test_rls_trace(void)
{
    ijc_rls_cfg_t c;
    static ijc_rls_t r;
    real_t phi[IJC_RLS_MAX];
    int k, i, fact;
    ijc_rls_cfg_default(&c);
    CHECK(c.fact == (IJC_REAL_IS_FLOAT ? IJC_RLS_FACT_UD : IJC_RLS_FACT_FULL), "default factorisation");
    c.fact = (ijc_rls_fact_t)2;
    CHECK(ijc_rls_validate(&c) == IJC_E_RLS_FACT, "unknown factorisation accepted");
    c.n = 11u;
    c.bound = IJC_RLS_BOUND_NONE;
    c.fact = IJC_RLS_FACT_FULL;
    c.sigma = (real_t)(IJC_REAL_IS_FLOAT ? 1e38 : 1e308);
    CHECK(ijc_rls_validate(&c) == IJC_E_RLS_SIGMA, "bound none: n sigma overflow rejected");
    c.sigma = 100;
    CHECK(ijc_rls_validate(&c) == IJC_OK, "bound none: normal sigma ok");
    c.bound = IJC_RLS_BOUND_SCALE;
    c.lambda = (real_t)0.9;
    c.trace_max = (real_t)1234.567;
    c.b0_index = -1;
    for (fact = 0; fact < 2; ++fact) {
        int over = 0, scaled = 0, notpd = 0;
        c.fact = (ijc_rls_fact_t)fact;
        CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "scale init");
        for (k = 0; k < 3000; ++k) {
            uint32_t f;
            for (i = 0; i < 11; ++i) phi[i] = (real_t)(k % 50 < 40 ? 1e-3 * uniform(-1, 1) : uniform(-1, 1));
            f = ijc_rls_update(&r, phi, (real_t)uniform(-1, 1), NULL);
            if (f & IJC_RLS_COV_RESET) ++scaled;
            if (f & IJC_RLS_NOT_PD) ++notpd;
            if (ijc_rls_trace(&r) > c.trace_max) ++over;
            if (fact == IJC_RLS_FACT_UD)
                for (i = 0; i < 11; ++i) if (!(r.st.F[i * 11 + i] > 0)) ++over;  /* D > 0 */
        }
        CHECK(scaled > 0 && over == 0, "fact %d scale bound: %d scalings, %d traces above trace_max",
              fact, scaled, over);
        CHECK(fact == IJC_RLS_FACT_FULL || notpd == 0, "UD: %d PD failures", notpd);
    }
}

/* The U-D factors reproduce the full update over random well-conditioned
 * regressors: in double theta and the covariance to 1e-9 (relative to the
 * largest entry); in float theta to 1e-3 only: the two float covariances
 * differ by up to 0.5 % of the largest entry after these 200 updates
 * (measured), so which one is closer to the exact update is decided against a
 * double reference in tests/test_rls_ud.py. */
static void test_rls_ud_matches_full(void)
{
    ijc_rls_cfg_t c;
    static ijc_rls_t a, b;
    real_t phi[IJC_RLS_MAX], Fa[IJC_RLS_MAX * IJC_RLS_MAX], Fb[IJC_RLS_MAX * IJC_RLS_MAX];
    double tol = IJC_REAL_IS_FLOAT ? 1e-3 : 1e-9, worst = 0, fmax = 0;
    int k, i;
    ijc_rls_cfg_default(&c);
    c.n = 5u;
    c.b0_index = -1;
    c.fact = IJC_RLS_FACT_FULL;
    CHECK(ijc_rls_init(&a, &c, NULL) == IJC_OK, "full init");
    c.fact = IJC_RLS_FACT_UD;
    CHECK(ijc_rls_init(&b, &c, NULL) == IJC_OK, "ud init");
    for (k = 0; k < 200; ++k) {
        real_t y = 0;
        for (i = 0; i < 5; ++i) { phi[i] = (real_t)uniform(-1, 1); y += (real_t)(i + 1) * phi[i]; }
        (void)ijc_rls_update(&a, phi, y, NULL);
        (void)ijc_rls_update(&b, phi, y, NULL);
        for (i = 0; i < 5; ++i) {
            double d = fabs((double)a.st.theta[i] - (double)b.st.theta[i]);
            if (d > worst) worst = d;
        }
    }
    ijc_rls_covariance(&a, Fa);
    ijc_rls_covariance(&b, Fb);
    for (i = 0; i < 25; ++i) if (fabs((double)Fa[i]) > fmax) fmax = fabs((double)Fa[i]);
    for (i = 0; i < 25 && !IJC_REAL_IS_FLOAT; ++i) {
        double d = fabs((double)Fa[i] - (double)Fb[i]) / fmax;
        CHECK(d <= tol, "UD covariance entry %d differs by %g relative", i, d);
    }
    CHECK(worst <= tol * 5.0, "UD theta differs by %g", worst);
    CHECK(a.st.n_resets == 0u && b.st.n_resets == 0u, "no resets on a well-conditioned run");
}

/* Fuzz finding (servo target): scheme 3 with an acceleration limit pair that
 * excludes 0 near REAL_MAX validated (the limiter bound assumed |out| <= |in|),
 * then faulted numerically on a zero input.  Such a pair must be refused, and a
 * valid config must step zeros without a fault. */
static void test_limit_pair_excluding_zero(void)
{
    ijc_servo_cfg_t c;
    ijc_servo_t s;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    uint32_t st;
#ifdef IJC_REAL_FLOAT
    real_t big = (real_t)1.7e38f;
#else
    real_t big = (real_t)8.9e307;
#endif
    int k;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_3;
    c.K_P = 1; c.K_V = 1; c.K_A = 1; c.T_A = (real_t)0.1;
    c.sat_a.enabled = true;
    c.sat_a.lo = -big; c.sat_a.hi = (real_t)-0.9 * big;
    CHECK(ijc_servo_validate(&c) == IJC_E_COEFF, "sat_a pair near -REAL_MAX excluding 0 accepted");
    c.sat_a.lo = big * (real_t)0.9; c.sat_a.hi = big;
    CHECK(ijc_servo_validate(&c) == IJC_E_COEFF, "sat_a pair near +REAL_MAX excluding 0 accepted");
    c.sat_a.lo = (real_t)2; c.sat_a.hi = (real_t)3;       /* excludes 0 but small: accepted, steps */
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "small sat_a pair excluding 0 refused");
    memset(&in, 0, sizeof in);
    for (k = 0; k < 20; ++k) {
        st = ijc_servo_step(&s, &in, &out);
        CHECK(!(st & IJC_ST_FAULT_ANY), "small sat_a pair faults on zeros (st %#x)", (unsigned)st);
    }
}

/* ijc_servo_set_gains: a rejected change leaves the servo byte-identical; an
 * accepted one gives, on the next period, the command before sat_u the old
 * gains would have given (float: 1e-5 V, double: 1e-12 V: a few roundings of
 * terms below 10 V) */
static void test_set_gains(void)
{
    ijc_servo_cfg_t c, c2;
    static ijc_servo_t s, ref, before;
    ijc_servo_in_t in;
    ijc_servo_out_t o1, o2;
    int k, sc;
    double tol = IJC_REAL_IS_FLOAT ? 1e-5 : 1e-12;
    for (sc = 0; sc < 3; ++sc) {
        ijc_servo_cfg_default(&c);
        c.scheme = sc == 0 ? IJC_SCHEME_1 : (sc == 1 ? IJC_SCHEME_2 : IJC_REG_PIDD2);
        c.K_P = 20; c.T_P = (real_t)0.2; c.K_V = (real_t)0.8; c.T_V = (real_t)0.05;
        c.K_A = (real_t)0.01; c.T_A = (real_t)0.02;
        CHECK(ijc_servo_init(&s, &c) == IJC_OK && ijc_servo_init(&ref, &c) == IJC_OK, "set_gains init");
        memset(&in, 0, sizeof in);
        for (k = 0; k < 30; ++k) {
            in.pos_d = (real_t)(0.01 * k);
            in.pos = (real_t)(0.01 * k - 0.02);
            in.vel_d = (real_t)1.0;
            (void)ijc_servo_step(&s, &in, &o1);
            (void)ijc_servo_step(&ref, &in, &o2);
        }
        in.pos_d = (real_t)0.3;
        in.pos = (real_t)0.28;
        c2 = c;
        c2.K_P = -1;                                   /* invalid: init's code, nothing changed */
        before = s;
        CHECK(ijc_servo_set_gains(&s, &c2, &in) == IJC_E_K_P, "bad gain accepted");
        CHECK(memcmp(&before, &s, sizeof s) == 0, "rejected gain change modified the servo");
        c2 = c;
        c2.T = (real_t)0.02;                           /* not a gain */
        CHECK(ijc_servo_set_gains(&s, &c2, &in) == IJC_E_GAINS, "period change accepted");
        CHECK(memcmp(&before, &s, sizeof s) == 0, "rejected structure change modified the servo");
        c2 = c;
        c2.K_P = 30; c2.T_P = (real_t)0.1; c2.K_V = (real_t)1.5; c2.K_A = (real_t)0.02;
        CHECK(ijc_servo_set_gains(&s, &c2, &in) == IJC_OK, "gain change refused");
        (void)ijc_servo_step(&s, &in, &o1);
        (void)ijc_servo_step(&ref, &in, &o2);
        CHECK(fabs((double)o1.u_unsat - (double)o2.u_unsat) <= tol, "scheme %d: bump %g V at the switch",
              sc, fabs((double)o1.u_unsat - (double)o2.u_unsat));
    }
    CHECK(ijc_servo_set_gains(NULL, &c, &in) == IJC_E_NULL, "NULL servo");
}

/* every block's step checks the init flag, as the servo does: a zeroed (never
 * initialised) or refused block faults with the safe output 0 */
static void test_uninitialised_blocks_fault(void)
{
    static ijc_sat_t sat;
    static ijc_pi_t pi;
    static ijc_svf_t svf;
    ijc_pi_cfg_t pc;
    real_t y[3] = {1, 1, 1};
    uint32_t f = 0u;
    CHECK(ijc_sat_step(&sat, (real_t)0.5, &f) == 0 && f == IJC_SAT_FAULT, "zeroed sat steps");
    f = 0u;
    CHECK(ijc_pi_step(&pi, (real_t)0.5, &f) == 0 && f == IJC_SAT_FAULT, "zeroed pi steps");
    CHECK(!ijc_svf_step(&svf, (real_t)0.5, y) && y[0] == 0 && y[2] == 0, "zeroed svf steps");
    ijc_pi_cfg_default(&pc);
    CHECK(ijc_pi_init(&pi, &pc) == IJC_OK && pi.ok, "pi init");
    pc.K = -1;
    CHECK(ijc_pi_init(&pi, &pc) == IJC_E_PI_K && !pi.ok, "refused init leaves the block unconfigured");
    f = 0u;
    CHECK(ijc_pi_step(&pi, (real_t)0.5, &f) == 0 && f == IJC_SAT_FAULT, "refused pi steps");
}

int main(void)
{
    test_sat_exact();
    test_pi_exact();
    test_svf_exact();
    test_sat_validation();
    test_pi_validation();
    test_svf_validation();
    test_servo_validation();
    test_robustness();
    test_numeric_fault();
    test_batch();
    test_derived_validation();
    test_adaptive_transactional();
    test_rls_trace();
    test_rls_ud_matches_full();
    test_set_gains();
    test_uninitialised_blocks_fault();
    test_limit_pair_excluding_zero();
    printf("test_core (%s): %ld checks passed, %ld failed (%ld random servo steps)\n",
           PREC_NAME, n_pass, n_fail, robust_steps);
    return n_fail ? EXIT_FAILURE : EXIT_SUCCESS;
}
