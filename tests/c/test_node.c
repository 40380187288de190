// Unit tests: the frame-level node running the mission GNC cycle. Determinism, rejected frames
// changing nothing but the reject counters, frame order and echo, the ephemeris and command paths,
// the start mode, safe behaviour without an ephemeris, re-init and the arena, output saturation,
// and the capacity contract.
#include <math.h>
#include <string.h>

#include "check.h"
#include "ground_frames.h"
#include "gnc/arena.h"
#include "gnc/gnc_assert.h"
#include "gnc/node.h"
#include "gnc/tx.h"
#include "gnc/vec3.h"

void suite_node(void);
arena_t *test_shared_arena(void);
gnc_node_t *test_shared_node(unsigned i);  // shared_nodes.c: the nodes the node suites share

// Nodes hold the mission state: carved once from the runner's shared arena (never freed) instead of
// .bss, so that the Cortex-M7 image fits QEMU's RAM; the node suites share them (shared_nodes.c).

static gnc_node_t *test_node(unsigned i)
{
    return test_shared_node(i);
}

#define EPH_EVERY 20U  // cycles between ephemeris sets (10 s at 0.5 s, the DBC cycle time)
#define MAX_IN 13U     // 6 sensors + 4 ephemeris + 1 command + 1 tick (+1 spare)

// Cycle k of a slow synthetic approach: the chaser attitude converges while rho drifts. Every
// EPH_EVERY cycles an ephemeris set precedes the sensors; at cycle 30 a GO command. Tick last.
static size_t frames_at(ground_tx_t *g, uint32_t k, bool with_eph, gnc_frame_t f[MAX_IN])
{
    const double t = 0.5 * k;
    const double rho[3] = {-200.0 + (0.1 * t), 20.0 * cos(0.01 * t), -5.0};
    const double v[3] = {0.1, -0.2 * sin(0.01 * t), 0.0};
    const double qv[3] = {0.02 * exp(-0.01 * t), 0.25 * exp(-0.02 * t), -0.1 * exp(-0.02 * t)};
    const double w[3] = {0.0002, -0.005 * exp(-0.02 * t), 0.002 * exp(-0.02 * t)};
    size_t n = 0U;
    if (with_eph && ((k % EPH_EVERY) == 0U)) {
        ground_eph_set(g, &GROUND_EPH_NRHO, (uint8_t)((k / EPH_EVERY) & 0x0FU), &f[n]);
        n += 4U;
    }
    ground_sensors(g, rho, v, qv, w, &f[n]);
    n += 6U;
    if (k == 30U) {
        f[n++] = ground_cmd(g, 1U, 7U);
    }
    f[n++] = ground_tick(g, k, t);
    return n;
}

static void check_valid_ids(const gnc_frame_t *out, size_t n)
{
    static const uint32_t ids[GNC_TX_FRAMES] = {0x201, 0x202, 0x203, 0x204, 0x210, 0x211, 0x212,
                                                0x213, 0x214, 0x215, 0x216, 0x217, 0x218, 0x219, 0x200};
    CHECK(n == GNC_TX_FRAMES);
    for (size_t i = 0U; i < n; i++) {
        CHECK(out[i].id == ids[i] && out[i].dlc == 8U);
        CHECK(gnc_e2e_crc(out[i].id, out[i].data) == out[i].data[7]);
    }
}

static struct gnc_icd_gnc_status_t status_of(const gnc_frame_t *out)
{
    struct gnc_icd_gnc_status_t s;
    CHECK(gnc_icd_gnc_status_unpack(&s, out[GNC_TX_STATUS_INDEX].data, 8U) == 0);
    return s;
}

static bool outputs_finite(const gnc_node_t *n)
{
    const gnc_tx_outputs_t *o = gnc_node_outputs(n);
    bool ok = isfinite(o->sig_pos_m) && isfinite(o->sig_vel_mps);
    for (unsigned i = 0U; i < 3U; i++) {
        ok = ok && isfinite(o->force_n[i]) && isfinite(o->torque_nm[i]);
    }
    for (unsigned i = 0U; i < 6U; i++) {
        ok = ok && isfinite(o->nav_x[i]);
    }
    return ok;
}

static void test_two_nodes_same_frames_give_identical_bytes(void)
{
    gnc_node_t *node_a = test_node(0U);
    gnc_node_t *node_b = test_node(1U);
    (void)test_shared_arena();
    CHECK(gnc_node_init(node_a, NULL));
    // Dirty the second node's memory first: init must leave nothing of it behind.
    memset(node_b, 0xA5, sizeof *node_b);
    CHECK(gnc_node_init(node_b, NULL));
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    unsigned differ = 0U;
    unsigned fired = 0U;
    unsigned in_frames = 0U;
    unsigned hold_cycles = 0U;
    for (uint32_t k = 0U; k < 200U; k++) {
        gnc_frame_t in[MAX_IN];
        const size_t n_in = frames_at(&g, k, true, in);
        for (size_t i = 0U; i < n_in; i++) {
            const gnc_rx_result_t ra = gnc_node_receive(node_a, &in[i]);
            const gnc_rx_result_t rb = gnc_node_receive(node_b, &in[i]);
            CHECK(ra == rb && ra == ((i + 1U == n_in) ? GNC_RX_TICK : GNC_RX_ACCEPTED));
        }
        in_frames += (unsigned)n_in;
        gnc_frame_t oa[GNC_NODE_MAX_TX];
        gnc_frame_t ob[GNC_NODE_MAX_TX];
        const size_t na = gnc_node_cycle(node_a, oa, GNC_NODE_MAX_TX);
        const size_t nb = gnc_node_cycle(node_b, ob, GNC_NODE_MAX_TX);
        check_valid_ids(oa, na);
        differ += (na != nb) || (memcmp(oa, ob, sizeof oa) != 0);
        for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
            fired += gnc_node_outputs(node_a)->on_ticks[j];
        }
        const struct gnc_icd_gnc_status_t s = status_of(oa);
        CHECK(s.cycle == k && s.rx_rejects == 0U);
        hold_cycles += (s.mode == GNC_MODE_HOLD) ? 1U : 0U;
    }
    CHECK(differ == 0U);
    CHECK(fired > 0U);          // the loop did something
    CHECK(hold_cycles > 150U);  // INIT -> HOLD at the nearest hold point once navigated
    gnc_node_counters_t c;
    gnc_node_get_counters(node_a, &c);
    CHECK(c.cycles == 200U && c.rx_accepted == in_frames && c.tx_frames == 200U * GNC_TX_FRAMES);
    CHECK(c.eph_sets == 10U && c.commands == 1U && c.eph_partial_dropped == 0U && c.mission_unavailable == 0U);
    CHECK(c.rej_stale == 0U && c.missing_ticks == 0U && c.extra_ticks == 0U && c.tx_nan == 0U);
    // Navigation telemetry: the estimate follows the measured position (decoded from the frames).
    gnc_frame_t in[MAX_IN];
    const size_t n_in = frames_at(&g, 200U, true, in);
    for (size_t i = 0U; i < n_in; i++) {
        (void)gnc_node_receive(node_a, &in[i]);
    }
    gnc_frame_t out[GNC_NODE_MAX_TX];
    CHECK(gnc_node_cycle(node_a, out, GNC_NODE_MAX_TX) == GNC_NODE_MAX_TX);
    struct gnc_icd_gnc_tlm_nav_xy_t xy;
    struct gnc_icd_gnc_tlm_nav_z_t z;
    struct gnc_icd_gnc_tlm_nav_sig_t sg;
    CHECK(gnc_icd_gnc_tlm_nav_xy_unpack(&xy, out[9].data, 8U) == 0);
    CHECK(gnc_icd_gnc_tlm_nav_z_unpack(&z, out[10].data, 8U) == 0);
    CHECK(gnc_icd_gnc_tlm_nav_sig_unpack(&sg, out[12].data, 8U) == 0);
    CHECK_NEAR(gnc_icd_gnc_tlm_nav_xy_nav_x_decode(xy.nav_x), -190.0, 5.0);
    CHECK_NEAR(gnc_icd_gnc_tlm_nav_z_nav_z_decode(z.nav_z), -5.0, 5.0);
    CHECK(z.nav_status == GNC_NAV_UPDATED);
    const double sig = gnc_icd_gnc_tlm_nav_sig_sig_pos_decode(sg.sig_pos);
    CHECK(sig > 0.0 && sig < 20.0);
}

static void test_rejected_frames_change_nothing_but_counters(void)
{
    gnc_node_t *node_a = test_node(0U);
    gnc_node_t *node_b = test_node(1U);
    CHECK(gnc_node_init(node_a, NULL));
    CHECK(gnc_node_init(node_b, NULL));
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    for (uint32_t k = 0U; k < 60U; k++) {
        gnc_frame_t in[MAX_IN];
        const size_t n_in = frames_at(&g, k, true, in);
        for (size_t i = 0U; i < n_in; i++) {
            if ((k % 5U) == 2U && (i + 1U == n_in)) {
                // Node B also gets: wrong DLC, bad CRC, an immediate repeat, an unknown ID, a foreign ID.
                gnc_frame_t bad = in[3];
                bad.dlc = 6U;
                (void)gnc_node_receive(node_b, &bad);
                bad = in[4];
                bad.data[2] ^= 0x01U;
                (void)gnc_node_receive(node_b, &bad);
                (void)gnc_node_receive(node_b, &in[2]);  // repeat of the velocity just accepted
                bad = in[0];
                bad.id = 0x155U;
                (void)gnc_node_receive(node_b, &bad);
                bad.id = 0x7FFU;
                CHECK(gnc_node_receive(node_b, &bad) == GNC_RX_IGNORED);
            }
            if ((k % EPH_EVERY) == 0U && (i < 4U)) {
                // Corrupted ephemeris parts and a short command (CRC, DLC): must not touch the set.
                gnc_frame_t bad = in[i];
                bad.data[1] ^= 0x80U;
                (void)gnc_node_receive(node_b, &bad);
                bad = ground_cmd(&g, 3U, 99U);  // an ABORT that must never act
                bad.dlc = 4U;
                (void)gnc_node_receive(node_b, &bad);
            }
            (void)gnc_node_receive(node_a, &in[i]);
            (void)gnc_node_receive(node_b, &in[i]);
        }
        gnc_frame_t oa[GNC_NODE_MAX_TX];
        gnc_frame_t ob[GNC_NODE_MAX_TX];
        (void)gnc_node_cycle(node_a, oa, GNC_NODE_MAX_TX);
        (void)gnc_node_cycle(node_b, ob, GNC_NODE_MAX_TX);
        // Commands and GNC telemetry identical, byte for byte (all but TLM_RX and GNC_STATUS).
        CHECK(memcmp(oa, ob, 7U * sizeof oa[0]) == 0);
        CHECK(memcmp(&oa[8], &ob[8], 5U * sizeof oa[0]) == 0);
        const struct gnc_icd_gnc_status_t sa = status_of(oa);
        const struct gnc_icd_gnc_status_t sb = status_of(ob);
        CHECK(sa.cycle == k && sb.cycle == k && sa.mode == sb.mode && sa.reason == sb.reason);
        CHECK(sa.solver == sb.solver && sa.sdre_iter == sb.sdre_iter && sb.mode != GNC_MODE_SAFE);
        CHECK(sb.rx_rejects == (uint8_t)(4U * ((k + 3U) / 5U) + 8U * ((k / EPH_EVERY) + 1U)));
    }
    gnc_node_counters_t c;
    gnc_node_get_counters(node_b, &c);
    CHECK(c.rej_dlc == 12U + 12U && c.rej_crc == 12U + 12U && c.rej_counter == 12U && c.rej_unknown_id == 12U);
    CHECK(c.rej_stale == 0U && c.rx_ignored == 12U && c.eph_sets == 3U && c.commands == 1U);
    struct gnc_icd_gnc_tlm_rx_t r;
    gnc_frame_t out[GNC_NODE_MAX_TX];
    CHECK(gnc_node_cycle(node_b, out, GNC_NODE_MAX_TX) == GNC_NODE_MAX_TX);  // no tick, no sensors: all stale
    CHECK(gnc_icd_gnc_tlm_rx_unpack(&r, out[7].data, 8U) == 0);
    CHECK(r.rej_crc == 24U && r.rej_dlc == 24U && r.rej_counter == 12U && r.rej_unknown_id == 12U && r.rej_stale == 6U);
    gnc_node_get_counters(node_b, &c);
    CHECK(c.missing_ticks == 1U && c.tx_nan == 0U && outputs_finite(node_b));
}

// Until the ground uplinks an ephemeris the mission navigates on the double integrator (counted)
// and holds; the outputs stay finite and FINAL (which needs A(t)) cannot be flown.
static void test_without_ephemeris_the_node_is_safe_and_counts(void)
{
    gnc_node_t *node_a = test_node(0U);
    CHECK(gnc_node_init(node_a, NULL));
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    uint8_t mode = 0U;
    for (uint32_t k = 0U; k < 80U; k++) {
        gnc_frame_t in[MAX_IN];
        const size_t n_in = frames_at(&g, k, false, in);
        for (size_t i = 0U; i < n_in; i++) {
            (void)gnc_node_receive(node_a, &in[i]);
        }
        gnc_frame_t out[GNC_NODE_MAX_TX];
        CHECK(gnc_node_cycle(node_a, out, GNC_NODE_MAX_TX) == GNC_NODE_MAX_TX);
        CHECK(outputs_finite(node_a));
        mode = status_of(out).mode;
    }
    gnc_node_counters_t c;
    gnc_node_get_counters(node_a, &c);
    const gnc_mission_counters_t mc = gnc_mission_counters(&node_a->mission);
    CHECK(c.eph_sets == 0U && c.tx_nan == 0U && mc.nonfinite_outputs == 0U);
    CHECK(mc.ephem_stale_cycles == 80U);
    CHECK(gnc_nav_counters(&node_a->mission.nav).model_fallbacks > 0U);
    CHECK(mode == GNC_MODE_HOLD);
}

// Start mode FINAL: a scenario that begins at the glideslope hand-over point flies the SDRE from
// the first cycle; INIT and FINAL are the only start modes, and only before the first cycle.
static void test_start_mode_final_runs_the_sdre(void)
{
    gnc_node_t *node_a = test_node(0U);
    gnc_node_t *node_b = test_node(1U);
    CHECK(gnc_node_init(node_a, NULL));
    CHECK(!gnc_node_set_start_mode(node_a, GNC_MODE_HOLD));
    CHECK(!gnc_node_set_start_mode(node_a, GNC_MODE_ATTITUDE));
    CHECK(!gnc_node_set_start_mode(node_a, 200U));
    CHECK(gnc_node_set_start_mode(node_a, GNC_MODE_FINAL));
    const gnc_gls_plan_t *plan = node_a->cfg.mission.guid.plan;
    double rho[3];
    double vel[3] = {0.0, 0.0, 0.0};
    gnc_v3_copy(plan->node[plan->node_count - 1U].rho_m, rho);
    const double mass = node_a->cfg.mission.mass_kg;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    unsigned final_cycles = 0U;
    unsigned converged = 0U;
    unsigned solved = 0U;
    double f_max = 0.0;
    for (uint32_t k = 0U; k < 40U; k++) {
        gnc_frame_t in[MAX_IN];
        size_t n = 0U;
        if ((k % EPH_EVERY) == 0U) {
            ground_eph_set(&g, &GROUND_EPH_NRHO, (uint8_t)(k / EPH_EVERY), &in[n]);
            n += 4U;
        }
        const double zero[3] = {0.0, 0.0, 0.0};
        ground_sensors(&g, rho, vel, zero, zero, &in[n]);
        n += 6U;
        in[n++] = ground_tick(&g, k, 0.5 * k);
        for (size_t i = 0U; i < n; i++) {
            (void)gnc_node_receive(node_a, &in[i]);
        }
        gnc_frame_t out[GNC_NODE_MAX_TX];
        CHECK(gnc_node_cycle(node_a, out, GNC_NODE_MAX_TX) == GNC_NODE_MAX_TX);
        const struct gnc_icd_gnc_status_t s = status_of(out);
        final_cycles += (s.mode == GNC_MODE_FINAL) ? 1U : 0U;
        converged += (s.solver == 1U) ? 1U : 0U;  // CONVERGED (a fresh solve or the held gain)
        solved += (s.sdre_iter > 0U) ? 1U : 0U;
        const double *f = gnc_node_outputs(node_a)->force_n;
        f_max = fmax(f_max, gnc_v3_norm(f));
        // Truth for the next cycle, a double integrator over 0.5 s (attitude held at LVLH, so the
        // body force is the LVLH force): consistent enough for the navigation's innovation gate.
        for (unsigned i = 0U; i < 3U; i++) {
            const double a = f[i] / mass;
            rho[i] += (vel[i] * 0.5) + (0.125 * a);
            vel[i] += 0.5 * a;
        }
        if (k == 0U) {
            CHECK(!gnc_node_set_start_mode(node_a, GNC_MODE_INIT));  // too late: a cycle ran
        }
    }
    CHECK(final_cycles == 40U && converged == 40U && solved >= 1U);
    CHECK(f_max > 0.0 && outputs_finite(node_a));
    CHECK(rho[0] > plan->node[plan->node_count - 1U].rho_m[0]);  // it closed in towards the berthing point
    // The default start leaves INIT for HOLD on the same frames.
    CHECK(gnc_node_init(node_b, NULL));
    CHECK(gnc_node_set_start_mode(node_b, GNC_MODE_INIT));
}

// Re-initialising a node releases its solver: the arena does not grow; a fresh node costs one
// solver's KLU objects; a node whose memory was overwritten is never taken for a live one.
static void test_reinit_does_not_exhaust_the_arena(void)
{
    gnc_node_t *node_a = test_node(0U);
    gnc_node_t *node_b = test_node(1U);
    arena_t *arena = test_shared_arena();
    CHECK(gnc_node_init(node_a, NULL));
    const size_t in_use = gnc_arena_stats(arena).in_use_bytes;
    for (unsigned i = 0U; i < 50U; i++) {
        CHECK(gnc_node_init(node_a, NULL));
    }
    CHECK(gnc_arena_stats(arena).in_use_bytes == in_use);
    CHECK(gnc_arena_stats(arena).bad_frees == 0U);
    // Overwritten memory: treated as new (nothing released), so the arena grows by one solver.
    memset(node_b, 0x5A, sizeof *node_b);
    CHECK(gnc_node_init(node_b, NULL));
    const size_t one_solver = gnc_arena_stats(arena).in_use_bytes - in_use;
    CHECK(one_solver > 0U && one_solver < 128U * 1024U);
    CHECK(gnc_node_init(node_b, NULL));
    CHECK(gnc_arena_stats(arena).in_use_bytes == in_use + one_solver);
}

static void test_capacity_and_config_contract(void)
{
    gnc_node_t *node_a = test_node(0U);
    CHECK(gnc_node_init(node_a, NULL));
    gnc_frame_t out[GNC_NODE_MAX_TX];
    CHECK(gnc_node_cycle(node_a, out, GNC_NODE_MAX_TX - 1U) == 0U);
    gnc_node_counters_t c;
    gnc_node_get_counters(node_a, &c);
    CHECK(c.cycles == 0U && c.rej_stale == 0U);  // nothing ran
    CHECK(gnc_node_sizeof() == sizeof(gnc_node_t));
    gnc_node_config_t cfg;
    gnc_node_default_config(&cfg);
    CHECK(gnc_node_config_ok(&cfg));
    cfg.alloc.pwm_period_s = 1.0;  // control period no longer matches the PWM period
    CHECK(!gnc_node_init(node_a, &cfg));
    gnc_node_get_counters(node_a, &c);
    CHECK(c.config_rejected == 1U && node_a->cfg.alloc.pwm_period_s == 0.5);
}

static void test_tx_saturates_and_never_encodes_nan(void)
{
    gnc_tx_t tx;
    gnc_tx_reset(&tx);
    gnc_tx_outputs_t o;
    memset(&o, 0, sizeof o);
    o.cycle = 0x1000005U;  // wraps at 2^24 like the tick
    o.mode = 99U;
    o.torque_nm[0] = NAN;
    o.torque_nm[1] = 1e9;
    o.torque_nm[2] = -1e9;
    o.force_n[0] = INFINITY;
    o.q_e[1] = 1.0;  // just above the signal maximum 0.999984741
    o.on_ticks[5] = 9000U;
    o.rejects.crc = 5000U;
    o.cycle_time_s = 3.0;
    o.deadline_misses = 70000U;
    o.nav_x[0] = 1e6;   // beyond the 67 km of the position field
    o.nav_x[4] = -20.0; // beyond the 16.4 m/s of the velocity field
    o.sig_pos_m = NAN;
    o.hp_index = 9U;
    gnc_frame_t out[GNC_TX_FRAMES];
    CHECK(gnc_tx_encode(&tx, &o, out, GNC_TX_FRAMES) == GNC_TX_FRAMES);
    CHECK(tx.nan == 3U && tx.pack_errors == 0U);
    // torque y, z, qe_x, t_on_5, cycle_time, misses, nav_x, nav_vy, hp_index, mode, status rx_rejects
    // (not rej_crc: the GNC_TLM_RX reject counts are sent modulo 1024, 5000 -> 904)
    CHECK(tx.saturated == 11U);
    struct gnc_icd_gnc_tlm_rx_t rx;
    CHECK(gnc_icd_gnc_tlm_rx_unpack(&rx, out[7].data, 8U) == 0 && rx.rej_crc == 5000U % 1024U);
    struct gnc_icd_gnc_tlm_torque_t t;
    CHECK(gnc_icd_gnc_tlm_torque_unpack(&t, out[4].data, 8U) == 0);
    CHECK(t.torque_x == 0 && gnc_icd_gnc_tlm_torque_torque_y_decode(t.torque_y) == 65.535);
    CHECK(gnc_icd_gnc_tlm_torque_torque_z_decode(t.torque_z) == -65.536);
    struct gnc_icd_gnc_thr_b_t b;
    CHECK(gnc_icd_gnc_thr_b_unpack(&b, out[1].data, 8U) == 0 && b.t_on_5 == 8191U);
    struct gnc_icd_gnc_tlm_nav_xy_t xy;
    struct gnc_icd_gnc_tlm_nav_z_t z;
    CHECK(gnc_icd_gnc_tlm_nav_xy_unpack(&xy, out[9].data, 8U) == 0);
    CHECK(gnc_icd_gnc_tlm_nav_z_unpack(&z, out[10].data, 8U) == 0);
    CHECK(fabs(gnc_icd_gnc_tlm_nav_xy_nav_x_decode(xy.nav_x) - 67108.862) < 1e-6 && z.hp_index == 7U);
    struct gnc_icd_gnc_status_t s;
    CHECK(gnc_icd_gnc_status_unpack(&s, out[GNC_TX_STATUS_INDEX].data, 8U) == 0);
    CHECK(s.cycle == 5U && s.mode == 15U && s.rx_rejects == 255U);
    // The clamp limits in tx.c are the DBC's: inside at the limit, outside one step beyond.
    CHECK(gnc_icd_gnc_tlm_torque_torque_x_is_in_phys_range(65.535) && !gnc_icd_gnc_tlm_torque_torque_x_is_in_phys_range(65.536));
    CHECK(gnc_icd_gnc_tlm_torque_torque_x_is_in_phys_range(-65.536) && !gnc_icd_gnc_tlm_torque_torque_x_is_in_phys_range(-65.537));
    CHECK(gnc_icd_gnc_tlm_att_err_qe_x_is_in_phys_range(0.999984741) && !gnc_icd_gnc_tlm_att_err_qe_x_is_in_phys_range(0.99999));
    CHECK(gnc_icd_gnc_tlm_att_err_qe_x_is_in_phys_range(-1.0));
    CHECK(gnc_icd_gnc_tlm_timing_cycle_time_is_in_phys_range(1.048575) && !gnc_icd_gnc_tlm_timing_cycle_time_is_in_phys_range(1.048576));
    CHECK(gnc_icd_gnc_thr_a_t_on_0_is_in_range(8191U) && !gnc_icd_gnc_thr_a_t_on_0_is_in_range(8192U));
    CHECK(gnc_icd_gnc_tlm_rx_rej_crc_is_in_range(1023U) && !gnc_icd_gnc_tlm_rx_rej_crc_is_in_range(1024U));
    CHECK(gnc_icd_gnc_tlm_nav_xy_nav_x_is_in_phys_range(67108.862) && !gnc_icd_gnc_tlm_nav_xy_nav_x_is_in_phys_range(67108.866));
    CHECK(gnc_icd_gnc_tlm_nav_vel_nav_vx_is_in_phys_range(-16.384) && !gnc_icd_gnc_tlm_nav_vel_nav_vx_is_in_phys_range(-16.385));
    CHECK(gnc_icd_gnc_tlm_nav_sig_sig_pos_is_in_phys_range(16777.215) && !gnc_icd_gnc_tlm_nav_sig_sig_pos_is_in_phys_range(16777.3));
    CHECK(gnc_icd_gnc_tlm_nav_sig_sig_vel_is_in_phys_range(16.777215) && !gnc_icd_gnc_tlm_nav_sig_sig_vel_is_in_phys_range(16.7773));
    // Rolling counters: +1 per frame of each ID.
    CHECK(gnc_tx_encode(&tx, &o, out, GNC_TX_FRAMES) == GNC_TX_FRAMES);
    for (unsigned i = 0U; i < GNC_TX_FRAMES; i++) {
        CHECK(gnc_e2e_counter(out[i].data) == 1U);
    }
}

void suite_node(void)
{
    RUN_TEST(test_two_nodes_same_frames_give_identical_bytes);
    RUN_TEST(test_rejected_frames_change_nothing_but_counters);
    RUN_TEST(test_without_ephemeris_the_node_is_safe_and_counts);
    RUN_TEST(test_start_mode_final_runs_the_sdre);
    RUN_TEST(test_reinit_does_not_exhaust_the_arena);
    RUN_TEST(test_capacity_and_config_contract);
    RUN_TEST(test_tx_saturates_and_never_encodes_nan);
}
