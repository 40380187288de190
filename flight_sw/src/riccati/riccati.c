// Newton–Kleinman CARE solver on a half-vectorised Lyapunov operator (see gnc/riccati.h).
#include "gnc/riccati.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "gnc/arena.h"
#include "gnc/gnc_assert.h"
#include "gnc/mat.h"

#define RICCATI_MAGIC 0x52494343UL  // "RICC": marks an initialised solver
#define LINE_SEARCH_BISECTIONS 100U
#define LINE_SEARCH_T_MIN 0.1

// ---------------------------------------------------------------------------------------------
// Configuration and indexing

riccati_config_t riccati_config_default(size_t n, size_t m)
{
    riccati_config_t c;
    c.n = n;
    c.m = m;
    c.backend = RICCATI_BACKEND_KLU;
    c.max_iter = 40U;
    c.tol = 1e-12;
    c.rgrowth_min = 1e-10;
    c.factor_reuse = true;
    c.reuse_ratio = 0.1;
    c.cold_fallback = true;
    return c;
}

const char *riccati_status_name(riccati_status_t status)
{
    switch (status) {
    case RICCATI_NOT_RUN: return "not_run";
    case RICCATI_CONVERGED: return "converged";
    case RICCATI_NOT_CONVERGED: return "not_converged";
    case RICCATI_NO_STABILISING_START: return "no_stabilising_start";
    case RICCATI_SINGULAR: return "singular";
    case RICCATI_INVALID_INPUT: return "invalid_input";
    default: return "unknown";
    }
}

// Index of unknown N_ab (symmetric) in the half-vectorised vector: rows of the upper triangle.
static size_t hidx(size_t a, size_t b, size_t n)
{
    const size_t i = (a <= b) ? a : b;
    const size_t j = (a <= b) ? b : a;
    return ((i * ((2U * n) - i + 1U)) / 2U) + (j - i);
}

static bool config_ok(const riccati_config_t *c)
{
    return (c->n >= 1U) && (c->n <= RICCATI_N_MAX) && (c->m >= 1U) && (c->m <= RICCATI_M_MAX) &&
           ((c->backend == RICCATI_BACKEND_KLU) || (c->backend == RICCATI_BACKEND_DENSE)) && (c->max_iter >= 1U) &&
           (c->tol > 0.0) && (c->tol < 1.0) && (c->rgrowth_min >= 0.0) && (c->rgrowth_min < 1.0) &&
           (c->reuse_ratio > 0.0) && (c->reuse_ratio < 1.0);
}

// ---------------------------------------------------------------------------------------------
// Operator pattern: Acl' N + N Acl, equation (i, j), i <= j:
//   sum_k Acl[k][i] N[k][j] + sum_k Acl[k][j] N[i][k].
// Contributions are enumerated in one fixed order, used twice (mark, then locate).

static void build_acl_pattern(riccati_solver_t *s)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    for (size_t i = 0U; i < n; i++) {
        bool row_has_b = false;
        for (size_t j = 0U; j < m; j++) {
            row_has_b = row_has_b || (s->pat_b[i * m + j] != 0U);
        }
        for (size_t j = 0U; j < n; j++) {
            const bool on = (s->pat_a[i * n + j] != 0U) || row_has_b || (i == j);
            s->pat_acl[i * n + j] = on ? 1U : 0U;
        }
    }
}

// pass 0: mark (row, col) in the nh x nh scratch; pass 1: record each contribution's position.
static void enumerate_contributions(riccati_solver_t *s, int pass)
{
    const size_t n = s->cfg.n;
    const size_t nh = s->nh;
    size_t c = 0U;
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = i; j < n; j++) {
            const size_t e = hidx(i, j, n);
            for (size_t term = 0U; term < 2U; term++) {
                const size_t fixed = (term == 0U) ? i : j;  // column of Acl read
                for (size_t k = 0U; k < n; k++) {
                    if (s->pat_acl[k * n + fixed] == 0U) {
                        continue;
                    }
                    const size_t col = (term == 0U) ? hidx(k, j, n) : hidx(i, k, n);
                    GNC_ASSERT(c < RICCATI_NNZ_MAX);
                    if (pass == 0) {
                        s->dense[e * nh + col] = 1.0;
                    } else {
                        s->contrib_pos[c] = (int32_t)s->dense[e * nh + col];
                        s->contrib_src[c] = (uint16_t)(k * n + fixed);
                    }
                    c++;
                }
            }
        }
    }
    s->ncontrib = c;
}

static void build_operator_pattern(riccati_solver_t *s)
{
    const size_t nh = s->nh;
    mat_zero(s->dense, nh, nh);
    enumerate_contributions(s, 0);
    // Compressed columns; the scratch then maps (row, col) -> position in ax.
    int32_t nnz = 0;
    for (size_t col = 0U; col < nh; col++) {
        s->ap[col] = (int)nnz;
        for (size_t e = 0U; e < nh; e++) {
            if (s->dense[e * nh + col] != 0.0) {
                s->ai[nnz] = (int)e;
                s->dense[e * nh + col] = (double)nnz;
                nnz++;
            } else {
                s->dense[e * nh + col] = -1.0;
            }
        }
    }
    s->ap[nh] = (int)nnz;
    s->nnz = nnz;
    enumerate_contributions(s, 1);
}

// ---------------------------------------------------------------------------------------------
// Backends: factor the operator of `mop` (L(N) = mop' N + N mop), solve L(N) = C.

typedef enum { FACTOR_OK = 0, FACTOR_SINGULAR = 1, FACTOR_KLU_ERROR = 2 } factor_result_t;

static void assemble_klu(riccati_solver_t *s, const double *mop)
{
    for (int32_t p = 0; p < s->nnz; p++) {
        s->ax[p] = 0.0;  // structural zeros stay explicit
    }
    for (size_t c = 0U; c < s->ncontrib; c++) {
        s->ax[s->contrib_pos[c]] += mop[s->contrib_src[c]];
    }
}

static factor_result_t klu_full_factor(riccati_solver_t *s)
{
    if (s->numeric != NULL) {
        (void)klu_free_numeric(&s->numeric, &s->common);
    }
    s->numeric = klu_factor(s->ap, s->ai, s->ax, s->symbolic, &s->common);
    if ((s->numeric == NULL) || (s->common.status < KLU_OK)) {
        s->counters.klu_errors++;
        return FACTOR_KLU_ERROR;
    }
    return (s->common.status == KLU_SINGULAR) ? FACTOR_SINGULAR : FACTOR_OK;
}

static factor_result_t factor_klu(riccati_solver_t *s, const double *mop, riccati_result_t *r)
{
    assemble_klu(s, mop);
    bool need_full = (s->numeric == NULL);
    if (!need_full) {
        const int ok = klu_refactor(s->ap, s->ai, s->ax, s->symbolic, s->numeric, &s->common);
        need_full = (ok == 0) || (s->common.status != KLU_OK);
        if (!need_full) {
            const int okg = klu_rgrowth(s->ap, s->ai, s->ax, s->symbolic, s->numeric, &s->common);
            need_full = (okg == 0) || !(s->common.rgrowth >= s->cfg.rgrowth_min);
        }
    }
    if (!need_full) {
        return FACTOR_OK;
    }
    // Pivot order no longer fits the values (or a zero pivot): pivot afresh, from the arena.
    r->full_factors++;
    s->counters.full_factors++;
    factor_result_t fr = klu_full_factor(s);
    if (fr == FACTOR_OK) {
        const int okg = klu_rgrowth(s->ap, s->ai, s->ax, s->symbolic, s->numeric, &s->common);
        if ((okg == 0) || !(s->common.rgrowth > 0.0) || !isfinite(s->common.rgrowth)) {
            fr = FACTOR_SINGULAR;
        }
    }
    return fr;
}

// Dense operator with every coefficient (no pattern), for the dense backend and the start.
static bool factor_dense(riccati_solver_t *s, const double *mop)
{
    const size_t n = s->cfg.n;
    const size_t nh = s->nh;
    mat_zero(s->dense, nh, nh);
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = i; j < n; j++) {
            double *row = &s->dense[hidx(i, j, n) * nh];
            for (size_t k = 0U; k < n; k++) {
                row[hidx(k, j, n)] += mop[k * n + i];
                row[hidx(i, k, n)] += mop[k * n + j];
            }
        }
    }
    return mat_lu_factor(s->dense, s->dpiv, nh);
}

// Factor with the configured backend; the factor becomes reusable on success.
static factor_result_t backend_factor(riccati_solver_t *s, const double *mop, riccati_result_t *r)
{
    r->refactors++;
    factor_result_t fr;
    if (s->cfg.backend == RICCATI_BACKEND_KLU) {
        fr = factor_klu(s, mop, r);
    } else {
        fr = factor_dense(s, mop) ? FACTOR_OK : FACTOR_SINGULAR;
    }
    s->factor_valid = (fr == FACTOR_OK);
    return fr;
}

// out = L^-1(c) for symmetric c, with the backend's current factor (or the dense one).
static bool operator_solve(riccati_solver_t *s, bool use_dense, const double *c, double *out)
{
    const size_t n = s->cfg.n;
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = i; j < n; j++) {
            s->rhs[hidx(i, j, n)] = c[i * n + j];
        }
    }
    if (use_dense) {
        mat_lu_solve(s->dense, s->dpiv, s->rhs, s->nh);
    } else {
        const int ok = klu_solve(s->symbolic, s->numeric, (int)s->nh, 1, s->rhs, &s->common);
        if (ok == 0) {
            s->counters.klu_errors++;
            return false;
        }
    }
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = i; j < n; j++) {
            const double v = s->rhs[hidx(i, j, n)];
            out[i * n + j] = v;
            out[j * n + i] = v;
        }
    }
    return mat_all_finite(out, n * n);
}

static bool backend_solve(riccati_solver_t *s, const double *c, double *out)
{
    return operator_solve(s, s->cfg.backend == RICCATI_BACKEND_DENSE, c, out);
}

// Dense Lyapunov solve mop' P + P mop = c (start construction only). Invalidates a dense factor.
static bool dense_lyapunov(riccati_solver_t *s, const double *mop, const double *c, double *out)
{
    if (s->cfg.backend == RICCATI_BACKEND_DENSE) {
        s->factor_valid = false;
    }
    return factor_dense(s, mop) && operator_solve(s, true, c, out);
}

// ---------------------------------------------------------------------------------------------
// Init

void riccati_release(riccati_solver_t *s)
{
    GNC_ASSERT(s != NULL);
    if (s->magic == RICCATI_MAGIC) {
        if (s->numeric != NULL) {
            (void)klu_free_numeric(&s->numeric, &s->common);
        }
        if (s->symbolic != NULL) {
            (void)klu_free_symbolic(&s->symbolic, &s->common);
        }
    }
    s->numeric = NULL;
    s->symbolic = NULL;
    s->magic = 0U;
}

static riccati_init_result_t init_klu(riccati_solver_t *s)
{
    if (arena_installed() == NULL) {
        return RICCATI_INIT_NO_ARENA;
    }
    (void)klu_defaults(&s->common);
    s->common.scale = 2;             // fixed for life: klu_refactor allocates only if scaling changes
    s->common.halt_if_singular = 0;  // keep the Numeric object on a zero pivot; we check status
    s->symbolic = klu_analyze((int)s->nh, s->ap, s->ai, &s->common);
    if (s->symbolic == NULL) {
        return RICCATI_INIT_KLU;
    }
    // First factor on representative values: a Hurwitz, diagonally dominant Acl on the pattern.
    const size_t n = s->cfg.n;
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = 0U; j < n; j++) {
            s->acl[i * n + j] = (i == j) ? -1.0 : ((s->pat_acl[i * n + j] != 0U) ? (0.25 / (double)n) : 0.0);
        }
    }
    assemble_klu(s, s->acl);
    return (klu_full_factor(s) == FACTOR_OK) ? RICCATI_INIT_OK : RICCATI_INIT_KLU;
}

riccati_init_result_t riccati_init(riccati_solver_t *s, const riccati_config_t *cfg, const uint8_t *pattern_a,
                                   const uint8_t *pattern_b)
{
    if (s == NULL) {
        return RICCATI_INIT_BAD_CONFIG;
    }
    riccati_release(s);  // a failed init leaves the solver unusable, never half-configured
    if ((cfg == NULL) || !config_ok(cfg)) {
        return RICCATI_INIT_BAD_CONFIG;
    }
    (void)memset(s, 0, sizeof(*s));
    s->cfg = *cfg;
    if (s->cfg.max_iter > RICCATI_ITER_MAX) {
        s->cfg.max_iter = RICCATI_ITER_MAX;
    }
    const size_t n = cfg->n;
    const size_t m = cfg->m;
    s->nh = (n * (n + 1U)) / 2U;
    for (size_t i = 0U; i < n * n; i++) {
        s->pat_a[i] = ((pattern_a == NULL) || (pattern_a[i] != 0U)) ? 1U : 0U;
    }
    for (size_t i = 0U; i < n * m; i++) {
        s->pat_b[i] = ((pattern_b == NULL) || (pattern_b[i] != 0U)) ? 1U : 0U;
    }
    build_acl_pattern(s);
    build_operator_pattern(s);
    s->magic = RICCATI_MAGIC;
    riccati_init_result_t res = RICCATI_INIT_OK;
    if (cfg->backend == RICCATI_BACKEND_KLU) {
        res = init_klu(s);
        if (res != RICCATI_INIT_OK) {
            riccati_release(s);
        }
    }
    s->factor_valid = false;  // the init factor is not of any real problem: never reuse it
    return res;
}

riccati_counters_t riccati_counters(const riccati_solver_t *s)
{
    GNC_ASSERT(s != NULL);
    return s->counters;
}

// ---------------------------------------------------------------------------------------------
// Input checks and G = B R^-1 B'

static bool within_pattern(const double *v, const uint8_t *pat, size_t count)
{
    bool ok = true;
    for (size_t i = 0U; i < count; i++) {
        ok = ok && ((pat[i] != 0U) || (v[i] == 0.0));
    }
    return ok;
}

static bool symmetric_enough(const double *v, size_t n)
{
    const double scale = mat_norm_fro(v, n, n);
    return mat_max_asymmetry(v, n) <= (1e-10 * scale);
}

static bool inputs_ok(const riccati_solver_t *s, const double *a, const double *b, const double *q, const double *r,
                      const double *x0)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    if ((a == NULL) || (b == NULL) || (q == NULL) || (r == NULL)) {
        return false;
    }
    bool ok = mat_all_finite(a, n * n) && mat_all_finite(b, n * m) && mat_all_finite(q, n * n) &&
              mat_all_finite(r, m * m) && ((x0 == NULL) || mat_all_finite(x0, n * n));
    ok = ok && within_pattern(a, s->pat_a, n * n) && within_pattern(b, s->pat_b, n * m);
    ok = ok && symmetric_enough(q, n) && symmetric_enough(r, m) && ((x0 == NULL) || symmetric_enough(x0, n));
    return ok;
}

// G = (B L^-T)(B L^-T)' with R = L L'; computed as a Gram matrix, so exactly symmetric.
static bool form_g(riccati_solver_t *s, const double *b, const double *r)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    mat_copy(s->rchol, r, m, m);
    if (!mat_chol_factor(s->rchol, m)) {
        return false;
    }
    for (size_t i = 0U; i < n; i++) {
        mat_copy(&s->bw[i * m], &b[i * m], 1U, m);
        mat_chol_forward(s->rchol, &s->bw[i * m], m);
    }
    mat_mul_a_bt(s->g, s->bw, s->bw, n, m, n);
    return mat_all_finite(s->g, n * n);
}

// ---------------------------------------------------------------------------------------------
// Residual, line search

typedef struct {
    double norm;   // ||Res||_F
    double scale;  // ||Q||_F + 2 ||A'X||_F + ||XGX||_F
} resid_t;

static double relative(resid_t r) { return r.norm / ((r.scale > 0.0) ? r.scale : 1.0); }

// res = A'X + XA - XGX + Q, gx = GX. With G = W W' (W = B L^-T, n x m, as sparse as B):
// Y = W'X, GX = W Y, XGX = Y'Y: O(n^2 m) instead of O(n^3), and XGX exactly symmetric.
static resid_t residual(riccati_solver_t *s, const double *a, const double *x, double *gx, double *res)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    mat_mul_at_b(s->y, s->bw, x, n, m, n);
    mat_mul(gx, s->bw, s->y, n, m, n);
    mat_mul_at_b(s->t1, a, x, n, n, n);
    mat_mul_at_b(s->t2, s->y, s->y, m, n, n);
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = 0U; j < n; j++) {
            res[i * n + j] = s->t1[i * n + j] + s->t1[j * n + i] + s->qs[i * n + j] - s->t2[i * n + j];
        }
    }
    mat_symmetrize(res, n);
    resid_t out;
    out.norm = mat_norm_fro(res, n, n);
    out.scale = s->q_norm + (2.0 * mat_norm_fro(s->t1, n, n)) + mat_norm_fro(s->t2, n, n);
    return out;
}

// f(t) = ||(1-t) R - t^2 V||^2 = al (1-t)^2 - 2 be (1-t) t^2 + ga t^4.
static double ls_f(double al, double be, double ga, double t)
{
    const double u = 1.0 - t;
    return (al * u * u) - (2.0 * be * u * t * t) + (ga * t * t * t * t);
}

static double ls_df(double al, double be, double ga, double t)
{
    return (4.0 * ga * t * t * t) + (6.0 * be * t * t) + (((2.0 * al) - (4.0 * be)) * t) - (2.0 * al);
}

// Exact line search (Benner & Byers 1998): global minimiser of the quartic on [0, 2].
// The cubic f' is split at the roots of f'' into monotone pieces; each sign change is bisected.
static double line_search(double al, double be, double ga)
{
    double brk[4] = {0.0, 2.0, 2.0, 2.0};
    size_t nb = 1U;
    const double qa = 12.0 * ga;
    const double qb = 12.0 * be;
    const double qc = (2.0 * al) - (4.0 * be);
    if (qa > 0.0) {
        const double disc = (qb * qb) - (4.0 * qa * qc);
        if (disc >= 0.0) {
            const double sq = sqrt(disc);
            const double r1 = (-qb - sq) / (2.0 * qa);
            const double r2 = (-qb + sq) / (2.0 * qa);
            if ((r1 > 0.0) && (r1 < 2.0)) {
                brk[nb++] = r1;
            }
            if ((r2 > 0.0) && (r2 < 2.0) && (r2 > brk[nb - 1U])) {
                brk[nb++] = r2;
            }
        }
    } else if (qb != 0.0) {
        const double r1 = -qc / qb;
        if ((r1 > 0.0) && (r1 < 2.0)) {
            brk[nb++] = r1;
        }
    } else {
        // f'' constant: f' monotone, no interior breakpoint.
    }
    brk[nb++] = 2.0;
    double best_t = 2.0;
    double best_f = ls_f(al, be, ga, 2.0);
    for (size_t p = 0U; (p + 1U) < nb; p++) {
        double lo = brk[p];
        double hi = brk[p + 1U];
        const double flo = ls_df(al, be, ga, lo);
        const double fhi = ls_df(al, be, ga, hi);
        if (!((flo < 0.0) && (fhi >= 0.0))) {
            continue;  // only a minus-to-plus change of f' is a minimum
        }
        for (size_t it = 0U; it < LINE_SEARCH_BISECTIONS; it++) {
            const double mid = 0.5 * (lo + hi);
            if (ls_df(al, be, ga, mid) < 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        const double t = 0.5 * (lo + hi);
        const double ft = ls_f(al, be, ga, t);
        if (ft < best_f) {
            best_f = ft;
            best_t = t;
        }
    }
    return best_t;
}

// ---------------------------------------------------------------------------------------------
// Newton iteration from s->x[*cur]

// Reuse of the last factor is tried only from a warm start and stops for the rest of the solve
// at the first reused step that does not cut the residual enough.
static riccati_status_t newton(riccati_solver_t *s, const double *a, bool warm, size_t *cur, riccati_result_t *r)
{
    const size_t n = s->cfg.n;
    size_t c = *cur;
    resid_t rc = residual(s, a, s->x[c], s->gx[c], s->res[c]);
    bool force_fresh = !warm || !s->cfg.factor_reuse;
    riccati_status_t st = RICCATI_NOT_CONVERGED;
    for (uint32_t it = 0U; it < s->cfg.max_iter; it++) {
        r->residual = relative(rc);
        if (!isfinite(r->residual)) {
            break;  // diverged
        }
        if (r->residual <= s->cfg.tol) {
            st = RICCATI_CONVERGED;
            break;
        }
        const bool fresh = force_fresh || !s->factor_valid;
        if (fresh) {
            mat_sub(s->acl, a, s->gx[c], n, n);
            if (backend_factor(s, s->acl, r) != FACTOR_OK) {
                st = RICCATI_SINGULAR;
                break;
            }
        }
        mat_scale(s->res[c], -1.0, n, n);
        const bool solved = backend_solve(s, s->res[c], s->step);
        mat_scale(s->res[c], -1.0, n, n);
        r->iterations++;
        if (!solved) {
            st = RICCATI_SINGULAR;
            break;
        }
        const size_t o = 1U - c;
        double t = 1.0;
        if (fresh) {
            // Residual along the step: (1-t) Res - t^2 V with V = N G N.
            mat_mul_at_b(s->y, s->bw, s->step, n, s->cfg.m, n);
            mat_mul_at_b(s->t2, s->y, s->y, s->cfg.m, n, n);  // N G N = (W'N)'(W'N)
            const double al = mat_dot(s->res[c], s->res[c], n * n);
            const double be = mat_dot(s->res[c], s->t2, n * n);
            const double ga = mat_dot(s->t2, s->t2, n * n);
            t = (ga > al) ? line_search(al, be, ga) : 1.0;
            // A tiny step means the residual is a poor merit function here (far from X*, e.g.
            // after an aggressive start); the full Kleinman step still decreases X monotonically.
            t = (t < LINE_SEARCH_T_MIN) ? 1.0 : t;
        }
        mat_copy(s->x[o], s->x[c], n, n);
        mat_axpy(s->x[o], t, s->step, n * n);
        mat_symmetrize(s->x[o], n);
        const resid_t ro = residual(s, a, s->x[o], s->gx[o], s->res[o]);
        if (!fresh && !(ro.norm <= (s->cfg.reuse_ratio * rc.norm))) {
            force_fresh = true;  // the old factor no longer fits: discard, take a true Newton step
            continue;
        }
        r->reused_steps += fresh ? 0U : 1U;
        const bool tiny_step =
            fresh && ((t * mat_norm_fro(s->step, n, n)) <= (10.0 * (double)n * DBL_EPSILON * mat_norm_fro(s->x[o], n, n)));
        c = o;
        rc = ro;
        r->residual = relative(rc);
        if (tiny_step && (r->residual <= sqrt(DBL_EPSILON))) {
            st = RICCATI_CONVERGED;  // at working precision: further steps cannot improve X
            break;
        }
        if (r->residual <= s->cfg.tol) {
            st = RICCATI_CONVERGED;
            break;
        }
    }
    *cur = c;
    return st;
}

// Acl = A - G X Hurwitz? X > 0 and Q + XGX > 0 suffice (Lyapunov); else solve Acl'P + P Acl = -I.
static bool stabilising(riccati_solver_t *s, const double *a, size_t c, riccati_result_t *r)
{
    const size_t n = s->cfg.n;
    mat_copy(s->t1, s->x[c], n, n);
    const bool x_pd = mat_chol_factor(s->t1, n);
    mat_mul_at_b(s->y, s->bw, s->x[c], n, s->cfg.m, n);
    mat_mul_at_b(s->t2, s->y, s->y, s->cfg.m, n, n);  // XGX
    mat_add(s->t2, s->t2, s->qs, n, n);
    mat_symmetrize(s->t2, n);
    if (x_pd && mat_chol_factor(s->t2, n)) {
        return true;
    }
    mat_sub(s->acl, a, s->gx[c], n, n);
    if (backend_factor(s, s->acl, r) != FACTOR_OK) {
        return false;
    }
    mat_identity(s->t1, n);
    mat_scale(s->t1, -1.0, n, n);
    if (!backend_solve(s, s->t1, s->t2)) {
        return false;
    }
    return mat_chol_factor(s->t2, n);
}

// ---------------------------------------------------------------------------------------------
// Stabilising start (Bass), then the first Kleinman iterate X1 into s->x[0].

// beta must exceed -min Re(lambda(A)) so that A + beta I is anti-stable; the closed-loop poles of
// Bass's gain then sit at real part -beta. Z (hence K0 and the first iterate) grows very fast
// with beta (about 10x per unit for a random 14-state case), so beta is kept as small as the
// bound Re(lambda(A)) >= lambda_min((A + A')/2) allows: sigma = -lambda_min is found by
// bisection on the positive definiteness of (A + A')/2 + sigma I (Cholesky), then a margin of
// 0.1 sqrt(||G|| ||Q||) (the LQR bandwidth scale) keeps the operator away from singular.
#define SHIFT_BISECTIONS 60U
static double bass_shift(riccati_solver_t *s, const double *a)
{
    const size_t n = s->cfg.n;
    double hi = 0.0;  // Gershgorin: S + hi I is positive definite
    for (size_t i = 0U; i < n; i++) {
        double rad = 0.0;
        for (size_t j = 0U; j < n; j++) {
            rad += (j == i) ? 0.0 : fabs(0.5 * (a[i * n + j] + a[j * n + i]));
        }
        const double sh = rad - a[i * n + i];
        hi = (sh > hi) ? sh : hi;
    }
    double lo = 0.0;
    for (uint32_t it = 0U; (it < SHIFT_BISECTIONS) && (hi > 0.0); it++) {
        const double mid = 0.5 * (lo + hi);
        for (size_t i = 0U; i < n; i++) {
            for (size_t j = 0U; j < n; j++) {
                s->t2[i * n + j] = (0.5 * (a[i * n + j] + a[j * n + i])) + ((i == j) ? mid : 0.0);
            }
        }
        if (mat_chol_factor(s->t2, n)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    const double bw = sqrt(mat_norm_fro(s->g, n, n) * mat_norm_fro(s->qs, n, n));
    const double margin = (0.1 * bw) + (1e-6 * (1.0 + mat_norm_inf(a, n, n)));
    return (1.01 * hi) + margin;
}

static riccati_status_t cold_start(riccati_solver_t *s, const double *a, const double *b, const double *r,
                                   riccati_result_t *res)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    double *z = s->x[1];
    double *kk = s->res[1];  // K0, m x n
    const double beta = bass_shift(s, a);
    mat_transpose(s->acl, a, n, n);
    for (size_t i = 0U; i < n; i++) {
        s->acl[i * n + i] += beta;  // mop = (A + beta I)': mop' Z + Z mop = (A+bI) Z + Z (A+bI)'
    }
    mat_mul_a_bt(s->t1, b, b, n, m, n);
    mat_scale(s->t1, 2.0, n, n);
    bool have_k = false;
    if (dense_lyapunov(s, s->acl, s->t1, z)) {
        mat_copy(s->t2, z, n, n);
        if (mat_chol_factor(s->t2, n)) {
            // K0 = B' Z^-1: column j of Z^-1 B is row j of K0.
            for (size_t j = 0U; j < m; j++) {
                for (size_t i = 0U; i < n; i++) {
                    s->rhs[i] = b[i * m + j];
                }
                mat_chol_solve(s->t2, s->rhs, n);
                mat_copy(&kk[j * n], s->rhs, 1U, n);
            }
            have_k = mat_all_finite(kk, m * n);
        }
    }
    if (!have_k) {
        // Not controllable: K0 = 0 only if A is Hurwitz (A'P + PA = -I with P > 0).
        mat_identity(s->t1, n);
        mat_scale(s->t1, -1.0, n, n);
        const bool hurwitz = dense_lyapunov(s, a, s->t1, s->t2) && mat_chol_factor(s->t2, n);
        if (!hurwitz) {
            return RICCATI_NO_STABILISING_START;
        }
        mat_zero(kk, m, n);
    }
    // X1: (A - B K0)' X + X (A - B K0) = -(Q + K0' R K0).
    mat_mul(s->t1, b, kk, n, m, n);
    mat_sub(s->acl, a, s->t1, n, n);
    mat_mul(s->t2, r, kk, m, m, n);           // R K0 (m x n)
    mat_mul_at_b(s->t1, kk, s->t2, m, n, n);  // K0' R K0
    mat_add(s->t1, s->t1, s->qs, n, n);
    mat_symmetrize(s->t1, n);
    mat_scale(s->t1, -1.0, n, n);
    if (backend_factor(s, s->acl, res) != FACTOR_OK) {
        return RICCATI_SINGULAR;
    }
    res->iterations++;
    if (!backend_solve(s, s->t1, s->x[0])) {
        return RICCATI_SINGULAR;
    }
    return RICCATI_CONVERGED;  // meaning: a start exists
}

// ---------------------------------------------------------------------------------------------
// Solve

static void count_outcome(riccati_solver_t *s, riccati_status_t st)
{
    s->counters.solves++;
    s->counters.invalid_inputs += (st == RICCATI_INVALID_INPUT) ? 1U : 0U;
    s->counters.no_start += (st == RICCATI_NO_STABILISING_START) ? 1U : 0U;
    s->counters.not_converged += (st == RICCATI_NOT_CONVERGED) ? 1U : 0U;
    s->counters.singular += (st == RICCATI_SINGULAR) ? 1U : 0U;
}

// Converged and usable: finite, stabilising; a converged but non-stabilising X is NOT_CONVERGED.
static riccati_status_t check_result(riccati_solver_t *s, const double *a, riccati_status_t st, size_t c,
                                     riccati_result_t *r)
{
    if (st != RICCATI_CONVERGED) {
        return st;
    }
    const size_t n = s->cfg.n;
    const bool ok = mat_all_finite(s->x[c], n * n) && stabilising(s, a, c, r);
    return ok ? RICCATI_CONVERGED : RICCATI_NOT_CONVERGED;
}

// K = R^-1 B' X (m x n); false if not finite.
static bool form_gain(riccati_solver_t *s, const double *b, size_t c, double *k)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    mat_mul_at_b(s->t1, b, s->x[c], n, m, n);
    for (size_t j = 0U; j < n; j++) {
        for (size_t i = 0U; i < m; i++) {
            s->rhs[i] = s->t1[i * n + j];
        }
        mat_chol_solve(s->rchol, s->rhs, m);
        for (size_t i = 0U; i < m; i++) {
            s->t2[i * n + j] = s->rhs[i];
        }
    }
    if (!mat_all_finite(s->t2, m * n)) {
        return false;
    }
    if (k != NULL) {
        mat_copy(k, s->t2, m, n);
    }
    return true;
}

riccati_status_t riccati_solve(riccati_solver_t *s, const double *a, const double *b, const double *q,
                               const double *r, const double *x0, double *x, double *k,
                               riccati_result_t *result)
{
    riccati_result_t local = {0};  // zeroed again below through res; initialised here for the analysers
    riccati_result_t *res = (result != NULL) ? result : &local;
    (void)memset(res, 0, sizeof(*res));
    res->status = RICCATI_NOT_RUN;
    res->residual = NAN;
    if ((s == NULL) || (s->magic != RICCATI_MAGIC) || (x == NULL)) {
        res->status = RICCATI_INVALID_INPUT;
        return res->status;
    }
    const size_t n = s->cfg.n;
    if (!inputs_ok(s, a, b, q, r, x0) || !form_g(s, b, r)) {
        res->status = RICCATI_INVALID_INPUT;
        count_outcome(s, res->status);
        return res->status;
    }
    mat_copy(s->qs, q, n, n);
    mat_symmetrize(s->qs, n);
    s->q_norm = mat_norm_fro(s->qs, n, n);
    size_t c = 0U;
    riccati_status_t st = RICCATI_NOT_RUN;
    if (x0 != NULL) {
        mat_copy(s->x[0], x0, n, n);
        mat_symmetrize(s->x[0], n);
        st = check_result(s, a, newton(s, a, true, &c, res), c, res);
        res->warm = (st == RICCATI_CONVERGED);
        if (st != RICCATI_CONVERGED) {
            s->counters.warm_failures++;
        }
    }
    if ((st != RICCATI_CONVERGED) && ((x0 == NULL) || s->cfg.cold_fallback)) {
        res->cold_retry = (x0 != NULL);
        c = 0U;
        st = cold_start(s, a, b, r, res);
        if (st == RICCATI_CONVERGED) {
            st = check_result(s, a, newton(s, a, false, &c, res), c, res);
        }
    }
    if ((st == RICCATI_CONVERGED) && !form_gain(s, b, c, k)) {
        st = RICCATI_NOT_CONVERGED;
    }
    if (st == RICCATI_CONVERGED) {
        mat_copy(x, s->x[c], n, n);
    }
    res->status = st;
    count_outcome(s, st);
    return st;
}
