/*
 * libm_min.c -- float-only expf/sinf/cosf/sinhf/coshf for the firmware.
 *
 * Classic fdlibm/musl single-precision algorithms (Cody-Waite argument
 * reduction + minimax polynomials), written with float constants only so that
 * no double-precision arithmetic exists in the image.  Accuracy: <= 1 ulp over
 * the arguments ijc_svf_init uses (|x| < ~88 for expf, |x| < pi for sin/cos).
 * They are NOT bit-identical to glibc's (host) implementations in every case:
 * the ZOH discretization of the SVF can therefore differ from the host float
 * build by a few ulps in its coefficients (see docs/porting.md).
 */
#include <stdint.h>
#include "math.h"

typedef union { float f; uint32_t u; } fbits_t;

#undef sqrtf
#undef fabsf
float fabsf(float x) { return __builtin_fabsf(x); }
float sqrtf(float x)
{
    float r;
    __asm__("vsqrt.f32 %0, %1" : "=t"(r) : "t"(x));
    return r;
}

float scalbnf(float x, int n)
{
    fbits_t u;
    if (n > 127) {
        x *= 0x1p127f; n -= 127;
        if (n > 127) { x *= 0x1p127f; n -= 127; if (n > 127) n = 127; }
    } else if (n < -126) {
        x *= 0x1p-126f * 0x1p24f; n += 126 - 24;
        if (n < -126) { x *= 0x1p-126f * 0x1p24f; n += 126 - 24; if (n < -126) n = -126; }
    }
    u.u = (uint32_t)(0x7f + n) << 23;
    return x * u.f;
}

float expf(float x)
{
    static const float half[2] = { 0.5f, -0.5f };
    static const float ln2hi = 6.9314575195e-1f;   /* 0x3f317200 */
    static const float ln2lo = 1.4286067653e-6f;   /* 0x35bfbe8e */
    static const float invln2 = 1.4426950216e+0f;  /* 0x3fb8aa3b */
    static const float P1 = 1.6666625440e-1f;
    static const float P2 = -2.7667332906e-3f;
    fbits_t b;
    float hi, lo, c, xx, y;
    int k, sign;
    uint32_t hx;
    b.f = x;
    hx = b.u & 0x7fffffffu;
    sign = (int)(b.u >> 31);
    if (hx >= 0x42aeac50u) {            /* |x| >= -87.33655 or NaN */
        if (hx > 0x7f800000u) return x; /* NaN */
        if (hx >= 0x42b17218u && !sign) return x * 0x1p127f;  /* overflow -> inf */
        if (sign && hx >= 0x42cff1b5u) return 0.0f;          /* underflow */
    }
    if (hx > 0x3eb17218u) {             /* |x| > 0.5 ln2 */
        if (hx > 0x3f851592u) k = (int)(invln2 * x + half[sign]);
        else k = 1 - sign - sign;
        hi = x - (float)k * ln2hi;
        lo = (float)k * ln2lo;
        x = hi - lo;
    } else if (hx > 0x39000000u) {      /* |x| > 2^-14 */
        k = 0; hi = x; lo = 0.0f;
    } else {
        return 1.0f + x;
    }
    xx = x * x;
    c = x - xx * (P1 + xx * P2);
    y = 1.0f + (x * c / (2.0f - c) - lo + hi);
    return k == 0 ? y : scalbnf(y, k);
}

/* kernels on [-pi/4, pi/4] (fdlibm k_sinf / k_cosf, float coefficients) */
static float k_sinf(float x)
{
    static const float S1 = -1.6666667163e-01f, S2 = 8.3333337680e-03f,
                       S3 = -1.9841270114e-04f, S4 = 2.7557314297e-06f,
                       S5 = -2.5050759689e-08f, S6 = 1.5896910177e-10f;
    float z = x * x, v = z * x;
    float r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    return x + v * (S1 + z * r);
}

static float k_cosf(float x)
{
    static const float C1 = 4.1666667908e-02f, C2 = -1.3888889225e-03f,
                       C3 = 2.4801587642e-05f, C4 = -2.7557314297e-07f,
                       C5 = 2.0875723372e-09f, C6 = -1.1359647598e-11f;
    float z = x * x;
    float r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    fbits_t b;
    b.f = x;
    if ((b.u & 0x7fffffffu) < 0x3e99999au) {   /* |x| < 0.3 */
        return 1.0f - (0.5f * z - z * r);
    } else {
        float qx, hz, a;
        if ((b.u & 0x7fffffffu) > 0x3f480000u) qx = 0.28125f;   /* |x| > 0.78125 */
        else { fbits_t q; q.u = (b.u & 0x7fffffffu) - 0x01000000u; qx = q.f; } /* x/4 */
        hz = 0.5f * z - qx;
        a = 1.0f - qx;
        return a - (hz - z * r);
    }
}

/* x = n pi/2 + r, |r| <= pi/4; three-part Cody-Waite, adequate for |x| < 2^13 */
static int rem_pio2f(float x, float *r)
{
    static const float invpio2 = 6.3661974669e-01f;
    static const float pio2_1 = 1.5707855225e+00f;   /* first 17 bits of pi/2 */
    static const float pio2_2 = 1.0804334124e-05f;   /* next 17 bits */
    static const float pio2_3 = 6.0770999344e-11f;   /* rest */
    float fn;
    int n;
    if (__builtin_fabsf(x) <= 7.8539818525e-01f) { *r = x; return 0; }
    n = (int)(x * invpio2 + (x < 0.0f ? -0.5f : 0.5f));
    fn = (float)n;
    *r = ((x - fn * pio2_1) - fn * pio2_2) - fn * pio2_3;
    return n;
}

float sinf(float x)
{
    float r;
    int n;
    if (!__builtin_isfinite(x)) return x - x;
    n = rem_pio2f(x, &r);
    switch (n & 3) {
    case 0: return k_sinf(r);
    case 1: return k_cosf(r);
    case 2: return -k_sinf(r);
    default: return -k_cosf(r);
    }
}

float cosf(float x)
{
    float r;
    int n;
    if (!__builtin_isfinite(x)) return x - x;
    n = rem_pio2f(x, &r);
    switch (n & 3) {
    case 0: return k_cosf(r);
    case 1: return -k_sinf(r);
    case 2: return -k_cosf(r);
    default: return k_sinf(r);
    }
}

float sinhf(float x)
{
    float a = __builtin_fabsf(x), t, y;
    if (!__builtin_isfinite(x)) return x;
    if (a < 1.0f) {   /* odd Taylor series, truncation < 2e-10 relative */
        float z = x * x;
        return x + x * z * (1.0f / 6.0f + z * (1.0f / 120.0f + z * (1.0f / 5040.0f +
               z * (1.0f / 362880.0f + z * (1.0f / 39916800.0f)))));
    }
    t = expf(a);
    y = 0.5f * (t - 1.0f / t);
    return x < 0.0f ? -y : y;
}

float coshf(float x)
{
    float t = expf(__builtin_fabsf(x));
    return 0.5f * (t + 1.0f / t);
}
