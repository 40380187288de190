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

// The realised wrench of the on-times equals the wrench of the delivered duties (independent
// computation: g9_wrench uses vec3 cross products on the hand-written layout).
static gnc_alloc_geometry_t ideal_geometry(void)
{
    gnc_alloc_geometry_t g = *gnc_alloc_flight_geometry();
    g.eff_c1 = 0.0;  // rectangular pulses of exactly F t_on
    return g;
}

static void test_realised_wrench_matches_delivered_duty(void)
{
    const gnc_alloc_geometry_t ideal = ideal_geometry();
    const double tau[GNC_ALLOC_DOF] = {-4.0, 3.0, -2.0, -12.0, 4.0, -6.0};
    gnc_alloc_output_t out;
    CHECK(gnc_alloc_run(gnc_alloc_flight_table(), &CFG, tau, &out));
    double f[3];
    double n[3];
    gnc_alloc_realised(&ideal, out.on_ticks, CFG.pwm_period_s, f, n);
    double w[GNC_ALLOC_THRUSTERS];
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        w[j] = (out.on_ticks[j] * GNC_ALLOC_TICK_S) / CFG.pwm_period_s;
    }
    double got[GNC_ALLOC_DOF];
    g9_wrench(w, got);
    for (unsigned k = 0U; k < 3U; k++) {
        CHECK_NEAR(f[k], got[k], 1e-12);
        CHECK_NEAR(n[k], got[3U + k], 1e-12);
        CHECK_NEAR(f[k], tau[k], 0.05);  // and close to the demand (quantisation only)
    }
    // Sub-minimum demand without carry: nothing realised (the failure this module's carry fixes).
    const double small[GNC_ALLOC_DOF] = {0.38, 0.0, 0.0, 0.0, 0.0, 0.0};
    CHECK(gnc_alloc_run(gnc_alloc_flight_table(), &CFG, small, &out));
    gnc_alloc_realised(gnc_alloc_flight_geometry(), out.on_ticks, CFG.pwm_period_s, f, n);
    CHECK(f[0] == 0.0 && out.dropped > 0U);
    // Impulse-bit efficiency of the flight calibration, [B21] eq 26 with c1 = 5, c2 = 50: one 10 ms
    // pulse (t_off = 490 ms) delivers exp(-5 / (10 + 50/490)) = 0.6098 of F t_on.
    uint16_t one[GNC_ALLOC_THRUSTERS];
    memset(one, 0, sizeof one);
    one[4] = 80U;  // +x thruster, 10 ms
    gnc_alloc_realised(gnc_alloc_flight_geometry(), one, CFG.pwm_period_s, f, n);
    CHECK_NEAR(f[0], exp(-5.0 / (10.0 + 50.0 / 490.0)) * 10.0 * 0.010 / 0.5, 1e-12);
    one[4] = 4000U;  // continuous firing: eta = 1
    gnc_alloc_realised(gnc_alloc_flight_geometry(), one, CFG.pwm_period_s, f, n);
    CHECK_NEAR(f[0], 10.0, 1e-12);
}

// Error feedback: a steady sub-minimum force is delivered on average (within one minimum pulse
// over the whole run), with no torque, every on-time either 0 or >= the minimum, duty in [0, 1].
static void test_carry_delivers_small_demands_on_average(void)
{
    const double demands[3][GNC_ALLOC_DOF] = {
        {0.38, 0.0, 0.0, 0.0, 0.0, 0.0},      // 4.75 ms per thruster: the lead's SIL case
        {-0.11, 0.07, -0.02, 0.0, 0.0, 0.0},  // mixed small force
        {0.0, 0.0, 0.0, 0.05, -0.12, 0.2},    // small torques
    };
    for (unsigned d = 0U; d < 3U; d++) {
        const gnc_alloc_geometry_t ideal = ideal_geometry();
        gnc_alloc_carry_t carry;
        gnc_alloc_carry_reset(&carry);
        double sum[GNC_ALLOC_DOF] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        const unsigned cycles = 400U;
        unsigned fired = 0U;
        for (unsigned c = 0U; c < cycles; c++) {
            gnc_alloc_output_t out;
            CHECK(gnc_alloc_run_carry(gnc_alloc_flight_table(), &CFG, demands[d], &carry, &out));
            for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
                CHECK((out.on_ticks[j] == 0U) || (out.on_ticks[j] >= 40U));
                CHECK(out.duty[j] >= 0.0 && out.duty[j] <= 1.0);
                CHECK(carry.owed_ticks[j] >= -0.5 && carry.owed_ticks[j] < 40.0);
                fired += (out.on_ticks[j] > 0U) ? 1U : 0U;
            }
            double f[3];
            double n[3];
            gnc_alloc_realised(&ideal, out.on_ticks, CFG.pwm_period_s, f, n);
            for (unsigned k = 0U; k < 3U; k++) {
                sum[k] += f[k];
                sum[3U + k] += n[k];
            }
        }
        CHECK(fired > 0U);
        // One minimum pulse of all 16 thrusters over the run bounds the impulse error.
        const double bound = 16.0 * 10.0 * 0.005 / CFG.pwm_period_s / (double)cycles * 1.5 + 1e-12;
        for (unsigned k = 0U; k < GNC_ALLOC_DOF; k++) {
            CHECK_NEAR(sum[k] / (double)cycles, demands[d][k], bound);
        }
    }
}

// Determinism and forgetting: the same demands from the same carry give the same bytes; a
// thruster the demand stops using owes nothing (no pulse against a reversed command).
static void test_carry_is_deterministic_and_forgets_unused_thrusters(void)
{
    gnc_alloc_carry_t a;
    gnc_alloc_carry_t b;
    gnc_alloc_carry_reset(&a);
    gnc_alloc_carry_reset(&b);
    const double plus[GNC_ALLOC_DOF] = {0.3, 0.0, 0.0, 0.0, 0.0, 0.0};
    const double minus[GNC_ALLOC_DOF] = {-0.3, 0.0, 0.0, 0.0, 0.0, 0.0};
    gnc_alloc_output_t oa;
    gnc_alloc_output_t ob;
    CHECK(gnc_alloc_run_carry(gnc_alloc_flight_table(), &CFG, plus, &a, &oa));
    CHECK(gnc_alloc_run_carry(gnc_alloc_flight_table(), &CFG, plus, &b, &ob));
    CHECK(memcmp(oa.on_ticks, ob.on_ticks, sizeof oa.on_ticks) == 0);
    CHECK(memcmp(&a, &b, sizeof a) == 0);
    CHECK(oa.dropped > 0U);  // 0.3 N: 3.75 ms, deferred
    CHECK(gnc_alloc_run_carry(gnc_alloc_flight_table(), &CFG, minus, &a, &oa));
    double f[3];
    double n[3];
    for (unsigned c = 0U; c < 4U; c++) {
        CHECK(gnc_alloc_run_carry(gnc_alloc_flight_table(), &CFG, minus, &a, &oa));
        gnc_alloc_realised(gnc_alloc_flight_geometry(), oa.on_ticks, CFG.pwm_period_s, f, n);
        CHECK(f[0] <= 0.0);  // never a +x pulse from the old remainder
    }
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        const double p = gnc_alloc_flight_table()->pos[0][j];
        CHECK((p == 0.0) || (a.owed_ticks[j] == 0.0));
    }
}

void suite_alloc(void)
{
    RUN_TEST(test_g9_table_columns_are_pure_unit_demands);
    RUN_TEST(test_flight_table_is_minimum_fuel_on_the_same_layout);
    RUN_TEST(test_reproduces_demand_within_quantisation);
    RUN_TEST(test_saturation_scales_uniformly);
    RUN_TEST(test_minimum_impulse_bit_and_quantisation);
    RUN_TEST(test_check_rejects_bad_tables_and_configs);
    RUN_TEST(test_realised_wrench_matches_delivered_duty);
    RUN_TEST(test_carry_delivers_small_demands_on_average);
    RUN_TEST(test_carry_is_deterministic_and_forgets_unused_thrusters);
}
