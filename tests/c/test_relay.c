/*
 * tests/c/test_relay.c -- C-level test driver for the relay autotune block (ijc_relay_*).
 *
 * Built and run by `make sanitize` (ASan + UBSan) in double and in float.  Named exact cases:
 * defaults validate, every validation code, the hysteresis switching sequence, the period and
 * amplitude of a sampled sinusoid, DONE holding the bias, the three aborts, an uninitialised block.
 */
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include "ijc_rt.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#define PER_TOL 1e-5
#else
#define PREC_NAME "double"
#define PER_TOL 1e-12
#endif

static ijc_relay_cfg_t cfg0(void)
{
    ijc_relay_cfg_t c;
    ijc_relay_cfg_default(&c);
    return c;
}

static void test_validation(void)
{
    ijc_relay_cfg_t c = cfg0();
    ijc_relay_t r;
    CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_OK, "defaults validate");
    CHECK(ijc_relay_validate(NULL, (real_t)0.01) == IJC_E_NULL, "NULL cfg");
    CHECK(ijc_relay_validate(&c, (real_t)0.0) == IJC_E_T, "T = 0");
    c = cfg0(); c.d = (real_t)0.0;        CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_E_RELAY_D, "d = 0");
    c = cfg0(); c.d = (real_t)NAN;        CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_E_RELAY_D, "d NaN");
    c = cfg0(); c.bias = (real_t)9.5;     CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_E_RELAY_LIMIT, "bias");
    c = cfg0(); c.u_max = (real_t)0.5;    CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_E_RELAY_LIMIT, "u_max");
    c = cfg0(); c.hyst = (real_t)-1.0;    CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_E_RELAY_HYST, "hyst");
    c = cfg0(); c.e_max = c.hyst;         CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_E_RELAY_EMAX, "e_max");
    c = cfg0(); c.n_cycles = 1u;          CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_E_RELAY_CYCLES, "cycles");
    c = cfg0(); c.skip_cycles = 65u;      CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_E_RELAY_CYCLES, "skip");
    c = cfg0(); c.tol = (real_t)0.0;      CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_E_RELAY_TOL, "tol");
    c = cfg0(); c.max_steps = 3u;         CHECK(ijc_relay_validate(&c, (real_t)0.01) == IJC_E_RELAY_STEPS, "steps");
    CHECK(ijc_relay_init(&r, &c, (real_t)0.01) == IJC_E_RELAY_STEPS && !r.initialised, "failed init marks");
    CHECK(ijc_relay_step(&r, (real_t)0.1, NULL) == IJC_RELAY_FAULT && r.out.u == (real_t)0.0, "uninit step");
}

static void test_switching(void)
{
    ijc_relay_cfg_t c = cfg0();
    ijc_relay_t r;
    ijc_relay_out_t o;
    static const double e[] = {0.0, 0.05, -0.05, -0.11, 0.0, 0.1, 0.11};
    static const double u[] = {2.5, 2.5, 2.5, -1.5, -1.5, -1.5, 2.5};
    size_t i;
    c.d = (real_t)2.0; c.bias = (real_t)0.5; c.u_max = (real_t)3.0; c.hyst = (real_t)0.1; c.e_max = (real_t)5.0;
    CHECK(ijc_relay_init(&r, &c, (real_t)0.01) == IJC_OK, "init");
    for (i = 0; i < sizeof e / sizeof e[0]; ++i) {
        uint32_t f = ijc_relay_step(&r, (real_t)e[i], &o);
        CHECK(o.u == (real_t)u[i], "switching step %zu: u %g, expected %g", i, (double)o.u, u[i]);
        CHECK(f == (i == 6 ? IJC_RELAY_RUNNING : 0u), "switching step %zu flags %u", i, (unsigned)f);
    }
}

static void test_sinusoid(void)
{
    ijc_relay_cfg_t c = cfg0();
    ijc_relay_t r;
    ijc_relay_out_t o;
    int k, done_at = -1;
    double lo = 1e9, hi = -1e9;
    c.d = (real_t)1.0; c.u_max = (real_t)2.0; c.hyst = (real_t)0.05; c.e_max = (real_t)1.0;
    c.n_cycles = 3u; c.skip_cycles = 1u;
    CHECK(ijc_relay_init(&r, &c, (real_t)0.01) == IJC_OK, "init");
    for (k = 0; k < 400; ++k) {
        real_t e = (real_t)(0.7 * sin(2.0 * 3.14159265358979323846 * k / 40.0 + 0.3));
        uint32_t f = ijc_relay_step(&r, e, &o);
        if (k < 40) { if ((double)e < lo) lo = (double)e; if ((double)e > hi) hi = (double)e; }
        if ((f & IJC_RELAY_DONE) && done_at < 0) {
            done_at = k;
            CHECK(o.u == (real_t)0.0, "bias on the done sample");
        }
    }
    CHECK(done_at > 0, "done");
    CHECK(fabs((double)o.period - 0.4) <= PER_TOL * 0.4, "period %.17g", (double)o.period);
    CHECK(fabs((double)o.amplitude - 0.5 * (hi - lo)) <= 1e-6, "amplitude %.9g", (double)o.amplitude);
    CHECK(o.cycles == 5u, "cycles %u", (unsigned)o.cycles);
    CHECK(ijc_relay_step(&r, (real_t)0.3, &o) == IJC_RELAY_DONE && o.u == (real_t)0.0, "held after done");
    ijc_relay_reset(&r);
    CHECK(r.flags == 0u && r.out.period == (real_t)0.0 && r.cycles == 0u, "reset clears");
}

static void test_aborts(void)
{
    ijc_relay_cfg_t c = cfg0();
    ijc_relay_t r;
    ijc_relay_out_t o;
    int k;
    c.u_max = (real_t)2.0; c.e_max = (real_t)1.0; c.max_steps = 10u;
    CHECK(ijc_relay_init(&r, &c, (real_t)0.01) == IJC_OK, "init");
    ijc_relay_step(&r, (real_t)0.5, &o);
    CHECK(ijc_relay_step(&r, (real_t)1.5, &o) == IJC_RELAY_ABORT_LIMIT && o.u == (real_t)0.0, "limit");
    ijc_relay_reset(&r);
    for (k = 0; k < 10; ++k) ijc_relay_step(&r, (real_t)0.2, &o);
    CHECK(o.u == (real_t)1.0, "10 steps run");
    CHECK(ijc_relay_step(&r, (real_t)0.2, &o) == IJC_RELAY_ABORT_TIME && o.u == (real_t)0.0, "time");
    ijc_relay_reset(&r);
    CHECK(ijc_relay_step(&r, (real_t)NAN, &o) == IJC_RELAY_FAULT && o.u == (real_t)0.0, "NaN");
    CHECK(ijc_relay_step(&r, (real_t)0.1, &o) == IJC_RELAY_FAULT, "fault latched");
    CHECK(ijc_relay_step(NULL, (real_t)0.1, &o) == IJC_RELAY_FAULT, "NULL block");
}

int main(void)
{
    test_validation();
    test_switching();
    test_sinusoid();
    test_aborts();
    printf("test_relay (%s): %ld checks passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? EXIT_FAILURE : EXIT_SUCCESS;
}
