/*
 * tests/c/test_mutants_relay.c -- exact-value cases for csrc/ijc_relay.c (relay autotune),
 * written because mutants of it survived tests/c/test_relay.c (`make mutate-c`, tools/mutation/).
 *
 * The error sequences are built from dyadic samples, so every crossing fraction, period and
 * amplitude below is exact in both precisions; the expected values are worked out by hand in the
 * comments (crossing at k - 1 + frac, frac = (hyst - e_prev) / (e - e_prev)).
 * Built and run by `make sanitize` (ASan + UBSan, double and float; mk/mutate.mk) and linked
 * without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 */
#include <stdio.h>
#include <math.h>
#include <float.h>
#include "ijc_internal.h"   /* IJC_SIG_MAX, the validation bound */

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#define REAL_MAX_T FLT_MAX
#else
#define PREC_NAME "double"
#define REAL_MAX_T DBL_MAX
#endif


static ijc_relay_cfg_t base_cfg(void)
{
    ijc_relay_cfg_t c;
    ijc_relay_cfg_default(&c);
    c.d = (real_t)1.0; c.bias = (real_t)0.25; c.u_max = (real_t)2.0;
    c.hyst = (real_t)0.25; c.e_max = (real_t)4.0; c.tol = (real_t)0.0625;
    c.n_cycles = 2u; c.skip_cycles = 0u; c.max_steps = 1000u;
    return c;
}

static void test_relay_defaults_and_null(void)
{
    ijc_relay_cfg_t c;
    ijc_relay_t r;
    ijc_relay_cfg_default(&c);
    CHECK_EQ(c.d, 1.0, "default d");
    CHECK_EQ(c.bias, 0.0, "default bias");
    CHECK_EQ(c.u_max, 10.0, "default u_max");
    CHECK_EQ(c.hyst, 0.0, "default hyst");
    CHECK_EQ(c.e_max, 1.0, "default e_max");
    CHECK_EQ(c.tol, (real_t)0.05, "default tol");
    CHECK(c.n_cycles == 4u && c.skip_cycles == 2u && c.max_steps == 100000u, "default counts");
    ijc_relay_cfg_default(NULL);   /* no crash */
    ijc_relay_reset(NULL);         /* no crash */
    CHECK(ijc_relay_init(NULL, &c, (real_t)0.01) == IJC_E_NULL, "init NULL block");
    /* ijc_rt.h: "on an error r is marked uninitialised" -- a NULL cfg included (it was returned
     * before marking: a surviving mutant showed the difference) */
    c = base_cfg();
    CHECK(ijc_relay_init(&r, &c, (real_t)0.125) == IJC_OK, "init");
    CHECK(ijc_relay_init(&r, NULL, (real_t)0.01) == IJC_E_NULL, "init NULL cfg");
    CHECK(!r.initialised, "NULL cfg marks the block uninitialised");
    CHECK(ijc_relay_step(&r, (real_t)0.5, NULL) == IJC_RELAY_FAULT, "and it faults");
}

/* every validation bound accepted at the limit and refused just past it */
static void test_relay_validation_bounds(void)
{
    const real_t T = (real_t)0.01;
    ijc_relay_cfg_t c;
    c = base_cfg(); c.bias = (real_t)1.0; CHECK(ijc_relay_validate(&c, T) == IJC_OK, "|bias| + d = u_max accepted");
    c = base_cfg(); c.bias = (real_t)-1.0; CHECK(ijc_relay_validate(&c, T) == IJC_OK, "bias -1, d 1, u_max 2 accepted");
    c = base_cfg(); c.bias = (real_t)-1.5; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_LIMIT, "|bias| counts: -1.5 + 1 > 2");
    c = base_cfg(); c.bias = (real_t)NAN; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_LIMIT, "bias NaN");
    c = base_cfg(); c.u_max = (real_t)NAN; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_LIMIT, "u_max NaN");
    c = base_cfg(); c.u_max = (real_t)-2.0; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_LIMIT, "u_max < 0");
    c = base_cfg(); c.u_max = REAL_MAX_T; c.d = (real_t)1.0;
    CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_LIMIT, "u_max = REAL_MAX (not < SIG_MAX)");
    c = base_cfg(); c.d = REAL_MAX_T; c.u_max = REAL_MAX_T;
    CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_D, "d = REAL_MAX");
    /* the signal bound IJC_SIG_MAX (REAL_MAX / 2^24) is exclusive for d and u_max */
    c = base_cfg(); c.d = IJC_SIG_MAX; c.u_max = REAL_MAX_T;
    CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_D, "d = SIG_MAX refused as d");
    c = base_cfg(); c.u_max = IJC_SIG_MAX;
    CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_LIMIT, "u_max = SIG_MAX refused");
    c = base_cfg(); c.d = (real_t)-1.0; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_D, "d < 0");
    c = base_cfg(); c.hyst = (real_t)0.0; CHECK(ijc_relay_validate(&c, T) == IJC_OK, "hyst 0 accepted");
    c = base_cfg(); c.hyst = (real_t)NAN; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_HYST, "hyst NaN");
    c = base_cfg(); c.hyst = REAL_MAX_T; c.e_max = REAL_MAX_T;
    CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_HYST, "hyst = REAL_MAX");
    c = base_cfg(); c.e_max = (real_t)0.25; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_EMAX, "e_max = hyst");
    c = base_cfg(); c.e_max = (real_t)0.375; CHECK(ijc_relay_validate(&c, T) == IJC_OK, "e_max > hyst accepted");
    c = base_cfg(); c.e_max = (real_t)NAN; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_EMAX, "e_max NaN");
    c = base_cfg(); c.e_max = REAL_MAX_T; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_EMAX, "e_max = REAL_MAX");
    c = base_cfg(); c.n_cycles = 2u; CHECK(ijc_relay_validate(&c, T) == IJC_OK, "n_cycles 2 accepted");
    c = base_cfg(); c.n_cycles = 64u; CHECK(ijc_relay_validate(&c, T) == IJC_OK, "n_cycles 64 accepted");
    c = base_cfg(); c.n_cycles = 65u; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_CYCLES, "n_cycles 65");
    c = base_cfg(); c.skip_cycles = 64u; CHECK(ijc_relay_validate(&c, T) == IJC_OK, "skip 64 accepted");
    c = base_cfg(); c.tol = (real_t)1.0; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_TOL, "tol 1");
    c = base_cfg(); c.tol = (real_t)0.5; CHECK(ijc_relay_validate(&c, T) == IJC_OK, "tol 0.5 accepted");
    c = base_cfg(); c.tol = (real_t)-0.5; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_TOL, "tol < 0");
    c = base_cfg(); c.tol = (real_t)NAN; CHECK(ijc_relay_validate(&c, T) == IJC_E_RELAY_TOL, "tol NaN");
    c = base_cfg(); c.max_steps = 4u; CHECK(ijc_relay_validate(&c, T) == IJC_OK, "max_steps 4 accepted");
    c = base_cfg(); CHECK(ijc_relay_validate(&c, (real_t)NAN) == IJC_E_T, "T NaN");
    c = base_cfg(); CHECK(ijc_relay_validate(&c, (real_t)-0.01) == IJC_E_T, "T < 0");
}

/* feed n samples; returns the flags of the last step */
static uint32_t feed(ijc_relay_t *r, const double *e, int n, ijc_relay_out_t *o)
{
    uint32_t f = 0u;
    int i;
    for (i = 0; i < n; ++i) f = ijc_relay_step(r, (real_t)e[i], o);
    return f;
}

/* the steady test at its period boundary: |P - P_prev| <= tol P, with P (not P_prev) on the right.
 * hyst 0.25, tol 1/16, skip 0, n 2, T 0.125.  Crossing fractions: from e_prev 0 to 1.0 -> 0.25
 * (frac - 1 = -0.75); from -0.5 to 0.5 -> 0.75 (-0.25).  Periods P = L + f_next - f_this:
 * cycle 1 (L 8): 8; cycle 2 (L 7, -0.75 -> -0.25): 7.5, |7.5 - 8| = 0.5 > 7.5/16 (not steady,
 * though 0.5 <= 8/16); cycle 3 (L 8): 8, |8 - 7.5| = 0.5 = 8/16 (steady, equality);
 * cycle 4: 8, steady -> DONE at the crossing that closes it, period 16/2 x 0.125 = 1.0 s,
 * amplitude (1 + 1)/2 = 1 (every cycle spans -1 .. 1). */
static void test_relay_period_tolerance_boundary(void)
{
    static const double pre[] = {0.0, -0.5, 0.0};                         /* k 0..2 */
    static const double c1[] = {1.0, 1.0, 0.5, 0.0, -0.5, -1.0, -0.5, 0.0}; /* k 3..10 */
    static const double c2[] = {1.0, 0.5, 0.0, -0.5, -1.0, -0.5, -0.5};     /* k 11..17 */
    static const double c3[] = {0.5, 1.0, 0.5, 0.0, -0.5, -1.0, -0.5, -0.5}; /* k 18..25, 26..33 */
    ijc_relay_cfg_t c = base_cfg();
    ijc_relay_t r;
    ijc_relay_out_t o;
    uint32_t f;
    c.hyst = (real_t)0.25;
    CHECK(ijc_relay_init(&r, &c, (real_t)0.125) == IJC_OK, "init");
    f = feed(&r, pre, 3, &o);
    CHECK(f == 0u && o.u == (real_t)-0.75, "before the first upward switch: flags %u u %g", (unsigned)f, (double)o.u);
    f = feed(&r, c1, 1, &o);
    CHECK(f == IJC_RELAY_RUNNING && o.u == (real_t)1.25 && o.cycles == 0u, "first switch opens a cycle");
    CHECK_EQ(r.frac_up, -0.75, "crossing 0 -> 1.0 over hyst 0.25: frac - 1");
    CHECK(r.k_up == 3u, "k_up %u", (unsigned)r.k_up);
    feed(&r, c1 + 1, 7, &o);
    f = feed(&r, c2, 1, &o);
    CHECK(f == IJC_RELAY_RUNNING && o.cycles == 1u, "cycle 1 closed: cycles %u", (unsigned)o.cycles);
    CHECK_EQ(r.p_prev, 8.0, "cycle 1 period [samples]");
    CHECK_EQ(r.a_prev, 1.0, "cycle 1 amplitude");
    CHECK(r.steady == 0u, "cycle 1 is never steady (skip 0: the first has no predecessor)");
    feed(&r, c2 + 1, 6, &o);
    f = feed(&r, c3, 1, &o);
    CHECK_EQ(r.frac_up, -0.25, "crossing -0.5 -> 0.5 over hyst 0.25");
    CHECK_EQ(r.p_prev, 7.5, "cycle 2 period [samples]");
    CHECK(r.steady == 0u && o.cycles == 2u, "cycle 2: 0.5 > tol x 7.5, not steady (steady %u)", (unsigned)r.steady);
    feed(&r, c3 + 1, 7, &o);
    f = feed(&r, c3, 1, &o);
    CHECK(r.steady == 1u && o.cycles == 3u && f == IJC_RELAY_RUNNING,
          "cycle 3: 0.5 = tol x 8 is steady (steady %u, flags %u)", (unsigned)r.steady, (unsigned)f);
    CHECK_EQ(r.p_sum, 8.0, "sum of steady periods");
    CHECK_EQ(o.period, 0.0, "no result before DONE");
    f = feed(&r, c3 + 1, 7, &o);
    CHECK(f == IJC_RELAY_RUNNING && o.u == (real_t)-0.75, "k 33: still running, u = bias - d");
    f = feed(&r, c3, 1, &o);
    CHECK(f == IJC_RELAY_DONE, "k 34: DONE, flags %u", (unsigned)f);
    CHECK(o.cycles == 4u, "cycles %u", (unsigned)o.cycles);
    CHECK_EQ(o.u, 0.25, "bias on the DONE sample");
    CHECK_EQ(o.period, 1.0, "period = mean 8 samples x 0.125 s");
    CHECK_EQ(o.amplitude, 1.0, "amplitude");
    f = feed(&r, c3 + 1, 1, &o);
    CHECK(f == IJC_RELAY_DONE && o.u == (real_t)0.25 && o.period == (real_t)1.0, "held after DONE");
}

/* the crossing fraction is (hyst - e_prev) / (e - e_prev), with de != 1: from 0 to 2.0 over
 * hyst 0.25 it is 0.125 (crossing at k - 1 + 0.125), from -0.5 to 1.5 it is 0.75 / 2 = 0.375;
 * the cycle between them (L 7 samples) lasts 7 + (0.375 - 1) - (0.125 - 1) = 7.25 samples */
static void test_relay_crossing_fraction(void)
{
    static const double pre[] = {0.0, -0.5, 0.0};
    static const double cyc[] = {2.0, 1.0, 0.5, 0.0, -0.5, -1.0, -0.5};
    ijc_relay_cfg_t c = base_cfg();
    ijc_relay_t r;
    ijc_relay_out_t o;
    CHECK(ijc_relay_init(&r, &c, (real_t)0.125) == IJC_OK, "init");
    feed(&r, pre, 3, &o);
    feed(&r, cyc, 1, &o);
    CHECK_EQ(r.frac_up, -0.875, "0 -> 2.0 crosses 0.25 at 1/8 of the sample");
    feed(&r, cyc + 1, 6, &o);
    ijc_relay_step(&r, (real_t)1.5, &o);
    CHECK_EQ(r.frac_up, -0.625, "-0.5 -> 1.5 crosses 0.25 at 3/8");
    CHECK_EQ(r.p_prev, 7.25, "period of the cycle [samples]");
    CHECK_EQ(r.a_prev, 1.5, "amplitude (2 - -1) / 2");
}

/* the same at the amplitude boundary: |A - A_prev| <= tol A.  Every crossing 0 -> 0.5 (frac
 * -0.5, period 8 each); amplitudes 1, 0.9375 (|d| = 1/16 > 0.9375/16), 1 (1/16 = 1/16 x 1:
 * steady), 1 (steady: DONE, amplitude (1 + 1)/2). */
static void test_relay_amplitude_tolerance_boundary(void)
{
    static const double pre[] = {0.0, -0.5, 0.0};
    static const double big[] = {0.5, 1.0, 0.5, 0.0, -0.5, -1.0, -0.5, 0.0};
    static const double small[] = {0.5, 0.9375, 0.5, 0.0, -0.5, -0.9375, -0.5, 0.0};
    ijc_relay_cfg_t c = base_cfg();
    ijc_relay_t r;
    ijc_relay_out_t o;
    uint32_t f;
    CHECK(ijc_relay_init(&r, &c, (real_t)0.125) == IJC_OK, "init");
    feed(&r, pre, 3, &o);
    feed(&r, big, 8, &o);       /* opens at k 3 */
    feed(&r, small, 8, &o);     /* closes cycle 1 (A 1) at k 11 */
    CHECK_EQ(r.a_prev, 1.0, "cycle 1 amplitude");
    feed(&r, big, 8, &o);       /* closes cycle 2 (A 0.9375) at k 19 */
    CHECK_EQ(r.a_prev, 0.9375, "cycle 2 amplitude");
    CHECK(r.steady == 0u, "cycle 2 not steady: 1/16 > tol x 0.9375");
    feed(&r, big, 1, &o);       /* closes cycle 3 (A 1) at k 27 */
    CHECK(r.steady == 1u, "cycle 3 steady at equality (steady %u)", (unsigned)r.steady);
    CHECK_EQ(r.a_sum, 1.0, "sum of steady amplitudes");
    feed(&r, big + 1, 7, &o);
    f = feed(&r, big, 1, &o);   /* closes cycle 4 at k 35 */
    CHECK(f == IJC_RELAY_DONE && o.cycles == 4u, "DONE at cycle 4: flags %u cycles %u", (unsigned)f, (unsigned)o.cycles);
    CHECK_EQ(o.period, 1.0, "period 8 x 0.125");
    CHECK_EQ(o.amplitude, 1.0, "amplitude");
}

/* skip_cycles: a cycle is judged only once cycles > skip + 1 (the first judged cycle needs a
 * predecessor that was not skipped).  Identical cycles (8 samples, amplitude 0.75), T 0.25 s:
 * cycles 1 .. skip + 1 not judged, the next n steady -> DONE exactly when cycle skip + 1 + n
 * closes; the mean of n periods of 8 samples is 2 s.  skip 3, n 2 also catches a test that
 * judges the early cycles (cycle 2 and 3 would be steady and DONE come at cycle 3). */
static void test_relay_skip_and_count(void)
{
    static const double pre[] = {0.0, -0.5, 0.0};
    static const double cyc[] = {0.5, 0.75, 0.5, 0.0, -0.5, -0.75, -0.5, 0.0};
    static const uint32_t cases[][2] = {{1u, 3u}, {3u, 2u}, {0u, 2u}};
    size_t j;
    for (j = 0; j < sizeof cases / sizeof cases[0]; ++j) {
        const uint32_t skip = cases[j][0], n = cases[j][1], last = skip + 1u + n;
        ijc_relay_cfg_t c = base_cfg();
        ijc_relay_t r;
        ijc_relay_out_t o;
        uint32_t f, i;
        c.skip_cycles = skip; c.n_cycles = n;
        CHECK(ijc_relay_init(&r, &c, (real_t)0.25) == IJC_OK, "init");
        feed(&r, pre, 3, &o);
        feed(&r, cyc, 8, &o);
        for (i = 1u; i < last; ++i) {
            f = feed(&r, cyc, 8, &o);
            CHECK(f == IJC_RELAY_RUNNING && o.cycles == i, "skip %u n %u: cycle %u closed, running (flags %u)",
                  (unsigned)skip, (unsigned)n, (unsigned)i, (unsigned)f);
            CHECK(r.steady == (i <= skip + 1u ? 0u : i - skip - 1u), "skip %u n %u: cycle %u steady %u",
                  (unsigned)skip, (unsigned)n, (unsigned)i, (unsigned)r.steady);
        }
        f = feed(&r, cyc, 1, &o);
        CHECK(f == IJC_RELAY_DONE && o.cycles == last, "skip %u n %u: DONE when cycle %u closes: flags %u cycles %u",
              (unsigned)skip, (unsigned)n, (unsigned)last, (unsigned)f, (unsigned)o.cycles);
        CHECK_EQ(o.period, 2.0, "n x 8 samples / n x 0.25 s");
        CHECK_EQ(o.amplitude, 0.75, "amplitude");
    }
}

/* a cycle that is not steady restarts the run of steady cycles and its sums.  skip 0, n 3,
 * T 0.125: periods 8, 8 (steady: sums 8, 1), 7.5 (|0.5| > 7.5/16: restart), 8 (0.5 = 8/16:
 * steady), 8, 8 -> DONE at cycle 6 with the mean of the last three: 24/3 x 0.125 = 1 s,
 * amplitude 3/3 = 1 (sums not restarted would give 32/3 and 4/3). */
static void test_relay_restart_sums(void)
{
    static const double pre[] = {0.0, -0.5, 0.0};
    static const double c1[] = {1.0, 1.0, 0.5, 0.0, -0.5, -1.0, -0.5, 0.0};
    static const double c2[] = {1.0, 0.5, 0.0, -0.5, -1.0, -0.5, -0.5};
    static const double c3[] = {0.5, 1.0, 0.5, 0.0, -0.5, -1.0, -0.5, -0.5};
    ijc_relay_cfg_t c = base_cfg();
    ijc_relay_t r;
    ijc_relay_out_t o;
    uint32_t f;
    c.n_cycles = 3u;
    CHECK(ijc_relay_init(&r, &c, (real_t)0.125) == IJC_OK, "init");
    feed(&r, pre, 3, &o);
    feed(&r, c1, 8, &o);
    feed(&r, c1, 8, &o);   /* closes cycle 1 (8) */
    feed(&r, c2, 7, &o);   /* closes cycle 2 (8, steady) */
    CHECK(r.steady == 1u && r.p_sum == (real_t)8.0 && r.a_sum == (real_t)1.0, "cycle 2 steady: steady %u",
          (unsigned)r.steady);
    feed(&r, c3, 8, &o);   /* closes cycle 3 (7.5) */
    CHECK(r.steady == 0u && r.p_sum == (real_t)0.0 && r.a_sum == (real_t)0.0, "cycle 3 restarts the sums");
    feed(&r, c3, 8, &o);   /* cycle 4 */
    feed(&r, c3, 8, &o);   /* cycle 5 */
    f = feed(&r, c3, 1, &o);  /* cycle 6 */
    CHECK(f == IJC_RELAY_DONE && o.cycles == 6u, "DONE at cycle 6: flags %u cycles %u", (unsigned)f, (unsigned)o.cycles);
    CHECK_EQ(o.period, 1.0, "mean of the last three periods x T");
    CHECK_EQ(o.amplitude, 1.0, "mean of the last three amplitudes");
}

/* reset before init leaves the output at 0 (not at a stale bias); a reset after a run restores
 * every field; stepping with out = NULL still advances the block */
static void test_relay_reset_and_null_out(void)
{
    ijc_relay_cfg_t c = base_cfg();
    ijc_relay_t r;
    ijc_relay_out_t o;
    {
        unsigned char *p = (unsigned char *)&r;
        size_t i;
        for (i = 0; i < sizeof r; ++i) p[i] = 0xA5u;
    }
    r.initialised = false;
    r.cfg.bias = (real_t)3.0;
    ijc_relay_reset(&r);
    CHECK_EQ(r.out.u, 0.0, "uninitialised reset: u = 0");
    o.u = (real_t)9.0; o.cycles = 7u;
    CHECK(ijc_relay_step(&r, (real_t)0.5, &o) == IJC_RELAY_FAULT, "uninitialised step faults");
    CHECK(o.u == (real_t)0.0 && o.cycles == 0u, "and writes u = 0 to out: u %g", (double)o.u);
    CHECK(ijc_relay_init(&r, &c, (real_t)0.125) == IJC_OK, "init");
    CHECK_EQ(r.out.u, 0.25, "init: u = bias");
    CHECK(ijc_relay_step(&r, (real_t)0.5, NULL) == 0u, "step with out NULL");
    CHECK(r.k == 1u && r.sign == 1, "advanced: k %u sign %d", (unsigned)r.k, (int)r.sign);
    CHECK_EQ(r.out.u, 1.25, "u = bias + d");
    ijc_relay_step(&r, (real_t)-0.5, &o);
    ijc_relay_step(&r, (real_t)0.5, &o);
    ijc_relay_step(&r, (real_t)1.0, &o);
    ijc_relay_step(&r, (real_t)-1.0, &o);
    ijc_relay_reset(&r);
    CHECK(r.k == 0u && r.k_up == 0u && r.cycles == 0u && r.steady == 0u && r.flags == 0u && r.sign == 0,
          "reset: counters");
    CHECK(r.e_prev == (real_t)0.0 && r.frac_up == (real_t)0.0 && r.e_hi == (real_t)0.0 && r.e_lo == (real_t)0.0
          && r.p_prev == (real_t)0.0 && r.a_prev == (real_t)0.0 && r.p_sum == (real_t)0.0 && r.a_sum == (real_t)0.0,
          "reset: reals");
    CHECK(r.out.u == (real_t)0.25 && r.out.period == (real_t)0.0 && r.out.amplitude == (real_t)0.0
          && r.out.cycles == 0u, "reset: outputs");
    /* a negative first sample starts the relay downward; e = 0 starts it upward */
    ijc_relay_step(&r, (real_t)-0.125, &o);
    CHECK(r.sign == -1 && o.u == (real_t)-0.75, "first sample < 0: down");
    ijc_relay_reset(&r);
    ijc_relay_step(&r, (real_t)0.0, &o);
    CHECK(r.sign == 1 && o.u == (real_t)1.25, "first sample 0: up");
    /* |e| = e_max is not an abort; just above is */
    ijc_relay_reset(&r);
    CHECK(ijc_relay_step(&r, (real_t)4.0, &o) == 0u, "|e| = e_max runs");
    CHECK(ijc_relay_step(&r, (real_t)-4.0, &o) == 0u, "e = -e_max runs");
    CHECK(ijc_relay_step(&r, (real_t)-4.5, &o) == IJC_RELAY_ABORT_LIMIT && o.u == (real_t)0.25, "-4.5 aborts");
    /* the aborted relay holds bias and ignores a later NaN until reset */
    CHECK(ijc_relay_step(&r, (real_t)NAN, &o) == IJC_RELAY_ABORT_LIMIT && o.u == (real_t)0.25, "held after abort");
    /* max_steps: exactly max_steps steps run, the next one aborts */
    c.max_steps = 4u;
    CHECK(ijc_relay_init(&r, &c, (real_t)0.125) == IJC_OK, "init 4 steps");
    CHECK(feed(&r, (const double[]){0.1, 0.1, 0.1, 0.1}, 4, &o) == 0u && o.u == (real_t)1.25, "4 steps run");
    CHECK(ijc_relay_step(&r, (real_t)0.1, &o) == IJC_RELAY_ABORT_TIME && o.u == (real_t)0.25, "5th aborts");
    /* after a fault (NaN) the out struct is written with the bias */
    ijc_relay_reset(&r);
    o.u = (real_t)9.0;
    CHECK(ijc_relay_step(&r, (real_t)INFINITY, &o) == IJC_RELAY_FAULT && o.u == (real_t)0.25, "inf faults, u = bias");
}

int main(void)
{
    test_relay_defaults_and_null();
    test_relay_validation_bounds();
    test_relay_period_tolerance_boundary();
    test_relay_crossing_fraction();
    test_relay_amplitude_tolerance_boundary();
    test_relay_skip_and_count();
    test_relay_restart_sums();
    test_relay_reset_and_null_out();
    printf("test_mutants_relay (%s): %ld checks passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
