// Unit tests: the frame-level node. Determinism, rejected frames changing nothing but the
// reject counters, frame order and echo, output saturation, and the capacity contract.
#include <math.h>
#include <string.h>

#include "check.h"
#include "ground_frames.h"
#include "gnc/node.h"
#include "gnc/tx.h"

void suite_node(void);

static gnc_node_t node_a;  // static: nodes are large-ish and a bare-metal stack is small
static gnc_node_t node_b;

// Cycle k of a slow synthetic slew: the chaser attitude converges while rho drifts.
static void sensors_at(ground_tx_t *g, uint32_t k, gnc_frame_t f[7])
{
    const double t = 0.5 * k;
    const double rho[3] = {-200.0 + (0.1 * t), 20.0 * cos(0.01 * t), -5.0};
    const double v[3] = {0.1, -0.2 * sin(0.01 * t), 0.0};
    const double qv[3] = {0.02 * exp(-0.01 * t), 0.25 * exp(-0.02 * t), -0.1 * exp(-0.02 * t)};
    const double w[3] = {0.0002, -0.005 * exp(-0.02 * t), 0.002 * exp(-0.02 * t)};
    ground_sensors(g, rho, v, qv, w, f);
    f[6] = ground_tick(g, k, t);
}

static void check_valid_ids(const gnc_frame_t *out, size_t n)
{
    static const uint32_t ids[GNC_TX_FRAMES] = {0x201, 0x202, 0x203, 0x204, 0x210, 0x211, 0x212, 0x213, 0x214, 0x200};
    CHECK(n == GNC_TX_FRAMES);
    for (size_t i = 0U; i < n; i++) {
        CHECK(out[i].id == ids[i] && out[i].dlc == 8U);
        CHECK(gnc_e2e_crc(out[i].id, out[i].data) == out[i].data[7]);
    }
}

static void test_two_nodes_same_frames_give_identical_bytes(void)
{
    CHECK(gnc_node_init(&node_a, NULL));
    // Dirty the second node's memory first: init must leave nothing of it behind.
    memset(&node_b, 0xA5, sizeof node_b);
    CHECK(gnc_node_init(&node_b, NULL));
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    unsigned differ = 0U;
    unsigned fired = 0U;
    for (uint32_t k = 0U; k < 200U; k++) {
        gnc_frame_t in[7];
        sensors_at(&g, k, in);
        for (unsigned i = 0U; i < 7U; i++) {
            const gnc_rx_result_t ra = gnc_node_receive(&node_a, &in[i]);
            const gnc_rx_result_t rb = gnc_node_receive(&node_b, &in[i]);
            CHECK(ra == rb && ra == ((i == 6U) ? GNC_RX_TICK : GNC_RX_ACCEPTED));
        }
        gnc_frame_t oa[GNC_NODE_MAX_TX];
        gnc_frame_t ob[GNC_NODE_MAX_TX];
        const size_t na = gnc_node_cycle(&node_a, oa, GNC_NODE_MAX_TX);
        const size_t nb = gnc_node_cycle(&node_b, ob, GNC_NODE_MAX_TX);
        check_valid_ids(oa, na);
        differ += (na != nb) || (memcmp(oa, ob, sizeof oa) != 0);
        for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
            fired += gnc_node_outputs(&node_a)->on_ticks[j];
        }
    }
    CHECK(differ == 0U);
    CHECK(fired > 0U);  // the loop did something
    gnc_node_counters_t c;
    gnc_node_get_counters(&node_a, &c);
    CHECK(c.cycles == 200U && c.rx_accepted == 1400U && c.tx_frames == 2000U);
    CHECK(c.rej_stale == 0U && c.missing_ticks == 0U && c.extra_ticks == 0U && c.tx_nan == 0U);
}

static void test_rejected_frames_change_nothing_but_counters(void)
{
    CHECK(gnc_node_init(&node_a, NULL));
    CHECK(gnc_node_init(&node_b, NULL));
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    for (uint32_t k = 0U; k < 60U; k++) {
        gnc_frame_t in[7];
        sensors_at(&g, k, in);
        for (unsigned i = 0U; i < 7U; i++) {
            if ((k % 5U) == 2U && i == 6U) {
                // Node B also gets: wrong DLC, bad CRC, an immediate repeat, an unknown ID, a foreign ID.
                gnc_frame_t bad = in[3];
                bad.dlc = 6U;
                (void)gnc_node_receive(&node_b, &bad);
                bad = in[4];
                bad.data[2] ^= 0x01U;
                (void)gnc_node_receive(&node_b, &bad);
                (void)gnc_node_receive(&node_b, &in[2]);  // repeat of the velocity just accepted
                bad = in[0];
                bad.id = 0x155U;
                (void)gnc_node_receive(&node_b, &bad);
                bad.id = 0x7FFU;
                CHECK(gnc_node_receive(&node_b, &bad) == GNC_RX_IGNORED);
            }
            (void)gnc_node_receive(&node_a, &in[i]);
            (void)gnc_node_receive(&node_b, &in[i]);
        }
        gnc_frame_t oa[GNC_NODE_MAX_TX];
        gnc_frame_t ob[GNC_NODE_MAX_TX];
        (void)gnc_node_cycle(&node_a, oa, GNC_NODE_MAX_TX);
        (void)gnc_node_cycle(&node_b, ob, GNC_NODE_MAX_TX);
        // Commands and GNC telemetry identical, byte for byte (frames 0..6 and timing).
        CHECK(memcmp(oa, ob, 7U * sizeof oa[0]) == 0);
        CHECK(memcmp(&oa[8], &ob[8], sizeof oa[8]) == 0);
        struct gnc_icd_gnc_status_t sa;
        struct gnc_icd_gnc_status_t sb;
        CHECK(gnc_icd_gnc_status_unpack(&sa, oa[9].data, 8U) == 0);
        CHECK(gnc_icd_gnc_status_unpack(&sb, ob[9].data, 8U) == 0);
        CHECK(sa.cycle == k && sb.cycle == k && sa.mode == GNC_MODE_ATTITUDE && sa.mode == sb.mode);
        CHECK(sb.rx_rejects == (uint8_t)(4U * ((k + 3U) / 5U)));
    }
    gnc_node_counters_t c;
    gnc_node_get_counters(&node_b, &c);
    CHECK(c.rej_dlc == 12U && c.rej_crc == 12U && c.rej_counter == 12U && c.rej_unknown_id == 12U);
    CHECK(c.rej_stale == 0U && c.rx_ignored == 12U);
    struct gnc_icd_gnc_tlm_rx_t r;
    gnc_frame_t out[GNC_NODE_MAX_TX];
    CHECK(gnc_node_cycle(&node_b, out, GNC_NODE_MAX_TX) == GNC_NODE_MAX_TX);  // no tick, no sensors: all stale
    CHECK(gnc_icd_gnc_tlm_rx_unpack(&r, out[7].data, 8U) == 0);
    CHECK(r.rej_crc == 12U && r.rej_dlc == 12U && r.rej_counter == 12U && r.rej_unknown_id == 12U && r.rej_stale == 6U);
    gnc_node_get_counters(&node_b, &c);
    CHECK(c.missing_ticks == 1U && c.attitude_invalid == 1U);
    CHECK(gnc_node_outputs(&node_b)->torque_nm[1] == 0.0);  // no valid attitude: no torque
}

static void test_capacity_and_config_contract(void)
{
    CHECK(gnc_node_init(&node_a, NULL));
    gnc_frame_t out[GNC_NODE_MAX_TX];
    CHECK(gnc_node_cycle(&node_a, out, GNC_NODE_MAX_TX - 1U) == 0U);
    gnc_node_counters_t c;
    gnc_node_get_counters(&node_a, &c);
    CHECK(c.cycles == 0U && c.rej_stale == 0U);  // nothing ran
    CHECK(gnc_node_sizeof() == sizeof(gnc_node_t));
    gnc_node_config_t cfg;
    gnc_node_default_config(&cfg);
    CHECK(gnc_node_config_ok(&cfg));
    cfg.alloc.pwm_period_s = 1.0;  // attitude dt no longer matches the PWM period
    CHECK(!gnc_node_init(&node_a, &cfg));
    gnc_node_get_counters(&node_a, &c);
    CHECK(c.config_rejected == 1U && node_a.cfg.alloc.pwm_period_s == 0.5);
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
    gnc_frame_t out[GNC_TX_FRAMES];
    CHECK(gnc_tx_encode(&tx, &o, out, GNC_TX_FRAMES) == GNC_TX_FRAMES);
    CHECK(tx.nan == 2U && tx.pack_errors == 0U);
    CHECK(tx.saturated == 9U);  // torque y, z, qe_x, t_on_5, rej_crc, cycle_time, misses, mode, status rx_rejects
    struct gnc_icd_gnc_tlm_torque_t t;
    CHECK(gnc_icd_gnc_tlm_torque_unpack(&t, out[4].data, 8U) == 0);
    CHECK(t.torque_x == 0 && gnc_icd_gnc_tlm_torque_torque_y_decode(t.torque_y) == 65.535);
    CHECK(gnc_icd_gnc_tlm_torque_torque_z_decode(t.torque_z) == -65.536);
    struct gnc_icd_gnc_thr_b_t b;
    CHECK(gnc_icd_gnc_thr_b_unpack(&b, out[1].data, 8U) == 0 && b.t_on_5 == 8191U);
    struct gnc_icd_gnc_status_t s;
    CHECK(gnc_icd_gnc_status_unpack(&s, out[9].data, 8U) == 0);
    CHECK(s.cycle == 5U && s.mode == 15U && s.rx_rejects == 255U);
    // The clamp limits in tx.c are the DBC's: inside at the limit, outside one step beyond.
    CHECK(gnc_icd_gnc_tlm_torque_torque_x_is_in_phys_range(65.535) && !gnc_icd_gnc_tlm_torque_torque_x_is_in_phys_range(65.536));
    CHECK(gnc_icd_gnc_tlm_torque_torque_x_is_in_phys_range(-65.536) && !gnc_icd_gnc_tlm_torque_torque_x_is_in_phys_range(-65.537));
    CHECK(gnc_icd_gnc_tlm_att_err_qe_x_is_in_phys_range(0.999984741) && !gnc_icd_gnc_tlm_att_err_qe_x_is_in_phys_range(0.99999));
    CHECK(gnc_icd_gnc_tlm_att_err_qe_x_is_in_phys_range(-1.0));
    CHECK(gnc_icd_gnc_tlm_timing_cycle_time_is_in_phys_range(1.048575) && !gnc_icd_gnc_tlm_timing_cycle_time_is_in_phys_range(1.048576));
    CHECK(gnc_icd_gnc_thr_a_t_on_0_is_in_range(8191U) && !gnc_icd_gnc_thr_a_t_on_0_is_in_range(8192U));
    CHECK(gnc_icd_gnc_tlm_rx_rej_crc_is_in_range(1023U) && !gnc_icd_gnc_tlm_rx_rej_crc_is_in_range(1024U));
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
    RUN_TEST(test_capacity_and_config_contract);
    RUN_TEST(test_tx_saturates_and_never_encodes_nan);
}
