/*
 * tests/c/test_mutants_svf.c -- cases for csrc/ijc_svf.c written because mutants of it survived
 * the other drivers (`make mutate-c`, tools/mutation/).
 *
 * The strongly overdamped ZOH branch of expm_svf (zeta wn T > 20: the two real modes used
 * directly) against an independent exp(A T): scaling and squaring of the Taylor series in long
 * double.  The configuration is chosen so that the fast mode's e^{p2 T} (about e^-41) still
 * matters in Ad[0][0] at the precision's tolerance: its term e2 p1 / d differs from a wrong
 * e2 / p1 / d by e2 / wn^2 relative (1.6e-8 in double with wn 1e-5, 1.6e-4 in float with
 * wn 1e-7).
 * Built and run by `make sanitize` (ASan + UBSan, double and float; mk/mutate.mk) and linked
 * without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 */
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include "ijc_rt.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#define WN 1e-7
/* float: the closed form's exp, the divisions by d = 2r and the products, a few ulps each;
 * measured max relative error (IJC_SHOW_ERR) 1.1e-6 (Ad[1][1]); 1e-5 allowed, 16x below the
 * 1.6e-4 a wrong fast-mode term gives */
#define REL_TOL 1e-5
#define TUSTIN_TOL 1e-5   /* ~10 float operations: measured worst 1.5e-7 (IJC_SHOW_ERR) */
#else
#define PREC_NAME "double"
#define WN 1e-5
/* double: measured max 3.5e-16 (IJC_SHOW_ERR); 1e-12 allowed, 1.6e4 x below a wrong term */
#define REL_TOL 1e-12
#define TUSTIN_TOL 1e-13  /* ~10 double operations: measured worst 2.2e-16 (IJC_SHOW_ERR) */
#endif

/* exp(M) of a 2x2 by scaling and squaring: M / 2^s with ||M|| / 2^s < 1/16, Taylor to 20
 * terms (remainder < (1/16)^21 / 21!), s squarings, all in long double */
static void expm2(const long double M[2][2], long double E[2][2])
{
    long double S[2][2], P[2][2], T[2][2], nrm = 0.0L, sc = 1.0L;
    int s = 0, i, j, k, n;
    for (i = 0; i < 2; ++i)
        for (j = 0; j < 2; ++j)
            if (fabsl(M[i][j]) > nrm) nrm = fabsl(M[i][j]);
    while (2.0L * nrm / sc > 0.0625L) { sc *= 2.0L; ++s; }
    for (i = 0; i < 2; ++i)
        for (j = 0; j < 2; ++j) {
            S[i][j] = M[i][j] / sc;
            E[i][j] = (i == j) ? 1.0L : 0.0L;
            P[i][j] = E[i][j];
        }
    for (n = 1; n <= 20; ++n) {          /* P = S^n / n!, E += P */
        for (i = 0; i < 2; ++i)
            for (j = 0; j < 2; ++j)
                T[i][j] = (P[i][0] * S[0][j] + P[i][1] * S[1][j]) / (long double)n;
        for (i = 0; i < 2; ++i)
            for (j = 0; j < 2; ++j) {
                P[i][j] = T[i][j];
                E[i][j] += P[i][j];
            }
    }
    for (k = 0; k < s; ++k) {
        for (i = 0; i < 2; ++i)
            for (j = 0; j < 2; ++j)
                T[i][j] = E[i][0] * E[0][j] + E[i][1] * E[1][j];
        for (i = 0; i < 2; ++i)
            for (j = 0; j < 2; ++j) E[i][j] = T[i][j];
    }
}

static void test_svf_zoh_strongly_overdamped(void)
{
    const double T = 0.01, wn = WN, zeta = 20.5 / (WN * 0.01);   /* zeta wn T = 20.5 */
    ijc_svf_cfg_t c;
    ijc_svf_t f;
    long double M[2][2], E[2][2];
    double k0, k1;
    int a, b;
    ijc_svf_cfg_default(&c);
    c.wn = (real_t)wn; c.zeta = (real_t)zeta; c.T = (real_t)T; c.disc = IJC_SVF_ZOH;
    CHECK(ijc_svf_init(&f, &c) == IJC_OK, "svf_init zoh zeta %g wn %g", zeta, wn);
    /* the reference from the stored (rounded) wn, zeta, T, as the filter sees them */
    k0 = (double)c.wn * (double)c.wn;
    k1 = 2.0 * (double)c.zeta * (double)c.wn;
    M[0][0] = 0.0L;                       M[0][1] = (long double)c.T;
    M[1][0] = -(long double)k0 * c.T;     M[1][1] = -(long double)k1 * c.T;
    expm2(M, E);
    for (a = 0; a < 2; ++a)
        for (b = 0; b < 2; ++b) {
            double ref = (double)E[a][b], got = (double)f.Ad[a][b];
            double err = fabs(got - ref) / fabs(ref);
            if (getenv("IJC_SHOW_ERR")) printf("Ad[%d][%d] %.17g ref %.17g rel %.2g\n", a, b, got, ref, err);
            CHECK(err <= REL_TOL, "strongly overdamped Ad[%d][%d] = %.17g, expm %.17g (rel %.3g)",
                      a, b, got, ref, err);
        }
}

/* Tustin against the Cayley form of the bilinear map: Ad = 2 (I - A h)^-1 - I (the code
 * computes (I - A h)^-1 (I + A h)), Bd = (I - A h)^-1 B T, Cd = C (I - A h)^-1,
 * Dd = D + C Bd / 2, h = T/2, in long double.  Scale: max(|ref|, 1) per entry (Cd[2] ~ k0). */
static void test_svf_tustin_cayley(void)
{
    static const double cases[][3] = {{100.0, 0.7, 0.01}, {30.0, 2.5, 0.002}, {250.0, 0.2, 0.004}};
    size_t n;
    for (n = 0; n < sizeof cases / sizeof cases[0]; ++n) {
        ijc_svf_cfg_t c;
        ijc_svf_t f;
        long double k0, k1, h, det, Mi[2][2], Ad[2][2], Bd[2], Cd[3][2], Dd[3], C[3][2];
        double worst = 0.0;
        int i, j;
        ijc_svf_cfg_default(&c);
        c.wn = (real_t)cases[n][0]; c.zeta = (real_t)cases[n][1]; c.T = (real_t)cases[n][2];
        c.disc = IJC_SVF_TUSTIN;
        CHECK(ijc_svf_init(&f, &c) == IJC_OK, "svf_init tustin case %zu", n);
        k0 = (long double)c.wn * c.wn;
        k1 = 2.0L * c.zeta * c.wn;
        h = 0.5L * c.T;
        /* I - A h = [[1, -h], [k0 h, 1 + k1 h]] */
        det = (1.0L + k1 * h) + k0 * h * h;
        Mi[0][0] = (1.0L + k1 * h) / det; Mi[0][1] = h / det;
        Mi[1][0] = -k0 * h / det;         Mi[1][1] = 1.0L / det;
        for (i = 0; i < 2; ++i)
            for (j = 0; j < 2; ++j) Ad[i][j] = 2.0L * Mi[i][j] - (i == j ? 1.0L : 0.0L);
        for (i = 0; i < 2; ++i) Bd[i] = Mi[i][1] * k0 * c.T;   /* B = [0, k0] */
        C[0][0] = 1.0L; C[0][1] = 0.0L; C[1][0] = 0.0L; C[1][1] = 1.0L; C[2][0] = -k0; C[2][1] = -k1;
        for (i = 0; i < 3; ++i) {
            for (j = 0; j < 2; ++j) Cd[i][j] = C[i][0] * Mi[0][j] + C[i][1] * Mi[1][j];
            Dd[i] = (i == 2 ? k0 : 0.0L) + 0.5L * (C[i][0] * Bd[0] + C[i][1] * Bd[1]);
        }
#define SVF_CMP(got, ref, what)                                                                  \
        do {                                                                                     \
            double r_ = (double)(ref), g_ = (double)(got);                                       \
            double e_ = fabs(g_ - r_) / (fabs(r_) > 1.0 ? fabs(r_) : 1.0);                       \
            if (e_ > worst) worst = e_;                                                          \
            CHECK(e_ <= TUSTIN_TOL, "tustin case %zu %s = %.17g, Cayley %.17g", n, what, g_, r_); \
        } while (0)
        SVF_CMP(f.Ad[0][0], Ad[0][0], "Ad00"); SVF_CMP(f.Ad[0][1], Ad[0][1], "Ad01");
        SVF_CMP(f.Ad[1][0], Ad[1][0], "Ad10"); SVF_CMP(f.Ad[1][1], Ad[1][1], "Ad11");
        SVF_CMP(f.Bd[0], Bd[0], "Bd0"); SVF_CMP(f.Bd[1], Bd[1], "Bd1");
        for (i = 0; i < 3; ++i) {
            SVF_CMP(f.Cd[i][0], Cd[i][0], "Cd_0"); SVF_CMP(f.Cd[i][1], Cd[i][1], "Cd_1");
            SVF_CMP(f.Dd[i], Dd[i], "Dd");
        }
#undef SVF_CMP
        if (getenv("IJC_SHOW_ERR")) printf("tustin case %zu: worst scaled error %.2g\n", n, worst);
    }
}

/* wn^2 T^2 must not underflow (ijc_svf.c: "a filter that never moves"): wn^2 alone is still a
 * positive number, wn^2 T^2 at T = 1e-9 s is 0 */
static void test_svf_wn_underflow(void)
{
    ijc_svf_cfg_t c;
    ijc_svf_cfg_default(&c);
#if IJC_REAL_IS_FLOAT
    c.wn = (real_t)1e-19;    /* wn^2 = 1e-38 > 0, x 1e-18 < 1.4e-45: 0 */
#else
    c.wn = (real_t)1e-154;   /* wn^2 = 1e-308 > 0, x 1e-18 < 4.9e-324: 0 */
#endif
    c.T = (real_t)1e-9;
    CHECK(ijc_svf_validate(&c) == IJC_E_SVF_WN, "wn^2 T^2 underflows: IJC_E_SVF_WN (got %d)", (int)ijc_svf_validate(&c));
    c.T = (real_t)1e-3;      /* wn^2 T^2 = 1e-44 (float: subnormal, > 0) / 1e-314 (double) */
    CHECK(ijc_svf_validate(&c) != IJC_E_SVF_WN, "wn^2 T^2 > 0 passes the wn check");
}

int main(void)
{
    test_svf_zoh_strongly_overdamped();
    test_svf_tustin_cayley();
    test_svf_wn_underflow();
    printf("test_mutants_svf (%s): %ld checks passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
