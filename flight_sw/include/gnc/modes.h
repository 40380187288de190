/// @file modes.h
/// GNC mode manager: the state machine of the rendezvous (docs/gnc.md draws it).
///
/// Modes, reasons and ground commands carry the ICD's values (icd/gnc_icd.dbc: GNC_STATUS.mode,
/// GNC_STATUS.reason, GND_CMD.command); io/icd_checks.c fails the build if a value or the number of
/// values differs from the generated codec's. The manager is pure logic: it sees this cycle's ground
/// command and the health and progress flags the other modules raised, and decides the mode. It
/// never computes a command itself.
///
/// Transitions (first matching rule wins; "active" = HOLD, TRANSFER, GLIDESLOPE, FINAL):
///   any but SAFE:   ABORT                                -> SAFE (GROUND_ABORT)
///   active:         estimate lost > sensor_loss_s         -> SAFE (SENSOR_LOSS)
///                   attitude or rate lost (att_usable false: not received within the mission's
///                   att_loss_s) -> SAFE (SENSOR_LOSS) at once, action STOP: without a known attitude no
///                   torque or thrust can be formed (docs/fdir.md; the mission already coasts beyond att_hold_s)
///                   bad input in bad_input_cycles cycles in a row -> SAFE (BAD_INPUT)
///   FINAL:          SDRE fault (no usable gain)           -> SAFE (SOLVER)
///   GLIDESLOPE, FINAL: cone violated cone_cycles in a row -> SAFE (CONE)
///   INIT:           estimate available                    -> HOLD (at the nearest hold point)
///   HOLD:           GO, or the planned departure time with auto_sequence (not after a ground HOLD):
///                   at a hold point, arrived, nav ready, HP0..HP2 -> TRANSFER
///                   at a hold point, arrived, nav ready, HP3      -> GLIDESLOPE
///                   holding off a hold point              -> HOLD (resume: go to the next hold point)
///                   not yet arrived or nav not ready      -> rejected command (bad input)
///   TRANSFER:       leg complete                          -> HOLD (at the arrival hold point)
///   GLIDESLOPE:     plan complete                         -> FINAL
///   FINAL:          berthing conditions met               -> BERTHED
///   TRANSFER, GLIDESLOPE, FINAL: HOLD                     -> HOLD (in place)
///   SAFE:           HOLD with a usable estimate           -> HOLD (in place); GO is rejected
///   BERTHED:        terminal except ABORT.
/// Commands that do not apply (GO while moving, GO in SAFE, HOLD in INIT, unknown codes) are
/// rejected, counted and count as bad input. A command is acted on once: a repeated sequence
/// number is ignored (the frame is an event that may be resent).
///
/// SAFE action, chosen on entry (collision avoidance; SAFE never coasts toward the target):
///   CAM if the attitude and rate are usable and an estimate exists (fused or, without
///   measurements, the last good one propagated with its covariance): the mission plans the
///   passively safe burn (gnc/cam.h), the guidance flies it, then holds beyond the CAM hold range;
///   otherwise STOP (no thrust and no torque: without an attitude nothing can be commanded).
///   A SAFE that began with STOP switches to CAM as soon as both are there (`action_changed`).
///   gnc_modes_safe_action() is the earlier -V-bar retreat rule (RETREAT: estimate usable, rho_x <= 0,
///   range in [keepout_m + retreat_margin_m, retreat_max_range_m]); the manager no longer uses it.
#ifndef GNC_MODES_H
#define GNC_MODES_H

#include <stdbool.h>
#include <stdint.h>

/// GNC_STATUS.mode.
typedef enum {
    GNC_MODE_INIT = 0,
    GNC_MODE_HOLD = 1,
    GNC_MODE_TRANSFER = 2,
    GNC_MODE_GLIDESLOPE = 3,
    GNC_MODE_FINAL = 4,
    GNC_MODE_SAFE = 5,
    GNC_MODE_BERTHED = 6,
    GNC_MODE_ATTITUDE = 7, ///< the node's attitude-only mode; never chosen by this manager
    GNC_MODE_COUNT = 8     ///< number of modes (the ICD's choices; checked in io/icd_checks.c)
} gnc_mode_t;

/// GNC_STATUS.reason: why the last SAFE transition happened.
typedef enum {
    GNC_REASON_NONE = 0,
    GNC_REASON_CONE = 1,
    GNC_REASON_SENSOR_LOSS = 2,
    GNC_REASON_SOLVER = 3,
    GNC_REASON_GROUND_ABORT = 4,
    GNC_REASON_BAD_INPUT = 5,
    GNC_REASON_COUNT = 6      ///< number of reasons (the ICD's choices; checked in io/icd_checks.c)
} gnc_reason_t;

/// GND_CMD.command.
typedef enum {
    GNC_CMD_NONE = 0,
    GNC_CMD_GO = 1,
    GNC_CMD_HOLD = 2,
    GNC_CMD_ABORT = 3,
    GNC_CMD_COUNT = 4  ///< number of commands (the ICD's choices; checked in io/icd_checks.c)
} gnc_cmd_t;

/// What the guidance holds on in HOLD.
typedef enum {
    GNC_HOLD_AT_HP = 0,     ///< station keeping at the current hold point
    GNC_HOLD_IN_PLACE = 1,  ///< station keeping where the chaser is (ground HOLD, SAFE recovery)
    GNC_HOLD_RESUME = 2     ///< move to the next hold point of the interrupted leg, then hold there
} gnc_hold_kind_t;

/// SAFE action.
typedef enum {
    GNC_SAFE_STOP = 0,
    GNC_SAFE_RETREAT = 1,
    GNC_SAFE_CAM = 2      ///< collision avoidance manoeuvre (gnc/cam.h), then a hold
} gnc_safe_action_t;

/// Configuration. SI units.
typedef struct {
    double sensor_loss_s;        ///< estimate or attitude unusable this long in an active mode -> SAFE [s]
    uint32_t bad_input_cycles;   ///< consecutive cycles with bad input -> SAFE [-]
    uint32_t cone_cycles;        ///< consecutive cone-violation cycles -> SAFE [-]
    double keepout_m;            ///< keep-out radius around the target CoM [m]
    double retreat_margin_m;     ///< retreat only this far outside the keep-out [m]
    double retreat_max_range_m;  ///< beyond this range SAFE stops instead of retreating [m]
    bool auto_sequence;          ///< depart at the planned time without a GO [-]
} gnc_modes_config_t;

/// Flags and events seen this cycle (from nav, guidance, SDRE, and the ground command).
typedef struct {
    double t_s;               ///< tick time [s]
    uint8_t command;          ///< GND_CMD.command, or GNC_CMD_NONE
    uint8_t command_seq;      ///< GND_CMD.seq
    bool command_fresh;       ///< a GND_CMD frame arrived this cycle
    bool nav_usable;          ///< the estimate exists and is not stale
    bool have_estimate;       ///< an estimate exists, fused or propagated (STALE included; not UNINIT)
    bool att_usable;          ///< attitude and rate received within the mission's att_loss_s
    bool bad_input;           ///< some input was present but wrong this cycle
    bool cone_violated;       ///< l(x) > 0 inside the cone-checked range
    bool sdre_fault;          ///< the SDRE has no usable gain
    bool at_hp_arrived;       ///< guidance: holding at a hold point and inside its arrival box
    bool nav_ready;           ///< guidance: the estimate is good enough for a departure
    bool off_hp_hold;         ///< guidance: holding off a hold point
    uint32_t hp_index;        ///< guidance: current hold point (0..4)
    bool departure_due;       ///< guidance: the planned departure time of this hold point has come
    bool leg_complete;        ///< guidance: transfer finished (second impulse done)
    bool plan_complete;       ///< guidance: glideslope plan finished (last impulse done)
    bool berthed;             ///< mission: contact declared (guidance's box, attitude and rate, held)
    double rho_m[3];          ///< estimate (for the SAFE action) [m]
} gnc_modes_input_t;

/// Decision of this cycle.
typedef struct {
    gnc_mode_t mode;
    gnc_reason_t reason;          ///< reason of the last SAFE transition (kept until the next)
    bool entered;                 ///< the mode changed this cycle
    gnc_hold_kind_t hold_kind;    ///< valid in HOLD
    gnc_safe_action_t safe_action;///< valid in SAFE
    bool command_rejected;        ///< this cycle's command was rejected
    bool action_changed;          ///< without a mode change, the SAFE action (STOP -> CAM) or the HOLD kind
                                  ///< (IN_PLACE -> RESUME) changed: the guidance starts it as an entry
} gnc_modes_output_t;

/// Counters since gnc_modes_reset().
typedef struct {
    uint32_t transitions;
    uint32_t safe_entries[GNC_REASON_COUNT];  ///< by gnc_reason_t
    uint32_t commands_accepted;
    uint32_t commands_rejected;
    uint32_t commands_repeated;   ///< same sequence number again (ignored)
    uint32_t cam_entries;         ///< SAFE actions set to CAM (on entry or from STOP)
    uint32_t safe_stops;          ///< SAFE entries with STOP (no attitude or no estimate)
} gnc_modes_counters_t;

/// State; private.
typedef struct {
    gnc_mode_t mode;
    gnc_reason_t reason;
    gnc_hold_kind_t hold_kind;
    gnc_safe_action_t safe_action;
    bool have_seq;
    uint8_t last_seq;
    bool ground_hold;             ///< a ground HOLD inhibits auto_sequence until the next GO
    uint32_t bad_streak;
    uint32_t cone_streak;
    double nav_bad_since_s;       ///< time the estimate became unusable (NaN while usable)
    bool start_final;             ///< INIT leaves to FINAL instead of HOLD (gnc_modes_set_start)
    gnc_modes_counters_t counters;
} gnc_modes_state_t;

/// Defaults: sensor loss 5 s (counted from the filter going STALE, itself 10 s after the last fused
/// position), bad input 6 cycles (3 s), cone 4 cycles, keep-out 5 m, margin 1 m,
/// retreat inside 2.5 km, auto_sequence on.
gnc_modes_config_t gnc_modes_config_default(void);

/// True if the config is usable.
bool gnc_modes_config_ok(const gnc_modes_config_t *cfg);

/// Mode INIT, counters cleared.
void gnc_modes_reset(gnc_modes_state_t *st);

/// Start mode (integration, for the node's --start-mode): where INIT goes once the estimate and
/// the attitude are usable. GNC_MODE_INIT (the default after reset): HOLD at the nearest hold point.
/// GNC_MODE_FINAL: straight to FINAL (SDRE), for scenarios that begin inside the approach corridor.
/// Call after gnc_modes_reset() and before the first update; false (nothing changed) for any other
/// mode or if the manager has already left INIT.
bool gnc_modes_set_start(gnc_modes_state_t *st, gnc_mode_t start);

/// One cycle. `cfg` must pass gnc_modes_config_ok (asserted).
void gnc_modes_update(const gnc_modes_config_t *cfg, gnc_modes_state_t *st, const gnc_modes_input_t *in,
                      gnc_modes_output_t *out);

/// The SAFE action rule of the file comment.
gnc_safe_action_t gnc_modes_safe_action(const gnc_modes_config_t *cfg, bool nav_usable, const double rho_m[3]);

/// Counters since the last reset.
gnc_modes_counters_t gnc_modes_counters(const gnc_modes_state_t *st);

#endif
