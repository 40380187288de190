// Unit and closed-loop tests: hold-point sequencer and guidance (gnc/guidance.h), flown in the
// ground simulator's ELERM (tests/c/data/mission_harness.h).
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "check_digest.h"
#include "data/mission_harness.h"
#include "gnc/guidance.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"

void suite_guidance(void);

static gnc_guid_input_t gin(double t, gnc_mode_t mode, bool entered, const double x[6])
{
    gnc_guid_input_t in;
    (void)memset(&in, 0, sizeof(in));
    in.t_s = t;
    in.mode = mode;
    in.entered = entered;
    in.hold_kind = GNC_HOLD_AT_HP;
    in.safe_action = GNC_SAFE_STOP;
    (void)memcpy(in.x, x, sizeof(in.x));
    in.nav_usable = true;
    return in;
}

// The on-board formulas reproduce the ground tables' nominal impulses (generated in Python).
static void test_table_formulas(void)
{
    for (size_t k = 0U; k < (size_t)GNC_XFER_LEG_COUNT; k++) {
        const gnc_xfer_leg_t *leg = &gnc_xfer_legs[k];
        double x0[6];
        double dv1[3];
        gnc_v3_copy(leg->rho0_m, x0);
        gnc_v3_copy(leg->rhodot0_mps, &x0[3]);
        gnc_guid_transfer_dv1(leg, x0, dv1);
        for (size_t i = 0U; i < 3U; i++) {
            CHECK_NEAR(dv1[i], leg->dv1_mps[i], 1e-9 * gnc_v3_norm(leg->dv1_mps));
        }
    }
    const gnc_gls_plan_t *p = &gnc_gls_hp3_hp4;
    double v_minus[3];
    gnc_v3_copy(p->v_initial_mps, v_minus);
    for (uint32_t k = 0U; k < p->node_count; k++) {
        double x[6];
        double dv[3];
        gnc_v3_copy(p->node[k].rho_m, x);
        gnc_v3_copy(v_minus, &x[3]);
        gnc_guid_gls_dv(p, k, x, dv);
        for (size_t i = 0U; i < 3U; i++) {
            CHECK_NEAR(dv[i], p->node[k].dv_mps[i], 1e-10);
        }
        if ((k + 1U) < p->node_count) {  // v^- at the next node: Phi_vr rho + Phi_vv v^+
            for (size_t i = 0U; i < 3U; i++) {
                double s = 0.0;
                for (size_t j = 0U; j < 3U; j++) {
                    s += p->arc[k].phi_vr[i][j] * p->node[k].rho_m[j] + p->arc[k].phi_vv[i][j] * p->node[k].v_plus_mps[j];
                }
                v_minus[i] = s;
            }
        }
    }
}

// The harness itself: the table's impulsive nominal leg HP2 -> HP3 lands on the aim point.
static void test_harness_nominal_leg(void)
{
    const gnc_xfer_leg_t *leg = &gnc_xfer_legs[2];
    double x[6];
    gnc_v3_copy(leg->rho0_m, x);
    gnc_v3_add(leg->rhodot0_mps, leg->dv1_mps, &x[3]);
    const double u[3] = {0.0, 0.0, 0.0};
    const unsigned n = (unsigned)(leg->duration_s / 0.5);
    for (unsigned k = 0U; k < n; k++) {
        mh_step(leg->leg_epoch_s + 0.5 * (double)k, 0.5, u, x);
    }
    double e[3];
    gnc_v3_sub(x, leg->rhof_m, e);
    CHECK(gnc_v3_norm(e) < 0.5);  // interpolated A(t) against the ground's STM over 8 h
    gnc_v3_add(&x[3], leg->dv2_mps, &x[3]);
    CHECK(gnc_v3_norm(&x[3]) < 1e-4);
}

// Closed loop: HOLD at HP2, TRANSFER to HP3 with finite burns in the ELERM, arrival inside tolerance.
static void test_transfer_leg_in_elerm(void)
{
    const gnc_guid_config_t cfg = gnc_guid_config_default();
    static gnc_guid_state_t st;
    gnc_guid_reset(&st);
    gnc_guid_output_t out;
    double x[6] = {-900.3, -1909.7, 477.7, 0.0, 0.0, 0.0};
    double t = gnc_xfer_legs[2].leg_epoch_s - 0.5;
    gnc_guid_input_t in = gin(t, GNC_MODE_HOLD, true, x);
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(out.hp_index == 2U && out.at_hp_arrived);
    t += 0.5;
    bool entered = true;
    double dv_flown = 0.0;
    bool done = false;
    for (unsigned k = 0U; (k < 60000U) && !done; k++) {
        in = gin(t, GNC_MODE_TRANSFER, entered, x);
        entered = false;
        gnc_guid_update(&cfg, &st, &in, &out);
        done = out.leg_complete;
        CHECK(fabs(out.accel_mps2[0]) <= cfg.accel_max_mps2 && fabs(out.accel_mps2[1]) <= cfg.accel_max_mps2);
        dv_flown += gnc_v3_norm(out.accel_mps2) * 0.5;
        mh_step(t, 0.5, out.accel_mps2, x);
        t += 0.5;
    }
    CHECK(done && out.hp_index == 3U);
    double e[3];
    gnc_v3_sub(x, cfg.hp_m[3], e);
    CHECK(gnc_v3_norm(e) < 5.0);            // arrival tolerance at HP3 (5 % of 100 m)
    CHECK(gnc_v3_norm(&x[3]) < 1e-3);      // the second burn nulled the velocity
    const gnc_guid_counters_t c = gnc_guid_counters(&st);
    CHECK(c.arrivals_ok == 1U && c.arrivals_missed == 0U && c.burns == 2U && c.legs_late == 0U);
    const double dv_table = gnc_v3_norm(gnc_xfer_legs[2].dv1_mps) + gnc_v3_norm(gnc_xfer_legs[2].dv2_mps);
    CHECK(fabs(dv_flown - dv_table) < 0.01 * dv_table);  // finite burns cost what the impulses do
    printf("guidance: HP2->HP3 in the ELERM: arrival error %.3f m, %.2e m/s; dv %.5f m/s (table %.5f)\n",
           gnc_v3_norm(e), gnc_v3_norm(&x[3]), dv_flown, dv_table);
    CHECK_DIGEST("guidance_leg2_arrival", x, 6U);
}

// Closed loop: the glideslope plan from HP3 to the hand-over point in the ELERM.
static void test_glideslope_in_elerm(void)
{
    const gnc_guid_config_t cfg = gnc_guid_config_default();
    static gnc_guid_state_t st;
    gnc_guid_reset(&st);
    gnc_guid_output_t out;
    double x[6] = {-100.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double t = gnc_gls_hp3_hp4.leg_epoch_s;
    gnc_guid_input_t in = gin(t - 0.5, GNC_MODE_HOLD, true, x);
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(out.hp_index == 3U);
    bool entered = true;
    bool done = false;
    double worst_lateral = 0.0;
    for (unsigned k = 0U; (k < 40000U) && !done; k++) {
        in = gin(t, GNC_MODE_GLIDESLOPE, entered, x);
        entered = false;
        gnc_guid_update(&cfg, &st, &in, &out);
        done = out.plan_complete;
        mh_step(t, 0.5, out.accel_mps2, x);
        worst_lateral = fmax(worst_lateral, sqrt(x[1] * x[1] + x[2] * x[2]));
        t += 0.5;
    }
    const gnc_gls_plan_t *p = &gnc_gls_hp3_hp4;
    CHECK(done && out.hp_index == 4U);
    double e[3];
    gnc_v3_sub(x, p->node[p->node_count - 1U].rho_m, e);
    CHECK(gnc_v3_norm(e) < 0.5);
    CHECK(gnc_v3_norm(&x[3]) < 1e-3);
    CHECK(worst_lateral < 0.5);  // stays on V-bar: far inside the 25 deg cone
    CHECK(gnc_guid_counters(&st).gls_nodes == p->node_count);
    CHECK(t - p->leg_epoch_s < p->duration_s + 60.0);
    printf("guidance: glideslope HP3->hand-over in the ELERM: error %.3f m, %.2e m/s, max lateral %.3f m\n",
           gnc_v3_norm(e), gnc_v3_norm(&x[3]), worst_lateral);
}

// Station keeping: into the box from an offset, bounded command, dead band at rest inside the box.
static void test_hold_station_keeping(void)
{
    const gnc_guid_config_t cfg = gnc_guid_config_default();
    static gnc_guid_state_t st;
    gnc_guid_reset(&st);
    gnc_guid_output_t out;
    double x[6] = {-92.0, 3.0, -2.0, 0.0, 0.0, 0.0};  // 8.8 m from HP3
    double t = 200000.0;
    gnc_guid_input_t in = gin(t, GNC_MODE_HOLD, true, x);
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(out.hp_index == 3U && !out.at_hp_arrived);
    bool arrived = false;
    double amax = 0.0;
    for (unsigned k = 0U; (k < 20000U) && !arrived; k++) {
        t += 0.5;
        mh_step(t - 0.5, 0.5, out.accel_mps2, x);
        in = gin(t, GNC_MODE_HOLD, false, x);
        gnc_guid_update(&cfg, &st, &in, &out);
        amax = fmax(amax, fmax(fabs(out.accel_mps2[0]), fmax(fabs(out.accel_mps2[1]), fabs(out.accel_mps2[2]))));
        arrived = out.at_hp_arrived;
    }
    CHECK(arrived && amax <= cfg.accel_max_mps2);
    CHECK(!out.departure_due);  // planned departure of HP3 (216000 s) not reached
    const double rest[6] = {-100.5, 0.3, 0.0, 0.0, 0.001, 0.0};
    in = gin(t, GNC_MODE_HOLD, false, rest);
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(out.accel_mps2[0] == 0.0 && out.accel_mps2[1] == 0.0 && out.accel_mps2[2] == 0.0);
    in = gin(gnc_gls_hp3_hp4.leg_epoch_s + 1.0, GNC_MODE_HOLD, false, rest);
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(out.departure_due);
}

// The consistency rule of the hold (gnc/guidance.h): wherever the station-keeping law leaves the
// chaser alone, it is arrived. At every hold point and for three navigation uncertainties: at rest
// just inside each corner of the law's reach, and at the target moving at just under the velocity
// band, the law commands nothing and the chaser is arrived; just beyond the reach on one axis the law
// acts on that axis (the reach is the law's real edge, not a number beside it).
static void test_hold_reach_is_inside_the_arrival_tolerance(void)
{
    const gnc_guid_config_t cfg = gnc_guid_config_default();
    static const double sig[3][6] = {{0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
                                     {0.1, 0.1, 0.1, 7e-5, 7e-5, 7e-5},  // WAC at HP3
                                     {0.5, 0.1, 2.0, 1e-3, 0.0, 3e-3}};  // uneven
    static gnc_guid_state_t st;
    gnc_guid_output_t out;
    unsigned cases = 0U;
    for (unsigned hp = 0U; hp < 4U; hp++) {
        const double range = gnc_v3_norm(cfg.hp_m[hp]);
        for (unsigned k = 0U; k < 3U; k++) {
            double reach[3];
            double vdb[3];
            double tol;
            double vtol;
            gnc_guid_hold_reach(&cfg, range, sig[k], reach, vdb);
            gnc_guid_arrival_tolerance(&cfg, range, sig[k], &tol, &vtol);
            CHECK(gnc_v3_norm(reach) + (3.0 * gnc_v3_norm(sig[k])) <= tol);
            for (unsigned c = 0U; c < 14U; c++) {
                // c < 8: the corners of the reach at rest; then the velocity band on each axis, both signs
                double x[6];
                gnc_v3_copy(cfg.hp_m[hp], x);
                gnc_v3_set(&x[3], 0.0, 0.0, 0.0);
                for (unsigned i = 0U; (c < 8U) && (i < 3U); i++) {
                    x[i] += (((c >> i) & 1U) ? 1.0 : -1.0) * reach[i] * (1.0 - 1e-6);
                }
                if (c >= 8U) {
                    const unsigned i = (c - 8U) / 2U;
                    x[3U + i] = ((c & 1U) ? 1.0 : -1.0) * vdb[i] * (1.0 - 1e-6);
                }
                gnc_guid_reset(&st);
                gnc_guid_input_t in = gin(cfg.hp_depart_s[hp] - 1000.0, GNC_MODE_HOLD, true, x);
                (void)memcpy(in.sigma, sig[k], sizeof(in.sigma));
                gnc_guid_update(&cfg, &st, &in, &out);
                CHECK(out.hp_index == hp && out.at_hp_arrived);
                CHECK(out.accel_mps2[0] == 0.0 && out.accel_mps2[1] == 0.0 && out.accel_mps2[2] == 0.0);
                cases++;
            }
            for (unsigned i = 0U; i < 3U; i++) {
                double x[6];
                gnc_v3_copy(cfg.hp_m[hp], x);
                gnc_v3_set(&x[3], 0.0, 0.0, 0.0);
                x[i] += reach[i] * (1.0 + 1e-3);
                gnc_guid_reset(&st);
                gnc_guid_input_t in = gin(cfg.hp_depart_s[hp] - 1000.0, GNC_MODE_HOLD, true, x);
                (void)memcpy(in.sigma, sig[k], sizeof(in.sigma));
                gnc_guid_update(&cfg, &st, &in, &out);
                CHECK(out.accel_mps2[i] < 0.0);
            }
        }
    }
    // HP3 is where the rule matters: the reach's corner is beyond 5 % of the range.
    double reach[3];
    double vdb[3];
    double tol;
    double vtol;
    gnc_guid_hold_reach(&cfg, 100.0, sig[1], reach, vdb);
    gnc_guid_arrival_tolerance(&cfg, 100.0, sig[1], &tol, &vtol);
    CHECK(gnc_v3_norm(reach) > (cfg.arrive_frac * 100.0) + (3.0 * gnc_v3_norm(sig[1])));
    printf("guidance: hold reach at HP3 %.2f m per axis, arrival tolerance %.2f m (5 %% rule %.2f m), %.2f mm/s; "
           "%u cases\n", reach[0], tol, (cfg.arrive_frac * 100.0) + (3.0 * gnc_v3_norm(sig[1])), 1e3 * vtol, cases);
}

// The SIL failure the rule removes (docs/validation.md §7): arrived at HP3 ~0.7 m off with the
// ~1.5 mm/s the arrival burn left, and no attitude pulses to jostle it, the chaser drifts, in the
// flight's ELERM, to the edge of the hold law's dead band, beyond 5 % of the range + 3 sigma (where
// the old rule said "not arrived" and the departure waited for hours), stays inside the reach, is
// arrived on every cycle and departs on the first cycle of the planned departure time.
static void test_hold_drift_departs_on_time(void)
{
    const gnc_guid_config_t cfg = gnc_guid_config_default();
    static gnc_guid_state_t st;
    gnc_guid_reset(&st);
    gnc_guid_output_t out;
    const double sigma[6] = {0.1, 0.1, 0.1, 7e-5, 7e-5, 7e-5};
    double reach[3];
    double vdb[3];
    gnc_guid_hold_reach(&cfg, gnc_v3_norm(cfg.hp_m[3]), sigma, reach, vdb);
    const double t_dep = cfg.hp_depart_s[3];
    double t = t_dep - 18000.0;
    double x[6] = {-99.7, -0.2, -0.6, 0.8e-3, -0.9e-3, -1.0e-3};
    bool first = true;
    unsigned not_arrived = 0U;
    unsigned thrust_cycles = 0U;
    double worst = 0.0;  // largest |e_i| / reach_i
    double e_end = 0.0;
    double t_due = -1.0;
    while (t_due < 0.0) {
        gnc_guid_input_t in = gin(t, GNC_MODE_HOLD, first, x);
        (void)memcpy(in.sigma, sigma, sizeof(in.sigma));
        gnc_guid_update(&cfg, &st, &in, &out);
        first = false;
        not_arrived += out.at_hp_arrived ? 0U : 1U;
        thrust_cycles += (gnc_v3_norm(out.accel_mps2) > 0.0) ? 1U : 0U;
        double e[3];
        gnc_v3_sub(x, cfg.hp_m[3], e);
        for (size_t i = 0U; i < 3U; i++) {
            worst = fmax(worst, fabs(e[i]) / reach[i]);
        }
        e_end = gnc_v3_norm(e);
        if (out.departure_due) {
            t_due = t;
        }
        mh_step(t, 0.5, out.accel_mps2, x);
        t += 0.5;
        if (t > t_dep + 3600.0) {
            break;
        }
    }
    CHECK(not_arrived == 0U && t_due == t_dep);
    CHECK(e_end > (cfg.arrive_frac * 100.0) + (3.0 * gnc_v3_norm(sigma)));  // the old rule: not arrived
    CHECK(worst <= 1.0 && thrust_cycles > 0U);
    printf("guidance: HP3 drift hold: %.2f m off at the end (5 %% rule %.2f m), worst %.3f of the reach, "
           "%u thrust cycles, %u cycles not arrived, departure %s\n",
           e_end, (cfg.arrive_frac * 100.0) + (3.0 * gnc_v3_norm(sigma)), worst, thrust_cycles, not_arrived,
           (t_due == t_dep) ? "at the planned time" : "not on time");
}

static void test_sequencer_and_resume(void)
{
    const gnc_guid_config_t cfg = gnc_guid_config_default();
    static gnc_guid_state_t st;
    gnc_guid_reset(&st);
    gnc_guid_output_t out;
    const double near_hp1[6] = {-11000.0, -7000.0, 6000.0, 0.0, 0.0, 0.0};
    gnc_guid_input_t in = gin(10.0, GNC_MODE_HOLD, true, near_hp1);
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(out.hp_index == 1U && !out.off_hp_hold);
    in = gin(11.0, GNC_MODE_TRANSFER, true, near_hp1);
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(out.burn_active);
    in = gin(12.0, GNC_MODE_HOLD, true, near_hp1);  // ground HOLD in the leg: hold in place
    in.hold_kind = GNC_HOLD_IN_PLACE;
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(out.off_hp_hold && !out.at_hp_arrived && out.target_m[0] == near_hp1[0]);
    in = gin(13.0, GNC_MODE_HOLD, true, near_hp1);  // GO: resume toward HP2
    in.hold_kind = GNC_HOLD_RESUME;
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(out.hp_index == 2U && !out.off_hp_hold && out.target_m[0] == cfg.hp_m[2][0]);
    // the command toward HP2 is bounded and points the right way (+x, +y)
    CHECK(out.accel_mps2[0] > 0.0 && out.accel_mps2[1] > 0.0 && out.accel_mps2[0] <= cfg.accel_max_mps2);
    // no estimate: no command, counted
    in = gin(14.0, GNC_MODE_HOLD, false, near_hp1);
    in.nav_usable = false;
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(gnc_v3_norm(out.accel_mps2) == 0.0 && gnc_guid_counters(&st).no_estimate_cycles == 1U);
}

static void test_safe_retreat(void)
{
    const gnc_guid_config_t cfg = gnc_guid_config_default();
    static gnc_guid_state_t st;
    gnc_guid_reset(&st);
    gnc_guid_output_t out;
    double x[6] = {-50.0, 1.0, 0.0, 0.05, 0.0, 0.0};  // closing at 5 cm/s
    double t = 230000.0;
    gnc_guid_input_t in = gin(t, GNC_MODE_SAFE, true, x);
    in.safe_action = GNC_SAFE_RETREAT;
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(out.burn_active && out.accel_mps2[0] < 0.0);
    for (unsigned k = 0U; k < 40U; k++) {
        mh_step(t, 0.5, out.accel_mps2, x);
        t += 0.5;
        in = gin(t, GNC_MODE_SAFE, false, x);
        in.safe_action = GNC_SAFE_RETREAT;
        gnc_guid_update(&cfg, &st, &in, &out);
    }
    CHECK(!out.burn_active && gnc_v3_norm(out.accel_mps2) == 0.0);
    CHECK_NEAR(x[3], -cfg.retreat_speed_mps, 1e-6);
    CHECK(fabs(x[4]) < 1e-4 && fabs(x[5]) < 1e-4);  // Coriolis drift over 20 s is ~1e-5 m/s
    gnc_guid_reset(&st);  // STOP: nothing at all
    in = gin(t, GNC_MODE_SAFE, true, x);
    gnc_guid_update(&cfg, &st, &in, &out);
    CHECK(gnc_v3_norm(out.accel_mps2) == 0.0 && !out.burn_active);
}

static void test_cone_function(void)
{
    const double cb = cos(25.0 * 3.14159265358979323846 / 180.0);
    const double id[4] = {1.0, 0.0, 0.0, 0.0};
    const double on_axis[3] = {-50.0, 0.0, 0.0};
    CHECK_NEAR(gnc_guid_cone_l(on_axis, id, cb), -50.0 * (1.0 - cb), 1e-12);
    const double at_20[3] = {-50.0 * cos(0.349), 50.0 * sin(0.349), 0.0};  // 20 deg off axis: inside
    const double at_30[3] = {-50.0 * cos(0.5236), 0.0, 50.0 * sin(0.5236)};  // 30 deg: outside
    CHECK(gnc_guid_cone_l(at_20, id, cb) < 0.0);
    CHECK(gnc_guid_cone_l(at_30, id, cb) > 0.0);
    // The cone follows the target: rotate the target 12 deg about z, the 20 deg point leaves or stays
    // depending on the side.
    const double axis[3] = {0.0, 0.0, 1.0};
    double q[4];
    gnc_q_from_axis_angle(axis, 12.0 * 3.14159265358979323846 / 180.0, q);
    const double at_m20[3] = {-50.0 * cos(0.349), -50.0 * sin(0.349), 0.0};
    CHECK((gnc_guid_cone_l(at_20, q, cb) > 0.0) != (gnc_guid_cone_l(at_m20, q, cb) > 0.0));
}

void suite_guidance(void)
{
    RUN_TEST(test_table_formulas);
    RUN_TEST(test_harness_nominal_leg);
    RUN_TEST(test_transfer_leg_in_elerm);
    RUN_TEST(test_glideslope_in_elerm);
    RUN_TEST(test_hold_station_keeping);
    RUN_TEST(test_hold_reach_is_inside_the_arrival_tolerance);
    RUN_TEST(test_hold_drift_departs_on_time);
    RUN_TEST(test_sequencer_and_resume);
    RUN_TEST(test_safe_retreat);
    RUN_TEST(test_cone_function);
}
