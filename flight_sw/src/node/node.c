// The frame-level GNC node (see gnc/node.h).
#include "gnc/node.h"

#include <math.h>
#include <string.h>

#include "gnc/gnc_assert.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"

static const double CHASER_INERTIA_KGM2[3] = {1100.0, 600.0, 600.0};  // seed notes G8
static const double CHASER_TORQUE_MAX_NM[3] = {60.0, 30.0, 30.0};    // G9 layout: 4 x 15, 2 x 15 N.m couples
static const double PWM_PERIOD_S = 0.5;
static const double MIN_ON_TIME_S = 0.005;

size_t gnc_node_sizeof(void)
{
    return sizeof(gnc_node_t);
}

void gnc_node_default_config(gnc_node_config_t *cfg)
{
    GNC_ASSERT(cfg != NULL);
    memset(cfg, 0, sizeof *cfg);
    gnc_attitude_default_config(&cfg->attitude, CHASER_INERTIA_KGM2, CHASER_TORQUE_MAX_NM, PWM_PERIOD_S);
    cfg->alloc.pwm_period_s = PWM_PERIOD_S;
    cfg->alloc.min_on_s = MIN_ON_TIME_S;
}

bool gnc_node_config_ok(const gnc_node_config_t *cfg)
{
    return (cfg != NULL) && gnc_attitude_config_ok(&cfg->attitude) &&
           gnc_alloc_check(gnc_alloc_flight_table(), &cfg->alloc) && (cfg->attitude.dt_s == cfg->alloc.pwm_period_s);
}

bool gnc_node_init(gnc_node_t *node, const gnc_node_config_t *cfg)
{
    GNC_ASSERT(node != NULL);
    memset(node, 0, sizeof *node);  // no uninitialised byte can leak into an output
    bool ok = true;
    if (cfg == NULL) {
        gnc_node_default_config(&node->cfg);
    } else if (gnc_node_config_ok(cfg)) {
        node->cfg = *cfg;
    } else {
        gnc_node_default_config(&node->cfg);
        node->counters.config_rejected = 1U;
        ok = false;
    }
    node->table = gnc_alloc_flight_table();
    gnc_rx_reset(&node->rx);
    gnc_tx_reset(&node->tx);
    gnc_attitude_reset(&node->attitude);
    node->mode = GNC_MODE_ATTITUDE;
    return ok;
}

gnc_rx_result_t gnc_node_receive(gnc_node_t *node, const gnc_frame_t *frame)
{
    GNC_ASSERT((node != NULL) && (frame != NULL));
    return gnc_rx_frame(&node->rx, frame);
}

void gnc_node_set_timing(gnc_node_t *node, double prev_cycle_time_s, uint32_t deadline_misses)
{
    GNC_ASSERT(node != NULL);
    node->platform_cycle_time_s = prev_cycle_time_s;
    node->platform_deadline_misses = deadline_misses;
}

// ATTITUDE mode: point the camera at the target, no translation command.
static void step_attitude(gnc_node_t *node, const gnc_meas_t *m, double wrench[GNC_ALLOC_DOF])
{
    gnc_attitude_input_t in;
    memset(&in, 0, sizeof in);
    gnc_v3_copy(m->pos_m, in.rho_m);
    gnc_v3_copy(m->vel_mps, in.rho_dot_mps);
    gnc_q_copy(m->q_c_l, in.q_c_l);
    gnc_v3_copy(m->w_c_i, in.w_c_i);
    // w_l/i stays 0: the LVLH rate (up to ~5e-4 rad/s near perilune) needs the navigation filter.
    in.rho_valid = m->pos_valid;
    in.rho_dot_valid = m->vel_valid;
    in.att_valid = m->att_valid;
    in.rate_valid = m->rate_valid;
    gnc_attitude_output_t att;
    gnc_attitude_update(&node->cfg.attitude, &node->attitude, &in, &att);
    if (att.status == GNC_ATT_NO_ATTITUDE) {
        node->counters.attitude_invalid++;
    }
    gnc_q_copy(att.q_e, node->out.q_e);
    for (unsigned i = 0U; i < 3U; i++) {
        wrench[i] = 0.0;
        wrench[3U + i] = att.torque_nm[i];
    }
}

// The GNC of one cycle: measurements in, body wrench out. Later modes plug in here.
static void step_gnc(gnc_node_t *node, const gnc_meas_t *m, double wrench[GNC_ALLOC_DOF])
{
    switch (node->mode) {
    case GNC_MODE_ATTITUDE:
    default:
        step_attitude(node, m, wrench);
        break;
    }
}

static void count_ticks(gnc_node_t *node, uint32_t ticks)
{
    if (ticks == 0U) {
        node->counters.missing_ticks++;
    } else {
        node->counters.extra_ticks += ticks - 1U;
    }
}

size_t gnc_node_cycle(gnc_node_t *node, gnc_frame_t *out, size_t cap)
{
    GNC_ASSERT((node != NULL) && (out != NULL));
    if (cap < GNC_NODE_MAX_TX) {
        return 0U;
    }
    gnc_meas_t m;
    gnc_rx_snapshot(&node->rx, &m);
    count_ticks(node, m.ticks);
    double wrench[GNC_ALLOC_DOF];
    memset(&node->out, 0, sizeof node->out);
    step_gnc(node, &m, wrench);
    gnc_alloc_output_t alloc;
    (void)gnc_alloc_run(node->table, &node->cfg.alloc, wrench, &alloc);  // wrench is finite by construction
    gnc_tx_outputs_t *o = &node->out;
    o->cycle = m.tick_cycle;
    o->mode = (uint8_t)node->mode;
    o->solver = 0U;  // NOT_RUN: no Riccati solve in ATTITUDE mode
    o->reason = 0U;
    o->sdre_iter = 0U;
    for (unsigned i = 0U; i < 3U; i++) {
        o->force_n[i] = wrench[i];
        o->torque_nm[i] = wrench[3U + i];
    }
    memcpy(o->on_ticks, alloc.on_ticks, sizeof o->on_ticks);
    o->rejects = node->rx.rejects;
    o->cycle_time_s = node->platform_cycle_time_s;
    o->deadline_misses = node->platform_deadline_misses;
    const size_t n = gnc_tx_encode(&node->tx, o, out, cap);
    node->counters.cycles++;
    return n;
}

void gnc_node_get_counters(const gnc_node_t *node, gnc_node_counters_t *out)
{
    GNC_ASSERT((node != NULL) && (out != NULL));
    *out = node->counters;
    out->rx_frames = node->rx.frames;
    out->rx_accepted = node->rx.accepted;
    out->rx_ignored = node->rx.ignored;
    out->rx_bad_value = node->rx.bad_value;
    out->rej_unknown_id = node->rx.rejects.unknown_id;
    out->rej_dlc = node->rx.rejects.dlc;
    out->rej_crc = node->rx.rejects.crc;
    out->rej_counter = node->rx.rejects.counter;
    out->rej_stale = node->rx.rejects.stale;
    out->tx_frames = node->tx.frames;
    out->tx_nan = node->tx.nan;
    out->tx_saturated = node->tx.saturated;
    out->tx_pack_errors = node->tx.pack_errors;
}

const gnc_tx_outputs_t *gnc_node_outputs(const gnc_node_t *node)
{
    GNC_ASSERT(node != NULL);
    return &node->out;
}
