/*
 * tests/c/test_mutants_rls.c -- named cases for csrc/ijc_rls.c, written because mutants of it
 * survived the other drivers and the pytest oracle (`make mutate-c`, tools/mutation/).  The
 * comment above each case names the behaviour it pins and the mutant it kills.
 * Built and run by `make sanitize` (ASan + UBSan, double and float; mk/mutate.mk) and linked
 * without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 */
#include <stdio.h>
#include <string.h>
#include <math.h>
#include <float.h>
#include "ijc_rt.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#define MANT_R FLT_MANT_DIG
#define EXP_R FLT_MAX_EXP
#define MAX_R FLT_MAX
#else
#define PREC_NAME "double"
#define MANT_R DBL_MANT_DIG
#define EXP_R DBL_MAX_EXP
#define MAX_R DBL_MAX
#endif

#define NF 12   /* IJC_RLS_MAX: 78 upper-triangle entries */

/* the next upper-triangle entry, row by row (the order in which the FULL update sums the new
 * entries): v, or `fill` first on a diagonal entry when v is not > 0 (the diagonal must stay
 * positive); *so follows that sum as real_t */
static void put(real_t *F, int *pos, real_t v, real_t fill, real_t *so)
{
    for (;;) {
        int i = 0, j, k = *pos;
        while (k >= NF - i) { k -= NF - i; ++i; }
        j = i + k;
        ++*pos;
        if (i == j && !(v > (real_t)0.0)) {
            F[i * NF + j] = fill;
            *so += fill;
            continue;
        }
        F[i * NF + j] = v;
        F[j * NF + i] = v;
        *so += v;
        return;
    }
}

/* A covariance with finite entries whose sum is finite is kept.  The FULL update checks the
 * new entries by their sum ("finite only if every entry is"; ijc_rls.c): here lambda = 1 and
 * phi = 0, so the new F is the old one entry for entry, and F is built so that its 78 entries
 * sum, exactly, to REAL_MAX + 0.4999924 (double; 0.4961 float) x half an ulp of REAL_MAX:
 * rounded once, REAL_MAX -- finite (exact sums checked with Python fractions when the case was
 * written), and the row-by-row sum the update computes is REAL_MAX too.  The entries are a
 * chain of rounding ties: an offset d between two running sums becomes u = 2^k d (k <= the
 * mantissa width) by adding u/2 - d (the sums now u/2 - d and u/2), then W = u (2^(p-1) + 1)
 * (ulp u, W/u odd: the first rounds down to W, the second is a tie and rounds to even, W + u),
 * then -W (0 and u); after 19 such steps (double; 5 float) d is half an ulp of REAL_MAX, and
 * REAL_MAX is added last: finite for the sum from 0, +inf for a sum 1 higher.  The diagonal is
 * positive (1 where nothing else lands), the trace finite, and the certificate (chol_pd) not
 * due (one update since init).  Kills the check's sum started at 1 instead of 0 (its first
 * partial sum is 1 higher, so it overflows: the covariance is reset, IJC_RLS_COV_RESET). */
static void test_rls_full_sum_check_keeps_finite_sum(void)
{
    static ijc_rls_t r;
    static real_t F0[NF * NF];
    ijc_rls_cfg_t c;
    real_t phi[NF], so = (real_t)0.0, d = (real_t)1.0, y = (real_t)1.0, eps = (real_t)0.0;
    const int target = EXP_R - MANT_R - 1;   /* half an ulp of REAL_MAX = 2^target */
    int dexp = 0, pos = 0, i, same = 1;
    uint32_t f;
    ijc_rls_cfg_default(&c);
    c.n = NF;
    c.lambda = (real_t)1.0;
    c.sigma = (real_t)1.0;
    c.reset_sigma = (real_t)1.0;
    c.b0_index = -1;
    c.bound = IJC_RLS_BOUND_NONE;
    c.dead_zone = (real_t)0.0;
    c.fact = IJC_RLS_FACT_FULL;
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init n 12");
    memset(F0, 0, sizeof F0);
    while (dexp < target) {
        int k = target - dexp < MANT_R ? target - dexp : MANT_R;
        real_t u = (real_t)ldexp((double)d, k);
        real_t W = u * ((real_t)ldexp(1.0, MANT_R - 1) + (real_t)1.0);
        put(F0, &pos, (u / (real_t)2.0 - d) - so, d, &so);
        put(F0, &pos, W, d, &so);
        put(F0, &pos, -W, u, &so);
        d = u;
        dexp += k;
    }
    put(F0, &pos, (real_t)MAX_R, (real_t)1.0, &so);
    while (pos < NF * (NF + 1) / 2) {
        int i0 = 0, k = pos;
        while (k >= NF - i0) { k -= NF - i0; ++i0; }
        put(F0, &pos, k == 0 ? (real_t)1.0 : (real_t)0.0, (real_t)1.0, &so);
    }
    CHECK(so == (real_t)MAX_R, "the entries sum to REAL_MAX row by row: %g", (double)so);
    memcpy(r.st.F, F0, sizeof F0);
    for (i = 0; i < NF; ++i) phi[i] = (real_t)0.0;
    f = ijc_rls_update(&r, phi, y, &eps);
    CHECK(f == IJC_RLS_UPDATED, "flags 0x%x (expected IJC_RLS_UPDATED 0x%x, no reset)", (unsigned)f,
          (unsigned)IJC_RLS_UPDATED);
    for (i = 0; i < NF * NF; ++i) same = same && r.st.F[i] == F0[i];
    CHECK(same, "F kept entry for entry");
    CHECK(isfinite((double)r.st.trace) && r.st.trace > (real_t)0.0, "trace finite: %g",
          (double)r.st.trace);
}

int main(void)
{
    test_rls_full_sum_check_keeps_finite_sum();
    printf("test_mutants_rls (%s): %ld passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
