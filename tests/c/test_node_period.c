// Unit tests: the node at another control (= PWM) period (gnc_node_default_config_period), as
// gnc_flight --period and SIL use it for the 1 Hz comparison runs. The range is enforced, every
// period-dependent field follows the period, 0.5 s reproduces the default configuration, a 1 s node
// flies on-times up to the full second with every duty in [0, 1].
#include <math.h>
#include <string.h>

#include "check.h"
#include "ground_frames.h"
#include "gnc/arena.h"
#include "gnc/gnc_assert.h"
#include "gnc/node.h"
#include "gnc/tx.h"

void suite_node_period(void);
arena_t *test_shared_arena(void);
gnc_node_t *test_shared_node(unsigned i);  // shared_nodes.c: the nodes the node suites share

// Two nodes (~270 kB each) carved once from the runner's shared arena, as test_node.c does, so
// the Cortex-M7 image keeps its .bss small.

static gnc_node_t *period_node(unsigned i)
{
    return test_shared_node(i);
}

#define TICKS_PER_S 8000U  // 1 s in GNC_ALLOC_TICK_S
#define MAX_IN 12U

static void test_period_range_is_enforced(void)
{
    CHECK(gnc_node_period_ok(0.5) && gnc_node_period_ok(1.0));
    CHECK(gnc_node_period_ok(GNC_NODE_PERIOD_MIN_S) && gnc_node_period_ok(GNC_NODE_PERIOD_MAX_S));
    CHECK(!gnc_node_period_ok(0.0) && !gnc_node_period_ok(-0.5) && !gnc_node_period_ok(0.049));
    CHECK(!gnc_node_period_ok(1.0001) && !gnc_node_period_ok(1.023875));  // the ICD field, not the node
    CHECK(!gnc_node_period_ok(NAN) && !gnc_node_period_ok(INFINITY));
    // A rejected period leaves the 0.5 s defaults, never a half-set configuration.
    static gnc_node_config_t def;
    static gnc_node_config_t cfg;
    gnc_node_default_config(&def);
    memset(&cfg, 0x5A, sizeof cfg);
    CHECK(!gnc_node_default_config_period(&cfg, 2.0));
    CHECK(memcmp(&cfg, &def, sizeof cfg) == 0);
    CHECK(!gnc_node_default_config_period(&cfg, NAN));
    CHECK(memcmp(&cfg, &def, sizeof cfg) == 0);
    CHECK(gnc_node_config_sizeof() == sizeof(gnc_node_config_t));
}

static void test_every_period_field_follows(void)
{
    static gnc_node_config_t def;
    static gnc_node_config_t half;
    static gnc_node_config_t one;
    gnc_node_default_config(&def);
    // 0.5 s is the default configuration, byte for byte (both start from a cleared struct).
    CHECK(gnc_node_default_config_period(&half, 0.5));
    CHECK(memcmp(&half, &def, sizeof def) == 0);
    CHECK(gnc_node_default_config_period(&one, 1.0));
    CHECK(gnc_node_config_ok(&one));
    CHECK(one.alloc.pwm_period_s == 1.0 && one.mission.guid.dt_s == 1.0 && one.mission.att.dt_s == 1.0);
    CHECK(one.alloc.min_on_s == def.alloc.min_on_s);  // the valves' minimum does not depend on the period
    // Attitude tuning: the attitude module's own defaults at 1 s, same inertia and authority; the
    // mission's choice of law (phase plane or PID) is kept.
    gnc_attitude_config_t att;
    gnc_attitude_default_config(&att, def.mission.sdre.inertia_kgm2, def.mission.att.torque_max_nm, 1.0);
    att.phase_plane = def.mission.att.phase_plane;
    CHECK(memcmp(&att, &one.mission.att, sizeof att) == 0);
    // Persistence in time, not in cycles: e.g. bad input 6 cycles (3 s), cone 4 cycles (2 s) at 0.5 s.
    CHECK(one.mission.modes.bad_input_cycles == ((def.mission.modes.bad_input_cycles + 1U) / 2U));
    CHECK(one.mission.modes.cone_cycles == ((def.mission.modes.cone_cycles + 1U) / 2U));
    // The target-attitude filter's step, its coast limit, the gate and berthing dwells and the SDRE gain hold
    // (half the cycles at twice the period, rounded half up).
    CHECK(one.mission.tgt_att.dt_s == 1.0);
    CHECK(one.mission.tgt_att.max_coast_cycles == ((def.mission.tgt_att.max_coast_cycles + 1U) / 2U));
    CHECK(one.mission.berth.dt_s == 1.0);
    // The gate's 1 s dwell is 2 cycles at 0.5 s and stays 2 at 1 s (never fewer than 2).
    CHECK(def.mission.berth.gate_dwell_cycles == 2U && one.mission.berth.gate_dwell_cycles == 2U);
    CHECK(one.mission.berth.berth_dwell_cycles == ((def.mission.berth.berth_dwell_cycles + 1U) / 2U));
    CHECK(one.mission.sdre.hold_cycles_max == ((def.mission.sdre.hold_cycles_max + 1U) / 2U));
    one.mission.tgt_att = def.mission.tgt_att;
    one.mission.berth = def.mission.berth;
    one.mission.sdre.hold_cycles_max = def.mission.sdre.hold_cycles_max;
    // Everything else is the default.
    one.alloc.pwm_period_s = 0.5;
    one.mission.guid.dt_s = 0.5;
    one.mission.att = def.mission.att;
    // FINAL's last-metres law: the mission's attitude tuning at 1 s with the same dead bands.
    CHECK(one.mission.att_final.dt_s == 1.0 && one.mission.att_final.phase_plane);
    CHECK(one.mission.att_final.pp_deadband_rad[GNC_ATT_REF_RELATIVE] ==
          def.mission.att_final.pp_deadband_rad[GNC_ATT_REF_RELATIVE]);
    CHECK(one.mission.att_final.pp_outward_factor == def.mission.att_final.pp_outward_factor);
    one.mission.att_final = def.mission.att_final;
    one.mission.modes = def.mission.modes;
    CHECK(memcmp(&one, &def, sizeof def) == 0);
}

// Cycle k: the chaser 200 m behind on V-bar, held at a 29 deg pitch error (no truth: the attitude
// stays), so the pointing PID saturates its torque and the LUT asks for full-period pulses.
static size_t slew_frames(ground_tx_t *g, uint32_t k, double period_s, gnc_frame_t f[MAX_IN])
{
    const double rho[3] = {-200.0, 0.0, 0.0};
    const double v[3] = {0.0, 0.0, 0.0};
    const double qv[3] = {0.0, 0.25, 0.0};
    const double w[3] = {0.0, 0.0, 0.0};
    size_t n = 0U;
    if ((k % 10U) == 0U) {
        ground_eph_set(g, &GROUND_EPH_NRHO, (uint8_t)((k / 10U) & 0x0FU), &f[n]);
        n += 4U;
    }
    ground_sensors(g, rho, v, qv, w, &f[n]);
    n += 6U;
    f[n++] = ground_tick(g, k, period_s * (double)k);
    return n;
}

// Runs cycles k0 .. k0+cycles-1 of slew_frames on `node` at `period_s` (ground counters in `g`);
// returns the largest on-time [ticks] and checks that the frames carry what the node allocated
// and that every duty is in [0, 1].
static unsigned fly(gnc_node_t *node, ground_tx_t *g, uint32_t k0, double period_s, uint32_t cycles)
{
    unsigned max_ticks = 0U;
    unsigned bad_duty = 0U;
    unsigned frame_mismatch = 0U;
    for (uint32_t k = k0; k < k0 + cycles; k++) {
        gnc_frame_t in[MAX_IN];
        const size_t n_in = slew_frames(g, k, period_s, in);
        for (size_t i = 0U; i < n_in; i++) {
            (void)gnc_node_receive(node, &in[i]);
        }
        gnc_frame_t out[GNC_NODE_MAX_TX];
        CHECK(gnc_node_cycle(node, out, GNC_NODE_MAX_TX) == GNC_NODE_MAX_TX);
        const gnc_tx_outputs_t *o = gnc_node_outputs(node);
        for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
            const double duty = ((double)o->on_ticks[j] * GNC_ALLOC_TICK_S) / period_s;
            bad_duty += ((duty >= 0.0) && (duty <= 1.0 + 1e-12)) ? 0U : 1U;
            max_ticks = (o->on_ticks[j] > max_ticks) ? o->on_ticks[j] : max_ticks;
        }
        struct gnc_icd_gnc_thr_a_t thr;
        CHECK(gnc_icd_gnc_thr_a_unpack(&thr, out[0].data, 8U) == 0);
        frame_mismatch += ((thr.t_on_0 == o->on_ticks[0]) && (thr.t_on_1 == o->on_ticks[1]) &&
                           (thr.t_on_2 == o->on_ticks[2]) && (thr.t_on_3 == o->on_ticks[3])) ? 0U : 1U;
    }
    CHECK(bad_duty == 0U);
    CHECK(frame_mismatch == 0U);
    return max_ticks;
}

static void test_one_second_node_flies_full_second_pulses(void)
{
    gnc_node_t *slow = period_node(0U);
    gnc_node_t *fast = period_node(1U);
    static gnc_node_config_t cfg;
    CHECK(gnc_node_default_config_period(&cfg, 1.0));
    CHECK(gnc_node_init(slow, &cfg));
    CHECK(gnc_node_init(fast, NULL));
    CHECK(gnc_node_alloc_config(slow)->pwm_period_s == 1.0);
    CHECK(gnc_node_alloc_config(fast)->pwm_period_s == 0.5);
    gnc_node_counters_t c;
    gnc_node_get_counters(slow, &c);
    CHECK(c.config_rejected == 0U);
    ground_tx_t g_slow;
    ground_tx_t g_fast;
    memset(&g_slow, 0, sizeof g_slow);
    memset(&g_fast, 0, sizeof g_fast);
    const unsigned slow_max = fly(slow, &g_slow, 0U, 1.0, 20U);
    const unsigned fast_max = fly(fast, &g_fast, 0U, 0.5, 20U);
    // Saturated torque: the 1 s node fires whole seconds, the 0.5 s node whole half-seconds.
    CHECK(slow_max > (TICKS_PER_S / 2U));
    CHECK(slow_max == TICKS_PER_S);
    CHECK(fast_max == (TICKS_PER_S / 2U));
    gnc_node_get_counters(slow, &c);
    CHECK(c.cycles == 20U && c.missing_ticks == 0U && c.extra_ticks == 0U && c.rej_stale == 0U);
}

void suite_node_period(void)
{
    (void)ground_cmd;  // ground_frames.h helper these tests do not need (no ground command here)
    RUN_TEST(test_period_range_is_enforced);
    RUN_TEST(test_every_period_field_follows);
    RUN_TEST(test_one_second_node_flies_full_second_pulses);
}
