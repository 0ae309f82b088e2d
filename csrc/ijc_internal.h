/*
 * ijc_internal.h -- private helpers shared by the ijc_rt sources (not installed,
 * not part of the public API).
 */
#ifndef IJC_INTERNAL_H
#define IJC_INTERNAL_H

#include <math.h>
#include "ijc_rt.h"

/* The finite checks (isfinite, x == x) and the fault semantics depend on IEEE
 * arithmetic, which -ffast-math (-ffinite-math-only) lets the compiler assume away. */
#ifdef __FAST_MATH__
#error "ijc_rt: do not compile with -ffast-math: its finite checks need IEEE semantics"
#endif

#ifdef IJC_REAL_FLOAT
#define R(x)        x##f
#define IJC_SQRT    sqrtf
#define IJC_EXP     expf
#define IJC_COS     cosf
#define IJC_SIN     sinf
#define IJC_COSH    coshf
#define IJC_SINH    sinhf
#define IJC_FABS    fabsf
#define IJC_PI      3.14159265f
#define IJC_EPS     1.1920929e-7f   /* FLT_EPSILON */
#define IJC_REAL_MAX 3.40282347e38f /* FLT_MAX */
#else
#define R(x)        x
#define IJC_SQRT    sqrt
#define IJC_EXP     exp
#define IJC_COS     cos
#define IJC_SIN     sin
#define IJC_COSH    cosh
#define IJC_SINH    sinh
#define IJC_FABS    fabs
#define IJC_PI      3.14159265358979323846
#define IJC_EPS     2.220446049250313e-16   /* DBL_EPSILON */
#define IJC_REAL_MAX 1.7976931348623157e308 /* DBL_MAX */
#endif

#define IJC_T_MIN R(1e-9)   /* [s], see ijc_period_ok */

/* "Whatever validates must step" (ijc_rt.h, IJC_E_COEFF): validation bounds
 * every signal of a step for benign inputs (|input| <= 1) by IJC_SIG_MAX, far
 * enough below overflow that sums of a few such terms, and an unlimited
 * integrator over IJC_BENIGN_STEPS samples, stay finite. */
#define IJC_SIG_MAX      (IJC_REAL_MAX * R(5.9604645e-8))   /* REAL_MAX / 2^24 */
#define IJC_BENIGN_STEPS R(65536.0)
#define IJC_OVERSHOOT    R(16.0)     /* bound on |filter output| / |step|, per derivative order */

/* Configuration-time code (defaults, validation, init, resets, gain changes,
 * host-side batch and analysis calls): compiled for size, keeping flash for the
 * hot step (-O2).  Arithmetic is unchanged (no fast-math, no contraction). */
#if defined(__GNUC__) && !defined(__clang__)
#define IJC_COLD __attribute__((cold, optimize("Os")))
#elif defined(__GNUC__)
#define IJC_COLD __attribute__((cold))
#else
#define IJC_COLD
#endif

/* finite test that does not depend on fast-math assumptions */
static inline bool ijc_finite(real_t x) { return isfinite(x) != 0; }
static inline bool ijc_pos_finite(real_t x) { return ijc_finite(x) && x > R(0.0); }
static inline bool ijc_nonneg_finite(real_t x) { return ijc_finite(x) && x >= R(0.0); }
/* the sample period's own domain: finite and >= IJC_T_MIN (1 ns), checked before any
 * coefficient that depends on T, so a T whose powers underflow (1e-310 in double, 1e-45 in
 * float: wn^2 T^2 = 0) is blamed on T, not on the filter */
static inline bool ijc_period_ok(real_t T) { return ijc_finite(T) && T >= IJC_T_MIN; }
/* |x| as the IEEE-754 bit pattern without the sign: for x, y >= 0 (NaN and
 * inf included) the unsigned order of these patterns is the order of |x|, and
 * NaN is above every finite value and inf.  Used for branch-free range checks. */
#ifdef IJC_REAL_FLOAT
typedef uint32_t ijc_bits_t;
#define IJC_SIGN_BIT 0x80000000u
#else
typedef uint64_t ijc_bits_t;
#define IJC_SIGN_BIT 0x8000000000000000u
#endif
static inline ijc_bits_t ijc_mag(real_t x)
{
    union { real_t f; ijc_bits_t u; } v;
    v.f = x;
    return v.u & ~(ijc_bits_t)IJC_SIGN_BIT;
}

/* true when |x| is not below IJC_SIG_MAX (or x is NaN) */
static inline bool ijc_big(real_t x) { return !(IJC_FABS(x) <= IJC_SIG_MAX); }
static inline real_t ijc_clamp(real_t x, real_t lo, real_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* e^x from + - * / only (ijc_math.c): bit-identical on every target; overflow
 * gives inf and underflow 0 (callers check), a non-finite x is returned as is */
real_t ijc_exp(real_t x);

/* A duration t >= 0 [s] as a count of periods T, rounded to nearest with ties
 * up, the same way in float and double: a decimal tie (0.0025 s / 0.001 s =
 * 2.5) is not representable, so q = t / T lands a few ulps either side of it,
 * differently in each precision; a relative slack of 2^-20 (~1e-6, above
 * float's few-ulp error, far below any meaningful fraction of a period) puts
 * every such tie on the same side.  t / T must be below 4e9 (validated). */
static inline uint32_t ijc_count(real_t t, real_t T)
{
    real_t q = t / T;
    return (uint32_t)(q + R(0.5) + q * R(9.5367431640625e-7));
}

/* discretised SVF coefficients (shared by ijc_svf_validate and ijc_svf_init) */
typedef struct {
    real_t Ad[2][2], Bd[2], Cd[3][2], Dd[3];
} ijc_svf_coef_t;
/* computes the coefficients of a field-valid config; false if any is not
 * finite or a benign input could overflow a product of the step */
bool ijc_svf_coef(const ijc_svf_cfg_t *cfg, ijc_svf_coef_t *k);

/* lower end of the b0^ projection interval of a valid adaptive config */
real_t ijc_adapt_b0_floor(const ijc_adapt_cfg_t *cfg, real_t T);

#endif /* IJC_INTERNAL_H */
