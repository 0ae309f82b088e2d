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
#include <math.h>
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

/* ijc_servo_cfg_default: the defaults documented for the servo config -- T = 0.01 s (ijc_rt.h),
 * and the defaults of the user-facing ServoConfig (ijc_rt/core/config.py), which a C user gets
 * from this call: k_tp = k_tv = k_ta = 1, K_P = 1, T_P = 1 s, K_V = 1, T_V = 0.1 s, K_A = 1,
 * T_A = 0.1 s, Tustin, clamping, Tt = 0.1 s, sat_u on at +-10 V, sat_v / sat_a off, the SVF
 * estimate fed back, no feedforward with the drive model k_m = 1 rad/(V s), T_m = 0.1 s, safe
 * output 0 V, input_max 1e6.  (Compared with == to the constants converted once to real_t, as
 * the default is written: exact in both precisions.)  Kills the changed default of ff_k_m
 * (1.1: a decentralized feedforward switched on without setting k_m would scale its
 * 1/k_m, T_m/k_m terms by 1/1.1). */
static void test_servo_cfg_defaults(void)
{
    ijc_servo_cfg_t c;
    memset(&c, 0xA5, sizeof c);
    ijc_servo_cfg_default(&c);
    CHECK(c.T == (real_t)0.01 && c.scheme == IJC_SCHEME_2, "T %.9g scheme %d", (double)c.T,
          (int)c.scheme);
    CHECK(c.k_tp == (real_t)1.0 && c.k_tv == (real_t)1.0 && c.k_ta == (real_t)1.0,
          "transducer constants %.9g %.9g %.9g", (double)c.k_tp, (double)c.k_tv, (double)c.k_ta);
    CHECK(c.K_P == (real_t)1.0 && c.T_P == (real_t)1.0 && c.K_V == (real_t)1.0 &&
          c.T_V == (real_t)0.1 && c.K_A == (real_t)1.0 && c.T_A == (real_t)0.1,
          "gains K_P %.9g T_P %.9g K_V %.9g T_V %.9g K_A %.9g T_A %.9g", (double)c.K_P,
          (double)c.T_P, (double)c.K_V, (double)c.T_V, (double)c.K_A, (double)c.T_A);
    CHECK(c.disc == IJC_DISC_TUSTIN && c.aw == IJC_AW_CLAMP && c.Tt == (real_t)0.1,
          "integrator disc %d aw %d Tt %.9g", (int)c.disc, (int)c.aw, (double)c.Tt);
    CHECK(c.sat_u.enabled && c.sat_u.lo == (real_t)-10.0 && c.sat_u.hi == (real_t)10.0 &&
          !c.sat_v.enabled && !c.sat_a.enabled, "limits");
    CHECK(c.vel_source == IJC_VEL_SVF && c.ff_mode == IJC_FF_NONE, "vel_source %d ff_mode %d",
          (int)c.vel_source, (int)c.ff_mode);
    CHECK_EQ(c.ff_k_m, (real_t)1.0, "default ff_k_m [rad/(V s)]");
    CHECK_EQ(c.ff_T_m, (real_t)0.1, "default ff_T_m [s]");
    CHECK(c.safe_mode == IJC_SAFE_ZERO && c.safe_value == (real_t)0.0 &&
          c.input_max == (real_t)1e6, "safe_mode %d safe_value %.9g input_max %.9g",
          (int)c.safe_mode, (double)c.safe_value, (double)c.input_max);
}

/* benign_bounds, the velocity estimate of a position-fed filter: a unit position step gives
 * |vel_est| <= V = IJC_OVERSHOOT (1 + wn) (16 per derivative order), and a tachometer gives
 * V = |vel| <= 1.  Scheme 2 feeds k_tv V into the velocity PI: X = |u_P| + k_tv V with
 * u_P = 2 K_P k_tp = 2 (sat_v off, no feedforward).  Every other bound is below X (kp =
 * K_V T_V = 0.1, K_V T = 0.01, sat_u +-10 with clamping: 2 U = 0.22 X + 22; the filter's own
 * A = 16 (1 + wn^2 + 2 zeta wn^2) = 48 at wn = 1, zeta = 0.5), so k_tv V = 1.25 SIG_MAX must be
 * refused (IJC_E_COEFF) and 0.8 SIG_MAX accepted.  wn = 1: V = 32.  Kills the mutants of V's
 * formula: 16 (1 - wn) (V = 0) and 16 + (1 + wn) (V = 18 <= 0.57 x 32): each accepts the
 * 1.25 case. */
static void test_servo_benign_bound_velocity(void)
{
    ijc_servo_cfg_t c;
    ijc_err_t e;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_2;
    c.svf.wn = (real_t)1.0;
    c.svf.zeta = (real_t)0.5;
    c.k_tv = (real_t)1.25 * SIG_R / (real_t)32.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_E_COEFF, "scheme 2, SVF velocity, k_tv V = 1.25 SIG_MAX: %d (expected %d)",
          (int)e, (int)IJC_E_COEFF);
    c.k_tv = (real_t)0.8 * SIG_R / (real_t)32.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_OK, "scheme 2, SVF velocity, k_tv V = 0.8 SIG_MAX: %d", (int)e);
    /* the tachometer: V = 1 */
    c.vel_source = IJC_VEL_TACH;
    c.k_tv = (real_t)1.25 * SIG_R;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_E_COEFF, "scheme 2, tach, k_tv = 1.25 SIG_MAX: %d", (int)e);
    c.k_tv = (real_t)0.8 * SIG_R;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_OK, "scheme 2, tach, k_tv = 0.8 SIG_MAX: %d", (int)e);
}

/* benign_bounds, a velocity-fed filter: the velocity feedback is the measured velocity (V = 1)
 * and the acceleration estimate is the filter's first derivative of a unit velocity step,
 * |acc_est| <= A = IJC_OVERSHOOT (1 + wn) = 32 at wn = 1.  Scheme 3: X = |u_V| + k_ta A with
 * u_V = K_V (2 K_P k_tp + k_tv V) = 3 (sat_a off); the other bounds are below X (as in the
 * position-fed case: kp = K_A T_A = 0.1, K_A T = 0.01).  k_ta A = 1.25 SIG_MAX refused, 0.8
 * SIG_MAX accepted.  Kills 16 + (1 + wn) for A (A = 18: the 1.25 case accepted) and the
 * swapped input test of benign_bounds (a velocity input bounded as a position input:
 * A = 16 (1 + wn^2 + 2 zeta wn^2) = 48, the 0.8 case refused). */
static void test_servo_benign_bound_velocity_input(void)
{
    ijc_servo_cfg_t c;
    ijc_err_t e;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_3;
    c.svf.input = IJC_SVF_VELOCITY;
    c.svf.wn = (real_t)1.0;
    c.svf.zeta = (real_t)0.5;
    c.k_ta = (real_t)1.25 * SIG_R / (real_t)32.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_E_COEFF, "velocity input, k_ta A = 1.25 SIG_MAX: %d (expected %d)", (int)e,
          (int)IJC_E_COEFF);
    c.k_ta = (real_t)0.8 * SIG_R / (real_t)32.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_OK, "velocity input, k_ta A = 0.8 SIG_MAX: %d", (int)e);
}

/* benign_bounds, the adaptive scheme: its command u_a = (C_R wd - r0 w - ...) / b0^ is bounded
 * by U = (2 rv + r0 V + 1) / b0_lo + learn_amp + 1, with rv the velocity demand's bound
 * (|u_P| <= 2 K_P k_tp plus the one-sample-ahead reference 1 + T + T^2; sat_v off) and b0_lo the
 * projection floor of b0^ (b0_min = 1 here).  With K_P = 1.25 SIG_MAX / 4: rv = 0.625 SIG_MAX
 * (itself accepted) and U = 1.25 SIG_MAX: refused; K_P = 0.8 SIG_MAX / 4: U = 0.8 SIG_MAX,
 * accepted (r0 V = 16 x 101, T terms: far below the margins).  Kills 2 + rv for 2 rv in U
 * (U = 0.625 SIG_MAX: the 1.25 case accepted). */
static void test_servo_benign_bound_adaptive(void)
{
    ijc_servo_cfg_t c;
    ijc_err_t e;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_ADAPTIVE;
    c.adaptive.b0_min = (real_t)1.0;
    c.adaptive.b0_max = (real_t)2.0;
    c.K_P = (real_t)1.25 * SIG_R / (real_t)4.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_E_COEFF, "adaptive, 2 rv / b0_min = 1.25 SIG_MAX: %d (expected %d)", (int)e,
          (int)IJC_E_COEFF);
    c.K_P = (real_t)0.8 * SIG_R / (real_t)4.0;
    e = ijc_servo_validate(&c);
    CHECK(e == IJC_OK, "adaptive, 2 rv / b0_min = 0.8 SIG_MAX: %d", (int)e);
}

/* back-calculation anti-windup with the Tustin integrator, scheme 1 (x = k_tp e, kp = K_P T_P
 * = 1, ki = K_P T / 2 = 1/256 at T = 1/128, kt = T / Tt = 1/2 at Tt = 2 T), sat_u [-1, 1], a
 * constant error e = 1 from rest (the discrete PI of ijc_rt.h, the servo's integrator stage):
 *   v(k) = kp x + I(k) + ki (x + x_prev),  u = sat(v),  I(k+1) = I(k) + ki (x + x_prev) + kt (u - v)
 *   k = 0: inc = 1/256, v = 1 + 1/256,  u = 1, I = 1/256 - 1/512 = 1/512
 *   k = 1: inc = 1/128, v = 1 + 5/512,  u = 1, I = 1/512 + 1/128 - 5/1024 = 5/1024
 *   k = 2: inc = 1/128, v = 1 + 13/1024
 * (dyadic: exact in both precisions).  The same with the backward-Euler integrator (inc = ki x,
 * ki = K_P T = 1/128): v = 1 + 1/128, I = 1/128 - 1/256 = 1/256; v = 1 + 3/256, I = 1/256 +
 * 1/128 - 3/512 = 3/512; v = 1 + 7/512.  Kills `pf &= PF_BACKCALC` for `|=` in init (no
 * back-calculation, and with Tustin the x + x_prev pairing lost too). */
static void test_servo_backcalc_integrator(void)
{
    static ijc_servo_t s;
    ijc_servo_cfg_t c;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    uint32_t st;
    int k, d;
    static const double want[2][3] = {{1.0 + 1.0 / 256, 1.0 + 5.0 / 512, 1.0 + 13.0 / 1024},
                                      {1.0 + 1.0 / 128, 1.0 + 3.0 / 256, 1.0 + 7.0 / 512}};
    for (d = 0; d < 2; ++d) {
        ijc_servo_cfg_default(&c);
        c.scheme = IJC_SCHEME_1;
        c.T = (real_t)0.0078125;
        c.disc = d == 0 ? IJC_DISC_TUSTIN : IJC_DISC_BACKWARD_EULER;
        c.aw = IJC_AW_BACKCALC;
        c.Tt = (real_t)0.015625;
        c.sat_u.lo = (real_t)-1.0;
        c.sat_u.hi = (real_t)1.0;
        CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init scheme 1, back-calculation, disc %d", d);
        memset(&in, 0, sizeof in);
        in.pos_d = (real_t)1.0;
        for (k = 0; k < 3; ++k) {
            st = ijc_servo_step(&s, &in, &out);
            CHECK((st & IJC_ST_FAULT_ANY) == 0u, "status 0x%x", (unsigned)st);
            CHECK(out.u == (real_t)1.0 && (double)out.u_unsat == want[d][k],
                  "disc %d, k = %d: u %.9g, u_unsat %.17g (expected %.17g)", d, k,
                  (double)out.u, (double)out.u_unsat, want[d][k]);
        }
    }
}

/* reset: the velocity-reference limiter's memory starts at 0 (clamped into the limits), so a
 * rate-limited sat_v ramps the reference from 0: scheme 2, sat_v [-2, 2] rad/s at 32 rad/s^2,
 * T = 1/128 s (dmax = 0.25 rad/s a sample), a unit position error (u_P = K_P k_tp e = 1):
 * ref_v = 0.25, 0.5, then after a reset 0.25 again.  Kills the reset of that memory at 1 (the
 * first reference would be 1: the limits include 1 and 1 is within 1.25 of it). */
static void test_servo_reset_rate_limited_reference(void)
{
    static ijc_servo_t s;
    ijc_servo_cfg_t c;
    ijc_servo_in_t in;
    ijc_servo_out_t out;
    uint32_t st;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_2;
    c.T = (real_t)0.0078125;
    c.sat_v.enabled = true;
    c.sat_v.lo = (real_t)-2.0;
    c.sat_v.hi = (real_t)2.0;
    c.sat_v.rate = (real_t)32.0;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init scheme 2, sat_v rate-limited");
    memset(&in, 0, sizeof in);
    in.pos_d = (real_t)1.0;
    st = ijc_servo_step(&s, &in, &out);
    CHECK((st & IJC_ST_FAULT_ANY) == 0u && (st & IJC_ST_RATE), "status 0x%x", (unsigned)st);
    CHECK_EQ(out.ref_v, (real_t)0.25, "first reference after init");
    (void)ijc_servo_step(&s, &in, &out);
    CHECK_EQ(out.ref_v, (real_t)0.5, "second reference");
    ijc_servo_reset(&s, (real_t)0.0);
    (void)ijc_servo_step(&s, &in, &out);
    CHECK_EQ(out.ref_v, (real_t)0.25, "first reference after reset");
}

/* set_gains refuses a config that changes anything but the gains (ijc_rt.h: "everything else
 * must be what the servo was initialised with"), with IJC_E_GAINS, leaving the servo as it was:
 * - the integrator's discretization (Tustin -> backward Euler) and its anti-windup (clamping ->
 *   none): they change only the servo's flags, no coefficient the structure test compares --
 *   kills the dropped `law` / `pflags` comparison;
 * - the filter's damping by one ulp (wn = 1, zeta = 0.5 -> nextafter(0.5, 1), T = 0.01, Tustin):
 *   in both precisions this leaves Ad, Bd, Dd and Cd row 0 bit-identical and changes only
 *   Cd row 2 (the acceleration estimate -k0 Mi0 - k1 Mi1: its k1 term), checked below as the
 *   precondition of the case -- kills the Cd comparison cut to row 0. */
static void test_servo_set_gains_refuses_structure(void)
{
    static ijc_servo_t s, ref, t;
    ijc_servo_cfg_t c, n;
    ijc_servo_in_t in;
    ijc_err_t e;
    int i, j, same;
    ijc_servo_cfg_default(&c);
    c.scheme = IJC_SCHEME_2;
    c.svf.wn = (real_t)1.0;
    c.svf.zeta = (real_t)0.5;
    CHECK(ijc_servo_init(&s, &c) == IJC_OK, "init");
    memcpy(&ref, &s, sizeof s);
    memset(&in, 0, sizeof in);
    n = c;
    n.K_V = (real_t)2.0;
    n.disc = IJC_DISC_BACKWARD_EULER;
    e = ijc_servo_set_gains(&s, &n, &in);
    CHECK(e == IJC_E_GAINS, "new gains with backward Euler: %d (expected IJC_E_GAINS %d)", (int)e,
          (int)IJC_E_GAINS);
    n = c;
    n.K_V = (real_t)2.0;
    n.aw = IJC_AW_NONE;
    e = ijc_servo_set_gains(&s, &n, &in);
    CHECK(e == IJC_E_GAINS, "new gains without anti-windup: %d (expected %d)", (int)e,
          (int)IJC_E_GAINS);
    n = c;
    n.K_V = (real_t)2.0;
#if IJC_REAL_IS_FLOAT
    n.svf.zeta = nextafterf((real_t)0.5, (real_t)1.0);
#else
    n.svf.zeta = nextafter((real_t)0.5, (real_t)1.0);
#endif
    CHECK(ijc_servo_init(&t, &n) == IJC_OK, "init with zeta + 1 ulp");
    same = 1;
    for (i = 0; i < 2; ++i) {
        same &= s.Bd[i] == t.Bd[i] && s.Cd[0][i] == t.Cd[0][i];
        for (j = 0; j < 2; ++j) same &= s.Ad[i][j] == t.Ad[i][j];
    }
    for (i = 0; i < 3; ++i) same &= s.Dd[i] == t.Dd[i];
    CHECK(same && (s.Cd[2][0] != t.Cd[2][0] || s.Cd[2][1] != t.Cd[2][1]),
          "precondition: zeta + 1 ulp changes Cd row 2 only");
    e = ijc_servo_set_gains(&s, &n, &in);
    CHECK(e == IJC_E_GAINS, "new gains with zeta + 1 ulp: %d (expected %d)", (int)e,
          (int)IJC_E_GAINS);
    CHECK(memcmp(&s, &ref, sizeof s) == 0, "the servo is left exactly as it was");
    /* the gains alone are taken */
    n = c;
    n.K_V = (real_t)2.0;
    e = ijc_servo_set_gains(&s, &n, &in);
    CHECK(e == IJC_OK && s.p.K_V == (real_t)2.0, "new gains alone: %d", (int)e);
}

int main(void)
{
    test_servo_benign_bound_acceleration();
    test_servo_reset_clamps_into_limits();
    test_servo_reset_unconfigured();
    test_servo_set_gains_after_failed_init();
    test_servo_cfg_defaults();
    test_servo_benign_bound_velocity();
    test_servo_benign_bound_velocity_input();
    test_servo_benign_bound_adaptive();
    test_servo_backcalc_integrator();
    test_servo_reset_rate_limited_reference();
    test_servo_set_gains_refuses_structure();
    printf("test_mutants_servo (%s): %ld passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
