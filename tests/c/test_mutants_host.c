/*
 * tests/c/test_mutants_host.c -- named cases for csrc/ijc_host.c (the host batch loops ijc_*_run
 * and ijc_rls_covariance), written because mutants of it survived the other drivers and the
 * pytest oracle (`make mutate-c`, tools/mutation/): the Python binding checks its arguments
 * before it calls these, so only a C caller reaches the guards.  The comment above each case
 * names the behaviour it pins and the mutant it kills.
 * Built and run by `make sanitize` (ASan + UBSan, double and float; mk/mutate.mk) and linked
 * without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 */
#include <stdio.h>
#include <string.h>
#include <math.h>
#include "ijc_rt.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#else
#define PREC_NAME "double"
#endif

/* a default SVF (Tustin, wn 100 rad/s, zeta 0.7, T 0.01 s), at rest at 0 */
static void svf_default(ijc_svf_t *f)
{
    ijc_svf_cfg_t c;
    ijc_svf_cfg_default(&c);
    CHECK(ijc_svf_init(f, &c) == IJC_OK, "svf init (defaults)");
}

/* ijc_svf_run with a NULL block, input or output returns 0 and writes nothing: y keeps its
 * sentinel, the block's state is untouched (byte for byte).  Kills ijc_host.c mutants 191 (line
 * 30, `return 1` for a NULL argument) and 206 (line 30, the y check dropped: it steps the filter
 * and writes the outputs through NULL). */
static void test_svf_run_null_arguments(void)
{
    static ijc_svf_t f, before;
    const real_t w[2] = {(real_t)1.0, (real_t)2.0};
    real_t y[6];
    int k;
    svf_default(&f);
    (void)ijc_svf_step(&f, (real_t)0.5, y);   /* a state that is not all zeros */
    memcpy(&before, &f, sizeof f);
    for (k = 0; k < 6; ++k) y[k] = (real_t)-7.0;
    CHECK(ijc_svf_run(NULL, w, y, 2) == 0u, "svf_run(NULL block) returns 0");
    CHECK(ijc_svf_run(&f, NULL, y, 2) == 0u, "svf_run(NULL input) returns 0");
    CHECK(ijc_svf_run(&f, w, NULL, 2) == 0u, "svf_run(NULL output) returns 0");
    for (k = 0; k < 6; ++k) CHECK_EQ(y[k], -7.0, "svf_run with a NULL argument wrote y");
    CHECK(memcmp(&f, &before, sizeof f) == 0, "svf_run with a NULL argument changed the block");
}

/* ijc_svf_run returns the number of non-finite inputs it replaced, not of the steps: 0 for four
 * finite inputs, 1 for {1, NaN, 2} (an odd count, so that "the finite ones" is a different
 * number), and its outputs are those of ijc_svf_step called once per sample on a twin block, bit
 * for bit.  Kills ijc_host.c mutant 265 (line 32, the step's verdict negated: it counts the
 * finite inputs, 4 and 2). */
static void test_svf_run_counts_replaced_inputs(void)
{
    static ijc_svf_t f, g;
    const real_t w4[4] = {(real_t)1.0, (real_t)-0.5, (real_t)2.0, (real_t)0.25};
    real_t w3[3];
    real_t y[12], yt[12];
    int k, same = 1;
    w3[0] = (real_t)1.0;
    w3[1] = (real_t)NAN;
    w3[2] = (real_t)2.0;
    svf_default(&f);
    svf_default(&g);
    CHECK(ijc_svf_run(&f, w4, y, 4) == 0u, "four finite inputs: none replaced");
    for (k = 0; k < 4; ++k) (void)ijc_svf_step(&g, w4[k], &yt[3 * k]);
    for (k = 0; k < 12; ++k) same = same && y[k] == yt[k];
    CHECK(same, "svf_run = ijc_svf_step per sample (finite inputs)");
    CHECK(ijc_svf_run(&f, w3, y, 3) == 1u, "{1, NaN, 2}: one replaced");
    for (k = 0; k < 3; ++k) (void)ijc_svf_step(&g, w3[k], &yt[3 * k]);
    same = 1;
    for (k = 0; k < 9; ++k) same = same && y[k] == yt[k];
    CHECK(same, "svf_run = ijc_svf_step per sample (a NaN held)");
}

/* ijc_rls_covariance of a block whose n is out of range (here IJC_RLS_MAX + 1, as a caller's
 * corrupted or never-initialised block could hold) writes nothing into F, for both
 * factorisations; the block sits in a padded struct and F is (IJC_RLS_MAX + 1)^2 long, so that
 * a wrong loop over n would stay in memory the test owns.  Kills ijc_host.c mutant 343 (line 43,
 * `n < 1 && n > IJC_RLS_MAX`, never true: it copies or expands (MAX + 1)^2 entries). */
static void test_rls_covariance_bad_n_writes_nothing(void)
{
    static struct {
        ijc_rls_t r;
        real_t pad[4 * IJC_RLS_MAX];
    } b;
    static real_t F[(IJC_RLS_MAX + 1) * (IJC_RLS_MAX + 1)];
    static const ijc_rls_fact_t facts[2] = {IJC_RLS_FACT_FULL, IJC_RLS_FACT_UD};
    const uint32_t ns[2] = {0u, (uint32_t)IJC_RLS_MAX + 1u};
    int k, m, i, same;
    for (k = 0; k < 2; ++k)
        for (m = 0; m < 2; ++m) {
            ijc_rls_cfg_t c;
            ijc_rls_cfg_default(&c);
            c.n = 2u;
            c.fact = facts[k];
            CHECK(ijc_rls_init(&b.r, &c, NULL) == IJC_OK, "rls init n 2");
            b.r.cfg.n = ns[m];
            for (i = 0; i < (IJC_RLS_MAX + 1) * (IJC_RLS_MAX + 1); ++i) F[i] = (real_t)-7.0;
            ijc_rls_covariance(&b.r, F);
            same = 1;
            for (i = 0; i < (IJC_RLS_MAX + 1) * (IJC_RLS_MAX + 1); ++i) same = same && F[i] == (real_t)-7.0;
            CHECK(same, "fact %d, n %u: ijc_rls_covariance wrote F", k, (unsigned)ns[m]);
        }
}

int main(void)
{
    test_svf_run_null_arguments();
    test_svf_run_counts_replaced_inputs();
    test_rls_covariance_bad_n_writes_nothing();
    printf("test_mutants_host (%s): %ld passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
