// Unit tests: 3-vectors and 3x3 matrices.
#include <math.h>

#include "check.h"
#include "gnc/vec3.h"

void suite_vec3(void);

static void test_cross_is_right_handed_and_alias_safe(void)
{
    const double x[3] = {1.0, 0.0, 0.0};
    const double y[3] = {0.0, 1.0, 0.0};
    double z[3];
    gnc_v3_cross(x, y, z);
    CHECK(z[0] == 0.0 && z[1] == 0.0 && z[2] == 1.0);
    double a[3] = {1.0, 2.0, 3.0};
    const double b[3] = {-2.0, 0.5, 4.0};
    double want[3];
    gnc_v3_cross(a, b, want);
    gnc_v3_cross(a, b, a);  // output aliases an input
    CHECK(a[0] == want[0] && a[1] == want[1] && a[2] == want[2]);
    CHECK_NEAR(gnc_v3_dot(want, b), 0.0, 1e-15);
}

static void test_normalize_degenerate(void)
{
    const double zero[3] = {0.0, 0.0, 0.0};
    double out[3] = {9.0, 9.0, 9.0};
    CHECK(!gnc_v3_normalize(zero, 1e-12, out));
    CHECK(out[0] == 0.0 && out[1] == 0.0 && out[2] == 0.0);
    const double nan3[3] = {NAN, 0.0, 0.0};
    CHECK(!gnc_v3_normalize(nan3, 1e-12, out));
    CHECK(!gnc_v3_is_finite(nan3));
    const double v[3] = {3.0, 0.0, 4.0};
    CHECK(gnc_v3_normalize(v, 1e-12, out));
    CHECK_NEAR(out[0], 0.6, 2e-16);
    CHECK_NEAR(out[2], 0.8, 2e-16);
}

static void test_matrix_products(void)
{
    const gnc_mat3_t a = {{{1.0, 2.0, 3.0}, {4.0, 5.0, 6.0}, {7.0, 8.0, 10.0}}};
    const double v[3] = {1.0, -1.0, 2.0};
    gnc_mat3_t at;
    double av[3];
    double atv[3];
    double atv2[3];
    gnc_m3_transpose(&a, &at);
    gnc_m3_mul_v3(&a, v, av);
    CHECK(av[0] == 5.0 && av[1] == 11.0 && av[2] == 19.0);
    gnc_m3_tmul_v3(&a, v, atv);
    gnc_m3_mul_v3(&at, v, atv2);
    CHECK(atv[0] == atv2[0] && atv[1] == atv2[1] && atv[2] == atv2[2]);
    gnc_mat3_t p;
    gnc_m3_mul(&a, &at, &p);  // A A^T is symmetric
    CHECK(p.m[0][1] == p.m[1][0] && p.m[0][2] == p.m[2][0] && p.m[1][2] == p.m[2][1]);
    CHECK(p.m[0][0] == 14.0);
    gnc_m3_mul(&a, &at, &at);  // output aliases an input
    CHECK(gnc_m3_max_abs_diff(&at, &p) == 0.0);
}

void suite_vec3(void)
{
    RUN_TEST(test_cross_is_right_handed_and_alias_safe);
    RUN_TEST(test_normalize_degenerate);
    RUN_TEST(test_matrix_products);
}
