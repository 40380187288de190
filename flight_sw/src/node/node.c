// The frame-level GNC node (see gnc/node.h).
#include "gnc/node.h"

#include <math.h>
#include <string.h>

#include "gnc/arena.h"
#include "gnc/gnc_assert.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"
#include "vehicle_params.h"

#ifndef GNC_NODE_ARENA_BYTES
#define GNC_NODE_ARENA_BYTES (128U * 1024U)  ///< Two live nodes (42.5 kB each, 54 kB peak at init) + fallback margin.
#endif

static const double PWM_PERIOD_S = 0.5;
static const uint32_t NODE_MAGIC = 0x4E4F4445U;  // "NODE"
static const uint32_t SDRE_ITER_MAX = 15U;       // GNC_STATUS.sdre_iter is 4 bits (ICD: saturates)

// The process's SuiteSparse arena when nobody installed one before (static: no heap).
static unsigned char node_arena_buf[GNC_NODE_ARENA_BYTES];
static arena_t node_arena;

size_t gnc_node_sizeof(void)
{
    return sizeof(gnc_node_t);
}

void gnc_node_default_config(gnc_node_config_t *cfg)
{
    GNC_ASSERT(cfg != NULL);
    memset(cfg, 0, sizeof *cfg);
    gnc_mission_config_default(&cfg->mission);
    cfg->alloc.pwm_period_s = PWM_PERIOD_S;
    // The valves' minimum on-time (the vehicle file). Shorter commands would be dropped by the valve
    // drive itself, so the allocation must never plan them (its carry defers them instead).
    cfg->alloc.min_on_s = gnc_alloc_valve(cfg->mission.thrusters)->min_on_s;
    cfg->fdir = gnc_fdir_config_default();
    // One source per fact: the FDIR's rigid body is the mission's.
    memcpy(cfg->fdir.inertia_kgm2, cfg->mission.sdre.inertia_kgm2, sizeof cfg->fdir.inertia_kgm2);
    cfg->fdir.mass_kg = cfg->mission.mass_kg;
}

bool gnc_node_period_ok(double period_s)
{
    return (isfinite(period_s) != 0) && (period_s >= GNC_NODE_PERIOD_MIN_S) && (period_s <= GNC_NODE_PERIOD_MAX_S);
}

size_t gnc_node_config_sizeof(void)
{
    return sizeof(gnc_node_config_t);
}

bool gnc_node_default_config_period(gnc_node_config_t *cfg, double period_s)
{
    GNC_ASSERT(cfg != NULL);
    gnc_node_default_config(cfg);
    if (!gnc_node_period_ok(period_s)) {
        return false;  // cfg keeps the default period: never a half-set configuration
    }
    cfg->alloc.pwm_period_s = period_s;
    gnc_mission_config_set_period(&cfg->mission, period_s);  // the mission owns its period-dependent fields
    return gnc_node_config_ok(cfg);
}

bool gnc_node_config_set_thrusters(gnc_node_config_t *cfg, uint32_t model)
{
    GNC_ASSERT(cfg != NULL);
    if (!gnc_mission_config_set_thrusters(&cfg->mission, model)) {
        return false;
    }
    cfg->alloc.min_on_s = gnc_alloc_valve(model)->min_on_s;
    return true;
}

bool gnc_node_config_ok(const gnc_node_config_t *cfg)
{
    // The allocation never plans a pulse the configured valves would drop (mission_config_ok has
    // checked the model before it is looked up).
    return (cfg != NULL) && gnc_mission_config_ok(&cfg->mission) && gnc_fdir_config_ok(&cfg->fdir) &&
           gnc_alloc_check(gnc_alloc_flight_table(), &cfg->alloc) &&
           (cfg->alloc.min_on_s >= gnc_alloc_valve(cfg->mission.thrusters)->min_on_s) &&
           (cfg->mission.att.dt_s == cfg->alloc.pwm_period_s) && (cfg->mission.guid.dt_s == cfg->alloc.pwm_period_s);
}

// The installed arena, installing node.c's own if none is (first init of the process).
static bool arena_ready(void)
{
    if (gnc_arena_installed() != NULL) {
        return true;  // ours from an earlier init, or the caller's (the unit tests share one)
    }
    return gnc_arena_init(&node_arena, node_arena_buf, sizeof node_arena_buf) &&
           (gnc_arena_install(&node_arena) == GNC_ARENA_INSTALL_OK);
}

bool gnc_node_init(gnc_node_t *node, const gnc_node_config_t *cfg)
{
    GNC_ASSERT(node != NULL);
    // A node initialised before keeps its mission state through the clear: gnc_mission_reset then
    // returns the old solver's KLU objects to the arena. Anything else is cleared completely (no
    // uninitialised byte can leak into an output, and garbage is never taken for a solver).
    const bool was_initialised = (node->magic == NODE_MAGIC) && (node->self == (const void *)node);
    memset(node, 0, was_initialised ? offsetof(gnc_node_t, mission) : sizeof *node);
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
    // The configured valves' efficiency model: the force the navigation is told was applied and what
    // the FDIR expects of each pulse.
    node->geom = gnc_alloc_geometry(node->cfg.mission.thrusters);
    gnc_fdir_reset(&node->fdir, node->geom);
    gnc_rx_reset(&node->rx);
    gnc_tx_reset(&node->tx);
    node->mission_ok = arena_ready() && (gnc_mission_reset(&node->cfg.mission, &node->mission) == GNC_MISSION_RESET_OK);
    node->magic = NODE_MAGIC;
    node->self = node;
    return ok && node->mission_ok;
}

bool gnc_node_set_start_mode(gnc_node_t *node, uint8_t mode)
{
    GNC_ASSERT(node != NULL);
    if (!node->mission_ok || (node->counters.cycles != 0U)) {
        return false;
    }
    return gnc_mission_set_start_mode(&node->mission, mode);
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

// The node's own time: the latest tick's time plus the periods this node has run since that tick
// (0 in lockstep, where every cycle has its tick). In real time without ticks it keeps advancing,
// so every age the mission measures (attitude, rate, ephemeris, estimate) keeps growing.
static double own_time_s(const gnc_node_t *node, const gnc_meas_t *m)
{
    return m->tick_time_s + ((double)node->untimed_periods * node->cfg.alloc.pwm_period_s);
}

// The receiver's snapshot as the mission's input (same units and frames; validity includes freshness).
static void mission_input(const gnc_meas_t *m, double t_s, gnc_mission_input_t *in)
{
    memset(in, 0, sizeof *in);
    in->t_s = t_s;
    gnc_v3_copy(m->pos_m, in->rel.rho_m);
    gnc_v3_copy(m->vel_mps, in->rel.rho_dot_mps);
    in->rel.suite = m->suite;
    in->rel.pos_valid = m->pos_valid;
    in->rel.pos_fresh = m->pos_fresh;
    in->rel.vel_valid = m->vel_valid;
    in->rel.vel_fresh = m->vel_fresh;
    gnc_v3_copy(m->dcam_pos_m, in->rel.dcam_rho_m);
    in->rel.dcam_valid = m->dcam_pos_valid;
    in->rel.dcam_fresh = m->dcam_pos_fresh;
    gnc_q_copy(m->q_c_l, in->q_c_l);
    in->att_valid = m->att_valid;
    in->att_fresh = m->att_fresh;
    gnc_v3_copy(m->w_c_i, in->w_c_i_radps);
    in->rate_valid = m->rate_valid;
    in->rate_fresh = m->rate_fresh;
    gnc_q_copy(m->q_c_t, in->q_c_t);
    in->tgt_att_valid = m->tgt_att_valid;
    in->tgt_att_fresh = m->tgt_att_fresh;
    gnc_q_copy(m->dcam_q_c_t, in->q_c_t_dcam);
    in->dcam_att_valid = m->dcam_att_valid;
    in->dcam_att_fresh = m->dcam_att_fresh;
    in->contact = m->contact;
    in->contact_fresh = m->contact_fresh;
    in->ephem = m->ephem;
    in->ephem_fresh = m->ephem_fresh;
    in->command = m->command;
    in->command_seq = m->command_seq;
    in->command_fresh = m->command_new;
}

// One GNC cycle: the mission, or (its reset failed at init) nothing at all, reported as SAFE.
static void step_gnc(gnc_node_t *node, const gnc_meas_t *m, gnc_mission_output_t *mo)
{
    if (node->mission_ok) {
        gnc_mission_input_t in;
        mission_input(m, own_time_s(node, m), &in);
        // The force the previous cycle's on-times really make (zero before the first cycle).
        gnc_v3_copy(node->realised_force_n, in.applied_force_body_n);
        in.applied_force_valid = node->counters.cycles != 0U;
        gnc_mission_update(&node->cfg.mission, &node->mission, &in, mo);
        node->counters.attitude_invalid += mo->thrust_inhibited ? 1U : 0U;
    } else {
        memset(mo, 0, sizeof *mo);
        gnc_q_identity(mo->q_e);
        mo->mode = (uint8_t)GNC_MODE_SAFE;
        mo->reason = (uint8_t)GNC_REASON_SOLVER;
        node->counters.mission_unavailable++;
    }
}

static void count_ticks(gnc_node_t *node, uint32_t ticks)
{
    if (ticks == 0U) {
        node->counters.missing_ticks++;
        node->untimed_periods += (node->untimed_periods < UINT32_MAX) ? 1U : 0U;
    } else {
        node->counters.extra_ticks += ticks - 1U;
        node->untimed_periods = 0U;
    }
    if (node->untimed_periods > node->counters.untimed_max) {
        node->counters.untimed_max = node->untimed_periods;
    }
}

// Thruster FDIR on the period just ended (node->out still holds its on-times); a new isolation
// switches the allocation table and restarts the sub-minimum carry.
static void step_fdir(gnc_node_t *node, const gnc_meas_t *m)
{
    gnc_fdir_input_t fi;
    memset(&fi, 0, sizeof fi);
    gnc_v3_copy(m->w_c_i, fi.w_c_i_radps);
    fi.rate_valid = m->rate_valid && (m->ticks > 0U);  // a sample per period: not on an untimed one
    gnc_q_copy(m->q_c_l, fi.q_c_l);
    gnc_v3_copy(m->vel_mps, fi.v_mps);
    fi.vel_valid = m->vel_valid && (m->ticks > 0U);
    memcpy(fi.on_ticks, node->out.on_ticks, sizeof fi.on_ticks);
    fi.period_s = node->cfg.alloc.pwm_period_s;
    gnc_fdir_output_t fo;
    gnc_fdir_update(&node->cfg.fdir, &node->fdir, &fi, &fo);
    if (fo.changed) {
        const gnc_alloc_table_t *t = gnc_fdir_table(fo.iso_mask);
        node->table = (t != NULL) ? t : node->table;
        gnc_alloc_carry_reset(&node->carry);
    }
}

// Mission outputs -> the telemetry fields of this cycle.
static void fill_outputs(gnc_tx_outputs_t *o, const gnc_mission_output_t *mo)
{
    o->mode = mo->mode;
    o->solver = mo->solver;
    o->reason = mo->reason;
    o->sdre_iter = (uint8_t)((mo->sdre_iter > SDRE_ITER_MAX) ? SDRE_ITER_MAX : mo->sdre_iter);
    gnc_v3_copy(mo->force_body_n, o->force_n);
    gnc_v3_copy(mo->torque_body_nm, o->torque_nm);
    gnc_q_copy(mo->q_e, o->q_e);
    memcpy(o->nav_x, mo->nav_x, sizeof o->nav_x);
    const double *p = mo->nav_p_diag;
    o->sig_pos_m = sqrt(fmax(0.0, p[0] + p[1] + p[2]));
    o->sig_vel_mps = sqrt(fmax(0.0, p[3] + p[4] + p[5]));
    o->hp_index = mo->hp_index;
    o->nav_status = mo->nav_status;
    o->att_ref = mo->att_ref;
    o->tgt_att = mo->tgt_att_status;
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
    step_fdir(node, &m);
    gnc_mission_output_t *mo = &node->mission_out;
    step_gnc(node, &m, mo);
    gnc_tx_outputs_t *o = &node->out;
    memset(o, 0, sizeof *o);
    fill_outputs(o, mo);
    // The mission limits and zeroes non-finite values, so the wrench is finite by construction.
    const double wrench[GNC_ALLOC_DOF] = {o->force_n[0],   o->force_n[1],   o->force_n[2],
                                          o->torque_nm[0], o->torque_nm[1], o->torque_nm[2]};
    gnc_alloc_output_t alloc;
    (void)gnc_alloc_run_carry(node->table, &node->cfg.alloc, wrench, &node->carry, &alloc);
    memcpy(o->on_ticks, alloc.on_ticks, sizeof o->on_ticks);
    // The navigation must propagate with what the thrusters will do, not with what was asked: the
    // next cycle's mission input.
    gnc_alloc_realised(node->geom, alloc.on_ticks, node->cfg.alloc.pwm_period_s,
                       node->realised_force_n, node->realised_torque_nm);
    o->iso_mask = node->fdir.iso_mask;
    o->fdir_kind = node->fdir.last_kind;
    o->fdir_thruster = node->fdir.last_thruster;
    o->fdir_detections = node->fdir.counters.detections;
    o->untimed = node->untimed_periods;
    o->stale_cycles = node->counters.attitude_invalid;
    o->cam_count = node->mission_ok ? node->mission.counters.cam_planned : 0U;
    o->cam_proven = node->mission_ok && node->mission.cam.proven;
    o->safe_action = node->mission_ok ? (uint8_t)node->mission.modes.safe_action : (uint8_t)GNC_SAFE_STOP;
    o->cycle = m.tick_cycle;
    o->rejects = node->rx.rejects;
    o->cycle_time_s = node->platform_cycle_time_s;
    o->deadline_misses = node->platform_deadline_misses;
    const size_t n = gnc_tx_encode(&node->tx, o, out, cap);
    node->counters.cycles++;
    return n;
}

uint32_t gnc_node_thrusters(const gnc_node_t *node)
{
    GNC_ASSERT(node != NULL);
    return node->cfg.mission.thrusters;
}

const gnc_alloc_config_t *gnc_node_alloc_config(const gnc_node_t *node)
{
    GNC_ASSERT(node != NULL);
    return &node->cfg.alloc;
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
    out->rej_counter_repeated = node->rx.counter_repeated;
    out->rej_counter_sequence = node->rx.counter_wrong_sequence;
    out->rx_lost_total = node->rx.lost_total;
    memcpy(out->rx_lost, node->rx.lost, sizeof out->rx_lost);
    out->tx_frames = node->tx.frames;
    out->tx_nan = node->tx.nan;
    out->tx_saturated = node->tx.saturated;
    out->tx_pack_errors = node->tx.pack_errors;
    out->eph_sets = node->rx.eph_sets;
    out->eph_partial_dropped = node->rx.eph_partial_dropped;
    out->eph_repeats = node->rx.eph_repeats;
    out->commands = node->rx.commands;
    out->fdir_detections = node->fdir.counters.detections;
    out->fdir_swaps = node->fdir.counters.swaps;
    out->iso_mask = node->fdir.iso_mask;
}

size_t gnc_node_fdir_margins(const gnc_node_t *node, double *out, size_t cap)
{
    GNC_ASSERT((node != NULL) && (out != NULL));
    if (cap < 5U) {
        return 0U;
    }
    const gnc_fdir_counters_t *c = &node->fdir.counters;
    out[0] = c->max_stat;
    out[1] = c->max_cusum;
    out[2] = c->max_window;
    out[3] = (c->chi2_axes > 0U) ? (c->chi2_sum / (double)c->chi2_axes) : 0.0;
    out[4] = (double)c->cycles_tested;
    return 5U;
}

const gnc_tx_outputs_t *gnc_node_outputs(const gnc_node_t *node)
{
    GNC_ASSERT(node != NULL);
    return &node->out;
}

const gnc_mission_output_t *gnc_node_mission_outputs(const gnc_node_t *node)
{
    GNC_ASSERT(node != NULL);
    return &node->mission_out;
}
