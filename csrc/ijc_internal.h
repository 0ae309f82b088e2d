/*
 * ijc_internal.h -- private helpers shared by the ijc_rt sources (not installed,
 * not part of the public API).
 */
#ifndef IJC_INTERNAL_H
#define IJC_INTERNAL_H

#include <math.h>
#include "ijc_rt.h"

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
#endif

/* finite test that does not depend on fast-math assumptions */
static inline bool ijc_finite(real_t x) { return isfinite(x) != 0; }
static inline bool ijc_pos_finite(real_t x) { return ijc_finite(x) && x > R(0.0); }
static inline bool ijc_nonneg_finite(real_t x) { return ijc_finite(x) && x >= R(0.0); }
static inline real_t ijc_clamp(real_t x, real_t lo, real_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

#endif /* IJC_INTERNAL_H */
