// Unit tests: fixed-size matrix routines (gnc/mat.h).
#include <float.h>
#include <math.h>

#include "check.h"
#include "gnc/mat.h"

void suite_mat(void);

static void test_products_agree(void)
{
    // a 2x3, b 3x2: a b, a' (as 3x2 times ...), a b' checked against hand values.
    const double a[6] = {1, 2, 3, 4, 5, 6};
    const double b[6] = {7, 8, 9, 10, 11, 12};
    double c[9];
    gnc_mat_mul(c, a, b, 2U, 3U, 2U);
    CHECK_NEAR(c[0], 58.0, 0.0);
    CHECK_NEAR(c[1], 64.0, 0.0);
    CHECK_NEAR(c[2], 139.0, 0.0);
    CHECK_NEAR(c[3], 154.0, 0.0);
    // a' a (3x3) via gnc_mat_mul_at_b equals explicit transpose then product.
    double at[6];
    double c2[9];
    gnc_mat_transpose(at, a, 2U, 3U);
    gnc_mat_mul(c, at, a, 3U, 2U, 3U);
    gnc_mat_mul_at_b(c2, a, a, 2U, 3U, 3U);
    for (size_t i = 0U; i < 9U; i++) {
        CHECK_NEAR(c2[i], c[i], 0.0);
    }
    // a b' with b viewed as 2x3.
    gnc_mat_mul_a_bt(c, a, b, 2U, 3U, 2U);
    CHECK_NEAR(c[0], 1 * 7 + 2 * 8 + 3 * 9, 0.0);
    CHECK_NEAR(c[3], 4 * 10 + 5 * 11 + 6 * 12, 0.0);
}

static void test_lu_solves_and_detects_singular(void)
{
    // Needs pivoting (zero leading entry).
    double a[9] = {0, 2, 1, 1, 1, 1, 2, 1, 3};
    const double a0[9] = {0, 2, 1, 1, 1, 1, 2, 1, 3};
    const double x_true[3] = {1.5, -2.0, 0.25};
    double b[3];
    for (size_t i = 0U; i < 3U; i++) {
        b[i] = a0[i * 3U] * x_true[0] + a0[i * 3U + 1U] * x_true[1] + a0[i * 3U + 2U] * x_true[2];
    }
    size_t piv[3];
    CHECK(gnc_mat_lu_factor(a, piv, 3U));
    gnc_mat_lu_solve(a, piv, b, 3U);
    for (size_t i = 0U; i < 3U; i++) {
        CHECK_NEAR(b[i], x_true[i], 1e-14);
    }
    double s[4] = {1, 2, 2, 4};
    CHECK(!gnc_mat_lu_factor(s, piv, 2U));
    double nan_m[4] = {1, 0, 0, NAN};
    CHECK(!gnc_mat_lu_factor(nan_m, piv, 2U));
}

static void test_cholesky(void)
{
    double a[9] = {4, 12, -16, 12, 37, -43, -16, -43, 98};
    CHECK(gnc_mat_chol_factor(a, 3U));
    // Known factor: L = [2 0 0; 6 1 0; -8 5 3].
    CHECK_NEAR(a[0], 2.0, 1e-15);
    CHECK_NEAR(a[3], 6.0, 1e-15);
    CHECK_NEAR(a[4], 1.0, 1e-14);
    CHECK_NEAR(a[6], -8.0, 1e-14);
    CHECK_NEAR(a[7], 5.0, 1e-14);
    CHECK_NEAR(a[8], 3.0, 1e-14);
    CHECK_NEAR(a[1], 0.0, 0.0);
    double b[3] = {1, 2, 3};
    gnc_mat_chol_solve(a, b, 3U);
    // Check A x = b with the original matrix.
    const double a0[9] = {4, 12, -16, 12, 37, -43, -16, -43, 98};
    for (size_t i = 0U; i < 3U; i++) {
        const double r = a0[i * 3U] * b[0] + a0[i * 3U + 1U] * b[1] + a0[i * 3U + 2U] * b[2];
        CHECK_NEAR(r, (double)(i + 1U), 1e-12);
    }
    double indef[4] = {1, 2, 2, 1};
    CHECK(!gnc_mat_chol_factor(indef, 2U));
}

static void test_norms_and_checks(void)
{
    const double a[4] = {3, -4, 0, 0};
    CHECK_NEAR(gnc_mat_norm_fro(a, 2U, 2U), 5.0, 1e-15);
    CHECK_NEAR(gnc_mat_norm_inf(a, 2U, 2U), 7.0, 0.0);
    // Scaled norm: no overflow near DBL_MAX.
    const double big[2] = {DBL_MAX / 2.0, DBL_MAX / 2.0};
    CHECK(isfinite(gnc_mat_norm_fro(big, 1U, 2U)));
    CHECK_NEAR(gnc_mat_norm_fro(big, 1U, 2U) / (DBL_MAX / 2.0), sqrt(2.0), 1e-15);
    const double bad[3] = {1.0, INFINITY, 0.0};
    CHECK(!gnc_mat_all_finite(bad, 3U));
    CHECK(gnc_mat_all_finite(a, 4U));
    const double nanm[2] = {1.0, NAN};
    CHECK(isnan(gnc_mat_norm_fro(nanm, 1U, 2U)));
    double s[4] = {1, 2, 4, 1};
    CHECK_NEAR(gnc_mat_max_asymmetry(s, 2U), 2.0, 0.0);
    gnc_mat_symmetrize(s, 2U);
    CHECK_NEAR(gnc_mat_max_asymmetry(s, 2U), 0.0, 0.0);
    CHECK_NEAR(s[1], 3.0, 0.0);
    CHECK_NEAR(gnc_mat_dot(a, a, 4U), 25.0, 0.0);
}

void suite_mat(void)
{
    RUN_TEST(test_products_agree);
    RUN_TEST(test_lu_solves_and_detects_singular);
    RUN_TEST(test_cholesky);
    RUN_TEST(test_norms_and_checks);
}
