// Unit tests: the minimum-impulse phase-plane attitude law (gnc/attitude.h): the impulse bit from the
// flight's thruster model, the dead bands from the sensor bands, the switching logic, the limit cycle
// of a double integrator against its analytic period and amplitude (modelled and ideal valves, and a
// constant disturbance), and the hand-over to and from the PID.
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "gnc/alloc.h"
#include "gnc/attitude.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"
#include "vehicle_params.h"

void suite_phase_plane(void);

static const double PI = 3.14159265358979323846;
static const double DT = 0.5;
static const double INERTIA[3] = {GNC_VEHICLE_INERTIA_X_KGM2, GNC_VEHICLE_INERTIA_Y_KGM2, GNC_VEHICLE_INERTIA_Z_KGM2};

static gnc_attitude_config_t default_cfg(void)
{
    const double tmax[3] = {30.0, 30.0, 30.0};
    gnc_attitude_config_t cfg;
    gnc_attitude_default_config(&cfg, INERTIA, tmax, DT);
    return cfg;
}

// Chaser rotated by theta about body axis `axis` with rate w about it; POINTING at a target straight
// ahead on V-bar (desired attitude = identity, no line-of-sight rate).
static gnc_attitude_input_t axis_input(unsigned axis, double theta, double w)
{
    gnc_attitude_input_t in;
    memset(&in, 0, sizeof in);
    double e[3] = {0.0, 0.0, 0.0};
    e[axis] = 1.0;
    gnc_q_from_axis_angle(e, theta, in.q_c_l);
    gnc_q_positive(in.q_c_l, in.q_c_l);
    in.w_c_i[axis] = w;
    gnc_v3_set(in.rho_m, -100.0, 0.0, 0.0);
    in.ref = GNC_ATT_REF_POINTING;
    in.rho_valid = true;
    in.rho_dot_valid = true;
    in.att_valid = true;
    in.rate_valid = true;
    return in;
}

static double eta_min_pulse(void)
{
    // [B21] eq 26 written out here (not through the flight function) with the vehicle's constants.
    const double t_on = GNC_VEHICLE_THRUSTER_MIN_ON_S;
    const double t_off = DT - t_on;
    return exp(-GNC_VEHICLE_THRUSTER_EFF_C1 / ((1000.0 * t_on) + (GNC_VEHICLE_THRUSTER_EFF_C2 / (1000.0 * t_off))));
}

// The impulse bit is eta(t_min) x the torque of the thrusters the LUT fires x t_min, and the pulse
// command makes exactly those thrusters fire for exactly t_min: checked through the flight's own
// allocation and realised-wrench model.
static void test_impulse_bit_is_the_flight_thruster_model(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    const double eta = eta_min_pulse();
    CHECK_NEAR(eta, 0.6096, 1e-4);  // the documented 0.61 at 10 ms
    // G9 layout: x by 4 tangential thrusters at 1.5 m, y and z by 2 axial thrusters at 1.5 m (10 N each).
    const double pair_torque[3] = {4.0 * 10.0 * 1.5, 2.0 * 10.0 * 1.5, 2.0 * 10.0 * 1.5};
    const gnc_alloc_config_t acfg = {DT, GNC_VEHICLE_THRUSTER_MIN_ON_S};
    const unsigned min_ticks = (unsigned)floor((GNC_VEHICLE_THRUSTER_MIN_ON_S / GNC_ALLOC_TICK_S) + 0.5);
    for (unsigned i = 0U; i < 3U; i++) {
        CHECK_NEAR(cfg.impulse_bit_nms[i], eta * pair_torque[i] * GNC_VEHICLE_THRUSTER_MIN_ON_S, 1e-12);
        for (int sign = -1; sign <= 1; sign += 2) {
            double tau[GNC_ALLOC_DOF] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
            tau[3U + i] = (double)sign * cfg.pulse_torque_nm[i];
            gnc_alloc_output_t out;
            (void)gnc_alloc_run(gnc_alloc_flight_table(), &acfg, tau, &out);
            unsigned firing = 0U;
            for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
                CHECK((out.on_ticks[j] == 0U) || (out.on_ticks[j] == min_ticks));
                firing += (out.on_ticks[j] != 0U) ? 1U : 0U;
            }
            CHECK(firing == ((i == 0U) ? 4U : 2U));
            double f[3];
            double n[3];
            gnc_alloc_realised(gnc_alloc_flight_geometry(), out.on_ticks, DT, f, n);
            CHECK_NEAR(n[i] * DT, (double)sign * cfg.impulse_bit_nms[i], 1e-12);  // the modelled impulse is delivered
            CHECK(gnc_v3_norm(f) < 1e-12);                                       // a pure torque
        }
    }
}

static void test_dead_bands_follow_the_sensor_bands(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    const double deg = PI / 180.0;
    // (half field - 3 l/R - l/2R) / 2 with a 512 px half field of 50 urad pixels and l = 5 m.
    const double half_field = 512.0 * GNC_VEHICLE_ANG_PX_RAD;
    const double far = 0.5 * (half_field - (3.5 * 5.0 / 10000.0));
    const double medium = 0.5 * (half_field - (3.5 * 5.0 / 1000.0));
    CHECK_NEAR(cfg.pp_deadband_rad[GNC_ATT_REF_PROFILE], far, 1e-15);
    CHECK_NEAR(cfg.pp_deadband_rad[GNC_ATT_REF_POINTING], medium, 1e-15);
    CHECK_NEAR(cfg.pp_deadband_rad[GNC_ATT_REF_RELATIVE], 1.0 * deg, 1e-15);
    CHECK_NEAR(far / deg, 0.683, 1e-3);
    CHECK_NEAR(medium / deg, 0.232, 1e-3);
    CHECK(gnc_attitude_config_ok(&cfg));
}

// One cycle of the law at (theta, w) about `axis` from a fresh state already in the phase plane.
static int pulse_at(const gnc_attitude_config_t *cfg, unsigned axis, double theta, double w)
{
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    st.phase_plane = true;
    const gnc_attitude_input_t in = axis_input(axis, theta, w);
    gnc_attitude_output_t out;
    gnc_attitude_update(cfg, &st, &in, &out);
    CHECK(out.phase_plane && st.phase_plane);
    CHECK_NEAR(out.torque_nm[axis], (double)out.pulse[axis] * cfg->pulse_torque_nm[axis], 0.0);
    for (unsigned k = 0U; k < 3U; k++) {
        CHECK((k == axis) || (out.pulse[k] == 0));  // the other axes, at rest on the reference, stay quiet
    }
    CHECK(out.in_deadband == (out.pulse[axis] == 0));
    return out.pulse[axis];
}

static void test_switching_logic(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    const double db = cfg.pp_deadband_rad[GNC_ATT_REF_POINTING];
    for (unsigned i = 0U; i < 3U; i++) {
        const double dw = cfg.impulse_bit_nms[i] / INERTIA[i];
        CHECK(pulse_at(&cfg, i, 0.5 * db, 0.5 * dw) == 0);          // coasting inside the band
        CHECK(pulse_at(&cfg, i, 1.1 * db, 0.5 * dw) == -1);         // outside, moving out: back
        CHECK(pulse_at(&cfg, i, -1.1 * db, -0.5 * dw) == 1);        // the same on the other side
        CHECK(pulse_at(&cfg, i, 1.1 * db, -0.5 * dw) == 0);         // outside but already returning
        CHECK(pulse_at(&cfg, i, 1.1 * db, 0.0) == -1);              // at rest outside: must come back
        CHECK(pulse_at(&cfg, i, db - (0.5 * DT * dw), dw) == -1);   // the switching line leads by one period
        CHECK(pulse_at(&cfg, i, 0.0, 2.2 * dw) == -1);              // rate limit inside the band
        CHECK(pulse_at(&cfg, i, -0.9 * db, -2.2 * dw) == 1);
        CHECK(pulse_at(&cfg, i, 0.0, 1.9 * dw) == 0);
    }
}

typedef struct {
    unsigned pulses;
    unsigned same_side_repeats;  // two consecutive pulses of the same sign (a cycle that chatters)
    double min_gap_s;
    double max_gap_s;
    double max_theta;
    double max_rate;
    int last_sign;
} cycle_stats_t;

// Closed loop about one axis: the flight law, the flight allocation and the flight's realised-torque
// model with valve efficiency eff_c1 (c1 = 0: ideal valve), plus a constant disturbance torque.
// The law configured as `cfg` and the allocation with minimum on-time `min_on_s`.
static cycle_stats_t limit_cycle_of(const gnc_attitude_config_t *cfg_in, double min_on_s, unsigned axis, double theta0,
                                    double w0, double eff_c1, double disturb_nm, unsigned cycles)
{
    const gnc_attitude_config_t cfg = *cfg_in;
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    gnc_alloc_geometry_t geom = *gnc_alloc_flight_geometry();
    geom.eff_c1 = eff_c1;
    const gnc_alloc_config_t acfg = {DT, min_on_s};
    cycle_stats_t s;
    memset(&s, 0, sizeof s);
    s.min_gap_s = 1e30;
    double theta = theta0;
    double w = w0;
    double last_t = -1.0;
    for (unsigned k = 0U; k < cycles; k++) {
        const gnc_attitude_input_t in = axis_input(axis, theta, w);
        gnc_attitude_output_t out;
        gnc_attitude_update(&cfg, &st, &in, &out);
        CHECK(out.phase_plane);
        const double tau[GNC_ALLOC_DOF] = {0.0, 0.0, 0.0, out.torque_nm[0], out.torque_nm[1], out.torque_nm[2]};
        gnc_alloc_output_t a;
        (void)gnc_alloc_run(gnc_alloc_flight_table(), &acfg, tau, &a);
        double f[3];
        double n[3];
        gnc_alloc_realised(&geom, a.on_ticks, DT, f, n);
        // The pulse (10 ms) is short against the period: an impulse at the period start.
        const double w_pulsed = w + ((n[axis] * DT) / INERTIA[axis]);
        const double accel = disturb_nm / INERTIA[axis];
        theta += (w_pulsed * DT) + (0.5 * accel * DT * DT);
        w = w_pulsed + (accel * DT);
        const int p = out.pulse[axis];
        if (p != 0) {
            const double t = (double)k * DT;
            if (last_t >= 0.0) {
                s.min_gap_s = fmin(s.min_gap_s, t - last_t);
                s.max_gap_s = fmax(s.max_gap_s, t - last_t);
                s.same_side_repeats += (p == s.last_sign) ? 1U : 0U;
            }
            last_t = t;
            s.last_sign = p;
            s.pulses++;
        }
        s.max_theta = fmax(s.max_theta, fabs(theta));
        s.max_rate = fmax(s.max_rate, fabs(w));
    }
    return s;
}

// The flight's default law (configured for the vehicle's real valves) against valves of efficiency eff_c1.
static cycle_stats_t limit_cycle(unsigned axis, double theta0, double w0, double eff_c1, double disturb_nm,
                                 unsigned cycles)
{
    const gnc_attitude_config_t cfg = default_cfg();
    return limit_cycle_of(&cfg, GNC_VEHICLE_THRUSTER_MIN_ON_S, axis, theta0, w0, eff_c1, disturb_nm, cycles);
}

// No disturbance, modelled valve: the symmetric cycle, one pulse per half-period 4 db / dw, amplitude db.
static void test_limit_cycle_matches_the_double_integrator(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    const double db = cfg.pp_deadband_rad[GNC_ATT_REF_POINTING];
    for (unsigned i = 0U; i < 3U; i++) {
        const double dw = cfg.impulse_bit_nms[i] / INERTIA[i];
        // The switching line s = theta + dt w fires at the first sample past db - dt w: on average
        // dt w / 2 inside the edge on each side, so the half-period is (2 db - dt dw/2) / (dw/2) =
        // 4 db / dw - dt, give or take one sample.
        const double half_period = (4.0 * db / dw) - DT;
        const unsigned cycles = (unsigned)(12.0 * half_period / DT);
        const cycle_stats_t s = limit_cycle(i, 0.0, 0.5 * dw, GNC_VEHICLE_THRUSTER_EFF_C1, 0.0, cycles);
        CHECK(s.same_side_repeats == 0U);  // one pulse per half-period, alternating
        CHECK(s.pulses >= 11U && s.pulses <= 13U);
        CHECK(fabs(s.min_gap_s - half_period) <= DT + 1e-9);  // sampling: the edge is seen within a period
        CHECK(fabs(s.max_gap_s - half_period) <= DT + 1e-9);
        CHECK(s.max_theta <= db + 1e-12);                      // the switching line fires before the edge...
        CHECK(s.max_theta >= db - (DT * dw));                  // ...by at most one period of drift
        CHECK_NEAR(s.max_rate, 0.5 * dw, 1e-12);               // the rate just reverses: +-dw/2
        printf("  axis %u: dw %.5f deg/s, half-period %.1f s (analytic %.1f), %u pulses, amplitude %.4f deg (db %.4f)\n",
               i, dw * 180.0 / PI, s.max_gap_s, half_period, s.pulses, s.max_theta * 180.0 / PI, db * 180.0 / PI);
    }
}

// Ideal valve (eta = 1: 1.64 x the modelled impulse): still one pulse per half-period; the rate
// alternates between dw/2 and dw_real - dw/2, and so do the half-periods (about 4 db / dw and
// 2 db / (dw_real - dw/2), less the switching line's lead).
static void test_ideal_valve_still_one_pulse_per_half_period(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    const double db = cfg.pp_deadband_rad[GNC_ATT_REF_POINTING];
    const double eta = eta_min_pulse();
    for (unsigned i = 0U; i < 3U; i++) {
        const double dw = cfg.impulse_bit_nms[i] / INERTIA[i];
        const double dw_real = dw / eta;
        const double w_slow = 0.5 * dw;
        const double w_fast = dw_real - w_slow;
        const double travel = (2.0 * db) - (0.5 * DT * (w_slow + w_fast));  // between the average firing points
        const double slow = travel / w_slow;
        const double fast = travel / w_fast;
        const unsigned cycles = (unsigned)(6.0 * (slow + fast) / DT);
        const cycle_stats_t s = limit_cycle(i, 0.0, 0.5 * dw, 0.0, 0.0, cycles);
        CHECK(s.same_side_repeats == 0U);
        CHECK(s.pulses >= 11U && s.pulses <= 13U);
        CHECK(fabs(s.min_gap_s - fast) <= DT + 1e-9);
        CHECK(fabs(s.max_gap_s - slow) <= DT + 1e-9);
        CHECK_NEAR(s.max_rate, dw_real - (0.5 * dw), 1e-12);  // below the 2 dw rate limit: no braking pulses
        CHECK(s.max_theta <= db + 1e-12);
        // Started off the symmetric state (at rest), the cycle is still one pulse per crossing.
        const cycle_stats_t r = limit_cycle(i, 0.5 * db, 0.0, 0.0, 0.0, cycles);
        CHECK(r.same_side_repeats == 0U);
        CHECK(r.max_theta <= db + (DT * dw_real));
    }
}

// A flight configured for the ideal valves it flies (gnc_attitude_set_thrusters, allocation minimum 0)
// flies the symmetric cycle of its model again, at the real valves' impulse bit: the rate reverses
// between +-dw/2, half-period 4 db / dw - T. Against the mismatch (configured for the real valves,
// flown on ideal ones) it spends less than half the angular impulse per second.
static void test_ideal_configuration_flies_its_own_cycle(void)
{
    gnc_attitude_config_t cfg = default_cfg();
    const gnc_attitude_config_t real = cfg;
    CHECK(gnc_attitude_set_thrusters(&cfg, (uint32_t)GNC_THRUSTERS_IDEAL) && gnc_attitude_config_ok(&cfg));
    const double db = cfg.pp_deadband_rad[GNC_ATT_REF_POINTING];
    const double eta = eta_min_pulse();
    for (unsigned i = 0U; i < 3U; i++) {
        const double dw = cfg.impulse_bit_nms[i] / INERTIA[i];
        CHECK(cfg.impulse_bit_nms[i] >= real.impulse_bit_nms[i] && cfg.impulse_bit_nms[i] < 1.01 * real.impulse_bit_nms[i]);
        CHECK(cfg.pulse_torque_nm[i] < 0.62 * real.pulse_torque_nm[i]);  // 6.125 ms against 10 ms
        const double half_period = (4.0 * db / dw) - DT;
        const unsigned cycles = (unsigned)(12.0 * half_period / DT);
        const cycle_stats_t s = limit_cycle_of(&cfg, GNC_VEHICLE_THRUSTER_IDEAL_MIN_ON_S, i, 0.0, 0.5 * dw, 0.0, 0.0, cycles);
        CHECK(s.same_side_repeats == 0U);
        CHECK(s.pulses >= 11U && s.pulses <= 13U);
        CHECK(fabs(s.min_gap_s - half_period) <= DT + 1e-9);
        CHECK(fabs(s.max_gap_s - half_period) <= DT + 1e-9);
        CHECK_NEAR(s.max_rate, 0.5 * dw, 1e-12);
        CHECK(s.max_theta <= db + 1e-12);
        // The same time with the law configured for the real valves, flown on ideal ones.
        const cycle_stats_t m = limit_cycle(i, 0.0, 0.5 * real.impulse_bit_nms[i] / INERTIA[i], 0.0, 0.0, cycles);
        const double spent_ideal = (double)s.pulses * cfg.impulse_bit_nms[i];
        const double spent_mismatch = (double)m.pulses * real.impulse_bit_nms[i] / eta;
        CHECK(spent_mismatch > 2.0 * spent_ideal);
        printf("  axis %u: ideal-configured %u pulses, mismatch %u pulses, angular impulse ratio %.2f\n", i,
               s.pulses, m.pulses, spent_mismatch / spent_ideal);
    }
}

// A constant disturbance torque d: the one-sided cycle, all pulses at one edge, d T / H of them.
static void test_disturbance_gives_the_one_sided_cycle(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    const double db = cfg.pp_deadband_rad[GNC_ATT_REF_POINTING];
    const unsigned axis = 1U;
    const double h = cfg.impulse_bit_nms[axis];
    const double dw = h / INERTIA[axis];
    // Disturbance so that the parabola from the edge at dw/2 reaches half the band: a = (dw/2)^2 / db.
    const double d = INERTIA[axis] * (0.25 * dw * dw) / db;
    const double t_run = 2000.0;
    const cycle_stats_t s = limit_cycle(axis, db, 0.0, GNC_VEHICLE_THRUSTER_EFF_C1, d, (unsigned)(t_run / DT));
    const double expected = d * t_run / h;  // the disturbance impulse paid in impulse bits
    CHECK(fabs((double)s.pulses - expected) <= 2.0);
    CHECK(s.last_sign == -1);
    CHECK(s.same_side_repeats + 1U == s.pulses);  // every pulse at the same edge
    CHECK(s.max_theta <= db + (DT * dw));
    printf("  disturbance %.2e N.m: %u pulses in %.0f s (d T / H = %.1f)\n", d, s.pulses, t_run, expected);
}

static void test_handover_to_and_from_the_pid_has_hysteresis(void)
{
    const gnc_attitude_config_t cfg = default_cfg();
    const double db = cfg.pp_deadband_rad[GNC_ATT_REF_POINTING];
    const double deg = PI / 180.0;
    gnc_attitude_state_t st;
    gnc_attitude_reset(&st);
    CHECK(!st.phase_plane);
    gnc_attitude_output_t out;
    gnc_attitude_input_t in = axis_input(1U, 5.0 * deg, 0.0);  // a slew: the PID
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(!out.phase_plane && !st.phase_plane && out.torque_nm[1] < 0.0);
    CHECK(fabs(out.torque_nm[1]) != cfg.pulse_torque_nm[1]);  // proportional, not a pulse
    in = axis_input(1U, 3.0 * db, 0.0);  // between enter (2 db) and exit (4 db): still the PID
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(!out.phase_plane);
    in = axis_input(1U, 1.9 * db, 0.0);  // below 2 db at rest: the phase plane takes over
    st.integral[1] = 0.01;
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.phase_plane && st.integral[1] == 0.0 && out.pulse[1] == -1);
    in = axis_input(1U, 3.9 * db, 0.0);  // up to 4 db: kept
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.phase_plane);
    in = axis_input(1U, 0.5 * db, 0.09 * deg);  // rate between enter and exit: kept (braked by pulses)
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.phase_plane && out.pulse[1] == -1);
    in = axis_input(1U, 0.5 * db, 0.11 * deg);  // above the exit rate: the PID
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(!out.phase_plane && !st.phase_plane);
    in = axis_input(1U, 0.5 * db, 0.07 * deg);  // back below exit but above enter: still the PID
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(!out.phase_plane);
    in = axis_input(1U, 4.1 * db, 0.0);
    st.phase_plane = true;
    gnc_attitude_update(&cfg, &st, &in, &out);  // beyond 4 db: the PID
    CHECK(!out.phase_plane);
    // Disabled in the config: the PID (with its own dead band) everywhere.
    gnc_attitude_config_t off = cfg;
    off.phase_plane = false;
    gnc_attitude_reset(&st);
    in = axis_input(1U, 1.5 * db, 0.0);
    gnc_attitude_update(&off, &st, &in, &out);
    CHECK(!out.phase_plane && !st.phase_plane);
    // Kept on the PID by the caller (a mode the mission does not fly the phase plane in): the PID,
    // and the phase plane takes over again once the caller allows it.
    gnc_attitude_reset(&st);
    in = axis_input(1U, 1.5 * db, 0.0);
    in.pid_only = true;
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(!out.phase_plane && !st.phase_plane);
    in.pid_only = false;
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(out.phase_plane && st.phase_plane && out.pulse[1] == -1);
    st.phase_plane = true;
    in.pid_only = true;  // in charge already: handed back to the PID at once
    gnc_attitude_update(&cfg, &st, &in, &out);
    CHECK(!out.phase_plane && !st.phase_plane);
    // A hand-over band without hysteresis is refused.
    gnc_attitude_config_t bad = cfg;
    bad.pp_exit_factor = bad.pp_enter_factor;
    CHECK(!gnc_attitude_config_ok(&bad));
    bad = cfg;
    bad.impulse_bit_nms[2] = 0.0;
    CHECK(!gnc_attitude_config_ok(&bad));
}

void suite_phase_plane(void)
{
    RUN_TEST(test_impulse_bit_is_the_flight_thruster_model);
    RUN_TEST(test_dead_bands_follow_the_sensor_bands);
    RUN_TEST(test_switching_logic);
    RUN_TEST(test_limit_cycle_matches_the_double_integrator);
    RUN_TEST(test_ideal_valve_still_one_pulse_per_half_period);
    RUN_TEST(test_ideal_configuration_flies_its_own_cycle);
    RUN_TEST(test_disturbance_gives_the_one_sided_cycle);
    RUN_TEST(test_handover_to_and_from_the_pid_has_hysteresis);
}
