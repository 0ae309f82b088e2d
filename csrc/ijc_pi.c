/* ijc_pi.c -- discrete PI K (1 + s Ti)/s with anti-windup. */
#include "ijc_internal.h"

IJC_COLD void ijc_pi_cfg_default(ijc_pi_cfg_t *cfg)
{
    if (!cfg) return;
    cfg->K = R(1.0);
    cfg->Ti = R(0.0);
    cfg->T = R(0.01);
    cfg->disc = IJC_DISC_TUSTIN;
    cfg->aw = IJC_AW_CLAMP;
    cfg->Tt = R(0.1);
    cfg->limit = false;
    cfg->u_min = R(-1.0);
    cfg->u_max = R(1.0);
}

IJC_COLD ijc_err_t ijc_pi_validate(const ijc_pi_cfg_t *cfg)
{
    if (!cfg) return IJC_E_NULL;
    if (!ijc_period_ok(cfg->T)) return IJC_E_T;
    if (!ijc_pos_finite(cfg->K)) return IJC_E_PI_K;
    if (!ijc_nonneg_finite(cfg->Ti)) return IJC_E_PI_TI;
    if (cfg->disc != IJC_DISC_TUSTIN && cfg->disc != IJC_DISC_BACKWARD_EULER)
        return IJC_E_PI_DISC;
    if (cfg->aw != IJC_AW_CLAMP && cfg->aw != IJC_AW_BACKCALC && cfg->aw != IJC_AW_NONE)
        return IJC_E_PI_AW;
    if (cfg->aw == IJC_AW_BACKCALC && !(ijc_finite(cfg->Tt) && cfg->Tt >= cfg->T))
        return IJC_E_PI_TT;
    if (cfg->limit && !(ijc_finite(cfg->u_min) && ijc_finite(cfg->u_max) &&
                        cfg->u_min < cfg->u_max))
        return IJC_E_PI_LIMITS;
    /* derived gains must be representable */
    if (!ijc_finite(cfg->K * cfg->T)) return IJC_E_PI_K;
    if (!ijc_finite(cfg->K * cfg->Ti)) return IJC_E_PI_TI;
    /* whatever validates must step: for |e| <= 1 the proportional part and
     * (unless the integrator is clamped into the limits) IJC_BENIGN_STEPS
     * integrator increments stay far from overflow */
    if (ijc_big(cfg->K * cfg->Ti)) return IJC_E_PI_TI;
    if (!(cfg->limit && cfg->aw != IJC_AW_NONE) &&
        ijc_big(R(2.0) * IJC_BENIGN_STEPS * cfg->K * cfg->T))
        return IJC_E_PI_K;
    return IJC_OK;
}

IJC_COLD ijc_err_t ijc_pi_init(ijc_pi_t *pi, const ijc_pi_cfg_t *cfg)
{
    ijc_err_t e;
    if (!pi || !cfg) return IJC_E_NULL;
    pi->ok = false;
    e = ijc_pi_validate(cfg);
    if (e != IJC_OK) return e;
    pi->ok = true;
    pi->cfg = *cfg;
    pi->kp = cfg->K * cfg->Ti;
    pi->ki = (cfg->disc == IJC_DISC_TUSTIN) ? cfg->K * cfg->T * R(0.5) : cfg->K * cfg->T;
    pi->kt = (cfg->aw == IJC_AW_BACKCALC) ? cfg->T / cfg->Tt : R(0.0);
    ijc_pi_reset(pi, R(0.0));
    return IJC_OK;
}

IJC_COLD void ijc_pi_reset(ijc_pi_t *pi, real_t I0)
{
    if (!pi) return;
    if (!ijc_finite(I0)) I0 = R(0.0);
    if (pi->cfg.limit) I0 = ijc_clamp(I0, pi->cfg.u_min, pi->cfg.u_max);
    pi->st.I = I0;
    pi->st.e_prev = R(0.0);
    pi->st.u_prev = I0;
}

static inline real_t pi_increment(const ijc_pi_t *pi, const ijc_pi_state_t *st, real_t e)
{
    return (pi->cfg.disc == IJC_DISC_TUSTIN) ? pi->ki * (e + st->e_prev) : pi->ki * e;
}

real_t ijc_pi_output(const ijc_pi_t *pi, const ijc_pi_state_t *st, real_t e)
{
    if (!pi || !st || !pi->ok) return R(0.0);
    return pi->kp * e + st->I + pi_increment(pi, st, e);
}

void ijc_pi_update(const ijc_pi_t *pi, ijc_pi_state_t *st, real_t e,
                   real_t u, real_t u_sat, int inhibit)
{
    real_t inc, d, In;
    int dir;
    bool freeze = false;
    if (!pi || !st || !pi->ok) return;            /* not initialised: nothing to update */
    inc = pi_increment(pi, st, e);
    d = u_sat - u;                                /* < 0: limited from above */
    dir = (d < R(0.0)) ? 1 : ((d > R(0.0)) ? -1 : 0);
    if (pi->cfg.aw == IJC_AW_CLAMP)
        freeze = (dir > 0 && inc > R(0.0)) || (dir < 0 && inc < R(0.0));
    if ((inhibit > 0 && inc > R(0.0)) || (inhibit < 0 && inc < R(0.0)))
        freeze = true;
    In = st->I + (freeze ? R(0.0) : inc);
    if (pi->cfg.aw == IJC_AW_BACKCALC) In += pi->kt * d;
    if (pi->cfg.aw != IJC_AW_NONE && pi->cfg.limit)
        In = ijc_clamp(In, pi->cfg.u_min, pi->cfg.u_max);
    st->I = In;
    st->e_prev = e;
    st->u_prev = u_sat;
}

real_t ijc_pi_step(ijc_pi_t *pi, real_t e, uint32_t *flags)
{
    uint32_t f = 0u;
    real_t u, y;
    ijc_pi_state_t next;
    if (!pi || !pi->ok) {                         /* not initialised: the safe output 0 */
        if (flags) *flags = IJC_SAT_FAULT;
        return R(0.0);
    }
    if (!ijc_finite(e)) {
        if (flags) *flags = IJC_SAT_FAULT;
        return pi->st.u_prev;
    }
    next = pi->st;
    u = ijc_pi_output(pi, &next, e);
    y = u;
    if (pi->cfg.limit) {
        if (y > pi->cfg.u_max) { y = pi->cfg.u_max; f |= IJC_SAT_HI; }
        else if (y < pi->cfg.u_min) { y = pi->cfg.u_min; f |= IJC_SAT_LO; }
    }
    ijc_pi_update(pi, &next, e, u, y, 0);
    if (!ijc_finite(u) || !ijc_finite(y) || !ijc_finite(next.I)) {
        if (flags) *flags = IJC_SAT_FAULT;
        return pi->st.u_prev;
    }
    pi->st = next;
    if (flags) *flags = f;
    return y;
}

