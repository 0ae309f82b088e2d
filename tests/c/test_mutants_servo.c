/*
 * tests/c/test_mutants_servo.c -- named cases for csrc/ijc_servo.c, written because mutants of it
 * survived the other drivers and the pytest oracle (`make mutate-c`, tools/mutation/).  The
 * comment above each case names the behaviour it pins and the mutant(s) it kills (by what they
 * change, not by line: the file is being reorganised).  The cases call the C API directly
 * (a servo left unconfigured by a failed re-init, reset(NULL): no binding in between).
 *
 * The numbers are exact in both precisions (small dyadic values); the bound thresholds are
 * crossed by factors 1.25 / 0.8, far from any rounding.
 * Built and run by `make sanitize` (ASan + UBSan, double and float; mk/mutate.mk) and linked
 * without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 */
#include <stdio.h>
#include <string.h>
#include <float.h>
#include "ijc_rt.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#define MAX_R FLT_MAX
#else
#define PREC_NAME "double"
#define MAX_R DBL_MAX
#endif
/* IJC_SIG_MAX of csrc/ijc_internal.h: REAL_MAX / 2^24, the bound every benign signal must stay below */
#define SIG_R ((real_t)MAX_R * (real_t)5.9604645e-8)

/* benign_bounds, the acceleration estimate of a position-fed filter: a unit position step gives
 * |acc_est| <= A = IJC_OVERSHOOT (1 + wn^2 + 2 zeta wn^2) (IJC_OVERSHOOT = 16 per derivative
 * order, the second derivative of the filter output is wn^2 (w - x1) - 2 zeta wn x2), and
 * scheme 3 feeds k_ta acc_est into the acceleration loop, so its input bound is
 * X = |u_V| + k_ta A (sat_a off: u_V = K_V (2 K_P k_tp + k_tv V) = 34 here, V = 16 (1 + wn)).
 * wn = 1, zeta = 0.5: A = 16 * 3 = 48.  Every other bound is below X (kp = K_A T_A = 0.1,
 * K_A T = 0.01, sat_u +-10 with clamping: 2 U = 0.22 X + 22), so k_ta A = 1.25 SIG_MAX must be
 * refused (IJC_E_COEFF) and 0.8 SIG_MAX accepted.  Kills the mutants of A's formula
 * (1 + k0 - k1 wn, 1 * k0 + k1 wn, 1 / k0 + k1 wn, 16 + (...): A = 16, 32, 32, 19, all
 * <= 2/3 of 48, so the 1.25 case is accepted by each). */
static void test_servo_benign_bound_acceleration(void)
{
    ijc_servo_cfg_t c;
    ijc_err_t e;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_3;
    c.svf.wn = (real_t)1.0;
    c.svf.zeta = (real_t)0.5;
    c.k_ta = (real_t)1.25 * SIG_R / (real_t)48.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_E_COEFF, "scheme 3, k_ta A = 1.25 SIG_MAX: %d (expected IJC_E_COEFF %d)", (int)e,
          (int)IJC_E_COEFF);
    c.k_ta = (real_t)0.8 * SIG_R / (real_t)48.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_OK, "scheme 3, k_ta A = 0.8 SIG_MAX: %d", (int)e);
    /* the same at zeta = 1 (A = 16 (1 + 1 + 2) = 64): the zeta term counts */
    c.svf.zeta = (real_t)1.0;
    c.k_ta = (real_t)1.25 * SIG_R / (real_t)64.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_E_COEFF, "zeta 1, k_ta A = 1.25 SIG_MAX: %d", (int)e);
    c.k_ta = (real_t)0.8 * SIG_R / (real_t)64.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_OK, "zeta 1, k_ta A = 0.8 SIG_MAX: %d", (int)e);
}

/* reset: the integrator and the limiter memories start at 0 clamped into their limits, i.e. at
 * the nearest limit when the limits exclude 0 (an actuator that only pushes one way, sat_u in
 * [-2, -1] V; a velocity reference limited to [-2, -1] rad/s).  The integrator must start
 * inside the limits clamping anti-windup keeps it in; scheme 1 with zero error commands that
 * integrator (x = k_tp e = 0: u_unsat = kp x + I + ki x = I = -1).  Kills the swapped clamp
 * arguments of the reset's limiter clamp (clamp(lo, 0, hi) gives 0 for lo < 0, whatever hi). */
static void test_servo_reset_clamps_into_limits(void)
{
    static ijc_servo_t s;
    ijc_servo_cfg_t c;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    uint32_t st;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_2;
    c.aw = IJC_AW_CLAMP;
    c.sat_u.enabled = true;
    c.sat_u.lo = (real_t)-2.0;
    c.sat_u.hi = (real_t)-1.0;
    c.sat_v.enabled = true;
    c.sat_v.lo = (real_t)-2.0;
    c.sat_v.hi = (real_t)-1.0;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init scheme 2, sat_u and sat_v in [-2, -1]");
    ijc_servo_reset(&s, (real_t)0.5);
    CHECK(s.st.pi.I == (real_t)-1.0, "integrator starts at the nearest limit -1: %.9g",
          (double)s.st.pi.I);
    CHECK(s.st.sat_u.y_prev == (real_t)-1.0 && s.st.sat_v.y_prev == (real_t)-1.0,
          "limiter memories at -1: u %.9g v %.9g", (double)s.st.sat_u.y_prev,
          (double)s.st.sat_v.y_prev);
    c.scheme = IJC_SCHEME_1;
    c.sat_v.enabled = false;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init scheme 1, sat_u in [-2, -1]");
    memset(&in, 0, sizeof in);
    in.pos = (real_t)0.5;
    in.pos_d = (real_t)0.5;
    st = ijc_servo_step(&s, &in, &out);
    CHECK((st & IJC_ST_FAULT_ANY) == 0u, "status 0x%x", (unsigned)st);
    CHECK(out.u_unsat == (real_t)-1.0 && out.u == (real_t)-1.0,
          "zero error: the command is the integrator: u_unsat %.9g u %.9g", (double)out.u_unsat,
          (double)out.u);
}

/* reset leaves an unconfigured servo alone: after a failed re-init the latched FAULT_CONFIG
 * survives a reset (a refused configuration is not cleared by resetting), and a NULL servo is
 * ignored.  Kills the dropped `!s || !s->ok` return of ijc_servo_reset (the fault latch is
 * cleared, and reset(NULL) dereferences NULL). */
static void test_servo_reset_unconfigured(void)
{
    static ijc_servo_t s;
    ijc_servo_cfg_t c;
    ijc_servo_cfg_default(&c);
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init");
    c.T = (real_t)-1.0;
    CHECK(ijc_servo_init(&s, &c) == IJC_E_T, "re-init with T = -1 fails");
    CHECK(!s.ok && s.st.fault == IJC_ST_FAULT_CONFIG, "unconfigured, FAULT_CONFIG latched: 0x%x",
          (unsigned)s.st.fault);
    s.st.pos_last = (real_t)0.25;
    ijc_servo_reset(&s, (real_t)0.5);
    CHECK(s.st.fault == IJC_ST_FAULT_CONFIG, "reset keeps FAULT_CONFIG: 0x%x", (unsigned)s.st.fault);
    CHECK(s.st.pos_last == (real_t)0.25, "reset leaves the state alone: pos_last %.9g",
          (double)s.st.pos_last);
    ijc_servo_reset(NULL, (real_t)0.5);
    ++n_pass;   /* reached: reset(NULL) returned */
}

/* set_gains on a servo whose re-init failed: IJC_E_GAINS, and it stays unconfigured -- even
 * with a config of the same structure as its last good one (its coefficients are still there:
 * a failed init only clears ok).  Kills the dropped `!s->ok` test of ijc_servo_set_gains (the
 * structure comparison then passes and the servo comes back to life, IJC_OK). */
static void test_servo_set_gains_after_failed_init(void)
{
    static ijc_servo_t s;
    ijc_servo_cfg_t c, bad;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    ijc_err_t e;
    uint32_t st;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_2;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init");
    bad = c;
    bad.K_V = (real_t)-1.0;
    CHECK(ijc_servo_init(&s, &bad) == IJC_E_K_V, "re-init with K_V = -1 fails");
    c.K_V = c.K_V * (real_t)1.5;
    memset(&in, 0, sizeof in);
    e = ijc_servo_set_gains(&s, &c, &in);
    CHECK(e == IJC_E_GAINS, "set_gains after a failed init: %d (expected IJC_E_GAINS %d)", (int)e,
          (int)IJC_E_GAINS);
    CHECK(!s.ok, "still unconfigured");
    st = ijc_servo_step(&s, &in, &out);
    CHECK(st & IJC_ST_FAULT_CONFIG, "step: FAULT_CONFIG 0x%x", (unsigned)st);
}

int main(void)
{
    test_servo_benign_bound_acceleration();
    test_servo_reset_clamps_into_limits();
    test_servo_reset_unconfigured();
    test_servo_set_gains_after_failed_init();
    printf("test_mutants_servo (%s): %ld passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
