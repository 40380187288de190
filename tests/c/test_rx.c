// Unit tests: frame validation order, reject counting, decoding, staleness and validity.
#include <math.h>
#include <string.h>

#include "check.h"
#include "ground_frames.h"
#include "gnc/rx.h"

void suite_rx(void);

static const double RHO[3] = {-120.5, 3.25, -7.0};
static const double VEL[3] = {0.05, -0.01, 0.002};
static const double QV[3] = {0.01, 0.2, -0.05};
static const double W[3] = {0.001, -0.002, 0.0005};

static void feed_cycle(gnc_rx_t *rx, ground_tx_t *g, uint32_t k)
{
    gnc_frame_t f[6];
    ground_sensors(g, RHO, VEL, QV, W, f);
    for (unsigned i = 0U; i < 6U; i++) {
        CHECK(gnc_rx_frame(rx, &f[i]) == GNC_RX_ACCEPTED);
    }
    const gnc_frame_t t = ground_tick(g, k, 0.5 * k);
    CHECK(gnc_rx_frame(rx, &t) == GNC_RX_TICK);
}

static void test_decodes_measurements_within_resolution(void)
{
    gnc_rx_t rx;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_rx_reset(&rx);
    feed_cycle(&rx, &g, 41U);
    gnc_meas_t m;
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.pos_valid && m.vel_valid && m.att_valid && m.rate_valid && m.tgt_att_valid);
    CHECK(m.tick_cycle == 41U && m.ticks == 1U);
    CHECK_NEAR(m.tick_time_s, 20.5, 0.005);
    for (unsigned i = 0U; i < 3U; i++) {
        CHECK_NEAR(m.pos_m[i], RHO[i], 0.001);
        CHECK_NEAR(m.vel_mps[i], VEL[i], 0.000125);
        CHECK_NEAR(m.q_c_l[1U + i], QV[i], 2e-5);
        CHECK_NEAR(m.w_c_i[i], W[i], 2.5e-6);
    }
    CHECK_NEAR(m.q_c_l[0], sqrt(1.0 - (QV[0] * QV[0]) - (QV[1] * QV[1]) - (QV[2] * QV[2])), 2e-5);
    CHECK(rx.rejects.stale == 0U && gnc_rx_reject_total(&rx) == 0U);
}

static void test_each_reject_kind_is_counted_and_dropped(void)
{
    gnc_rx_t rx;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_rx_reset(&rx);
    feed_cycle(&rx, &g, 0U);
    gnc_meas_t m;
    gnc_rx_snapshot(&rx, &m);
    const double far[3] = {-1.5, 0.0, 0.0};
    gnc_frame_t good = ground_vel(&g, far);
    // Unknown ID in our block: rejected before anything else (even with a bad DLC).
    gnc_frame_t unknown = good;
    unknown.id = 0x1F0U;
    unknown.dlc = 3U;
    CHECK(gnc_rx_frame(&rx, &unknown) == GNC_RX_REJECTED);
    // Wrong DLC (checked before the CRC: a short frame has no CRC byte).
    gnc_frame_t short_frame = good;
    short_frame.dlc = 7U;
    CHECK(gnc_rx_frame(&rx, &short_frame) == GNC_RX_REJECTED);
    // Bad CRC.
    gnc_frame_t corrupt = good;
    corrupt.data[0] ^= 0x40U;
    CHECK(gnc_rx_frame(&rx, &corrupt) == GNC_RX_REJECTED);
    // Not ours at all: ignored, not a reject.
    gnc_frame_t foreign = good;
    foreign.id = 0x210U;
    CHECK(gnc_rx_frame(&rx, &foreign) == GNC_RX_IGNORED);
    CHECK(rx.rejects.unknown_id == 1U && rx.rejects.dlc == 1U && rx.rejects.crc == 1U && rx.ignored == 1U);
    CHECK(rx.rejects.counter == 0U);
    // None of them touched the stored velocity; the good frame still goes through afterwards.
    CHECK_NEAR(rx.latest.vel_mps[0], VEL[0], 0.000125);
    CHECK(gnc_rx_frame(&rx, &good) == GNC_RX_ACCEPTED);
    CHECK_NEAR(rx.latest.vel_mps[0], -1.5, 1e-12);
    // Repeated frame: counter reject, data not stored again.
    CHECK(gnc_rx_frame(&rx, &good) == GNC_RX_REJECTED);
    CHECK(rx.rejects.counter == 1U);
    CHECK(gnc_rx_reject_total(&rx) == 4U);
}

static void test_stale_frames_counted_once_per_kind_per_cycle(void)
{
    gnc_rx_t rx;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_rx_reset(&rx);
    gnc_meas_t m;
    gnc_rx_snapshot(&rx, &m);  // nothing received yet: all six sensor kinds stale
    CHECK(rx.rejects.stale == 6U);
    CHECK(!m.pos_valid && !m.att_valid && !m.rate_valid && m.ticks == 0U);
    feed_cycle(&rx, &g, 1U);
    gnc_rx_snapshot(&rx, &m);
    CHECK(rx.rejects.stale == 6U && m.att_valid);
    // Next cycle only the gyro and attitude arrive (twice each: still one freshness).
    gnc_frame_t f[6];
    ground_sensors(&g, RHO, VEL, QV, W, f);
    CHECK(gnc_rx_frame(&rx, &f[3]) == GNC_RX_ACCEPTED);
    CHECK(gnc_rx_frame(&rx, &f[4]) == GNC_RX_ACCEPTED);
    gnc_rx_snapshot(&rx, &m);
    CHECK(rx.rejects.stale == 10U);  // pos_xy, pos_z, vel, tgt_att
    CHECK(!m.pos_valid && !m.vel_valid && !m.tgt_att_valid && m.att_valid && m.rate_valid);
}

static void test_validity_flags_and_impossible_attitudes(void)
{
    gnc_rx_t rx;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_rx_reset(&rx);
    gnc_frame_t f[6];
    ground_sensors(&g, RHO, VEL, QV, W, f);
    f[1] = ground_pos_z(&g, 0.0, 0x1FU & ~0x04U);  // valid_att cleared (re-encoded: counter +1)
    for (unsigned i = 0U; i < 6U; i++) {
        (void)gnc_rx_frame(&rx, &f[i]);
    }
    gnc_meas_t m;
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.pos_valid && !m.att_valid && m.rate_valid);
    // A vector part longer than 1 is not an attitude: dropped and counted, previous value kept.
    const double big[3] = {0.9, 0.9, 0.0};
    const gnc_frame_t bad = ground_att(&g, GNC_ICD_SNS_ATT_FRAME_ID, big);
    CHECK(gnc_rx_frame(&rx, &bad) == GNC_RX_REJECTED);
    CHECK(rx.bad_value == 1U);
    CHECK_NEAR(rx.latest.q_c_l[2], QV[1], 2e-5);
}

static void feed(gnc_rx_t *rx, const gnc_frame_t *f, size_t n, gnc_rx_result_t expect)
{
    for (size_t i = 0U; i < n; i++) {
        CHECK(gnc_rx_frame(rx, &f[i]) == expect);
    }
}

static void check_eph_near(const gnc_ephem_t *e, const ground_eph_t *g)
{
    for (unsigned i = 0U; i < 3U; i++) {
        CHECK_NEAR(e->omega_li_radps[i], g->w[i], 1e-8);        // half of 2e-8 rad/s
        CHECK_NEAR(e->omega_li_dot_radps2[i], g->wdot[i], 4e-12);
        CHECK_NEAR(e->r_earth_moon_m[i], g->earth[i], 8000.0);
    }
    // The target is at [0, 0, -r] from the Moon in its LVLH (z = R-bar, towards the Moon).
    CHECK(e->r_target_moon_m[0] == 0.0 && e->r_target_moon_m[1] == 0.0);
    CHECK_NEAR(e->r_target_moon_m[2], -g->r, 1.0);
}

static void test_ephemeris_set_assembly(void)
{
    gnc_rx_t rx;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_rx_reset(&rx);
    gnc_meas_t m;
    gnc_frame_t e[4];
    // A complete set: fresh for exactly one snapshot, then held (the mission ages it).
    ground_eph_set(&g, &GROUND_EPH_NRHO, 3U, e);
    feed(&rx, e, 4U, GNC_RX_ACCEPTED);
    feed_cycle(&rx, &g, 0U);
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.ephem_fresh && m.have_ephem && m.ephem_set == 3U && rx.eph_sets == 1U);
    check_eph_near(&m.ephem, &GROUND_EPH_NRHO);
    CHECK(rx.rejects.stale == 0U);
    feed_cycle(&rx, &g, 1U);
    gnc_rx_snapshot(&rx, &m);
    CHECK(!m.ephem_fresh && m.have_ephem && m.ephem_set == 3U);
    CHECK(rx.rejects.stale == 0U);  // the low-rate ephemeris is never stale-checked
    // An incomplete set (three parts of set 4) is not delivered; the fourth part in a later cycle
    // completes it.
    ground_eph_t moved = GROUND_EPH_NRHO;
    moved.r = 7.0e7;
    moved.w[1] = -1.0e-5;
    ground_eph_set(&g, &moved, 4U, e);
    feed(&rx, e, 3U, GNC_RX_ACCEPTED);
    gnc_rx_snapshot(&rx, &m);
    CHECK(!m.ephem_fresh && m.ephem_set == 3U);
    check_eph_near(&m.ephem, &GROUND_EPH_NRHO);
    feed(&rx, &e[3], 1U, GNC_RX_ACCEPTED);
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.ephem_fresh && m.ephem_set == 4U && rx.eph_sets == 2U);
    check_eph_near(&m.ephem, &moved);
    // The same set id complete again: a repeat, not fresh again.
    ground_eph_set(&g, &moved, 4U, e);
    feed(&rx, e, 4U, GNC_RX_ACCEPTED);
    gnc_rx_snapshot(&rx, &m);
    CHECK(!m.ephem_fresh && rx.eph_repeats == 1U && rx.eph_sets == 2U);
}

static void test_ephemeris_mixed_sets_never_combine(void)
{
    gnc_rx_t rx;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_rx_reset(&rx);
    ground_eph_t a = GROUND_EPH_NRHO;
    ground_eph_t b = GROUND_EPH_NRHO;
    b.r = 3.0e6;
    b.earth[2] = -3.9e8;
    // W and WDOT of set 5, then R and E of set 6: all four kinds arrived, but of two sets.
    // (Frames are built in the order they are sent: each ID's rolling counter must advance.)
    gnc_frame_t f[4];
    f[0] = ground_eph_w(&g, &a, 5U);
    f[1] = ground_eph_wdot(&g, &a, 5U);
    f[2] = ground_eph_r(&g, &b, 6U);
    f[3] = ground_eph_e(&g, &b, 6U);
    feed(&rx, f, 4U, GNC_RX_ACCEPTED);
    gnc_meas_t m;
    gnc_rx_snapshot(&rx, &m);
    CHECK(!m.ephem_fresh && !m.have_ephem && rx.eph_sets == 0U && rx.eph_partial_dropped == 1U);
    // The late parts of set 5 do not complete anything either (set 6 was newer; 5 restarts).
    f[2] = ground_eph_r(&g, &a, 5U);
    f[3] = ground_eph_e(&g, &a, 5U);
    feed(&rx, &f[2], 2U, GNC_RX_ACCEPTED);
    gnc_rx_snapshot(&rx, &m);
    CHECK(!m.ephem_fresh && rx.eph_partial_dropped == 2U);
    // A whole set 7 goes through, with its own values only.
    gnc_frame_t fb[4];
    ground_eph_set(&g, &b, 7U, fb);
    feed(&rx, fb, 4U, GNC_RX_ACCEPTED);
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.ephem_fresh && m.ephem_set == 7U && rx.eph_partial_dropped == 3U);
    check_eph_near(&m.ephem, &b);
    // A corrupted part is rejected and the set stays incomplete.
    gnc_frame_t fa[4];
    ground_eph_set(&g, &a, 8U, fa);
    fa[1].data[0] ^= 0x10U;
    feed(&rx, fa, 1U, GNC_RX_ACCEPTED);
    CHECK(gnc_rx_frame(&rx, &fa[1]) == GNC_RX_REJECTED);
    feed(&rx, &fa[2], 2U, GNC_RX_ACCEPTED);
    gnc_rx_snapshot(&rx, &m);
    CHECK(!m.ephem_fresh && m.ephem_set == 7U && rx.rejects.crc == 1U);
    check_eph_near(&m.ephem, &b);
}

static void test_ground_command_is_an_event(void)
{
    gnc_rx_t rx;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_rx_reset(&rx);
    feed_cycle(&rx, &g, 0U);
    const gnc_frame_t c = ground_cmd(&g, 1U, 42U);
    CHECK(gnc_rx_frame(&rx, &c) == GNC_RX_ACCEPTED);
    gnc_meas_t m;
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.command_new && m.command == 1U && m.command_seq == 42U && rx.commands == 1U);
    feed_cycle(&rx, &g, 1U);
    gnc_rx_snapshot(&rx, &m);
    CHECK(!m.command_new && rx.rejects.stale == 0U);  // an event frame is never stale
    // Two in one cycle: the latest wins (the mode manager de-duplicates by seq).
    const gnc_frame_t c2 = ground_cmd(&g, 2U, 43U);
    const gnc_frame_t c3 = ground_cmd(&g, 3U, 44U);
    CHECK(gnc_rx_frame(&rx, &c2) == GNC_RX_ACCEPTED && gnc_rx_frame(&rx, &c3) == GNC_RX_ACCEPTED);
    CHECK(gnc_rx_frame(&rx, &c3) == GNC_RX_REJECTED);  // a replayed frame: counter reject
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.command_new && m.command == 3U && m.command_seq == 44U && rx.commands == 3U);
}

// One cycle's frames with the sensor frame `drop` (index 0..5, or 6 for none) lost on the bus.
static void feed_cycle_losing(gnc_rx_t *rx, ground_tx_t *g, uint32_t k, unsigned drop)
{
    gnc_frame_t f[6];
    ground_sensors(g, RHO, VEL, QV, W, f);
    for (unsigned i = 0U; i < 6U; i++) {
        if (i != drop) {
            CHECK(gnc_rx_frame(rx, &f[i]) == GNC_RX_ACCEPTED);
        }
    }
    const gnc_frame_t t = ground_tick(g, k, 0.5 * k);
    CHECK(gnc_rx_frame(rx, &t) == GNC_RX_TICK);
}

static void test_one_lost_frame_costs_exactly_one_frame(void)
{
    gnc_rx_t rx;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_rx_reset(&rx);
    gnc_meas_t m;
    feed_cycle(&rx, &g, 0U);
    gnc_rx_snapshot(&rx, &m);
    feed_cycle_losing(&rx, &g, 1U, 2U);  // SNS_VEL lost once
    gnc_rx_snapshot(&rx, &m);
    CHECK(!m.vel_valid && m.pos_valid && rx.rejects.stale == 1U);
    feed_cycle(&rx, &g, 2U);  // the next SNS_VEL is accepted: the loss cost that frame only
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.vel_valid && rx.rejects.counter == 0U && rx.rejects.stale == 1U);
    const uint32_t vel = GNC_ICD_SNS_VEL_FRAME_ID - GNC_RX_FIRST_ID;
    CHECK(rx.lost[vel] == 1U && rx.lost_total == 1U);
    // Two consecutive losses of another kind (delta 3 = the window) and one tick lost.
    feed_cycle_losing(&rx, &g, 3U, 4U);
    gnc_rx_snapshot(&rx, &m);
    feed_cycle_losing(&rx, &g, 4U, 4U);
    gnc_rx_snapshot(&rx, &m);
    gnc_frame_t f[6];
    ground_sensors(&g, RHO, VEL, QV, W, f);
    (void)ground_tick(&g, 5U, 2.5);  // lost
    for (unsigned i = 0U; i < 6U; i++) {
        CHECK(gnc_rx_frame(&rx, &f[i]) == GNC_RX_ACCEPTED);
    }
    gnc_rx_snapshot(&rx, &m);
    feed_cycle(&rx, &g, 6U);
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.rate_valid && m.ticks == 1U && m.tick_cycle == 6U);
    CHECK(rx.lost[GNC_ICD_SNS_RATE_FRAME_ID - GNC_RX_FIRST_ID] == 2U);
    CHECK(rx.lost[GNC_ICD_GND_TICK_FRAME_ID - GNC_RX_FIRST_ID] == 1U);
    CHECK(rx.lost_total == 4U && rx.rejects.counter == 0U);
    CHECK(rx.accepted == 7U * 6U + 7U - 4U);
}

static void test_repeat_and_jump_beyond_window_then_resynchronise(void)
{
    gnc_rx_t rx;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_rx_reset(&rx);
    CHECK(rx.max_delta == GNC_E2E_MAX_DELTA);
    feed_cycle(&rx, &g, 0U);
    const double v1[3] = {0.25, 0.0, 0.0};
    const gnc_frame_t a = ground_vel(&g, v1);
    CHECK(gnc_rx_frame(&rx, &a) == GNC_RX_ACCEPTED);
    CHECK(gnc_rx_frame(&rx, &a) == GNC_RX_REJECTED);  // repeat
    CHECK(rx.counter_repeated == 1U && rx.rejects.counter == 1U);
    for (unsigned i = 0U; i < GNC_E2E_MAX_DELTA; i++) {
        (void)ground_vel(&g, v1);  // max_delta frames lost: delta max_delta + 1
    }
    const double v2[3] = {-0.5, 0.0, 0.0};
    const gnc_frame_t b = ground_vel(&g, v2);
    CHECK(gnc_rx_frame(&rx, &b) == GNC_RX_REJECTED);  // beyond the window
    CHECK(rx.counter_wrong_sequence == 1U && rx.rejects.counter == 2U);
    CHECK_NEAR(rx.latest.vel_mps[0], 0.25, 1e-12);  // not stored
    const double v3[3] = {0.125, 0.0, 0.0};
    const gnc_frame_t c = ground_vel(&g, v3);
    CHECK(gnc_rx_frame(&rx, &c) == GNC_RX_ACCEPTED);  // resynchronised on the rejected frame
    CHECK_NEAR(rx.latest.vel_mps[0], 0.125, 1e-12);
    CHECK(rx.lost_total == 0U);  // a jump beyond the window is not counted as lost frames
}

static void test_window_setting(void)
{
    gnc_rx_t rx;
    gnc_rx_reset(&rx);
    CHECK(!gnc_rx_set_max_delta(&rx, 0U) && !gnc_rx_set_max_delta(&rx, GNC_E2E_MAX_DELTA_LIMIT + 1U));
    CHECK(rx.max_delta == GNC_E2E_MAX_DELTA);
    CHECK(gnc_rx_set_max_delta(&rx, 1U) && rx.max_delta == 1U);
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    feed_cycle(&rx, &g, 0U);
    feed_cycle_losing(&rx, &g, 1U, 0U);
    gnc_frame_t f[6];
    ground_sensors(&g, RHO, VEL, QV, W, f);
    CHECK(gnc_rx_frame(&rx, &f[0]) == GNC_RX_REJECTED);  // window 1: a gap costs one more frame
    CHECK(rx.counter_wrong_sequence == 1U && rx.lost_total == 0U);
}

// The docking camera's frames: decoded within resolution, valid by their own flag, not stale-checked
// (a cycle without them is a cycle without the camera), and an impossible attitude is a bad value
// only when the frame says valid.
static void test_docking_camera_frames(void)
{
    gnc_rx_t rx;
    ground_tx_t g;
    memset(&g, 0, sizeof g);
    gnc_rx_reset(&rx);
    const double rho[3] = {-3.1234, 0.0567, -0.0089};
    const double qv[3] = {0.002, -0.0015, 0.0007};
    feed_cycle(&rx, &g, 0U);
    gnc_frame_t p = ground_dcam_pos(&g, rho, true);
    gnc_frame_t a = ground_dcam_att(&g, qv, true);
    CHECK(gnc_rx_frame(&rx, &p) == GNC_RX_ACCEPTED && gnc_rx_frame(&rx, &a) == GNC_RX_ACCEPTED);
    gnc_meas_t m;
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.dcam_pos_valid && m.dcam_pos_fresh && m.dcam_att_valid && m.dcam_att_fresh);
    for (unsigned i = 0U; i < 3U; i++) {
        CHECK_NEAR(m.dcam_pos_m[i], rho[i], 0.5e-4);
        CHECK_NEAR(m.dcam_q_c_t[1U + i], qv[i], 1e-5);
    }
    CHECK(rx.rejects.stale == 0U && gnc_rx_reject_total(&rx) == 0U);
    feed_cycle(&rx, &g, 1U);  // a cycle without the camera's frames: invalid, not stale
    gnc_rx_snapshot(&rx, &m);
    CHECK(!m.dcam_pos_valid && !m.dcam_att_valid && !m.dcam_pos_fresh && rx.rejects.stale == 0U);
    feed_cycle(&rx, &g, 2U);  // not tracking: fresh but invalid
    p = ground_dcam_pos(&g, rho, false);
    a = ground_dcam_att(&g, qv, false);
    CHECK(gnc_rx_frame(&rx, &p) == GNC_RX_ACCEPTED && gnc_rx_frame(&rx, &a) == GNC_RX_ACCEPTED);
    gnc_rx_snapshot(&rx, &m);
    CHECK(m.dcam_pos_fresh && !m.dcam_pos_valid && m.dcam_att_fresh && !m.dcam_att_valid);
    const double bad[3] = {0.9, 0.9, 0.0};  // |v| > 1: not an attitude
    a = ground_dcam_att(&g, bad, false);
    CHECK(gnc_rx_frame(&rx, &a) == GNC_RX_ACCEPTED && rx.bad_value == 0U);
    a = ground_dcam_att(&g, bad, true);
    CHECK(gnc_rx_frame(&rx, &a) == GNC_RX_REJECTED && rx.bad_value == 1U);
}

void suite_rx(void)
{
    RUN_TEST(test_docking_camera_frames);
    RUN_TEST(test_ephemeris_set_assembly);
    RUN_TEST(test_ephemeris_mixed_sets_never_combine);
    RUN_TEST(test_ground_command_is_an_event);
    RUN_TEST(test_decodes_measurements_within_resolution);
    RUN_TEST(test_each_reject_kind_is_counted_and_dropped);
    RUN_TEST(test_stale_frames_counted_once_per_kind_per_cycle);
    RUN_TEST(test_validity_flags_and_impossible_attitudes);
    RUN_TEST(test_one_lost_frame_costs_exactly_one_frame);
    RUN_TEST(test_repeat_and_jump_beyond_window_then_resynchronise);
    RUN_TEST(test_window_setting);
}
