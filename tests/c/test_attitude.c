// Unit tests: quaternion PID target pointing (G22): desired attitude and its singular cases,
// saturation, anti-windup, invalid inputs, and a closed-loop 30 deg slew of a rigid body.
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "g9_layout.h"
#include "gnc/alloc.h"
#include "gnc/attitude.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"

void suite_attitude(void);

static const double PI = 3.14159265358979323846;
static const double INERTIA[3] = {1100.0, 600.0, 600.0};  // 1e3 diag(1.1, 0.6, 0.6) kg m^2 (G8)
static const double TORQUE_MAX[3] = {60.0, 30.0, 30.0};   // G9 layout authority [N.m]

static gnc_attitude_config_t default_cfg(void)
{
    gnc_attitude_config_t cfg;
    gnc_attitude_default_config(&cfg, INERTIA, TORQUE_MAX, 0.5);
    return cfg;
}

// Body x of the desired frame, in LVLH axes.
static void boresight(const double q_d_l[4], double x_l[3])
{
    gnc_mat3_t r;
    const double ex[3] = {1.0, 0.0, 0.0};
    gnc_q_to_dcm(q_d_l, &r);
    gnc_m3_tmul_v3(&r, ex, x_l);
}

static void test_pointing_general_and_singular_cases(void)
{
    double q[4];
    double x[3];
    const double rho[3] = {-300.0, 120.0, 45.0};
    CHECK(gnc_attitude_pointing(rho, 1.0, 1e-9, q));
    boresight(q, x);
    const double n = gnc_v3_norm(rho);
    for (unsigned k = 0U; k < 3U; k++) {
        CHECK_NEAR(x[k], -rho[k] / n, 1e-14);
    }
    CHECK(q[0] >= 0.0);
    CHECK_NEAR(q[1], 0.0, 1e-15);  // minimal rotation: axis i x l has no x component (zero roll)
    // Nominal V-bar approach from behind: rho = [-d, 0, 0], l = +i: the [B21] formula is 0/0 here.
    const double vbar[3] = {-100.0, 0.0, 0.0};
    CHECK(gnc_attitude_pointing(vbar, 1.0, 1e-9, q));
    CHECK(q[0] == 1.0 && q[1] == 0.0 && q[2] == 0.0 && q[3] == 0.0);
    // Nearly on V-bar: continuous with the singular branch.
    const double near_vbar[3] = {-100.0, 1e-6, 0.0};
    CHECK(gnc_attitude_pointing(near_vbar, 1.0, 1e-9, q));
    CHECK_NEAR(gnc_q_angle(q), 1e-8, 1e-12);
    // Target straight ahead on +V-bar (l = -i): 180 deg turn, still points at it.
    const double ahead[3] = {250.0, 0.0, 0.0};
    CHECK(gnc_attitude_pointing(ahead, 1.0, 1e-9, q));
    boresight(q, x);
    CHECK_NEAR(x[0], -1.0, 1e-15);
    CHECK(gnc_q_is_finite(q));
    // No line of sight: too close, or not finite: false and q untouched.
    double held[4] = {0.5, 0.5, 0.5, 0.5};
    const double close[3] = {0.2, 0.3, 0.0};
    const double bad[3] = {NAN, 1.0, 0.0};
    CHECK(!gnc_attitude_pointing(close, 1.0, 1e-9, held));
    CHECK(!gnc_attitude_pointing(bad, 1.0, 1e-9, held));
    CHECK(held[0] == 0.5 && held[3] == 0.5);
}

static gnc_attitude_input_t input_at(const double q_c_l[4], const double w[3])
{
    gnc_attitude_input_t in;
    memset(&in, 0, sizeof in);
    gnc_v3_set(in.rho_m, -100.0, 0.0, 0.0);  // desired attitude = identity
    gnc_q_copy(q_c_l, in.q_c_l);
    gnc_v3_copy(w, in.w_c_i);
    in.rho_valid = true;
    in.rho_dot_valid = true;
    in.att_valid = true;
    in.rate_valid = true;
    return in;
}

static void test_small_error_is_linear_pd_with_correct_sign(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    const double axis[3] = {0.0, 0.0, 1.0};
    double q[4];
    gnc_q_from_axis_angle(axis, 0.2 * PI / 180.0, q);  // chaser yawed +0.2 deg
    const double w[3] = {0.0, 0.0, 0.001};
    const gnc_attitude_input_t in = input_at(q, w);
    gnc_attitude_output_t out;
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.status == GNC_ATT_OK && !out.saturated);
    CHECK_NEAR(out.q_e[3], q[3], 1e-15);
    CHECK_NEAR(out.torque_nm[2], -(cfg.kp[2] * q[3]) - (cfg.kd[2] * 0.001), 1e-12);  // restoring
    CHECK(out.torque_nm[2] < 0.0);
    CHECK_NEAR(out.torque_nm[0], 0.0, 1e-12);
    CHECK(st.integral[2] > 0.0);  // inside the 2 deg zone: integrating
}

static void test_line_of_sight_rate_feed_forward(void)
{
    // Chaser at -100 m on V-bar moving +y at 1 m/s: the line of sight (+x) turns toward -y, i.e.
    // about -z at |v|/r = 0.01 rad/s. Tracking that rate exactly needs no torque; at rest the law
    // pushes toward it.
    const gnc_attitude_config_t cfg = default_cfg();
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    const double q0[4] = {1.0, 0.0, 0.0, 0.0};
    const double w_track[3] = {0.0, 0.0, -0.01};
    gnc_attitude_input_t in = input_at(q0, w_track);
    gnc_v3_set(in.rho_dot_mps, 0.0, 1.0, 0.0);
    gnc_attitude_output_t out;
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK_NEAR(out.w_d_l[2], -0.01, 1e-15);
    CHECK_NEAR(gnc_v3_norm(out.torque_nm), 0.0, 1e-12);
    gnc_v3_set(in.w_c_i, 0.0, 0.0, 0.0);
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK_NEAR(out.torque_nm[2], -cfg.kd[2] * 0.01, 1e-12);
    in.rho_dot_valid = false;  // no velocity: no feed-forward
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.w_d_l[2] == 0.0 && out.torque_nm[2] == 0.0);
}

static void test_saturation_keeps_direction_and_freezes_integral(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    const double axis[3] = {0.0, 0.6, 0.8};
    double q[4];
    gnc_q_from_axis_angle(axis, 30.0 * PI / 180.0, q);
    const double w0[3] = {0.0, 0.0, 0.0};
    const gnc_attitude_input_t in = input_at(q, w0);
    gnc_attitude_output_t out;
    for (int k = 0; k < 50; k++) {
        gnc_attitude_update(&cfg, &st, &in, &out);
    }
    CHECK(out.saturated);
    CHECK(fabs(out.torque_nm[1]) <= 30.0 && fabs(out.torque_nm[2]) <= 30.0 + 1e-12);
    CHECK_NEAR(fabs(out.torque_nm[2]), 30.0, 1e-9);  // the larger axis sits on its limit
    CHECK_NEAR(out.torque_nm[1] / out.torque_nm[2], 0.6 / 0.8, 1e-12);  // direction kept
    CHECK(st.integral[0] == 0.0 && st.integral[1] == 0.0 && st.integral[2] == 0.0);  // no windup
}

static void test_integral_is_clamped(void)
{
    gnc_attitude_config_t cfg = default_cfg();
    cfg.integral_zone = 1.0;  // integrate everywhere to drive the clamp
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    const double axis[3] = {1.0, 0.0, 0.0};
    double q[4];
    gnc_q_from_axis_angle(axis, 0.05 * PI / 180.0, q);  // small constant error, never saturates
    const double w0[3] = {0.0, 0.0, 0.0};
    const gnc_attitude_input_t in = input_at(q, w0);
    gnc_attitude_output_t out;
    for (int k = 0; k < 200000; k++) {
        gnc_attitude_update(&cfg, &st, &in, &out);
        if (out.saturated) {
            break;
        }
    }
    CHECK(st.integral[0] <= cfg.integral_max[0]);
    CHECK_NEAR(cfg.ki[0] * st.integral[0], 0.5 * TORQUE_MAX[0], 1e-9);  // clamp = half authority
}

static void test_invalid_inputs_give_zero_torque_or_hold(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    const double axis[3] = {0.0, 1.0, 0.0};
    double q[4];
    gnc_q_from_axis_angle(axis, 0.3, q);
    const double w0[3] = {0.0, 0.0, 0.0};
    gnc_attitude_input_t in = input_at(q, w0);
    gnc_attitude_output_t out;
    gnc_v3_set(in.rho_m, -100.0, 50.0, 0.0);
    gnc_attitude_update(&cfg, &st, &in, &out);
    double held[4];
    gnc_q_copy(out.q_d_l, held);
    in.rho_valid = false;  // position lost: hold the last desired attitude, keep controlling
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.status == GNC_ATT_HOLD_LOS);
    CHECK(memcmp(out.q_d_l, held, sizeof held) == 0);
    CHECK(gnc_v3_norm(out.torque_nm) > 0.0);
    in.rate_valid = false;  // no gyro: no torque
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.status == GNC_ATT_NO_ATTITUDE);
    CHECK(out.torque_nm[0] == 0.0 && out.torque_nm[1] == 0.0 && out.torque_nm[2] == 0.0);
    in.rate_valid = true;
    in.q_c_l[2] = NAN;  // a NaN measurement never reaches the torque
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.status == GNC_ATT_NO_ATTITUDE && gnc_v3_is_finite(out.torque_nm));
}

// Rigid body: I w' = N - w x I w, q' = 1/2 q (x) [0; w]; RK4 with the thrusters switching
// at their on-time ends (breakpoints), no LVLH rotation (w_l/i = 0).
static void rigid_body_step(double q[4], double w[3], const double n[3], double h)
{
    double kq[4][4];
    double kw[4][3];
    double qs[4];
    double ws[3];
    const double c[4] = {0.0, 0.5, 0.5, 1.0};
    for (int s = 0; s < 4; s++) {
        for (int i = 0; i < 4; i++) {
            qs[i] = q[i] + ((s > 0) ? (c[s] * h * kq[s - 1][i]) : 0.0);
        }
        for (int i = 0; i < 3; i++) {
            ws[i] = w[i] + ((s > 0) ? (c[s] * h * kw[s - 1][i]) : 0.0);
        }
        gnc_q_derivative(qs, ws, kq[s]);
        const double iw[3] = {INERTIA[0] * ws[0], INERTIA[1] * ws[1], INERTIA[2] * ws[2]};
        double gyro[3];
        gnc_v3_cross(ws, iw, gyro);
        for (int i = 0; i < 3; i++) {
            kw[s][i] = (n[i] - gyro[i]) / INERTIA[i];
        }
    }
    for (int i = 0; i < 4; i++) {
        q[i] += (h / 6.0) * (kq[0][i] + (2.0 * kq[1][i]) + (2.0 * kq[2][i]) + kq[3][i]);
    }
    for (int i = 0; i < 3; i++) {
        w[i] += (h / 6.0) * (kw[0][i] + (2.0 * kw[1][i]) + (2.0 * kw[2][i]) + kw[3][i]);
    }
    (void)gnc_q_normalize(q, q);
}

static void propagate_period(double q[4], double w[3], const uint16_t on_ticks[GNC_ALLOC_THRUSTERS])
{
    // 0.5 s in 4000 ticks of 0.125 ms; the torque is constant between tick boundaries where a thruster stops.
    unsigned t = 0U;
    while (t < 4000U) {
        unsigned next = 4000U;
        for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
            if ((on_ticks[j] > t) && (on_ticks[j] < next)) {
                next = on_ticks[j];
            }
        }
        double on[GNC_ALLOC_THRUSTERS];
        for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
            on[j] = (on_ticks[j] > t) ? 1.0 : 0.0;
        }
        double wrench[GNC_ALLOC_DOF];
        g9_wrench(on, wrench);
        const unsigned span = next - t;
        const unsigned steps = (span + 79U) / 80U;  // <= 10 ms RK4 steps
        for (unsigned s = 0U; s < steps; s++) {
            rigid_body_step(q, w, &wrench[3], (span * GNC_ALLOC_TICK_S) / steps);
        }
        t = next;
    }
}

static void closed_loop_slew(const double axis[3], double *worst_overshoot_deg, unsigned *settle_cycle,
                             double *final_deg)
{
    const gnc_attitude_config_t cfg = default_cfg();
    const gnc_alloc_config_t acfg = {0.5, 0.005};
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    double a[3];
    (void)gnc_v3_normalize(axis, 1e-12, a);
    double q[4];
    double w[3] = {0.0, 0.0, 0.0};
    gnc_q_from_axis_angle(a, 30.0 * PI / 180.0, q);
    *worst_overshoot_deg = 0.0;
    *settle_cycle = 0U;
    for (unsigned k = 0U; k < 240U; k++) {
        const gnc_attitude_input_t in = input_at(q, w);
        gnc_attitude_output_t out;
        gnc_attitude_update(&cfg, &st, &in, &out);
        const double tau[GNC_ALLOC_DOF] = {0.0, 0.0, 0.0, out.torque_nm[0], out.torque_nm[1], out.torque_nm[2]};
        gnc_alloc_output_t alloc;
        (void)gnc_alloc_run(&G9_TABLE, &acfg, tau, &alloc);
        propagate_period(q, w, alloc.on_ticks);
        const double err = gnc_q_angle(q) * 180.0 / PI;
        const double along = 2.0 * asin(fmax(-1.0, fmin(1.0, (q[1] * a[0]) + (q[2] * a[1]) + (q[3] * a[2])))) * 180.0 / PI;
        *worst_overshoot_deg = fmax(*worst_overshoot_deg, -along);  // past zero along the slew axis
        if (err >= 0.5) {
            *settle_cycle = k + 1U;
        }
        *final_deg = err;
    }
}

static void test_closed_loop_30deg_slew_converges_without_overshoot(void)
{
    const double axes[4][3] = {{0.0, 1.0, 0.0}, {0.0, 0.6, 0.8}, {1.0, 0.0, 0.0}, {1.0, 1.0, 1.0}};
    for (unsigned i = 0U; i < 4U; i++) {
        double overshoot;
        double final_deg;
        unsigned settle;
        closed_loop_slew(axes[i], &overshoot, &settle, &final_deg);
        CHECK(settle <= 200U);  // below 0.5 deg for good within 100 s
        CHECK(final_deg < 0.5);
        CHECK(overshoot < 0.5);  // < 2 % of the 30 deg slew
        printf("  attitude slew axis %u: settle %u cycles, overshoot %.3f deg, final %.3f deg\n", i, settle, overshoot,
               final_deg);
    }
}

void suite_attitude(void)
{
    RUN_TEST(test_pointing_general_and_singular_cases);
    RUN_TEST(test_small_error_is_linear_pd_with_correct_sign);
    RUN_TEST(test_line_of_sight_rate_feed_forward);
    RUN_TEST(test_saturation_keeps_direction_and_freezes_integral);
    RUN_TEST(test_integral_is_clamped);
    RUN_TEST(test_invalid_inputs_give_zero_torque_or_hold);
    RUN_TEST(test_closed_loop_30deg_slew_converges_without_overshoot);
}
