/*
 * tests/c/test_mutants_math.c -- exact-value cases for csrc/ijc_math.c (ijc_exp, the libm-free
 * e^x of the VSA growth factors and the adaptive loop's crude model), written because mutants of
 * it survived the other drivers (`make mutate-c`, tools/mutation/).
 *
 * ijc_exp is internal (csrc/ijc_internal.h), so this driver includes the private header.
 * Built and run by `make sanitize` (ASan + UBSan, double and float; mk/mutate.mk) and linked
 * without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 */
#include <stdio.h>
#include <math.h>
#include <float.h>
#include <stdlib.h>
#include "ijc_internal.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
/* Cody-Waite with a 9-term Taylor series: truncation < FLT_EPSILON/1000 (ijc_math.c), rounding
 * of ~12 float operations: measured max 1 ulp against libm's double exp rounded to float over
 * the arguments below; 1 ulp allowed */
#define ULP_TOL 1.0
#else
#define PREC_NAME "double"
#define ULP_TOL 1.0   /* 15 terms, truncation < DBL_EPSILON/1000; measured max 1 ulp over the arguments below */
#endif

/* |got - want| in units of the last place of want (want a normal real_t) */
static double ulps(real_t got, double want)
{
    real_t w = (real_t)want;
#if IJC_REAL_IS_FLOAT
    real_t up = nextafterf(w, INFINITY);
#else
    real_t up = nextafter(w, INFINITY);
#endif
    return fabs((double)got - (double)w) / ((double)up - (double)w);
}

static void test_exp_accuracy(void)
{
    /* k = round(x / ln2) from -15 to 29: the low part of ln2 (IJC_LN2LO) enters k times, so a
     * wrong low part shows up at |k| >> 1; x = 0.3 (k = 0) checks the series alone */
    static const double xs[] = {0.3, -0.3, 1.0, -1.0, 2.5, 7.0, -7.5, 10.0, -10.0, 20.0, 0.693, 0.35,
                                0.5, 0.9, -0.9, 0.99, -0.99, 1.38, -1.38, 0.1, -0.1};
    size_t i;
    for (i = 0; i < sizeof xs / sizeof xs[0]; ++i) {
        real_t got = ijc_exp((real_t)xs[i]);
        double u = ulps(got, exp(xs[i]));
        if (getenv("IJC_SHOW_ULP")) printf("x %g: %.2f ulp\n", xs[i], u);
        CHECK(u <= ULP_TOL, "ijc_exp(%g) = %.17g, libm %.17g: %.1f ulp", xs[i], (double)got, exp(xs[i]), u);
    }
    CHECK(ijc_exp(R(0.0)) == R(1.0), "e^0 = 1 exactly");
    {
        /* just below overflow: e^x in (REAL_MAX/2, REAL_MAX), so one doubling too many (a loop
         * bound off by one, undone by a halving elsewhere) overflows to inf */
#if IJC_REAL_IS_FLOAT
        const double xb = 88.5;   /* e^88.5 = 2.7e38, FLT_MAX = 3.4e38 */
#else
        const double xb = 709.5;  /* e^709.5 = 1.36e308, DBL_MAX = 1.8e308 */
#endif
        real_t got = ijc_exp((real_t)xb);
        double u = ulps(got, exp(xb));
        if (getenv("IJC_SHOW_ULP")) printf("x %g: %.2f ulp\n", xb, u);
        CHECK(u <= ULP_TOL, "ijc_exp(%g) = %.17g, libm %.17g: %.1f ulp", xb, (double)got, exp(xb), u);
    }
}

/* Correct rounding at given arguments.  ijc_exp exists so that the host float build and the
 * firmware compute bit-identical results (PIL bit identity, docs/porting.md): its bits are part
 * of the product, and these arguments pin them where the reduction or the series is
 * off by one ulp when mutated.  The expected values are not the code's own output: they are
 * e^x correctly rounded to the precision, computed with mpmath at 300 bits (e^x of a nonzero
 * rational is transcendental, so never a rounding tie).  Measured over 9 119 arguments
 * (x = i/64 and 4 000 uniform float x, |x| <= 40), the unmutated ijc_exp is correctly rounded at
 * 90 % (double 8 227, float 8 157), its largest error there 0.98 ulp (double) / 1.05 ulp (float)
 * of the exact value; every argument below is one where it is correctly rounded.  Kills, each in both precisions unless said:
 *   k = round(x / ln2) with +0.5 -> +0.0 or +0.1 (positive x reduced to r in [0, ln2) or
 *     [-0.1 ln2, 0.9 ln2): x = 2.5);  -0.5 -> -0.0 or -0.1 (negative x: x = -0.375, -2.0);
 *   the Taylor/Horner start e = 1 -> 0 (one term fewer, < 0.01 ulp: x = -21.78125 in double,
 *     19.78125 and -7.984375 in float). */
static void test_exp_correctly_rounded(void)
{
    static const struct { double x, want_d, want_f; } cases[] = {
        {2.5, 0x1.85d6fd931e0bbp+3, 0x1.85d6fep+3},
        {-0.375, 0x1.5fe4615e98e8fp-1, 0x1.5fe462p-1},
        {-2.0, 0x1.152aaa3bf81ccp-3, 0x1.152aaap-3},
        {-21.78125, 0x1.7db36bcce56d9p-32, 0x1.7db36cp-32},
        {19.78125, 0x1.73c81227ae34cp+28, 0x1.73c812p+28},
        {-7.984375, 0x1.654c254952670p-12, 0x1.654c26p-12},
    };
    size_t i;
    for (i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
#if IJC_REAL_IS_FLOAT
        const real_t want = (real_t)cases[i].want_f;
#else
        const real_t want = (real_t)cases[i].want_d;
#endif
        real_t got = ijc_exp((real_t)cases[i].x);
        CHECK(got == want, "ijc_exp(%g) = %a, correctly rounded %a", cases[i].x, (double)got,
              (double)want);
    }
}

static void test_exp_non_finite(void)
{
    /* documented: a non-finite x is returned as is (-inf stays -inf, not e^-inf = 0) */
    CHECK(ijc_exp((real_t)INFINITY) == (real_t)INFINITY, "e^inf");
    CHECK(ijc_exp((real_t)-INFINITY) == (real_t)-INFINITY, "-inf returned as is");
    CHECK(isnan(ijc_exp((real_t)NAN)), "NaN returned as is");
}

static void test_exp_clamp(void)
{
    /* |x| beyond IJC_EXP_XMAX is clamped before k = (int)(x / ln2): unclamped, 1e30 / ln2 does
     * not fit an int.  Clamped, e^XMAX overflows to inf and e^-XMAX underflows to 0. */
    CHECK(ijc_exp((real_t)1e30) == (real_t)INFINITY, "e^1e30 = inf: %g", (double)ijc_exp((real_t)1e30));
    CHECK(ijc_exp((real_t)-1e30) == R(0.0), "e^-1e30 = 0: %g", (double)ijc_exp((real_t)-1e30));
    CHECK(ijc_exp(IJC_REAL_MAX) == (real_t)INFINITY, "e^REAL_MAX = inf");
    CHECK(ijc_exp(-IJC_REAL_MAX) == R(0.0), "e^-REAL_MAX = 0");
}

int main(void)
{
    test_exp_accuracy();
    test_exp_correctly_rounded();
    test_exp_non_finite();
    test_exp_clamp();
    printf("test_mutants_math (%s): %ld checks passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
