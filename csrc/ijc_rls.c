/* ijc_rls.c -- recursive least squares with forgetting factor, a priori
 * (Landau) and exact exponentially weighted forms, with the numerical
 * safeguards documented in ijc_rt.h.  Fixed memory (IJC_RLS_MAX). */
#include "ijc_internal.h"

typedef char ijc_check_rls_max[(IJC_RLS_MAX >= 1 && IJC_RLS_MAX <= 64) ? 1 : -1];

IJC_COLD void ijc_rls_cfg_default(ijc_rls_cfg_t *c)
{
    if (!c) return;
    c->n = 3u;
    c->lambda = R(0.98);
    c->sigma = R(100.0);
    c->form = IJC_RLS_APRIORI;
    c->bound = IJC_RLS_BOUND_RESET;
    c->trace_max = R(1e4);
    c->reset_sigma = R(100.0);
    c->b0_index = 0;
    c->b0_min = R(1e-6);
    c->b0_max = R(1e6);
    c->dead_zone = R(0.0);
#ifdef IJC_REAL_FLOAT
    c->fact = IJC_RLS_FACT_UD;      /* single precision: the factorised update (theory.md 11) */
#else
    c->fact = IJC_RLS_FACT_FULL;
#endif
}

IJC_COLD ijc_err_t ijc_rls_validate(const ijc_rls_cfg_t *c)
{
    real_t smax;
    if (!c) return IJC_E_NULL;
    if (c->n < 1u || c->n > (uint32_t)IJC_RLS_MAX) return IJC_E_RLS_N;
    if (!(ijc_finite(c->lambda) && c->lambda > R(0.0) && c->lambda <= R(1.0)))
        return IJC_E_RLS_LAMBDA;
    if (!ijc_pos_finite(c->sigma)) return IJC_E_RLS_SIGMA;
    if (c->form != IJC_RLS_APRIORI && c->form != IJC_RLS_EXACT) return IJC_E_RLS_FORM;
    if (c->fact != IJC_RLS_FACT_FULL && c->fact != IJC_RLS_FACT_UD) return IJC_E_RLS_FACT;
    if (c->bound != IJC_RLS_BOUND_NONE && c->bound != IJC_RLS_BOUND_RESET &&
        c->bound != IJC_RLS_BOUND_SCALE)
        return IJC_E_RLS_BOUND;
    if (c->bound != IJC_RLS_BOUND_NONE && !ijc_pos_finite(c->reset_sigma)) return IJC_E_RLS_RESET;
    if (c->bound == IJC_RLS_BOUND_NONE && !ijc_pos_finite(c->reset_sigma))
        return IJC_E_RLS_RESET;   /* still used after a failed PD test */
    /* the trace of sigma I and of reset_sigma I, summed as ijc_rls_trace sums
     * it, must be finite (any bound), and within trace_max (RESET, SCALE) */
    smax = c->sigma > c->reset_sigma ? c->sigma : c->reset_sigma;
    {
        real_t t = R(0.0);
        uint32_t i;
        for (i = 0; i < c->n; ++i) t += smax;
        if (!ijc_finite(t) || !ijc_finite((real_t)c->n * smax))
            return c->sigma >= c->reset_sigma ? IJC_E_RLS_SIGMA : IJC_E_RLS_RESET;
        if (c->bound != IJC_RLS_BOUND_NONE &&
            !(ijc_finite(c->trace_max) && c->trace_max >= (real_t)c->n * smax && c->trace_max >= t))
            return IJC_E_RLS_TRACE;
    }
    if (c->b0_index < -1 || (c->b0_index >= 0 && (uint32_t)c->b0_index >= c->n))
        return IJC_E_RLS_B0_INDEX;
    if (c->b0_index >= 0 &&
        !(ijc_finite(c->b0_min) && ijc_finite(c->b0_max) && c->b0_min < c->b0_max &&
          (c->b0_min > R(0.0) || c->b0_max < R(0.0))))
        return IJC_E_RLS_B0;
    if (!ijc_nonneg_finite(c->dead_zone)) return IJC_E_RLS_DEADZONE;
    return IJC_OK;
}

/* F = s I; for UD the same array is U = I, D = s I */
static void set_diag(real_t *F, uint32_t n, real_t s)
{
    uint32_t i, j;
    for (i = 0; i < n; ++i)
        for (j = 0; j < n; ++j) F[i * n + j] = (i == j) ? s : R(0.0);
}

/* Largest growth bound of cond F between two certificates: (n + 1) / 2, at
 * least 2.  A passing certificate proves cond F < 1 / ((n + 1) eps) (see
 * chol_pd), so in exact arithmetic cond F stays below 1 / (2 eps) until the
 * next one: F cannot drift into the rounding level unseen, and a certificate
 * that then fails resets F as an every-update check would, a few updates later. */
static real_t pd_growth_max(uint32_t n)
{
    return n < 3u ? R(2.0) : R(0.5) * (real_t)(n + 1u);
}

/* F = s I: positive definite by construction (no certificate pending) */
static void cov_reset(ijc_rls_state_t *st, uint32_t n, real_t s)
{
    uint32_t i;
    real_t t = R(0.0);
    set_diag(st->F, n, s);
    for (i = 0; i < n; ++i) t += s;        /* = trace_of for either form (UD: s * 1) */
    st->trace = t;
    st->pd_growth = R(1.0);
    st->pd_age = 0u;
}

static bool project(const ijc_rls_cfg_t *c, real_t *theta)
{
    real_t v;
    if (c->b0_index < 0) return false;
    v = theta[c->b0_index];
    if (v < c->b0_min) { theta[c->b0_index] = c->b0_min; return true; }
    if (v > c->b0_max) { theta[c->b0_index] = c->b0_max; return true; }
    return false;
}

IJC_COLD ijc_err_t ijc_rls_init(ijc_rls_t *r, const ijc_rls_cfg_t *c, const real_t *theta0)
{
    ijc_err_t e;
    uint32_t i;
    if (!r || !c) return IJC_E_NULL;
    e = ijc_rls_validate(c);
    if (e != IJC_OK) return e;
    r->cfg = *c;
    for (i = 0; i < (uint32_t)IJC_RLS_MAX; ++i) {
        real_t v = (theta0 && i < c->n) ? theta0[i] : R(0.0);
        r->theta0[i] = ijc_finite(v) ? v : R(0.0);
    }
    (void)project(&r->cfg, r->theta0);
    ijc_rls_reset(r, NULL);
    return IJC_OK;
}

IJC_COLD void ijc_rls_reset(ijc_rls_t *r, const real_t *theta0)
{
    uint32_t i, n;
    if (!r) return;
    n = r->cfg.n;
    if (n < 1u || n > (uint32_t)IJC_RLS_MAX) return;
    for (i = 0; i < (uint32_t)IJC_RLS_MAX; ++i) {
        real_t v = r->theta0[i];
        if (theta0 && i < n && ijc_finite(theta0[i])) v = theta0[i];
        r->st.theta[i] = (i < n) ? v : R(0.0);
    }
    (void)project(&r->cfg, r->st.theta);
    for (i = 0; i < (uint32_t)(IJC_RLS_MAX * IJC_RLS_MAX); ++i) r->st.F[i] = R(0.0);
    cov_reset(&r->st, n, r->cfg.sigma);
    r->st.eps = R(0.0);
    r->st.n_updates = r->st.n_deadzone = r->st.n_rejected = 0u;
    r->st.n_projected = r->st.n_resets = 0u;
}

IJC_COLD real_t ijc_rls_predict(const ijc_rls_t *r, const real_t *phi)
{
    uint32_t i;
    real_t s = R(0.0);
    if (!r || !phi) return R(0.0);
    for (i = 0; i < r->cfg.n; ++i) s += r->st.theta[i] * phi[i];
    return s;
}

/* trace of F = U D U^T from its factors: sum_j d_j (1 + sum_{i<j} u_ij^2),
 * summed in exactly this order (the UD update accumulates it the same way) */
static real_t ud_trace(const real_t *F, uint32_t n)
{
    uint32_t i, j;
    real_t t = R(0.0);
    for (j = 0; j < n; ++j) {
        real_t cj = R(1.0);
        for (i = 0; i < j; ++i) cj += F[i * n + j] * F[i * n + j];
        t += F[j * n + j] * cj;
    }
    return t;
}

/* the trace exactly as ijc_rls_trace sums it */
static real_t trace_of(const ijc_rls_cfg_t *c, const real_t *F, uint32_t n)
{
    uint32_t i;
    real_t t = R(0.0);
    if (c->fact == IJC_RLS_FACT_UD) return ud_trace(F, n);
    for (i = 0; i < n; ++i) t += F[i * n + i];
    return t;
}

real_t ijc_rls_trace(const ijc_rls_t *r)
{
    if (!r || r->cfg.n < 1u || r->cfg.n > (uint32_t)IJC_RLS_MAX) return R(0.0);
    return r->st.trace;         /* = trace_of(F), kept by every change of F */
}

/* Positive-definiteness certificate (Rump's test): the Cholesky factorization
 * of F - s I, s = 2 (n + 1) eps trace(F), must succeed with every pivot finite
 * and > 0 (eps = machine epsilon of real_t).  Its backward error is below
 * (n + 1) eps trace(F) < s, so success proves lambda_min(F) > 0 for the
 * stored F itself, independently of rounding order (LAPACK agrees).  The
 * price: F is rejected once cond(F) exceeds about 1 / (2 (n + 1) eps)
 * (4e5 in float for n = 11, 2e14 in double), and then reset. */
static bool chol_pd(const real_t *F, uint32_t n, real_t tr)
{
    real_t L[IJC_RLS_MAX * IJC_RLS_MAX];
    real_t sh;
    uint32_t i, j, k;
    /* tr = trace(F) summed in index order; a non-finite or non-positive
     * diagonal entry makes it fail below (as its pivot) */
    if (!ijc_finite(tr)) return false;
    sh = R(2.0) * (real_t)(n + 1u) * IJC_EPS * tr;
    for (j = 0; j < n; ++j) {
        const real_t *Lj = L + j * n;
        real_t d = F[j * n + j] - sh;
        for (k = 0; k < j; ++k) d -= Lj[k] * Lj[k];
        /* every off-diagonal entry of row j entered d: a non-finite one fails here */
        if (!(ijc_finite(d) && d > R(0.0))) return false;
        d = IJC_SQRT(d);
        L[j * n + j] = d;
        for (i = j + 1u; i < n; ++i) {
            real_t *Li = L + i * n;
            real_t v = F[i * n + j];
            for (k = 0; k < j; ++k) v -= Li[k] * Lj[k];
            Li[j] = v / d;
        }
    }
    return true;
}

/* Phase 1 of an update: everything that decides the sample (a priori error,
 * dead zone, gain, new theta), computed from st without changing it.  The
 * record holds what phase 2 needs: kind, eps, theta candidate, g, den. */
uint32_t ijc_rls_prepare(const ijc_rls_t *r, const ijc_rls_state_t *st, const real_t *phi,
                         real_t y, ijc_rls_upd_t *u)
{
    const ijc_rls_cfg_t *c;
    real_t pred = R(0.0), s = R(0.0), eps, den, gain_den, q;
    uint32_t i, j, n;

    if (!u) return IJC_RLS_REJECTED;
    u->flags = IJC_RLS_REJECTED;
    u->eps = R(0.0);
    if (!r || !st || !phi) return u->flags;
    c = &r->cfg;
    n = c->n;
    if (n < 1u || n > (uint32_t)IJC_RLS_MAX) return u->flags;
    /* 1. data and a priori error */
    if (!ijc_finite(y)) return u->flags;
    for (i = 0; i < n; ++i) {
        if (!ijc_finite(phi[i])) return u->flags;
        pred += st->theta[i] * phi[i];
    }
    eps = y - pred;
    if (!ijc_finite(eps)) return u->flags;
    /* 2. dead zone */
    if (IJC_FABS(eps) <= c->dead_zone) {
        u->eps = eps;
        return u->flags = IJC_RLS_DEADZONE;
    }
    if (c->fact == IJC_RLS_FACT_UD) {
        /* f = U^T phi, v = D f, s = f^T D f >= 0, g = U v = F phi (in place, i ascending:
         * g[j > i] still holds v_j) */
        const real_t *F = st->F;
        for (j = 0; j < n; ++j) {
            real_t a = phi[j];
            for (i = 0; i < j; ++i) a += F[i * n + j] * phi[i];
            u->f[j] = a;
            u->g[j] = F[j * n + j] * a;
            s += a * u->g[j];
        }
        for (i = 0; i < n; ++i) {
            real_t a = u->g[i];
            for (j = i + 1u; j < n; ++j) a += F[i * n + j] * u->g[j];
            u->g[i] = a;
            if (!ijc_finite(a)) return u->flags;
        }
    } else {
        /* g = F phi, s = phi^T F phi */
        for (i = 0; i < n; ++i) {
            const real_t *Fi = st->F + i * n;
            real_t a = R(0.0);
            for (j = 0; j < n; ++j) a += Fi[j] * phi[j];
            u->g[i] = a;
            if (!ijc_finite(a)) return u->flags;
        }
        for (i = 0; i < n; ++i) s += phi[i] * u->g[i];
    }
    if (!ijc_finite(s)) return u->flags;
    if (s < R(0.0))              /* round-off on a near-singular F: restart the covariance */
        return u->flags = IJC_RLS_REJECTED | IJC_RLS_NOT_PD | IJC_RLS_COV_RESET;
    den = c->lambda + s;
    gain_den = (c->form == IJC_RLS_EXACT) ? den : R(1.0) + s;
    if (!ijc_finite(den) || !ijc_finite(gain_den)) return u->flags;
    /* parameter update */
    q = eps / gain_den;
    for (i = 0; i < n; ++i) {
        u->th[i] = st->theta[i] + u->g[i] * q;
        if (!ijc_finite(u->th[i])) return u->flags;
    }
    u->den = den;
    u->eps = eps;
    u->flags = IJC_RLS_UPDATED;
    /* 6. projection (theta is final here; the covariance does not depend on it) */
    if (project(c, u->th)) u->flags |= IJC_RLS_PROJECTED;
    return u->flags;
}

/* Phase 2: commit a prepared record to st, in place (the covariance is never
 * copied).  Never produces a non-finite state: a non-finite or non-PD F is
 * replaced by reset_sigma I.  Returns the final flags of the sample. */
/* 3-4 (FULL): symmetric covariance update in place: upper triangle, mirrored;
 * the sum of the new entries is finite only if every entry is (an overflowing
 * sum of finite entries counts as non-finite: conservative).  Then positive
 * definiteness: cheap necessary checks on every update (all entries finite,
 * diagonal > 0); the full certificate (chol_pd) when cond(F) may have doubled
 * since the last one (the product of (lambda + s) / lambda bounds its growth)
 * or every IJC_RLS_PD_PERIOD updates.  *tr: the new trace.  False: not PD. */
static bool full_update(const ijc_rls_cfg_t *c, ijc_rls_state_t *st, const ijc_rls_upd_t *u,
                        real_t il, real_t *tr)
{
    uint32_t i, j, n = c->n;
    real_t acc = R(0.0);
    bool dpos = true, pd;
    for (i = 0; i < n; ++i) {
        real_t gi = u->g[i] / u->den;
        real_t *Fi = st->F + i * n;
        for (j = i; j < n; ++j) {
            real_t v = (Fi[j] - gi * u->g[j]) * il;
            Fi[j] = v;
            st->F[j * n + i] = v;
            acc += v;
        }
        dpos = dpos && Fi[i] > R(0.0);
    }
    *tr = trace_of(c, st->F, n);
    st->pd_growth *= u->den * il;
    ++st->pd_age;
    pd = ijc_finite(acc) && ijc_finite(*tr) && dpos;
    if (pd && (st->pd_growth > pd_growth_max(n) || st->pd_age >= (uint32_t)IJC_RLS_PD_PERIOD)) {
        pd = chol_pd(st->F, n, *tr);
        st->pd_growth = R(1.0);
        st->pd_age = 0u;
    }
    return pd;
}

/* 3-4 (UD): Bierman's rank-one update of F = U D U^T with forgetting (Bierman
 * 1977, ch. V; in the form of Ljung and Soderstrom 1983, sec. 6.2), in place,
 * column by column:  beta_0 = lambda,  v_j = d_j f_j,  beta_j = beta_{j-1} +
 * f_j v_j,  d_j <- d_j beta_{j-1} / (beta_j lambda),  mu_j = -f_j / beta_{j-1},
 * u_ij <- u_ij + k_i mu_j and k_i <- k_i + u_ij v_j (old u_ij) for i < j,
 * k_j = v_j.  Every beta_j >= lambda > 0, so each new d_j is a product and
 * quotient of positive numbers: F stays positive definite by construction
 * unless a d_j underflows to 0 or an entry overflows, which the checks below
 * catch (then reset).  The trace is accumulated as ud_trace sums it. */
static bool ud_update(const ijc_rls_cfg_t *c, ijc_rls_state_t *st, const ijc_rls_upd_t *u,
                      real_t il, real_t *tr)
{
    real_t k[IJC_RLS_MAX];
    real_t *F = st->F;
    real_t beta = c->lambda, rb = il, t = R(0.0);
    uint32_t i, j, n = c->n;
    bool dpos = true;
    for (j = 0; j < n; ++j) {
        real_t fj = u->f[j], dj = F[j * n + j], vj = dj * fj;
        real_t bn = beta + fj * vj;
        real_t r = R(1.0) / bn;
        real_t mu = -fj * rb;
        real_t dn = dj * beta * r * il;
        real_t cj = R(1.0);
        F[j * n + j] = dn;
        for (i = 0; i < j; ++i) {
            real_t uij = F[i * n + j];
            real_t un = uij + k[i] * mu;
            F[i * n + j] = un;
            k[i] += uij * vj;
            cj += un * un;
        }
        k[j] = vj;
        t += dn * cj;
        dpos = dpos && dn > R(0.0);
        beta = bn;
        rb = r;
    }
    *tr = t;
    return dpos && ijc_finite(t);
}

/* F *= f (UD: D *= f, U unchanged) */
IJC_COLD static void scale_cov(const ijc_rls_cfg_t *c, ijc_rls_state_t *st, real_t f)
{
    uint32_t i, n = c->n;
    if (c->fact == IJC_RLS_FACT_UD)
        for (i = 0; i < n; ++i) st->F[i * n + i] *= f;
    else
        for (i = 0; i < n * n; ++i) st->F[i] *= f;
}

/* after a scaling: FULL re-certified; UD positive definite while every d_j > 0 */
IJC_COLD static bool scaled_pd(const ijc_rls_cfg_t *c, const real_t *F, uint32_t n, real_t tr)
{
    uint32_t j;
    if (c->fact != IJC_RLS_FACT_UD) return chol_pd(F, n, tr);
    for (j = 0; j < n; ++j) if (!(F[j * n + j] > R(0.0))) return false;
    return ijc_finite(tr);
}

/* 5. the covariance bound, for trace(F) = tr > trace_max: SCALE shrinks F so
 * that trace(F) <= trace_max holds exactly for the trace as ijc_rls_trace sums
 * it (the scale is shrunk by ulps until it does) and re-certifies it, RESET
 * restarts it.  Returns the new trace. */
IJC_COLD static real_t bound_trace(const ijc_rls_cfg_t *c, ijc_rls_state_t *st, real_t tr)
{
    uint32_t n = c->n;
    int tries;
    if (c->bound == IJC_RLS_BOUND_SCALE) {
        scale_cov(c, st, c->trace_max / tr);
        for (tries = 0; tries < 8 && trace_of(c, st->F, n) > c->trace_max; ++tries)
            scale_cov(c, st, R(1.0) - R(2.0) * IJC_EPS);
        tr = trace_of(c, st->F, n);
        if (tr > c->trace_max || !scaled_pd(c, st->F, n, tr)) {
            cov_reset(st, n, c->reset_sigma);
            tr = st->trace;
        }
        st->pd_growth = R(1.0);   /* certified (or reset) just now */
        st->pd_age = 0u;
    } else {
        cov_reset(st, n, c->reset_sigma);
        tr = st->trace;
    }
    return tr;
}

uint32_t ijc_rls_commit(const ijc_rls_t *r, ijc_rls_state_t *st, const ijc_rls_upd_t *u)
{
    const ijc_rls_cfg_t *c;
    real_t tr, il;
    uint32_t i, n, flags;
    bool pd;
    if (!r || !st || !u) return IJC_RLS_REJECTED;
    c = &r->cfg;
    n = c->n;
    flags = u->flags;
    st->eps = u->eps;
    if (flags & IJC_RLS_DEADZONE) { ++st->n_deadzone; return flags; }
    if (flags & IJC_RLS_REJECTED) {
        if (flags & IJC_RLS_COV_RESET) {
            cov_reset(st, n, c->reset_sigma);
            ++st->n_resets;
        }
        ++st->n_rejected;
        return flags;
    }
    il = R(1.0) / c->lambda;
    pd = (c->fact == IJC_RLS_FACT_UD) ? ud_update(c, st, u, il, &tr) : full_update(c, st, u, il, &tr);
    if (!pd) {
        cov_reset(st, n, c->reset_sigma);
        flags |= IJC_RLS_NOT_PD | IJC_RLS_COV_RESET;
        tr = trace_of(c, st->F, n);
    }
    /* 5. covariance bound (rare: out of line) */
    if (c->bound != IJC_RLS_BOUND_NONE && tr > c->trace_max) {
        tr = bound_trace(c, st, tr);
        flags |= IJC_RLS_COV_RESET;
    }
    st->trace = tr;
    for (i = 0; i < n; ++i) st->theta[i] = u->th[i];
    if (flags & IJC_RLS_PROJECTED) ++st->n_projected;
    ++st->n_updates;
    if (flags & IJC_RLS_COV_RESET) ++st->n_resets;
    return flags;
}

IJC_COLD uint32_t ijc_rls_apply(const ijc_rls_t *r, ijc_rls_state_t *st, const real_t *phi, real_t y)
{
    ijc_rls_upd_t u;
    (void)ijc_rls_prepare(r, st, phi, y, &u);
    if (!r || !st || !phi || r->cfg.n < 1u || r->cfg.n > (uint32_t)IJC_RLS_MAX)
        return IJC_RLS_REJECTED;
    return ijc_rls_commit(r, st, &u);
}

IJC_COLD uint32_t ijc_rls_update(ijc_rls_t *r, const real_t *phi, real_t y, real_t *eps)
{
    uint32_t f;
    if (!r) return IJC_RLS_REJECTED;
    f = ijc_rls_apply(r, &r->st, phi, y);
    if (eps) *eps = r->st.eps;
    return f;
}

