/* ijc_vsa.c -- antagonistic variable-stiffness joint: reciprocal/coactivation
 * commands, closed-form stiffness at equilibrium and its inverse (docs/theory.md §9). */
#include "ijc_internal.h"

#ifdef IJC_REAL_FLOAT
#define VSA_LOG_TERMS 6      /* s^2 <= 0.0295: 0.0295^6 / 13 < FLT_EPSILON / 100 */
#else
#define VSA_LOG_TERMS 12     /* 0.0295^12 / 25 < DBL_EPSILON / 100 */
#endif
#define VSA_LN2    R(0.693147180559945309417)
#define VSA_SQRT2  R(1.41421356237309504880)
#define VSA_SQRTH  R(0.70710678118654752440)

/* Natural logarithm of a finite x > 0 from + - * / only, identical on every
 * target: x = m 2^e with m in [1/sqrt2, sqrt2] (exact halvings), then
 * ln m = 2 atanh(s) = 2 (s + s^3/3 + s^5/5 + ...), s = (m - 1)/(m + 1). */
static real_t vsa_log(real_t x)
{
    real_t m = x, s, s2, poly;
    int e = 0, k;
    /* outside the domain (fuzzing found x = +inf: an endless halving loop and
     * a signed overflow of e): +inf stays +inf, x <= 0 or NaN gives -REAL_MAX;
     * every caller checks its result and refuses a non-finite one */
    if (!(x > R(0.0) && x <= IJC_REAL_MAX)) return x > R(0.0) ? x : -IJC_REAL_MAX;
    while (m > VSA_SQRT2) { m *= R(0.5); ++e; }
    while (m < VSA_SQRTH) { m *= R(2.0); --e; }
    s = (m - R(1.0)) / (m + R(1.0));
    s2 = s * s;
    poly = R(0.0);
    for (k = VSA_LOG_TERMS; k >= 1; --k) poly = (poly + R(1.0) / (real_t)(2 * k + 1)) * s2;
    return (real_t)e * VSA_LN2 + R(2.0) * s * (R(1.0) + poly);
}

/* acosh(r), r >= 1: ln(r + sqrt((r - 1)(r + 1))) (r - 1 exact near 1);
 * ln(r) + ln 2 once r > 1/eps (there r + sqrt(r^2 - 1) rounds to 2 r, and
 * (r - 1)(r + 1) would overflow for r beyond sqrt(REAL_MAX)) */
static real_t vsa_acosh(real_t r)
{
    if (r > R(1.0) / IJC_EPS) return vsa_log(r) + VSA_LN2;
    return vsa_log(r + IJC_SQRT((r - R(1.0)) * (r + R(1.0))));
}

/* growth factor of the law at preset p: cosh(a p) or e^{a p} (ijc_exp: the
 * command block's outputs are bit-identical between the host float build and
 * the firmware) */
static real_t vsa_growth(const ijc_vsa_cfg_t *c, real_t p)
{
    real_t e = ijc_exp(c->a * p);
    return c->law == IJC_VSA_LAW_SINH ? R(0.5) * (e + R(1.0) / e) : e;
}

static real_t vsa_sigma(const ijc_vsa_cfg_t *c, real_t p)
{
    return R(2.0) * c->k * c->a * vsa_growth(c, p);
}

/* preset for sigma in [sigma_min, sigma_max], clamped into [0, preset_max]
 * against rounding at the ends */
static real_t vsa_preset_of(const ijc_vsa_t *v, real_t sigma)
{
    const ijc_vsa_cfg_t *c = &v->cfg;
    real_t r = sigma / (R(2.0) * c->k * c->a);
    real_t p;
    if (!(r > R(1.0))) return R(0.0);
    p = (c->law == IJC_VSA_LAW_SINH ? vsa_acosh(r) : vsa_log(r)) / c->a;
    return ijc_clamp(p, R(0.0), c->preset_max);
}

static void vsa_fill(const ijc_vsa_t *v, real_t qbar, real_t p, ijc_vsa_out_t *o)
{
    const ijc_vsa_cfg_t *c = &v->cfg;
    if (c->law == IJC_VSA_LAW_SINH) {
        o->theta1 = qbar + p;
        o->theta2 = qbar - p;
    } else {
        o->theta1 = qbar - p;
        o->theta2 = qbar + p;
    }
    o->motor1 = c->gear * o->theta1;
    o->motor2 = c->gear * o->theta2;
    o->qbar = qbar;
    o->p = p;
    o->sigma = vsa_sigma(c, p);
}

static bool vsa_out_finite(const ijc_vsa_out_t *o)
{
    return ijc_finite(o->theta1) && ijc_finite(o->theta2) && ijc_finite(o->motor1) &&
           ijc_finite(o->motor2) && ijc_finite(o->qbar) && ijc_finite(o->p) && ijc_finite(o->sigma);
}

static void vsa_zero(ijc_vsa_out_t *o)
{
    o->theta1 = o->theta2 = o->motor1 = o->motor2 = o->qbar = o->p = o->sigma = R(0.0);
}

IJC_COLD void ijc_vsa_cfg_default(ijc_vsa_cfg_t *cfg)
{
    if (!cfg) return;
    cfg->law = IJC_VSA_LAW_SINH;
    cfg->k = R(0.0222);
    cfg->a = R(6.7328);
    cfg->defl_max = R(0.8);
    cfg->preset_max = R(0.8);
    cfg->gear = R(1.0);
    cfg->cmd = IJC_VSA_CMD_PRESET;
}

IJC_COLD ijc_err_t ijc_vsa_validate(const ijc_vsa_cfg_t *cfg)
{
    real_t smin, smax, tmax;
    if (!cfg) return IJC_E_NULL;
    if (cfg->law != IJC_VSA_LAW_SINH && cfg->law != IJC_VSA_LAW_EXP) return (ijc_err_t)IJC_E_VSA_LAW;
    if (!ijc_pos_finite(cfg->k)) return (ijc_err_t)IJC_E_VSA_K;
    if (!ijc_pos_finite(cfg->a)) return (ijc_err_t)IJC_E_VSA_A;
    if (!ijc_pos_finite(cfg->defl_max)) return (ijc_err_t)IJC_E_VSA_DEFL;
    if (!ijc_nonneg_finite(cfg->preset_max) || !(cfg->preset_max <= cfg->defl_max))
        return (ijc_err_t)IJC_E_VSA_PRESET_MAX;
    if (!ijc_pos_finite(cfg->gear)) return (ijc_err_t)IJC_E_VSA_GEAR;
    if (cfg->cmd != IJC_VSA_CMD_PRESET && cfg->cmd != IJC_VSA_CMD_STIFFNESS) return (ijc_err_t)IJC_E_VSA_CMD;
    /* the whole range must be representable: sigma_min > 0, sigma_max and the
     * spring torque at full deflection finite, motor references finite */
    smin = vsa_sigma(cfg, R(0.0));
    smax = vsa_sigma(cfg, cfg->preset_max);
    tmax = R(2.0) * cfg->k * vsa_growth(cfg, cfg->defl_max);
    if (!ijc_pos_finite(smin) || !ijc_pos_finite(smax) || !ijc_pos_finite(tmax) ||
        !ijc_finite(cfg->gear * cfg->defl_max))
        return (ijc_err_t)IJC_E_VSA_COEFF;
    return IJC_OK;
}

IJC_COLD ijc_err_t ijc_vsa_init(ijc_vsa_t *v, const ijc_vsa_cfg_t *cfg)
{
    ijc_err_t e;
    if (!v) return IJC_E_NULL;
    v->ok = false;
    vsa_zero(&v->prev);
    e = ijc_vsa_validate(cfg);
    if (e != IJC_OK) return e;
    v->cfg = *cfg;
    v->sigma_min = vsa_sigma(cfg, R(0.0));
    v->sigma_max = vsa_sigma(cfg, cfg->preset_max);
    v->ok = true;
    ijc_vsa_reset(v, R(0.0));
    return IJC_OK;
}

IJC_COLD void ijc_vsa_reset(ijc_vsa_t *v, real_t qbar0)
{
    ijc_vsa_out_t o;
    if (!v) return;
    if (!v->ok) { vsa_zero(&v->prev); return; }
    if (!ijc_finite(qbar0)) qbar0 = R(0.0);
    vsa_fill(v, qbar0, R(0.0), &o);
    if (!vsa_out_finite(&o)) vsa_fill(v, R(0.0), R(0.0), &o);
    v->prev = o;
}

uint32_t ijc_vsa_step(ijc_vsa_t *v, real_t qbar, real_t cmd, ijc_vsa_out_t *out)
{
    uint32_t f = 0u;
    real_t p;
    ijc_vsa_out_t o;
    if (!v) return IJC_VSA_FAULT;
    if (!v->ok) {
        vsa_zero(&v->prev);
        f = IJC_VSA_FAULT;
    } else if (!ijc_finite(qbar) || !ijc_finite(cmd)) {
        f = IJC_VSA_FAULT;
    } else {
        if (v->cfg.cmd == IJC_VSA_CMD_PRESET) {
            p = cmd;
            if (p < R(0.0)) { p = R(0.0); f |= IJC_VSA_LO; }
            else if (p > v->cfg.preset_max) { p = v->cfg.preset_max; f |= IJC_VSA_HI; }
        } else {
            real_t s = cmd;
            if (s < v->sigma_min) { s = v->sigma_min; f |= IJC_VSA_LO; }
            else if (s > v->sigma_max) { s = v->sigma_max; f |= IJC_VSA_HI; }
            p = vsa_preset_of(v, s);
        }
        vsa_fill(v, qbar, p, &o);
        if (vsa_out_finite(&o)) v->prev = o;
        else f |= IJC_VSA_FAULT;
    }
    if (out) *out = v->prev;
    return f;
}

IJC_COLD void ijc_vsa_step_batch(ijc_vsa_t *v, size_t n, const real_t *qbar, const real_t *cmd,
                        ijc_vsa_out_t *out, uint32_t *flags)
{
    size_t i;
    if (!v || !qbar || !cmd) return;
    for (i = 0; i < n; ++i) {
        uint32_t f = ijc_vsa_step(&v[i], qbar[i], cmd[i], out ? &out[i] : NULL);
        if (flags) flags[i] = f;
    }
}

IJC_COLD ijc_err_t ijc_vsa_stiffness(const ijc_vsa_t *v, real_t p, real_t *sigma)
{
    if (!v || !sigma) return IJC_E_NULL;
    if (!v->ok) return (ijc_err_t)IJC_E_VSA_UNINIT;
    if (!ijc_finite(p)) return (ijc_err_t)IJC_E_VSA_INPUT;
    if (!(p >= R(0.0) && p <= v->cfg.preset_max)) return (ijc_err_t)IJC_E_VSA_PRESET;
    *sigma = vsa_sigma(&v->cfg, p);
    return IJC_OK;
}

IJC_COLD ijc_err_t ijc_vsa_preset(const ijc_vsa_t *v, real_t sigma, real_t *p)
{
    if (!v || !p) return IJC_E_NULL;
    if (!v->ok) return (ijc_err_t)IJC_E_VSA_UNINIT;
    if (!ijc_finite(sigma)) return (ijc_err_t)IJC_E_VSA_INPUT;
    if (!(sigma >= v->sigma_min && sigma <= v->sigma_max)) return (ijc_err_t)IJC_E_VSA_STIFFNESS;
    *p = vsa_preset_of(v, sigma);
    return IJC_OK;
}

IJC_COLD ijc_err_t ijc_vsa_split(const ijc_vsa_t *v, real_t qbar, real_t p, real_t *theta1, real_t *theta2)
{
    ijc_vsa_out_t o;
    if (!v || !theta1 || !theta2) return IJC_E_NULL;
    if (!v->ok) return (ijc_err_t)IJC_E_VSA_UNINIT;
    if (!ijc_finite(qbar) || !ijc_finite(p)) return (ijc_err_t)IJC_E_VSA_INPUT;
    if (!(p >= R(0.0) && p <= v->cfg.preset_max)) return (ijc_err_t)IJC_E_VSA_PRESET;
    vsa_fill(v, qbar, p, &o);
    if (!vsa_out_finite(&o)) return (ijc_err_t)IJC_E_VSA_INPUT;
    *theta1 = o.theta1;
    *theta2 = o.theta2;
    return IJC_OK;
}

IJC_COLD ijc_err_t ijc_vsa_merge(const ijc_vsa_t *v, real_t theta1, real_t theta2, real_t *qbar, real_t *p)
{
    real_t qb, half;
    if (!v || !qbar || !p) return IJC_E_NULL;
    if (!v->ok) return (ijc_err_t)IJC_E_VSA_UNINIT;
    if (!ijc_finite(theta1) || !ijc_finite(theta2)) return (ijc_err_t)IJC_E_VSA_INPUT;
    qb = R(0.5) * theta1 + R(0.5) * theta2;
    half = R(0.5) * theta1 - R(0.5) * theta2;
    *qbar = qb;
    *p = v->cfg.law == IJC_VSA_LAW_SINH ? half : -half;
    return IJC_OK;
}

IJC_COLD ijc_err_t ijc_vsa_load_torque(const ijc_vsa_t *v, real_t x, real_t p, real_t *tau)
{
    const ijc_vsa_cfg_t *c;
    real_t t;
    if (!v || !tau) return IJC_E_NULL;
    if (!v->ok) return (ijc_err_t)IJC_E_VSA_UNINIT;
    c = &v->cfg;
    if (!ijc_finite(x) || !ijc_finite(p)) return (ijc_err_t)IJC_E_VSA_INPUT;
    if (!(p >= R(0.0) && p <= c->preset_max)) return (ijc_err_t)IJC_E_VSA_PRESET;
    if (!(IJC_FABS(x) + p <= c->defl_max)) return (ijc_err_t)IJC_E_VSA_DEFLECTION;
    t = R(2.0) * c->k * vsa_growth(c, p) * IJC_SINH(c->a * x);
    if (!ijc_finite(t)) return (ijc_err_t)IJC_E_VSA_INPUT;
    *tau = t;
    return IJC_OK;
}
