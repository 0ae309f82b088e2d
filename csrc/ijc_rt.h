/*
 * ijc_rt.h -- independent-joint-control runtime: the one public header.
 *
 * Fixed-sample-rate, portable C99 servo core for robot joints:
 *   - saturation block with optional rate limit            (ijc_sat_*)
 *   - discrete PI  K (1 + s Ti) / s with anti-windup       (ijc_pi_*)
 *   - state variable filter for velocity / acceleration    (ijc_svf_*)
 *   - joint servo: nested schemes 1/2/3 of THEORY section 2, the equivalent
 *     PI / PID / PIDD2 regulators of section 5, decentralized feedforward
 *     (section 4) and a computed-torque feedforward voltage input (section 6),
 *     with fault latching and a batch step                 (ijc_servo_*)
 *
 * Rules of the core: no malloc, no globals, no I/O; every block is a
 * caller-owned struct with init (validates config, returns an ijc_err_t code
 * naming the first bad field), reset (clears state) and step.  Only
 * <stdint.h>, <stdbool.h>, <stddef.h> and <math.h> are used.
 *
 * real_t is double by default; compile with -DIJC_REAL_FLOAT for float
 * (what a Cortex-M4F runs).  Compile with -ffp-contract=off so that the host
 * float build and the microcontroller build compute identical numbers.
 *
 * Sign and unit conventions: angles are MOTOR-side (theta = k_r q), in rad;
 * velocities rad/s; accelerations rad/s^2; voltages V.  The transducer
 * constants k_tp, k_tv, k_ta are dimensionless gains on those quantities.
 */
#ifndef IJC_RT_H
#define IJC_RT_H

#include <stdint.h>
#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* Scalar type                                                               */
/* ------------------------------------------------------------------------ */
#ifdef IJC_REAL_FLOAT
typedef float real_t;
#define IJC_REAL_IS_FLOAT 1
#else
typedef double real_t;
#define IJC_REAL_IS_FLOAT 0
#endif

#define IJC_VERSION_MAJOR 0
#define IJC_VERSION_MINOR 1

/* ------------------------------------------------------------------------ */
/* Error codes returned by the *_init / *_validate calls.  Each names the    */
/* first configuration field found invalid.                                  */
/* ------------------------------------------------------------------------ */
typedef enum {
    IJC_OK = 0,
    IJC_E_NULL = 1,          /* a pointer argument is NULL */
    IJC_E_T = 2,             /* sample period T: must be finite and > 0 */
    /* saturation block */
    IJC_E_SAT_LIMITS = 10,   /* lo/hi: must be finite with lo < hi */
    IJC_E_SAT_RATE = 11,     /* rate: must be finite and >= 0 */
    /* PI block */
    IJC_E_PI_K = 20,         /* K: must be finite and > 0 */
    IJC_E_PI_TI = 21,        /* Ti: must be finite and >= 0 */
    IJC_E_PI_DISC = 22,      /* disc: unknown discretization method */
    IJC_E_PI_AW = 23,        /* aw: unknown anti-windup method */
    IJC_E_PI_TT = 24,        /* Tt: must be finite and >= T (back-calculation) */
    IJC_E_PI_LIMITS = 25,    /* u_min/u_max: must be finite with u_min < u_max */
    /* state variable filter */
    IJC_E_SVF_WN = 30,       /* wn: must be finite, > 0, and wn*T < pi */
    IJC_E_SVF_ZETA = 31,     /* zeta: must be finite and > 0 */
    IJC_E_SVF_DISC = 32,     /* disc: unknown discretization method */
    IJC_E_SVF_INPUT = 33,    /* input: unknown SVF input kind */
    /* joint servo */
    IJC_E_SCHEME = 40,       /* scheme: unknown scheme */
    IJC_E_K_TP = 41,         /* k_tp: must be finite and > 0 */
    IJC_E_K_TV = 42,         /* k_tv: must be finite and > 0 for this scheme */
    IJC_E_K_TA = 43,         /* k_ta: must be finite and > 0 for this scheme */
    IJC_E_K_P = 44,          /* K_P: must be finite and > 0 */
    IJC_E_T_P = 45,          /* T_P: must be finite and > 0 (scheme 1 / PI) */
    IJC_E_K_V = 46,          /* K_V: must be finite and > 0 */
    IJC_E_T_V = 47,          /* T_V: must be finite and >= 0 */
    IJC_E_K_A = 48,          /* K_A: must be finite and > 0 */
    IJC_E_T_A = 49,          /* T_A: must be finite and >= 0 */
    IJC_E_FF_MODE = 50,      /* ff_mode: unknown feedforward mode */
    IJC_E_FF_KM = 51,        /* ff_k_m: must be finite and > 0 when feedforward is on */
    IJC_E_FF_TM = 52,        /* ff_T_m: must be finite and >= 0 when feedforward is on */
    IJC_E_SAFE_MODE = 53,    /* safe_mode: unknown safe-output mode */
    IJC_E_INPUT_MAX = 54,    /* input_max: must be finite and > 0 */
    IJC_E_VEL_SOURCE = 55,   /* vel_source: unknown velocity source */
    IJC_E_SAT_V_UNUSED = 56, /* sat_v enabled, but this scheme has no velocity reference */
    IJC_E_SAT_A_UNUSED = 57, /* sat_a enabled, but this scheme has no acceleration reference */
    IJC_E_SAT_V = 58,        /* sat_v: invalid limits or rate (see IJC_E_SAT_*) */
    IJC_E_SAT_A = 59,        /* sat_a: invalid limits or rate */
    IJC_E_SAT_U = 60,        /* sat_u: invalid limits or rate */
    IJC_E_SAFE_VALUE = 61    /* safe_value: must be finite and within sat_u limits */
} ijc_err_t;

/* ------------------------------------------------------------------------ */
/* Saturation block: y = clamp(x, lo, hi), then optionally |dy/dt| <= rate.  */
/* ------------------------------------------------------------------------ */
typedef struct {
    bool   enabled;   /* false: the block passes its input through unchanged */
    real_t lo;        /* lower limit [unit of the signal], finite, lo < hi  */
    real_t hi;        /* upper limit [unit of the signal], finite           */
    real_t rate;      /* rate limit [unit of the signal / s]; 0 = no limit  */
} ijc_sat_cfg_t;

typedef struct {
    real_t y_prev;    /* last output [unit of the signal] (rate limiter memory) */
} ijc_sat_state_t;

typedef struct {
    ijc_sat_cfg_t   cfg;
    real_t          dmax;   /* rate * T: largest step per sample [unit] */
    ijc_sat_state_t st;
} ijc_sat_t;

/* Saturation flags (ijc_sat_step *flags, bit-or of): */
#define IJC_SAT_HI   0x1u   /* output held at (or rate-limited below) the input: limiting from above */
#define IJC_SAT_LO   0x2u   /* limiting from below */
#define IJC_SAT_RATE 0x4u   /* the rate limit acted this sample */
#define IJC_SAT_FAULT 0x8u  /* non-finite input: the previous output is held, state unchanged */

void       ijc_sat_cfg_default(ijc_sat_cfg_t *cfg);   /* disabled, lo=-1, hi=1, rate=0 */
ijc_err_t  ijc_sat_validate(const ijc_sat_cfg_t *cfg);
ijc_err_t  ijc_sat_init(ijc_sat_t *s, const ijc_sat_cfg_t *cfg, real_t T);
void       ijc_sat_reset(ijc_sat_t *s, real_t y0);
/* One sample; flags may be NULL.  A non-finite x returns the previous output. */
real_t     ijc_sat_step(ijc_sat_t *s, real_t x, uint32_t *flags);
/* State-explicit form (used by the servo so that a sample commits only if finite). */
real_t     ijc_sat_apply(const ijc_sat_t *s, ijc_sat_state_t *st, real_t x, uint32_t *flags);
/* n samples in one call: y[k] = step(x[k]); flags may be NULL. */
void       ijc_sat_run(ijc_sat_t *s, const real_t *x, real_t *y, uint32_t *flags, size_t n);

/* ------------------------------------------------------------------------ */
/* Discrete PI   C(s) = K (1 + s Ti) / s  =  K Ti + K / s                     */
/*                                                                            */
/* u(k) = K Ti e(k) + I(k-1) + dI(k), integrator increment                    */
/*   Tustin:          dI(k) = K T (e(k) + e(k-1)) / 2                         */
/*   backward Euler:  dI(k) = K T e(k)                                        */
/* Anti-windup, given the saturated output u_sat(k):                          */
/*   clamping (conditional integration): dI is dropped while the output is    */
/*     limited and dI pushes further into the limit;                          */
/*   back-calculation: I(k) = I(k-1) + dI(k) + (T/Tt) (u_sat(k) - u(k)).      */
/* In both the integrator is kept inside [u_min, u_max] when limits are on.   */
/* Proven bound (tests/test_properties.py): with limits on, once the error    */
/* has the sign that leaves the limit, the output is strictly inside the      */
/* limit after at most 2 samples (Tustin) or 1 sample (backward Euler).       */
/* ------------------------------------------------------------------------ */
typedef enum { IJC_DISC_TUSTIN = 0, IJC_DISC_BACKWARD_EULER = 1 } ijc_disc_t;
typedef enum { IJC_AW_CLAMP = 0, IJC_AW_BACKCALC = 1, IJC_AW_NONE = 2 } ijc_aw_t;

typedef struct {
    real_t     K;        /* integral gain [output unit / (input unit * s)], > 0 */
    real_t     Ti;       /* zero time constant [s], >= 0 (proportional gain K*Ti) */
    real_t     T;        /* sample period [s], > 0 */
    ijc_disc_t disc;     /* discretization of 1/s (default Tustin) */
    ijc_aw_t   aw;       /* anti-windup method (default clamping) */
    real_t     Tt;       /* tracking time constant [s], >= T (back-calculation only) */
    bool       limit;    /* true: output limited to [u_min, u_max] by ijc_pi_step */
    real_t     u_min;    /* lower output limit [output unit] */
    real_t     u_max;    /* upper output limit [output unit] */
} ijc_pi_cfg_t;

typedef struct {
    real_t I;            /* integrator state [output unit] */
    real_t e_prev;       /* previous error [input unit] (Tustin) */
    real_t u_prev;       /* last output of ijc_pi_step [output unit] (held on a fault) */
} ijc_pi_state_t;

typedef struct {
    ijc_pi_cfg_t   cfg;
    real_t         kp;   /* K*Ti                  [output/input] */
    real_t         ki;   /* K*T/2 (Tustin) or K*T [output/input] */
    real_t         kt;   /* T/Tt (back-calculation gain), 0 otherwise */
    ijc_pi_state_t st;
} ijc_pi_t;

void      ijc_pi_cfg_default(ijc_pi_cfg_t *cfg);  /* K=1, Ti=0, T=0.01, Tustin, clamp, Tt=0.1, no limits */
ijc_err_t ijc_pi_validate(const ijc_pi_cfg_t *cfg);
ijc_err_t ijc_pi_init(ijc_pi_t *pi, const ijc_pi_cfg_t *cfg);
void      ijc_pi_reset(ijc_pi_t *pi, real_t I0);
/* One sample with the block's own output limits; flags (IJC_SAT_*) may be NULL.
 * A non-finite e, or an overflow, holds the previous output and state and
 * sets IJC_SAT_FAULT. */
real_t    ijc_pi_step(ijc_pi_t *pi, real_t e, uint32_t *flags);
/* Two-phase form for cascades: the unsaturated output for error e ... */
real_t    ijc_pi_output(const ijc_pi_t *pi, const ijc_pi_state_t *st, real_t e);
/* ... then the state update, given what the downstream limiter made of it.
 * u: the signal entering the limiter (PI output plus anything added after it),
 * u_sat: the limiter's output, inhibit: +1/-1 freezes positive/negative
 * integration (a further limit downstream), 0 none. */
void      ijc_pi_update(const ijc_pi_t *pi, ijc_pi_state_t *st, real_t e,
                        real_t u, real_t u_sat, int inhibit);
/* n samples of ijc_pi_step in one call; flags may be NULL. */
void      ijc_pi_run(ijc_pi_t *pi, const real_t *e, real_t *u, uint32_t *flags, size_t n);

/* ------------------------------------------------------------------------ */
/* State variable filter (THEORY section 3)                                  */
/*   x1' = x2,  x2' = wn^2 (w - x1) - 2 zeta wn x2                            */
/*   outputs: x1 (filtered input), x2 (its derivative),                       */
/*            wn^2 (w - x1) - 2 zeta wn x2 (its second derivative)            */
/* Input kind POSITION: w = measured position -> (theta, theta', theta'').    */
/* Input kind VELOCITY: w = measured velocity (tachometer); the servo then    */
/*   uses the measured velocity itself and x2 (filtered derivative of the     */
/*   velocity) as the acceleration estimate.                                  */
/* Discretized at T by Tustin (bilinear, default: every output has direct     */
/* feed-through, state in the scipy cont2discrete 'bilinear' realization) or  */
/* by exact zero-order hold (outputs x1, x2 lag one sample behind the input). */
/* Steady-state gains are exact in both: a constant input gives zero          */
/* derivatives.                                                               */
/* ------------------------------------------------------------------------ */
typedef enum { IJC_SVF_TUSTIN = 0, IJC_SVF_ZOH = 1 } ijc_svf_disc_t;
typedef enum { IJC_SVF_POSITION = 0, IJC_SVF_VELOCITY = 1 } ijc_svf_input_t;

typedef struct {
    real_t          wn;     /* filter natural frequency [rad/s], > 0, wn*T < pi */
    real_t          zeta;   /* filter damping [-], > 0 (0.7 typical) */
    real_t          T;      /* sample period [s], > 0 */
    ijc_svf_disc_t  disc;   /* discretization (default Tustin) */
    ijc_svf_input_t input;  /* what the filter is fed (default position) */
} ijc_svf_cfg_t;

typedef struct {
    real_t x[2];            /* discrete state (input unit, input unit / s for ZOH) */
    real_t w_prev;          /* last finite input [input unit] (held on a non-finite input) */
} ijc_svf_state_t;

typedef struct {
    ijc_svf_cfg_t   cfg;
    real_t          Ad[2][2];   /* x(k+1) = Ad x(k) + Bd w(k) */
    real_t          Bd[2];
    real_t          Cd[3][2];   /* y(k) = Cd x(k) + Dd w(k), y = (w~, w~', w~'') */
    real_t          Dd[3];
    real_t          xss[2];     /* steady state per unit constant input */
    ijc_svf_state_t st;
} ijc_svf_t;

void      ijc_svf_cfg_default(ijc_svf_cfg_t *cfg);  /* wn=100 rad/s, zeta=0.7, T=0.01, Tustin, position */
ijc_err_t ijc_svf_validate(const ijc_svf_cfg_t *cfg);
ijc_err_t ijc_svf_init(ijc_svf_t *f, const ijc_svf_cfg_t *cfg);
/* Reset to rest at a constant input w0 (zero derivatives). */
void      ijc_svf_reset(ijc_svf_t *f, real_t w0);
/* One sample: y[0] = filtered input, y[1] = derivative, y[2] = second derivative.
 * A non-finite w is replaced by the last finite input (sensor drop-out hold)
 * and the call returns false. */
bool      ijc_svf_step(ijc_svf_t *f, real_t w, real_t y[3]);
bool      ijc_svf_apply(const ijc_svf_t *f, ijc_svf_state_t *st, real_t w, real_t y[3]);
/* n samples in one call; y is n x 3 (row k = outputs at sample k).
 * Returns the number of non-finite inputs that were replaced. */
size_t    ijc_svf_run(ijc_svf_t *f, const real_t *w, real_t *y, size_t n);

/* ------------------------------------------------------------------------ */
/* Joint servo                                                               */
/* ------------------------------------------------------------------------ */
typedef enum {
    IJC_SCHEME_1 = 1,   /* PI position:  C_P = K_P (1 + s T_P)/s                          */
    IJC_SCHEME_2 = 2,   /* P position + PI velocity:  C_P = K_P, C_V = K_V (1 + s T_V)/s   */
    IJC_SCHEME_3 = 3,   /* P pos + P vel + PI accel:  C_P = K_P, C_V = K_V, C_A = K_A (1 + s T_A)/s */
    IJC_REG_PI = 11,    /* scheme-1 equivalent:  K_P k_tp (1 + s T_P)/s on e                 */
    IJC_REG_PID = 12,   /* scheme-2 equivalent:  K_V (1 + s T_V)(K_P k_tp + k_tv s)/s on e   */
    IJC_REG_PIDD2 = 13  /* scheme-3 equivalent:  K_A (1 + s T_A)(K_V K_P k_tp + K_V k_tv s + k_ta s^2)/s */
} ijc_scheme_t;

typedef enum { IJC_FF_NONE = 0, IJC_FF_DECENTRALIZED = 1 } ijc_ff_mode_t;
typedef enum { IJC_SAFE_ZERO = 0, IJC_SAFE_HOLD = 1, IJC_SAFE_VALUE = 2 } ijc_safe_mode_t;
typedef enum { IJC_VEL_SVF = 0, IJC_VEL_TACH = 1 } ijc_vel_source_t;

/*
 * Units of the gains depend on the scheme (transducer constants dimensionless):
 *   scheme 1 / REG_PI:    K_P [V/(rad s)], T_P [s]
 *   scheme 2 / REG_PID:   K_P [1/s] (rad -> rad/s demand), K_V [V/rad], T_V [s]
 *   scheme 3 / REG_PIDD2: K_P [1/s], K_V [1/s] (rad/s -> rad/s^2 demand),
 *                         K_A [V s/rad], T_A [s]
 * Fields a scheme does not use are ignored (not validated).
 */
typedef struct {
    real_t            T;         /* sample period [s], > 0 (0.01 default) */
    ijc_scheme_t      scheme;    /* controller structure */
    real_t            k_tp;      /* position transducer constant [-], > 0 */
    real_t            k_tv;      /* velocity transducer constant [-], > 0 (schemes 2, 3) */
    real_t            k_ta;      /* acceleration transducer constant [-], > 0 (scheme 3) */
    real_t            K_P;       /* position controller gain (units above) */
    real_t            T_P;       /* position PI zero time constant [s] (scheme 1) */
    real_t            K_V;       /* velocity controller gain (units above) */
    real_t            T_V;       /* velocity PI zero time constant [s] (scheme 2) */
    real_t            K_A;       /* acceleration PI gain [V s/rad] (scheme 3) */
    real_t            T_A;       /* acceleration PI zero time constant [s] (scheme 3) */
    ijc_disc_t        disc;      /* discretization of the integrator (default Tustin) */
    ijc_aw_t          aw;        /* anti-windup of the integrator (default clamping) */
    real_t            Tt;        /* back-calculation tracking time constant [s], >= T */
    ijc_sat_cfg_t     sat_v;     /* limit on the velocity reference u_P [rad/s] (schemes 2, 3) */
    ijc_sat_cfg_t     sat_a;     /* limit on the acceleration reference u_V [rad/s^2] (scheme 3) */
    ijc_sat_cfg_t     sat_u;     /* limit on the control voltage v_c [V] (all schemes) */
    ijc_svf_cfg_t     svf;       /* derivative estimator (T field is overwritten by T above) */
    ijc_vel_source_t  vel_source;/* velocity feedback: SVF estimate or measured (tachometer) */
    ijc_ff_mode_t     ff_mode;   /* decentralized feedforward from the desired trajectory */
    real_t            ff_k_m;    /* drive model gain k_m = 1/k_v [rad/(V s)] used by feedforward */
    real_t            ff_T_m;    /* drive model time constant T_m [s] used by feedforward (scheme 1) */
    ijc_safe_mode_t   safe_mode; /* output while a fault is latched: 0 V, last good, or safe_value */
    real_t            safe_value;/* safe output [V] for IJC_SAFE_VALUE */
    real_t            input_max; /* largest accepted |input| [input unit]; beyond it: fault */
} ijc_servo_cfg_t;

/* One sample of servo input.  All members real_t: an array of these is an
 * (n, IJC_SERVO_IN_N) array of real_t. */
typedef struct {
    real_t pos;      /* measured motor position theta [rad] */
    real_t vel;      /* measured motor velocity [rad/s] (used when vel_source = TACH) */
    real_t pos_d;    /* desired motor position theta_d [rad] */
    real_t vel_d;    /* desired motor velocity [rad/s] */
    real_t acc_d;    /* desired motor acceleration [rad/s^2] */
    real_t jerk_d;   /* desired motor jerk [rad/s^3] (reserved for reference-form feedforward) */
    real_t v_ff;     /* additive feedforward voltage at the innermost point [V]
                        (computed-torque (R_a/k_t) d_d of THEORY section 6; 0 if unused) */
} ijc_servo_in_t;
#define IJC_SERVO_IN_N 7

/* One sample of servo output (all real_t; status is returned separately). */
typedef struct {
    real_t u;        /* control voltage v_c after sat_u [V] (the command) */
    real_t pos_est;  /* SVF position estimate [rad] */
    real_t vel_est;  /* velocity used for feedback [rad/s] */
    real_t acc_est;  /* acceleration estimate [rad/s^2] */
    real_t ref_v;    /* velocity reference after sat_v [rad/s] (schemes 2, 3; else 0) */
    real_t ref_a;    /* acceleration reference after sat_a [rad/s^2] (scheme 3; else 0) */
    real_t u_unsat;  /* control voltage before sat_u [V] */
} ijc_servo_out_t;
#define IJC_SERVO_OUT_N 7

/* Status word bits */
#define IJC_ST_SAT_V_HI     0x00000001u  /* velocity reference limited from above */
#define IJC_ST_SAT_V_LO     0x00000002u
#define IJC_ST_SAT_A_HI     0x00000004u  /* acceleration reference limited from above */
#define IJC_ST_SAT_A_LO     0x00000008u
#define IJC_ST_SAT_U_HI     0x00000010u  /* control voltage limited from above */
#define IJC_ST_SAT_U_LO     0x00000020u
#define IJC_ST_RATE         0x00000040u  /* a rate limit acted */
#define IJC_ST_SAT_ANY      0x0000007Fu
#define IJC_ST_FAULT_INPUT  0x00010000u  /* a non-finite or out-of-range input (latched) */
#define IJC_ST_FAULT_NUMERIC 0x00020000u /* a non-finite intermediate; sample discarded (latched) */
#define IJC_ST_FAULT_CONFIG 0x00040000u  /* servo not initialised with a valid config */
#define IJC_ST_FAULT        0x00080000u  /* a fault is latched: output is the safe output */
#define IJC_ST_FAULT_ANY    0x000F0000u

typedef struct {
    ijc_pi_state_t  pi;      /* the scheme's integrator */
    ijc_sat_state_t sat_v, sat_a, sat_u;
    ijc_svf_state_t svf;
    real_t          u_last;  /* last good command [V] */
    uint32_t        fault;   /* latched fault bits (IJC_ST_FAULT_*) */
} ijc_servo_state_t;

typedef struct {
    ijc_servo_cfg_t   cfg;
    bool              ok;        /* init succeeded */
    ijc_pi_t          pi;        /* coefficients of the integrator stage */
    ijc_sat_t         sat_v, sat_a, sat_u;
    ijc_svf_t         svf;
    real_t            pg_e, pg_de, pg_dde; /* equivalent regulators: PI input = pg_e e + pg_de e' + pg_dde e'' */
    real_t            sp_d;      /* 1 when set-point derivatives enter e', e'' (feedforward on), else 0 */
    real_t            ff_p;      /* vel_d  -> velocity reference u_P  [-]            */
    real_t            ff_v;      /* acc_d  -> velocity-loop input      [s]            */
    real_t            ff_a;      /* acc_d  -> acceleration reference u_V [-]          */
    real_t            ff_uv;     /* vel_d  -> voltage [V s/rad]                       */
    real_t            ff_ua;     /* acc_d  -> voltage [V s^2/rad]                     */
    ijc_servo_state_t st;
} ijc_servo_t;

void      ijc_servo_cfg_default(ijc_servo_cfg_t *cfg);
ijc_err_t ijc_servo_validate(const ijc_servo_cfg_t *cfg);
/* Validates, precomputes coefficients and resets at pos0 = 0.  On error the
 * servo is left unconfigured: every step returns the safe output 0 V with
 * IJC_ST_FAULT_CONFIG | IJC_ST_FAULT. */
ijc_err_t ijc_servo_init(ijc_servo_t *s, const ijc_servo_cfg_t *cfg);
/* Clears integrators, rate-limiter memories and latched faults; the filter
 * starts at rest at the measured position pos0 [rad] (velocity 0). */
void      ijc_servo_reset(ijc_servo_t *s, real_t pos0);
/* One control period.  out may be NULL.  Returns the status word. */
uint32_t  ijc_servo_step(ijc_servo_t *s, const ijc_servo_in_t *in, ijc_servo_out_t *out);
/* One control period for n independent servos (joints x scenarios), one call. */
void      ijc_servo_step_batch(ijc_servo_t *s, size_t n, const ijc_servo_in_t *in,
                               ijc_servo_out_t *out, uint32_t *status);
/* Reset n servos, pos0[i] each (pos0 may be NULL: all at 0). */
void      ijc_servo_reset_batch(ijc_servo_t *s, size_t n, const real_t *pos0);

#ifdef __cplusplus
}
#endif
#endif /* IJC_RT_H */
