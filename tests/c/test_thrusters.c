// Unit tests: the thruster model as a flight configuration (gnc_thrusters_t, gnc/alloc.h). The two
// valve models come from the generated vehicle data; the selection reaches the attitude law's
// minimum pulse and impulse bit, the allocation's minimum on-time and the realised-force model; a
// bad selection fails the configuration check, and the default configuration is the real valves.
#include <math.h>
#include <string.h>

#include "check.h"
#include "gnc/alloc.h"
#include "gnc/attitude.h"
#include "gnc/mission.h"
#include "gnc/node.h"
#include "vehicle_params.h"

void suite_thrusters(void);
gnc_node_t *test_shared_node(unsigned i);  // shared_nodes.c: the nodes the node suites share

static const double DT = 0.5;

// Duty per N.m of the most loaded thruster for a pure torque about axis i (the law's pulse thrusters).
static double pulse_duty(unsigned i)
{
    const gnc_alloc_table_t *t = gnc_alloc_flight_table();
    double d = 0.0;
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        d = fmax(d, fmax(t->pos[3U + i][j], t->neg[3U + i][j]));
    }
    return d;
}

static void test_valve_models_are_the_vehicle_data(void)
{
    const gnc_alloc_valve_t *real = gnc_alloc_valve((uint32_t)GNC_THRUSTERS_NONIDEAL);
    const gnc_alloc_valve_t *ideal = gnc_alloc_valve((uint32_t)GNC_THRUSTERS_IDEAL);
    CHECK((real != NULL) && (ideal != NULL) && (real != ideal));
    CHECK(real->min_on_s == GNC_VEHICLE_THRUSTER_MIN_ON_S && real->eff_c1 == GNC_VEHICLE_THRUSTER_EFF_C1);
    CHECK(ideal->min_on_s == GNC_VEHICLE_THRUSTER_IDEAL_MIN_ON_S && ideal->eff_c1 == GNC_VEHICLE_THRUSTER_IDEAL_EFF_C1);
    CHECK(ideal->min_on_s == 0.0 && ideal->eff_c1 == 0.0);  // the simulator's ideal valves: any on-time, eta 1
    CHECK(gnc_alloc_valve(GNC_THRUSTER_MODELS) == NULL && gnc_alloc_geometry(GNC_THRUSTER_MODELS) == NULL);
    CHECK(!gnc_alloc_thrusters_ok(GNC_THRUSTER_MODELS) && !gnc_alloc_thrusters_ok(UINT32_MAX));
    CHECK(gnc_alloc_geometry((uint32_t)GNC_THRUSTERS_NONIDEAL) == gnc_alloc_flight_geometry());
    const gnc_alloc_geometry_t *gi = gnc_alloc_geometry((uint32_t)GNC_THRUSTERS_IDEAL);
    CHECK(gnc_alloc_efficiency(gi, 0.010, DT - 0.010) == 1.0);
    CHECK(gnc_alloc_efficiency(gnc_alloc_flight_geometry(), 0.010, DT - 0.010) < 0.62);
}

// The selection reaches the attitude law: the same impulse bit (the real valves', to within one ICD
// tick) made by a 10 ms pulse at eta 0.61 or by the shortest whole-tick pulse at eta 1; the node's
// allocation fires exactly that pulse and its realised-torque model delivers exactly that impulse.
static void test_selection_reaches_the_law_and_the_allocation(void)
{
    static gnc_node_config_t real;
    static gnc_node_config_t ideal;
    gnc_node_default_config(&real);
    gnc_node_default_config(&ideal);
    CHECK(real.mission.thrusters == (uint32_t)GNC_THRUSTERS_NONIDEAL);  // the default: the real valves
    CHECK(gnc_node_config_set_thrusters(&ideal, (uint32_t)GNC_THRUSTERS_IDEAL));
    CHECK(gnc_node_config_ok(&real) && gnc_node_config_ok(&ideal));
    CHECK(ideal.mission.thrusters == (uint32_t)GNC_THRUSTERS_IDEAL);
    CHECK(real.alloc.min_on_s == GNC_VEHICLE_THRUSTER_MIN_ON_S);
    CHECK(ideal.alloc.min_on_s == GNC_VEHICLE_THRUSTER_IDEAL_MIN_ON_S);
    const double eta = gnc_alloc_efficiency(gnc_alloc_flight_geometry(), GNC_VEHICLE_THRUSTER_MIN_ON_S,
                                            DT - GNC_VEHICLE_THRUSTER_MIN_ON_S);
    const gnc_node_config_t *cfgs[2] = {&real, &ideal};
    const unsigned want_ticks[2] = {80U, 49U};  // 10 ms; ceil(0.6096 x 80) = 49 ticks = 6.125 ms
    for (unsigned m = 0U; m < 2U; m++) {
        const gnc_node_config_t *c = cfgs[m];
        const gnc_alloc_geometry_t *geom = gnc_alloc_geometry(c->mission.thrusters);
        for (unsigned i = 0U; i < 3U; i++) {
            const double bit_real = eta * GNC_VEHICLE_THRUSTER_MIN_ON_S / pulse_duty(i);
            const double h = c->mission.att.impulse_bit_nms[i];
            CHECK(h >= bit_real * (1.0 - 1e-12));
            CHECK(h <= bit_real + (GNC_ALLOC_TICK_S / pulse_duty(i)));  // at most one tick more
            double tau[GNC_ALLOC_DOF] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
            tau[3U + i] = c->mission.att.pulse_torque_nm[i];
            gnc_alloc_carry_t carry;
            gnc_alloc_carry_reset(&carry);
            gnc_alloc_output_t out;
            (void)gnc_alloc_run_carry(gnc_alloc_flight_table(), &c->alloc, tau, &carry, &out);
            unsigned longest = 0U;
            for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
                longest = (out.on_ticks[j] > longest) ? out.on_ticks[j] : longest;
            }
            CHECK(longest == want_ticks[m]);
            double f[3];
            double n[3];
            gnc_alloc_realised(geom, out.on_ticks, DT, f, n);
            CHECK_NEAR(n[i] * DT, h, 1e-12);  // the modelled impulse is the one the configured valves make
        }
    }
    CHECK_NEAR(ideal.mission.att.impulse_bit_nms[1] / real.mission.att.impulse_bit_nms[1], 1.0048, 1e-3);
    // A sub-minimum demand: the real valves' allocation defers it, the ideal valves fire it at once.
    const double small[GNC_ALLOC_DOF] = {0.0, 0.0, 0.0, 0.0, 0.1 * real.mission.att.pulse_torque_nm[1], 0.0};
    gnc_alloc_carry_t carry;
    gnc_alloc_output_t out;
    gnc_alloc_carry_reset(&carry);
    (void)gnc_alloc_run_carry(gnc_alloc_flight_table(), &real.alloc, small, &carry, &out);
    CHECK(out.dropped == 2U);
    gnc_alloc_carry_reset(&carry);
    (void)gnc_alloc_run_carry(gnc_alloc_flight_table(), &ideal.alloc, small, &carry, &out);
    unsigned fired = 0U;
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        fired += (out.on_ticks[j] == 8U) ? 1U : 0U;  // 0.1 x 80 ticks
    }
    CHECK(out.dropped == 0U && fired == 2U);
}

// The model survives a period change (gnc_mission_config_set_period re-sizes the pulse at the new period).
static void test_period_change_keeps_the_model(void)
{
    static gnc_node_config_t cfg;
    static gnc_node_config_t want;
    CHECK(gnc_node_default_config_period(&cfg, 1.0));
    CHECK(gnc_node_config_set_thrusters(&cfg, (uint32_t)GNC_THRUSTERS_IDEAL));
    gnc_mission_config_t m = cfg.mission;
    gnc_mission_config_set_period(&m, 1.0);
    CHECK(memcmp(&m.att, &cfg.mission.att, sizeof m.att) == 0);
    CHECK(m.thrusters == (uint32_t)GNC_THRUSTERS_IDEAL);
    // ...and equals the ideal sizing at 1 s done directly.
    CHECK(gnc_node_default_config_period(&want, 1.0));
    CHECK(gnc_attitude_set_thrusters(&want.mission.att, (uint32_t)GNC_THRUSTERS_IDEAL));
    CHECK(memcmp(want.mission.att.impulse_bit_nms, cfg.mission.att.impulse_bit_nms, sizeof want.mission.att.impulse_bit_nms) == 0);
    CHECK(cfg.alloc.min_on_s == 0.0 && cfg.alloc.pwm_period_s == 1.0 && gnc_node_config_ok(&cfg));
}

// A bad selection is refused by the setters (config unchanged) and fails the configuration check;
// so does an allocation minimum below the configured valves' own.
static void test_bad_selection_fails_the_check(void)
{
    static gnc_node_config_t cfg;
    static gnc_node_config_t before;
    gnc_node_default_config(&cfg);
    before = cfg;
    CHECK(!gnc_node_config_set_thrusters(&cfg, GNC_THRUSTER_MODELS));
    CHECK(!gnc_node_config_set_thrusters(&cfg, 7U));
    CHECK(memcmp(&cfg, &before, sizeof cfg) == 0);
    gnc_attitude_config_t att = cfg.mission.att;
    CHECK(!gnc_attitude_set_thrusters(&att, 2U));
    CHECK(memcmp(&att, &cfg.mission.att, sizeof att) == 0);
    cfg.mission.thrusters = 2U;
    CHECK(!gnc_mission_config_ok(&cfg.mission));
    CHECK(!gnc_node_config_ok(&cfg));
    cfg = before;
    cfg.alloc.min_on_s = 0.5 * GNC_VEHICLE_THRUSTER_MIN_ON_S;  // would plan pulses the real valves drop
    CHECK(!gnc_node_config_ok(&cfg));
    CHECK(gnc_node_config_set_thrusters(&cfg, (uint32_t)GNC_THRUSTERS_IDEAL) && gnc_node_config_ok(&cfg));
    // The node refuses a bad selection at init: defaults (the real valves) and counted.
    cfg = before;
    cfg.mission.thrusters = 5U;
    gnc_node_t *node = test_shared_node(0U);
    CHECK(!gnc_node_init(node, &cfg));
    gnc_node_counters_t c;
    gnc_node_get_counters(node, &c);
    CHECK(c.config_rejected == 1U);
    CHECK(gnc_node_thrusters(node) == (uint32_t)GNC_THRUSTERS_NONIDEAL);
    CHECK(gnc_node_alloc_config(node)->min_on_s == GNC_VEHICLE_THRUSTER_MIN_ON_S);
    // A good one is what the node runs with.
    CHECK(gnc_node_config_set_thrusters(&cfg, (uint32_t)GNC_THRUSTERS_IDEAL));
    CHECK(gnc_node_init(node, &cfg));
    CHECK(gnc_node_thrusters(node) == (uint32_t)GNC_THRUSTERS_IDEAL);
    CHECK(gnc_node_alloc_config(node)->min_on_s == 0.0);
    CHECK(gnc_node_init(node, NULL) && gnc_node_thrusters(node) == (uint32_t)GNC_THRUSTERS_NONIDEAL);
}

void suite_thrusters(void)
{
    RUN_TEST(test_valve_models_are_the_vehicle_data);
    RUN_TEST(test_selection_reaches_the_law_and_the_allocation);
    RUN_TEST(test_period_change_keeps_the_model);
    RUN_TEST(test_bad_selection_fails_the_check);
}
