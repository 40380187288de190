// Unit tests: the node's own time in real time (gnc/node.h). The platform calls gnc_node_cycle once
// per own period, tick or not; without ticks every input ages, and a stale attitude or rate gives
// zero torque and zero thrust and SAFE (STOP) within the configured input age plus three periods,
// and nothing spins up afterwards however long the ticks stay away.
#include <math.h>
#include <string.h>

#include "check.h"
#include "ground_frames.h"
#include "gnc/arena.h"
#include "gnc/gnc_assert.h"
#include "gnc/node.h"
#include "gnc/vec3.h"

void suite_owntime(void);
arena_t *test_shared_arena(void);
gnc_node_t *test_shared_node(unsigned i);  // shared_nodes.c: the nodes the node suites share


static gnc_node_t *owntime_node(void)
{
    return test_shared_node(0U);
}

// Lockstep-like cycle k with the chaser off its hold point and turning: the PID commands a torque.
static void feed(gnc_node_t *n, ground_tx_t *g, uint32_t k)
{
    const double t = 0.5 * k;
    const double rho[3] = {-105.0, 3.0, -2.0};
    const double v[3] = {0.0, 0.0, 0.0};
    const double qv[3] = {0.05, 0.20, -0.10};
    const double w[3] = {0.002, -0.004, 0.003};
    gnc_frame_t f[12];
    size_t m = 0U;
    if ((k % 20U) == 0U) {
        ground_eph_set(g, &GROUND_EPH_NRHO, (uint8_t)((k / 20U) & 0x0FU), &f[m]);
        m += 4U;
    }
    ground_sensors(g, rho, v, qv, w, &f[m]);
    m += 6U;
    f[m++] = ground_tick(g, k, t);
    for (size_t i = 0U; i < m; i++) {
        (void)gnc_node_receive(n, &f[i]);
    }
}

static bool quiet(const gnc_node_t *n)
{
    const gnc_tx_outputs_t *o = gnc_node_outputs(n);
    unsigned on = 0U;
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        on += o->on_ticks[j];
    }
    return (on == 0U) && (gnc_v3_norm(o->torque_nm) == 0.0) && (gnc_v3_norm(o->force_n) == 0.0);
}

static void test_ticks_stop_in_real_time(void)
{
    gnc_node_t *n = owntime_node();
    CHECK(gnc_node_init(n, NULL));
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_frame_t out[GNC_NODE_MAX_TX];
    for (uint32_t k = 0U; k < 40U; k++) {
        feed(n, &g, k);
        (void)gnc_node_cycle(n, out, GNC_NODE_MAX_TX);
    }
    CHECK(gnc_node_outputs(n)->mode == GNC_MODE_HOLD && !quiet(n));  // commanding a torque when the ticks stop
    // The ground stops: no tick, no sensor frame; the platform's timer still runs one cycle per period.
    const double period = gnc_node_alloc_config(n)->pwm_period_s;
    const double age = n->cfg.mission.att_hold_s;  // the configured input age of the attitude and rate
    const uint32_t bound = (uint32_t)ceil(age / period) + 3U;
    uint32_t first_quiet = 0U;
    uint32_t loud_after = 0U;
    for (uint32_t p = 1U; p <= 600U; p++) {  // 5 minutes without a tick
        (void)gnc_node_cycle(n, out, GNC_NODE_MAX_TX);
        if (quiet(n) && (first_quiet == 0U)) {
            first_quiet = p;
        }
        loud_after += ((first_quiet != 0U) && !quiet(n)) ? 1U : 0U;
    }
    CHECK(first_quiet >= 1U && first_quiet <= bound);
    CHECK(loud_after == 0U);  // no torque, no thrust ever again: no spin-up
    CHECK(gnc_node_outputs(n)->mode == GNC_MODE_SAFE && gnc_node_outputs(n)->reason == GNC_REASON_SENSOR_LOSS);
    CHECK(n->mission.modes.safe_action == GNC_SAFE_STOP);
    gnc_node_counters_t c;
    gnc_node_get_counters(n, &c);
    CHECK(c.missing_ticks == 600U && c.untimed_max == 600U);
    // Ticks come back: own time resynchronises on the tick (no more untimed periods).
    feed(n, &g, 40U + 600U);
    (void)gnc_node_cycle(n, out, GNC_NODE_MAX_TX);
    CHECK(n->untimed_periods == 0U);
}

// In lockstep every cycle has its tick: own time is the tick's time and nothing goes stale.
static void test_lockstep_has_no_untimed_periods(void)
{
    gnc_node_t *n = owntime_node();
    CHECK(gnc_node_init(n, NULL));
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_frame_t out[GNC_NODE_MAX_TX];
    for (uint32_t k = 0U; k < 100U; k++) {
        if (k == 50U) {  // a ground HOLD while holding: accepted, only inhibits the automatic departure
            const gnc_frame_t cmd = ground_cmd(&g, (uint8_t)GNC_CMD_HOLD, 1U);
            (void)gnc_node_receive(n, &cmd);
        }
        feed(n, &g, k);
        (void)gnc_node_cycle(n, out, GNC_NODE_MAX_TX);
        CHECK(n->untimed_periods == 0U);
    }
    gnc_node_counters_t c;
    gnc_node_get_counters(n, &c);
    CHECK(c.missing_ticks == 0U && c.untimed_max == 0U && c.attitude_invalid == 0U && c.commands == 1U);
    CHECK(gnc_node_outputs(n)->mode == GNC_MODE_HOLD);
}

void suite_owntime(void)
{
    RUN_TEST(test_ticks_stop_in_real_time);
    RUN_TEST(test_lockstep_has_no_untimed_periods);
}
