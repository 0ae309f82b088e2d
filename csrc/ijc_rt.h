/*
 * ijc_rt.h -- independent-joint-control runtime: the one public header.
 *
 * Fixed-sample-rate, portable C99 servo core for robot joints:
 *   - saturation block with optional rate limit            (ijc_sat_*)
 *   - discrete PI  K (1 + s Ti) / s with anti-windup       (ijc_pi_*)
 *   - state variable filter for velocity / acceleration    (ijc_svf_*)
 *   - joint servo: nested schemes 1/2/3 of docs/theory.md §2, the equivalent
 *     PI / PID / PIDD2 regulators of section 5, decentralized feedforward
 *     (section 4) and a computed-torque feedforward voltage input (section 6),
 *     with fault latching and a batch step                 (ijc_servo_*)
 *
 * Sources: one file per block (csrc/ijc_<block>.c); the time-series loops
 * ijc_*_run and ijc_rls_covariance are in csrc/ijc_host.c (host-side: a
 * firmware steps each block once a period and need not compile it); the relay
 * autotune block, csrc/ijc_relay.c, is optional too.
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
    IJC_E_NULL = 1,          /**< a pointer argument is NULL */
    IJC_E_T = 2,             /**< sample period T: must be finite and >= IJC_T_MIN (1e-9 s) */
    /* saturation block */
    IJC_E_SAT_LIMITS = 10,   /**< lo/hi: must be finite with lo < hi */
    IJC_E_SAT_RATE = 11,     /**< rate: must be finite and >= 0 */
    /* PI block */
    IJC_E_PI_K = 20,         /**< K: must be finite and > 0 */
    IJC_E_PI_TI = 21,        /**< Ti: must be finite and >= 0 */
    IJC_E_PI_DISC = 22,      /**< disc: unknown discretization method */
    IJC_E_PI_AW = 23,        /**< aw: unknown anti-windup method */
    IJC_E_PI_TT = 24,        /**< Tt: must be finite and >= T (back-calculation) */
    IJC_E_PI_LIMITS = 25,    /**< u_min/u_max: must be finite with u_min < u_max */
    /* state variable filter */
    IJC_E_SVF_WN = 30,       /**< wn: must be finite, > 0, and wn*T < pi */
    IJC_E_SVF_ZETA = 31,     /**< zeta: must be finite and > 0 */
    IJC_E_SVF_DISC = 32,     /**< disc: unknown discretization method */
    IJC_E_SVF_INPUT = 33,    /**< input: unknown SVF input kind */
    /* joint servo */
    IJC_E_SCHEME = 40,       /**< scheme: unknown scheme */
    IJC_E_K_TP = 41,         /**< k_tp: must be finite and > 0 */
    IJC_E_K_TV = 42,         /**< k_tv: must be finite and > 0 for this scheme */
    IJC_E_K_TA = 43,         /**< k_ta: must be finite and > 0 for this scheme */
    IJC_E_K_P = 44,          /**< K_P: must be finite and > 0 */
    IJC_E_T_P = 45,          /**< T_P: must be finite and > 0 (scheme 1 / PI) */
    IJC_E_K_V = 46,          /**< K_V: must be finite and > 0 */
    IJC_E_T_V = 47,          /**< T_V: must be finite and >= 0 */
    IJC_E_K_A = 48,          /**< K_A: must be finite and > 0 */
    IJC_E_T_A = 49,          /**< T_A: must be finite and >= 0 */
    IJC_E_FF_MODE = 50,      /**< ff_mode: unknown feedforward mode */
    IJC_E_FF_KM = 51,        /**< ff_k_m: must be finite and > 0 when feedforward is on */
    IJC_E_FF_TM = 52,        /**< ff_T_m: must be finite and >= 0 when feedforward is on */
    IJC_E_SAFE_MODE = 53,    /**< safe_mode: unknown safe-output mode */
    IJC_E_INPUT_MAX = 54,    /**< input_max: must be finite and > 0 */
    IJC_E_VEL_SOURCE = 55,   /**< vel_source: unknown velocity source */
    IJC_E_SAT_V_UNUSED = 56, /**< sat_v enabled, but this scheme has no velocity reference */
    IJC_E_SAT_A_UNUSED = 57, /**< sat_a enabled, but this scheme has no acceleration reference */
    IJC_E_SAT_V = 58,        /**< sat_v: invalid limits or rate (see IJC_E_SAT_*) */
    IJC_E_SAT_A = 59,        /**< sat_a: invalid limits or rate */
    IJC_E_SAT_U = 60,        /**< sat_u: invalid limits or rate */
    IJC_E_SAFE_VALUE = 61,   /**< safe_value: must be finite and within sat_u limits */
    IJC_E_GAINS = 62,        /**< ijc_servo_set_gains: the servo is unconfigured or adaptive, or the
                                config differs from the running one in more than the gains */
    /* recursive least squares (ijc_rls_*) */
    IJC_E_RLS_N = 70,        /**< n: number of parameters must be 1..IJC_RLS_MAX */
    IJC_E_RLS_LAMBDA = 71,   /**< lambda: forgetting factor must be finite, 0 < lambda <= 1 */
    IJC_E_RLS_SIGMA = 72,    /**< sigma: F(0) = sigma I, must be finite and > 0 */
    IJC_E_RLS_FORM = 73,     /**< form: unknown RLS form */
    IJC_E_RLS_BOUND = 74,    /**< bound: unknown covariance-bound mode */
    IJC_E_RLS_TRACE = 75,    /**< trace_max: must be finite and >= n * max(sigma, reset_sigma) */
    IJC_E_RLS_RESET = 76,    /**< reset_sigma: must be finite and > 0 */
    IJC_E_RLS_B0_INDEX = 77, /**< b0_index: must be -1 (no projection) or < n */
    IJC_E_RLS_B0 = 78,       /**< b0_min/b0_max: finite, b0_min < b0_max, interval excludes 0 */
    IJC_E_RLS_DEADZONE = 79, /**< dead_zone: must be finite and >= 0 */
    /* adaptive velocity loop (ijc_adapt_*) */
    IJC_E_AD_MODEL = 80,     /**< model: unknown subsystem model (1, 2, 3) */
    IJC_E_AD_NJOINTS = 81,   /**< n_joints: must be 1..IJC_MAX_JOINTS */
    IJC_E_AD_JOINT = 82,     /**< joint: own index must be < n_joints */
    IJC_E_AD_NPARAM = 83,    /**< model/n_joints: more parameters than IJC_RLS_MAX */
    IJC_E_AD_CR = 84,        /**< c_R1: must be finite with |c_R1| < 1 (C_R stable) */
    IJC_E_AD_INIT = 85,      /**< init: unknown initial-estimate mode */
    IJC_E_AD_J = 86,         /**< J: drive inertia must be finite and > 0 */
    IJC_E_AD_BV = 87,        /**< B_v: viscous friction must be finite and >= 0 */
    IJC_E_AD_KT = 88,        /**< K_t: torque constant must be finite and > 0 */
    IJC_E_AD_KB = 89,        /**< K_B: back-emf constant must be finite and >= 0 */
    IJC_E_AD_RM = 90,        /**< R_m: armature resistance must be finite and > 0 */
    IJC_E_AD_GEAR = 91,      /**< n_gear: gear ratio must be finite and > 0 */
    IJC_E_AD_B0 = 92,        /**< b0_min/b0_max: finite, 0 < b0_min < b0_max (or both 0 = auto
                                with init = drive) and the crude b0 must be finite, > 0 */
    IJC_E_AD_LEARN_AMP = 93, /**< learn_amp: must be finite and >= 0 */
    IJC_E_AD_LEARN_TIME = 94,/**< learn_time: must be finite and >= 0 */
    IJC_E_AD_LEARN_HOLD = 95,/**< learn_hold: must be >= 1 sample */
    IJC_E_AD_STORAGE = 96,   /**< scheme ADAPTIVE: no ijc_adapt_t attached (ijc_servo_attach_adaptive) */
    /* antagonistic variable-stiffness block (ijc_vsa_*) */
    IJC_E_VSA_LAW = 200,       /**< law: unknown spring law */
    IJC_E_VSA_K = 201,         /**< k: spring torque scale must be finite and > 0 */
    IJC_E_VSA_A = 202,         /**< a: spring shape constant must be finite and > 0 */
    IJC_E_VSA_DEFL = 203,      /**< defl_max: deflection limit must be finite and > 0 */
    IJC_E_VSA_PRESET_MAX = 204, /**< preset_max: must be finite with 0 <= preset_max <= defl_max */
    IJC_E_VSA_GEAR = 205,      /**< gear: must be finite and > 0 */
    IJC_E_VSA_CMD = 206,       /**< cmd: unknown command kind */
    IJC_E_VSA_COEFF = 207,     /**< k, a, defl_max: the largest stiffness or spring torque
                                (at the deflection limit) is not finite */
    IJC_E_VSA_STIFFNESS = 210, /**< requested stiffness outside [sigma_min, sigma_max]: refused */
    IJC_E_VSA_PRESET = 211,    /**< requested preset outside [0, preset_max]: refused */
    IJC_E_VSA_DEFLECTION = 212, /**< |q - qbar| + p > defl_max: beyond the spring travel */
    IJC_E_VSA_INPUT = 213,     /**< a non-finite argument or result */
    IJC_E_VSA_UNINIT = 214,    /**< the block was not initialised with a valid config */
    IJC_E_RLS_FACT = 98,     /**< fact: unknown RLS covariance factorisation (FULL, UD) */
    IJC_E_RELAY_D = 220,     /**< d: relay amplitude must be finite and > 0 */
    IJC_E_RELAY_LIMIT = 221, /**< bias/u_max: finite, u_max > 0 and |bias| + d <= u_max */
    IJC_E_RELAY_HYST = 222,  /**< hyst: hysteresis must be finite and >= 0 */
    IJC_E_RELAY_EMAX = 223,  /**< e_max: must be finite and > hyst */
    IJC_E_RELAY_CYCLES = 224,/**< n_cycles 2..64, skip_cycles <= 64 */
    IJC_E_RELAY_TOL = 225,   /**< tol: must be finite with 0 < tol < 1 */
    IJC_E_RELAY_STEPS = 226, /**< max_steps: must be >= 4 samples */
    IJC_E_COEFF = 97         /* a product or ratio of the gains (K Ti, K T, K_V K_P k_tp, 1/(k_m K_V),
                                ...) is not finite, or a signal of the step could come within 2^24
                                of overflow for benign inputs: the gains are out of range */
} ijc_err_t;

/* ------------------------------------------------------------------------ */
/* Saturation block: y = clamp(x, lo, hi), then optionally |dy/dt| <= rate.  */
/* ------------------------------------------------------------------------ */
/** @brief Configuration of the saturation block: filled by the caller (units on every field), checked by its validate call. */
typedef struct {
    bool   enabled;   /**< false: the block passes its input through unchanged */
    real_t lo;        /**< lower limit [unit of the signal], finite, lo < hi  */
    real_t hi;        /**< upper limit [unit of the signal], finite           */
    real_t rate;      /**< rate limit [unit of the signal / s]; 0 = no limit  */
} ijc_sat_cfg_t;

/** @brief Run-time state of the saturation block: cleared by its reset call, never read before init. */
typedef struct {
    real_t y_prev;    /**< last output [unit of the signal] (rate limiter memory) */
} ijc_sat_state_t;

/** @brief Instance of the saturation block: configuration, coefficients precomputed at init and state, all caller-owned (no allocation). */
typedef struct {
    ijc_sat_cfg_t   cfg;   /**< configuration, copied at init */
    real_t          dmax;   /**< rate * T: largest step per sample [unit] */
    ijc_sat_state_t st;   /**< run-time state */
    bool            ok;   /**< init succeeded (a step of an uninitialised block faults) */
} ijc_sat_t;

/* Saturation flags (ijc_sat_step *flags, bit-or of): */
#define IJC_SAT_HI   0x1u   /**< output held at (or rate-limited below) the input: limiting from above */
#define IJC_SAT_LO   0x2u   /**< limiting from below */
#define IJC_SAT_RATE 0x4u   /**< the rate limit acted this sample */
#define IJC_SAT_FAULT 0x8u  /**< non-finite input: the previous output is held, state unchanged */

void       ijc_sat_cfg_default(ijc_sat_cfg_t *cfg);   /**< disabled, lo=-1, hi=1, rate=0 */
/** @brief Check a saturation config.
 *  @param cfg config (lo/hi [signal unit], rate [signal unit/s])
 *  @return IJC_OK or the ijc_err_t of the first bad field */
ijc_err_t  ijc_sat_validate(const ijc_sat_cfg_t *cfg);
/** @brief Validate cfg and initialise s (memory at 0, clamped).
 *  @param s caller-owned block  @param cfg config  @param T sample period [s]
 *  @return IJC_OK or an ijc_err_t */
ijc_err_t  ijc_sat_init(ijc_sat_t *s, const ijc_sat_cfg_t *cfg, real_t T);
void       ijc_sat_reset(ijc_sat_t *s, real_t y0);
/* One sample; flags may be NULL.  A non-finite x returns the previous output. */
/** @brief One sample of the limiter.
 *  @param s block  @param x input [signal unit]  @param flags IJC_SAT_* out (may be NULL)
 *  @return limited output [signal unit] (the previous one for a non-finite x) */
real_t     ijc_sat_step(ijc_sat_t *s, real_t x, uint32_t *flags);
/** State-explicit form (used by the servo so that a sample commits only if finite). */
real_t     ijc_sat_apply(const ijc_sat_t *s, ijc_sat_state_t *st, real_t x, uint32_t *flags);
/** n samples in one call: y[k] = step(x[k]); flags may be NULL. */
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
/* Proven bound (test_pi_recovery_bound, tests/test_pi.py): once the          */
/* error has the sign that leaves the limit, the output is strictly inside    */
/* the limit after at most 2 samples (Tustin) or 1 sample (backward Euler)    */
/* (strictly: by at least K T |e|, which must exceed the rounding of u_max).  */
/* ------------------------------------------------------------------------ */
typedef enum { IJC_DISC_TUSTIN = 0, IJC_DISC_BACKWARD_EULER = 1 } ijc_disc_t;
typedef enum { IJC_AW_CLAMP = 0, IJC_AW_BACKCALC = 1, IJC_AW_NONE = 2 } ijc_aw_t;

/** @brief Configuration of the PI regulator: filled by the caller (units on every field), checked by its validate call. */
typedef struct {
    real_t     K;        /**< integral gain [output unit / (input unit * s)], > 0 */
    real_t     Ti;       /**< zero time constant [s], >= 0 (proportional gain K*Ti) */
    real_t     T;        /**< sample period [s], > 0 */
    ijc_disc_t disc;     /**< discretization of 1/s (default Tustin) */
    ijc_aw_t   aw;       /**< anti-windup method (default clamping) */
    real_t     Tt;       /**< tracking time constant [s], >= T (back-calculation only) */
    bool       limit;    /**< true: output limited to [u_min, u_max] by ijc_pi_step */
    real_t     u_min;    /**< lower output limit [output unit] */
    real_t     u_max;    /**< upper output limit [output unit] */
} ijc_pi_cfg_t;

/** @brief Run-time state of the PI regulator: cleared by its reset call, never read before init. */
typedef struct {
    real_t I;            /**< integrator state [output unit] */
    real_t e_prev;       /**< previous error [input unit] (Tustin) */
    real_t u_prev;       /**< last output of ijc_pi_step [output unit] (held on a fault) */
} ijc_pi_state_t;

/** @brief Instance of the PI regulator: configuration, coefficients precomputed at init and state, all caller-owned (no allocation). */
typedef struct {
    ijc_pi_cfg_t   cfg;   /**< configuration, copied at init */
    real_t         kp;   /**< K*Ti                  [output/input] */
    real_t         ki;   /**< K*T/2 (Tustin) or K*T [output/input] */
    real_t         kt;   /**< T/Tt (back-calculation gain), 0 otherwise */
    ijc_pi_state_t st;   /**< run-time state */
    bool           ok;   /**< init succeeded (a step of an uninitialised block faults) */
} ijc_pi_t;

void      ijc_pi_cfg_default(ijc_pi_cfg_t *cfg);  /**< K=1, Ti=0, T=0.01, Tustin, clamp, Tt=0.1, no limits */
/** @brief Check a PI config (fields and the derived gains K Ti, K T).
 *  @param cfg config (K [out/(in s)], Ti, T, Tt [s], u_min/u_max [out])
 *  @return IJC_OK or the ijc_err_t of the first bad field */
ijc_err_t ijc_pi_validate(const ijc_pi_cfg_t *cfg);
/** @brief Validate cfg, precompute kp, ki, kt and reset.
 *  @param pi caller-owned block  @param cfg config  @return IJC_OK or an ijc_err_t */
ijc_err_t ijc_pi_init(ijc_pi_t *pi, const ijc_pi_cfg_t *cfg);
void      ijc_pi_reset(ijc_pi_t *pi, real_t I0);
/* One sample with the block's own output limits; flags (IJC_SAT_*) may be NULL.
 * A non-finite e, or an overflow, holds the previous output and state and
 * sets IJC_SAT_FAULT. */
/** @brief One PI sample with the block's own limits.
 *  @param pi block  @param e error [input unit]  @param flags IJC_SAT_* out (may be NULL)
 *  @return output [output unit]; on a fault the previous one (state unchanged) */
real_t    ijc_pi_step(ijc_pi_t *pi, real_t e, uint32_t *flags);
/** Two-phase form for cascades: the unsaturated output for error e ... */
real_t    ijc_pi_output(const ijc_pi_t *pi, const ijc_pi_state_t *st, real_t e);
/** ... then the state update, given what the downstream limiter made of it.
 * u: the signal entering the limiter (PI output plus anything added after it),
 * u_sat: the limiter's output, inhibit: +1/-1 freezes positive/negative
 * integration (a further limit downstream), 0 none. */
void      ijc_pi_update(const ijc_pi_t *pi, ijc_pi_state_t *st, real_t e,
                        real_t u, real_t u_sat, int inhibit);
/** n samples of ijc_pi_step in one call; flags may be NULL. */
void      ijc_pi_run(ijc_pi_t *pi, const real_t *e, real_t *u, uint32_t *flags, size_t n);

/* ------------------------------------------------------------------------ */
/* State variable filter (docs/theory.md §3)                                 */
/*   x1' = x2,  x2' = wn^2 (w - x1) - 2 zeta wn x2                            */
/*   outputs: x1 (filtered input), x2 (its derivative),                       */
/*            wn^2 (w - x1) - 2 zeta wn x2 (its second derivative)            */
/* Input kind POSITION: w = measured position -> (theta, theta', theta'').    */
/* Input kind VELOCITY: w = measured velocity (tachometer); the servo then    */
/*   uses the measured velocity itself and x2 (filtered derivative of the     */
/*   velocity) as the acceleration estimate.                                  */
/* Discretized at T by Tustin (bilinear, default: every output has direct     */
/* feed-through, state in the scipy cont2discrete 'bilinear' realization) or  */
/* by exact zero-order hold (outputs x1, x2 lag one sample behind the input;  */
/* the acceleration output combines the current input with those lagging     */
/* states, so for slow signals its relative error is about wn^2 T/(2 w):      */
/* prefer Tustin for acceleration estimates).                                 */
/* Steady-state gains are exact in both: a constant input gives zero          */
/* derivatives.                                                               */
/* ------------------------------------------------------------------------ */
typedef enum { IJC_SVF_TUSTIN = 0, IJC_SVF_ZOH = 1 } ijc_svf_disc_t;
typedef enum { IJC_SVF_POSITION = 0, IJC_SVF_VELOCITY = 1 } ijc_svf_input_t;

/** @brief Configuration of the state variable filter: filled by the caller (units on every field), checked by its validate call. */
typedef struct {
    real_t          wn;     /**< filter natural frequency [rad/s], > 0, wn*T < pi */
    real_t          zeta;   /**< filter damping [-], > 0 (0.7 typical) */
    real_t          T;      /**< sample period [s], > 0 */
    ijc_svf_disc_t  disc;   /**< discretization (default Tustin) */
    ijc_svf_input_t input;  /**< what the filter is fed (default position) */
} ijc_svf_cfg_t;

/** @brief Run-time state of the state variable filter: cleared by its reset call, never read before init. */
typedef struct {
    real_t x[2];            /**< discrete state (input unit, input unit / s for ZOH) */
    real_t w_prev;          /**< last finite input [input unit] (held on a non-finite input) */
} ijc_svf_state_t;

/** @brief Instance of the state variable filter: configuration, coefficients precomputed at init and state, all caller-owned (no allocation). */
typedef struct {
    ijc_svf_cfg_t   cfg;   /**< configuration, copied at init */
    real_t          Ad[2][2];   /**< x(k+1) = Ad x(k) + Bd w(k) */
    real_t          Bd[2];   /**< Bd */
    real_t          Cd[3][2];   /**< y(k) = Cd x(k) + Dd w(k), y = (w~, w~', w~'') */
    real_t          Dd[3];   /**< Dd */
    real_t          xss[2];     /**< steady state per unit constant input */
    ijc_svf_state_t st;   /**< run-time state */
    bool            ok;   /**< init succeeded (a step of an uninitialised block faults) */
} ijc_svf_t;

void      ijc_svf_cfg_default(ijc_svf_cfg_t *cfg);  /**< wn=100 rad/s, zeta=0.7, T=0.01, Tustin, position */
/** @brief Check an SVF config and its discretised matrices (finite, no overflow for benign inputs).
 *  @param cfg config (wn [rad/s], zeta [-], T [s])
 *  @return IJC_OK or the ijc_err_t of the first bad field (IJC_E_SVF_ZETA for non-representable matrices) */
ijc_err_t ijc_svf_validate(const ijc_svf_cfg_t *cfg);
/** @brief Validate cfg, discretise (Tustin or ZOH) and reset at rest at 0.
 *  @param f caller-owned block  @param cfg config  @return IJC_OK or an ijc_err_t */
ijc_err_t ijc_svf_init(ijc_svf_t *f, const ijc_svf_cfg_t *cfg);
/** Reset to rest at a constant input w0 (zero derivatives). */
void      ijc_svf_reset(ijc_svf_t *f, real_t w0);
/** One sample: y[0] = filtered input, y[1] = derivative, y[2] = second derivative.
 * A non-finite w is replaced by the last finite input (sensor drop-out hold)
 * and the call returns false. */
bool      ijc_svf_step(ijc_svf_t *f, real_t w, real_t y[3]);
bool      ijc_svf_apply(const ijc_svf_t *f, ijc_svf_state_t *st, real_t w, real_t y[3]);
/** n samples in one call; y is n x 3 (row k = outputs at sample k).
 * Returns the number of non-finite inputs that were replaced. */
size_t    ijc_svf_run(ijc_svf_t *f, const real_t *w, real_t *y, size_t n);

/* ------------------------------------------------------------------------ */
/* Recursive least squares with forgetting factor (docs/theory.md §7)        */
/*                                                                            */
/* One update, given the regressor phi = phi(k-1) and the measured target     */
/* y = y(k) (for the adaptive loop y = C_R ydot(k)):                          */
/*   a priori error  eps = y - theta^T phi                                    */
/*   g = F phi,  s = phi^T F phi                                              */
/*   APRIORI (Landau, T4.3.14-15; default):                                   */
/*      theta += g eps / (1 + s)                                              */
/*   EXACT (exponentially weighted least squares):                            */
/*      theta += g eps / (lambda + s)          (= F(k) phi eps)               */
/*   both:  F = (F - g g^T / (lambda + s)) / lambda                           */
/* For lambda = 1 both equal the batch least-squares estimate regularized by  */
/* (theta - theta0)^T F(0)^-1 (theta - theta0); for lambda < 1 the EXACT form */
/* minimizes sum_j lambda^(k-j) e_j^2 + lambda^k (theta-theta0)^T F(0)^-1 (..)*/
/*                                                                            */
/* Numerical safety (every step, in this order):                              */
/*  1. non-finite phi or y, or a non-finite / overflowing intermediate: the   */
/*     sample is rejected, theta and F are left exactly as they were          */
/*     (IJC_RLS_REJECTED);                                                    */
/*  2. dead zone: |eps| <= dead_zone freezes theta AND F (no wind-up while    */
/*     the error is at noise level; IJC_RLS_DEADZONE); 0 = off;               */
/*  3. symmetric update: only the upper triangle is computed and mirrored, so */
/*     F is exactly (bitwise) symmetric at all times;                         */
/*  4. positive definiteness: every update checks that every entry of the   */
/*     new F is finite and its diagonal > 0 (F - g g^T / (lambda + s) with    */
/*     lambda + s > 0 is PD in exact arithmetic); the full certificate        */
/*     (Rump's test: Cholesky of F - 2 (n+1) eps trace(F) I succeeds, which   */
/*     proves lambda_min(F) > 0 despite rounding) runs when cond F may have   */
/*     grown by more than max(2, (n+1)/2) since the last one (the product of  */
/*     (lambda + s) / lambda bounds that growth), after IJC_RLS_PD_PERIOD     */
/*     updates without one, and when the SCALE bound acts; if a check fails   */
/*     (round-off, or cond F beyond about 1/(2 (n+1) eps): 4e5 in float for   */
/*     n = 11), F is reset to reset_sigma I (IJC_RLS_NOT_PD |                 */
/*     IJC_RLS_COV_RESET);                                                    */
/*  5. covariance bound: if trace F > trace_max, F is reset to reset_sigma I  */
/*     (bound RESET, default) or scaled to trace trace_max (bound SCALE)      */
/*     (IJC_RLS_COV_RESET); n * reset_sigma <= trace_max is validated, so     */
/*     after every update 0 < eig(F) <= trace F <= trace_max, exactly (no     */
/*     ulp tolerance) for the trace as ijc_rls_trace sums it.  Bound NONE:    */
/*     n * max(sigma, reset_sigma) must be finite (validated); a growing F    */
/*     whose trace overflows fails step 4 and is reset;                       */
/*  6. projection: theta[b0_index] is clamped into [b0_min, b0_max], an       */
/*     interval that excludes 0 (IJC_RLS_PROJECTED).                          */
/* Memory: fixed, IJC_RLS_MAX parameters (F stored full, IJC_RLS_MAX^2).      */
/* Raise IJC_RLS_MAX by compiling every unit (and the cffi build) with        */
/* -DIJC_RLS_MAX=<n>; model 1 needs 2 + 3 N parameters, model 3 2 N + 1.      */
/* ------------------------------------------------------------------------ */
#ifndef IJC_RLS_MAX
#define IJC_RLS_MAX 12
#endif
#ifndef IJC_RLS_PD_PERIOD
#define IJC_RLS_PD_PERIOD 8   /**< longest run of updates without the full PD certificate [updates] */
#endif

typedef enum { IJC_RLS_APRIORI = 0, IJC_RLS_EXACT = 1 } ijc_rls_form_t;
/** How the covariance is stored and updated (docs/theory.md section 11):
 *  FULL: F itself, the update of step 3 with the certificate of step 4;
 *  UD:   Bierman's factorisation F = U D U^T (U unit upper triangular, D
 *        diagonal > 0) updated by his rank-one algorithm: F is positive
 *        definite by construction, no certificate (default in float). */
typedef enum { IJC_RLS_FACT_FULL = 0, IJC_RLS_FACT_UD = 1 } ijc_rls_fact_t;
typedef enum { IJC_RLS_BOUND_NONE = 0, IJC_RLS_BOUND_RESET = 1, IJC_RLS_BOUND_SCALE = 2 } ijc_rls_bound_t;

/* ijc_rls_update flags (bit-or of): */
#define IJC_RLS_UPDATED   0x01u  /**< theta and F were updated */
#define IJC_RLS_DEADZONE  0x02u  /**< |eps| <= dead_zone: theta and F frozen */
#define IJC_RLS_REJECTED  0x04u  /**< non-finite data or intermediate: sample rejected */
#define IJC_RLS_PROJECTED 0x08u  /**< theta[b0_index] was clamped into [b0_min, b0_max] */
#define IJC_RLS_COV_RESET 0x10u  /**< the covariance bound acted (reset or scale) */
#define IJC_RLS_NOT_PD    0x20u  /**< the updated F failed the Cholesky test (then reset) */

/** @brief Configuration of the recursive least squares estimator: filled by the caller (units on every field), checked by its validate call. */
typedef struct {
    uint32_t        n;          /**< number of parameters, 1..IJC_RLS_MAX */
    real_t          lambda;     /**< forgetting factor [-], 0 < lambda <= 1 (default 0.98) */
    real_t          sigma;      /**< F(0) = sigma I [(theta unit)^2 / (target unit)^2 ... per entry: the
                                   prior variance of each parameter relative to unit noise]; default 100 */
    ijc_rls_form_t  form;       /**< APRIORI (Landau, default) or EXACT weighted LS */
    ijc_rls_bound_t bound;      /**< covariance bound: RESET (default), SCALE, NONE */
    real_t          trace_max;  /**< largest trace of F [(theta unit)^2]; default 1e4 */
    real_t          reset_sigma;/**< F after a bound/PD reset = reset_sigma I [(theta unit)^2]; default 100 */
    int32_t         b0_index;   /**< parameter kept in [b0_min, b0_max]; -1: none (default 0) */
    real_t          b0_min;     /**< projection interval [theta unit], excludes 0 (default 1e-6) */
    real_t          b0_max;     /**< (default 1e6) */
    real_t          dead_zone;  /**< no update while |eps| <= dead_zone [target unit]; 0 = off (default) */
    ijc_rls_fact_t  fact;       /**< covariance factorisation: UD (default in float) or FULL (default in double) */
} ijc_rls_cfg_t;

/** @brief Run-time state of the recursive least squares estimator: cleared by its reset call, never read before init. */
typedef struct {
    real_t   theta[IJC_RLS_MAX];               /**< estimate theta^(k) */
    real_t   F[IJC_RLS_MAX * IJC_RLS_MAX];     /**< row-major n x n (stride n).  FULL: the covariance,
                                                  symmetric.  UD: its factors, D on the diagonal, the
                                                  strict upper triangle of U above it, 0 below
                                                  (read the covariance with ijc_rls_covariance) */
    real_t   eps;          /**< last a priori error [target unit] (0 if rejected) */
    uint32_t n_updates;    /**< accepted updates */
    uint32_t n_deadzone;   /**< samples frozen by the dead zone */
    uint32_t n_rejected;   /**< samples rejected (non-finite data or intermediate) */
    uint32_t n_projected;  /**< projections of theta[b0_index] */
    uint32_t n_resets;     /**< covariance resets / scalings (bound or PD failure) */
    real_t   pd_growth;    /**< product of (lambda + s) / lambda since the last PD certificate [-]
                              (bounds the growth of cond F; certificate when > 2) */
    uint32_t pd_age;       /**< accepted updates since the last PD certificate or reset */
    real_t   trace;        /**< trace of F exactly as trace_of sums it (kept by every change of F,
                              so ijc_rls_trace costs O(1) for the U-D form too) */
} ijc_rls_state_t;

/** @brief Instance of the recursive least squares estimator: configuration, coefficients precomputed at init and state, all caller-owned (no allocation). */
typedef struct {
    ijc_rls_cfg_t   cfg;   /**< configuration, copied at init */
    real_t          theta0[IJC_RLS_MAX];       /**< initial estimate restored by ijc_rls_reset */
    ijc_rls_state_t st;   /**< run-time state */
} ijc_rls_t;

void      ijc_rls_cfg_default(ijc_rls_cfg_t *cfg);   /**< n=3, defaults above */
/** @brief Check an RLS config (n, lambda, sigma, bound, trace of sigma I and reset_sigma I, projection).
 *  @param cfg config  @return IJC_OK or the ijc_err_t of the first bad field */
ijc_err_t ijc_rls_validate(const ijc_rls_cfg_t *cfg);
/* theta0 may be NULL (zeros); it is projected.  Non-finite entries -> 0. */
/** @brief Validate cfg, set theta0 (projected) and F = sigma I.
 *  @param r caller-owned block  @param cfg config  @param theta0 n initial estimates (may be NULL: zeros)
 *  @return IJC_OK or an ijc_err_t */
ijc_err_t ijc_rls_init(ijc_rls_t *r, const ijc_rls_cfg_t *cfg, const real_t *theta0);
/** theta = theta0 (NULL: the one given at init), F = sigma I, counters 0. */
void      ijc_rls_reset(ijc_rls_t *r, const real_t *theta0);
/** theta^T phi (phi has n entries); non-finite result possible only for non-finite phi. */
real_t    ijc_rls_predict(const ijc_rls_t *r, const real_t *phi);
/** Update record of the two-phase form: ijc_rls_prepare decides a sample
 * without changing the state, ijc_rls_commit applies it (in place; the
 * covariance is never copied).  A caller that discards the sample simply
 * drops the record: theta, F and the counters stay bit-identical. */
typedef struct {
    uint32_t flags;               /**< IJC_RLS_* outcome so far (commit may add COV_RESET / NOT_PD) */
    real_t   eps;                 /**< a priori error [target unit] */
    real_t   den;                 /**< lambda + phi^T F phi [-] */
    real_t   g[IJC_RLS_MAX];      /**< F phi */
    real_t   f[IJC_RLS_MAX];      /**< UD: U^T phi (unused by FULL) */
    real_t   th[IJC_RLS_MAX];     /**< the new (projected) estimate */
} ijc_rls_upd_t;
/** @brief Phase 1 of an update: decide the sample without changing st.
 *  @param r block (config)  @param st state read  @param phi regressor (n)  @param y target [target unit]
 *  @param upd update record written  @return IJC_RLS_* flags of the decision */
uint32_t  ijc_rls_prepare(const ijc_rls_t *r, const ijc_rls_state_t *st, const real_t *phi,
                          real_t y, ijc_rls_upd_t *upd);
/** @brief Phase 2: apply a prepared record to st in place (never leaves a non-finite state).
 *  @param r block  @param st state updated  @param upd record from ijc_rls_prepare
 *  @return final IJC_RLS_* flags (COV_RESET / NOT_PD may be added) */
uint32_t  ijc_rls_commit(const ijc_rls_t *r, ijc_rls_state_t *st, const ijc_rls_upd_t *upd);
/** One update; returns IJC_RLS_* flags; eps (may be NULL) gets the a priori error. */
uint32_t  ijc_rls_update(ijc_rls_t *r, const real_t *phi, real_t y, real_t *eps);
/** State-explicit form (used by the adaptive servo so that a sample commits only if finite). */
uint32_t  ijc_rls_apply(const ijc_rls_t *r, ijc_rls_state_t *st, const real_t *phi, real_t y);
/** m updates in one call: phi is m x n row-major, y has m entries.  eps, flags
 * (m entries) and theta_hist (m x n: theta after each update) may be NULL.
 * Returns the number of rejected samples. */
size_t    ijc_rls_run(ijc_rls_t *r, const real_t *phi, const real_t *y, size_t m,
                      real_t *eps, uint32_t *flags, real_t *theta_hist);
/** trace of F (UD: sum over j of d_j (1 + sum_{i<j} u_ij^2), in that order) */
real_t    ijc_rls_trace(const ijc_rls_t *r);
/** The covariance F (n x n, row-major) of either factorisation (UD: U D U^T). */
void      ijc_rls_covariance(const ijc_rls_t *r, real_t *F);

/* ------------------------------------------------------------------------ */
/* Decentralized adaptive velocity loop (docs/theory.md §7, thesis ch. 4)    */
/*                                                                            */
/* Coordinates: the loop works on whatever coordinate the servo is fed.  The */
/* rig feeds MOTOR-side angles theta = n q [rad] and the bus carries the      */
/* motor-side positions/velocities of all joints.  The models are linear, so  */
/* a scaling of y only rescales the parameters; the crude initial estimate    */
/* takes that into account through joint_side (see below).                   */
/*                                                                            */
/* Per sample k (thesis Fig. 4.2), own velocity w = ydot (vel_source):        */
/*  1. eps(k) = C_R w(k) - theta^(k-1)^T phi(k-1), C_R w(k) = w(k) + c_R1 w(k-1),*/
/*     phi(k-1) holding the input ACTUALLY APPLIED at k-1 (after sat_u);      */
/*     RLS update -> theta^(k)  (skipped on the first sample after reset);    */
/*  2. velocity demand wd(k+1) = sat_v( w_r(k+1) + c (y_r(k) - y(k)) ),       */
/*     c = K_P k_tp [1/s], w_r(k+1) = vel_d + T acc_d + T^2/2 jerk_d          */
/*     (the reference velocity one sample ahead);                             */
/*  3. u_a(k) = [C_R wd(k+1) - sum_{l>=1} theta^_l phi_l(k)] / b0^  (T4.3.10), */
/*     C_R wd(k+1) = wd(k+1) + c_R1 wd(k);                                    */
/*  4. v = u_a + v_ff, u = sat_u(v); phi(k)[0] = u - v_ff (the adaptive       */
/*     loop's share of what was applied: v_ff is a known input whose effect   */
/*     the coupling parameters then need not learn).                          */
/* Models (theta, phi), N joints, own joint i, v_j from the bus (own: servo   */
/* input):                                                                     */
/*   1: [b0, r0, c_j0, c_j1, c_j2 (j=0..N-1)], [u, w_i, y_j(k), y_j(k-1), y_j(k-2)] */
/*   2: [b0, r0, h],                             [u, w_i, 1]                  */
/*   3: [b0, r0, c_j0, c_j1 (j != i), h],        [u, w_i, w_j(k), w_j(k-1), 1] */
/* r0 = c_R1 - a1.  Crude initial estimate (T4.2.4-7), init = DRIVE:          */
/*   alpha = K_t / (J R_m) (motor side) or K_t / (n_gear J R_m) (joint_side), */
/*   beta = (B_v + K_t K_B / R_m) / J, a1 = -e^{-beta T},                      */
/*   b0 = (alpha/beta)(1 - e^{-beta T})  (alpha T when beta = 0),             */
/*   theta^(0) = [b0, c_R1 - a1, 0 ...].  init = ZERO: theta^(0) = 0 except   */
/*   b0^ = b0_min (use with a learning signal).                               */
/* Learning signal: for the first learn_time [s] after reset u is a PRBS of   */
/* amplitude learn_amp [V] (16-bit LFSR, seed learn_seed, a new bit every     */
/* learn_hold samples), open loop (learn_closed = false, thesis) or added to  */
/* the adaptive control (learn_closed = true).                                */
/* ------------------------------------------------------------------------ */
#ifndef IJC_MAX_JOINTS
#define IJC_MAX_JOINTS 6
#endif

typedef enum { IJC_AD_MODEL1 = 1, IJC_AD_MODEL2 = 2, IJC_AD_MODEL3 = 3 } ijc_ad_model_t;
typedef enum { IJC_AD_INIT_DRIVE = 0, IJC_AD_INIT_ZERO = 1 } ijc_ad_init_t;

/** @brief Configuration of the adaptive velocity loop: filled by the caller (units on every field), checked by its validate call. */
typedef struct {
    ijc_ad_model_t model;     /**< subsystem model 1, 2 (default) or 3 */
    uint32_t       n_joints;  /**< N, joints on the bus, 1..IJC_MAX_JOINTS (default 1) */
    uint32_t       joint;     /**< own index i, < n_joints (default 0) */
    real_t         c_R1;      /**< C_R(z^-1) = 1 + c_R1 z^-1 [-], |c_R1| < 1; 0 = deadbeat (default) */
    ijc_rls_cfg_t  rls;       /**< estimator; n and b0_index are set from the model (b0 = index 0) */
    real_t         b0_min;    /**< b0^ projection interval [coordinate unit/(s V)]; both 0 (default): */
    real_t         b0_max;    /**<   [b0_crude/10, 10 b0_crude] (init = DRIVE only) */
    ijc_ad_init_t  init;      /**< initial estimate: DRIVE (crude drive model, default) or ZERO */
    real_t         J;         /**< motor-side inertia incl. reflected link inertia J_m + d_ii/n^2 [kg m^2] */
    real_t         B_v;       /**< motor-side viscous friction [N m s/rad] */
    real_t         K_t;       /**< torque constant [N m/A] */
    real_t         K_B;       /**< back-emf constant [V s/rad] */
    real_t         R_m;       /**< armature resistance [Ohm] */
    real_t         n_gear;    /**< gear ratio n [-] (theta = n q) */
    bool           joint_side;/**< false (default): servo fed motor-side angles; true: joint coordinates */
    real_t         learn_amp; /**< learning-signal amplitude [V], >= 0 (default 0 = none) */
    real_t         learn_time;/**< learning-signal duration after reset [s], >= 0 (default 0) */
    uint32_t       learn_hold;/**< samples per PRBS bit, >= 1 (default 1) */
    uint32_t       learn_seed;/**< LFSR seed (0 is replaced by 0xACE1) */
    bool           learn_closed; /**< false: u = PRBS only (default); true: u = adaptive law + PRBS */
} ijc_adapt_cfg_t;

/** @brief Run-time state of the adaptive velocity loop: cleared by its reset call, never read before init. */
typedef struct {
    real_t   phi[IJC_RLS_MAX];/**< phi(k-1), with the applied input */
    real_t   w_prev;          /**< own velocity at k-1 [coordinate unit/s] */
    real_t   wd_prev;         /**< velocity demand wd(k) issued at k-1 [coordinate unit/s] */
    real_t   yh[IJC_MAX_JOINTS][2];   /**< model 1: y_j(k-1), y_j(k-2) */
    real_t   wh[IJC_MAX_JOINTS];      /**< model 3: w_j(k-1) */
    uint32_t k;               /**< samples since reset (saturates) */
    uint32_t lfsr;            /**< PRBS state */
    real_t   prbs;            /**< current PRBS level [-], +-1 */
    uint32_t flags;           /**< last IJC_RLS_* flags */
    bool     primed;          /**< phi(k-1) is valid */
} ijc_adapt_state_t;

/** @brief The parts of ijc_adapt_cfg_t the adaptive loop reads after init (the
 * estimator's own config is kept once, in ijc_rls_t.cfg; the drive constants
 * only enter the crude model a1, b0 and theta0). */
typedef struct {
    ijc_ad_model_t model;      /**< subsystem model 1, 2 or 3 */
    bool           learn_closed; /**< false: u = PRBS only; true: u = adaptive law + PRBS */
    uint8_t        n_joints;   /**< N, joints on the bus, 1..IJC_MAX_JOINTS */
    uint8_t        joint;      /**< own index i, < n_joints */
    real_t         c_R1;       /**< C_R(z^-1) = 1 + c_R1 z^-1 [-] */
    real_t         learn_amp;  /**< learning-signal amplitude [V] */
    uint32_t       learn_hold; /**< samples per PRBS bit, >= 1 */
    uint32_t       learn_seed; /**< LFSR seed (0 is replaced by 0xACE1) */
} ijc_adapt_kept_t;

/** @brief Instance of the adaptive velocity loop: configuration, coefficients precomputed at init and state, all caller-owned (no allocation). */
typedef struct {
    ijc_adapt_kept_t  cfg;         /**< the configuration fields kept after init */
    uint32_t          np;          /**< number of parameters */
    uint32_t          learn_n;     /**< learning samples = round(learn_time / T) */
    real_t            a1;          /**< crude drive model: pole a1 [-] (0 for init = ZERO) */
    real_t            b0;          /**< crude drive model: gain b0 [rad/(s V)] (0 for init = ZERO) */
    ijc_rls_t         rls;         /**< the estimator: config, theta0 and its live state rls.st
                                      (updated in place by ijc_adapt_output) */
    ijc_adapt_state_t st;          /**< the loop's own signal histories */
} ijc_adapt_t;

void      ijc_adapt_cfg_default(ijc_adapt_cfg_t *cfg);
/** @brief Check an adaptive-loop config for sample period T.
 *  @param cfg config  @param T sample period [s]  @return IJC_OK or the ijc_err_t of the first bad field */
ijc_err_t ijc_adapt_validate(const ijc_adapt_cfg_t *cfg, real_t T);
/** @brief Validate, compute the crude estimate and initialise the estimator.
 *  @param a caller-owned block  @param cfg config  @param T sample period [s]  @return IJC_OK or an ijc_err_t */
ijc_err_t ijc_adapt_init(ijc_adapt_t *a, const ijc_adapt_cfg_t *cfg, real_t T);
void      ijc_adapt_reset(ijc_adapt_t *a);
/** Parameter count of a model for N joints (0 if unknown). */
uint32_t  ijc_adapt_nparams(ijc_ad_model_t model, uint32_t n_joints, uint32_t joint);
/** Crude initial estimate a1, b0 of T4.2.4-7 for this config and T. */
void      ijc_adapt_crude(const ijc_adapt_cfg_t *cfg, real_t T, real_t *a1, real_t *b0);
/* ijc_adapt_output flags: the IJC_RLS_* flags of this sample's update, plus */
#define IJC_AD_LEARNING 0x100u   /**< the learning signal is on */
#define IJC_AD_OPEN     0x200u   /**< ... open loop: the output is the learning signal only */
/** Everything one sample of the adaptive loop decides, before it is kept:
 * the estimator update and the loop's new signals.  Filled by
 * ijc_adapt_output, applied by ijc_adapt_commit (or dropped: then nothing
 * changed).  Small: no copy of the covariance or of the loop state. */
typedef struct {
    ijc_rls_upd_t rls;              /**< the estimator's update record */
    real_t        phi[IJC_RLS_MAX]; /**< regressor phi(k); [0] = applied input, set by commit */
    real_t        wd;               /**< velocity demand wd(k+1) [coordinate unit/s] */
    real_t        prbs;             /**< PRBS level after this sample [-] */
    uint32_t      lfsr;             /**< PRBS state after this sample */
    uint32_t      flags;            /**< IJC_RLS_* of the update | IJC_AD_* */
} ijc_adapt_upd_t;
/** Two-phase step (the servo's use; usable stand-alone).  Phase 1: adapt with
 * the new measurement (own position y, own velocity w, bus_pos/bus_vel: the
 * n_joints entries of the bus; the own entries are ignored) and return the
 * adaptive control u_a(k) [V] for the velocity demand wd_next = wd(k+1).
 * Changes nothing: the sample's decisions go into *upd. */
real_t    ijc_adapt_output(const ijc_adapt_t *a, ijc_adapt_upd_t *upd, real_t y, real_t w,
                           const real_t *bus_pos, const real_t *bus_vel, real_t wd_next,
                           uint32_t *flags);
/** Phase 2 (only for a sample that is kept): commit the estimator update and
 * the loop's histories, with the adaptive loop's share of the input actually
 * applied (after saturation, minus any added feedforward) as phi(k)[0].
 * Returns the final IJC_RLS_* flags of the update (0 on the first sample). */
uint32_t  ijc_adapt_commit(ijc_adapt_t *a, const ijc_adapt_upd_t *upd, real_t u_share);
bool      ijc_adapt_state_finite(const ijc_adapt_t *a, const ijc_adapt_state_t *st);

/* ------------------------------------------------------------------------ */
/* Joint servo                                                               */
/* ------------------------------------------------------------------------ */
typedef enum {
    IJC_SCHEME_1 = 1,   /**< PI position:  C_P = K_P (1 + s T_P)/s                          */
    IJC_SCHEME_2 = 2,   /**< P position + PI velocity:  C_P = K_P, C_V = K_V (1 + s T_V)/s   */
    IJC_SCHEME_3 = 3,   /**< P pos + P vel + PI accel:  C_P = K_P, C_V = K_V, C_A = K_A (1 + s T_A)/s */
    IJC_REG_PI = 11,    /**< scheme-1 equivalent:  K_P k_tp (1 + s T_P)/s on e                 */
    IJC_REG_PID = 12,   /**< scheme-2 equivalent:  K_V (1 + s T_V)(K_P k_tp + k_tv s)/s on e   */
    IJC_REG_PIDD2 = 13, /**< scheme-3 equivalent:  K_A (1 + s T_A)(K_V K_P k_tp + K_V k_tv s + k_ta s^2)/s */
    IJC_SCHEME_ADAPTIVE = 20 /* P position (c = K_P k_tp [1/s]) + adaptive velocity loop (docs/theory.md §7) */
} ijc_scheme_t;

typedef enum { IJC_FF_NONE = 0, IJC_FF_DECENTRALIZED = 1 } ijc_ff_mode_t;
typedef enum { IJC_SAFE_ZERO = 0, IJC_SAFE_HOLD = 1, IJC_SAFE_VALUE = 2 } ijc_safe_mode_t;
typedef enum { IJC_VEL_SVF = 0, IJC_VEL_TACH = 1 } ijc_vel_source_t;

/*
 * Validation rule: whatever validates must step.  ijc_servo_validate checks
 * the derived, discretised coefficients (filter matrices, integrator gains,
 * gain products, feedforward ratios, the adaptive 1/b0 floor), not only the
 * fields: for an accepted config, benign inputs (every column |.| <= 1, e.g.
 * zeros, a small or a unit step) never fault, in float and double, for at
 * least 65536 samples even without output limits (with sat_u and
 * anti-windup the integrator is bounded and the horizon unlimited).  Each
 * signal is bounded through the coefficient magnitudes (filter outputs by
 * 16 x the step x wn^order) and must stay below REAL_MAX / 2^24.
 *
 * Units of the gains depend on the scheme (transducer constants dimensionless):
 *   scheme 1 / REG_PI:    K_P [V/(rad s)], T_P [s]
 *   scheme 2 / REG_PID:   K_P [1/s] (rad -> rad/s demand), K_V [V/rad], T_V [s]
 *   scheme 3 / REG_PIDD2: K_P [1/s], K_V [1/s] (rad/s -> rad/s^2 demand),
 *                         K_A [V s/rad], T_A [s]
 *   ADAPTIVE:             K_P k_tp = c [1/s]; sat_v limits the velocity demand
 *                         wd(k+1); the adaptive law (cfg.adaptive) replaces
 *                         the velocity PI; sat_u, v_ff, faults as for the
 *                         fixed schemes; the velocity fed back is vel_source.
 * Fields a scheme does not use are ignored (not validated).
 */
/** @brief Configuration of the joint servo: filled by the caller (units on every field), checked by its validate call. */
typedef struct {
    real_t            T;         /**< sample period [s], > 0 (0.01 default) */
    ijc_scheme_t      scheme;    /**< controller structure */
    real_t            k_tp;      /**< position transducer constant [-], > 0 */
    real_t            k_tv;      /**< velocity transducer constant [-], > 0 (schemes 2, 3) */
    real_t            k_ta;      /**< acceleration transducer constant [-], > 0 (scheme 3) */
    real_t            K_P;       /**< position controller gain (units above) */
    real_t            T_P;       /**< position PI zero time constant [s] (scheme 1) */
    real_t            K_V;       /**< velocity controller gain (units above) */
    real_t            T_V;       /**< velocity PI zero time constant [s] (scheme 2) */
    real_t            K_A;       /**< acceleration PI gain [V s/rad] (scheme 3) */
    real_t            T_A;       /**< acceleration PI zero time constant [s] (scheme 3) */
    ijc_disc_t        disc;      /**< discretization of the integrator (default Tustin) */
    ijc_aw_t          aw;        /**< anti-windup of the integrator (default clamping) */
    real_t            Tt;        /**< back-calculation tracking time constant [s], >= T */
    ijc_sat_cfg_t     sat_v;     /**< limit on the velocity reference u_P [rad/s] (schemes 2, 3) */
    ijc_sat_cfg_t     sat_a;     /**< limit on the acceleration reference u_V [rad/s^2] (scheme 3) */
    ijc_sat_cfg_t     sat_u;     /**< limit on the control voltage v_c [V] (all schemes) */
    ijc_svf_cfg_t     svf;       /**< derivative estimator (T field is overwritten by T above) */
    ijc_vel_source_t  vel_source;/**< velocity feedback: SVF estimate or measured (tachometer) */
    ijc_ff_mode_t     ff_mode;   /**< decentralized feedforward from the desired trajectory */
    real_t            ff_k_m;    /**< drive model gain k_m = 1/k_v [rad/(V s)] used by feedforward */
    real_t            ff_T_m;    /**< drive model time constant T_m [s] used by feedforward (scheme 1) */
    ijc_safe_mode_t   safe_mode; /**< output while a fault is latched: 0 V, last good, or safe_value */
    real_t            safe_value;/**< safe output [V] for IJC_SAFE_VALUE */
    real_t            input_max; /**< largest accepted |input| [input unit]; beyond it: fault */
    ijc_adapt_cfg_t   adaptive;  /**< adaptive velocity loop (scheme ADAPTIVE only) */
} ijc_servo_cfg_t;

/** One sample of servo input.  All members real_t: an array of these is an
 * (n, IJC_SERVO_IN_N) array of real_t. */
typedef struct {
    real_t pos;      /**< measured motor position theta [rad] */
    real_t vel;      /**< measured motor velocity [rad/s] (used when vel_source = TACH) */
    real_t pos_d;    /**< desired motor position theta_d [rad] */
    real_t vel_d;    /**< desired motor velocity [rad/s] */
    real_t acc_d;    /**< desired motor acceleration [rad/s^2] */
    real_t jerk_d;   /**< desired motor jerk [rad/s^3] (reserved for reference-form feedforward) */
    real_t v_ff;     /**< additive feedforward voltage at the innermost point [V]
                        (computed-torque (R_a/k_t) d_d of docs/theory.md §6; 0 if unused) */
    real_t bus_pos[IJC_MAX_JOINTS]; /**< positions of all joints of the arm, as on a shared
                        bus [rad, same coordinate as pos]; used by the adaptive scheme
                        (models 1), the own entry is ignored (pos is used) */
    real_t bus_vel[IJC_MAX_JOINTS]; /**< velocities of all joints [rad/s] (model 3) */
} ijc_servo_in_t;
/* 7 + 2 IJC_MAX_JOINTS (literal for the cffi cdef; checked in ijc_servo.c).
 * Every column the scheme reads must be finite and within input_max, else
 * FAULT_INPUT: the seven main columns always (pos .. v_ff), the bus columns
 * bus_pos[0..n_joints-1] and bus_vel[0..n_joints-1] for the adaptive scheme
 * with model 1 or 3 (the only ones that read the bus); other bus columns are
 * ignored. */
#define IJC_SERVO_IN_N 19

/** One sample of servo output (all real_t; status is returned separately). */
typedef struct {
    real_t u;        /**< control voltage v_c after sat_u [V] (the command) */
    real_t pos_est;  /**< SVF position estimate [rad] */
    real_t vel_est;  /**< velocity used for feedback [rad/s] */
    real_t acc_est;  /**< acceleration estimate [rad/s^2] */
    real_t ref_v;    /**< velocity reference after sat_v [rad/s] (schemes 2, 3; else 0) */
    real_t ref_a;    /**< acceleration reference after sat_a [rad/s^2] (scheme 3; else 0) */
    real_t u_unsat;  /**< control voltage before sat_u [V] */
    real_t b0_est;   /**< adaptive: estimate b0^ [rad/(s V)] (else 0) */
    real_t eps;      /**< adaptive: a priori adaptation error eps(k) [rad/s] (else 0) */
    real_t trace_f;  /**< adaptive: trace of the covariance F(k) (else 0) */
} ijc_servo_out_t;
#define IJC_SERVO_OUT_N 10

/* Status word bits */
#define IJC_ST_SAT_V_HI     0x00000001u  /**< velocity reference limited from above */
#define IJC_ST_SAT_V_LO     0x00000002u
#define IJC_ST_SAT_A_HI     0x00000004u  /**< acceleration reference limited from above */
#define IJC_ST_SAT_A_LO     0x00000008u
#define IJC_ST_SAT_U_HI     0x00000010u  /**< control voltage limited from above */
#define IJC_ST_SAT_U_LO     0x00000020u
#define IJC_ST_RATE         0x00000040u  /**< a rate limit acted */
#define IJC_ST_SAT_ANY      0x0000007Fu
#define IJC_ST_AD_LEARN     0x00000100u  /**< adaptive: learning signal on */
#define IJC_ST_AD_PROJ      0x00000200u  /**< adaptive: b0^ projected into its interval */
#define IJC_ST_AD_COV       0x00000400u  /**< adaptive: covariance bound / PD reset acted */
#define IJC_ST_AD_DEADZONE  0x00000800u  /**< adaptive: error in the dead zone, estimates frozen */
#define IJC_ST_AD_REJECT    0x00001000u  /**< adaptive: estimator rejected the sample */
#define IJC_ST_AD_ANY       0x00001F00u
#define IJC_ST_FAULT_INPUT  0x00010000u  /**< a non-finite or out-of-range input (latched) */
#define IJC_ST_FAULT_NUMERIC 0x00020000u /**< a non-finite intermediate; sample discarded (latched) */
#define IJC_ST_FAULT_CONFIG 0x00040000u  /**< servo not initialised with a valid config */
#define IJC_ST_FAULT        0x00080000u  /**< a fault is latched: output is the safe output */
#define IJC_ST_FAULT_ANY    0x000F0000u

/** The servo's integrator state (the PI block's ijc_pi_state_t without u_prev:
 * the servo's last command is u_last). */
typedef struct {
    real_t I;            /**< integrator state [V] */
    real_t e_prev;       /**< previous integrator-stage input [input unit] (Tustin) */
} ijc_servo_pi_state_t;

/** The servo's filter state (the SVF block's ijc_svf_state_t without w_prev,
 * which the servo never reads: a non-finite input faults the servo instead). */
typedef struct {
    real_t x[2];         /**< discrete state (input unit, input unit / s for ZOH) */
} ijc_servo_svf_state_t;

/** @brief Run-time state of the joint servo: cleared by its reset call, never read before init. */
typedef struct {
    ijc_servo_pi_state_t  pi;      /**< the scheme's integrator */
    ijc_sat_state_t       sat_v;   /**< velocity-reference limiter state */
    ijc_sat_state_t       sat_a;   /**< acceleration-reference limiter state */
    ijc_sat_state_t       sat_u;   /**< voltage limiter state */
    ijc_servo_svf_state_t svf;     /**< state variable filter state */
    real_t                u_last;  /**< last good command [V] */
    real_t                pos_last;/**< last good position estimate [rad] (reported while faulted) */
    uint32_t              fault;   /**< latched fault bits (IJC_ST_FAULT_*) */
} ijc_servo_state_t;

/** Limiter coefficients inside the servo (its memory y_prev is in
 * ijc_servo_state_t): y = clamp(x, lo, hi), then |y - y_prev| <= dmax.  A
 * disabled limiter has lo = -REAL_MAX, hi = REAL_MAX, dmax = 0: the same code
 * passes every finite input unchanged (enabled / rate-limited: bits of pflags). */
typedef struct {
    real_t lo;        /**< lower limit [unit of the signal] (-REAL_MAX: disabled) */
    real_t hi;        /**< upper limit [unit of the signal] (REAL_MAX: disabled) */
    real_t dmax;      /**< rate * T: largest change per sample [unit]; 0 = no rate limit */
} ijc_lim_t;

/** The parts of the configuration a servo reads after init (the instance keeps
 * coefficients, not the whole ijc_servo_cfg_t: batch stepping of thousands of
 * servos is memory-bound, and a microcontroller has little RAM). */
typedef struct {
    ijc_scheme_t      scheme;   /**< scheme */
    ijc_vel_source_t  vel_source;   /**< vel source */
    ijc_svf_input_t   svf_input;   /**< svf input */
    ijc_safe_mode_t   safe_mode;   /**< safe mode */
    uint8_t           law;        /**< control law chosen at init for the hot path (internal) */
    uint8_t           n_bus;      /**< bus entries the scheme reads (adaptive models 1, 3), else 0 */
    uint16_t          pflags;     /**< integrator / limiter / filter choices made at init (internal) */
    real_t            T;          /**< sample period [s] */
    real_t            kpp;        /**< K_P k_tp: position gain [scheme units, see above] */
    real_t            k_tv;       /**< velocity transducer constant [-] */
    real_t            k_ta;       /**< acceleration transducer constant [-] */
    real_t            K_V;        /**< velocity gain (scheme 3) */
    real_t            safe_value; /**< [V] */
    real_t            input_max;  /**< [input unit] */
} ijc_servo_params_t;

/** @brief Instance of the joint servo: configuration, coefficients precomputed at init and state, all caller-owned (no allocation). */
typedef struct {
    ijc_servo_state_t st;        /**< live state, first: what every step touches */
    ijc_servo_params_t p;        /**< configuration kept after init */
    real_t            pg_e;      /**< equivalent regulators: PI input = pg_e e + pg_de e' + pg_dde e''; weight of e [-] */
    real_t            pg_de;     /**< weight of e' [s] */
    real_t            pg_dde;    /**< weight of e'' [s^2] */
    real_t            sp_d;      /**< 1 when set-point derivatives enter e', e'' (feedforward on), else 0 */
    real_t            ff_p;      /**< vel_d  -> velocity reference u_P  [-]            */
    real_t            ff_v;      /**< acc_d  -> velocity-loop input      [s]            */
    real_t            ff_a;      /**< acc_d  -> acceleration reference u_V [-]          */
    real_t            ff_uv;     /**< vel_d  -> voltage [V s/rad]                       */
    real_t            ff_ua;     /**< acc_d  -> voltage [V s^2/rad]                     */
    real_t            kp;        /**< integrator stage: proportional gain K Ti [V / input unit] */
    real_t            ki;        /**< K T / 2 (Tustin) or K T (backward Euler) [V / input unit] */
    real_t            kt;        /**< T / Tt (back-calculation), else 0 [-] */
    ijc_lim_t         sat_u;     /**< voltage limiter [V] */
    ijc_lim_t         sat_v;     /**< velocity-reference limiter [rad/s] */
    ijc_lim_t         sat_a;     /**< acceleration-reference limiter [rad/s^2] */
    real_t            Ad[2][2];  /**< filter: x(k+1) = Ad x(k) + Bd w(k) */
    real_t            Bd[2];   /**< Bd */
    real_t            Cd[3][2];  /**< y(k) = Cd x(k) + Dd w(k), y = (w~, w~', w~'') */
    real_t            Dd[3];   /**< Dd */
    bool              ok;        /**< init succeeded */
    ijc_adapt_t      *ad;        /**< caller-owned adaptive block (scheme ADAPTIVE only, attached with
                                    ijc_servo_attach_adaptive before init; NULL otherwise).  Kept out
                                    of the servo so a fixed-gain servo costs no RLS memory. */
} ijc_servo_t;

void      ijc_servo_cfg_default(ijc_servo_cfg_t *cfg);
/** @brief Check a servo config: fields, derived coefficients and the benign-input bounds.
 *  @param cfg config (units per scheme above)
 *  @return IJC_OK or the ijc_err_t of the first bad field; whatever validates must step */
ijc_err_t ijc_servo_validate(const ijc_servo_cfg_t *cfg);
/** Give servo s the storage of its adaptive loop (scheme ADAPTIVE).  Call before
 * ijc_servo_init; the block must outlive the servo.  A servo struct must be
 * zero-initialised (static, or memset) or have this called, so that s->ad is
 * NULL or valid. */
void      ijc_servo_attach_adaptive(ijc_servo_t *s, ijc_adapt_t *ad);
/* Validates, precomputes coefficients and resets at pos0 = 0.  On error the
 * servo is left unconfigured: every step returns the safe output 0 V with
 * IJC_ST_FAULT_CONFIG | IJC_ST_FAULT. */
/** @brief Validate, precompute coefficients and init-time choices, reset at 0.
 *  @param s caller-owned servo (ad attached first for scheme ADAPTIVE)  @param cfg config
 *  @return IJC_OK or an ijc_err_t (the servo is then unconfigured) */
ijc_err_t ijc_servo_init(ijc_servo_t *s, const ijc_servo_cfg_t *cfg);
/** Clears integrators, rate-limiter memories and latched faults; the filter
 * starts at rest at the measured position pos0 [rad] (velocity 0).  A pos0
 * that is non-finite or beyond input_max is replaced by 0. */
void      ijc_servo_reset(ijc_servo_t *s, real_t pos0);
/* One control period.  out may be NULL.  Returns the status word. */
/** @brief One control period.
 *  @param s servo  @param in inputs (rad, rad/s, rad/s^2, rad/s^3, V)  @param out outputs (may be NULL)
 *  @return status word IJC_ST_*; a faulting sample changes no state and outputs the safe output */
uint32_t  ijc_servo_step(ijc_servo_t *s, const ijc_servo_in_t *in, ijc_servo_out_t *out);
/** @brief Bumpless gain change on a running servo (the set_K! of DiscretePIDs.jl).
 *  cfg is the servo's configuration with new gains (K_P, T_P, K_V, T_V, K_A, T_A and, for the
 *  feedforward, ff_k_m, ff_T_m); everything else must be what the servo was initialised
 *  with.  It is validated as ijc_servo_init validates; the integrator is then re-scaled so
 *  that the next period with input in gives the same command before sat_u as the old gains
 *  would (kept inside the sat_u limits with anti-windup).  On any error the servo is left
 *  exactly as it was.  A faulted servo (or an in it would fault on) takes the gains with its
 *  integrator unchanged.
 *  @param s running fixed-gain servo  @param cfg new config  @param in the next period's input
 *  @return IJC_OK, an init code of cfg, IJC_E_GAINS, or IJC_E_COEFF (no finite re-scaling) */
ijc_err_t ijc_servo_set_gains(ijc_servo_t *s, const ijc_servo_cfg_t *cfg, const ijc_servo_in_t *in);
/** One control period for n independent servos (joints x scenarios), one call. */
void      ijc_servo_step_batch(ijc_servo_t *s, size_t n, const ijc_servo_in_t *in,
                               ijc_servo_out_t *out, uint32_t *status);
/** Reset n servos, pos0[i] each (pos0 may be NULL: all at 0). */
void      ijc_servo_reset_batch(ijc_servo_t *s, size_t n, const real_t *pos0);

/* ------------------------------------------------------------------------ */
/* Antagonistic variable-stiffness joint: reciprocal / coactivation commands */
/* (docs/theory.md §9, soft-robots lecture [S]).  One block per VSA joint.  */
/*                                                                            */
/* Two motor-gearbox units drive the link through nonlinear springs; the      */
/* static external torque that holds the link at q = qbar + x is              */
/*   sinh law (qbmove):  tau_ext = 2 k cosh(a p) sinh(a x)                    */
/*   exp law (seed):     tau_ext = 2 k e^{a p} sinh(a x)  (k = alpha, a = beta)*/
/* so the stiffness at equilibrium (x = 0) is                                 */
/*   sinh: sigma = 2 k a cosh(a p),     exp: sigma = 2 k a e^{a p},           */
/* with inverses p = acosh(sigma / (2 k a)) / a and p = ln(sigma/(2 k a)) / a.*/
/* Reciprocal command: the equilibrium qbar; coactivation command: the preset */
/* p >= 0 (or a stiffness, inverted to p).  Motor references, in the sign     */
/* convention of each law:                                                    */
/*   sinh: theta1 = qbar + p, theta2 = qbar - p                              */
/*   exp:  theta1 = qbar - p, theta2 = qbar + p   (seed: k = (th2 - th1)/2)   */
/* and back: qbar = (theta1 + theta2)/2, p = +-(theta1 - theta2)/2.           */
/* Deflection limit: |x| + p <= defl_max (both springs within their travel).  */
/* theta_i are gearbox-OUTPUT angles (link side) [rad]; the block also gives  */
/* the motor-shaft references gear * theta_i for the two joint servos.        */
/* The logarithm is computed in the block (exp/sqrt only from <math.h>), so   */
/* a firmware needs no logf/acoshf.                                           */
/* ------------------------------------------------------------------------ */
typedef enum { IJC_VSA_LAW_SINH = 0, IJC_VSA_LAW_EXP = 1 } ijc_vsa_law_t;
typedef enum { IJC_VSA_CMD_PRESET = 0, IJC_VSA_CMD_STIFFNESS = 1 } ijc_vsa_cmd_t;

/* ijc_err_t values of this block: IJC_E_VSA_* (200-214) in the ijc_err_t enum above */

/* ijc_vsa_step flags (bit-or of): */
#define IJC_VSA_LO     0x1u   /**< preset/stiffness request below its range: clamped up */
#define IJC_VSA_HI     0x2u   /**< request above its range: clamped down */
#define IJC_VSA_FAULT  0x4u   /**< non-finite input or result (or no valid config):
                                 the previous output is held (safe output) */

/** @brief Configuration of the VSA command block: filled by the caller (units on every field), checked by its validate call. */
typedef struct {
    ijc_vsa_law_t law;        /**< spring law (default sinh, qbmove Advanced) */
    real_t        k;          /**< spring torque scale [N m]: k_s (sinh) or alpha (exp), > 0 */
    real_t        a;          /**< spring shape [1/rad]: a (sinh) or beta (exp), > 0 */
    real_t        defl_max;   /**< spring deflection limit |q - theta_i| [rad], > 0 */
    real_t        preset_max; /**< largest preset commanded [rad], 0 <= preset_max <= defl_max */
    real_t        gear;       /**< motor-shaft rad per gearbox-output rad [-], > 0 */
    ijc_vsa_cmd_t cmd;        /**< meaning of the step's coactivation input: preset p [rad]
                                 or stiffness at equilibrium sigma [N m/rad] */
} ijc_vsa_cfg_t;

/** @brief Outputs of one step of the VSA command block. */
typedef struct {
    real_t theta1;            /**< gearbox-output reference of unit 1 [rad] */
    real_t theta2;            /**< gearbox-output reference of unit 2 [rad] */
    real_t motor1;            /**< motor-shaft reference gear * theta1 [rad] */
    real_t motor2;            /**< motor-shaft reference gear * theta2 [rad] */
    real_t qbar;              /**< equilibrium commanded [rad] */
    real_t p;                 /**< preset used [rad], 0 <= p <= preset_max */
    real_t sigma;             /**< closed-form stiffness at equilibrium for p [N m/rad] */
} ijc_vsa_out_t;

/** @brief Instance of the VSA command block: configuration, coefficients precomputed at init and state, all caller-owned (no allocation). */
typedef struct {
    ijc_vsa_cfg_t cfg;   /**< configuration, copied at init */
    real_t        sigma_min;  /**< stiffness at p = 0 [N m/rad] */
    real_t        sigma_max;  /**< stiffness at p = preset_max [N m/rad] */
    ijc_vsa_out_t prev;       /**< last output (held on a fault) */
    bool          ok;         /**< init succeeded */
} ijc_vsa_t;

/** sinh law, k = 0.0222 N m, a = 6.7328 1/rad, defl_max = preset_max = 0.8 rad,
 * gear = 1, cmd = preset */
void      ijc_vsa_cfg_default(ijc_vsa_cfg_t *cfg);
ijc_err_t ijc_vsa_validate(const ijc_vsa_cfg_t *cfg);
/** Validates, computes the stiffness range and resets at qbar = 0.  On error
 * the block is unconfigured: every step returns zero references, p = 0 and
 * IJC_VSA_FAULT. */
ijc_err_t ijc_vsa_init(ijc_vsa_t *v, const ijc_vsa_cfg_t *cfg);
/** Output = references for (qbar0, p = 0); a non-finite qbar0 is replaced by 0. */
void      ijc_vsa_reset(ijc_vsa_t *v, real_t qbar0);
/** One sample: qbar [rad] and the coactivation input (preset [rad] or stiffness
 * [N m/rad], cfg.cmd).  Requests outside the range are clamped (IJC_VSA_LO/HI);
 * non-finite inputs hold the previous output (IJC_VSA_FAULT).  out may be NULL.
 * Returns the flags. */
uint32_t  ijc_vsa_step(ijc_vsa_t *v, real_t qbar, real_t cmd, ijc_vsa_out_t *out);
/** n independent blocks in one call; out and flags may be NULL. */
void      ijc_vsa_step_batch(ijc_vsa_t *v, size_t n, const real_t *qbar, const real_t *cmd,
                             ijc_vsa_out_t *out, uint32_t *flags);
/** Closed forms (v initialised; each refuses with an IJC_E_VSA_* code and
 * leaves its outputs untouched):
 *   stiffness at equilibrium for preset p in [0, preset_max]    [N m/rad] */
ijc_err_t ijc_vsa_stiffness(const ijc_vsa_t *v, real_t p, real_t *sigma);
/**   preset for a stiffness sigma in [sigma_min, sigma_max]      [rad] */
ijc_err_t ijc_vsa_preset(const ijc_vsa_t *v, real_t sigma, real_t *p);
/**   (qbar, p) -> gearbox-output references (theta1, theta2)     [rad] */
ijc_err_t ijc_vsa_split(const ijc_vsa_t *v, real_t qbar, real_t p, real_t *theta1, real_t *theta2);
/**   (theta1, theta2) -> (qbar, p); p may come out negative or beyond preset_max
 *   (reported, not refused); refuses only non-finite input/results */
ijc_err_t ijc_vsa_merge(const ijc_vsa_t *v, real_t theta1, real_t theta2, real_t *qbar, real_t *p);
/**   static external torque holding the link at qbar + x for preset p [N m];
 *   refuses |x| + p > defl_max (IJC_E_VSA_DEFLECTION) */
ijc_err_t ijc_vsa_load_torque(const ijc_vsa_t *v, real_t x, real_t p, real_t *tau);

/* ------------------------------------------------------------------------ */
/* Relay-feedback autotune (docs/theory.md §12; Astrom & Hagglund 1984).     */
/* u = bias + d sign(e) with hysteresis: the loop settles into a limit cycle */
/* whose period and amplitude give the ultimate point of the plant.  One     */
/* block per joint; it stops by itself after n_cycles steady cycles.         */
/* ------------------------------------------------------------------------ */
/* ijc_relay_step flags (bit-or of, latched until reset): */
#define IJC_RELAY_RUNNING   0x1u   /**< oscillating, no result yet */
#define IJC_RELAY_DONE      0x2u   /**< n_cycles steady cycles measured: result valid, output = bias */
#define IJC_RELAY_ABORT_LIMIT 0x4u /**< |e| > e_max: aborted, output = bias */
#define IJC_RELAY_ABORT_TIME  0x8u /**< max_steps reached without a steady cycle: aborted, output = bias */
#define IJC_RELAY_FAULT     0x10u  /**< non-finite input (or no valid config): output = bias (0 uninitialised) */

/** @brief Configuration of the relay autotune block (units on every field; e is the error the relay
 * switches on, position [rad] or velocity [rad/s], motor side). */
typedef struct {
    real_t d;             /**< relay amplitude [V]: output bias +- d */
    real_t bias;          /**< output offset [V] (e.g. a known gravity voltage) */
    real_t u_max;         /**< output limit [V]: |bias| + d <= u_max */
    real_t hyst;          /**< hysteresis half-width [unit of e]: switch up at e > hyst, down at e < -hyst */
    real_t e_max;         /**< abort when |e| > e_max [unit of e] (the joint's stroke guard) */
    real_t tol;           /**< a cycle is steady when its period and amplitude are within tol (relative) of the previous one [-] */
    uint32_t n_cycles;    /**< steady cycles averaged for the result [cycles], 2..64 */
    uint32_t skip_cycles; /**< first cycles ignored (transient) [cycles], 0..64 */
    uint32_t max_steps;   /**< abort after this many steps without a result [samples], >= 4 */
} ijc_relay_cfg_t;

/** @brief Outputs of one relay step. */
typedef struct {
    real_t u;             /**< command [V] */
    real_t period;        /**< result: mean limit-cycle period [s] (0 until DONE) */
    real_t amplitude;     /**< result: mean half peak-to-peak of e over a cycle [unit of e] (0 until DONE) */
    uint32_t cycles;      /**< full cycles seen so far [cycles] */
} ijc_relay_out_t;

/** @brief Instance of the relay block: configuration and state, caller-owned. */
typedef struct {
    ijc_relay_cfg_t cfg;  /**< configuration, copied at init */
    real_t T;             /**< sample period [s] */
    real_t e_prev;        /**< previous error [unit of e] */
    real_t frac_up;       /**< fractional sample of the last upward crossing [samples] */
    real_t e_hi, e_lo;    /**< extremes of e in the current cycle [unit of e] */
    real_t p_prev, a_prev;/**< period [samples] and amplitude of the previous cycle */
    real_t p_sum, a_sum;  /**< sums over the current run of steady cycles */
    uint32_t k;           /**< steps since reset [samples] */
    uint32_t k_up;        /**< sample of the last upward switch [samples] */
    uint32_t cycles;      /**< full cycles seen [cycles] */
    uint32_t steady;      /**< consecutive steady cycles [cycles] */
    uint32_t flags;       /**< latched flags */
    int32_t sign;         /**< relay state: +1 or -1 (0 before the first step) */
    bool initialised;     /**< set by a successful init */
    ijc_relay_out_t out;  /**< last output */
} ijc_relay_t;

/** Defaults: d = 1 V, bias 0, u_max 10 V, hyst 0, e_max 1, tol 0.05, 4 cycles, skip 2, 100000 steps. */
void      ijc_relay_cfg_default(ijc_relay_cfg_t *cfg);
/** IJC_OK or the IJC_E_RELAY_* code of the first invalid field. */
ijc_err_t ijc_relay_validate(const ijc_relay_cfg_t *cfg, real_t T);
/** Validate (T [s] included) and reset; on an error r is marked uninitialised. */
ijc_err_t ijc_relay_init(ijc_relay_t *r, const ijc_relay_cfg_t *cfg, real_t T);
/** Start a new experiment (flags cleared, no result). */
void      ijc_relay_reset(ijc_relay_t *r);
/** One sample with error e [unit of e]; out may be NULL.  Returns the latched flags.  Once DONE or
 * aborted the output is bias until reset; a non-finite e latches IJC_RELAY_FAULT. */
uint32_t  ijc_relay_step(ijc_relay_t *r, real_t e, ijc_relay_out_t *out);

#ifdef __cplusplus
}
#endif
#endif /* IJC_RT_H */
