/* ijc_servo.c -- the joint servo: nested schemes, equivalent regulators,
 * feedforward, fault latching, batch step. */
#include "ijc_internal.h"

/* The fault paths are out of line and compiled for size (IJC_COLD_PATH): a
 * fault happens once per run, and keeping them out of ijc_servo_step leaves
 * the hot step short (-Os with GCC; other compilers: ordinary functions).
 * IJC_UNLIKELY marks the rare branch so the common path is laid out straight. */
#if defined(__GNUC__) && !defined(__clang__)
#define IJC_COLD_PATH __attribute__((cold, noinline, optimize("Os")))
#elif defined(__GNUC__)
#define IJC_COLD_PATH __attribute__((cold, noinline))
#else
#define IJC_COLD_PATH
#endif
/* The adaptive period (IJC_ADAPT_PERIOD) is out of line and, with GCC,
 * compiled for size: its RLS update costs ~1 000 instructions a period, so -O2
 * on its servo part buys < 2 % of them for ~350 bytes of flash.  The steps of
 * the period (IJC_STEP) are inlined into both periods whatever their
 * optimisation level (GCC inlines no -O2 function into a -Os one by itself). */
#if defined(__GNUC__) && !defined(__clang__)
#define IJC_ADAPT_PERIOD __attribute__((noinline, optimize("Os")))
#define IJC_STEP static inline __attribute__((always_inline))
#elif defined(__GNUC__)
#define IJC_ADAPT_PERIOD __attribute__((noinline))
#define IJC_STEP static inline __attribute__((always_inline))
#else
#define IJC_ADAPT_PERIOD
#define IJC_STEP static inline
#endif
#if defined(__GNUC__)
#define IJC_UNLIKELY(c) __builtin_expect(!!(c), 0)
#else
#define IJC_UNLIKELY(c) (c)
#endif

void ijc_servo_attach_adaptive(ijc_servo_t *s, ijc_adapt_t *ad)
{
    if (s) s->ad = ad;
}

IJC_COLD void ijc_servo_cfg_default(ijc_servo_cfg_t *c)
{
    if (!c) return;
    c->T = R(0.01);
    c->scheme = IJC_SCHEME_2;
    c->k_tp = R(1.0);
    c->k_tv = R(1.0);
    c->k_ta = R(1.0);
    c->K_P = R(1.0);
    c->T_P = R(1.0);
    c->K_V = R(1.0);
    c->T_V = R(0.1);
    c->K_A = R(1.0);
    c->T_A = R(0.1);
    c->disc = IJC_DISC_TUSTIN;
    c->aw = IJC_AW_CLAMP;
    c->Tt = R(0.1);
    ijc_sat_cfg_default(&c->sat_v);
    ijc_sat_cfg_default(&c->sat_a);
    ijc_sat_cfg_default(&c->sat_u);
    c->sat_u.enabled = true;
    c->sat_u.lo = R(-10.0);
    c->sat_u.hi = R(10.0);
    ijc_svf_cfg_default(&c->svf);
    c->vel_source = IJC_VEL_SVF;
    c->ff_mode = IJC_FF_NONE;
    c->ff_k_m = R(1.0);
    c->ff_T_m = R(0.1);
    c->safe_mode = IJC_SAFE_ZERO;
    c->safe_value = R(0.0);
    c->input_max = R(1e6);
    ijc_adapt_cfg_default(&c->adaptive);
}

/* Derived coefficients of a (validated-field) config: the integrator's K, Ti
 * and the servo's polynomial / feedforward gains.  Every one must be finite
 * (products and ratios of finite gains can overflow). */
typedef struct {
    real_t K, Ti, pg_e, pg_de, pg_dde, sp_d, ff_p, ff_v, ff_a, ff_uv, ff_ua;
} servo_coeffs_t;

IJC_COLD static ijc_err_t derive(const ijc_servo_cfg_t *c, servo_coeffs_t *k)
{
    bool ff = (c->ff_mode == IJC_FF_DECENTRALIZED);
    real_t z;
    k->pg_e = k->pg_de = k->pg_dde = R(0.0);
    k->ff_p = k->ff_v = k->ff_a = k->ff_uv = k->ff_ua = R(0.0);
    k->sp_d = ff ? R(1.0) : R(0.0);
    switch (c->scheme) {
    case IJC_SCHEME_1:
    case IJC_REG_PI:
        k->K = c->K_P; k->Ti = c->T_P;
        k->pg_e = c->k_tp;
        if (ff) { k->ff_uv = R(1.0) / c->ff_k_m; k->ff_ua = c->ff_T_m / c->ff_k_m; }
        break;
    case IJC_SCHEME_2:
        k->K = c->K_V; k->Ti = c->T_V;
        if (ff) { k->ff_p = c->k_tv; k->ff_v = R(1.0) / (c->ff_k_m * c->K_V); }
        break;
    case IJC_REG_PID:
        k->K = c->K_V; k->Ti = c->T_V;
        k->pg_e = c->K_P * c->k_tp;
        k->pg_de = c->k_tv;
        if (ff) { k->ff_uv = R(1.0) / c->ff_k_m; k->ff_ua = c->T_V / c->ff_k_m; }
        break;
    case IJC_SCHEME_3:
        k->K = c->K_A; k->Ti = c->T_A;
        if (ff) { k->ff_p = c->k_tv; k->ff_a = c->k_ta + R(1.0) / (c->ff_k_m * c->K_A); }
        break;
    case IJC_SCHEME_ADAPTIVE:
        k->K = R(1.0); k->Ti = R(0.0);   /* integrator unused */
        break;
    case IJC_REG_PIDD2:
    default:
        k->K = c->K_A; k->Ti = c->T_A;
        k->pg_e = c->K_V * c->K_P * c->k_tp;
        k->pg_de = c->K_V * c->k_tv;
        k->pg_dde = c->k_ta;
        if (ff) { k->ff_uv = R(1.0) / c->ff_k_m; k->ff_ua = c->T_A / c->ff_k_m; }
        break;
    }
    /* every coefficient finite, and the integrator's own products K Ti
     * (proportional) and K T (integral), and the position-loop gains the nested
     * schemes multiply at run time: 0 * a * b * ... is 0 iff every factor is
     * finite (0 * inf and NaN give NaN) */
    z = R(0.0) * k->pg_e * k->pg_de * k->pg_dde * k->ff_p * k->ff_v * k->ff_a * k->ff_uv *
        k->ff_ua * k->K * k->Ti * k->sp_d * (k->K * k->Ti) * (k->K * c->T) * (c->K_P * c->k_tp) *
        (c->K_V * c->K_P * c->k_tp);
    if (!(z == R(0.0))) return IJC_E_COEFF;
    return IJC_OK;
}

/* the integrator stage's block config */
static void pi_cfg(const ijc_servo_cfg_t *c, const servo_coeffs_t *k, ijc_pi_cfg_t *pc)
{
    ijc_pi_cfg_default(pc);
    pc->T = c->T;
    pc->disc = c->disc;
    pc->aw = c->aw;
    pc->Tt = c->Tt;
    pc->limit = c->sat_u.enabled;
    pc->u_min = c->sat_u.lo;
    pc->u_max = c->sat_u.hi;
    pc->K = k->K;
    pc->Ti = k->Ti;
}

/* |output| bound of a limiter fed |input| <= x.  The clamp is monotone, so the
 * output lies in [clamp(-x), clamp(x)]: an interval that excludes 0 forces
 * |output| >= the distance of 0 to it, whatever the input (a limit pair near
 * REAL_MAX would otherwise pass validation and overflow downstream). */
static real_t lim_mag(const ijc_sat_cfg_t *l, real_t x)
{
    real_t a, b;
    if (!l->enabled) return x;
    a = IJC_FABS(ijc_clamp(-x, l->lo, l->hi));
    b = IJC_FABS(ijc_clamp(x, l->lo, l->hi));
    return a > b ? a : b;
}

/* "Whatever validates must step": bound every signal of ijc_servo_step for
 * benign inputs (every input column |.| <= 1, for IJC_BENIGN_STEPS samples)
 * through the coefficient magnitudes and require each bound below
 * IJC_SIG_MAX.  Filter outputs are bounded by IJC_OVERSHOOT times the step
 * times wn^order (second derivative: wn^2 + 2 zeta wn^2). */
IJC_COLD static ijc_err_t benign_bounds(const ijc_servo_cfg_t *c, const servo_coeffs_t *k)
{
    real_t wn = c->svf.wn, k0 = wn * wn, k1 = R(2.0) * c->svf.zeta * wn;
    real_t V, A, X, U, IB, kT, kp;
    real_t b[12];
    int i, nb = 0;
    if (c->svf.input == IJC_SVF_POSITION) {
        V = (c->vel_source == IJC_VEL_TACH) ? R(1.0) : IJC_OVERSHOOT * (R(1.0) + wn);
        A = IJC_OVERSHOOT * (R(1.0) + k0 + k1 * wn);
    } else {
        V = R(1.0);
        A = IJC_OVERSHOOT * (R(1.0) + wn);
    }
    b[nb++] = V;
    b[nb++] = A;
    switch (c->scheme) {
    case IJC_SCHEME_2:
    case IJC_SCHEME_3:
    case IJC_SCHEME_ADAPTIVE: {
        real_t up = c->K_P * c->k_tp * R(2.0) + IJC_FABS(k->ff_p);
        real_t rv;
        if (c->scheme == IJC_SCHEME_ADAPTIVE) up += R(1.0) + c->T + c->T * c->T;
        rv = lim_mag(&c->sat_v, up);
        b[nb++] = up;
        if (c->scheme == IJC_SCHEME_2) {
            X = rv + c->k_tv * V + IJC_FABS(k->ff_v);
        } else if (c->scheme == IJC_SCHEME_3) {
            real_t uv = c->K_V * (rv + c->k_tv * V) + IJC_FABS(k->ff_a);
            b[nb++] = uv;
            X = lim_mag(&c->sat_a, uv) + c->k_ta * A;
        } else {
            /* u_a = (C_R wd - r0 w - ...) / b0^, b0^ >= the projection floor */
            real_t lo = ijc_adapt_b0_floor(&c->adaptive, c->T);
            real_t r0 = IJC_FABS(c->adaptive.c_R1) + R(1.0);
            if (!(lo > R(0.0))) return IJC_E_COEFF;
            U = (R(2.0) * rv + r0 * V + R(1.0)) / lo + c->adaptive.learn_amp + R(1.0);
            b[nb++] = U;
            for (i = 0; i < nb; ++i) if (ijc_big(b[i])) return IJC_E_COEFF;
            return IJC_OK;
        }
        break;
    }
    default:
        X = IJC_FABS(k->pg_e) * R(2.0) + IJC_FABS(k->pg_de) * (R(1.0) + V) +
            IJC_FABS(k->pg_dde) * (R(1.0) + A);
        break;
    }
    b[nb++] = X;
    kp = k->K * k->Ti;
    kT = k->K * c->T;
    b[nb++] = kp * X;
    /* the integrator: clamped into the sat_u limits, or growing by <= K T |x| a sample */
    IB = (c->sat_u.enabled && c->aw != IJC_AW_NONE) ? lim_mag(&c->sat_u, IJC_REAL_MAX)
                                                     : IJC_BENIGN_STEPS * kT * X;
    b[nb++] = IB;
    U = kp * X + IB + kT * X + IJC_FABS(k->ff_uv) + IJC_FABS(k->ff_ua) + R(1.0);
    b[nb++] = U;
    b[nb++] = R(2.0) * U;      /* back-calculation: u_sat - u */
    for (i = 0; i < nb; ++i) if (ijc_big(b[i])) return IJC_E_COEFF;
    return IJC_OK;
}

/* The gain range checks of ijc_servo_validate as one table, in the order they
 * are reported: the field, the schemes that read it (a mask of 1 << scheme),
 * whether 0 is allowed (finite and >= 0) or not (finite and > 0), the error. */
#define SM(sc) ((uint32_t)1u << (unsigned)(sc))   /* scheme < 32: checked first */
#define SM_ALL (SM(IJC_SCHEME_1) | SM(IJC_SCHEME_2) | SM(IJC_SCHEME_3) | SM(IJC_REG_PI) | \
                SM(IJC_REG_PID) | SM(IJC_REG_PIDD2) | SM(IJC_SCHEME_ADAPTIVE))
#define SM_VEL (SM(IJC_SCHEME_2) | SM(IJC_SCHEME_3) | SM(IJC_REG_PID) | SM(IJC_REG_PIDD2))
#define SM_ACC (SM(IJC_SCHEME_3) | SM(IJC_REG_PIDD2))
#define SM_PIPOS (SM(IJC_SCHEME_1) | SM(IJC_REG_PI))
#define SM_PIVEL (SM(IJC_SCHEME_2) | SM(IJC_REG_PID))
typedef struct { uint32_t schemes; uint8_t off, nonneg, err; } gain_check_t;
#define GC(f, sm, nn, e) { sm, (uint8_t)offsetof(ijc_servo_cfg_t, f), nn, (uint8_t)(e) }
static const gain_check_t GAIN_CHECKS[] = {
    GC(k_tp, SM_ALL, 0, IJC_E_K_TP), GC(k_tv, SM_VEL, 0, IJC_E_K_TV),
    GC(k_ta, SM_ACC, 0, IJC_E_K_TA), GC(K_P, SM_ALL, 0, IJC_E_K_P),
    GC(T_P, SM_PIPOS, 0, IJC_E_T_P), GC(K_V, SM_VEL, 0, IJC_E_K_V),
    GC(T_V, SM_PIVEL, 1, IJC_E_T_V), GC(K_A, SM_ACC, 0, IJC_E_K_A),
    GC(T_A, SM_ACC, 1, IJC_E_T_A),
};
/* every offset and error fits its byte */
typedef char ijc_check_gain_off[(offsetof(ijc_servo_cfg_t, T_A) < 256 && IJC_E_T_A < 256) ? 1 : -1];

IJC_COLD ijc_err_t ijc_servo_validate(const ijc_servo_cfg_t *c)
{
    ijc_err_t e;
    ijc_svf_cfg_t svf;
    size_t i;
    if (!c) return IJC_E_NULL;
    if (!ijc_period_ok(c->T)) return IJC_E_T;
    if (!((unsigned)c->scheme < 32u && (SM_ALL & SM(c->scheme)))) return IJC_E_SCHEME;
    for (i = 0; i < sizeof GAIN_CHECKS / sizeof GAIN_CHECKS[0]; ++i) {
        const gain_check_t *g = &GAIN_CHECKS[i];
        real_t x = *(const real_t *)(const void *)((const char *)c + g->off);
        if ((g->schemes & SM(c->scheme)) &&
            !(ijc_finite(x) && (x > R(0.0) || (g->nonneg && x == R(0.0)))))
            return (ijc_err_t)g->err;
    }
    if (c->disc != IJC_DISC_TUSTIN && c->disc != IJC_DISC_BACKWARD_EULER) return IJC_E_PI_DISC;
    if (c->aw != IJC_AW_CLAMP && c->aw != IJC_AW_BACKCALC && c->aw != IJC_AW_NONE)
        return IJC_E_PI_AW;
    if (c->aw == IJC_AW_BACKCALC && !(ijc_finite(c->Tt) && c->Tt >= c->T)) return IJC_E_PI_TT;
    if (c->sat_v.enabled && !(c->scheme == IJC_SCHEME_2 || c->scheme == IJC_SCHEME_3 ||
                              c->scheme == IJC_SCHEME_ADAPTIVE))
        return IJC_E_SAT_V_UNUSED;
    if (ijc_sat_validate(&c->sat_v) != IJC_OK) return IJC_E_SAT_V;
    if (c->sat_a.enabled && c->scheme != IJC_SCHEME_3) return IJC_E_SAT_A_UNUSED;
    if (ijc_sat_validate(&c->sat_a) != IJC_OK) return IJC_E_SAT_A;
    if (ijc_sat_validate(&c->sat_u) != IJC_OK) return IJC_E_SAT_U;
    svf = c->svf;
    svf.T = c->T;
    e = ijc_svf_validate(&svf);
    if (e != IJC_OK) return e;
    if (c->vel_source != IJC_VEL_SVF && c->vel_source != IJC_VEL_TACH) return IJC_E_VEL_SOURCE;
    if (c->ff_mode != IJC_FF_NONE && c->ff_mode != IJC_FF_DECENTRALIZED) return IJC_E_FF_MODE;
    if (c->ff_mode == IJC_FF_DECENTRALIZED) {
        if (!ijc_pos_finite(c->ff_k_m)) return IJC_E_FF_KM;
        if ((SM_PIPOS & SM(c->scheme)) && !ijc_nonneg_finite(c->ff_T_m)) return IJC_E_FF_TM;
    }
    if (c->safe_mode != IJC_SAFE_ZERO && c->safe_mode != IJC_SAFE_HOLD &&
        c->safe_mode != IJC_SAFE_VALUE)
        return IJC_E_SAFE_MODE;
    if (c->safe_mode == IJC_SAFE_VALUE &&
        (!ijc_finite(c->safe_value) ||
         (c->sat_u.enabled && (c->safe_value < c->sat_u.lo || c->safe_value > c->sat_u.hi))))
        return IJC_E_SAFE_VALUE;
    if (!ijc_pos_finite(c->input_max)) return IJC_E_INPUT_MAX;
    {
        servo_coeffs_t k;
        if ((e = derive(c, &k)) != IJC_OK) return e;
        if (c->scheme == IJC_SCHEME_ADAPTIVE &&
            (e = ijc_adapt_validate(&c->adaptive, c->T)) != IJC_OK) return e;
        if ((e = benign_bounds(c, &k)) != IJC_OK) return e;
        if (c->scheme != IJC_SCHEME_ADAPTIVE) {
            ijc_pi_cfg_t pc;
            pi_cfg(c, &k, &pc);
            if (ijc_pi_validate(&pc) != IJC_OK) return IJC_E_COEFF;
        }
    }
    return IJC_OK;
}

/* hot-path control laws, chosen at init */
enum { LAW_POLY = 0, LAW_S2 = 1, LAW_S3 = 2, LAW_ADAPT = 3 };
/* pflags */
#define PF_TUSTIN   0x01u   /* integrator increment ki (e + e_prev) */
#define PF_CLAMP    0x02u   /* anti-windup: conditional integration */
#define PF_BACKCALC 0x04u   /* anti-windup: back-calculation */
#define PF_ILIM     0x08u   /* integrator kept inside the sat_u limits */
#define PF_VEL_IN   0x10u   /* the filter is fed the measured velocity */
#define PF_TACH     0x20u   /* velocity feedback: the measured velocity */
#define PF_ZOH      0x40u   /* ZOH filter: outputs 0, 1 are the state */
#define PF_V_ON     0x80u   /* sat_v enabled (the limits alone say it, but for +-REAL_MAX) */
#define PF_A_ON     0x100u  /* sat_a enabled */
#define PF_U_ON     0x200u  /* sat_u enabled */
#define PF_V_RATE   0x400u  /* sat_v rate-limited (dmax > 0) */
#define PF_A_RATE   0x800u  /* sat_a rate-limited */
#define PF_U_RATE   0x1000u /* sat_u rate-limited */

/* a disabled limiter clamps at +-REAL_MAX: the identity on finite inputs, so
 * the step runs one code for both; returns its PF_*_ON | PF_*_RATE bits */
IJC_COLD static uint16_t lim_init(ijc_lim_t *l, const ijc_sat_cfg_t *c, real_t T, uint16_t on,
                                  uint16_t rate)
{
    l->lo = c->enabled ? c->lo : -IJC_REAL_MAX;
    l->hi = c->enabled ? c->hi : IJC_REAL_MAX;
    l->dmax = c->enabled ? c->rate * T : R(0.0);
    return (uint16_t)((c->enabled ? on : 0u) | (l->dmax > R(0.0) ? rate : 0u));
}

IJC_COLD ijc_err_t ijc_servo_init(ijc_servo_t *s, const ijc_servo_cfg_t *c)
{
    ijc_err_t e;
    ijc_svf_cfg_t svf;
    ijc_svf_coef_t f;
    servo_coeffs_t k;
    uint16_t pf = 0u;
    int i, j;
    if (!s) return IJC_E_NULL;
    s->ok = false;
    s->st.fault = IJC_ST_FAULT_CONFIG;
    if (!c) return IJC_E_NULL;
    e = ijc_servo_validate(c);
    if (e != IJC_OK) return e;
    if (c->scheme == IJC_SCHEME_ADAPTIVE && !s->ad) return IJC_E_AD_STORAGE;
    (void)derive(c, &k);                      /* validate checked it */
    svf = c->svf;
    svf.T = c->T;
    (void)ijc_svf_coef(&svf, &f);             /* validate checked it */
    s->p.scheme = c->scheme;
    s->p.vel_source = c->vel_source;
    s->p.svf_input = c->svf.input;
    s->p.safe_mode = c->safe_mode;
    switch (c->scheme) {
    case IJC_SCHEME_2: s->p.law = LAW_S2; break;
    case IJC_SCHEME_3: s->p.law = LAW_S3; break;
    case IJC_SCHEME_ADAPTIVE: s->p.law = LAW_ADAPT; break;
    default: s->p.law = LAW_POLY; break;
    }
    if (c->disc == IJC_DISC_TUSTIN) pf |= PF_TUSTIN;
    if (c->aw == IJC_AW_CLAMP) pf |= PF_CLAMP;
    if (c->aw == IJC_AW_BACKCALC) pf |= PF_BACKCALC;
    if (c->aw != IJC_AW_NONE && c->sat_u.enabled) pf |= PF_ILIM;
    if (c->svf.input == IJC_SVF_VELOCITY) pf |= PF_VEL_IN;
    if (c->vel_source == IJC_VEL_TACH) pf |= PF_TACH;
    if (c->svf.disc == IJC_SVF_ZOH) pf |= PF_ZOH;
    pf |= lim_init(&s->sat_u, &c->sat_u, c->T, PF_U_ON, PF_U_RATE);
    pf |= lim_init(&s->sat_v, &c->sat_v, c->T, PF_V_ON, PF_V_RATE);
    pf |= lim_init(&s->sat_a, &c->sat_a, c->T, PF_A_ON, PF_A_RATE);
    s->p.pflags = pf;
    s->p.n_bus = 0u;
    if (c->scheme == IJC_SCHEME_ADAPTIVE &&
        (c->adaptive.model == IJC_AD_MODEL1 || c->adaptive.model == IJC_AD_MODEL3))
        s->p.n_bus = (uint8_t)c->adaptive.n_joints;
    s->p.T = c->T;
    s->p.kpp = c->K_P * c->k_tp;
    s->p.k_tv = c->k_tv;
    s->p.k_ta = c->k_ta;
    s->p.K_V = c->K_V;
    s->p.safe_value = c->safe_value;
    s->p.input_max = c->input_max;
    s->pg_e = k.pg_e; s->pg_de = k.pg_de; s->pg_dde = k.pg_dde; s->sp_d = k.sp_d;
    s->ff_p = k.ff_p; s->ff_v = k.ff_v; s->ff_a = k.ff_a; s->ff_uv = k.ff_uv; s->ff_ua = k.ff_ua;
    s->kp = k.K * k.Ti;
    s->ki = (c->disc == IJC_DISC_TUSTIN) ? k.K * c->T * R(0.5) : k.K * c->T;
    s->kt = (c->aw == IJC_AW_BACKCALC) ? c->T / c->Tt : R(0.0);
    for (i = 0; i < 2; ++i) {
        for (j = 0; j < 2; ++j) s->Ad[i][j] = f.Ad[i][j];
        s->Bd[i] = f.Bd[i];
    }
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 2; ++j) s->Cd[i][j] = f.Cd[i][j];
        s->Dd[i] = f.Dd[i];
    }
    if (c->scheme == IJC_SCHEME_ADAPTIVE) {
        if ((e = ijc_adapt_init(s->ad, &c->adaptive, c->T)) != IJC_OK) return e;
    }
    s->ok = true;
    ijc_servo_reset(s, R(0.0));
    return IJC_OK;
}

/* (a disabled limiter's +-REAL_MAX clamp leaves every finite y0 as it is) */
IJC_COLD_PATH static real_t lim_reset(const ijc_lim_t *l, real_t y0)
{
    return ijc_clamp(y0, l->lo, l->hi);
}

IJC_COLD void ijc_servo_reset(ijc_servo_t *s, real_t pos0)
{
    if (!s || !s->ok) return;
    /* a reset position the step would reject as an input is not a valid start */
    if (!ijc_finite(pos0) || !(IJC_FABS(pos0) <= s->p.input_max)) pos0 = R(0.0);
    /* the integrator starts at 0 (clamped into the limits it is kept in) */
    s->st.pi.I = lim_reset(&s->sat_u, R(0.0));
    s->st.pi.e_prev = R(0.0);
    s->st.sat_v.y_prev = lim_reset(&s->sat_v, R(0.0));
    s->st.sat_a.y_prev = lim_reset(&s->sat_a, R(0.0));
    s->st.sat_u.y_prev = lim_reset(&s->sat_u, R(0.0));
    /* the filter at rest at its input: x = (w0, 0) for both discretizations */
    {
        real_t w0 = (s->p.pflags & PF_VEL_IN) ? R(0.0) : pos0;
        s->st.svf.x[0] = R(1.0) * w0;
        s->st.svf.x[1] = R(0.0) * w0;
    }
    s->st.u_last = R(0.0);
    s->st.pos_last = pos0;
    s->st.fault = 0u;
    if (s->p.scheme == IJC_SCHEME_ADAPTIVE && s->ad) ijc_adapt_reset(s->ad);
}

/* a faulted / discarded sample: latch the fault bits, then write the safe
 * output and the outputs of the sample once; returns the status word */
IJC_COLD_PATH static uint32_t step_fault(ijc_servo_t *s, ijc_servo_out_t *out, uint32_t latch,
                                         uint32_t status)
{
    uint32_t ret = latch | IJC_ST_FAULT | status;
    s->st.fault = latch;
    if (out) {
        real_t u = s->p.safe_mode == IJC_SAFE_HOLD ? s->st.u_last
                 : (s->p.safe_mode == IJC_SAFE_VALUE ? s->p.safe_value : R(0.0));
        out->u = u;
        out->pos_est = s->st.pos_last;
        out->vel_est = R(0.0);
        out->acc_est = R(0.0);
        out->ref_v = R(0.0);
        out->ref_a = R(0.0);
        out->u_unsat = u;
        out->b0_est = R(0.0);
        out->eps = R(0.0);
        out->trace_f = R(0.0);
    }
    return ret;
}

/* every column the scheme reads within +-lim (false for NaN too) */
static bool input_ok(const ijc_servo_in_t *in, real_t lim, uint32_t n_bus)
{
    /* branch-free: L - |x|bits has its top bit set iff |x| > lim or x is NaN
     * (both patterns are below the sign bit, so the difference cannot wrap) */
    ijc_bits_t L = ijc_mag(lim), acc;
    uint32_t i;
    acc = (L - ijc_mag(in->pos)) | (L - ijc_mag(in->vel)) | (L - ijc_mag(in->pos_d)) |
          (L - ijc_mag(in->vel_d)) | (L - ijc_mag(in->acc_d)) | (L - ijc_mag(in->jerk_d)) |
          (L - ijc_mag(in->v_ff));
    for (i = 0; i < n_bus; ++i)
        acc |= (L - ijc_mag(in->bus_pos[i])) | (L - ijc_mag(in->bus_vel[i]));
    return !(acc & IJC_SIGN_BIT);
}

/* limiter with the ijc_sat_apply semantics; *y_prev is the (new) memory.
 * Limiting sets the status bits hi / lo (and IJC_ST_RATE) in *st directly; a
 * non-finite input sets *bad and holds the memory.  The finite test rides on
 * the limit compares (a disabled limiter's limits are +-REAL_MAX): NaN fails
 * x <= hi, +inf exceeds hi and REAL_MAX, -inf is below lo and -REAL_MAX, so an
 * input inside the limits costs the two compares only. */
static inline real_t lim_apply(const ijc_lim_t *l, bool rate, real_t *y_prev, real_t x,
                               uint32_t *st, uint32_t hi, uint32_t lo, bool *bad)
{
    real_t y = x;
    if (IJC_UNLIKELY(!(x <= l->hi))) {                /* above, or NaN */
        if (!(x <= IJC_REAL_MAX)) { *bad = true; return *y_prev; }
        y = l->hi;
        *st |= hi;
    } else if (IJC_UNLIKELY(x < l->lo)) {
        if (!(x >= -IJC_REAL_MAX)) { *bad = true; return *y_prev; }
        y = l->lo;
        *st |= lo;
    }
    if (rate) {
        real_t up = *y_prev + l->dmax;
        real_t dn = *y_prev - l->dmax;
        if (y > up) { y = up; *st |= hi | IJC_ST_RATE; }
        else if (y < dn) { y = dn; *st |= lo | IJC_ST_RATE; }
        y = ijc_clamp(y, l->lo, l->hi);
    }
    *y_prev = y;
    return y;
}

/* finite(a) && finite(b) && ... as one product: 0 * a is +-0 for a finite a and
 * NaN otherwise, +-0 * b stays +-0 for a finite b and is NaN otherwise, and NaN
 * stays NaN; so the chain 0 * a * b * ... == 0 iff every factor is finite (one
 * multiply per value, the same verdict as a sum of the 0 * x terms). */
#define FIN_CHAIN(z, x) ((z) * (x))

/* The steps of one control period (docs/theory.md section 2): estimate,
 * references, integrate (or adapt), then commit only a finite sample.  Each
 * step is a static inline function on the period's scalars (a sample struct
 * would be kept in memory, not registers: +11 % instructions per step). */

/* estimate: the state variable filter (the new state stays in x0, x1 until commit) */
IJC_STEP void step_estimate(const ijc_servo_t *s, const ijc_servo_in_t *in, real_t *x0,
                                  real_t *x1, real_t *pos_e, real_t *vel_e, real_t *acc_e)
{
    const ijc_servo_state_t *S = &s->st;
    uint32_t pf = s->p.pflags;
    real_t w = (pf & PF_VEL_IN) ? in->vel : in->pos;
    real_t s0 = S->svf.x[0], s1 = S->svf.x[1];
    real_t y0, y1, y2 = s->Cd[2][0] * s0 + s->Cd[2][1] * s1 + s->Dd[2] * w;
    if (pf & PF_ZOH) {          /* ZOH: the state is (w~, w~') itself (Cd rows 0, 1 = I, Dd = 0) */
        y0 = s0;
        y1 = s1;
    } else {
        y0 = s->Cd[0][0] * s0 + s->Cd[0][1] * s1 + s->Dd[0] * w;
        y1 = s->Cd[1][0] * s0 + s->Cd[1][1] * s1 + s->Dd[1] * w;
    }
    *x0 = s->Ad[0][0] * s0 + s->Ad[0][1] * s1 + s->Bd[0] * w;
    *x1 = s->Ad[1][0] * s0 + s->Ad[1][1] * s1 + s->Bd[1] * w;
    if (pf & PF_VEL_IN) {
        *pos_e = in->pos;
        *vel_e = in->vel;
        *acc_e = y1;
    } else {
        *pos_e = y0;
        *vel_e = IJC_UNLIKELY(pf & PF_TACH) ? in->vel : y1;
        *acc_e = y2;
    }
}

/* references: the nested position / velocity loops and their limiters (new
 * memories in *yv, *ya), or the polynomial of the equivalent regulator.
 * Returns the integrator-stage input x; *ref_v is the limited velocity
 * reference (the velocity demand of the adaptive scheme). */
IJC_STEP real_t step_references(const ijc_servo_t *s, const ijc_servo_in_t *in, uint8_t law,
                                     bool adaptive, real_t vel_e,
                                     real_t acc_e, real_t *yv, real_t *ya, real_t *ref_v,
                                     real_t *ref_a, uint32_t *status, bool *bad)
{
    const ijc_servo_params_t *c = &s->p;
    real_t e = in->pos_d - in->pos, x = R(0.0);
    if (law == LAW_POLY) {
        real_t de = s->sp_d * in->vel_d - vel_e;
        real_t dde = s->sp_d * in->acc_d - acc_e;
        x = s->pg_e * e + s->pg_de * de + s->pg_dde * dde;
    } else {
        real_t uP = c->kpp * e;
        if (adaptive) {
            /* docs/theory.md §7: wd(k+1) = w_r(k+1) + c (y_r(k) - y(k)), w_r one sample ahead */
            real_t wr = in->vel_d + c->T * in->acc_d + R(0.5) * c->T * c->T * in->jerk_d;
            uP = uP + wr;
        } else {
            uP = uP + s->ff_p * in->vel_d;
        }
        *ref_v = lim_apply(&s->sat_v, (c->pflags & PF_V_RATE) != 0u, yv, uP, status, IJC_ST_SAT_V_HI, IJC_ST_SAT_V_LO, bad);
        if (law == LAW_S2) {
            x = *ref_v - c->k_tv * vel_e + s->ff_v * in->acc_d;
        } else if (!adaptive) {          /* LAW_S3 */
            real_t uV = c->K_V * (*ref_v - c->k_tv * vel_e) + s->ff_a * in->acc_d;
            *ref_a = lim_apply(&s->sat_a, (c->pflags & PF_A_RATE) != 0u, ya, uV, status, IJC_ST_SAT_A_HI, IJC_ST_SAT_A_LO, bad);
            x = *ref_a - c->k_ta * acc_e;
        }
    }
    return x;
}

/* integrate: the PI stage (ijc_pi_output / ijc_pi_update, inlined) with its
 * anti-windup, plus feedforward, then the voltage limit.  Returns the new
 * integrator state; *v, *u: the command before / after sat_u. */
IJC_STEP real_t step_integrate(const ijc_servo_t *s, const ijc_servo_in_t *in, real_t x,
                                    real_t *yu, real_t *v_out, real_t *u_out, uint32_t *status,
                                    bool *bad)
{
    const ijc_servo_state_t *S = &s->st;
    uint32_t pf = s->p.pflags;
    real_t inc = (pf & PF_TUSTIN) ? s->ki * (x + S->pi.e_prev) : s->ki * x;
    real_t d, v, u, In;
    v = s->kp * x + S->pi.I + inc;
    if (s->p.law == LAW_POLY) v = v + (s->ff_uv * in->vel_d + s->ff_ua * in->acc_d);
    v = v + in->v_ff;
    u = lim_apply(&s->sat_u, (pf & PF_U_RATE) != 0u, yu, v, status, IJC_ST_SAT_U_HI, IJC_ST_SAT_U_LO, bad);
    d = u - v;                                 /* < 0: limited from above */
    if ((pf & PF_CLAMP) && IJC_UNLIKELY(d != R(0.0)) &&
        ((d < R(0.0) && inc > R(0.0)) || (d > R(0.0) && inc < R(0.0))))
        In = S->pi.I + R(0.0);
    else
        In = S->pi.I + inc;
    if (pf & PF_BACKCALC) In += s->kt * d;
    if (pf & PF_ILIM) {                        /* ijc_clamp, inside the limits expected */
        if (IJC_UNLIKELY(In < s->sat_u.lo)) In = s->sat_u.lo;
        else if (IJC_UNLIKELY(In > s->sat_u.hi)) In = s->sat_u.hi;
    }
    *v_out = v;
    *u_out = u;
    return In;
}

/* adapt: the adaptive velocity law (THEORY 7) in place of the integrator, then
 * the voltage limit.  Returns the v_ff part of v. */
IJC_STEP real_t step_adapt(const ijc_servo_t *s, const ijc_servo_in_t *in, real_t vel_e,
                                real_t ref_v, ijc_adapt_upd_t *upd, real_t *yu, real_t *v_out,
                                real_t *u_out, uint32_t *status, bool *bad)
{
    uint32_t af;
    real_t ua = ijc_adapt_output(s->ad, upd, in->pos, vel_e, in->bus_pos, in->bus_vel, ref_v, &af);
    real_t vff = (af & IJC_AD_OPEN) ? R(0.0) : in->v_ff;
    *v_out = ua + vff;
    *u_out = lim_apply(&s->sat_u, (s->p.pflags & PF_U_RATE) != 0u, yu, *v_out, status, IJC_ST_SAT_U_HI, IJC_ST_SAT_U_LO, bad);
    if (af & IJC_AD_LEARNING) *status |= IJC_ST_AD_LEARN;
    if (af & IJC_RLS_PROJECTED) *status |= IJC_ST_AD_PROJ;
    if (af & IJC_RLS_COV_RESET) *status |= IJC_ST_AD_COV;
    if (af & IJC_RLS_DEADZONE) *status |= IJC_ST_AD_DEADZONE;
    if (af & IJC_RLS_REJECTED) *status |= IJC_ST_AD_REJECT;
    return vff;
}

/* commit, adaptive part: the regressor gets the input actually applied (after
 * sat_u); the estimator's update is committed only now that the sample is kept */
IJC_STEP uint32_t step_commit_adapt(ijc_servo_t *s, const ijc_adapt_upd_t *upd, real_t u_share,
                                         ijc_servo_out_t *out)
{
    uint32_t rf = ijc_adapt_commit(s->ad, upd, u_share);
    if (out) {
        out->b0_est = s->ad->rls.st.theta[0];
        out->eps = s->ad->rls.st.eps;
        out->trace_f = ijc_rls_trace(&s->ad->rls);
    }
    return (rf & IJC_RLS_COV_RESET) ? IJC_ST_AD_COV : 0u;
}

/* the outputs of an unconfigured servo, member by member */
IJC_COLD_PATH static uint32_t step_unconfigured(ijc_servo_out_t *out)
{
    if (out) {
        out->u = R(0.0);
        out->pos_est = R(0.0);
        out->vel_est = R(0.0);
        out->acc_est = R(0.0);
        out->ref_v = R(0.0);
        out->ref_a = R(0.0);
        out->u_unsat = R(0.0);
        out->b0_est = R(0.0);
        out->eps = R(0.0);
        out->trace_f = R(0.0);
    }
    return IJC_ST_FAULT_CONFIG | IJC_ST_FAULT;
}

/* commit: the new filter state, limiter memories, last good command and
 * position, and the outputs of a kept sample (the integrator is the caller's) */
IJC_STEP void step_commit(ijc_servo_t *s, real_t x0, real_t x1, real_t yv, real_t ya,
                               real_t yu, real_t u, real_t v, real_t pos_e, real_t vel_e,
                               real_t acc_e, real_t ref_v, real_t ref_a, ijc_servo_out_t *out)
{
    ijc_servo_state_t *S = &s->st;
    S->svf.x[0] = x0;
    S->svf.x[1] = x1;
    S->sat_v.y_prev = yv;
    S->sat_a.y_prev = ya;
    S->sat_u.y_prev = yu;
    S->u_last = u;
    S->pos_last = pos_e;
    if (out) {
        out->u = u;
        out->pos_est = pos_e;
        out->vel_est = vel_e;
        out->acc_est = acc_e;
        out->ref_v = ref_v;
        out->ref_a = ref_a;
        out->u_unsat = v;
        out->b0_est = R(0.0);
        out->eps = R(0.0);
        out->trace_f = R(0.0);
    }
}

/* one period of the adaptive scheme (docs/theory.md section 7): out of line,
 * so the fixed-gain period keeps neither its update record nor its tests */
IJC_ADAPT_PERIOD static uint32_t step_adaptive(ijc_servo_t *s, const ijc_servo_in_t *in, ijc_servo_out_t *out)
{
    const ijc_servo_state_t *S = &s->st;
    ijc_adapt_upd_t upd;
    real_t x0, x1, pos_e, vel_e, acc_e, x, v, u, vff_used, z;
    real_t ref_v = R(0.0), ref_a = R(0.0), yv = S->sat_v.y_prev, ya = S->sat_a.y_prev;
    real_t yu = S->sat_u.y_prev;
    uint32_t status = 0u;
    bool bad = false;
    step_estimate(s, in, &x0, &x1, &pos_e, &vel_e, &acc_e);
    x = step_references(s, in, LAW_ADAPT, true, vel_e, acc_e, &yv, &ya, &ref_v, &ref_a, &status, &bad);
    vff_used = step_adapt(s, in, vel_e, ref_v, &upd, &yu, &v, &u, &status, &bad);
    /* commit only a finite sample (u = lim(v) is finite whenever v is: the limits are finite) */
    z = FIN_CHAIN(FIN_CHAIN(FIN_CHAIN(FIN_CHAIN(FIN_CHAIN(FIN_CHAIN(FIN_CHAIN(
            R(0.0) * v, pos_e), vel_e), acc_e), x0), x1), x), u - vff_used);   /* phi(k)[0] */
    if (IJC_UNLIKELY(!(z == R(0.0)) || bad))
        return step_fault(s, out, IJC_ST_FAULT_NUMERIC, status);   /* discard the sample */
    step_commit(s, x0, x1, yv, ya, yu, u, v, pos_e, vel_e, acc_e, ref_v, ref_a, out);
    return status | step_commit_adapt(s, &upd, u - vff_used, out);
}

uint32_t ijc_servo_step(ijc_servo_t *s, const ijc_servo_in_t *in, ijc_servo_out_t *out)
{
    const ijc_servo_state_t *S;
    real_t x0, x1, pos_e, vel_e, acc_e, x, v, u, In, z;
    real_t ref_v = R(0.0), ref_a = R(0.0), yv, ya, yu;
    uint32_t status = 0u;
    bool bad = false;

    if (IJC_UNLIKELY(!s || !s->ok || !in)) return step_unconfigured(out);
    S = &s->st;
    if (IJC_UNLIKELY(S->fault != 0u)) return step_fault(s, out, S->fault, 0u);
    if (IJC_UNLIKELY(!input_ok(in, s->p.input_max, s->p.n_bus))) return step_fault(s, out, IJC_ST_FAULT_INPUT, 0u);
    if (s->p.law == LAW_ADAPT) return step_adaptive(s, in, out);
    /* a fixed-gain period: law POLY, S2 or S3 */
    yv = S->sat_v.y_prev;
    ya = S->sat_a.y_prev;
    yu = S->sat_u.y_prev;
    step_estimate(s, in, &x0, &x1, &pos_e, &vel_e, &acc_e);
    x = step_references(s, in, s->p.law, false, vel_e, acc_e, &yv, &ya, &ref_v, &ref_a, &status, &bad);
    In = step_integrate(s, in, x, &yu, &v, &u, &status, &bad);
    /* commit only a finite sample (u = lim(v) is finite whenever v is: the limits are finite) */
    z = FIN_CHAIN(FIN_CHAIN(FIN_CHAIN(FIN_CHAIN(FIN_CHAIN(FIN_CHAIN(FIN_CHAIN(
            R(0.0) * v, pos_e), vel_e), acc_e), x0), x1), x), In);
    if (IJC_UNLIKELY(!(z == R(0.0)) || bad))
        return step_fault(s, out, IJC_ST_FAULT_NUMERIC, status);   /* discard the sample */
    s->st.pi.I = In;
    s->st.pi.e_prev = x;
    step_commit(s, x0, x1, yv, ya, yu, u, v, pos_e, vel_e, acc_e, ref_v, ref_a, out);
    return status;
}

/* the parts of two servos' coefficients that a gain change must leave alone */
IJC_COLD_PATH static bool lim_same(const ijc_lim_t *a, const ijc_lim_t *b)
{
    return a->lo == b->lo && a->hi == b->hi && a->dmax == b->dmax;
}
IJC_COLD_PATH static bool reals_same(const real_t *a, const real_t *b, int n)
{
    int i;
    for (i = 0; i < n; ++i) if (a[i] != b[i]) return false;
    return true;
}
IJC_COLD static bool same_structure(const ijc_servo_t *a, const ijc_servo_t *b)
{
    int i;
    const ijc_servo_params_t *p = &a->p, *q = &b->p;
    if (p->scheme != q->scheme || p->vel_source != q->vel_source || p->svf_input != q->svf_input ||
        p->safe_mode != q->safe_mode || p->law != q->law || p->pflags != q->pflags ||
        p->n_bus != q->n_bus || p->T != q->T || p->safe_value != q->safe_value ||
        p->input_max != q->input_max || a->sp_d != b->sp_d || a->kt != b->kt)
        return false;
    if (!lim_same(&a->sat_u, &b->sat_u) || !lim_same(&a->sat_v, &b->sat_v) || !lim_same(&a->sat_a, &b->sat_a))
        return false;
    if (!reals_same(a->Bd, b->Bd, 2) || !reals_same(a->Dd, b->Dd, 3)) return false;
    for (i = 0; i < 2; ++i) if (!reals_same(a->Ad[i], b->Ad[i], 2)) return false;
    for (i = 0; i < 3; ++i) if (!reals_same(a->Cd[i], b->Cd[i], 2)) return false;
    return true;
}

IJC_COLD ijc_err_t ijc_servo_set_gains(ijc_servo_t *s, const ijc_servo_cfg_t *cfg, const ijc_servo_in_t *in)
{
    ijc_servo_t t, probe;
    ijc_servo_out_t o;
    ijc_err_t e;
    real_t v_old, I;
    if (!s || !cfg || !in) return IJC_E_NULL;
    if (!s->ok) return IJC_E_GAINS;
    if (cfg->scheme == IJC_SCHEME_ADAPTIVE || s->p.scheme == IJC_SCHEME_ADAPTIVE) return IJC_E_GAINS;
    t.ad = NULL;
    e = ijc_servo_init(&t, cfg);                     /* validation as in init */
    if (e != IJC_OK) return e;
    if (!same_structure(s, &t)) return IJC_E_GAINS;
    t.st = s->st;                                     /* the running state */
    /* bumpless: the integrator takes the value for which the next period, with
     * input in, gives the same command before sat_u (u_unsat) with the new
     * gains as with the old ones.  The integrator enters u_unsat with weight 1,
     * so one probe period of each servo (on copies: nothing is kept) gives it.
     * A faulted servo, or an input it would fault on, keeps its integrator. */
    probe = *s;
    if (!(ijc_servo_step(&probe, in, &o) & IJC_ST_FAULT_ANY)) {
        v_old = o.u_unsat;
        probe = t;
        probe.st.pi.I = R(0.0);
        if (ijc_servo_step(&probe, in, &o) & IJC_ST_FAULT_ANY) return IJC_E_COEFF;
        I = v_old - o.u_unsat;
        if (t.p.pflags & PF_ILIM) I = ijc_clamp(I, t.sat_u.lo, t.sat_u.hi);
        if (!ijc_finite(I)) return IJC_E_COEFF;
        t.st.pi.I = I;
        probe = t;
        if (ijc_servo_step(&probe, in, &o) & IJC_ST_FAULT_ANY) return IJC_E_COEFF;
    }
    *s = t;                                           /* all or nothing */
    return IJC_OK;
}

IJC_COLD void ijc_servo_step_batch(ijc_servo_t *s, size_t n, const ijc_servo_in_t *in,
                          ijc_servo_out_t *out, uint32_t *status)
{
    size_t i;
    if (!s || !in) return;
    for (i = 0; i < n; ++i) {
        uint32_t st = ijc_servo_step(&s[i], &in[i], out ? &out[i] : NULL);
        if (status) status[i] = st;
    }
}

IJC_COLD void ijc_servo_reset_batch(ijc_servo_t *s, size_t n, const real_t *pos0)
{
    size_t i;
    if (!s) return;
    for (i = 0; i < n; ++i) ijc_servo_reset(&s[i], pos0 ? pos0[i] : R(0.0));
}

/* compile-time layout checks: the in/out structs are plain real_t arrays */
typedef char ijc_check_in_layout[(sizeof(ijc_servo_in_t) == IJC_SERVO_IN_N * sizeof(real_t)) ? 1 : -1];
typedef char ijc_check_in_n[(IJC_SERVO_IN_N == 7 + 2 * IJC_MAX_JOINTS) ? 1 : -1];
typedef char ijc_check_out_layout[(sizeof(ijc_servo_out_t) == IJC_SERVO_OUT_N * sizeof(real_t)) ? 1 : -1];
