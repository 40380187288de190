// Flight->ground frames: saturation, generated codec, E2E (see gnc/tx.h).
#include "gnc/tx.h"

#include <math.h>
#include <string.h>

#include "gnc/e2e.h"
#include "gnc/gnc_assert.h"
#include "gnc_icd.h"

// Physical ranges of the DBC signals (icd/gnc_icd.dbc); test_node.c checks them against the
// generated range functions, so a DBC change that is not mirrored here fails the tests.
#define WRENCH_MIN (-65.536)
#define WRENCH_MAX 65.535
#define QE_MIN (-1.0)
#define QE_MAX 0.999984741
#define CYCLE_TIME_MAX 1.048575
#define T_ON_MAX_TICKS 8191U
#define REJ_MASK 0x3FFU  // GNC_TLM_RX reject counts: 10 bits, sent modulo 1024
#define DEADLINE_MAX 65535U
#define NIBBLE_MAX 15U
#define STATUS_REJ_MAX 255U
#define CYCLE_MASK 0xFFFFFFU
#define NAV_POS_MIN (-67108.864)
#define NAV_POS_MAX 67108.862
#define NAV_VEL_MIN (-16.384)
#define NAV_VEL_MAX 16.38375
#define SIG_POS_MAX 16777.215
#define SIG_VEL_MAX 16.777215
#define HP_MAX 7U
#define NAV_STATUS_MAX 3U
#define TWO_BIT_MAX 3U

void gnc_tx_reset(gnc_tx_t *tx)
{
    GNC_ASSERT(tx != NULL);
    memset(tx, 0, sizeof *tx);
}

static double phys(gnc_tx_t *tx, double v, double lo, double hi)
{
    if (isfinite(v) == 0) {
        tx->nan++;
        return 0.0;
    }
    if ((v < lo) || (v > hi)) {
        tx->saturated++;
        return fmin(hi, fmax(lo, v));
    }
    return v;
}

static uint32_t sat_u(gnc_tx_t *tx, uint32_t v, uint32_t max)
{
    if (v > max) {
        tx->saturated++;
        return max;
    }
    return v;
}

// Finishes one frame: checks the pack result, adds counter and CRC.
static void finish(gnc_tx_t *tx, unsigned slot, uint32_t id, int packed, gnc_frame_t *f)
{
    if (packed != (int)GNC_E2E_PAYLOAD) {
        tx->pack_errors++;
        memset(f->data, 0, sizeof f->data);
    }
    f->id = id;
    f->dlc = (uint8_t)GNC_E2E_PAYLOAD;
    gnc_e2e_protect(id, f->data, tx->counter[slot]);
    tx->counter[slot] = (uint8_t)((tx->counter[slot] + 1U) & 0x0FU);
    tx->frames++;
}

static uint16_t ticks(gnc_tx_t *tx, uint16_t t)
{
    return (uint16_t)sat_u(tx, t, T_ON_MAX_TICKS);
}

static void encode_thrusters(gnc_tx_t *tx, const uint16_t *on, gnc_frame_t *out)
{
    struct gnc_icd_gnc_thr_a_t a;
    struct gnc_icd_gnc_thr_b_t b;
    struct gnc_icd_gnc_thr_c_t c;
    struct gnc_icd_gnc_thr_d_t d;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    memset(&c, 0, sizeof c);
    memset(&d, 0, sizeof d);
    a.t_on_0 = ticks(tx, on[0]);
    a.t_on_1 = ticks(tx, on[1]);
    a.t_on_2 = ticks(tx, on[2]);
    a.t_on_3 = ticks(tx, on[3]);
    b.t_on_4 = ticks(tx, on[4]);
    b.t_on_5 = ticks(tx, on[5]);
    b.t_on_6 = ticks(tx, on[6]);
    b.t_on_7 = ticks(tx, on[7]);
    c.t_on_8 = ticks(tx, on[8]);
    c.t_on_9 = ticks(tx, on[9]);
    c.t_on_10 = ticks(tx, on[10]);
    c.t_on_11 = ticks(tx, on[11]);
    d.t_on_12 = ticks(tx, on[12]);
    d.t_on_13 = ticks(tx, on[13]);
    d.t_on_14 = ticks(tx, on[14]);
    d.t_on_15 = ticks(tx, on[15]);
    finish(tx, 0U, GNC_ICD_GNC_THR_A_FRAME_ID, gnc_icd_gnc_thr_a_pack(out[0].data, &a, 8U), &out[0]);
    finish(tx, 1U, GNC_ICD_GNC_THR_B_FRAME_ID, gnc_icd_gnc_thr_b_pack(out[1].data, &b, 8U), &out[1]);
    finish(tx, 2U, GNC_ICD_GNC_THR_C_FRAME_ID, gnc_icd_gnc_thr_c_pack(out[2].data, &c, 8U), &out[2]);
    finish(tx, 3U, GNC_ICD_GNC_THR_D_FRAME_ID, gnc_icd_gnc_thr_d_pack(out[3].data, &d, 8U), &out[3]);
}

static void encode_wrench(gnc_tx_t *tx, const double *torque, const double *force, gnc_frame_t *out)
{
    struct gnc_icd_gnc_tlm_torque_t t;
    struct gnc_icd_gnc_tlm_force_t f;
    memset(&t, 0, sizeof t);
    memset(&f, 0, sizeof f);
    t.torque_x = gnc_icd_gnc_tlm_torque_torque_x_encode(phys(tx, torque[0], WRENCH_MIN, WRENCH_MAX));
    t.torque_y = gnc_icd_gnc_tlm_torque_torque_y_encode(phys(tx, torque[1], WRENCH_MIN, WRENCH_MAX));
    t.torque_z = gnc_icd_gnc_tlm_torque_torque_z_encode(phys(tx, torque[2], WRENCH_MIN, WRENCH_MAX));
    f.force_x = gnc_icd_gnc_tlm_force_force_x_encode(phys(tx, force[0], WRENCH_MIN, WRENCH_MAX));
    f.force_y = gnc_icd_gnc_tlm_force_force_y_encode(phys(tx, force[1], WRENCH_MIN, WRENCH_MAX));
    f.force_z = gnc_icd_gnc_tlm_force_force_z_encode(phys(tx, force[2], WRENCH_MIN, WRENCH_MAX));
    finish(tx, 4U, GNC_ICD_GNC_TLM_TORQUE_FRAME_ID, gnc_icd_gnc_tlm_torque_pack(out[0].data, &t, 8U), &out[0]);
    finish(tx, 5U, GNC_ICD_GNC_TLM_FORCE_FRAME_ID, gnc_icd_gnc_tlm_force_pack(out[1].data, &f, 8U), &out[1]);
}

static void encode_att_err(gnc_tx_t *tx, const double *q_e, gnc_frame_t *out)
{
    struct gnc_icd_gnc_tlm_att_err_t m;
    memset(&m, 0, sizeof m);
    m.qe_x = gnc_icd_gnc_tlm_att_err_qe_x_encode(phys(tx, q_e[1], QE_MIN, QE_MAX));
    m.qe_y = gnc_icd_gnc_tlm_att_err_qe_y_encode(phys(tx, q_e[2], QE_MIN, QE_MAX));
    m.qe_z = gnc_icd_gnc_tlm_att_err_qe_z_encode(phys(tx, q_e[3], QE_MIN, QE_MAX));
    finish(tx, 6U, GNC_ICD_GNC_TLM_ATT_ERR_FRAME_ID, gnc_icd_gnc_tlm_att_err_pack(out->data, &m, 8U), out);
}

static void encode_rx(gnc_tx_t *tx, const gnc_rx_rejects_t *r, gnc_frame_t *out)
{
    struct gnc_icd_gnc_tlm_rx_t m;
    memset(&m, 0, sizeof m);
    // Modulo, not saturated: the ground accumulates the differences between frames (one per cycle), so
    // its totals stay exact as long as fewer than 1024 rejects of one kind arrive within a cycle.
    m.rej_crc = (uint16_t)(r->crc & REJ_MASK);
    m.rej_counter = (uint16_t)(r->counter & REJ_MASK);
    m.rej_dlc = (uint16_t)(r->dlc & REJ_MASK);
    m.rej_stale = (uint16_t)(r->stale & REJ_MASK);
    m.rej_unknown_id = (uint16_t)(r->unknown_id & REJ_MASK);
    finish(tx, 7U, GNC_ICD_GNC_TLM_RX_FRAME_ID, gnc_icd_gnc_tlm_rx_pack(out->data, &m, 8U), out);
}

static void encode_timing(gnc_tx_t *tx, double cycle_time_s, uint32_t misses, gnc_frame_t *out)
{
    struct gnc_icd_gnc_tlm_timing_t m;
    memset(&m, 0, sizeof m);
    m.cycle_time = gnc_icd_gnc_tlm_timing_cycle_time_encode(phys(tx, cycle_time_s, 0.0, CYCLE_TIME_MAX));
    m.deadline_misses = (uint16_t)sat_u(tx, misses, DEADLINE_MAX);
    finish(tx, 8U, GNC_ICD_GNC_TLM_TIMING_FRAME_ID, gnc_icd_gnc_tlm_timing_pack(out->data, &m, 8U), out);
}

static void encode_nav(gnc_tx_t *tx, const gnc_tx_outputs_t *o, gnc_frame_t *out)
{
    struct gnc_icd_gnc_tlm_nav_xy_t xy;
    struct gnc_icd_gnc_tlm_nav_z_t z;
    struct gnc_icd_gnc_tlm_nav_vel_t v;
    struct gnc_icd_gnc_tlm_nav_sig_t sg;
    memset(&xy, 0, sizeof xy);
    memset(&z, 0, sizeof z);
    memset(&v, 0, sizeof v);
    memset(&sg, 0, sizeof sg);
    xy.nav_x = gnc_icd_gnc_tlm_nav_xy_nav_x_encode(phys(tx, o->nav_x[0], NAV_POS_MIN, NAV_POS_MAX));
    xy.nav_y = gnc_icd_gnc_tlm_nav_xy_nav_y_encode(phys(tx, o->nav_x[1], NAV_POS_MIN, NAV_POS_MAX));
    z.nav_z = gnc_icd_gnc_tlm_nav_z_nav_z_encode(phys(tx, o->nav_x[2], NAV_POS_MIN, NAV_POS_MAX));
    z.hp_index = (uint8_t)sat_u(tx, o->hp_index, HP_MAX);
    z.nav_status = (uint8_t)sat_u(tx, o->nav_status, NAV_STATUS_MAX);
    v.nav_vx = gnc_icd_gnc_tlm_nav_vel_nav_vx_encode(phys(tx, o->nav_x[3], NAV_VEL_MIN, NAV_VEL_MAX));
    v.nav_vy = gnc_icd_gnc_tlm_nav_vel_nav_vy_encode(phys(tx, o->nav_x[4], NAV_VEL_MIN, NAV_VEL_MAX));
    v.nav_vz = gnc_icd_gnc_tlm_nav_vel_nav_vz_encode(phys(tx, o->nav_x[5], NAV_VEL_MIN, NAV_VEL_MAX));
    sg.sig_pos = gnc_icd_gnc_tlm_nav_sig_sig_pos_encode(phys(tx, o->sig_pos_m, 0.0, SIG_POS_MAX));
    sg.sig_vel = gnc_icd_gnc_tlm_nav_sig_sig_vel_encode(phys(tx, o->sig_vel_mps, 0.0, SIG_VEL_MAX));
    finish(tx, 9U, GNC_ICD_GNC_TLM_NAV_XY_FRAME_ID, gnc_icd_gnc_tlm_nav_xy_pack(out[0].data, &xy, 8U), &out[0]);
    finish(tx, 10U, GNC_ICD_GNC_TLM_NAV_Z_FRAME_ID, gnc_icd_gnc_tlm_nav_z_pack(out[1].data, &z, 8U), &out[1]);
    finish(tx, 11U, GNC_ICD_GNC_TLM_NAV_VEL_FRAME_ID, gnc_icd_gnc_tlm_nav_vel_pack(out[2].data, &v, 8U), &out[2]);
    finish(tx, 12U, GNC_ICD_GNC_TLM_NAV_SIG_FRAME_ID, gnc_icd_gnc_tlm_nav_sig_pack(out[3].data, &sg, 8U), &out[3]);
}

static void encode_valve(gnc_tx_t *tx, const gnc_tx_outputs_t *o, gnc_frame_t *out)
{
    struct gnc_icd_gnc_valve_t m;
    memset(&m, 0, sizeof m);
    m.iso_mask = o->iso_mask;
    m.fdir_kind = (uint8_t)sat_u(tx, o->fdir_kind, TWO_BIT_MAX);
    m.fdir_thruster = (uint8_t)sat_u(tx, o->fdir_thruster, NIBBLE_MAX);
    m.detections = (uint8_t)sat_u(tx, o->fdir_detections, 63U);
    m.untimed = (uint8_t)sat_u(tx, o->untimed, 255U);
    m.stale_cycles = (uint8_t)sat_u(tx, o->stale_cycles, 255U);
    m.cam = (uint8_t)sat_u(tx, o->cam_count, NIBBLE_MAX);
    m.cam_proven = o->cam_proven ? 1U : 0U;
    m.safe_action = (uint8_t)sat_u(tx, o->safe_action, TWO_BIT_MAX);
    finish(tx, 13U, GNC_ICD_GNC_VALVE_FRAME_ID, gnc_icd_gnc_valve_pack(out->data, &m, 8U), out);
}

static void encode_status(gnc_tx_t *tx, const gnc_tx_outputs_t *o, gnc_frame_t *out)
{
    struct gnc_icd_gnc_status_t m;
    memset(&m, 0, sizeof m);
    const gnc_rx_rejects_t *r = &o->rejects;
    const uint32_t total = r->unknown_id + r->dlc + r->crc + r->counter + r->stale;
    m.cycle = o->cycle & CYCLE_MASK;
    m.mode = (uint8_t)sat_u(tx, o->mode, NIBBLE_MAX);
    m.solver = (uint8_t)sat_u(tx, o->solver, NIBBLE_MAX);
    m.reason = (uint8_t)sat_u(tx, o->reason, NIBBLE_MAX);
    m.sdre_iter = (uint8_t)sat_u(tx, o->sdre_iter, NIBBLE_MAX);
    m.rx_rejects = (uint8_t)sat_u(tx, total, STATUS_REJ_MAX);
    m.att_ref = (uint8_t)sat_u(tx, o->att_ref, TWO_BIT_MAX);
    m.tgt_att = (uint8_t)sat_u(tx, o->tgt_att, TWO_BIT_MAX);
    finish(tx, GNC_TX_STATUS_INDEX, GNC_ICD_GNC_STATUS_FRAME_ID, gnc_icd_gnc_status_pack(out->data, &m, 8U), out);
}

size_t gnc_tx_encode(gnc_tx_t *tx, const gnc_tx_outputs_t *o, gnc_frame_t *out, size_t cap)
{
    GNC_ASSERT((tx != NULL) && (o != NULL) && (out != NULL));
    if (cap < GNC_TX_FRAMES) {
        return 0U;
    }
    memset(out, 0, GNC_TX_FRAMES * sizeof out[0]);
    encode_thrusters(tx, o->on_ticks, &out[0]);
    encode_wrench(tx, o->torque_nm, o->force_n, &out[4]);
    encode_att_err(tx, o->q_e, &out[6]);
    encode_rx(tx, &o->rejects, &out[7]);
    encode_timing(tx, o->cycle_time_s, o->deadline_misses, &out[8]);
    encode_nav(tx, o, &out[9]);
    encode_valve(tx, o, &out[13]);
    encode_status(tx, o, &out[GNC_TX_STATUS_INDEX]);  // last: in lockstep it tells the ground the cycle is complete
    return GNC_TX_FRAMES;
}
