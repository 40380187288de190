// Unit tests: LUT allocation, uniform scaling, PWM quantisation and minimum impulse bit.
#include <math.h>
#include <string.h>

#include "check.h"
#include "g9_layout.h"
#include "gnc/alloc.h"
#include "thruster_lut.h"

void suite_alloc(void);

static const gnc_alloc_config_t CFG = {0.5, 0.005};

static void test_g9_table_columns_are_pure_unit_demands(void)
{
    const gnc_alloc_table_t *t = &G9_TABLE;
    CHECK(gnc_alloc_check(t, &CFG));
    for (unsigned i = 0U; i < GNC_ALLOC_DOF; i++) {
        double wp[GNC_ALLOC_DOF];
        double wn[GNC_ALLOC_DOF];
        g9_wrench(t->pos[i], wp);
        g9_wrench(t->neg[i], wn);
        for (unsigned k = 0U; k < GNC_ALLOC_DOF; k++) {
            CHECK_NEAR(wp[k], (k == i) ? 1.0 : 0.0, 1e-15);
            CHECK_NEAR(wn[k], (k == i) ? -1.0 : 0.0, 1e-15);
        }
    }
}

static void test_flight_table_is_minimum_fuel_on_the_same_layout(void)
{
    const gnc_alloc_table_t *t = gnc_alloc_flight_table();
    CHECK(gnc_alloc_check(t, &CFG));
    CHECK(gnc_thruster_force_n == G9_FORCE_N);
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        for (unsigned k = 0U; k < 3U; k++) {
            CHECK(gnc_thruster_position_m[j][k] == G9_POS[j][k]);
            CHECK(gnc_thruster_direction[j][k] == G9_DIR[j][k]);
        }
    }
    for (unsigned i = 0U; i < GNC_ALLOC_DOF; i++) {
        double wp[GNC_ALLOC_DOF];
        double wn[GNC_ALLOC_DOF];
        g9_wrench(t->pos[i], wp);
        g9_wrench(t->neg[i], wn);
        double cost_lut = 0.0;
        double cost_hand = 0.0;
        for (unsigned k = 0U; k < GNC_ALLOC_DOF; k++) {
            CHECK_NEAR(wp[k], (k == i) ? 1.0 : 0.0, 1e-9);
            CHECK_NEAR(wn[k], (k == i) ? -1.0 : 0.0, 1e-9);
        }
        for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
            cost_lut += t->pos[i][j] + t->neg[i][j];
            cost_hand += G9_TABLE.pos[i][j] + G9_TABLE.neg[i][j];
        }
        CHECK_NEAR(cost_lut, cost_hand, 1e-9);  // the LP optimum equals the hand-derived pairs
    }
}

static void test_reproduces_demand_within_quantisation(void)
{
    const double demands[4][GNC_ALLOC_DOF] = {
        {0.0, 0.0, 0.0, 3.0, -7.5, 11.0},
        {2.0, -1.5, 0.7, 0.0, 0.0, 0.0},
        {-4.0, 3.0, -2.0, -12.0, 4.0, -6.0},
        {0.0, 0.0, 0.0, 59.0, 0.0, 0.0},  // just under the Nx authority (60 N.m)
    };
    for (unsigned d = 0U; d < 4U; d++) {
        gnc_alloc_output_t out;
        CHECK(gnc_alloc_run(&G9_TABLE, &CFG, demands[d], &out));
        CHECK(out.scale == 1.0);
        double w[GNC_ALLOC_THRUSTERS];
        for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
            w[j] = (out.on_ticks[j] * GNC_ALLOC_TICK_S) / CFG.pwm_period_s;  // delivered duty
            CHECK(out.duty[j] >= 0.0 && out.duty[j] <= 1.0);
        }
        double got[GNC_ALLOC_DOF];
        g9_wrench(w, got);
        // Per-thruster error <= q/2 over T: force error <= n * 10 N * 0.125e-3 / 2 / 0.5 per axis.
        const double q_duty = 0.5 * GNC_ALLOC_TICK_S / CFG.pwm_period_s;
        CHECK(out.dropped == 0U);
        for (unsigned k = 0U; k < 3U; k++) {
            CHECK_NEAR(got[k], demands[d][k], 16.0 * G9_FORCE_N * q_duty);
            CHECK_NEAR(got[3U + k], demands[d][3U + k], 16.0 * G9_FORCE_N * 1.5 * q_duty);
        }
    }
}

static void test_saturation_scales_uniformly(void)
{
    // 90 N.m about y and 45 about z: 3x and 1.5x the 30 N.m authority. Scaled by 1/3, direction kept.
    const double tau[GNC_ALLOC_DOF] = {0.0, 0.0, 0.0, 0.0, 90.0, 45.0};
    gnc_alloc_output_t out;
    CHECK(gnc_alloc_run(&G9_TABLE, &CFG, tau, &out));
    CHECK_NEAR(out.scale, 1.0 / 3.0, 1e-15);
    double got[GNC_ALLOC_DOF];
    g9_wrench(out.duty, got);
    CHECK_NEAR(got[4], 30.0, 1e-12);
    CHECK_NEAR(got[5], 15.0, 1e-12);
    double peak = 0.0;
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        peak = fmax(peak, out.duty[j]);
        CHECK(out.on_ticks[j] <= 4000U);  // never longer than the period
    }
    CHECK(peak == 1.0);
    // Huge and non-finite demands: still duties in [0,1], NaN reported and treated as 0.
    const double wild[GNC_ALLOC_DOF] = {1e300, -1e300, NAN, INFINITY, -5.0, 0.0};
    CHECK(!gnc_alloc_run(&G9_TABLE, &CFG, wild, &out));
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        CHECK(out.duty[j] >= 0.0 && out.duty[j] <= 1.0 && out.on_ticks[j] <= 4000U);
    }
}

static void test_minimum_impulse_bit_and_quantisation(void)
{
    // 1 N.m about y: 1/30 duty on two thrusters -> 16.67 ms -> 133 ticks (16.625 ms).
    const double small[GNC_ALLOC_DOF] = {0.0, 0.0, 0.0, 0.0, 1.0, 0.0};
    gnc_alloc_output_t out;
    CHECK(gnc_alloc_run(&G9_TABLE, &CFG, small, &out));
    CHECK(out.on_ticks[3] == 133U && out.on_ticks[5] == 133U);
    // 0.25 N.m: 4.17 ms < 5 ms minimum -> both dropped, nothing fires.
    const double tiny[GNC_ALLOC_DOF] = {0.0, 0.0, 0.0, 0.0, 0.25, 0.0};
    CHECK(gnc_alloc_run(&G9_TABLE, &CFG, tiny, &out));
    CHECK(out.dropped == 2U);
    unsigned on = 0U;
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        on += out.on_ticks[j];
    }
    CHECK(on == 0U);
    // 0.30 N.m: 5.0 ms exactly at the minimum: kept (40 ticks).
    const double edge[GNC_ALLOC_DOF] = {0.0, 0.0, 0.0, 0.0, 0.30, 0.0};
    CHECK(gnc_alloc_run(&G9_TABLE, &CFG, edge, &out));
    CHECK(out.on_ticks[3] == 40U && out.dropped == 0U);
}

static void test_check_rejects_bad_tables_and_configs(void)
{
    double pos[GNC_ALLOC_DOF][GNC_ALLOC_THRUSTERS];
    double neg[GNC_ALLOC_DOF][GNC_ALLOC_THRUSTERS];
    memset(pos, 0, sizeof pos);
    memset(neg, 0, sizeof neg);
    gnc_alloc_table_t t = {(const double(*)[GNC_ALLOC_THRUSTERS])pos, (const double(*)[GNC_ALLOC_THRUSTERS])neg};
    CHECK(gnc_alloc_check(&t, &CFG));
    neg[2][5] = -0.1;
    CHECK(!gnc_alloc_check(&t, &CFG));
    neg[2][5] = NAN;
    CHECK(!gnc_alloc_check(&t, &CFG));
    neg[2][5] = 0.0;
    const gnc_alloc_config_t too_long = {1.5, 0.005};
    const gnc_alloc_config_t zero = {0.0, 0.005};
    CHECK(!gnc_alloc_check(&t, &too_long));
    CHECK(!gnc_alloc_check(&t, &zero));
    CHECK(!gnc_alloc_check(NULL, &CFG));
}

void suite_alloc(void)
{
    RUN_TEST(test_g9_table_columns_are_pure_unit_demands);
    RUN_TEST(test_flight_table_is_minimum_fuel_on_the_same_layout);
    RUN_TEST(test_reproduces_demand_within_quantisation);
    RUN_TEST(test_saturation_scales_uniformly);
    RUN_TEST(test_minimum_impulse_bit_and_quantisation);
    RUN_TEST(test_check_rejects_bad_tables_and_configs);
}
