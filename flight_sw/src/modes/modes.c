// GNC mode manager (see gnc/modes.h for the transition table).
#include "gnc/modes.h"

#include <math.h>
#include <string.h>

#include "gnc/gnc_assert.h"
#include "vehicle_params.h"

gnc_modes_config_t gnc_modes_config_default(void)
{
    gnc_modes_config_t c;
    (void)memset(&c, 0, sizeof(c));
    c.sensor_loss_s = 5.0;  // after the filter's own 10 s to STALE: SAFE 15 s after the last fused position
    c.bad_input_cycles = 6U;
    c.cone_cycles = 4U;
    // target half-length + chaser radius + 1 m (5 m)
    c.keepout_m = (0.5 * GNC_VEHICLE_TARGET_LENGTH_M) + GNC_VEHICLE_CHASER_RADIUS_M + 1.0;
    c.retreat_margin_m = 1.0;
    c.retreat_max_range_m = 2500.0;
    c.auto_sequence = true;
    return c;
}

bool gnc_modes_config_ok(const gnc_modes_config_t *cfg)
{
    return (cfg != NULL) && (cfg->sensor_loss_s > 0.0) && isfinite(cfg->sensor_loss_s) &&
           (cfg->bad_input_cycles > 0U) && (cfg->cone_cycles > 0U) && (cfg->keepout_m >= 0.0) &&
           (cfg->retreat_margin_m >= 0.0) && isfinite(cfg->retreat_max_range_m) &&
           (cfg->retreat_max_range_m > cfg->keepout_m + cfg->retreat_margin_m);
}

void gnc_modes_reset(gnc_modes_state_t *st)
{
    GNC_ASSERT(st != NULL);
    (void)memset(st, 0, sizeof(*st));
    st->mode = GNC_MODE_INIT;
    st->reason = GNC_REASON_NONE;
    st->nav_bad_since_s = NAN;
}

bool gnc_modes_set_start(gnc_modes_state_t *st, gnc_mode_t start)
{
    GNC_ASSERT(st != NULL);
    if ((st->mode != GNC_MODE_INIT) || ((start != GNC_MODE_INIT) && (start != GNC_MODE_FINAL))) {
        return false;
    }
    st->start_final = (start == GNC_MODE_FINAL);
    return true;
}

gnc_modes_counters_t gnc_modes_counters(const gnc_modes_state_t *st)
{
    GNC_ASSERT(st != NULL);
    return st->counters;
}

gnc_safe_action_t gnc_modes_safe_action(const gnc_modes_config_t *cfg, bool nav_usable, const double rho_m[3])
{
    GNC_ASSERT((cfg != NULL) && (rho_m != NULL));
    const double r = sqrt(rho_m[0] * rho_m[0] + rho_m[1] * rho_m[1] + rho_m[2] * rho_m[2]);
    const bool retreat = nav_usable && isfinite(r) && (rho_m[0] <= 0.0) &&
                         (r >= cfg->keepout_m + cfg->retreat_margin_m) && (r <= cfg->retreat_max_range_m);
    return retreat ? GNC_SAFE_RETREAT : GNC_SAFE_STOP;
}

// The SAFE action of the header: a CAM needs a known attitude (to point the burn) and an estimate.
static gnc_safe_action_t safe_choice(const gnc_modes_input_t *in)
{
    return (in->att_usable && in->have_estimate) ? GNC_SAFE_CAM : GNC_SAFE_STOP;
}

static bool is_active(gnc_mode_t m)
{
    return (m == GNC_MODE_HOLD) || (m == GNC_MODE_TRANSFER) || (m == GNC_MODE_GLIDESLOPE) || (m == GNC_MODE_FINAL);
}

// Time since a health flag went bad (0 while good), tracked with the tick time.
static double bad_for(double *since, bool good, double t)
{
    if (good) {
        *since = NAN;
        return 0.0;
    }
    if (isnan(*since)) {
        *since = t;
    }
    return t - *since;
}

// The command to act on this cycle (repeats ignored); GNC_CMD_NONE if none.
static uint8_t take_command(gnc_modes_state_t *st, const gnc_modes_input_t *in)
{
    if (!in->command_fresh || (in->command == (uint8_t)GNC_CMD_NONE)) {
        return (uint8_t)GNC_CMD_NONE;
    }
    if (st->have_seq && (in->command_seq == st->last_seq)) {
        st->counters.commands_repeated++;
        return (uint8_t)GNC_CMD_NONE;
    }
    st->have_seq = true;
    st->last_seq = in->command_seq;
    return in->command;
}

// A fault that sends an active mode to SAFE, or GNC_REASON_NONE.
static gnc_reason_t fault_reason(const gnc_modes_config_t *cfg, const gnc_modes_state_t *st,
                                 const gnc_modes_input_t *in, double nav_bad_s)
{
    // A stale attitude or rate leaves nothing to form a torque or a force with: SAFE at once.
    if ((nav_bad_s > cfg->sensor_loss_s) || !in->att_usable) {
        return GNC_REASON_SENSOR_LOSS;
    }
    if (st->bad_streak >= cfg->bad_input_cycles) {
        return GNC_REASON_BAD_INPUT;
    }
    if ((st->mode == GNC_MODE_FINAL) && in->sdre_fault) {
        return GNC_REASON_SOLVER;
    }
    if (((st->mode == GNC_MODE_FINAL) || (st->mode == GNC_MODE_GLIDESLOPE)) && (st->cone_streak >= cfg->cone_cycles)) {
        return GNC_REASON_CONE;
    }
    return GNC_REASON_NONE;
}

typedef struct {
    gnc_mode_t mode;
    gnc_hold_kind_t hold;
    bool rejected;
} decision_t;

static decision_t in_hold(const gnc_modes_config_t *cfg, gnc_modes_state_t *st, const gnc_modes_input_t *in,
                          uint8_t cmd)
{
    decision_t d = {GNC_MODE_HOLD, st->hold_kind, false};
    const bool go = (cmd == (uint8_t)GNC_CMD_GO) ||
                    ((cmd == (uint8_t)GNC_CMD_NONE) && cfg->auto_sequence && !st->ground_hold && in->departure_due);
    if (cmd == (uint8_t)GNC_CMD_HOLD) {
        st->ground_hold = true;  // already holding: it only inhibits the automatic departure
        return d;
    }
    if (!go) {
        return d;
    }
    if (in->off_hp_hold) {
        d.hold = GNC_HOLD_RESUME;
    } else if (in->at_hp_arrived && in->nav_ready && (in->hp_index <= 2U)) {
        d.mode = GNC_MODE_TRANSFER;
    } else if (in->at_hp_arrived && in->nav_ready && (in->hp_index == 3U)) {
        d.mode = GNC_MODE_GLIDESLOPE;
    } else {
        d.rejected = (cmd == (uint8_t)GNC_CMD_GO);  // not arrived or nav not ready: the automatic request waits
    }
    if (!d.rejected && (cmd == (uint8_t)GNC_CMD_GO)) {
        st->ground_hold = false;
    }
    return d;
}

// Transitions other than the SAFE faults and ABORT.
static decision_t nominal(const gnc_modes_config_t *cfg, gnc_modes_state_t *st, const gnc_modes_input_t *in,
                          uint8_t cmd)
{
    decision_t d = {st->mode, st->hold_kind, false};
    const bool moving = (st->mode == GNC_MODE_TRANSFER) || (st->mode == GNC_MODE_GLIDESLOPE) ||
                        (st->mode == GNC_MODE_FINAL);
    if (moving && (cmd == (uint8_t)GNC_CMD_HOLD)) {
        st->ground_hold = true;
        d.mode = GNC_MODE_HOLD;
        d.hold = GNC_HOLD_IN_PLACE;
        return d;
    }
    switch (st->mode) {
    case GNC_MODE_INIT:
        d.rejected = (cmd != (uint8_t)GNC_CMD_NONE);
        if (in->nav_usable && in->att_usable) {
            d.mode = st->start_final ? GNC_MODE_FINAL : GNC_MODE_HOLD;  // start mode (gnc_modes_set_start)
            d.hold = GNC_HOLD_AT_HP;
        }
        break;
    case GNC_MODE_HOLD:
        d = in_hold(cfg, st, in, cmd);
        break;
    case GNC_MODE_TRANSFER:
        d.rejected = (cmd != (uint8_t)GNC_CMD_NONE);
        if (in->leg_complete) {
            d.mode = GNC_MODE_HOLD;
            d.hold = GNC_HOLD_AT_HP;
        }
        break;
    case GNC_MODE_GLIDESLOPE:
        d.rejected = (cmd != (uint8_t)GNC_CMD_NONE);
        d.mode = in->plan_complete ? GNC_MODE_FINAL : d.mode;
        break;
    case GNC_MODE_FINAL:
        d.rejected = (cmd != (uint8_t)GNC_CMD_NONE);
        d.mode = in->berthed ? GNC_MODE_BERTHED : d.mode;
        break;
    case GNC_MODE_SAFE:
        if ((cmd == (uint8_t)GNC_CMD_HOLD) && in->nav_usable && in->att_usable) {
            st->ground_hold = true;
            d.mode = GNC_MODE_HOLD;
            d.hold = GNC_HOLD_IN_PLACE;
        } else {
            // ABORT while already safe changes nothing and is not an error
            d.rejected = (cmd != (uint8_t)GNC_CMD_NONE) && (cmd != (uint8_t)GNC_CMD_ABORT);
        }
        break;
    case GNC_MODE_BERTHED:
    case GNC_MODE_ATTITUDE:
    default:
        d.rejected = (cmd != (uint8_t)GNC_CMD_NONE);
        break;
    }
    return d;
}

static void enter(gnc_modes_state_t *st, gnc_mode_t m, gnc_modes_output_t *out)
{
    if (m != st->mode) {
        st->mode = m;
        st->counters.transitions++;
        out->entered = true;
    }
}

void gnc_modes_update(const gnc_modes_config_t *cfg, gnc_modes_state_t *st, const gnc_modes_input_t *in,
                      gnc_modes_output_t *out)
{
    GNC_ASSERT((cfg != NULL) && (st != NULL) && (in != NULL) && (out != NULL));
    GNC_ASSERT(gnc_modes_config_ok(cfg));
    (void)memset(out, 0, sizeof(*out));
    const uint8_t cmd = take_command(st, in);
    const double t = isfinite(in->t_s) ? in->t_s : 0.0;
    const double nav_bad_s = bad_for(&st->nav_bad_since_s, in->nav_usable, t);
    st->cone_streak = in->cone_violated ? (st->cone_streak + 1U) : 0U;
    const bool unknown_cmd = cmd > (uint8_t)GNC_CMD_ABORT;
    gnc_reason_t reason = GNC_REASON_NONE;
    decision_t d = {st->mode, st->hold_kind, unknown_cmd};
    if ((cmd == (uint8_t)GNC_CMD_ABORT) && (st->mode != GNC_MODE_SAFE)) {
        reason = GNC_REASON_GROUND_ABORT;
    } else if (!unknown_cmd) {
        d = nominal(cfg, st, in, cmd);
    } else {
        // unknown command code: rejected below
    }
    // Bad input (including a rejected command) counted before the fault check of this cycle.
    st->bad_streak = (in->bad_input || d.rejected) ? (st->bad_streak + 1U) : 0U;
    if ((reason == GNC_REASON_NONE) && is_active(st->mode)) {
        reason = fault_reason(cfg, st, in, nav_bad_s);
    }
    if (reason != GNC_REASON_NONE) {
        st->reason = reason;
        st->counters.safe_entries[reason]++;
        st->safe_action = safe_choice(in);
        st->counters.cam_entries += (st->safe_action == GNC_SAFE_CAM) ? 1U : 0U;
        st->counters.safe_stops += (st->safe_action == GNC_SAFE_STOP) ? 1U : 0U;
        enter(st, GNC_MODE_SAFE, out);
    } else {
        enter(st, d.mode, out);
        // A new kind of hold in HOLD (IN_PLACE -> RESUME on GO) is a new start for the guidance.
        out->action_changed = !out->entered && (st->mode == GNC_MODE_HOLD) && (d.hold != st->hold_kind);
        st->hold_kind = d.hold;
        if ((st->mode == GNC_MODE_SAFE) && !out->entered && (st->safe_action == GNC_SAFE_STOP) &&
            (safe_choice(in) == GNC_SAFE_CAM)) {
            st->safe_action = GNC_SAFE_CAM;  // the attitude (or an estimate) is back: do the CAM now
            st->counters.cam_entries++;
            out->action_changed = true;
        }
        if (out->entered && (d.mode == GNC_MODE_HOLD)) {
            st->bad_streak = 0U;
        }
    }
    if (d.rejected) {
        st->counters.commands_rejected++;
    } else if (cmd != (uint8_t)GNC_CMD_NONE) {
        st->counters.commands_accepted++;
    } else {
        // no command this cycle
    }
    out->mode = st->mode;
    out->reason = st->reason;
    out->hold_kind = st->hold_kind;
    out->safe_action = st->safe_action;
    out->command_rejected = d.rejected;
}
