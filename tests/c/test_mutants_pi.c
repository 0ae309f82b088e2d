/*
 * tests/c/test_mutants_pi.c -- named cases for csrc/ijc_pi.c, written because mutants of it
 * survived the other drivers and the pytest oracle (`make mutate-c`, tools/mutation/).  The
 * comment above each case names the behaviour it pins and the mutant it kills.
 *
 * The numbers are exact in both precisions (small dyadic values).
 * Built and run by `make sanitize` (ASan + UBSan, double and float; mk/mutate.mk) and linked
 * without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 */
#include <stdio.h>
#include "ijc_rt.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#else
#define PREC_NAME "double"
#endif

/* K = 1, Ti = 1 (kp = 1), T = 0.5 backward Euler (ki = K T = 0.5), clamping, limits +-1.5 */
static void pi_setup(ijc_pi_t *pi)
{
    ijc_pi_cfg_t c;
    ijc_pi_cfg_default(&c);
    c.K = (real_t)1.0;
    c.Ti = (real_t)1.0;
    c.T = (real_t)0.5;
    c.disc = IJC_DISC_BACKWARD_EULER;
    c.aw = IJC_AW_CLAMP;
    c.limit = true;
    c.u_min = (real_t)-1.5;
    c.u_max = (real_t)1.5;
    CHECK(ijc_pi_init(pi, &c) == IJC_OK, "pi init");
}

/* an output exactly at a limit is not limited: e = 1 from rest gives u = kp e + I + ki e =
 * 1 + 0 + 0.5 = 1.5 = u_max, passed unchanged with no IJC_SAT_HI flag -- the flag says the
 * limiter changed the output, as the anti-windup sees it (u_sat - u = 0: the integrator is not
 * frozen, I = 0.5 after the sample) and as ijc_sat and the servo's limiters flag (x > hi);
 * e = 1 again: u = 1 + 0.5 + 0.5 = 2 > 1.5 is limited and flagged.  Kills `y > u_max` ->
 * `y >= u_max` of ijc_pi_step. */
static void test_pi_output_at_the_limit_is_not_limited(void)
{
    ijc_pi_t pi;
    uint32_t f = 0xFFu;
    real_t y;
    pi_setup(&pi);
    y = ijc_pi_step(&pi, (real_t)1.0, &f);
    CHECK(y == (real_t)1.5 && f == 0u, "u = u_max = 1.5: y %.9g flags 0x%x (expected 0)", (double)y,
          (unsigned)f);
    CHECK(pi.st.I == (real_t)0.5, "integrator not frozen at the limit: I %.9g", (double)pi.st.I);
    y = ijc_pi_step(&pi, (real_t)1.0, &f);
    CHECK(y == (real_t)1.5 && f == IJC_SAT_HI, "u = 2 > u_max: y %.9g flags 0x%x", (double)y,
          (unsigned)f);
}

/* the two-phase form with no state: ijc_pi_output(pi, NULL, e) is the safe 0, as for an
 * uninitialised block (a NULL pointer argument is refused, not dereferenced); ijc_pi_update
 * with no state does nothing.  Kills the dropped `!st` test of ijc_pi_output. */
static void test_pi_output_null_state(void)
{
    ijc_pi_t pi;
    pi_setup(&pi);
    CHECK(ijc_pi_output(&pi, NULL, (real_t)1.0) == (real_t)0.0, "output with NULL state: 0");
    ijc_pi_update(&pi, NULL, (real_t)1.0, (real_t)1.0, (real_t)1.0, 0);
    CHECK(ijc_pi_output(&pi, &pi.st, (real_t)1.0) == (real_t)1.5, "output from rest: 1.5");
}

int main(void)
{
    test_pi_output_at_the_limit_is_not_limited();
    test_pi_output_null_state();
    printf("test_mutants_pi (%s): %ld passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
