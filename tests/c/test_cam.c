// Unit tests: the collision avoidance manoeuvre (gnc/cam.h). The chosen burn opens the range and its
// drift stays outside the keep-out sphere -- checked against the test world's time-varying ELERM
// (tests/c/data/mission_harness.h), not only against the planner's own model -- and the rule's
// edges: inside the sphere, ahead of the target, a large uncertainty, bad input, the config.
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "data/mission_harness.h"
#include "gnc/cam.h"
#include "gnc/vec3.h"

void suite_cam(void);

#define KEEPOUT_M 5.0

static void input_at(gnc_cam_input_t *in, const double x[6], double sigma_pos_m, double sigma_vel_mps)
{
    (void)memset(in, 0, sizeof *in);
    (void)memcpy(in->x, x, sizeof in->x);
    for (size_t i = 0U; i < 3U; i++) {
        in->p_diag[i] = sigma_pos_m * sigma_pos_m;
        in->p_diag[3U + i] = sigma_vel_mps * sigma_vel_mps;
    }
    mh_a(MG_LEG_EPOCH_S, in->a);
    in->keepout_m = KEEPOUT_M;
}

// Smallest range of the free drift from x (after an impulsive dv) in the test world's truth
// (time-varying ELERM, RK4 at 10 s) over `span_s`; also the range at the end.
static double truth_min_range(const double x[6], const double dv[3], double span_s, double *r_end)
{
    double y[6];
    (void)memcpy(y, x, sizeof y);
    gnc_v3_add(&y[3], dv, &y[3]);
    const double u[3] = {0.0, 0.0, 0.0};
    double r_min = gnc_v3_norm(y);
    const double h = 10.0;
    for (double t = 0.0; t < span_s; t += h) {
        mh_step(MG_LEG_EPOCH_S + t, h, u, y);
        r_min = fmin(r_min, gnc_v3_norm(y));
    }
    *r_end = gnc_v3_norm(y);
    return r_min;
}

// In the corridor at 6 m, still closing at 2 cm/s: back along the approach axis (-V-bar); the
// coast would not have been safe; the truth drift stays out for the 14 h the test world covers.
static void test_corridor_retreat(void)
{
    const gnc_cam_config_t cfg = gnc_cam_config_default();
    CHECK(gnc_cam_config_ok(&cfg));
    const double x[6] = {-6.0, 0.1, -0.05, 0.02, 0.0, 0.0};
    gnc_cam_input_t in;
    input_at(&in, x, 0.12, 0.002);
    gnc_cam_output_t out;
    gnc_cam_plan(&cfg, &in, &out);
    CHECK(out.valid && out.proven && out.passing > 0U);
    CHECK((out.candidate % GNC_CAM_DIRECTIONS) == 0U);  // -V-bar first
    CHECK(out.v_mps[0] < 0.0 && gnc_v3_dot(out.v_mps, x) > 0.0 && out.clearance_m > 0.0);
    bool coast_ok = true;
    const double coast = gnc_cam_clearance(&cfg, &in, &x[3], &coast_ok, NULL);
    CHECK(!coast_ok && coast < 0.0);  // closing: the coast is exactly what SAFE must never do
    bool ok = false;
    const double again = gnc_cam_clearance(&cfg, &in, out.v_mps, &ok, NULL);
    CHECK(ok && again == out.clearance_m);  // the single-candidate check agrees with the plan
    double r_end = 0.0;
    const double span = (double)(MG_EPH_COUNT - 2U) * MG_EPH_STEP_S;
    const double r_min = truth_min_range(x, out.dv_mps, span, &r_end);
    CHECK(r_min > 5.9 && r_end > 1000.0);  // never nearer than the start, kilometres away at the end
    printf("cam: corridor at 6 m: candidate %u, dv %.3f m/s, clearance %.2f m at %.0f s; truth over %.1f h: "
           "closest %.2f m, %.0f m at the end\n",
           (unsigned)out.candidate, gnc_v3_norm(out.dv_mps), out.clearance_m, out.t_closest_s, span / 3600.0, r_min,
           r_end);
}

// Inside the sphere (4 m from the centre, e.g. just short of berthing): the CAM still leaves it,
// the range growing from the start.
static void test_inside_the_sphere(void)
{
    const gnc_cam_config_t cfg = gnc_cam_config_default();
    const double x[6] = {-4.0, 0.0, 0.0, 0.005, 0.0, 0.0};
    gnc_cam_input_t in;
    input_at(&in, x, 0.05, 0.001);
    gnc_cam_output_t out;
    gnc_cam_plan(&cfg, &in, &out);
    CHECK(out.valid && out.proven && out.v_mps[0] < 0.0);
    double r_end = 0.0;
    CHECK(truth_min_range(x, out.dv_mps, 3600.0, &r_end) > 3.99 && r_end > 300.0);
}

// Ahead of the target on +V-bar: -V-bar would close the range and is no candidate.
static void test_ahead_of_the_target(void)
{
    const gnc_cam_config_t cfg = gnc_cam_config_default();
    const double x[6] = {30.0, 2.0, -1.0, -0.05, 0.0, 0.0};
    gnc_cam_input_t in;
    input_at(&in, x, 0.6, 0.006);
    gnc_cam_output_t out;
    gnc_cam_plan(&cfg, &in, &out);
    CHECK(out.valid && out.proven && (out.candidate % GNC_CAM_DIRECTIONS) != 0U);
    CHECK(gnc_v3_dot(out.v_mps, x) > 0.0);
    double r_end = 0.0;
    CHECK(truth_min_range(x, out.dv_mps, 36000.0, &r_end) > 29.0);
}

// An estimate too uncertain to prove anything (1 m/s velocity sigma): the best candidate is still
// flown, flagged unproven; bad input: no burn at all.
static void test_unproven_and_invalid(void)
{
    const gnc_cam_config_t cfg = gnc_cam_config_default();
    const double x[6] = {-20.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    gnc_cam_input_t in;
    input_at(&in, x, 5.0, 1.0);
    gnc_cam_output_t out;
    gnc_cam_plan(&cfg, &in, &out);
    CHECK(out.valid && !out.proven && out.passing == 0U && out.clearance_m < 0.0);
    CHECK(gnc_v3_dot(out.v_mps, x) > 0.0);
    input_at(&in, x, 0.1, 0.001);
    in.x[4] = NAN;
    gnc_cam_plan(&cfg, &in, &out);
    CHECK(!out.valid && gnc_v3_norm(out.dv_mps) == 0.0);
    input_at(&in, x, 0.1, 0.001);
    in.x[0] = 0.0;  // at the target centre: no direction is defined
    gnc_cam_plan(&cfg, &in, &out);
    CHECK(!out.valid);
}

static void test_config(void)
{
    gnc_cam_config_t c = gnc_cam_config_default();
    CHECK(gnc_cam_config_ok(&c));
    c.step_s = c.horizon_s / ((double)GNC_CAM_STEPS_MAX + 1.0);  // beyond the bounded loop
    CHECK(!gnc_cam_config_ok(&c));
    c = gnc_cam_config_default();
    c.speed_mps[1] = c.speed_mps[0];  // speeds must increase
    CHECK(!gnc_cam_config_ok(&c));
    c = gnc_cam_config_default();
    c.sigma_k = NAN;
    CHECK(!gnc_cam_config_ok(&c));
    CHECK(!gnc_cam_config_ok(NULL));
}

void suite_cam(void)
{
    RUN_TEST(test_corridor_retreat);
    RUN_TEST(test_inside_the_sphere);
    RUN_TEST(test_ahead_of_the_target);
    RUN_TEST(test_unproven_and_invalid);
    RUN_TEST(test_config);
}
