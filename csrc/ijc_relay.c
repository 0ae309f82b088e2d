/* ijc_relay.c -- relay-feedback autotune block (docs/theory.md §12).
 *
 * u = bias + d s, s in {+1, -1}: s goes up when e > hyst, down when e < -hyst.  A cycle runs from
 * one upward switch to the next; its period is measured to a fraction of a sample (the crossing of
 * +hyst is interpolated linearly between the two samples around it) and its amplitude is half the
 * peak-to-peak of e over the cycle.  After skip_cycles, a cycle is steady when its period and
 * amplitude are within tol of the previous cycle's; n_cycles consecutive steady cycles give the
 * result (their means) and stop the relay.  Every exit holds the output at bias. */
#include "ijc_internal.h"

void ijc_relay_cfg_default(ijc_relay_cfg_t *cfg)
{
    if (!cfg) return;
    cfg->d = R(1.0);
    cfg->bias = R(0.0);
    cfg->u_max = R(10.0);
    cfg->hyst = R(0.0);
    cfg->e_max = R(1.0);
    cfg->tol = R(0.05);
    cfg->n_cycles = 4u;
    cfg->skip_cycles = 2u;
    cfg->max_steps = 100000u;
}

ijc_err_t ijc_relay_validate(const ijc_relay_cfg_t *cfg, real_t T)
{
    if (!cfg) return IJC_E_NULL;
    if (!ijc_period_ok(T)) return IJC_E_T;
    if (!ijc_pos_finite(cfg->d) || !(cfg->d < IJC_SIG_MAX)) return IJC_E_RELAY_D;
    if (!ijc_pos_finite(cfg->u_max) || !(cfg->u_max < IJC_SIG_MAX) || !ijc_finite(cfg->bias)
        || !(IJC_FABS(cfg->bias) + cfg->d <= cfg->u_max))
        return IJC_E_RELAY_LIMIT;
    if (!ijc_nonneg_finite(cfg->hyst) || !(cfg->hyst < IJC_SIG_MAX)) return IJC_E_RELAY_HYST;
    if (!ijc_finite(cfg->e_max) || !(cfg->e_max > cfg->hyst) || !(cfg->e_max < IJC_SIG_MAX))
        return IJC_E_RELAY_EMAX;
    if (cfg->n_cycles < 2u || cfg->n_cycles > 64u || cfg->skip_cycles > 64u) return IJC_E_RELAY_CYCLES;
    if (!ijc_finite(cfg->tol) || !(cfg->tol > R(0.0)) || !(cfg->tol < R(1.0))) return IJC_E_RELAY_TOL;
    if (cfg->max_steps < 4u) return IJC_E_RELAY_STEPS;
    return IJC_OK;
}

ijc_err_t ijc_relay_init(ijc_relay_t *r, const ijc_relay_cfg_t *cfg, real_t T)
{
    ijc_err_t e;
    if (!r) return IJC_E_NULL;
    e = ijc_relay_validate(cfg, T);   /* a NULL cfg too: IJC_E_NULL, r marked uninitialised */
    if (e != IJC_OK) {
        r->initialised = false;
        return e;
    }
    r->cfg = *cfg;
    r->T = T;
    r->initialised = true;
    ijc_relay_reset(r);
    return IJC_OK;
}

void ijc_relay_reset(ijc_relay_t *r)
{
    if (!r) return;
    r->e_prev = R(0.0);
    r->frac_up = R(0.0);
    r->e_hi = R(0.0);
    r->e_lo = R(0.0);
    r->p_prev = R(0.0);
    r->a_prev = R(0.0);
    r->p_sum = R(0.0);
    r->a_sum = R(0.0);
    r->k = 0u;
    r->k_up = 0u;
    r->cycles = 0u;
    r->steady = 0u;
    r->flags = 0u;
    r->sign = 0;
    r->out.u = r->initialised ? r->cfg.bias : R(0.0);
    r->out.period = R(0.0);
    r->out.amplitude = R(0.0);
    r->out.cycles = 0u;
}

/* a full cycle ended at the upward crossing (k_up, frac_up): judge it */
static void relay_cycle(ijc_relay_t *r, real_t period)
{
    real_t amp = R(0.5) * (r->e_hi - r->e_lo);
    const ijc_relay_cfg_t *c = &r->cfg;
    r->cycles++;
    if (r->cycles > c->skip_cycles + 1u
        && IJC_FABS(period - r->p_prev) <= c->tol * period
        && IJC_FABS(amp - r->a_prev) <= c->tol * amp) {
        r->steady++;
        r->p_sum += period;
        r->a_sum += amp;
    } else {
        r->steady = 0u;
        r->p_sum = R(0.0);
        r->a_sum = R(0.0);
    }
    r->p_prev = period;
    r->a_prev = amp;
    if (r->steady >= c->n_cycles) {
        real_t n = (real_t)r->steady;
        r->out.period = r->p_sum / n * r->T;
        r->out.amplitude = r->a_sum / n;
        r->flags = (r->flags & ~IJC_RELAY_RUNNING) | IJC_RELAY_DONE;
    }
}

uint32_t ijc_relay_step(ijc_relay_t *r, real_t e, ijc_relay_out_t *out)
{
    const ijc_relay_cfg_t *c;
    if (!r) return IJC_RELAY_FAULT;
    if (!r->initialised) {
        r->flags |= IJC_RELAY_FAULT;
        r->out.u = R(0.0);
        if (out) *out = r->out;
        return r->flags;
    }
    c = &r->cfg;
    if (r->flags & (IJC_RELAY_DONE | IJC_RELAY_ABORT_LIMIT | IJC_RELAY_ABORT_TIME | IJC_RELAY_FAULT)) {
        r->out.u = c->bias;                       /* stopped: hold the bias until reset */
    } else if (!ijc_finite(e)) {
        r->flags = (r->flags & ~IJC_RELAY_RUNNING) | IJC_RELAY_FAULT;
        r->out.u = c->bias;
    } else if (IJC_FABS(e) > c->e_max) {
        r->flags = (r->flags & ~IJC_RELAY_RUNNING) | IJC_RELAY_ABORT_LIMIT;
        r->out.u = c->bias;
    } else if (r->k >= c->max_steps) {
        r->flags = (r->flags & ~IJC_RELAY_RUNNING) | IJC_RELAY_ABORT_TIME;
        r->out.u = c->bias;
    } else {
        if (r->sign == 0) {                       /* first sample: start toward the error */
            r->sign = e >= R(0.0) ? 1 : -1;
            r->e_hi = e;
            r->e_lo = e;
        } else if (r->sign < 0 && e > c->hyst) {  /* upward switch: a cycle boundary */
            real_t de = e - r->e_prev;
            real_t frac = de > R(0.0) ? (c->hyst - r->e_prev) / de : R(1.0);
            if (!(frac >= R(0.0))) frac = R(0.0);
            if (frac > R(1.0)) frac = R(1.0);
            frac -= R(1.0);                         /* crossing at k - 1 + frac */
            r->sign = 1;
            if (r->flags & IJC_RELAY_RUNNING)       /* the first upward switch only opens a cycle */
                relay_cycle(r, (real_t)(r->k - r->k_up) + (frac - r->frac_up));
            if (!(r->flags & IJC_RELAY_DONE)) r->flags |= IJC_RELAY_RUNNING;
            r->k_up = r->k;
            r->frac_up = frac;
            r->e_hi = e;
            r->e_lo = e;
        } else if (r->sign > 0 && e < -c->hyst) {
            r->sign = -1;
        }
        if (e > r->e_hi) r->e_hi = e;
        if (e < r->e_lo) r->e_lo = e;
        r->out.u = (r->flags & IJC_RELAY_DONE) ? c->bias : c->bias + (real_t)r->sign * c->d;
        r->k++;
    }
    r->e_prev = e;
    r->out.cycles = r->cycles;
    if (out) *out = r->out;
    return r->flags;
}
