/*
 * tests/c/test_mutants_vsa.c -- cases for csrc/ijc_vsa.c written because mutants of it survived
 * the other drivers (`make mutate-c`, tools/mutation/).
 * Built and run by `make sanitize` (ASan + UBSan, double and float; mk/mutate.mk) and linked
 * without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 */
#include <stdio.h>
#include <math.h>
#include <float.h>
#include "ijc_rt.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#define REAL_MAX_T FLT_MAX
#define K_TINY 1e-30f    /* 2 k cosh(20) = 4.8e-22 fine; 2 / k cosh(20) = 4.8e38 > FLT_MAX */
#else
#define PREC_NAME "double"
#define REAL_MAX_T DBL_MAX
#define K_TINY 1e-300    /* 2 k cosh(20) = 4.8e-292 fine; 2 / k cosh(20) = 4.8e308 > DBL_MAX */
#endif

/* each motor reference is checked on its own: with gear = REAL_MAX / 1.2 (gear x defl_max
 * finite, so the config validates), qbar +-1 and preset 0.5 put exactly one of motor1, motor2
 * beyond REAL_MAX (gear x 1.5 = 1.25 REAL_MAX) and the other at gear x 0.5 */
static void test_vsa_one_motor_overflows(void)
{
    ijc_vsa_cfg_t c;
    ijc_vsa_t v;
    ijc_vsa_out_t o;
    uint32_t f;
    ijc_vsa_cfg_default(&c);
    c.gear = (real_t)(REAL_MAX_T / 1.2);
    CHECK(ijc_vsa_init(&v, &c) == IJC_OK, "init with gear REAL_MAX/1.2");
    f = ijc_vsa_step(&v, (real_t)0.0, (real_t)0.25, &o);
    CHECK(f == 0u && o.p == (real_t)0.25, "a finite step first: flags %u", (unsigned)f);
    /* sinh law: theta1 = qbar + p = 1.5 -> motor1 inf, theta2 = 0.5 */
    f = ijc_vsa_step(&v, (real_t)1.0, (real_t)0.5, &o);
    CHECK(f == IJC_VSA_FAULT, "motor1 overflows: FAULT (flags %u)", (unsigned)f);
    CHECK(o.p == (real_t)0.25 && o.qbar == (real_t)0.0, "the last finite output is held");
    /* theta2 = qbar - p = -1.5 -> motor2 -inf, theta1 = -0.5 */
    f = ijc_vsa_step(&v, (real_t)-1.0, (real_t)0.5, &o);
    CHECK(f == IJC_VSA_FAULT, "motor2 overflows: FAULT (flags %u)", (unsigned)f);
    CHECK(o.p == (real_t)0.25 && o.qbar == (real_t)0.0 && isfinite((double)o.motor2), "held, motor2 finite");
}

/* the spring torque at full deflection, 2 k cosh(a defl_max), must be finite and > 0; a tiny k
 * with a steep law (a defl_max = 20) is a valid config */
static void test_vsa_tiny_k_valid(void)
{
    ijc_vsa_cfg_t c;
    ijc_vsa_cfg_default(&c);
    c.k = (real_t)K_TINY;
    c.a = (real_t)25.0;
    c.defl_max = (real_t)0.8;
    c.preset_max = (real_t)0.8;
    CHECK(ijc_vsa_validate(&c) == IJC_OK, "k %g, a 25, defl_max 0.8 validates (got %d)", (double)c.k,
          (int)ijc_vsa_validate(&c));
    c.k = (real_t)(REAL_MAX_T / 1e6);
    CHECK(ijc_vsa_validate(&c) == IJC_E_VSA_COEFF, "2 k cosh(20) overflows: IJC_E_VSA_COEFF");
}

/* a block that never validated outputs zeros (ijc_rt.h: no valid config -> FAULT), whatever
 * its memory held; step_batch refuses NULL arrays without touching the outputs */
static void test_vsa_uninitialised_and_null_batch(void)
{
    ijc_vsa_t v;
    ijc_vsa_out_t o;
    ijc_vsa_cfg_t c;
    real_t q[1] = {(real_t)0.1}, cm[1] = {(real_t)0.2};
    uint32_t fl[1] = {77u};
    unsigned char *b = (unsigned char *)&v;
    size_t i;
    for (i = 0; i < sizeof v; ++i) b[i] = 0x3Fu;   /* 0x3F3F.. : finite nonzero reals */
    v.ok = false;
    CHECK(ijc_vsa_step(&v, (real_t)0.0, (real_t)0.1, &o) == IJC_VSA_FAULT, "uninitialised: FAULT");
    CHECK(o.theta1 == (real_t)0.0 && o.theta2 == (real_t)0.0 && o.motor1 == (real_t)0.0 && o.motor2 == (real_t)0.0
          && o.qbar == (real_t)0.0 && o.p == (real_t)0.0 && o.sigma == (real_t)0.0, "uninitialised: zeros out");
    ijc_vsa_cfg_default(&c);
    CHECK(ijc_vsa_init(&v, &c) == IJC_OK, "init");
    ijc_vsa_step_batch(&v, 1, q, NULL, &o, fl);
    CHECK(fl[0] == 77u, "step_batch with cmd NULL returns at once");
    ijc_vsa_step_batch(&v, 1, NULL, cm, &o, fl);
    CHECK(fl[0] == 77u, "step_batch with qbar NULL returns at once");
    ijc_vsa_step_batch(&v, 1, q, cm, NULL, fl);
    CHECK(fl[0] == 0u, "out NULL is allowed: flags written (%u)", (unsigned)fl[0]);
    {
        /* every query refuses each NULL pointer on its own */
        real_t x = (real_t)0.0, y = (real_t)0.0;
        CHECK(ijc_vsa_stiffness(NULL, (real_t)0.1, &x) == IJC_E_NULL, "stiffness v NULL");
        CHECK(ijc_vsa_stiffness(&v, (real_t)0.1, NULL) == IJC_E_NULL, "stiffness sigma NULL");
        CHECK(ijc_vsa_preset(NULL, v.sigma_min, &x) == IJC_E_NULL, "preset v NULL");
        CHECK(ijc_vsa_preset(&v, v.sigma_min, NULL) == IJC_E_NULL, "preset p NULL");
        CHECK(ijc_vsa_split(NULL, (real_t)0.0, (real_t)0.1, &x, &y) == IJC_E_NULL, "split v NULL");
        CHECK(ijc_vsa_split(&v, (real_t)0.0, (real_t)0.1, NULL, &y) == IJC_E_NULL, "split theta1 NULL");
        CHECK(ijc_vsa_split(&v, (real_t)0.0, (real_t)0.1, &x, NULL) == IJC_E_NULL, "split theta2 NULL");
        CHECK(ijc_vsa_merge(NULL, (real_t)0.0, (real_t)0.1, &x, &y) == IJC_E_NULL, "merge v NULL");
        CHECK(ijc_vsa_merge(&v, (real_t)0.0, (real_t)0.1, NULL, &y) == IJC_E_NULL, "merge qbar NULL");
        CHECK(ijc_vsa_merge(&v, (real_t)0.0, (real_t)0.1, &x, NULL) == IJC_E_NULL, "merge p NULL");
        CHECK(ijc_vsa_load_torque(NULL, (real_t)0.0, (real_t)0.1, &x) == IJC_E_NULL, "load_torque v NULL");
        CHECK(ijc_vsa_load_torque(&v, (real_t)0.0, (real_t)0.1, NULL) == IJC_E_NULL, "load_torque tau NULL");
        /* a preset below 0 is refused by every query, however close to 0 */
        CHECK(ijc_vsa_load_torque(&v, (real_t)0.0, (real_t)-0.5, &x) == (ijc_err_t)IJC_E_VSA_PRESET, "load_torque p < 0");
        CHECK(ijc_vsa_stiffness(&v, (real_t)-0.5, &x) == (ijc_err_t)IJC_E_VSA_PRESET, "stiffness p < 0");
        CHECK(ijc_vsa_split(&v, (real_t)0.0, (real_t)-0.5, &x, &y) == (ijc_err_t)IJC_E_VSA_PRESET, "split p < 0");
        CHECK(ijc_vsa_load_torque(&v, (real_t)0.0, (real_t)0.9, &x) == (ijc_err_t)IJC_E_VSA_PRESET, "load_torque p > preset_max");
    }
}

int main(void)
{
    test_vsa_uninitialised_and_null_batch();
    test_vsa_one_motor_overflows();
    test_vsa_tiny_k_valid();
    printf("test_mutants_vsa (%s): %ld checks passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
