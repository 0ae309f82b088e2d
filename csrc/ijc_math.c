/* ijc_math.c -- elementary functions from + - * / only, so that every target
 * (host glibc, the firmware's libm) computes the same bits: the VSA block's
 * growth factors and the adaptive loop's crude initial model use them. */
#include "ijc_internal.h"

#define IJC_LN2    R(0.693147180559945309417)

#ifdef IJC_REAL_FLOAT
#define IJC_EXP_TERMS 9            /* |r| <= ln2/2: 0.347^10 / 10! < FLT_EPSILON / 1000 */
#define IJC_EXP_XMAX  R(104.0)     /* e^104 overflows float; |k| <= 151 */
#define IJC_LN2HI     R(6.9314575195e-1)   /* 0x3f317200: k * LN2HI exact for |k| < 2^9 */
#define IJC_LN2LO     R(1.4286067653e-6)
#else
#define IJC_EXP_TERMS 15           /* 0.347^16 / 16! < DBL_EPSILON / 1000 */
#define IJC_EXP_XMAX  R(750.0)     /* e^750 overflows double; |k| <= 1083 */
#define IJC_LN2HI     R(6.93147180369123816490e-01)   /* 21 trailing zero bits */
#define IJC_LN2LO     R(1.90821492927058770002e-10)
#endif

/* e^x from + - * / only, identical on every target (the libm expf/coshf of
 * the host and of the firmware differ in the last bit): x = k ln2 + r,
 * |r| <= ln2/2 (Cody-Waite), e^r by its Taylor series, then k exact
 * doublings/halvings (overflow -> inf, underflow -> 0, caught by the callers'
 * finiteness checks).  A non-finite x is returned as is. */
real_t ijc_exp(real_t x)
{
    real_t r, e;
    int k, i;
    if (!ijc_finite(x)) return x;
    if (x > IJC_EXP_XMAX) x = IJC_EXP_XMAX;
    if (x < -IJC_EXP_XMAX) x = -IJC_EXP_XMAX;
    k = (int)(x / IJC_LN2 + (x >= R(0.0) ? R(0.5) : R(-0.5)));
    r = (x - (real_t)k * IJC_LN2HI) - (real_t)k * IJC_LN2LO;
    e = R(1.0);
    for (i = IJC_EXP_TERMS; i >= 1; --i) e = R(1.0) + e * r / (real_t)i;
    for (; k > 0; --k) e *= R(2.0);
    for (; k < 0; ++k) e *= R(0.5);
    return e;
}

