// Unit tests: scalar-first Hamilton passive quaternions (seed notes G1 identities).
#include <math.h>

#include "check.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"

void suite_quat(void);

static const double PI = 3.14159265358979323846;

// A deterministic spread of unit quaternions (no rand in tests either: failures must reproduce).
static void sample_q(unsigned k, double q[4])
{
    const double raw[4] = {cos(0.7 * k + 0.1), sin(1.3 * k + 0.2), cos(2.9 * k + 0.3) * 0.8, sin(0.37 * k) - 0.2};
    CHECK(gnc_q_normalize(raw, q));
}


static void test_dcm_is_b20_passive_matrix(void)
{
    // 30 deg about z: a frame rotation, so R maps Y components to X components with +sin in (0,1).
    const double z[3] = {0.0, 0.0, 1.0};
    double q[4];
    gnc_mat3_t r;
    gnc_q_from_axis_angle(z, PI / 6.0, q);
    gnc_q_to_dcm(q, &r);
    CHECK_NEAR(r.m[0][0], cos(PI / 6.0), 1e-15);
    CHECK_NEAR(r.m[0][1], sin(PI / 6.0), 1e-15);
    CHECK_NEAR(r.m[1][0], -sin(PI / 6.0), 1e-15);
    CHECK_NEAR(r.m[2][2], 1.0, 1e-15);
    // The Y-frame x axis seen in X axes: rotated by -30 deg.
    const double ex[3] = {1.0, 0.0, 0.0};
    double v[3];
    gnc_q_rotate(q, ex, v);
    CHECK_NEAR(v[0], cos(PI / 6.0), 1e-15);
    CHECK_NEAR(v[1], -sin(PI / 6.0), 1e-15);
}

static void test_composition_reverses_dcm_order(void)
{
    for (unsigned k = 0U; k < 50U; k++) {
        double qa[4];
        double qb[4];
        double qab[4];
        gnc_mat3_t ra;
        gnc_mat3_t rb;
        gnc_mat3_t rab;
        gnc_mat3_t rbra;
        sample_q(k, qa);
        sample_q(k + 101U, qb);
        gnc_q_mul(qa, qb, qab);
        gnc_q_to_dcm(qa, &ra);
        gnc_q_to_dcm(qb, &rb);
        gnc_q_to_dcm(qab, &rab);
        gnc_m3_mul(&rb, &ra, &rbra);
        CHECK(gnc_m3_max_abs_diff(&rab, &rbra) < 1e-14);  // R(qa (x) qb) = R(qb) R(qa)
    }
}

static void test_rotate_matches_dcm_and_dcm_round_trip(void)
{
    const double v[3] = {0.3, -1.2, 2.5};
    for (unsigned k = 0U; k < 50U; k++) {
        double q[4];
        gnc_mat3_t r;
        double v1[3];
        double v2[3];
        double back[4];
        sample_q(k, q);
        gnc_q_to_dcm(q, &r);
        gnc_q_rotate(q, v, v1);
        gnc_m3_mul_v3(&r, v, v2);
        CHECK(fabs(v1[0] - v2[0]) + fabs(v1[1] - v2[1]) + fabs(v1[2] - v2[2]) < 1e-14);
        gnc_mat3_t rt;
        gnc_mat3_t rrt;
        const gnc_mat3_t eye = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
        gnc_m3_transpose(&r, &rt);
        gnc_m3_mul(&r, &rt, &rrt);
        CHECK(gnc_m3_max_abs_diff(&rrt, &eye) < 1e-14);
        gnc_q_from_dcm(&r, back);
        CHECK(back[0] >= 0.0);
        CHECK(fabs(back[0] - q[0]) + fabs(back[1] - q[1]) + fabs(back[2] - q[2]) + fabs(back[3] - q[3]) < 1e-14);
    }
    // Every Shepperd branch: 180 deg about each axis and near-identity.
    const double axes[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.6, 0.0, 0.8}};
    for (unsigned a = 0U; a < 4U; a++) {
        double q[4];
        gnc_mat3_t r;
        double back[4];
        gnc_q_from_axis_angle(axes[a], PI, q);
        gnc_q_to_dcm(q, &r);
        gnc_q_from_dcm(&r, back);
        CHECK_NEAR(fabs(back[1 + (a % 3U)]), fabs(q[1 + (a % 3U)]), 1e-15);
        CHECK_NEAR(gnc_q_angle(back), PI, 1e-15);
    }
}

static void test_relative_attitude_and_composition(void)
{
    for (unsigned k = 0U; k < 20U; k++) {
        double q_t_l[4];
        double q_c_l[4];
        double q_c_t[4];
        double back[4];
        sample_q(k, q_t_l);
        sample_q(k + 7U, q_c_l);
        gnc_q_relative(q_t_l, q_c_l, q_c_t);
        gnc_q_mul(q_t_l, q_c_t, back);  // q_c/l = q_t/l (x) q_c/t
        CHECK(fabs(back[0] - q_c_l[0]) + fabs(back[1] - q_c_l[1]) + fabs(back[2] - q_c_l[2]) + fabs(back[3] - q_c_l[3]) < 1e-14);
        // And it is a frame chain: R_ct = R_cl R_tl^T.
        gnc_mat3_t r_cl;
        gnc_mat3_t r_tl;
        gnc_mat3_t r_ct;
        gnc_mat3_t r_lt;
        gnc_mat3_t chain;
        gnc_q_to_dcm(q_c_l, &r_cl);
        gnc_q_to_dcm(q_t_l, &r_tl);
        gnc_q_to_dcm(q_c_t, &r_ct);
        gnc_m3_transpose(&r_tl, &r_lt);
        gnc_m3_mul(&r_cl, &r_lt, &chain);
        CHECK(gnc_m3_max_abs_diff(&chain, &r_ct) < 1e-14);
    }
}

static void test_kinematics_matches_exact_constant_rate_motion(void)
{
    // Constant body rate w: q(t) = q0 (x) [cos(|w|t/2); w_hat sin(|w|t/2)]; compare with a central difference.
    const double w[3] = {0.02, -0.05, 0.11};
    const double wn = gnc_v3_norm(w);
    double wh[3];
    CHECK(gnc_v3_normalize(w, 1e-12, wh));
    double q0[4];
    sample_q(3U, q0);
    const double t = 4.0;
    const double h = 1e-4;
    double qp[4];
    double qm[4];
    double qt[4];
    double step[4];
    gnc_q_from_axis_angle(wh, wn * (t + h), step);
    gnc_q_mul(q0, step, qp);
    gnc_q_from_axis_angle(wh, wn * (t - h), step);
    gnc_q_mul(q0, step, qm);
    gnc_q_from_axis_angle(wh, wn * t, step);
    gnc_q_mul(q0, step, qt);
    double qdot[4];
    gnc_q_derivative(qt, w, qdot);
    for (unsigned i = 0U; i < 4U; i++) {
        CHECK_NEAR(qdot[i], (qp[i] - qm[i]) / (2.0 * h), 1e-9);
    }
}

static void test_normalize_sign_and_degenerate(void)
{
    const double neg[4] = {-2.0, 0.0, 0.0, 0.0};
    double q[4];
    CHECK(gnc_q_normalize(neg, q));
    CHECK(q[0] == 1.0);
    const double zero[4] = {0.0, 0.0, 0.0, 0.0};
    CHECK(!gnc_q_normalize(zero, q));
    CHECK(q[0] == 1.0 && q[1] == 0.0);
    const double bad[4] = {NAN, 0.0, 0.0, 0.0};
    CHECK(!gnc_q_normalize(bad, q));
    CHECK(gnc_q_is_finite(q));
    const double near_pi[4] = {-1e-9, 1.0, 0.0, 0.0};
    gnc_q_positive(near_pi, q);
    CHECK(q[0] > 0.0 && q[1] == -1.0);
    CHECK_NEAR(gnc_q_angle(q), PI, 1e-8);
}

void suite_quat(void)
{
    RUN_TEST(test_dcm_is_b20_passive_matrix);
    RUN_TEST(test_composition_reverses_dcm_order);
    RUN_TEST(test_rotate_matches_dcm_and_dcm_round_trip);
    RUN_TEST(test_relative_attitude_and_composition);
    RUN_TEST(test_kinematics_matches_exact_constant_rate_motion);
    RUN_TEST(test_normalize_sign_and_degenerate);
}
