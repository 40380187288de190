// Unit and golden tests: relative navigation (gnc/nav.h).
#include <math.h>
#include <string.h>

#include "check.h"
#include "check_digest.h"
#include "data/mission_golden.h"
#include "gnc/mat.h"
#include "gnc/nav.h"

void suite_nav(void);

static void ephem_from_sample(size_t i, gnc_ephem_t *e)
{
    for (size_t j = 0U; j < 3U; j++) {
        e->omega_li_radps[j] = mg_ephem[i][j];
        e->omega_li_dot_radps2[j] = mg_ephem[i][3U + j];
        e->r_target_moon_m[j] = mg_ephem[i][6U + j];
        e->r_earth_moon_m[j] = mg_ephem[i][9U + j];
    }
}

static gnc_nav_input_t wac_input(double t, const double rho[3], const double vel[3])
{
    gnc_nav_input_t in;
    (void)memset(&in, 0, sizeof(in));
    in.t_s = t;
    in.meas.suite = (uint8_t)GNC_SUITE_WAC;
    in.meas.pos_valid = true;
    in.meas.pos_fresh = true;
    for (size_t i = 0U; i < 3U; i++) {
        in.meas.rho_m[i] = rho[i];
        in.meas.rho_dot_mps[i] = (vel != NULL) ? vel[i] : 0.0;
    }
    in.meas.vel_valid = vel != NULL;
    in.meas.vel_fresh = vel != NULL;
    return in;
}

// The C ELERM from the ephemeris equals the ground simulator's A(t) (independent code path).
static void test_elerm_matches_ground(void)
{
    const gnc_nav_config_t cfg = gnc_nav_config_default();
    for (size_t p = 0U; p < MG_EPH_COUNT; p++) {
        gnc_ephem_t e;
        ephem_from_sample(p, &e);
        double a[36];
        CHECK(gnc_nav_elerm_matrix(&cfg, &e, a));
        double worst = 0.0;
        for (size_t i = 0U; i < 36U; i++) {
            const double ref = mg_a_ref[p][i];
            worst = fmax(worst, fabs(a[i] - ref) / (fabs(ref) + 1e-30));
        }
        CHECK(worst < 1e-9);
    }
    double a[36];
    CHECK(!gnc_nav_elerm_matrix(&cfg, NULL, a));
    CHECK(a[3] == 1.0 && a[0] == 0.0 && a[18] == 0.0);  // double integrator fallback
}

// Phi and Gamma of the Taylor discretisation: the double integrator exactly, and Phi(2dt) = Phi(dt)^2.
static void test_discretise(void)
{
    const gnc_nav_config_t cfg = gnc_nav_config_default();
    double a[36];
    double phi[36];
    double gam[18];
    (void)gnc_nav_elerm_matrix(&cfg, NULL, a);
    gnc_nav_discretise(a, 2.0, phi, gam);
    CHECK(phi[3] == 2.0 && phi[0] == 1.0 && gam[0] == 2.0 && gam[9] == 2.0);
    gnc_ephem_t e;
    ephem_from_sample(0U, &e);
    (void)gnc_nav_elerm_matrix(&cfg, &e, a);
    double phi2[36];
    double sq[36];
    gnc_nav_discretise(a, 0.5, phi, gam);
    gnc_nav_discretise(a, 1.0, phi2, gam);
    gnc_mat_mul(sq, phi, phi, 6U, 6U, 6U);
    double worst = 0.0;
    for (size_t i = 0U; i < 36U; i++) {
        worst = fmax(worst, fabs(sq[i] - phi2[i]));
    }
    CHECK(worst < 1e-15);
}

// Golden run: the 240-cycle WAC sequence equals the independent numpy filter (expm, batch Joseph).
static void test_golden_run(void)
{
    const gnc_nav_config_t cfg = gnc_nav_config_default();
    static gnc_nav_state_t st;
    gnc_nav_reset(&st);
    gnc_ephem_t e;
    ephem_from_sample(0U, &e);
    gnc_nav_output_t out;
    unsigned rejected_at = 0U;
    unsigned innovation_rejects = 0U;
    double worst_asym = 0.0;
    for (unsigned k = 0U; k < MG_NAV_STEPS; k++) {
        gnc_nav_input_t in = wac_input(0.5 * (double)k, mg_nav_meas[k], &mg_nav_meas[k][3]);
        in.meas.pos_valid = (mg_nav_flags[k] & 1U) != 0U;
        in.meas.vel_valid = (mg_nav_flags[k] & 2U) != 0U;
        in.ephem = &e;
        if (k > 0U) {
            for (size_t i = 0U; i < 3U; i++) {
                in.accel_applied_mps2[i] = mg_nav_accel[k - 1U][i];
            }
        }
        gnc_nav_update(&cfg, &st, &in, &out);
        if (out.pos_reject == GNC_NAV_REJ_INNOVATION) {
            innovation_rejects++;
            rejected_at = k;
            CHECK(out.bad_input);
        }
        if (k == 200U) {
            CHECK(out.status == GNC_NAV_PREDICT && out.pos_reject == GNC_NAV_REJ_MISSING && !out.bad_input);
        }
        worst_asym = fmax(worst_asym, gnc_mat_max_asymmetry(st.p, 6U));
    }
    CHECK(innovation_rejects == MG_NAV_REJECTED_COUNT && (int)rejected_at == mg_nav_rejected[0]);
    for (size_t i = 0U; i < 6U; i++) {
        CHECK_NEAR(out.x[i], mg_nav_x[i], 1e-9 * (1.0 + fabs(mg_nav_x[i])));
    }
    double worst = 0.0;
    for (size_t i = 0U; i < 36U; i++) {
        const double scale = sqrt(mg_nav_p[(i / 6U) * 7U] * mg_nav_p[(i % 6U) * 7U]);  // sqrt(P_rr P_cc)
        worst = fmax(worst, fabs(st.p[i] - mg_nav_p[i]) / scale);
    }
    CHECK(worst < 1e-8);
    CHECK(worst_asym == 0.0);
    // Physics: the estimate is within 4 sigma of the truth on every axis.
    for (size_t i = 0U; i < 6U; i++) {
        CHECK(fabs(out.x[i] - mg_nav_truth[i]) < 4.0 * sqrt(out.p_diag[i]));
    }
    // Covariance positive definite.
    double l[36];
    gnc_mat_copy(l, st.p, 6U, 6U);
    CHECK(gnc_mat_chol_factor(l, 6U));
    CHECK_DIGEST("nav_golden_x", out.x, 6U);
}

static void test_rejects_nonfinite_and_range(void)
{
    const gnc_nav_config_t cfg = gnc_nav_config_default();
    static gnc_nav_state_t st;
    gnc_nav_reset(&st);
    gnc_nav_output_t out;
    const double r0[3] = {-100.0, 0.0, 0.0};
    gnc_nav_input_t in = wac_input(0.0, r0, NULL);
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.status == GNC_NAV_UPDATED && out.reinitialised);
    const double bad[3] = {NAN, 0.0, 0.0};
    in = wac_input(0.5, bad, NULL);
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.pos_reject == GNC_NAV_REJ_NONFINITE && out.bad_input && out.status == GNC_NAV_PREDICT);
    CHECK(gnc_mat_all_finite(out.x, 6U) && gnc_mat_all_finite(out.p_diag, 6U));
    const double far[3] = {-5000.0, 0.0, 0.0};  // beyond the WAC gate (3 km)
    in = wac_input(1.0, far, NULL);
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.pos_reject == GNC_NAV_REJ_RANGE && out.bad_input);
    const double vinf[3] = {INFINITY, 0.0, 0.0};
    in = wac_input(1.5, r0, vinf);
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.pos_reject == GNC_NAV_REJ_NONE && out.vel_reject == GNC_NAV_REJ_NONFINITE && out.bad_input);
    in = wac_input(2.0, r0, NULL);
    in.accel_applied_mps2[0] = NAN;
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(gnc_mat_all_finite(out.x, 6U));
    const gnc_nav_counters_t c = gnc_nav_counters(&st);
    CHECK(c.rejects[GNC_NAV_REJ_NONFINITE] == 2U && c.rejects[GNC_NAV_REJ_RANGE] == 1U && c.accel_nonfinite == 1U);
    CHECK(c.model_fallbacks > 0U);  // no ephemeris given: double integrator, counted
}

static void test_suite_changes_only_at_hold_points(void)
{
    const gnc_nav_config_t cfg = gnc_nav_config_default();
    static gnc_nav_state_t st;
    gnc_nav_reset(&st);
    gnc_nav_output_t out;
    const double r0[3] = {-2000.0, 100.0, 0.0};
    gnc_nav_input_t in = wac_input(0.0, r0, NULL);
    in.meas.suite = (uint8_t)GNC_SUITE_NAC;
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.suite == (uint8_t)GNC_SUITE_NAC);
    in = wac_input(0.5, r0, NULL);  // WAC, away from a hold point
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.pos_reject == GNC_NAV_REJ_SUITE && out.bad_input && out.suite == (uint8_t)GNC_SUITE_NAC);
    in = wac_input(1.0, r0, NULL);
    in.suite_change_allowed = true;
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.pos_reject == GNC_NAV_REJ_NONE && out.reinitialised && out.suite == (uint8_t)GNC_SUITE_WAC);
    CHECK(gnc_nav_counters(&st).suite_changes == 1U);
    in = wac_input(1.5, r0, NULL);
    in.meas.suite = 7U;  // not a suite
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.pos_reject == GNC_NAV_REJ_SUITE);
}

static void test_stale_gap_and_time(void)
{
    const gnc_nav_config_t cfg = gnc_nav_config_default();
    static gnc_nav_state_t st;
    gnc_nav_reset(&st);
    gnc_nav_output_t out;
    const double r0[3] = {-100.0, 0.0, 0.0};
    gnc_nav_input_t in = wac_input(0.0, r0, NULL);
    gnc_nav_update(&cfg, &st, &in, &out);
    double t = 0.0;
    for (unsigned k = 0U; k < 30U; k++) {  // 15 s of missing frames
        t += 0.5;
        in = wac_input(t, r0, NULL);
        in.meas.pos_fresh = false;
        gnc_nav_update(&cfg, &st, &in, &out);
        CHECK(!out.bad_input);
    }
    CHECK(out.status == GNC_NAV_STALE && out.since_update_s > cfg.stale_s);
    in = wac_input(t, r0, NULL);  // same tick time again
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.bad_input && gnc_nav_counters(&st).time_errors == 1U);
    in = wac_input(t + 100.0, r0, NULL);  // gap beyond dt_max: restart from this measurement
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.reinitialised && out.status == GNC_NAV_UPDATED);
}

static void test_reacquire_after_persistent_rejects(void)
{
    const gnc_nav_config_t cfg = gnc_nav_config_default();
    static gnc_nav_state_t st;
    gnc_nav_reset(&st);
    gnc_nav_output_t out;
    const double r0[3] = {-100.0, 0.0, 0.0};
    const double r1[3] = {-130.0, 0.0, 0.0};  // a jump of 30 m, ~15 sigma
    const double v0[3] = {0.0, 0.0, 0.0};
    gnc_nav_input_t in = wac_input(0.0, r0, v0);
    gnc_nav_update(&cfg, &st, &in, &out);
    unsigned rejects = 0U;
    for (unsigned k = 1U; k <= cfg.reacquire_rejects + 1U; k++) {
        in = wac_input(0.5 * (double)k, r1, NULL);
        gnc_nav_update(&cfg, &st, &in, &out);
        rejects += (out.pos_reject == GNC_NAV_REJ_INNOVATION) ? 1U : 0U;
    }
    CHECK(rejects == cfg.reacquire_rejects);
    CHECK(out.reinitialised && fabs(out.x[0] - r1[0]) < 1e-12);
}

// The docking camera replaces the suite's position at close range: a hand-over to its position
// (velocity kept), then gated fusion; a WAC biased 8 cm across the line of sight (the fault matrix's
// 2 % of 4 m) no longer moves the estimate; the camera's outlier is an innovation reject; without
// the camera the suite's position is used again.
static void test_docking_camera_hand_over_and_fusion(void)
{
    const gnc_nav_config_t cfg = gnc_nav_config_default();
    static gnc_nav_state_t st;
    gnc_nav_reset(&st);
    gnc_nav_output_t out;
    const double truth[3] = {-4.0, 0.0, 0.0};
    const double biased[3] = {-4.0, 0.08, 0.0};
    const double v0[3] = {0.0, 0.0, 0.0};
    double t = 0.0;
    for (unsigned k = 0U; k < 40U; k++, t += 0.5) {  // 20 s on the biased WAC alone
        gnc_nav_input_t in = wac_input(t, biased, v0);
        gnc_nav_update(&cfg, &st, &in, &out);
        CHECK(!out.dcam);
    }
    CHECK(fabs(out.x[1] - 0.08) < 0.03);
    for (unsigned k = 0U; k < 40U; k++, t += 0.5) {
        gnc_nav_input_t in = wac_input(t, biased, v0);
        in.meas.dcam_valid = in.meas.dcam_fresh = true;
        memcpy(in.meas.dcam_rho_m, truth, sizeof truth);
        gnc_nav_update(&cfg, &st, &in, &out);
        CHECK(out.dcam && out.pos_reject == GNC_NAV_REJ_NONE && out.vel_reject == GNC_NAV_REJ_NONE);
        CHECK(fabs(out.x[1]) < 1e-3);  // the WAC's 8 cm are not in the estimate
        if (k == 0U) {
            CHECK(out.p_diag[0] == (0.001 + 0.001 * 4.0) * (0.001 + 0.001 * 4.0));  // the camera's sigma
        }
    }
    const gnc_nav_counters_t c = gnc_nav_counters(&st);
    CHECK(c.dcam_handovers == 1U && c.dcam_fused == 39U && c.vel_fused == 79U);  // the first WAC initialises
    gnc_nav_input_t in = wac_input(t, biased, v0);  // an outlier of the camera: 0.3 m, ~60 sigma
    in.meas.dcam_valid = in.meas.dcam_fresh = true;
    const double jump[3] = {-4.3, 0.0, 0.0};
    memcpy(in.meas.dcam_rho_m, jump, sizeof jump);
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(out.dcam && out.pos_reject == GNC_NAV_REJ_INNOVATION && out.bad_input);
    t += 0.5;
    in = wac_input(t, biased, v0);  // the camera gone: the WAC again, inside its 8.5 cm sigma
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(!out.dcam && out.pos_reject == GNC_NAV_REJ_NONE);
    in = wac_input(t + 0.5, truth, v0);
    in.meas.dcam_valid = true;  // flag set, frame not fresh: not used
    memcpy(in.meas.dcam_rho_m, truth, sizeof truth);
    gnc_nav_update(&cfg, &st, &in, &out);
    CHECK(!out.dcam);
}

void suite_nav(void)
{
    RUN_TEST(test_docking_camera_hand_over_and_fusion);
    RUN_TEST(test_elerm_matches_ground);
    RUN_TEST(test_discretise);
    RUN_TEST(test_golden_run);
    RUN_TEST(test_rejects_nonfinite_and_range);
    RUN_TEST(test_suite_changes_only_at_hold_points);
    RUN_TEST(test_stale_gap_and_time);
    RUN_TEST(test_reacquire_after_persistent_rejects);
}
