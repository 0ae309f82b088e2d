/* ijc_svf.c -- second-order state variable filter, discretized. */
#include "ijc_internal.h"

IJC_COLD void ijc_svf_cfg_default(ijc_svf_cfg_t *cfg)
{
    if (!cfg) return;
    cfg->wn = R(100.0);
    cfg->zeta = R(0.7);
    cfg->T = R(0.01);
    cfg->disc = IJC_SVF_TUSTIN;
    cfg->input = IJC_SVF_POSITION;
}

/* exp(A T) for A = [[0, 1], [-k0, -k1]] in closed form:
 * exp(A t) = exp(mu t) (c I + s (A - mu I)), mu = -k1/2, delta = mu^2 - k0,
 * c = cosh(sqrt(delta) t), s = sinh(sqrt(delta) t)/sqrt(delta)  (cos/sin if
 * delta < 0, series near delta = 0). */
IJC_COLD static void expm_svf(real_t k0, real_t k1, real_t t, real_t E[2][2])
{
    real_t mu = -R(0.5) * k1;
    real_t delta = mu * mu - k0;
    real_t q = delta * t * t;
    real_t c, s, em = IJC_EXP(mu * t);
    if (IJC_FABS(q) < R(1e-3)) {
        c = R(1.0) + q * (R(0.5) + q / R(24.0));
        s = t * (R(1.0) + q * (R(1.0) / R(6.0) + q / R(120.0)));
    } else if (delta > R(0.0) && mu * t < R(-20.0)) {
        /* strongly overdamped: exp(mu t) underflows while cosh(r t) overflows;
         * use the two real modes p1,2 = mu +- r directly (p1 = -k0 / (k1/2 + r)
         * without cancellation).  E = (e1 (A - p2 I) - e2 (A - p1 I)) / (2 r). */
        real_t r = IJC_SQRT(delta);
        real_t p1 = -k0 / (R(0.5) * k1 + r), p2 = mu - r;
        real_t e1 = IJC_EXP(p1 * t), e2 = IJC_EXP(p2 * t), d = R(2.0) * r;
        E[0][0] = (e1 * (-p2) - e2 * (-p1)) / d;
        E[0][1] = (e1 - e2) / d;
        E[1][0] = -k0 * E[0][1];
        E[1][1] = (e1 * p1 - e2 * p2) / d;   /* -k1 - p2 = p1 */
        return;
    } else if (delta > R(0.0)) {
        real_t r = IJC_SQRT(delta);
        c = IJC_COSH(r * t);
        s = IJC_SINH(r * t) / r;
    } else {
        real_t r = IJC_SQRT(-delta);
        c = IJC_COS(r * t);
        s = IJC_SIN(r * t) / r;
    }
    /* A - mu I = [[-mu, 1], [-k0, -k1 - mu]] */
    E[0][0] = em * (c - s * mu);
    E[0][1] = em * s;
    E[1][0] = -em * s * k0;
    E[1][1] = em * (c + s * (-k1 - mu));
}

/* Field checks only (the derived coefficients are checked by ijc_svf_coef). */
IJC_COLD static ijc_err_t svf_fields(const ijc_svf_cfg_t *cfg)
{
    if (!cfg) return IJC_E_NULL;
    if (!ijc_period_ok(cfg->T)) return IJC_E_T;
    /* wn^2 must not underflow (a filter that never moves) nor overflow */
    if (!ijc_pos_finite(cfg->wn) || !(cfg->wn * cfg->T < IJC_PI) ||
        !ijc_pos_finite(cfg->wn * cfg->wn) || !ijc_pos_finite(cfg->wn * cfg->wn * cfg->T * cfg->T))
        return IJC_E_SVF_WN;
    if (!ijc_pos_finite(cfg->zeta)) return IJC_E_SVF_ZETA;
    if (cfg->disc != IJC_SVF_TUSTIN && cfg->disc != IJC_SVF_ZOH) return IJC_E_SVF_DISC;
    if (cfg->input != IJC_SVF_POSITION && cfg->input != IJC_SVF_VELOCITY) return IJC_E_SVF_INPUT;
    return IJC_OK;
}

IJC_COLD bool ijc_svf_coef(const ijc_svf_cfg_t *cfg, ijc_svf_coef_t *f)
{
    real_t k0, k1, T, s0, s1;
    int i, j;
    T = cfg->T;
    k0 = cfg->wn * cfg->wn;
    k1 = R(2.0) * cfg->zeta * cfg->wn;
    if (!ijc_finite(k1)) return false;
    if (cfg->disc == IJC_SVF_TUSTIN) {
        /* scipy.signal.cont2discrete(method='bilinear'):
         * M = I - A T/2, Ad = M^-1 (I + A T/2), Bd = M^-1 B T,
         * Cd = C M^-1, Dd = D + C Bd / 2 */
        real_t h = R(0.5) * T;
        real_t det = (R(1.0) + k1 * h) + k0 * h * h;
        real_t Mi[2][2];
        real_t P[2][2];
        Mi[0][0] = (R(1.0) + k1 * h) / det;  Mi[0][1] = h / det;
        Mi[1][0] = -k0 * h / det;            Mi[1][1] = R(1.0) / det;
        P[0][0] = R(1.0);    P[0][1] = h;
        P[1][0] = -k0 * h;   P[1][1] = R(1.0) - k1 * h;
        for (i = 0; i < 2; ++i)
            for (j = 0; j < 2; ++j)
                f->Ad[i][j] = Mi[i][0] * P[0][j] + Mi[i][1] * P[1][j];
        f->Bd[0] = Mi[0][1] * k0 * T;
        f->Bd[1] = Mi[1][1] * k0 * T;
        /* C = [[1, 0], [0, 1], [-k0, -k1]], D = [0, 0, k0] */
        for (j = 0; j < 2; ++j) {
            f->Cd[0][j] = Mi[0][j];
            f->Cd[1][j] = Mi[1][j];
            f->Cd[2][j] = -k0 * Mi[0][j] - k1 * Mi[1][j];
        }
        f->Dd[0] = R(0.5) * f->Bd[0];
        f->Dd[1] = R(0.5) * f->Bd[1];
        f->Dd[2] = k0 + R(0.5) * (-k0 * f->Bd[0] - k1 * f->Bd[1]);
    } else {
        real_t E[2][2];
        expm_svf(k0, k1, T, E);
        f->Ad[0][0] = E[0][0]; f->Ad[0][1] = E[0][1];
        f->Ad[1][0] = E[1][0]; f->Ad[1][1] = E[1][1];
        /* Bd = A^-1 (E - I) B with B = [0, k0] */
        f->Bd[0] = R(1.0) - E[1][1] - k1 * E[0][1];
        f->Bd[1] = k0 * E[0][1];
        f->Cd[0][0] = R(1.0); f->Cd[0][1] = R(0.0);
        f->Cd[1][0] = R(0.0); f->Cd[1][1] = R(1.0);
        f->Cd[2][0] = -k0;    f->Cd[2][1] = -k1;
        f->Dd[0] = R(0.0); f->Dd[1] = R(0.0); f->Dd[2] = k0;
    }
    /* every coefficient finite, and every product coefficient * state bounded
     * for a benign (unit step) input: the state is (filtered w, its rate) for
     * ZOH and a mix of them scaled by T for Tustin */
    s0 = IJC_OVERSHOOT * (R(1.0) + T * cfg->wn);
    s1 = IJC_OVERSHOOT * (R(1.0) + cfg->wn + k0 * T + k1 * T * cfg->wn);
    if (ijc_big(s0) || ijc_big(s1)) return false;
    for (i = 0; i < 2; ++i) {
        if (ijc_big(f->Ad[i][0] * s0) || ijc_big(f->Ad[i][1] * s1) || ijc_big(f->Bd[i])) return false;
    }
    for (i = 0; i < 3; ++i) {
        if (ijc_big(f->Cd[i][0] * s0) || ijc_big(f->Cd[i][1] * s1) || ijc_big(f->Dd[i])) return false;
    }
    return true;
}

IJC_COLD ijc_err_t ijc_svf_validate(const ijc_svf_cfg_t *cfg)
{
    ijc_svf_coef_t k;
    ijc_err_t e = svf_fields(cfg);
    if (e != IJC_OK) return e;
    /* the discretised filter itself must be representable (ZOH with a large
     * zeta wn T under- and overflows exp / cosh; Tustin with 2 zeta wn) */
    if (!ijc_svf_coef(cfg, &k)) return IJC_E_SVF_ZETA;
    return IJC_OK;
}

IJC_COLD ijc_err_t ijc_svf_init(ijc_svf_t *f, const ijc_svf_cfg_t *cfg)
{
    ijc_err_t e;
    ijc_svf_coef_t k;
    if (!f || !cfg) return IJC_E_NULL;
    f->ok = false;
    e = svf_fields(cfg);
    if (e != IJC_OK) return e;
    if (!ijc_svf_coef(cfg, &k)) return IJC_E_SVF_ZETA;
    f->ok = true;
    f->cfg = *cfg;
    {
        int i, j;
        for (i = 0; i < 2; ++i) {
            for (j = 0; j < 2; ++j) f->Ad[i][j] = k.Ad[i][j];
            f->Bd[i] = k.Bd[i];
        }
        for (i = 0; i < 3; ++i) {
            for (j = 0; j < 2; ++j) f->Cd[i][j] = k.Cd[i][j];
            f->Dd[i] = k.Dd[i];
        }
    }
    /* steady state for a unit constant input, (I - Ad) x = Bd, in closed form:
     * -A^-1 B = (1, 0) for both discretizations (Tustin: I - Ad = -M^-1 A T,
     * Bd = M^-1 B T; ZOH: Bd = A^-1 (Ad - I) B).  Solving it numerically
     * cancels catastrophically for small wn T. */
    f->xss[0] = R(1.0);
    f->xss[1] = R(0.0);
    ijc_svf_reset(f, R(0.0));
    return IJC_OK;
}

IJC_COLD void ijc_svf_reset(ijc_svf_t *f, real_t w0)
{
    if (!f) return;
    if (!ijc_finite(w0)) w0 = R(0.0);
    f->st.x[0] = f->xss[0] * w0;
    f->st.x[1] = f->xss[1] * w0;
    f->st.w_prev = w0;
}

bool ijc_svf_apply(const ijc_svf_t *f, ijc_svf_state_t *st, real_t w, real_t y[3])
{
    bool ok = ijc_finite(w);
    real_t x0, x1;
    int i;
    if (!f || !st || !f->ok) {                   /* not initialised: zeros, a fault */
        for (i = 0; i < 3; ++i) y[i] = R(0.0);
        return false;
    }
    x0 = st->x[0];
    x1 = st->x[1];
    if (!ok) w = st->w_prev;
    for (i = 0; i < 3; ++i)
        y[i] = f->Cd[i][0] * x0 + f->Cd[i][1] * x1 + f->Dd[i] * w;
    st->x[0] = f->Ad[0][0] * x0 + f->Ad[0][1] * x1 + f->Bd[0] * w;
    st->x[1] = f->Ad[1][0] * x0 + f->Ad[1][1] * x1 + f->Bd[1] * w;
    st->w_prev = w;
    return ok;
}

bool ijc_svf_step(ijc_svf_t *f, real_t w, real_t y[3])
{
    return ijc_svf_apply(f, f ? &f->st : NULL, w, y);
}

