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

/* n parameters, lambda, sigma = reset_sigma = s, no projection, no dead zone, bound NONE, the
 * given factorisation (float defaults to UD, double to FULL: every case sets it) */
static void cfg_of(ijc_rls_cfg_t *c, uint32_t n, real_t lambda, real_t s, ijc_rls_fact_t fact)
{
    ijc_rls_cfg_default(c);
    c->n = n;
    c->lambda = lambda;
    c->sigma = s;
    c->reset_sigma = s;
    c->b0_index = -1;
    c->bound = IJC_RLS_BOUND_NONE;
    c->dead_zone = (real_t)0.0;
    c->fact = fact;
}

/* ijc_rls_reset of a block whose init failed (cfg.n = 0, never copied from a valid config)
 * writes nothing: theta, F, the counters and theta0 stay byte for byte.  Kills ijc_rls.c
 * mutant 1467 (line 130, the n range check of reset dropped: it zeroes theta and F, sets
 * pd_growth 1 and the counters 0). */
static void test_rls_reset_of_failed_init_writes_nothing(void)
{
    static ijc_rls_t r, before;
    ijc_rls_cfg_t c;
    real_t th[3] = {(real_t)1.5, (real_t)-2.0, (real_t)4.0};
    int i;
    memset(&r, 0, sizeof r);
    cfg_of(&c, 0u, (real_t)1.0, (real_t)1.0, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_init(&r, &c, th) == IJC_E_RLS_N, "init with n 0 fails");
    for (i = 0; i < IJC_RLS_MAX; ++i) {
        r.theta0[i] = (real_t)(i + 1);
        r.st.theta[i] = (real_t)(10 + i);
    }
    r.st.F[0] = (real_t)3.0;
    r.st.F[IJC_RLS_MAX + 1] = (real_t)5.0;
    r.st.n_updates = 5u;
    r.st.pd_growth = (real_t)1.75;
    r.st.trace = (real_t)8.0;
    memcpy(&before, &r, sizeof r);
    ijc_rls_reset(&r, NULL);
    CHECK(memcmp(&r, &before, sizeof r) == 0, "reset(NULL) of the unconfigured block changed it");
    ijc_rls_reset(&r, th);
    CHECK(memcmp(&r, &before, sizeof r) == 0, "reset(theta0) of the unconfigured block changed it");
    CHECK_EQ(r.st.theta[0], 10.0, "theta[0] kept");
    CHECK(r.st.n_updates == 5u, "n_updates kept: %u", (unsigned)r.st.n_updates);
}

/* ijc_rls_reset(r, theta0) projects the new estimate: theta0[b0_index] outside
 * [b0_min, b0_max] = [0.5, 2] comes back clamped to the nearer end (the others as given), and
 * the projection of a reset is not counted (the counters are zeroed).  Kills ijc_rls.c mutant
 * 1579 (line 136, the projection of reset commented out: theta[1] would stay 8 and 0.25). */
static void test_rls_reset_projects_the_new_theta0(void)
{
    ijc_rls_t r;
    ijc_rls_cfg_t c;
    const real_t th_init[3] = {(real_t)1.0, (real_t)1.0, (real_t)1.0};
    const real_t hi[3] = {(real_t)4.0, (real_t)8.0, (real_t)-3.0};
    const real_t lo[3] = {(real_t)4.0, (real_t)0.25, (real_t)1.0};
    cfg_of(&c, 3u, (real_t)1.0, (real_t)1.0, IJC_RLS_FACT_FULL);
    c.b0_index = 1;
    c.b0_min = (real_t)0.5;
    c.b0_max = (real_t)2.0;
    CHECK(ijc_rls_init(&r, &c, th_init) == IJC_OK, "init n 3, b0 in [0.5, 2]");
    ijc_rls_reset(&r, hi);
    CHECK_EQ(r.st.theta[0], 4.0, "reset(4, 8, -3): theta[0]");
    CHECK_EQ(r.st.theta[1], 2.0, "reset(4, 8, -3): theta[1] clamped to b0_max");
    CHECK_EQ(r.st.theta[2], -3.0, "reset(4, 8, -3): theta[2]");
    CHECK(r.st.n_projected == 0u, "a reset's projection is not counted: %u", (unsigned)r.st.n_projected);
    ijc_rls_reset(&r, lo);
    CHECK_EQ(r.st.theta[1], 0.5, "reset(4, 0.25, 1): theta[1] clamped to b0_min");
    CHECK_EQ(r.st.theta[2], 1.0, "reset(4, 0.25, 1): theta[2]");
}

/* The SCALE bound of a U-D estimator with a non-trivial U: F = U D U^T with d = (4, 1),
 * u_01 = 1 (written into the state: any positive D with a finite U is a covariance), trace
 * 4 * 1 + 1 * (1 + 1^2) = 6.  lambda 1 and phi = 0 keep the factors as they are (Bierman's
 * update with f = 0: d_j beta r / lambda = d_j, u + k mu = u + 0), so the update's trace is 6 >
 * trace_max = 3: D is scaled by 3 / 6 = 1/2 to (2, 1/2), whose trace 2 + (1/2) (1 + 1) = 3 is
 * within the bound at once (no ulp shrinking, no reset): F = {2, 1, 0, 1/2}, trace 3, covariance
 * [[5/2, 1/2], [1/2, 1/2]], IJC_RLS_COV_RESET, one reset.  All exact in both precisions.
 * Kills ijc_rls.c mutant 1825 (line 161, ud_trace's u_ij^2 read as u_ij F[i n / j] = u_01 d_0:
 * it sums 2 + (1/2) (1 + 2) = 3.5 > 3 after every shrink and resets F to reset_sigma I). */
static void test_rls_ud_scale_bound_with_offdiagonal_u(void)
{
    ijc_rls_t r;
    ijc_rls_cfg_t c;
    real_t phi[2] = {(real_t)0.0, (real_t)0.0}, cov[4];
    uint32_t f;
    cfg_of(&c, 2u, (real_t)1.0, (real_t)1.0, IJC_RLS_FACT_UD);
    c.bound = IJC_RLS_BOUND_SCALE;
    c.trace_max = (real_t)3.0;
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init UD n 2, SCALE, trace_max 3");
    r.st.F[0] = (real_t)4.0;     /* d_0 */
    r.st.F[1] = (real_t)1.0;     /* u_01 */
    r.st.F[2] = (real_t)0.0;
    r.st.F[3] = (real_t)1.0;     /* d_1 */
    r.st.trace = (real_t)6.0;
    f = ijc_rls_update(&r, phi, (real_t)1.0, NULL);
    CHECK(f == (IJC_RLS_UPDATED | IJC_RLS_COV_RESET), "flags 0x%x (expected UPDATED | COV_RESET)",
          (unsigned)f);
    CHECK_EQ(r.st.F[0], 2.0, "d_0 scaled by 1/2");
    CHECK_EQ(r.st.F[1], 1.0, "u_01 unchanged by the scaling");
    CHECK_EQ(r.st.F[2], 0.0, "below the diagonal: 0");
    CHECK_EQ(r.st.F[3], 0.5, "d_1 scaled by 1/2");
    CHECK_EQ(ijc_rls_trace(&r), 3.0, "trace = trace_max after the scaling");
    CHECK(r.st.n_resets == 1u, "one scaling counted: %u", (unsigned)r.st.n_resets);
    ijc_rls_covariance(&r, cov);
    CHECK_EQ(cov[0], 2.5, "F_00 = d_0 + u^2 d_1");
    CHECK_EQ(cov[1], 0.5, "F_01 = u d_1");
    CHECK_EQ(cov[2], 0.5, "F_10 = u d_1");
    CHECK_EQ(cov[3], 0.5, "F_11 = d_1");
}

/* ijc_rls_prepare with a NULL state returns IJC_RLS_REJECTED and writes only the record's
 * flags and eps (0), as it does for NULL r and NULL phi.  Kills ijc_rls.c mutant 2450 (line
 * 230, the st check dropped: it reads st->theta through NULL). */
static void test_rls_prepare_null_state(void)
{
    ijc_rls_t r;
    ijc_rls_cfg_t c;
    ijc_rls_upd_t u;
    real_t phi[2] = {(real_t)1.0, (real_t)2.0};
    cfg_of(&c, 2u, (real_t)1.0, (real_t)1.0, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init n 2");
    memset(&u, 0, sizeof u);
    u.eps = (real_t)7.0;
    CHECK(ijc_rls_prepare(&r, NULL, phi, (real_t)1.0, &u) == IJC_RLS_REJECTED, "prepare(st NULL)");
    CHECK(u.flags == IJC_RLS_REJECTED, "record flags 0x%x", (unsigned)u.flags);
    CHECK_EQ(u.eps, 0.0, "record eps 0");
    CHECK(ijc_rls_prepare(NULL, &r.st, phi, (real_t)1.0, &u) == IJC_RLS_REJECTED, "prepare(r NULL)");
    CHECK(ijc_rls_prepare(&r, &r.st, NULL, (real_t)1.0, &u) == IJC_RLS_REJECTED, "prepare(phi NULL)");
    CHECK(ijc_rls_prepare(&r, &r.st, phi, (real_t)1.0, NULL) == IJC_RLS_REJECTED, "prepare(upd NULL)");
}

/* A new estimate that overflows is rejected, theta and F kept: n 1, F = 16, phi = 1/4, y =
 * REAL_MAX (theta 0): s = 16 / 16 = 1, g = 4, q = eps / (1 + s) = REAL_MAX / 2, so theta + g q
 * = 2 REAL_MAX = +inf while every intermediate before it (eps, g, s, lambda + s, q) is finite.
 * The sample is IJC_RLS_REJECTED (eps recorded as 0, one rejection), theta stays 0 and F 16,
 * for both factorisations.  Kills ijc_rls.c mutant 3000 (line 285, the finite check of the new
 * theta dropped: the sample commits theta = +inf with IJC_RLS_UPDATED). */
static void test_rls_overflowing_theta_is_rejected(void)
{
    static const ijc_rls_fact_t facts[2] = {IJC_RLS_FACT_FULL, IJC_RLS_FACT_UD};
    int k;
    for (k = 0; k < 2; ++k) {
        ijc_rls_t r;
        ijc_rls_cfg_t c;
        real_t phi[1] = {(real_t)0.25}, eps = (real_t)-1.0;
        uint32_t f;
        cfg_of(&c, 1u, (real_t)1.0, (real_t)16.0, facts[k]);
        CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init n 1 sigma 16 (fact %d)", k);
        f = ijc_rls_update(&r, phi, (real_t)MAX_R, &eps);
        CHECK(f == IJC_RLS_REJECTED, "fact %d: flags 0x%x (expected IJC_RLS_REJECTED)", k, (unsigned)f);
        CHECK_EQ(r.st.theta[0], 0.0, "theta kept");
        CHECK_EQ(r.st.F[0], 16.0, "F kept");
        CHECK_EQ(ijc_rls_trace(&r), 16.0, "trace kept");
        CHECK_EQ(eps, 0.0, "eps of a rejected sample: 0");
        CHECK(r.st.n_rejected == 1u && r.st.n_updates == 0u, "fact %d: one rejection, no update", k);
    }
}

/* The cheap positive-definiteness check of the FULL update (every update: diagonal > 0) acts
 * when the certificate is not due: F = [[1, 2], [2, 1]] (finite, symmetric, diagonal > 0, but
 * indefinite: what round-off can leave of a near-singular F), lambda 1, phi = (1, 0): g = (1, 2),
 * s = 1, lambda + s = 2 (the growth bound 2 is not exceeded, one update since init: no
 * certificate), and the new F_11 = 1 - 2 * 2 / 2 = -1.  The update is kept for theta (eps 1,
 * q = 1 / 2: theta = (1/2, 1)) and F is reset to reset_sigma I = I (IJC_RLS_NOT_PD |
 * IJC_RLS_COV_RESET, trace 2).  Kills ijc_rls.c mutant 3174 (line 320, the diagonal test
 * replaced by continue: F = [[1/2, 1], [1, -1]] is kept with a negative diagonal). */
static void test_rls_full_negative_diagonal_resets(void)
{
    ijc_rls_t r;
    ijc_rls_cfg_t c;
    real_t phi[2] = {(real_t)1.0, (real_t)0.0};
    uint32_t f;
    cfg_of(&c, 2u, (real_t)1.0, (real_t)1.0, IJC_RLS_FACT_FULL);
    CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init FULL n 2");
    r.st.F[0] = (real_t)1.0;
    r.st.F[1] = (real_t)2.0;
    r.st.F[2] = (real_t)2.0;
    r.st.F[3] = (real_t)1.0;
    r.st.trace = (real_t)2.0;
    f = ijc_rls_update(&r, phi, (real_t)1.0, NULL);
    CHECK(f == (IJC_RLS_UPDATED | IJC_RLS_NOT_PD | IJC_RLS_COV_RESET),
          "flags 0x%x (expected UPDATED | NOT_PD | COV_RESET)", (unsigned)f);
    CHECK_EQ(r.st.F[0], 1.0, "F reset: F_00");
    CHECK_EQ(r.st.F[1], 0.0, "F reset: F_01");
    CHECK_EQ(r.st.F[2], 0.0, "F reset: F_10");
    CHECK_EQ(r.st.F[3], 1.0, "F reset: F_11");
    CHECK_EQ(ijc_rls_trace(&r), 2.0, "trace of I");
    CHECK_EQ(r.st.theta[0], 0.5, "theta_0 = g_0 q");
    CHECK_EQ(r.st.theta[1], 1.0, "theta_1 = g_1 q");
    CHECK(r.st.n_resets == 1u, "one reset: %u", (unsigned)r.st.n_resets);
}

/* The covariance bound acts only above trace_max: n 1, sigma = reset_sigma = 1, lambda 1/2,
 * phi = 0 (s = 0, the update only divides F by lambda): F = 2 = trace_max exactly.  RESET and
 * SCALE both leave F = 2 and the flags IJC_RLS_UPDATED (no reset counted), for both
 * factorisations (U-D: d = 1 * (1/2) * 2 * 2 = 2).  Kills ijc_rls.c mutant 4285 (line 449,
 * tr >= trace_max: RESET sets F = 1, SCALE multiplies by 2 / 2 = 1 but flags COV_RESET and
 * counts it). */
static void test_rls_bound_not_at_equality(void)
{
    static const ijc_rls_fact_t facts[2] = {IJC_RLS_FACT_FULL, IJC_RLS_FACT_UD};
    static const ijc_rls_bound_t bounds[2] = {IJC_RLS_BOUND_RESET, IJC_RLS_BOUND_SCALE};
    int k, b;
    for (k = 0; k < 2; ++k)
        for (b = 0; b < 2; ++b) {
            ijc_rls_t r;
            ijc_rls_cfg_t c;
            real_t phi[1] = {(real_t)0.0};
            uint32_t f;
            cfg_of(&c, 1u, (real_t)0.5, (real_t)1.0, facts[k]);
            c.bound = bounds[b];
            c.trace_max = (real_t)2.0;
            CHECK(ijc_rls_init(&r, &c, NULL) == IJC_OK, "init n 1 lambda 1/2 trace_max 2");
            f = ijc_rls_update(&r, phi, (real_t)1.0, NULL);
            CHECK(f == IJC_RLS_UPDATED, "fact %d bound %d: flags 0x%x (expected IJC_RLS_UPDATED)", k,
                  (int)bounds[b], (unsigned)f);
            CHECK_EQ(r.st.F[0], 2.0, "F = sigma / lambda = trace_max, kept");
            CHECK_EQ(ijc_rls_trace(&r), 2.0, "trace 2");
            CHECK(r.st.n_resets == 0u, "no reset counted: %u", (unsigned)r.st.n_resets);
        }
}

int main(void)
{
    test_rls_full_sum_check_keeps_finite_sum();
    test_rls_reset_of_failed_init_writes_nothing();
    test_rls_reset_projects_the_new_theta0();
    test_rls_ud_scale_bound_with_offdiagonal_u();
    test_rls_prepare_null_state();
    test_rls_overflowing_theta_is_rejected();
    test_rls_full_negative_diagonal_resets();
    test_rls_bound_not_at_equality();
    printf("test_mutants_rls (%s): %ld passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
