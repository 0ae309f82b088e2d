/* ijc_adaptive.c -- decentralized model-reference adaptive velocity loop
 * (docs/theory.md §7, thesis chapter 4): regressors of models 1/2/3, crude
 * initial estimate, PRBS learning signal, control law T4.3.10. */
#include "ijc_internal.h"

IJC_COLD void ijc_adapt_cfg_default(ijc_adapt_cfg_t *c)
{
    if (!c) return;
    c->model = IJC_AD_MODEL2;
    c->n_joints = 1u;
    c->joint = 0u;
    c->c_R1 = R(0.0);
    ijc_rls_cfg_default(&c->rls);
    c->b0_min = R(0.0);
    c->b0_max = R(0.0);
    c->init = IJC_AD_INIT_DRIVE;
    /* linear test drive of firmware_sim/linear_joint.py (k_m = 9.9 rad/(V s),
     * T_m = 0.08 s) expressed as a DC motor: K_B = 1/k_m, K_t = K_B, R_m = 1,
     * J = T_m K_t K_B / R_m; motor side, no friction.  Written as decimal
     * literals (1/9.9 and 0.08/9.9^2 to 17 digits) so that both builds hold
     * the real value correctly rounded, as Python's defaults read from here do */
    c->K_B = R(0.10101010101010101);
    c->K_t = R(0.10101010101010101);
    c->R_m = R(1.0);
    c->J = R(0.0008162432404856647);
    c->B_v = R(0.0);
    c->n_gear = R(1.0);
    c->joint_side = false;
    c->learn_amp = R(0.0);
    c->learn_time = R(0.0);
    c->learn_hold = 1u;
    c->learn_seed = 0xACE1u;
    c->learn_closed = false;
}

IJC_COLD uint32_t ijc_adapt_nparams(ijc_ad_model_t model, uint32_t N, uint32_t joint)
{
    (void)joint;
    switch (model) {
    case IJC_AD_MODEL1: return 2u + 3u * N;
    case IJC_AD_MODEL2: return 3u;
    case IJC_AD_MODEL3: return N >= 1u ? 2u * N + 1u : 0u;
    default: return 0u;
    }
}

/* (1 - e^{-x}) / x for x >= 0, within a few ulps everywhere.  Below 1/2 the
 * closed form loses digits to the cancellation in 1 - e^{-x} (relative error
 * about eps / (2x): 3e-4 at x = 1e-4 in float), so there the series
 * sum_k (-x)^k / (k + 1)! = 1 - x/2 (1 - x/3 (1 - x/4 (...))), 20 terms: the
 * first one left out is below 0.5^20 / 21! = 2e-26 (alternating, decreasing
 * terms), and the last one kept, 0.5^19 / 20! = 8e-25, is 7e-9 of a double
 * ulp: whether it is added or subtracted no longer moves the rounded result
 * (15 terms did, for 0.17 % of the double arguments).  From 1/2 on, 1 - e^{-x} >= 0.39 and the closed form is accurate.
 * The exponentials of the crude model use ijc_exp (+ - * / only), so that the
 * firmware's estimate is bit-identical to the host float build's (libm expf
 * differs in the last bit); so does the series. */
static real_t one_minus_exp_over(real_t x)
{
    if (x < R(0.5)) {
        real_t r = R(1.0);
        int k;
        for (k = 20; k >= 2; --k) r = R(1.0) - x * r / (real_t)k;
        return r;
    }
    return (R(1.0) - ijc_exp(-x)) / x;
}

IJC_COLD void ijc_adapt_crude(const ijc_adapt_cfg_t *c, real_t T, real_t *a1, real_t *b0)
{
    real_t alpha, beta;
    if (!c) return;
    alpha = c->K_t / (c->J * c->R_m);
    if (c->joint_side) alpha = alpha / c->n_gear;
    beta = (c->B_v + c->K_t * c->K_B / c->R_m) / c->J;
    if (a1) *a1 = -ijc_exp(-beta * T);
    if (b0) *b0 = alpha * T * one_minus_exp_over(beta * T);
}

static bool model_known(ijc_ad_model_t m)
{
    return m == IJC_AD_MODEL1 || m == IJC_AD_MODEL2 || m == IJC_AD_MODEL3;
}

/* resolved b0 interval (auto from the crude model when both are 0) */
static void b0_interval(const ijc_adapt_cfg_t *c, real_t b0c, real_t *lo, real_t *hi)
{
    if (c->b0_min == R(0.0) && c->b0_max == R(0.0)) {
        *lo = b0c / R(10.0);
        *hi = b0c * R(10.0);
    } else {
        *lo = c->b0_min;
        *hi = c->b0_max;
    }
}

IJC_COLD static ijc_err_t validate_and_rls(const ijc_adapt_cfg_t *c, real_t T, ijc_rls_cfg_t *rc,
                                  real_t *a1, real_t *b0)
{
    uint32_t np;
    real_t lo, hi;
    ijc_err_t e;
    if (!c) return IJC_E_NULL;
    if (!ijc_period_ok(T)) return IJC_E_T;
    if (!model_known(c->model)) return IJC_E_AD_MODEL;
    if (c->n_joints < 1u || c->n_joints > (uint32_t)IJC_MAX_JOINTS) return IJC_E_AD_NJOINTS;
    if (c->joint >= c->n_joints) return IJC_E_AD_JOINT;
    np = ijc_adapt_nparams(c->model, c->n_joints, c->joint);
    if (np < 1u || np > (uint32_t)IJC_RLS_MAX) return IJC_E_AD_NPARAM;
    if (!(ijc_finite(c->c_R1) && IJC_FABS(c->c_R1) < R(1.0))) return IJC_E_AD_CR;
    if (c->init != IJC_AD_INIT_DRIVE && c->init != IJC_AD_INIT_ZERO) return IJC_E_AD_INIT;
    *a1 = R(0.0);
    *b0 = R(0.0);
    if (c->init == IJC_AD_INIT_DRIVE) {
        if (!ijc_pos_finite(c->J)) return IJC_E_AD_J;
        if (!ijc_nonneg_finite(c->B_v)) return IJC_E_AD_BV;
        if (!ijc_pos_finite(c->K_t)) return IJC_E_AD_KT;
        if (!ijc_nonneg_finite(c->K_B)) return IJC_E_AD_KB;
        if (!ijc_pos_finite(c->R_m)) return IJC_E_AD_RM;
        if (!ijc_pos_finite(c->n_gear)) return IJC_E_AD_GEAR;
        ijc_adapt_crude(c, T, a1, b0);
        if (!(ijc_pos_finite(*b0) && ijc_finite(*a1))) return IJC_E_AD_B0;
    } else if (c->b0_min == R(0.0) && c->b0_max == R(0.0)) {
        return IJC_E_AD_B0;   /* auto interval needs the crude model */
    }
    b0_interval(c, *b0, &lo, &hi);
    if (!(ijc_finite(lo) && ijc_finite(hi) && lo > R(0.0) && lo < hi)) return IJC_E_AD_B0;
    if (!ijc_nonneg_finite(c->learn_amp)) return IJC_E_AD_LEARN_AMP;
    if (!ijc_nonneg_finite(c->learn_time) || !(c->learn_time / T < R(4e9)))
        return IJC_E_AD_LEARN_TIME;
    if (c->learn_hold < 1u) return IJC_E_AD_LEARN_HOLD;
    *rc = c->rls;
    rc->n = np;
    rc->b0_index = 0;
    rc->b0_min = lo;
    rc->b0_max = hi;
    e = ijc_rls_validate(rc);
    return e;
}

IJC_COLD real_t ijc_adapt_b0_floor(const ijc_adapt_cfg_t *c, real_t T)
{
    real_t a1 = R(0.0), b0 = R(0.0), lo, hi;
    if (c->init == IJC_AD_INIT_DRIVE) ijc_adapt_crude(c, T, &a1, &b0);
    b0_interval(c, b0, &lo, &hi);
    return lo;
}

IJC_COLD ijc_err_t ijc_adapt_validate(const ijc_adapt_cfg_t *c, real_t T)
{
    ijc_rls_cfg_t rc;
    real_t a1, b0;
    return validate_and_rls(c, T, &rc, &a1, &b0);
}

IJC_COLD ijc_err_t ijc_adapt_init(ijc_adapt_t *a, const ijc_adapt_cfg_t *c, real_t T)
{
    ijc_rls_cfg_t rc;
    real_t a1, b0, th[IJC_RLS_MAX];
    uint32_t i;
    ijc_err_t e;
    if (!a) return IJC_E_NULL;
    e = validate_and_rls(c, T, &rc, &a1, &b0);
    if (e != IJC_OK) return e;
    a->cfg.model = c->model;
    a->cfg.learn_closed = c->learn_closed;
    a->cfg.n_joints = (uint8_t)c->n_joints;   /* validated: <= IJC_MAX_JOINTS */
    a->cfg.joint = (uint8_t)c->joint;
    a->cfg.c_R1 = c->c_R1;
    a->cfg.learn_amp = c->learn_amp;
    a->cfg.learn_hold = c->learn_hold;
    a->cfg.learn_seed = c->learn_seed;
    a->np = rc.n;
    a->learn_n = ijc_count(c->learn_time, T);
    if (c->learn_amp == R(0.0)) a->learn_n = 0u;
    a->a1 = a1;
    a->b0 = b0;
    for (i = 0; i < (uint32_t)IJC_RLS_MAX; ++i) th[i] = R(0.0);
    if (c->init == IJC_AD_INIT_DRIVE) {
        th[0] = b0;
        th[1] = c->c_R1 - a1;            /* r0 = c_R1 - a1 */
    } else {
        th[0] = rc.b0_min;
    }
    e = ijc_rls_init(&a->rls, &rc, th);
    if (e != IJC_OK) return e;
    ijc_adapt_reset(a);
    return IJC_OK;
}

IJC_COLD void ijc_adapt_reset(ijc_adapt_t *a)
{
    uint32_t i;
    if (!a) return;
    ijc_rls_reset(&a->rls, NULL);
    for (i = 0; i < (uint32_t)IJC_RLS_MAX; ++i) a->st.phi[i] = R(0.0);
    for (i = 0; i < (uint32_t)IJC_MAX_JOINTS; ++i) {
        a->st.yh[i][0] = a->st.yh[i][1] = R(0.0);
        a->st.wh[i] = R(0.0);
    }
    a->st.w_prev = R(0.0);
    a->st.wd_prev = R(0.0);
    a->st.k = 0u;
    a->st.lfsr = (a->cfg.learn_seed & 0xFFFFu) ? (a->cfg.learn_seed & 0xFFFFu) : 0xACE1u;
    a->st.prbs = R(1.0);
    a->st.flags = 0u;
    a->st.primed = false;
}

real_t ijc_adapt_output(const ijc_adapt_t *a, ijc_adapt_upd_t *upd, real_t y, real_t w,
                        const real_t *bus_pos, const real_t *bus_vel, real_t wd_next,
                        uint32_t *flags)
{
    const ijc_adapt_kept_t *c;
    const ijc_adapt_state_t *st;
    const real_t *theta;
    real_t *phi, num, u, wd_prev;
    uint32_t i, j, p, N, me, np, f = 0u;
    bool primed;
    if (flags) *flags = 0u;
    if (!upd) return R(0.0);
    upd->rls.flags = 0u;
    upd->rls.eps = R(0.0);
    upd->flags = 0u;
    if (!a || !bus_pos || !bus_vel) return R(0.0);
    c = &a->cfg;
    st = &a->st;
    N = c->n_joints;
    me = c->joint;
    np = a->np;
    primed = st->primed;
    phi = upd->phi;

    /* own signals come from the servo input, not the bus; before the first
     * sample the histories are the current values */
#define YJ(j) ((j) == me ? y : bus_pos[(j)])
#define WJ(j) ((j) == me ? w : bus_vel[(j)])
    theta = a->rls.st.theta;
    wd_prev = primed ? st->wd_prev : w;
    if (primed) {
        /* 1. adaptation with the regressor holding the applied input: decided
         * here, committed by ijc_adapt_commit only if the sample is kept */
        f = ijc_rls_prepare(&a->rls, &a->rls.st, st->phi, w + c->c_R1 * st->w_prev, &upd->rls);
        if (f & IJC_RLS_UPDATED) theta = upd->rls.th;
    }
    /* regressor phi(k); phi[0] = u(k) is filled in by ijc_adapt_commit */
    phi[0] = R(0.0);
    phi[1] = w;
    p = 2u;
    switch (c->model) {
    case IJC_AD_MODEL1:
        for (j = 0; j < N; ++j) {
            real_t yj = YJ(j);
            phi[p++] = yj;
            phi[p++] = primed ? st->yh[j][0] : yj;
            phi[p++] = primed ? st->yh[j][1] : yj;
        }
        break;
    case IJC_AD_MODEL3:
        for (j = 0; j < N; ++j) {
            real_t wj;
            if (j == me) continue;
            wj = WJ(j);
            phi[p++] = wj;
            phi[p++] = primed ? st->wh[j] : wj;
        }
        phi[p++] = R(1.0);
        break;
    case IJC_AD_MODEL2:
    default:
        phi[p++] = R(1.0);
        break;
    }
#undef YJ
#undef WJ
    /* 3. control law T4.3.10: theta^T phi(k) = C_R wd(k+1) solved for u(k) */
    num = wd_next + c->c_R1 * wd_prev;
    for (i = 1u; i < np; ++i) num -= theta[i] * phi[i];
    u = num / theta[0];        /* theta[0] in [b0_min, b0_max] > 0 */
    /* learning signal */
    upd->lfsr = st->lfsr;
    upd->prbs = st->prbs;
    if (st->k < a->learn_n) {
        if (st->k % c->learn_hold == 0u) {
            uint32_t l = st->lfsr;
            l = (l >> 1) ^ ((0u - (l & 1u)) & 0xB400u);
            upd->lfsr = l & 0xFFFFu;
            upd->prbs = (upd->lfsr & 1u) ? R(1.0) : R(-1.0);
        }
        f |= IJC_AD_LEARNING;
        if (c->learn_closed) {
            u += c->learn_amp * upd->prbs;
        } else {
            u = c->learn_amp * upd->prbs;
            f |= IJC_AD_OPEN;
        }
    }
    upd->wd = wd_next;
    upd->flags = f;
    if (flags) *flags = f;
    return u;
}

uint32_t ijc_adapt_commit(ijc_adapt_t *a, const ijc_adapt_upd_t *upd, real_t u_share)
{
    ijc_adapt_state_t *st;
    const real_t *phi;
    uint32_t f = 0u, i, j, p, N, me;
    if (!a || !upd) return 0u;
    st = &a->st;
    if (st->primed) f = ijc_rls_commit(&a->rls, &a->rls.st, &upd->rls);
    /* the histories, from the regressor that holds them */
    phi = upd->phi;
    N = a->cfg.n_joints;
    me = a->cfg.joint;
    p = 2u;
    if (a->cfg.model == IJC_AD_MODEL1) {
        for (j = 0; j < N; ++j, p += 3u) {
            st->yh[j][1] = phi[p + 1u];
            st->yh[j][0] = phi[p];
        }
    } else if (a->cfg.model == IJC_AD_MODEL3) {
        for (j = 0; j < N; ++j) {
            if (j == me) continue;
            st->wh[j] = phi[p];
            p += 2u;
        }
    }
    for (i = 1u; i < a->np; ++i) st->phi[i] = phi[i];
    st->phi[0] = u_share;
    st->w_prev = phi[1];
    st->wd_prev = upd->wd;
    st->lfsr = upd->lfsr;
    st->prbs = upd->prbs;
    if (st->k < 0xFFFFFFFFu) ++st->k;
    st->primed = true;
    st->flags = (upd->flags & ~(uint32_t)0xFFu) | f;
    return f;
}

IJC_COLD bool ijc_adapt_state_finite(const ijc_adapt_t *a, const ijc_adapt_state_t *st)
{
    uint32_t i;
    if (!a || !st) return false;
    for (i = 0; i < a->np; ++i) if (!ijc_finite(a->rls.st.theta[i]) || !ijc_finite(st->phi[i])) return false;
    for (i = 0; i < a->np * a->np; ++i) if (!ijc_finite(a->rls.st.F[i])) return false;
    for (i = 0; i < a->cfg.n_joints; ++i)
        if (!ijc_finite(st->yh[i][0]) || !ijc_finite(st->yh[i][1]) || !ijc_finite(st->wh[i]))
            return false;
    return ijc_finite(st->w_prev) && ijc_finite(st->wd_prev) && ijc_finite(a->rls.st.eps);
}
