// Unit tests: Newton–Kleinman CARE solver (gnc/riccati.h), KLU and dense backends.
#include <math.h>
#include <string.h>

#include "check.h"
#include "gnc/arena.h"
#include "gnc/mat.h"
#include "gnc/riccati.h"

void suite_riccati(void);
arena_t *test_shared_arena(void);  // test_arena.c

static gnc_riccati_solver_t solver;  // large: static storage
static gnc_riccati_solver_t solver2;

// Relative residual ||A'X + XA - XBR^-1B'X + Q||_F / (||Q|| + 2||A'X|| + ||XGX||), recomputed here.
static double care_residual(const double *a, const double *b, const double *q, const double *r, const double *x,
                            size_t n, size_t m)
{
    static double rl[GNC_RICCATI_M_MAX * GNC_RICCATI_M_MAX];
    static double bt_x[GNC_RICCATI_M_MAX * GNC_RICCATI_N_MAX];
    static double kk[GNC_RICCATI_M_MAX * GNC_RICCATI_N_MAX];
    static double t[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    static double xgx[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    static double res[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    static double col[GNC_RICCATI_M_MAX];
    gnc_mat_copy(rl, r, m, m);
    if (!gnc_mat_chol_factor(rl, m)) {
        return INFINITY;
    }
    gnc_mat_mul_at_b(bt_x, b, x, n, m, n);
    for (size_t j = 0U; j < n; j++) {
        for (size_t i = 0U; i < m; i++) {
            col[i] = bt_x[i * n + j];
        }
        gnc_mat_chol_solve(rl, col, m);
        for (size_t i = 0U; i < m; i++) {
            kk[i * n + j] = col[i];
        }
    }
    gnc_mat_mul_at_b(xgx, bt_x, kk, m, n, n);  // X B R^-1 B' X
    gnc_mat_mul_at_b(t, a, x, n, n, n);
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = 0U; j < n; j++) {
            res[i * n + j] = t[i * n + j] + t[j * n + i] - xgx[i * n + j] + q[i * n + j];
        }
    }
    const double scale = gnc_mat_norm_fro(q, n, n) + 2.0 * gnc_mat_norm_fro(t, n, n) + gnc_mat_norm_fro(xgx, n, n);
    return gnc_mat_norm_fro(res, n, n) / scale;
}

static bool setup(gnc_riccati_solver_t *s, size_t n, size_t m, gnc_riccati_backend_t backend)
{
    (void)test_shared_arena();
    gnc_riccati_config_t cfg = gnc_riccati_config_default(n, m);
    cfg.backend = backend;
    return gnc_riccati_init(s, &cfg, NULL, NULL) == GNC_RICCATI_INIT_OK;
}

static void test_scalar_closed_form(void)
{
    // x = (a r + sqrt(a^2 r^2 + b^2 q r)) / b^2; a > 0 is unstable and needs the stabilising start.
    const double cases[4][4] = {{1.0, 1.0, 1.0, 1.0}, {-2.0, 0.5, 3.0, 0.1}, {5.0, 2.0, 0.0, 1.0}, {0.0, 1.0, 4.0, 1.0}};
    for (size_t c = 0U; c < 4U; c++) {
        const double a = cases[c][0], b = cases[c][1], q = cases[c][2], r = cases[c][3];
        for (int be = 0; be < 2; be++) {
            CHECK(setup(&solver, 1U, 1U, (be == 0) ? GNC_RICCATI_BACKEND_KLU : GNC_RICCATI_BACKEND_DENSE));
            double x = -1.0;
            double k = -1.0;
            gnc_riccati_result_t res;
            CHECK(gnc_riccati_solve(&solver, &a, &b, &q, &r, NULL, &x, &k, &res) == GNC_RICCATI_CONVERGED);
            const double want = (a * r + sqrt(a * a * r * r + b * b * q * r)) / (b * b);
            CHECK_NEAR(x, want, 1e-12 * fabs(want));
            CHECK_NEAR(k, b * want / r, 1e-12 * fabs(b * want / r));
            CHECK(a - b * k < 0.0);  // closed loop stable
            CHECK((res.start == GNC_RICCATI_START_SIGN) && (res.sign_steps >= 1U));
        }
    }
}

static void test_double_integrator_lqr(void)
{
    // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1: X = [sqrt3 1; 1 sqrt3], K = [1 sqrt3].
    const double a[4] = {0, 1, 0, 0};
    const double b[2] = {0, 1};
    const double q[4] = {1, 0, 0, 1};
    const double r[1] = {1};
    const double s3 = sqrt(3.0);
    for (int be = 0; be < 2; be++) {
        CHECK(setup(&solver, 2U, 1U, (be == 0) ? GNC_RICCATI_BACKEND_KLU : GNC_RICCATI_BACKEND_DENSE));
        double x[4];
        double k[2];
        gnc_riccati_result_t res;
        CHECK(gnc_riccati_solve(&solver, a, b, q, r, NULL, x, k, &res) == GNC_RICCATI_CONVERGED);
        CHECK_NEAR(x[0], s3, 1e-12);
        CHECK_NEAR(x[1], 1.0, 1e-12);
        CHECK_NEAR(x[2], 1.0, 1e-12);
        CHECK_NEAR(x[3], s3, 1e-12);
        CHECK_NEAR(k[0], 1.0, 1e-12);
        CHECK_NEAR(k[1], s3, 1e-12);
        CHECK(res.residual <= 1e-12);
        CHECK(!res.warm);
    }
}

static void test_unstable_coupled_needs_stabilising_start(void)
{
    // Both open-loop poles unstable (1 and 3); X0 = 0 would give a non-stabilising answer.
    const double a[4] = {1, 2, 0, 3};
    const double b[4] = {1, 0, 0, 1};
    const double q[4] = {1, 0, 0, 1};
    const double r[4] = {1, 0, 0, 1};
    double x[4];
    double k[4];
    CHECK(setup(&solver, 2U, 2U, GNC_RICCATI_BACKEND_KLU));
    gnc_riccati_result_t res;
    CHECK(gnc_riccati_solve(&solver, a, b, q, r, NULL, x, k, &res) == GNC_RICCATI_CONVERGED);
    CHECK(care_residual(a, b, q, r, x, 2U, 2U) < 1e-12);
    // Closed loop A - BK stable: trace < 0 and det > 0 for 2x2.
    const double c00 = a[0] - k[0], c01 = a[1] - k[1], c10 = a[2] - k[2], c11 = a[3] - k[3];
    CHECK(c00 + c11 < 0.0);
    CHECK(c00 * c11 - c01 * c10 > 0.0);
    // X positive definite.
    CHECK(x[0] > 0.0 && (x[0] * x[3] - x[1] * x[2]) > 0.0);
}

static void test_bad_input_statuses(void)
{
    const double a[4] = {0, 1, 0, 0};
    const double b[2] = {0, 1};
    const double q[4] = {1, 0, 0, 1};
    const double r[1] = {1};
    double x[4] = {7, 7, 7, 7};
    CHECK(setup(&solver, 2U, 1U, GNC_RICCATI_BACKEND_KLU));
    double an[4] = {0, 1, NAN, 0};
    CHECK(gnc_riccati_solve(&solver, an, b, q, r, NULL, x, NULL, NULL) == GNC_RICCATI_INVALID_INPUT);
    const double rneg[1] = {-1.0};
    CHECK(gnc_riccati_solve(&solver, a, b, q, rneg, NULL, x, NULL, NULL) == GNC_RICCATI_INVALID_INPUT);
    const double qasym[4] = {1, 0.5, 0, 1};
    CHECK(gnc_riccati_solve(&solver, a, b, qasym, r, NULL, x, NULL, NULL) == GNC_RICCATI_INVALID_INPUT);
    const double xinf[4] = {INFINITY, 0, 0, 1};
    CHECK(gnc_riccati_solve(&solver, a, b, q, r, xinf, x, NULL, NULL) == GNC_RICCATI_INVALID_INPUT);
    CHECK(gnc_riccati_solve(&solver, NULL, b, q, r, NULL, x, NULL, NULL) == GNC_RICCATI_INVALID_INPUT);
    CHECK(x[0] == 7.0);  // outputs untouched on failure
    CHECK(gnc_riccati_counters(&solver).invalid_inputs == 5U);
    // Entry outside the declared pattern of A.
    const uint8_t pat_a[4] = {0, 1, 0, 0};
    gnc_riccati_config_t cfg = gnc_riccati_config_default(2U, 1U);
    CHECK(gnc_riccati_init(&solver, &cfg, pat_a, NULL) == GNC_RICCATI_INIT_OK);
    CHECK(gnc_riccati_solve(&solver, a, b, q, r, NULL, x, NULL, NULL) == GNC_RICCATI_CONVERGED);
    const double a_off[4] = {0, 1, 0.5, 0};
    CHECK(gnc_riccati_solve(&solver, a_off, b, q, r, NULL, x, NULL, NULL) == GNC_RICCATI_INVALID_INPUT);
    // Configuration errors.
    cfg.n = GNC_RICCATI_N_MAX + 1U;
    CHECK(gnc_riccati_init(&solver, &cfg, NULL, NULL) == GNC_RICCATI_INIT_BAD_CONFIG);
    CHECK(gnc_riccati_solve(&solver, a, b, q, r, NULL, x, NULL, NULL) == GNC_RICCATI_INVALID_INPUT);  // not initialised
    CHECK_NEAR((double)GNC_RICCATI_SINGULAR, 4.0, 0.0);  // ICD enum values
    CHECK_NEAR((double)GNC_RICCATI_INVALID_INPUT, 5.0, 0.0);
}

static void test_unstabilisable_reports_no_start(void)
{
    // Mode +1 is unstable and not reached by B: no stabilising solution exists.
    const double a[4] = {1, 0, 0, -1};
    const double b[2] = {0, 1};
    const double q[4] = {1, 0, 0, 1};
    const double r[1] = {1};
    double x[4] = {0};
    CHECK(setup(&solver, 2U, 1U, GNC_RICCATI_BACKEND_KLU));
    CHECK(gnc_riccati_solve(&solver, a, b, q, r, NULL, x, NULL, NULL) == GNC_RICCATI_NOT_STABILISABLE);
    CHECK(strcmp(gnc_riccati_status_name(GNC_RICCATI_NOT_STABILISABLE), "not_stabilisable") == 0);
    // With a warm start the solver still cannot certify a stabilising X.
    const double x0[4] = {1, 0, 0, 1};
    const gnc_riccati_status_t st = gnc_riccati_solve(&solver, a, b, q, r, x0, x, NULL, NULL);
    CHECK(st != GNC_RICCATI_CONVERGED);
    // Uncontrollable but stable mode: A Hurwitz lets K0 = 0 start.
    const double as[4] = {-1, 0, 0, -2};
    CHECK(gnc_riccati_solve(&solver, as, b, q, r, NULL, x, NULL, NULL) == GNC_RICCATI_CONVERGED);
    CHECK_NEAR(x[0], 0.5, 1e-12);  // decoupled: -2x + 1 = 0
    CHECK(care_residual(as, b, q, r, x, 2U, 1U) < 1e-13);
}

// A 4-state pair with one mode B cannot reach, hidden by a rotation: T [A11 a12; 0 a22] T',
// B = T [B1; 0]. a22 = +0.5 is not stabilisable (proven: status 3), a22 = -0.5 is, and solves.
static void rotated_pair(double a22, double *a, double *b)
{
    static const double a0[16] = {0.2, 1.0, 0.0, 0.3, -1.0, 0.1, 0.5, -0.2, 0.4, 0.0, -0.3, 0.7, 0.0, 0.0, 0.0, 0.0};
    static const double b0[8] = {1.0, 0.0, 0.0, 1.0, 0.5, -0.5, 0.0, 0.0};
    double a1[16];
    double t[16];
    double tmp[16];
    gnc_mat_copy(a1, a0, 4U, 4U);
    a1[15] = a22;
    // T = rotation by 0.6 rad in planes (0,3) then (1,3): mixes the hidden mode into every state.
    const double c = cos(0.6), s = sin(0.6);
    const double r1[16] = {c, 0, 0, -s, 0, 1, 0, 0, 0, 0, 1, 0, s, 0, 0, c};
    const double r2[16] = {1, 0, 0, 0, 0, c, 0, -s, 0, 0, 1, 0, 0, s, 0, c};
    gnc_mat_mul(t, r2, r1, 4U, 4U, 4U);
    gnc_mat_mul(tmp, t, a1, 4U, 4U, 4U);
    gnc_mat_mul_a_bt(a, tmp, t, 4U, 4U, 4U);
    gnc_mat_mul(b, t, b0, 4U, 4U, 2U);
}

static void test_not_stabilisable_is_proven(void)
{
    double a[16];
    double b[8];
    double q[16];
    double r[4] = {1, 0, 0, 1};
    double x[16];
    gnc_mat_identity(q, 4U);
    for (int be = 0; be < 2; be++) {
        CHECK(setup(&solver, 4U, 2U, (be == 0) ? GNC_RICCATI_BACKEND_KLU : GNC_RICCATI_BACKEND_DENSE));
        gnc_riccati_result_t res;
        rotated_pair(0.5, a, b);
        gnc_mat_zero(x, 4U, 4U);
        CHECK(gnc_riccati_solve(&solver, a, b, q, r, NULL, x, NULL, &res) == GNC_RICCATI_NOT_STABILISABLE);
        CHECK(x[0] == 0.0);  // nothing written
        rotated_pair(-0.5, a, b);
        CHECK(gnc_riccati_solve(&solver, a, b, q, r, NULL, x, NULL, &res) == GNC_RICCATI_CONVERGED);
        CHECK(care_residual(a, b, q, r, x, 4U, 2U) < 1e-12);
        CHECK(res.cl_abscissa_bound < 0.0);
    }
}

static void test_singular_operator(void)
{
    // a = 0 and warm start x0 = 0: Acl = 0, the Lyapunov operator 2 Acl is singular.
    const double a = 0.0, b = 1.0, q = 4.0, r = 1.0, x0 = 0.0;
    double x = -1.0;
    CHECK(setup(&solver, 1U, 1U, GNC_RICCATI_BACKEND_KLU));
    gnc_riccati_config_t cfg = gnc_riccati_config_default(1U, 1U);
    cfg.cold_fallback = false;
    CHECK(gnc_riccati_init(&solver, &cfg, NULL, NULL) == GNC_RICCATI_INIT_OK);
    CHECK(gnc_riccati_solve(&solver, &a, &b, &q, &r, &x0, &x, NULL, NULL) == GNC_RICCATI_SINGULAR);
    CHECK(x == -1.0);
    CHECK(gnc_riccati_counters(&solver).singular == 1U);
    // With the cold fallback the same call recovers through the stabilising start.
    cfg.cold_fallback = true;
    CHECK(gnc_riccati_init(&solver, &cfg, NULL, NULL) == GNC_RICCATI_INIT_OK);
    gnc_riccati_result_t res;
    CHECK(gnc_riccati_solve(&solver, &a, &b, &q, &r, &x0, &x, NULL, &res) == GNC_RICCATI_CONVERGED);
    CHECK(res.cold_retry);
    CHECK_NEAR(x, 2.0, 1e-12);
}

// Deterministic pseudo-random numbers in [-1, 1) (LCG; no rand() in tests either).
static uint32_t lcg_state = 12345U;
static double lcg(void)
{
    lcg_state = lcg_state * 1664525U + 1013904223U;
    return ((double)(lcg_state >> 8) / 8388608.0) - 1.0;
}

static double big_a[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
static double big_b[GNC_RICCATI_N_MAX * GNC_RICCATI_M_MAX];
static double big_q[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
static double big_r[GNC_RICCATI_M_MAX * GNC_RICCATI_M_MAX];
static double big_x[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
static double big_x2[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];

static void random_problem(size_t n, size_t m)
{
    for (size_t i = 0U; i < n * n; i++) {
        big_a[i] = lcg();
    }
    for (size_t i = 0U; i < n * m; i++) {
        big_b[i] = lcg();
    }
    gnc_mat_identity(big_q, n);
    gnc_mat_identity(big_r, m);
    for (size_t i = 0U; i < m; i++) {
        big_r[i * m + i] = 0.5 + 0.25 * (double)i;
    }
}

static void test_max_size_klu_matches_dense(void)
{
    const size_t n = GNC_RICCATI_N_MAX;
    const size_t m = 4U;
    random_problem(n, m);
    gnc_riccati_result_t rk;
    gnc_riccati_result_t rd;
    CHECK(setup(&solver, n, m, GNC_RICCATI_BACKEND_KLU));
    CHECK(setup(&solver2, n, m, GNC_RICCATI_BACKEND_DENSE));
    CHECK(gnc_riccati_solve(&solver, big_a, big_b, big_q, big_r, NULL, big_x, NULL, &rk) == GNC_RICCATI_CONVERGED);
    CHECK(gnc_riccati_solve(&solver2, big_a, big_b, big_q, big_r, NULL, big_x2, NULL, &rd) == GNC_RICCATI_CONVERGED);
    CHECK(care_residual(big_a, big_b, big_q, big_r, big_x, n, m) < 1e-12);
    CHECK(care_residual(big_a, big_b, big_q, big_r, big_x2, n, m) < 1e-12);
    double diff[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    gnc_mat_sub(diff, big_x, big_x2, n, n);
    CHECK(gnc_mat_norm_fro(diff, n, n) <= 1e-9 * gnc_mat_norm_fro(big_x, n, n));
    CHECK(rk.iterations <= 40U);
}

static void test_warm_start_is_cheap_and_allocation_free(void)
{
    const size_t n = 12U;
    const size_t m = 6U;
    random_problem(n, m);
    CHECK(setup(&solver, n, m, GNC_RICCATI_BACKEND_KLU));
    gnc_riccati_result_t res;
    CHECK(gnc_riccati_solve(&solver, big_a, big_b, big_q, big_r, NULL, big_x, NULL, &res) == GNC_RICCATI_CONVERGED);
    CHECK(res.start == GNC_RICCATI_START_SIGN);
    // Perturb A slightly, re-solve from the previous X: few steps, no arena request.
    const gnc_arena_stats_t before = gnc_arena_stats(test_shared_arena());
    uint32_t full = 0U;
    for (int rep = 0; rep < 50; rep++) {
        for (size_t i = 0U; i < n * n; i++) {
            big_a[i] *= 1.0 + 1e-5 * lcg();
        }
        gnc_mat_copy(big_x2, big_x, n, n);
        CHECK(gnc_riccati_solve(&solver, big_a, big_b, big_q, big_r, big_x2, big_x, NULL, &res) == GNC_RICCATI_CONVERGED);
        CHECK(res.warm && (res.start == GNC_RICCATI_START_WARM));
        CHECK((res.iterations <= 4U) && (res.sign_steps == 0U));
        full += res.full_factors;
    }
    CHECK(care_residual(big_a, big_b, big_q, big_r, big_x, n, m) < 1e-12);
    CHECK(full == 0U);
    CHECK(gnc_arena_stats(test_shared_arena()).requests == before.requests);
}

static void test_policies_agree(void)
{
    // Refactor-every-step (classic Newton–Kleinman) and factor reuse give the same X.
    const size_t n = 8U;
    const size_t m = 3U;
    random_problem(n, m);
    gnc_riccati_config_t cfg = gnc_riccati_config_default(n, m);
    cfg.factor_reuse = false;
    CHECK(gnc_riccati_init(&solver, &cfg, NULL, NULL) == GNC_RICCATI_INIT_OK);
    gnc_riccati_result_t r1;
    CHECK(gnc_riccati_solve(&solver, big_a, big_b, big_q, big_r, NULL, big_x, NULL, &r1) == GNC_RICCATI_CONVERGED);
    CHECK(r1.reused_steps == 0U);
    CHECK(setup(&solver2, n, m, GNC_RICCATI_BACKEND_KLU));
    gnc_riccati_result_t r2;
    CHECK(gnc_riccati_solve(&solver2, big_a, big_b, big_q, big_r, NULL, big_x2, NULL, &r2) == GNC_RICCATI_CONVERGED);
    double diff[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    gnc_mat_sub(diff, big_x, big_x2, n, n);
    CHECK(gnc_mat_norm_fro(diff, n, n) <= 1e-10 * gnc_mat_norm_fro(big_x, n, n));
    // A poor warm start (10 X*) needs the exact line search and still converges.
    gnc_mat_scale(big_x2, 10.0, n, n);
    CHECK(gnc_riccati_solve(&solver, big_a, big_b, big_q, big_r, big_x2, big_x, NULL, &r1) == GNC_RICCATI_CONVERGED);
    CHECK(care_residual(big_a, big_b, big_q, big_r, big_x, n, m) < 1e-12);
}

static void test_unreachable_tolerance_stagnates_honestly(void)
{
    // tol below rounding: the iteration stops on stagnation well before max_iter, keeps the best
    // iterate, and reports NOT_CONVERGED with its residual instead of claiming convergence.
    const size_t n = 8U;
    const size_t m = 3U;
    random_problem(n, m);
    gnc_riccati_config_t cfg = gnc_riccati_config_default(n, m);
    cfg.tol = 1e-30;
    CHECK(gnc_riccati_init(&solver, &cfg, NULL, NULL) == GNC_RICCATI_INIT_OK);
    gnc_riccati_result_t res;
    gnc_mat_zero(big_x, n, n);
    CHECK(gnc_riccati_solve(&solver, big_a, big_b, big_q, big_r, NULL, big_x, NULL, &res) == GNC_RICCATI_NOT_CONVERGED);
    CHECK(res.stagnated);
    CHECK(res.iterations < 2U * cfg.max_iter);
    CHECK(isfinite(res.residual) && (res.residual < 1e-13));
    CHECK(big_x[0] == 0.0);
}

void suite_riccati(void)
{
    RUN_TEST(test_scalar_closed_form);
    RUN_TEST(test_double_integrator_lqr);
    RUN_TEST(test_unstable_coupled_needs_stabilising_start);
    RUN_TEST(test_bad_input_statuses);
    RUN_TEST(test_unstabilisable_reports_no_start);
    RUN_TEST(test_singular_operator);
    RUN_TEST(test_not_stabilisable_is_proven);
    RUN_TEST(test_max_size_klu_matches_dense);
    RUN_TEST(test_warm_start_is_cheap_and_allocation_free);
    RUN_TEST(test_policies_agree);
    RUN_TEST(test_unreachable_tolerance_stagnates_honestly);
}
