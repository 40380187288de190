// Frame validation, decoding and freshness of the ground->flight frames (see gnc/rx.h).
#include "gnc/rx.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "gnc/gnc_assert.h"
#include "gnc/quat.h"
#include "gnc_icd.h"

// |v|^2 of a decoded attitude vector part may exceed 1 by quantisation (3 x 2^-17 per component);
// beyond this it is not an attitude.
static const double ATT_NORM2_SLACK = 1e-3;

void gnc_rx_reset(gnc_rx_t *rx)
{
    GNC_ASSERT(rx != NULL);
    memset(rx, 0, sizeof *rx);
    rx->max_delta = (uint8_t)GNC_E2E_MAX_DELTA;
    gnc_q_identity(rx->latest.q_c_l);
    gnc_q_identity(rx->latest.q_c_t);
    gnc_q_identity(rx->latest.dcam_q_c_t);
}

bool gnc_rx_set_max_delta(gnc_rx_t *rx, uint8_t max_delta)
{
    GNC_ASSERT(rx != NULL);
    if ((max_delta < 1U) || (max_delta > GNC_E2E_MAX_DELTA_LIMIT)) {
        return false;
    }
    rx->max_delta = max_delta;
    return true;
}

// Scalar part from the vector part (scalar >= 0 by the ICD); false if |v| > 1 beyond rounding.
static bool att_from_vector(double vx, double vy, double vz, double q[4])
{
    const double n2 = (vx * vx) + (vy * vy) + (vz * vz);
    if (!(n2 <= (1.0 + ATT_NORM2_SLACK))) {
        return false;
    }
    const double raw[4] = {sqrt(fmax(0.0, 1.0 - n2)), vx, vy, vz};
    return gnc_q_normalize(raw, q);
}

static void on_tick(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_gnd_tick_t m;
    (void)gnc_icd_gnd_tick_unpack(&m, d, 8U);  // cannot fail: size is 8
    rx->latest.tick_cycle = m.cycle;
    rx->latest.tick_time_s = gnc_icd_gnd_tick_sim_time_decode(m.sim_time);
    rx->latest.ticks++;
}

static void on_pos_xy(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_sns_pos_xy_t m;
    (void)gnc_icd_sns_pos_xy_unpack(&m, d, 8U);
    rx->latest.pos_m[0] = gnc_icd_sns_pos_xy_pos_x_decode(m.pos_x);
    rx->latest.pos_m[1] = gnc_icd_sns_pos_xy_pos_y_decode(m.pos_y);
    rx->fresh[GNC_RX_POS_XY] = true;
}

static void on_pos_z(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_sns_pos_z_t m;
    (void)gnc_icd_sns_pos_z_unpack(&m, d, 8U);
    rx->latest.pos_m[2] = gnc_icd_sns_pos_z_pos_z_decode(m.pos_z);
    rx->latest.suite = m.suite;
    rx->flag[GNC_RX_POS_XY] = (m.valid_pos != 0U);
    rx->flag[GNC_RX_POS_Z] = (m.valid_pos != 0U);
    rx->flag[GNC_RX_VEL] = (m.valid_vel != 0U);
    rx->flag[GNC_RX_ATT] = (m.valid_att != 0U);
    rx->flag[GNC_RX_RATE] = (m.valid_rate != 0U);
    rx->flag[GNC_RX_TGT_ATT] = (m.valid_tgt_att != 0U);
    rx->fresh[GNC_RX_POS_Z] = true;
}

static void on_vel(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_sns_vel_t m;
    (void)gnc_icd_sns_vel_unpack(&m, d, 8U);
    rx->latest.vel_mps[0] = gnc_icd_sns_vel_vel_x_decode(m.vel_x);
    rx->latest.vel_mps[1] = gnc_icd_sns_vel_vel_y_decode(m.vel_y);
    rx->latest.vel_mps[2] = gnc_icd_sns_vel_vel_z_decode(m.vel_z);
    rx->fresh[GNC_RX_VEL] = true;
}

static bool on_att(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_sns_att_t m;
    (void)gnc_icd_sns_att_unpack(&m, d, 8U);
    double q[4];
    if (!att_from_vector(gnc_icd_sns_att_q_x_decode(m.q_x), gnc_icd_sns_att_q_y_decode(m.q_y),
                         gnc_icd_sns_att_q_z_decode(m.q_z), q)) {
        return false;
    }
    gnc_q_copy(q, rx->latest.q_c_l);
    rx->fresh[GNC_RX_ATT] = true;
    return true;
}

static void on_rate(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_sns_rate_t m;
    (void)gnc_icd_sns_rate_unpack(&m, d, 8U);
    rx->latest.w_c_i[0] = gnc_icd_sns_rate_rate_x_decode(m.rate_x);
    rx->latest.w_c_i[1] = gnc_icd_sns_rate_rate_y_decode(m.rate_y);
    rx->latest.w_c_i[2] = gnc_icd_sns_rate_rate_z_decode(m.rate_z);
    rx->fresh[GNC_RX_RATE] = true;
}

static bool on_tgt_att(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_sns_tgt_att_t m;
    (void)gnc_icd_sns_tgt_att_unpack(&m, d, 8U);
    double q[4];
    if (!att_from_vector(gnc_icd_sns_tgt_att_q_x_decode(m.q_x), gnc_icd_sns_tgt_att_q_y_decode(m.q_y),
                         gnc_icd_sns_tgt_att_q_z_decode(m.q_z), q)) {
        return false;
    }
    gnc_q_copy(q, rx->latest.q_c_t);
    rx->fresh[GNC_RX_TGT_ATT] = true;
    return true;
}

static void on_dcam_pos(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_sns_dcam_pos_t m;
    (void)gnc_icd_sns_dcam_pos_unpack(&m, d, 8U);
    rx->latest.dcam_pos_m[0] = gnc_icd_sns_dcam_pos_pos_x_decode(m.pos_x);
    rx->latest.dcam_pos_m[1] = gnc_icd_sns_dcam_pos_pos_y_decode(m.pos_y);
    rx->latest.dcam_pos_m[2] = gnc_icd_sns_dcam_pos_pos_z_decode(m.pos_z);
    rx->flag[GNC_RX_DCAM_POS] = (m.valid != 0U);
    rx->fresh[GNC_RX_DCAM_POS] = true;
}

// An attitude that is not one is a bad value only when the camera says it is a measurement.
static bool on_dcam_att(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_sns_dcam_att_t m;
    (void)gnc_icd_sns_dcam_att_unpack(&m, d, 8U);
    double q[4];
    const bool ok = att_from_vector(gnc_icd_sns_dcam_att_q_x_decode(m.q_x), gnc_icd_sns_dcam_att_q_y_decode(m.q_y),
                                    gnc_icd_sns_dcam_att_q_z_decode(m.q_z), q);
    if (!ok && (m.valid != 0U)) {
        return false;
    }
    if (ok) {
        gnc_q_copy(q, rx->latest.dcam_q_c_t);
    }
    rx->flag[GNC_RX_DCAM_ATT] = ok && (m.valid != 0U);
    rx->fresh[GNC_RX_DCAM_ATT] = true;
    return true;
}

static void on_dock(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_sns_dock_t m;
    (void)gnc_icd_sns_dock_unpack(&m, d, 8U);
    rx->latest.contact = (m.contact != 0U);
    rx->latest.contact_fresh = true;
}

static void on_cmd(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_gnd_cmd_t m;
    (void)gnc_icd_gnd_cmd_unpack(&m, d, 8U);
    rx->latest.command = m.command;
    rx->latest.command_seq = m.seq;
    rx->latest.command_new = true;
    rx->commands++;
}

// One ephemeris part (index p, set id `set`) has been decoded into `part` fields by the caller:
// first make sure the assembly is for this set id (a newer id abandons the incomplete older one).
static void eph_begin(gnc_rx_t *rx, uint8_t set)
{
    gnc_rx_eph_t *e = &rx->eph;
    if ((e->mask != 0U) && (e->set != set)) {
        rx->eph_partial_dropped++;
        e->mask = 0U;
    }
    e->set = set;
}

// Marks part p received; a complete set is published to the next snapshot (once per set id).
static void eph_part_done(gnc_rx_t *rx, unsigned p)
{
    gnc_rx_eph_t *e = &rx->eph;
    e->mask = (uint8_t)(e->mask | (1U << p));
    if (e->mask != ((1U << GNC_RX_EPH_PARTS) - 1U)) {
        return;
    }
    e->mask = 0U;
    if (e->have_complete && (e->last_complete == e->set)) {
        rx->eph_repeats++;
        return;
    }
    e->have_complete = true;
    e->last_complete = e->set;
    rx->latest.ephem = e->parts;
    rx->latest.ephem_set = e->set;
    rx->latest.ephem_fresh = true;
    rx->latest.have_ephem = true;
    rx->eph_sets++;
}

static void on_eph_w(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_gnd_eph_w_t m;
    (void)gnc_icd_gnd_eph_w_unpack(&m, d, 8U);
    eph_begin(rx, m.set);
    double *w = rx->eph.parts.omega_li_radps;
    w[0] = gnc_icd_gnd_eph_w_w_x_decode(m.w_x);
    w[1] = gnc_icd_gnd_eph_w_w_y_decode(m.w_y);
    w[2] = gnc_icd_gnd_eph_w_w_z_decode(m.w_z);
    eph_part_done(rx, 0U);
}

static void on_eph_wdot(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_gnd_eph_wdot_t m;
    (void)gnc_icd_gnd_eph_wdot_unpack(&m, d, 8U);
    eph_begin(rx, m.set);
    double *wd = rx->eph.parts.omega_li_dot_radps2;
    wd[0] = gnc_icd_gnd_eph_wdot_wdot_x_decode(m.wdot_x);
    wd[1] = gnc_icd_gnd_eph_wdot_wdot_y_decode(m.wdot_y);
    wd[2] = gnc_icd_gnd_eph_wdot_wdot_z_decode(m.wdot_z);
    eph_part_done(rx, 1U);
}

static void on_eph_r(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_gnd_eph_r_t m;
    (void)gnc_icd_gnd_eph_r_unpack(&m, d, 8U);
    eph_begin(rx, m.set);
    // LVLH z points from the target to the Moon (R-bar): the target is at -r along z from the Moon.
    double *r = rx->eph.parts.r_target_moon_m;
    r[0] = 0.0;
    r[1] = 0.0;
    r[2] = -gnc_icd_gnd_eph_r_r_target_decode(m.r_target);
    eph_part_done(rx, 2U);
}

static void on_eph_e(gnc_rx_t *rx, const uint8_t *d)
{
    struct gnc_icd_gnd_eph_e_t m;
    (void)gnc_icd_gnd_eph_e_unpack(&m, d, 8U);
    eph_begin(rx, m.set);
    double *e = rx->eph.parts.r_earth_moon_m;
    e[0] = gnc_icd_gnd_eph_e_earth_x_decode(m.earth_x);
    e[1] = gnc_icd_gnd_eph_e_earth_y_decode(m.earth_y);
    e[2] = gnc_icd_gnd_eph_e_earth_z_decode(m.earth_z);
    eph_part_done(rx, 3U);
}

// Decodes an E2E-valid frame of a known ID; false if its values are impossible.
static bool store(gnc_rx_t *rx, uint32_t id, const uint8_t *d)
{
    bool ok = true;
    switch (id) {
    case GNC_ICD_GND_TICK_FRAME_ID: on_tick(rx, d); break;
    case GNC_ICD_SNS_POS_XY_FRAME_ID: on_pos_xy(rx, d); break;
    case GNC_ICD_SNS_POS_Z_FRAME_ID: on_pos_z(rx, d); break;
    case GNC_ICD_SNS_VEL_FRAME_ID: on_vel(rx, d); break;
    case GNC_ICD_SNS_ATT_FRAME_ID: ok = on_att(rx, d); break;
    case GNC_ICD_SNS_RATE_FRAME_ID: on_rate(rx, d); break;
    case GNC_ICD_SNS_TGT_ATT_FRAME_ID: ok = on_tgt_att(rx, d); break;
    case GNC_ICD_GND_CMD_FRAME_ID: on_cmd(rx, d); break;
    case GNC_ICD_GND_EPH_W_FRAME_ID: on_eph_w(rx, d); break;
    case GNC_ICD_GND_EPH_WDOT_FRAME_ID: on_eph_wdot(rx, d); break;
    case GNC_ICD_GND_EPH_R_FRAME_ID: on_eph_r(rx, d); break;
    case GNC_ICD_GND_EPH_E_FRAME_ID: on_eph_e(rx, d); break;
    case GNC_ICD_SNS_DOCK_FRAME_ID: on_dock(rx, d); break;
    case GNC_ICD_SNS_DCAM_POS_FRAME_ID: on_dcam_pos(rx, d); break;
    case GNC_ICD_SNS_DCAM_ATT_FRAME_ID: ok = on_dcam_att(rx, d); break;
    default: GNC_ASSERT(false); break;  // the caller checked the ID
    }
    return ok;
}

static void count_e2e_reject(gnc_rx_t *rx, gnc_e2e_result_t e2e)
{
    if (e2e == GNC_E2E_BAD_CRC) {
        rx->rejects.crc++;
        return;
    }
    rx->rejects.counter++;
    if (e2e == GNC_E2E_REPEATED) {
        rx->counter_repeated++;
    } else {
        rx->counter_wrong_sequence++;
    }
}

gnc_rx_result_t gnc_rx_frame(gnc_rx_t *rx, const gnc_frame_t *frame)
{
    GNC_ASSERT((rx != NULL) && (frame != NULL));
    rx->frames++;
    const uint32_t id = frame->id;
    if ((id < GNC_RX_FIRST_ID) || (id > GNC_RX_LAST_ID)) {
        rx->ignored++;
        return GNC_RX_IGNORED;
    }
    const uint32_t slot = id - GNC_RX_FIRST_ID;
    if (slot >= GNC_RX_ICD_IDS) {
        rx->rejects.unknown_id++;
        return GNC_RX_REJECTED;
    }
    if (frame->dlc != GNC_E2E_PAYLOAD) {
        rx->rejects.dlc++;
        return GNC_RX_REJECTED;
    }
    uint8_t lost = 0U;
    const gnc_e2e_result_t e2e = gnc_e2e_check(&rx->e2e[slot], rx->max_delta, id, frame->data, &lost);
    if (!gnc_e2e_accepted(e2e)) {
        count_e2e_reject(rx, e2e);
        return GNC_RX_REJECTED;
    }
    rx->lost[slot] += lost;
    rx->lost_total += lost;
    if (!store(rx, id, frame->data)) {
        rx->bad_value++;
        return GNC_RX_REJECTED;
    }
    rx->accepted++;
    return (id == GNC_ICD_GND_TICK_FRAME_ID) ? GNC_RX_TICK : GNC_RX_ACCEPTED;
}

static bool usable(gnc_rx_t *rx, gnc_rx_sensor_t kind)
{
    return rx->fresh[kind] && rx->flag[kind];
}

void gnc_rx_snapshot(gnc_rx_t *rx, gnc_meas_t *out)
{
    GNC_ASSERT((rx != NULL) && (out != NULL));
    for (unsigned k = 0U; k < GNC_RX_STALE_KINDS; k++) {
        if (!rx->fresh[k]) {
            rx->rejects.stale++;
        }
    }
    *out = rx->latest;
    out->pos_valid = usable(rx, GNC_RX_POS_XY) && usable(rx, GNC_RX_POS_Z);
    out->vel_valid = usable(rx, GNC_RX_VEL);
    out->att_valid = usable(rx, GNC_RX_ATT);
    out->rate_valid = usable(rx, GNC_RX_RATE);
    out->tgt_att_valid = usable(rx, GNC_RX_TGT_ATT);
    out->dcam_pos_valid = usable(rx, GNC_RX_DCAM_POS);
    out->dcam_att_valid = usable(rx, GNC_RX_DCAM_ATT);
    out->pos_fresh = rx->fresh[GNC_RX_POS_XY] && rx->fresh[GNC_RX_POS_Z];
    out->vel_fresh = rx->fresh[GNC_RX_VEL];
    out->att_fresh = rx->fresh[GNC_RX_ATT];
    out->rate_fresh = rx->fresh[GNC_RX_RATE];
    out->tgt_att_fresh = rx->fresh[GNC_RX_TGT_ATT];
    out->dcam_pos_fresh = rx->fresh[GNC_RX_DCAM_POS];
    out->dcam_att_fresh = rx->fresh[GNC_RX_DCAM_ATT];
    memset(rx->fresh, 0, sizeof rx->fresh);
    rx->latest.ticks = 0U;
    rx->latest.command_new = false;
    rx->latest.ephem_fresh = false;
    rx->latest.contact_fresh = false;
}

uint32_t gnc_rx_reject_total(const gnc_rx_t *rx)
{
    GNC_ASSERT(rx != NULL);
    const gnc_rx_rejects_t *r = &rx->rejects;
    return r->unknown_id + r->dlc + r->crc + r->counter + r->stale;
}
