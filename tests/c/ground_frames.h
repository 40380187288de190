// Test support: ground->flight frames built with the generated codec and E2E, as ground_sim does.
#ifndef TEST_GROUND_FRAMES_H
#define TEST_GROUND_FRAMES_H

#include <string.h>

#include "gnc/e2e.h"
#include "gnc/frame.h"
#include "gnc_icd.h"

typedef struct {
    uint8_t counter[15];  // per ID 0x100..0x10E
} ground_tx_t;

static gnc_frame_t ground_finish(ground_tx_t *g, uint32_t id, gnc_frame_t f)
{
    f.id = id;
    f.dlc = 8U;
    gnc_e2e_protect(id, f.data, g->counter[id - 0x100U]);
    g->counter[id - 0x100U] = (uint8_t)((g->counter[id - 0x100U] + 1U) & 0x0FU);
    return f;
}

static gnc_frame_t ground_tick(ground_tx_t *g, uint32_t cycle, double t)
{
    struct gnc_icd_gnd_tick_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.cycle = cycle;
    m.sim_time = gnc_icd_gnd_tick_sim_time_encode(t);
    (void)gnc_icd_gnd_tick_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_GND_TICK_FRAME_ID, f);
}

static gnc_frame_t ground_pos_xy(ground_tx_t *g, double x, double y)
{
    struct gnc_icd_sns_pos_xy_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.pos_x = gnc_icd_sns_pos_xy_pos_x_encode(x);
    m.pos_y = gnc_icd_sns_pos_xy_pos_y_encode(y);
    (void)gnc_icd_sns_pos_xy_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_SNS_POS_XY_FRAME_ID, f);
}

static gnc_frame_t ground_pos_z(ground_tx_t *g, double z, uint8_t valid_bits)
{
    struct gnc_icd_sns_pos_z_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.pos_z = gnc_icd_sns_pos_z_pos_z_encode(z);
    m.suite = 3U;
    m.valid_pos = (uint8_t)(valid_bits & 1U);
    m.valid_vel = (uint8_t)((valid_bits >> 1U) & 1U);
    m.valid_att = (uint8_t)((valid_bits >> 2U) & 1U);
    m.valid_rate = (uint8_t)((valid_bits >> 3U) & 1U);
    m.valid_tgt_att = (uint8_t)((valid_bits >> 4U) & 1U);
    (void)gnc_icd_sns_pos_z_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_SNS_POS_Z_FRAME_ID, f);
}

static gnc_frame_t ground_vel(ground_tx_t *g, const double v[3])
{
    struct gnc_icd_sns_vel_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.vel_x = gnc_icd_sns_vel_vel_x_encode(v[0]);
    m.vel_y = gnc_icd_sns_vel_vel_y_encode(v[1]);
    m.vel_z = gnc_icd_sns_vel_vel_z_encode(v[2]);
    (void)gnc_icd_sns_vel_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_SNS_VEL_FRAME_ID, f);
}

static gnc_frame_t ground_att(ground_tx_t *g, uint32_t id, const double qv[3])
{
    struct gnc_icd_sns_att_t m;  // SNS_ATT and SNS_TGT_ATT share one layout
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.q_x = gnc_icd_sns_att_q_x_encode(qv[0]);
    m.q_y = gnc_icd_sns_att_q_y_encode(qv[1]);
    m.q_z = gnc_icd_sns_att_q_z_encode(qv[2]);
    (void)gnc_icd_sns_att_pack(f.data, &m, 8U);
    return ground_finish(g, id, f);
}

static gnc_frame_t ground_rate(ground_tx_t *g, const double w[3])
{
    struct gnc_icd_sns_rate_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.rate_x = gnc_icd_sns_rate_rate_x_encode(w[0]);
    m.rate_y = gnc_icd_sns_rate_rate_y_encode(w[1]);
    m.rate_z = gnc_icd_sns_rate_rate_z_encode(w[2]);
    (void)gnc_icd_sns_rate_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_SNS_RATE_FRAME_ID, f);
}

// The six sensor frames of one cycle: rho, rho_dot, q_c/l vector part, gyro rate, q_c/t.
static void ground_sensors(ground_tx_t *g, const double rho[3], const double v[3], const double qv[3],
                           const double w[3], gnc_frame_t out[6])
{
    const double zero[3] = {0.0, 0.0, 0.0};
    out[0] = ground_pos_xy(g, rho[0], rho[1]);
    out[1] = ground_pos_z(g, rho[2], 0x1FU);
    out[2] = ground_vel(g, v);
    out[3] = ground_att(g, GNC_ICD_SNS_ATT_FRAME_ID, qv);
    out[4] = ground_rate(g, w);
    out[5] = ground_att(g, GNC_ICD_SNS_TGT_ATT_FRAME_ID, zero);
}

static inline gnc_frame_t ground_dcam_pos(ground_tx_t *g, const double rho[3], bool valid)
{
    struct gnc_icd_sns_dcam_pos_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.pos_x = gnc_icd_sns_dcam_pos_pos_x_encode(rho[0]);
    m.pos_y = gnc_icd_sns_dcam_pos_pos_y_encode(rho[1]);
    m.pos_z = gnc_icd_sns_dcam_pos_pos_z_encode(rho[2]);
    m.valid = valid ? 1U : 0U;
    (void)gnc_icd_sns_dcam_pos_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_SNS_DCAM_POS_FRAME_ID, f);
}

static inline gnc_frame_t ground_dcam_att(ground_tx_t *g, const double qv[3], bool valid)
{
    struct gnc_icd_sns_dcam_att_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.q_x = gnc_icd_sns_dcam_att_q_x_encode(qv[0]);
    m.q_y = gnc_icd_sns_dcam_att_q_y_encode(qv[1]);
    m.q_z = gnc_icd_sns_dcam_att_q_z_encode(qv[2]);
    m.valid = valid ? 1U : 0U;
    (void)gnc_icd_sns_dcam_att_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_SNS_DCAM_ATT_FRAME_ID, f);
}

static gnc_frame_t ground_cmd(ground_tx_t *g, uint8_t command, uint8_t seq)
{
    struct gnc_icd_gnd_cmd_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.command = command;
    m.seq = seq;
    (void)gnc_icd_gnd_cmd_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_GND_CMD_FRAME_ID, f);
}

/// One target ephemeris as the ground uplinks it (LVLH, SI): omega_l/i, its rate, |r| of the
/// target from the Moon, the Earth w.r.t. the Moon.
typedef struct {
    double w[3];
    double wdot[3];
    double r;
    double earth[3];
} ground_eph_t;

/// A plausible NRHO ephemeris (near apolune): slow LVLH rotation about -H.
static const ground_eph_t GROUND_EPH_NRHO = {{0.0, -2.0e-5, 1.0e-7}, {0.0, 1.0e-9, 0.0}, 6.5e7, {2.0e8, 1.0e7, -3.3e8}};

static gnc_frame_t ground_eph_w(ground_tx_t *g, const ground_eph_t *e, uint8_t set)
{
    struct gnc_icd_gnd_eph_w_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.w_x = gnc_icd_gnd_eph_w_w_x_encode(e->w[0]);
    m.w_y = gnc_icd_gnd_eph_w_w_y_encode(e->w[1]);
    m.w_z = gnc_icd_gnd_eph_w_w_z_encode(e->w[2]);
    m.set = set;
    (void)gnc_icd_gnd_eph_w_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_GND_EPH_W_FRAME_ID, f);
}

static gnc_frame_t ground_eph_wdot(ground_tx_t *g, const ground_eph_t *e, uint8_t set)
{
    struct gnc_icd_gnd_eph_wdot_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.wdot_x = gnc_icd_gnd_eph_wdot_wdot_x_encode(e->wdot[0]);
    m.wdot_y = gnc_icd_gnd_eph_wdot_wdot_y_encode(e->wdot[1]);
    m.wdot_z = gnc_icd_gnd_eph_wdot_wdot_z_encode(e->wdot[2]);
    m.set = set;
    (void)gnc_icd_gnd_eph_wdot_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_GND_EPH_WDOT_FRAME_ID, f);
}

static gnc_frame_t ground_eph_r(ground_tx_t *g, const ground_eph_t *e, uint8_t set)
{
    struct gnc_icd_gnd_eph_r_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.r_target = gnc_icd_gnd_eph_r_r_target_encode(e->r);
    m.set = set;
    (void)gnc_icd_gnd_eph_r_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_GND_EPH_R_FRAME_ID, f);
}

static gnc_frame_t ground_eph_e(ground_tx_t *g, const ground_eph_t *e, uint8_t set)
{
    struct gnc_icd_gnd_eph_e_t m;
    gnc_frame_t f;
    memset(&m, 0, sizeof m);
    memset(&f, 0, sizeof f);
    m.earth_x = gnc_icd_gnd_eph_e_earth_x_encode(e->earth[0]);
    m.earth_y = gnc_icd_gnd_eph_e_earth_y_encode(e->earth[1]);
    m.earth_z = gnc_icd_gnd_eph_e_earth_z_encode(e->earth[2]);
    m.set = set;
    (void)gnc_icd_gnd_eph_e_pack(f.data, &m, 8U);
    return ground_finish(g, GNC_ICD_GND_EPH_E_FRAME_ID, f);
}

/// The four frames of one ephemeris set, in ICD order.
static void ground_eph_set(ground_tx_t *g, const ground_eph_t *e, uint8_t set, gnc_frame_t out[4])
{
    out[0] = ground_eph_w(g, e, set);
    out[1] = ground_eph_wdot(g, e, set);
    out[2] = ground_eph_r(g, e, set);
    out[3] = ground_eph_e(g, e, set);
}

#endif
