/* ijc_host.c -- host-side batch and analysis calls: loops over the public
 * step functions over a time series (n samples through one block) and the
 * covariance of an RLS estimator as a full matrix.  They hold no control logic
 * of their own; a firmware steps each block once a period and does not link
 * them (the Cortex-M4F report budgets them apart from the core, as
 * host_flash).  The Python binding uses them so that no per-sample Python loop
 * is needed.  (The n-unit batches, ijc_servo_step_batch and the like, one
 * period of every joint, stay with their blocks: a firmware may call them.) */
#include "ijc_internal.h"

/* ---- time series: n samples through one block, one step call each ---- */

IJC_COLD void ijc_sat_run(ijc_sat_t *s, const real_t *x, real_t *y, uint32_t *flags, size_t n)
{
    size_t k;
    if (!s || !x || !y) return;
    for (k = 0; k < n; ++k) y[k] = ijc_sat_step(s, x[k], flags ? &flags[k] : NULL);
}

IJC_COLD void ijc_pi_run(ijc_pi_t *pi, const real_t *e, real_t *u, uint32_t *flags, size_t n)
{
    size_t k;
    if (!pi || !e || !u) return;
    for (k = 0; k < n; ++k) u[k] = ijc_pi_step(pi, e[k], flags ? &flags[k] : NULL);
}

IJC_COLD size_t ijc_svf_run(ijc_svf_t *f, const real_t *w, real_t *y, size_t n)
{
    size_t k, bad = 0;
    if (!f || !w || !y) return 0;
    for (k = 0; k < n; ++k)
        if (!ijc_svf_step(f, w[k], &y[3 * k])) ++bad;
    return bad;
}

/* ---- analysis: the covariance F = U D U^T of a U-D estimator as a full matrix ---- */
IJC_COLD void ijc_rls_covariance(const ijc_rls_t *r, real_t *F)
{
    uint32_t i, j, k, n;
    const real_t *S;
    if (!r || !F) return;
    n = r->cfg.n;
    if (n < 1u || n > (uint32_t)IJC_RLS_MAX) return;
    S = r->st.F;
    if (r->cfg.fact != IJC_RLS_FACT_UD) {
        for (i = 0; i < n * n; ++i) F[i] = S[i];
        return;
    }
    /* F_ik = sum_{j >= max(i, k)} u_ij d_j u_kj, u_jj = 1 */
    for (i = 0; i < n; ++i)
        for (k = i; k < n; ++k) {
            real_t a = S[k * n + k] * (i == k ? R(1.0) : S[i * n + k]);
            for (j = k + 1u; j < n; ++j) a += S[i * n + j] * S[j * n + j] * S[k * n + j];
            F[i * n + k] = a;
            F[k * n + i] = a;
        }
}

IJC_COLD size_t ijc_rls_run(ijc_rls_t *r, const real_t *phi, const real_t *y, size_t m,
                   real_t *eps, uint32_t *flags, real_t *theta_hist)
{
    size_t k, rej = 0;
    uint32_t n, i;
    if (!r || !phi || !y) return 0;
    n = r->cfg.n;
    for (k = 0; k < m; ++k) {
        uint32_t f = ijc_rls_apply(r, &r->st, phi + k * n, y[k]);
        if (f & IJC_RLS_REJECTED) ++rej;
        if (eps) eps[k] = r->st.eps;
        if (flags) flags[k] = f;
        if (theta_hist)
            for (i = 0; i < n; ++i) theta_hist[k * n + i] = r->st.theta[i];
    }
    return rej;
}
