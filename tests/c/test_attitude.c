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
    cfg.deadband_rad = 0.0;   // the 0.05 deg error is inside the default dead band
    cfg.phase_plane = false;  // the PID's own integral is under test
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


// Inside the dead band (angle AND rate) nothing fires and the integral is frozen; leaving it on
// either condition restores the PID.
static void test_deadband(void)
{
    gnc_attitude_config_t cfg = default_cfg();
    cfg.phase_plane = false;  // the PID's own dead band (the phase plane has its tests in test_phase_plane.c)
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    const double axis[3] = {0.0, 1.0, 0.0};
    double q[4];
    gnc_q_from_axis_angle(axis, 0.8 * cfg.deadband_rad, q);
    const double w_small[3] = {0.0, 0.5 * cfg.deadband_rate_radps, 0.0};
    gnc_attitude_input_t in = input_at(q, w_small);
    gnc_attitude_output_t out;
    gnc_attitude_update(&cfg, &st, &in, &out);
    st.integral[1] = 0.01;  // left from an earlier excursion: cleared, not kept for the next one
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.in_deadband && gnc_v3_norm(out.torque_nm) == 0.0 && st.integral[1] == 0.0);
    const double w_fast[3] = {0.0, 1.2 * cfg.deadband_rate_radps, 0.0};
    in = input_at(q, w_fast);
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(!out.in_deadband && out.torque_nm[1] < 0.0);
    gnc_q_from_axis_angle(axis, 1.2 * cfg.deadband_rad, q);
    in = input_at(q, w_small);
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(!out.in_deadband && out.torque_nm[1] < 0.0);
}

static void test_reference_schedule_has_hysteresis(void)
{
    const gnc_attitude_config_t c = default_cfg();
    // Far / medium / close by the [B21] 5.1 sensor bands; close needs the target attitude.
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_POINTING, 50000.0, false) == GNC_ATT_REF_PROFILE);
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_PROFILE, 5000.0, false) == GNC_ATT_REF_POINTING);
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_POINTING, 100.0, true) == GNC_ATT_REF_RELATIVE);
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_POINTING, 100.0, false) == GNC_ATT_REF_POINTING);
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_RELATIVE, 100.0, false) == GNC_ATT_REF_POINTING);
    // Around 10 km: PROFILE is kept down to 9.9 km and entered only above 10.1 km.
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_PROFILE, 9950.0, false) == GNC_ATT_REF_PROFILE);
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_POINTING, 10050.0, false) == GNC_ATT_REF_POINTING);
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_POINTING, 10150.0, false) == GNC_ATT_REF_PROFILE);
    // Around 1 km, the same for RELATIVE.
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_RELATIVE, 1050.0, true) == GNC_ATT_REF_RELATIVE);
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_POINTING, 950.0, true) == GNC_ATT_REF_POINTING);
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_POINTING, 850.0, true) == GNC_ATT_REF_RELATIVE);
    CHECK(gnc_attitude_select_ref(&c, GNC_ATT_REF_PROFILE, NAN, false) == GNC_ATT_REF_PROFILE);
    gnc_attitude_config_t bad = c;
    bad.close_range_m = bad.far_range_m;
    CHECK(!gnc_attitude_config_ok(&bad));
}

static void test_euler321_round_trip_and_convention(void)
{
    const double e[3] = {0.3, -0.4, 2.5};
    double q[4];
    double back[3];
    gnc_attitude_euler321_to_q(e, q);
    gnc_attitude_q_to_euler321(q, back);
    for (unsigned i = 0U; i < 3U; i++) {
        CHECK_NEAR(back[i], e[i], 1e-14);
    }
    // A pure yaw psi turns the body x axis toward +y_L by psi (passive R3(psi)).
    const double yaw[3] = {0.0, 0.0, 0.5};
    gnc_attitude_euler321_to_q(yaw, q);
    double x_l[3];
    boresight(q, x_l);
    CHECK_NEAR(x_l[0], cos(0.5), 1e-15);
    CHECK_NEAR(x_l[1], sin(0.5), 1e-15);
}

static void test_profile_and_relative_references(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    const double q0[4] = {1.0, 0.0, 0.0, 0.0};
    const double w0[3] = {0.0, 0.0, 0.0};
    gnc_attitude_input_t in = input_at(q0, w0);
    gnc_attitude_output_t out;
    // PROFILE: the given q_d/l, LVLH-fixed, whatever the line of sight.
    in.ref = GNC_ATT_REF_PROFILE;
    const double e[3] = {0.01, 0.02, -0.03};
    gnc_attitude_euler321_to_q(e, in.q_ref);
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.status == GNC_ATT_OK);
    for (unsigned i = 0U; i < 4U; i++) {
        CHECK_NEAR(out.q_d_l[i], in.q_ref[i], 1e-15);
    }
    CHECK(gnc_v3_norm(out.w_d_l) == 0.0);
    // RELATIVE: q_d/l = q_t/l (x) q_d/t, desired rate = the target's, in body axes.
    in.ref = GNC_ATT_REF_RELATIVE;
    const double ax[3] = {0.0, 1.0, 0.0};
    gnc_q_from_axis_angle(ax, 0.02, in.q_t_l);
    gnc_q_identity(in.q_ref);
    gnc_v3_set(in.w_t_l, 1e-4, -2e-4, 3e-4);
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.status == GNC_ATT_OK);
    CHECK_NEAR(out.q_d_l[2], in.q_t_l[2], 1e-15);
    double w_l[3];
    double q_l_t[4];
    gnc_q_conj(in.q_t_l, q_l_t);
    gnc_q_rotate(q_l_t, in.w_t_l, w_l);
    CHECK_NEAR(out.w_d_l[0], w_l[0], 1e-18);  // chaser at identity: body = LVLH axes
    CHECK_NEAR(out.w_d_l[2], w_l[2], 1e-18);
    // Chaser already at the target attitude and rate: no torque but the (zero) integral.
    gnc_attitude_reset(&st);
    gnc_q_copy(in.q_t_l, in.q_c_l);
    gnc_q_rotate(in.q_c_l, w_l, in.w_c_i);  // w_c/i = w_c/l (w_l/i = 0 here), body axes
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK_NEAR(gnc_v3_norm(out.torque_nm), 0.0, 1e-12);
    // A reference that is not a unit quaternion holds the last desired attitude.
    const double held = st.q_d_l[2];
    in.q_ref[0] = 2.0;
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.status == GNC_ATT_BAD_REF && st.q_d_l[2] == held);
}

void suite_attitude(void)
{
    RUN_TEST(test_reference_schedule_has_hysteresis);
    RUN_TEST(test_deadband);
    RUN_TEST(test_euler321_round_trip_and_convention);
    RUN_TEST(test_profile_and_relative_references);
    RUN_TEST(test_pointing_general_and_singular_cases);
    RUN_TEST(test_small_error_is_linear_pd_with_correct_sign);
    RUN_TEST(test_line_of_sight_rate_feed_forward);
    RUN_TEST(test_saturation_keeps_direction_and_freezes_integral);
    RUN_TEST(test_integral_is_clamped);
    RUN_TEST(test_invalid_inputs_give_zero_torque_or_hold);
    RUN_TEST(test_closed_loop_30deg_slew_converges_without_overshoot);
}
