/*
 * Minimal freestanding <math.h> for the Cortex-M4F firmware (no newlib).
 *
 * Declares exactly the single-precision subset that csrc/ uses with
 * real_t = float.  No double-precision function is declared on purpose: a
 * double call compiled into the target is an implicit-declaration error under
 * -Werror, so hidden double arithmetic cannot slip in through libm.
 *
 * fabsf / sqrtf map to the FPU instructions (VABS.F32 / VSQRT.F32, correctly
 * rounded, hence bit-identical to the host); expf, cosf, sinf, coshf, sinhf
 * are float-only implementations in libm_min.c (used only by ijc_svf_init
 * for the ZOH discretization, never in a servo step).
 */
#ifndef IJC_FW_MATH_H
#define IJC_FW_MATH_H

#define isfinite(x) __builtin_isfinite(x)
#define isnan(x)    __builtin_isnan(x)
#define isinf(x)    __builtin_isinf(x)
#define INFINITY    __builtin_inff()
#define NAN         __builtin_nanf("")

float fabsf(float x);
float sqrtf(float x);
float expf(float x);
float cosf(float x);
float sinf(float x);
float coshf(float x);
float sinhf(float x);
float scalbnf(float x, int n);

/* -ffreestanding implies -fno-builtin: map the two FPU-native ones explicitly. */
#define fabsf(x) __builtin_fabsf(x)
#define sqrtf(x) __builtin_sqrtf(x)

#endif
