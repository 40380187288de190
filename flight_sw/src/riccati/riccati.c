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

gnc_riccati_config_t gnc_riccati_config_default(size_t n, size_t m)
{
    gnc_riccati_config_t c;
    c.n = n;
    c.m = m;
    c.backend = GNC_RICCATI_BACKEND_KLU;
    c.max_iter = 40U;
    c.tol = 1e-12;
    c.rgrowth_min = 1e-10;
    c.factor_reuse = true;
    c.reuse_ratio = 0.1;
    c.cold_fallback = true;
    return c;
}

const char *gnc_riccati_status_name(gnc_riccati_status_t status)
{
    switch (status) {
    case GNC_RICCATI_NOT_RUN: return "not_run";
    case GNC_RICCATI_CONVERGED: return "converged";
    case GNC_RICCATI_NOT_CONVERGED: return "not_converged";
    case GNC_RICCATI_NO_STABILISING_START: return "not_stabilisable";
    case GNC_RICCATI_SINGULAR: return "singular";
    case GNC_RICCATI_INVALID_INPUT: return "invalid_input";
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

static bool config_ok(const gnc_riccati_config_t *c)
{
    return (c->n >= 1U) && (c->n <= GNC_RICCATI_N_MAX) && (c->m >= 1U) && (c->m <= GNC_RICCATI_M_MAX) &&
           ((c->backend == GNC_RICCATI_BACKEND_KLU) || (c->backend == GNC_RICCATI_BACKEND_DENSE)) && (c->max_iter >= 1U) &&
           (c->tol > 0.0) && (c->tol < 1.0) && (c->rgrowth_min >= 0.0) && (c->rgrowth_min < 1.0) &&
           (c->reuse_ratio > 0.0) && (c->reuse_ratio < 1.0);
}

// ---------------------------------------------------------------------------------------------
// Operator pattern: Acl' N + N Acl, equation (i, j), i <= j:
//   sum_k Acl[k][i] N[k][j] + sum_k Acl[k][j] N[i][k].
// Contributions are enumerated in one fixed order, used twice (mark, then locate).

static void build_acl_pattern(gnc_riccati_solver_t *s)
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
static void enumerate_contributions(gnc_riccati_solver_t *s, int pass)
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
                    GNC_ASSERT(c < GNC_RICCATI_NNZ_MAX);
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

static void build_operator_pattern(gnc_riccati_solver_t *s)
{
    const size_t nh = s->nh;
    gnc_mat_zero(s->dense, nh, nh);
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

static void assemble_klu(gnc_riccati_solver_t *s, const double *mop)
{
    for (int32_t p = 0; p < s->nnz; p++) {
        s->ax[p] = 0.0;  // structural zeros stay explicit
    }
    for (size_t c = 0U; c < s->ncontrib; c++) {
        s->ax[s->contrib_pos[c]] += mop[s->contrib_src[c]];
    }
}

static factor_result_t klu_full_factor(gnc_riccati_solver_t *s)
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

static factor_result_t factor_klu(gnc_riccati_solver_t *s, const double *mop, gnc_riccati_result_t *r)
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

// Dense k x k operator (k <= n) with every coefficient (no pattern), for the dense backend
// and the start constructions.
static bool factor_dense_k(gnc_riccati_solver_t *s, const double *mop, size_t k)
{
    const size_t kh = (k * (k + 1U)) / 2U;
    gnc_mat_zero(s->dense, kh, kh);
    for (size_t i = 0U; i < k; i++) {
        for (size_t j = i; j < k; j++) {
            double *row = &s->dense[hidx(i, j, k) * kh];
            for (size_t l = 0U; l < k; l++) {
                row[hidx(l, j, k)] += mop[l * k + i];
                row[hidx(i, l, k)] += mop[l * k + j];
            }
        }
    }
    return gnc_mat_lu_factor(s->dense, s->dpiv, kh);
}

static bool factor_dense(gnc_riccati_solver_t *s, const double *mop) { return factor_dense_k(s, mop, s->cfg.n); }

// Factor with the configured backend; the factor becomes reusable on success.
static factor_result_t backend_factor(gnc_riccati_solver_t *s, const double *mop, gnc_riccati_result_t *r)
{
    r->refactors++;
    factor_result_t fr;
    if (s->cfg.backend == GNC_RICCATI_BACKEND_KLU) {
        fr = factor_klu(s, mop, r);
    } else {
        fr = factor_dense(s, mop) ? FACTOR_OK : FACTOR_SINGULAR;
    }
    s->factor_valid = (fr == FACTOR_OK);
    return fr;
}

// out = L^-1(c) for symmetric k x k c, with the backend's current factor or the dense one
// (k < n only with the dense factor of factor_dense_k).
static bool operator_solve_k(gnc_riccati_solver_t *s, bool use_dense, const double *c, double *out, size_t k)
{
    const size_t kh = (k * (k + 1U)) / 2U;
    for (size_t i = 0U; i < k; i++) {
        for (size_t j = i; j < k; j++) {
            s->rhs[hidx(i, j, k)] = c[i * k + j];
        }
    }
    if (use_dense) {
        gnc_mat_lu_solve(s->dense, s->dpiv, s->rhs, kh);
    } else {
        const int ok = klu_solve(s->symbolic, s->numeric, (int)s->nh, 1, s->rhs, &s->common);
        if (ok == 0) {
            s->counters.klu_errors++;
            return false;
        }
    }
    for (size_t i = 0U; i < k; i++) {
        for (size_t j = i; j < k; j++) {
            const double v = s->rhs[hidx(i, j, k)];
            out[i * k + j] = v;
            out[j * k + i] = v;
        }
    }
    return gnc_mat_all_finite(out, k * k);
}

static bool operator_solve(gnc_riccati_solver_t *s, bool use_dense, const double *c, double *out)
{
    return operator_solve_k(s, use_dense, c, out, s->cfg.n);
}

static bool backend_solve(gnc_riccati_solver_t *s, const double *c, double *out)
{
    return operator_solve(s, s->cfg.backend == GNC_RICCATI_BACKEND_DENSE, c, out);
}

// Dense k x k Lyapunov solve mop' P + P mop = c (start constructions). Invalidates a dense factor.
static bool dense_lyapunov_k(gnc_riccati_solver_t *s, const double *mop, const double *c, double *out, size_t k)
{
    if (s->cfg.backend == GNC_RICCATI_BACKEND_DENSE) {
        s->factor_valid = false;
    }
    return factor_dense_k(s, mop, k) && operator_solve_k(s, true, c, out, k);
}

// ---------------------------------------------------------------------------------------------
// Init

void gnc_riccati_release(gnc_riccati_solver_t *s)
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

static gnc_riccati_init_result_t init_klu(gnc_riccati_solver_t *s)
{
    if (gnc_arena_installed() == NULL) {
        return GNC_RICCATI_INIT_NO_ARENA;
    }
    (void)klu_defaults(&s->common);
    s->common.scale = 2;             // fixed for life: klu_refactor allocates only if scaling changes
    s->common.halt_if_singular = 0;  // keep the Numeric object on a zero pivot; we check status
    s->symbolic = klu_analyze((int)s->nh, s->ap, s->ai, &s->common);
    if (s->symbolic == NULL) {
        return GNC_RICCATI_INIT_KLU;
    }
    // First factor on representative values: a Hurwitz, diagonally dominant Acl on the pattern.
    const size_t n = s->cfg.n;
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = 0U; j < n; j++) {
            s->acl[i * n + j] = (i == j) ? -1.0 : ((s->pat_acl[i * n + j] != 0U) ? (0.25 / (double)n) : 0.0);
        }
    }
    assemble_klu(s, s->acl);
    return (klu_full_factor(s) == FACTOR_OK) ? GNC_RICCATI_INIT_OK : GNC_RICCATI_INIT_KLU;
}

gnc_riccati_init_result_t gnc_riccati_init(gnc_riccati_solver_t *s, const gnc_riccati_config_t *cfg, const uint8_t *pattern_a,
                                   const uint8_t *pattern_b)
{
    if (s == NULL) {
        return GNC_RICCATI_INIT_BAD_CONFIG;
    }
    gnc_riccati_release(s);  // a failed init leaves the solver unusable, never half-configured
    if ((cfg == NULL) || !config_ok(cfg)) {
        return GNC_RICCATI_INIT_BAD_CONFIG;
    }
    (void)memset(s, 0, sizeof(*s));
    s->cfg = *cfg;
    if (s->cfg.max_iter > GNC_RICCATI_ITER_MAX) {
        s->cfg.max_iter = GNC_RICCATI_ITER_MAX;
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
    gnc_riccati_init_result_t res = GNC_RICCATI_INIT_OK;
    if (cfg->backend == GNC_RICCATI_BACKEND_KLU) {
        res = init_klu(s);
        if (res != GNC_RICCATI_INIT_OK) {
            gnc_riccati_release(s);
        }
    }
    s->factor_valid = false;  // the init factor is not of any real problem: never reuse it
    return res;
}

gnc_riccati_counters_t gnc_riccati_counters(const gnc_riccati_solver_t *s)
{
    GNC_ASSERT(s != NULL);
    return s->counters;
}

// ---------------------------------------------------------------------------------------------
// Input checks, G = B R^-1 B' and balancing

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
    const double scale = gnc_mat_norm_fro(v, n, n);
    return gnc_mat_max_asymmetry(v, n) <= (1e-10 * scale);
}

static bool inputs_ok(const gnc_riccati_solver_t *s, const double *a, const double *b, const double *q, const double *r,
                      const double *x0)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    if ((a == NULL) || (b == NULL) || (q == NULL) || (r == NULL)) {
        return false;
    }
    bool ok = gnc_mat_all_finite(a, n * n) && gnc_mat_all_finite(b, n * m) && gnc_mat_all_finite(q, n * n) &&
              gnc_mat_all_finite(r, m * m) && ((x0 == NULL) || gnc_mat_all_finite(x0, n * n));
    ok = ok && within_pattern(a, s->pat_a, n * n) && within_pattern(b, s->pat_b, n * m);
    ok = ok && symmetric_enough(q, n) && symmetric_enough(r, m) && ((x0 == NULL) || symmetric_enough(x0, n));
    return ok;
}

// G = (B L^-T)(B L^-T)' with R = L L'; computed as a Gram matrix, so exactly symmetric. Unbalanced.
static bool form_g(gnc_riccati_solver_t *s, const double *b, const double *r)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    gnc_mat_copy(s->rchol, r, m, m);
    if (!gnc_mat_chol_factor(s->rchol, m)) {
        return false;
    }
    for (size_t i = 0U; i < n; i++) {
        gnc_mat_copy(&s->bw0[i * m], &b[i * m], 1U, m);
        gnc_mat_chol_forward(s->rchol, &s->bw0[i * m], m);
    }
    gnc_mat_mul_a_bt(s->g, s->bw0, s->bw0, n, m, n);
    return gnc_mat_all_finite(s->g, n * n);
}

#define BAL_SWEEPS 10U
#define BAL_EXP_MAX 60  // |e_i| bound: D and D^-1 stay far from overflow

// Symplectic Parlett-Reinsch balancing of H = [A -G; -Q -A'] by diag(D, D^-1), D = diag(2^e_i):
// raising e_i by k scales column i of A and row/column i of Q by 2^k, row i of A and of G by
// 2^-k; k ~ log2(r/c)/2 equalises the two 1-norms. Integer exponents (frexp) and products of
// powers of two only: exact and identical on every target. Then A, W, G, Q are balanced.
// recompute = false keeps the previous D (warm starts: the reused factor stays of the same
// scaled operator from cycle to cycle; any D is exact, balancing only helps conditioning).
static void balance(gnc_riccati_solver_t *s, const double *a, bool recompute)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    double pw[GNC_RICCATI_N_MAX];
    double ipw[GNC_RICCATI_N_MAX];
    gnc_mat_mul_a_bt(s->g, s->bw0, s->bw0, n, m, n);  // unbalanced G
    for (size_t i = 0U; i < n; i++) {
        s->bal_exp[i] = recompute ? 0 : s->bal_exp[i];
        pw[i] = ldexp(1.0, s->bal_exp[i]);
        ipw[i] = ldexp(1.0, -s->bal_exp[i]);
    }
    for (uint32_t sweep = 0U; recompute && (sweep < BAL_SWEEPS); sweep++) {
        bool changed = false;
        for (size_t i = 0U; i < n; i++) {
            double c = 0.0;
            double r = 0.0;
            for (size_t p = 0U; p < n; p++) {
                if (p != i) {
                    c += fabs(a[p * n + i]) * pw[i] * ipw[p];
                    r += fabs(a[i * n + p]) * pw[p] * ipw[i];
                }
                c += fabs(s->q0[p * n + i]) * pw[i] * pw[p];
                r += fabs(s->g[i * n + p]) * ipw[i] * ipw[p];
            }
            if (!(c > 0.0) || !(r > 0.0)) {
                continue;
            }
            int ec = 0;
            int er = 0;
            (void)frexp(c, &ec);
            (void)frexp(r, &er);
            const int k = (er - ec) / 2;
            const int e_new = s->bal_exp[i] + k;
            if ((k == 0) || (e_new > BAL_EXP_MAX) || (e_new < -BAL_EXP_MAX)) {
                continue;
            }
            const double f = ldexp(1.0, k);
            if (((c * f) + (r / f)) < (0.95 * (c + r))) {
                s->bal_exp[i] = e_new;
                pw[i] = ldexp(1.0, e_new);
                ipw[i] = ldexp(1.0, -e_new);
                changed = true;
            }
        }
        if (!changed) {
            break;
        }
    }
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = 0U; j < n; j++) {
            s->as[i * n + j] = a[i * n + j] * ipw[i] * pw[j];
            s->g[i * n + j] = s->g[i * n + j] * ipw[i] * ipw[j];
            s->qs[i * n + j] = s->q0[i * n + j] * pw[i] * pw[j];
        }
        for (size_t j = 0U; j < m; j++) {
            s->bw[i * m + j] = s->bw0[i * m + j] * ipw[i];
        }
    }
    s->q_norm = gnc_mat_norm_fro(s->qs, n, n);
}

// out = D^dir in D^dir (dir = +1: to balanced coordinates, -1: back), exact.
static void scale_sym(const gnc_riccati_solver_t *s, const double *in, double *out, int dir)
{
    const size_t n = s->cfg.n;
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = 0U; j < n; j++) {
            out[i * n + j] = ldexp(in[i * n + j], dir * (s->bal_exp[i] + s->bal_exp[j]));
        }
    }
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
static resid_t residual_with(gnc_riccati_solver_t *s, const double *a, const double *w, const double *qm, double qnorm,
                             const double *x, double *gx, double *res)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    gnc_mat_mul_at_b(s->y, w, x, n, m, n);
    gnc_mat_mul(gx, w, s->y, n, m, n);
    gnc_mat_mul_at_b(s->t1, a, x, n, n, n);
    gnc_mat_mul_at_b(s->t2, s->y, s->y, m, n, n);
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = 0U; j < n; j++) {
            res[i * n + j] = s->t1[i * n + j] + s->t1[j * n + i] + qm[i * n + j] - s->t2[i * n + j];
        }
    }
    gnc_mat_symmetrize(res, n);
    resid_t out;
    out.norm = gnc_mat_norm_fro(res, n, n);
    out.scale = qnorm + (2.0 * gnc_mat_norm_fro(s->t1, n, n)) + gnc_mat_norm_fro(s->t2, n, n);
    return out;
}

// On the balanced problem.
static resid_t residual(gnc_riccati_solver_t *s, const double *x, double *gx, double *res)
{
    return residual_with(s, s->as, s->bw, s->qs, s->q_norm, x, gx, res);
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
// Newton iteration from s->x[*cur], on the balanced problem

#define STAGNATION_STEPS 2U  // steps in a row without halving the best residual

// Reuse of the last factor is tried only from a warm start and stops for the rest of the solve
// at the first reused step that does not cut the residual enough. The best iterate is returned
// in s->x[*cur] (with its GX), its relative residual in r->residual.
static gnc_riccati_status_t newton(gnc_riccati_solver_t *s, bool warm, size_t *cur, gnc_riccati_result_t *r)
{
    const size_t n = s->cfg.n;
    const double *a = s->as;
    size_t c = *cur;
    resid_t rc = residual(s, s->x[c], s->gx[c], s->res[c]);
    double best = relative(rc);
    bool best_is_current = true;
    uint32_t no_progress = 0U;
    bool force_fresh = !warm || !s->cfg.factor_reuse;
    gnc_riccati_status_t st = GNC_RICCATI_NOT_CONVERGED;
    r->stagnated = false;
    for (uint32_t it = 0U; it < s->cfg.max_iter; it++) {
        const double rel = relative(rc);
        if (!isfinite(rel)) {
            break;  // diverged
        }
        if (rel <= s->cfg.tol) {
            break;
        }
        const bool fresh = force_fresh || !s->factor_valid;
        if (fresh) {
            gnc_mat_sub(s->acl, a, s->gx[c], n, n);
            if (backend_factor(s, s->acl, r) != FACTOR_OK) {
                st = GNC_RICCATI_SINGULAR;
                break;
            }
        }
        gnc_mat_scale(s->res[c], -1.0, n, n);
        const bool solved = backend_solve(s, s->res[c], s->step);
        gnc_mat_scale(s->res[c], -1.0, n, n);
        r->iterations++;
        if (!solved) {
            st = GNC_RICCATI_SINGULAR;
            break;
        }
        const size_t o = 1U - c;
        double t = 1.0;
        if (fresh) {
            // Residual along the step: (1-t) Res - t^2 V with V = N G N.
            gnc_mat_mul_at_b(s->y, s->bw, s->step, n, s->cfg.m, n);
            gnc_mat_mul_at_b(s->t2, s->y, s->y, s->cfg.m, n, n);  // N G N = (W'N)'(W'N)
            const double al = gnc_mat_dot(s->res[c], s->res[c], n * n);
            const double be = gnc_mat_dot(s->res[c], s->t2, n * n);
            const double ga = gnc_mat_dot(s->t2, s->t2, n * n);
            t = (ga > al) ? line_search(al, be, ga) : 1.0;
            // A tiny step means the residual is a poor merit function here (far from X*, e.g.
            // after an aggressive start); the full Kleinman step still decreases X monotonically.
            t = (t < LINE_SEARCH_T_MIN) ? 1.0 : t;
        }
        gnc_mat_copy(s->x[o], s->x[c], n, n);
        gnc_mat_axpy(s->x[o], t, s->step, n * n);
        gnc_mat_symmetrize(s->x[o], n);
        const resid_t ro = residual(s, s->x[o], s->gx[o], s->res[o]);
        if (!fresh && !(ro.norm <= (s->cfg.reuse_ratio * rc.norm))) {
            force_fresh = true;  // the old factor no longer fits: discard, take a true Newton step
            continue;
        }
        r->reused_steps += fresh ? 0U : 1U;
        if (best_is_current) {
            gnc_mat_copy(s->xbest, s->x[c], n, n);  // about to leave the best iterate: keep it
            gnc_mat_copy(s->gxbest, s->gx[c], n, n);
        }
        c = o;
        rc = ro;
        const double rel_new = relative(rc);
        const bool progress = rel_new <= (0.5 * best);
        best_is_current = rel_new < best;
        best = best_is_current ? rel_new : best;
        no_progress = progress ? 0U : (no_progress + 1U);
        if ((rel_new > s->cfg.tol) && (no_progress >= STAGNATION_STEPS)) {
            r->stagnated = true;  // rounding level reached, or no progress: stop, keep the best
            break;
        }
    }
    if (!best_is_current) {
        gnc_mat_copy(s->x[c], s->xbest, n, n);
        gnc_mat_copy(s->gx[c], s->gxbest, n, n);
    }
    r->residual = best;
    if (best <= s->cfg.tol) {
        st = GNC_RICCATI_CONVERGED;
    }
    *cur = c;
    return st;
}

// Acl = A - G X Hurwitz, certified by Lyapunov (see gnc/riccati.h); writes the bound.
static bool stabilising(gnc_riccati_solver_t *s, size_t c, gnc_riccati_result_t *r)
{
    const size_t n = s->cfg.n;
    double margin = 0.0;  // certified: every Re lambda(Acl) <= -margin
    gnc_mat_copy(s->t1, s->x[c], n, n);
    const bool x_pd = gnc_mat_chol_factor(s->t1, n);
    gnc_mat_mul_at_b(s->y, s->bw, s->x[c], n, s->cfg.m, n);
    gnc_mat_mul_at_b(s->t2, s->y, s->y, s->cfg.m, n, n);  // XGX
    gnc_mat_add(s->t2, s->t2, s->qs, n, n);
    gnc_mat_symmetrize(s->t2, n);
    if (x_pd && gnc_mat_chol_factor(s->t2, n)) {
        double inv2 = 0.0;  // ||M^-1||_F^2, column by column
        for (size_t j = 0U; j < n; j++) {
            gnc_mat_zero(s->rhs, n, 1U);
            s->rhs[j] = 1.0;
            gnc_mat_chol_solve(s->t2, s->rhs, n);
            inv2 += gnc_mat_dot(s->rhs, s->rhs, n);
        }
        margin = 1.0 / (2.0 * gnc_mat_norm_fro(s->x[c], n, n) * sqrt(inv2));
    }
    const double an = gnc_mat_norm_fro(s->as, n, n);
    const double thresh = GNC_RICCATI_MARGINAL_REL * ((an > 1.0) ? an : 1.0);
    if (!(margin >= thresh)) {
        gnc_mat_sub(s->acl, s->as, s->gx[c], n, n);
        if (backend_factor(s, s->acl, r) == FACTOR_OK) {
            gnc_mat_identity(s->t1, n);
            gnc_mat_scale(s->t1, -1.0, n, n);
            if (backend_solve(s, s->t1, s->t2)) {
                const double pn = gnc_mat_norm_fro(s->t2, n, n);
                if (gnc_mat_chol_factor(s->t2, n)) {
                    const double m2 = 1.0 / (2.0 * pn);
                    margin = (m2 > margin) ? m2 : margin;
                }
            }
        }
    }
    if (!(margin > 0.0) || !isfinite(margin)) {
        return false;
    }
    r->cl_abscissa_bound = -margin;
    r->marginal = margin < thresh;
    return true;
}

// ---------------------------------------------------------------------------------------------
// Cold start 1: matrix sign function of the balanced Hamiltonian.

#define SIGN_SCALING_OFF 1e-2  // relative change below which the norm scaling stops (quadratic phase)
#define SIGN_TOL 1e-13         // relative change (entrywise 1-norm) accepted as converged
#define SIGN_STALL 1e-6        // below this, a change that does not halve means rounding level

// In-place inverse by Gauss-Jordan elimination with partial pivoting (2 k^3 flops, a quarter
// less than LU and k solves); false on a zero pivot.
static bool gauss_jordan_inverse(double *a, size_t *piv, size_t k)
{
    for (size_t c = 0U; c < k; c++) {
        size_t p = c;
        double best = fabs(a[c * k + c]);
        for (size_t i = c + 1U; i < k; i++) {
            const double v = fabs(a[i * k + c]);
            if (v > best) {
                best = v;
                p = i;
            }
        }
        piv[c] = p;
        if (!(best > 0.0) || !isfinite(best)) {
            return false;
        }
        if (p != c) {
            for (size_t j = 0U; j < k; j++) {
                const double t = a[c * k + j];
                a[c * k + j] = a[p * k + j];
                a[p * k + j] = t;
            }
        }
        double *rc = &a[c * k];
        const double inv = 1.0 / rc[c];
        rc[c] = 1.0;
        for (size_t j = 0U; j < k; j++) {
            rc[j] *= inv;
        }
        for (size_t i = 0U; i < k; i++) {
            double *ri = &a[i * k];
            const double f = ri[c];
            if ((i == c) || (f == 0.0)) {
                continue;
            }
            ri[c] = 0.0;
            for (size_t j = 0U; j < k; j++) {
                ri[j] -= f * rc[j];
            }
        }
    }
    for (size_t cc = k; cc > 0U; cc--) {  // undo the row interchanges on the columns
        const size_t c = cc - 1U;
        if (piv[c] != c) {
            for (size_t i = 0U; i < k; i++) {
                const double t = a[i * k + c];
                a[i * k + c] = a[i * k + piv[c]];
                a[i * k + piv[c]] = t;
            }
        }
    }
    return true;
}

static bool sign_iterate(gnc_riccati_solver_t *s, gnc_riccati_result_t *r)
{
    const size_t n2 = 2U * s->cfg.n;
    double *w = s->hw;
    double *wi = s->hi;
    bool scaling = true;
    double prev = INFINITY;
    for (uint32_t it = 0U; it < GNC_RICCATI_SIGN_ITER_MAX; it++) {
        gnc_mat_copy(wi, w, n2, n2);
        if (!gauss_jordan_inverse(wi, s->hpiv, n2)) {
            return false;  // eigenvalue at 0: on the imaginary axis
        }
        if (!gnc_mat_all_finite(wi, n2 * n2)) {
            return false;
        }
        // Frobenius-norm scaling (Higham): only sqrt, so identical on every target.
        const double gam = scaling ? sqrt(gnc_mat_norm_fro(wi, n2, n2) / gnc_mat_norm_fro(w, n2, n2)) : 1.0;
        double diff = 0.0;
        double size = 0.0;
        for (size_t e = 0U; e < n2 * n2; e++) {
            const double v = 0.5 * ((gam * w[e]) + (wi[e] / gam));
            diff += fabs(v - w[e]);
            size += fabs(v);
            w[e] = v;
        }
        r->sign_steps++;
        const double rel = diff / size;
        if (!isfinite(rel)) {
            return false;
        }
        scaling = scaling && (rel > SIGN_SCALING_OFF);
        if ((rel <= SIGN_TOL) || ((rel <= SIGN_STALL) && (rel > (0.5 * prev)))) {
            return true;
        }
        prev = rel;
    }
    return false;  // imaginary-axis eigenvalues (no stabilising solution) or too slow
}

// X from [W12; W22 + I] X = -[W11 + I; W21] by Householder QR (2n x n, full column rank iff the
// stable invariant subspace is a graph [I; X]).
static bool sign_solve_x(gnc_riccati_solver_t *s)
{
    const size_t n = s->cfg.n;
    const size_t n2 = 2U * n;
    const double *w = s->hw;
    double *mm = s->hlu;  // 2n x n
    double *rr = s->hi;   // 2n x n
    double v[2U * GNC_RICCATI_N_MAX];
    for (size_t i = 0U; i < n2; i++) {
        for (size_t j = 0U; j < n; j++) {
            const double id = ((i >= n) && ((i - n) == j)) ? 1.0 : 0.0;
            mm[i * n + j] = w[i * n2 + n + j] + id;
            rr[i * n + j] = -(w[i * n2 + j] + ((i == j) ? 1.0 : 0.0));
        }
    }
    // |R(0,0)| of the first column's step, kept across iterations for the later columns' rank test
    // (cppcheck's variableScope would move it into the loop: a listed deviation, docs/analysis.md).
    // cppcheck-suppress variableScope
    double r00 = 0.0;
    for (size_t k = 0U; k < n; k++) {
        double nrm = 0.0;
        for (size_t i = k; i < n2; i++) {
            nrm += mm[i * n + k] * mm[i * n + k];
        }
        nrm = sqrt(nrm);
        if (!(nrm > 0.0)) {
            return false;
        }
        const double alpha = (mm[k * n + k] > 0.0) ? -nrm : nrm;
        double vv = 0.0;
        for (size_t i = k; i < n2; i++) {
            v[i] = mm[i * n + k] - ((i == k) ? alpha : 0.0);
            vv += v[i] * v[i];
        }
        for (size_t j = k; j < n; j++) {
            double d = 0.0;
            for (size_t i = k; i < n2; i++) {
                d += v[i] * mm[i * n + j];
            }
            const double f = (2.0 * d) / vv;
            for (size_t i = k; i < n2; i++) {
                mm[i * n + j] -= f * v[i];
            }
        }
        for (size_t j = 0U; j < n; j++) {
            double d = 0.0;
            for (size_t i = k; i < n2; i++) {
                d += v[i] * rr[i * n + j];
            }
            const double f = (2.0 * d) / vv;
            for (size_t i = k; i < n2; i++) {
                rr[i * n + j] -= f * v[i];
            }
        }
        r00 = (k == 0U) ? fabs(mm[0]) : r00;
        if (!(fabs(mm[k * n + k]) > (DBL_EPSILON * r00))) {
            return false;  // rank deficient: no graph subspace
        }
    }
    double *x = s->x[0];
    for (size_t j = 0U; j < n; j++) {
        for (size_t kk = n; kk > 0U; kk--) {
            const size_t k = kk - 1U;
            double acc = rr[k * n + j];
            for (size_t i = k + 1U; i < n; i++) {
                acc -= mm[k * n + i] * x[i * n + j];
            }
            x[k * n + j] = acc / mm[k * n + k];
        }
    }
    gnc_mat_symmetrize(x, n);
    return gnc_mat_all_finite(x, n * n);
}

static bool sign_start(gnc_riccati_solver_t *s, gnc_riccati_result_t *r)
{
    const size_t n = s->cfg.n;
    const size_t n2 = 2U * n;
    double *w = s->hw;
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = 0U; j < n; j++) {
            w[i * n2 + j] = s->as[i * n + j];
            w[i * n2 + n + j] = -s->g[i * n + j];
            w[(n + i) * n2 + j] = -s->qs[i * n + j];
            w[(n + i) * n2 + n + j] = -s->as[j * n + i];
        }
    }
    return sign_iterate(s, r) && sign_solve_x(s);
}

// ---------------------------------------------------------------------------------------------
// Cold start 2: Bass's gain on the controllable part.

// beta must exceed -min Re(lambda(A)) so that A + beta I is anti-stable; the closed-loop poles of
// Bass's gain then sit at real part -beta. Z (hence the first iterate) grows very fast with
// beta, so beta is kept as small as the bound Re(lambda(A)) >= lambda_min((A + A')/2) allows:
// sigma = -lambda_min is found by bisection on the positive definiteness of (A + A')/2 + sigma I
// (Cholesky), then a margin of 0.1 sqrt(||G|| ||Q||) (the LQR bandwidth scale) keeps the operator
// away from singular.
#define SHIFT_BISECTIONS 60U
static double bass_shift(gnc_riccati_solver_t *s, const double *a)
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
        if (gnc_mat_chol_factor(s->t2, n)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    const double bw = sqrt(gnc_mat_norm_fro(s->g, n, n) * gnc_mat_norm_fro(s->qs, n, n));
    const double margin = (0.1 * bw) + (1e-6 * (1.0 + gnc_mat_norm_inf(a, n, n)));
    return (1.01 * hi) + margin;
}

#define JACOBI_SWEEPS 40U
#define BASS_RANK_TOL 1e-10  // eigenvalues of Z below this times the largest: uncontrollable

// Cyclic Jacobi: z (n x n symmetric, destroyed) = V diag(ev) V'; V columns in s->ev, values in s->eval.
static void jacobi(gnc_riccati_solver_t *s, double *z)
{
    const size_t n = s->cfg.n;
    double *v = s->ev;
    gnc_mat_identity(v, n);
    const double total = gnc_mat_norm_fro(z, n, n);
    for (uint32_t sweep = 0U; sweep < JACOBI_SWEEPS; sweep++) {
        double off = 0.0;
        for (size_t p = 0U; p < n; p++) {
            for (size_t q = p + 1U; q < n; q++) {
                off += z[p * n + q] * z[p * n + q];
            }
        }
        if (!(sqrt(off) > (DBL_EPSILON * total))) {
            break;
        }
        for (size_t p = 0U; p < n; p++) {
            for (size_t q = p + 1U; q < n; q++) {
                const double apq = z[p * n + q];
                if (apq == 0.0) {
                    continue;
                }
                const double theta = (z[q * n + q] - z[p * n + p]) / (2.0 * apq);
                const double at = fabs(theta);
                double t = (at > 1e150) ? (0.5 / at) : (1.0 / (at + sqrt((at * at) + 1.0)));
                t = (theta < 0.0) ? -t : t;
                const double cs = 1.0 / sqrt((t * t) + 1.0);
                const double sn = t * cs;
                for (size_t k = 0U; k < n; k++) {  // columns p, q
                    const double zkp = z[k * n + p];
                    const double zkq = z[k * n + q];
                    z[k * n + p] = (cs * zkp) - (sn * zkq);
                    z[k * n + q] = (sn * zkp) + (cs * zkq);
                }
                for (size_t k = 0U; k < n; k++) {  // rows p, q
                    const double zpk = z[p * n + k];
                    const double zqk = z[q * n + k];
                    z[p * n + k] = (cs * zpk) - (sn * zqk);
                    z[q * n + k] = (sn * zpk) + (cs * zqk);
                }
                for (size_t k = 0U; k < n; k++) {
                    const double vkp = v[k * n + p];
                    const double vkq = v[k * n + q];
                    v[k * n + p] = (cs * vkp) - (sn * vkq);
                    v[k * n + q] = (sn * vkp) + (cs * vkq);
                }
            }
        }
    }
    for (size_t i = 0U; i < n; i++) {
        s->eval[i] = z[i * n + i];
    }
}

// Is U2' A U2 Hurwitz (U2: the columns of V not kept)? A'P + PA = -I with P > 0.
static bool uncontrollable_part_stable(gnc_riccati_solver_t *s, const bool *keep, size_t k2)
{
    const size_t n = s->cfg.n;
    const double *a = s->as;
    const double *v = s->ev;
    double *a22 = s->res[0];
    size_t r = 0U;
    for (size_t i = 0U; i < n; i++) {
        if (keep[i]) {
            continue;
        }
        size_t cc = 0U;
        for (size_t j = 0U; j < n; j++) {
            if (keep[j]) {
                continue;
            }
            double acc = 0.0;  // v_i' A v_j
            for (size_t p = 0U; p < n; p++) {
                double av = 0.0;
                for (size_t q = 0U; q < n; q++) {
                    av += a[p * n + q] * v[q * n + j];
                }
                acc += v[p * n + i] * av;
            }
            a22[r * k2 + cc] = acc;
            cc++;
        }
        r++;
    }
    gnc_mat_identity(s->gx[0], k2);
    gnc_mat_scale(s->gx[0], -1.0, k2, k2);
    return dense_lyapunov_k(s, a22, s->gx[0], s->gx[1], k2) && gnc_mat_chol_factor(s->gx[1], k2);
}

static gnc_riccati_status_t bass_start(gnc_riccati_solver_t *s, gnc_riccati_result_t *res)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    const double *a = s->as;
    double *z = s->x[1];
    const double beta = bass_shift(s, a);
    gnc_mat_transpose(s->acl, a, n, n);
    for (size_t i = 0U; i < n; i++) {
        s->acl[i * n + i] += beta;  // mop = (A + bI)': mop' Z + Z mop = (A+bI) Z + Z (A+bI)'
    }
    gnc_mat_copy(s->t1, s->g, n, n);
    gnc_mat_scale(s->t1, 2.0, n, n);
    if (!dense_lyapunov_k(s, s->acl, s->t1, z, n)) {
        return GNC_RICCATI_SINGULAR;
    }
    gnc_mat_copy(s->res[1], z, n, n);
    jacobi(s, s->res[1]);
    double lmax = 0.0;
    for (size_t i = 0U; i < n; i++) {
        lmax = (s->eval[i] > lmax) ? s->eval[i] : lmax;
    }
    bool keep[GNC_RICCATI_N_MAX];
    size_t k2 = 0U;
    for (size_t i = 0U; i < n; i++) {
        keep[i] = s->eval[i] > (BASS_RANK_TOL * lmax);
        k2 += keep[i] ? 0U : 1U;
    }
    if ((k2 > 0U) && !uncontrollable_part_stable(s, keep, k2)) {
        return GNC_RICCATI_NOT_STABILISABLE;
    }
    // Z^+ = sum over kept eigenpairs of v v' / lambda.
    double *zp = s->step;
    gnc_mat_zero(zp, n, n);
    for (size_t k = 0U; k < n; k++) {
        if (!keep[k]) {
            continue;
        }
        const double il = 1.0 / s->eval[k];
        for (size_t i = 0U; i < n; i++) {
            for (size_t j = 0U; j < n; j++) {
                zp[i * n + j] += s->ev[i * n + k] * il * s->ev[j * n + k];
            }
        }
    }
    gnc_mat_symmetrize(zp, n);
    // Acl0 = A - G Z^+; X1 from Acl0' X + X Acl0 = -(Q + Z^+ G Z^+), Z^+ G Z^+ = (Z^+ W)(Z^+ W)'.
    gnc_mat_mul(s->t2, s->g, zp, n, n, n);
    gnc_mat_sub(s->acl, a, s->t2, n, n);
    gnc_mat_mul(s->hw, zp, s->bw, n, n, m);
    gnc_mat_mul_a_bt(s->t1, s->hw, s->hw, n, m, n);
    gnc_mat_add(s->t1, s->t1, s->qs, n, n);
    gnc_mat_symmetrize(s->t1, n);
    gnc_mat_scale(s->t1, -1.0, n, n);
    if (backend_factor(s, s->acl, res) != FACTOR_OK) {
        return GNC_RICCATI_SINGULAR;
    }
    res->iterations++;
    if (!backend_solve(s, s->t1, s->x[0])) {
        return GNC_RICCATI_SINGULAR;
    }
    return GNC_RICCATI_CONVERGED;  // meaning: a start exists
}

// ---------------------------------------------------------------------------------------------
// Solve

static void count_outcome(gnc_riccati_solver_t *s, gnc_riccati_status_t st, const gnc_riccati_result_t *r)
{
    s->counters.solves++;
    s->counters.invalid_inputs += (st == GNC_RICCATI_INVALID_INPUT) ? 1U : 0U;
    s->counters.no_start += (st == GNC_RICCATI_NO_STABILISING_START) ? 1U : 0U;
    s->counters.not_converged += (st == GNC_RICCATI_NOT_CONVERGED) ? 1U : 0U;
    s->counters.singular += (st == GNC_RICCATI_SINGULAR) ? 1U : 0U;
    s->counters.marginal += ((st == GNC_RICCATI_CONVERGED) && r->marginal) ? 1U : 0U;
}

// An attempt's outcome: converged on the balanced problem, X finite and stabilising, and the
// residual recomputed on the caller's data within tol. The unbalanced X is left in s->xbest.
static gnc_riccati_status_t accept(gnc_riccati_solver_t *s, const double *a, gnc_riccati_status_t st, size_t c,
                               gnc_riccati_result_t *r)
{
    if (st != GNC_RICCATI_CONVERGED) {
        return st;
    }
    const size_t n = s->cfg.n;
    if (!gnc_mat_all_finite(s->x[c], n * n) || !stabilising(s, c, r)) {
        r->cl_abscissa_bound = NAN;
        r->marginal = false;
        return GNC_RICCATI_NOT_CONVERGED;
    }
    scale_sym(s, s->x[c], s->xbest, -1);
    const resid_t ro = residual_with(s, a, s->bw0, s->q0, s->q0_norm, s->xbest, s->gxbest, s->step);
    r->residual = relative(ro);
    return (r->residual <= s->cfg.tol) ? GNC_RICCATI_CONVERGED : GNC_RICCATI_NOT_CONVERGED;
}

// K = R^-1 B' X (m x n) for the unbalanced X; false if not finite.
static bool form_gain(gnc_riccati_solver_t *s, const double *b, const double *xo, double *k)
{
    const size_t n = s->cfg.n;
    const size_t m = s->cfg.m;
    gnc_mat_mul_at_b(s->t1, b, xo, n, m, n);
    for (size_t j = 0U; j < n; j++) {
        for (size_t i = 0U; i < m; i++) {
            s->rhs[i] = s->t1[i * n + j];
        }
        gnc_mat_chol_solve(s->rchol, s->rhs, m);
        for (size_t i = 0U; i < m; i++) {
            s->t2[i * n + j] = s->rhs[i];
        }
    }
    if (!gnc_mat_all_finite(s->t2, m * n)) {
        return false;
    }
    if (k != NULL) {
        gnc_mat_copy(k, s->t2, m, n);
    }
    return true;
}

gnc_riccati_status_t gnc_riccati_solve(gnc_riccati_solver_t *s, const double *a, const double *b, const double *q,
                               const double *r, const double *x0, double *x, double *k,
                               gnc_riccati_result_t *result)
{
    gnc_riccati_result_t local = {0};  // zeroed again below through res; initialised here for the analysers
    gnc_riccati_result_t *res = (result != NULL) ? result : &local;
    (void)memset(res, 0, sizeof(*res));
    res->status = GNC_RICCATI_NOT_RUN;
    res->residual = NAN;
    res->cl_abscissa_bound = NAN;
    res->start = GNC_RICCATI_START_NONE;
    if ((s == NULL) || (s->magic != RICCATI_MAGIC) || (x == NULL)) {
        res->status = GNC_RICCATI_INVALID_INPUT;
        return res->status;
    }
    const size_t n = s->cfg.n;
    if (!inputs_ok(s, a, b, q, r, x0) || !form_g(s, b, r)) {
        res->status = GNC_RICCATI_INVALID_INPUT;
        count_outcome(s, res->status, res);
        return res->status;
    }
    gnc_mat_copy(s->q0, q, n, n);
    gnc_mat_symmetrize(s->q0, n);
    s->q0_norm = gnc_mat_norm_fro(s->q0, n, n);
    balance(s, a, (x0 == NULL) || !s->bal_valid);
    s->bal_valid = true;
    size_t c = 0U;
    gnc_riccati_status_t st = GNC_RICCATI_NOT_RUN;
    if (x0 != NULL) {
        gnc_mat_copy(s->t1, x0, n, n);
        gnc_mat_symmetrize(s->t1, n);
        scale_sym(s, s->t1, s->x[0], 1);
        st = newton(s, true, &c, res);  // sequenced: accept() reads the updated c
        st = accept(s, a, st, c, res);
        res->start = GNC_RICCATI_START_WARM;
        res->warm = (st == GNC_RICCATI_CONVERGED);
        if (st != GNC_RICCATI_CONVERGED) {
            s->counters.warm_failures++;
        }
    }
    if ((st != GNC_RICCATI_CONVERGED) && ((x0 == NULL) || s->cfg.cold_fallback)) {
        res->cold_retry = (x0 != NULL);
        if (x0 != NULL) {
            balance(s, a, true);
        }
        c = 0U;
        st = GNC_RICCATI_NOT_RUN;
        const uint32_t refactors_before = res->refactors;
        if (sign_start(s, res)) {
            st = newton(s, false, &c, res);
            st = accept(s, a, st, c, res);
            res->start = GNC_RICCATI_START_SIGN;
        } else {
            s->counters.sign_failures++;
        }
        const double r_sign = res->residual;
        if (st != GNC_RICCATI_CONVERGED) {
            c = 0U;
            st = bass_start(s, res);
            res->start = GNC_RICCATI_START_BASS;
            if (st == GNC_RICCATI_CONVERGED) {
                st = newton(s, false, &c, res);
            st = accept(s, a, st, c, res);
            }
        }
        if ((st == GNC_RICCATI_NOT_CONVERGED) && (r_sign < res->residual)) {
            res->residual = r_sign;  // report the closest any attempt came
        }
        if ((st == GNC_RICCATI_CONVERGED) && (res->refactors == refactors_before)) {
            // The start was exact: factor Acl(X) now (at reset, not in the first warm cycle).
            gnc_mat_sub(s->acl, s->as, s->gx[c], n, n);
            (void)backend_factor(s, s->acl, res);
        }
    }
    if ((st == GNC_RICCATI_CONVERGED) && !form_gain(s, b, s->xbest, k)) {
        st = GNC_RICCATI_NOT_CONVERGED;
    }
    if (st == GNC_RICCATI_CONVERGED) {
        gnc_mat_copy(x, s->xbest, n, n);
    } else {
        res->start = GNC_RICCATI_START_NONE;
        res->marginal = false;
        res->cl_abscissa_bound = NAN;
    }
    res->status = st;
    count_outcome(s, st, res);
    return st;
}
