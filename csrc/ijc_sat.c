/* ijc_sat.c -- saturation block with optional rate limit. */
#include "ijc_internal.h"

IJC_COLD void ijc_sat_cfg_default(ijc_sat_cfg_t *cfg)
{
    if (!cfg) return;
    cfg->enabled = false;
    cfg->lo = R(-1.0);
    cfg->hi = R(1.0);
    cfg->rate = R(0.0);
}

IJC_COLD ijc_err_t ijc_sat_validate(const ijc_sat_cfg_t *cfg)
{
    if (!cfg) return IJC_E_NULL;
    if (!cfg->enabled) return IJC_OK;
    if (!ijc_finite(cfg->lo) || !ijc_finite(cfg->hi) || !(cfg->lo < cfg->hi))
        return IJC_E_SAT_LIMITS;
    if (!ijc_nonneg_finite(cfg->rate)) return IJC_E_SAT_RATE;
    return IJC_OK;
}

IJC_COLD ijc_err_t ijc_sat_init(ijc_sat_t *s, const ijc_sat_cfg_t *cfg, real_t T)
{
    ijc_err_t e;
    if (!s || !cfg) return IJC_E_NULL;
    s->ok = false;
    if (!ijc_period_ok(T)) return IJC_E_T;
    e = ijc_sat_validate(cfg);
    if (e != IJC_OK) return e;
    s->cfg = *cfg;
    s->dmax = cfg->rate * T;
    s->ok = true;
    ijc_sat_reset(s, R(0.0));
    return IJC_OK;
}

IJC_COLD void ijc_sat_reset(ijc_sat_t *s, real_t y0)
{
    if (!s) return;
    /* finiteness first, then the clamp: a non-finite y0 must not leave a
     * memory (0) outside limits that exclude 0 */
    if (!ijc_finite(y0)) y0 = R(0.0);
    if (s->cfg.enabled) y0 = ijc_clamp(y0, s->cfg.lo, s->cfg.hi);
    s->st.y_prev = y0;
}

real_t ijc_sat_apply(const ijc_sat_t *s, ijc_sat_state_t *st, real_t x, uint32_t *flags)
{
    uint32_t f = 0u;
    real_t y = x;
    if (!s || !st || !s->ok) {       /* not initialised: the safe output 0 */
        if (flags) *flags = IJC_SAT_FAULT;
        return R(0.0);
    }
    if (!ijc_finite(x)) {            /* never propagate NaN/Inf: hold */
        if (flags) *flags = IJC_SAT_FAULT;
        return st->y_prev;
    }
    if (s->cfg.enabled) {
        if (y > s->cfg.hi) { y = s->cfg.hi; f |= IJC_SAT_HI; }
        else if (y < s->cfg.lo) { y = s->cfg.lo; f |= IJC_SAT_LO; }
        if (s->dmax > R(0.0)) {
            real_t up = st->y_prev + s->dmax;
            real_t dn = st->y_prev - s->dmax;
            if (y > up) { y = up; f |= IJC_SAT_HI | IJC_SAT_RATE; }
            else if (y < dn) { y = dn; f |= IJC_SAT_LO | IJC_SAT_RATE; }
            /* limits have priority over the rate (the previous output may
             * lie outside limits changed since, or be a reset value) */
            y = ijc_clamp(y, s->cfg.lo, s->cfg.hi);
        }
    }
    st->y_prev = y;
    if (flags) *flags = f;
    return y;
}

real_t ijc_sat_step(ijc_sat_t *s, real_t x, uint32_t *flags)
{
    return ijc_sat_apply(s, s ? &s->st : NULL, x, flags);
}

