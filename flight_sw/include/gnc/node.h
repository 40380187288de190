/// @file node.h
/// The frame-level GNC node: the one entry point shared by the flight process (gnc_flight, over
/// SocketCAN) and SIL (build/host/lib/libgnc_sil.so, called from Python with ctypes).
///
/// Use:
///   gnc_node_init(node, NULL);                     // NULL = the default configuration (2 Hz)
///   (or gnc_node_default_config_period(&cfg, 1.0); gnc_node_init(node, &cfg);  // 1 Hz PWM)
///   gnc_node_set_start_mode(node, GNC_MODE_FINAL); // optional, before the first cycle
///   for each received frame:
///       if (gnc_node_receive(node, &frame) == GNC_RX_TICK) {     // lockstep: one cycle per tick
///           n = gnc_node_cycle(node, out, cap);    // GNC_TX_FRAMES frames, GNC_STATUS last
///           send out[0..n-1];
///       }
/// In real time the platform calls gnc_node_cycle from its own timer instead, on the latest
/// inputs; the node counts cycles that saw no tick (`missing_ticks`) or more than one (`extra_ticks`).
/// The node never reads a clock: time comes from the tick, and the platform hands over its own
/// timing with gnc_node_set_timing (sent in GNC_TLM_TIMING). Same frames in, same bytes out.
/// Own time: every gnc_node_cycle call is one elapsed period of the node (the platform calls it
/// once per period, tick or not). The mission's time is the latest tick's time plus the periods
/// run since that tick (`untimed_periods`, sent in GNC_VALVE), so without ticks every input ages:
/// the attitude and rate older than the mission's att_hold_s are stale in every mode, the cycle
/// commands no torque and no thrust, and beyond its att_loss_s the mode manager goes to SAFE (STOP)
/// -- docs/fdir.md.
/// In lockstep every cycle has its tick and own time is the tick's time.
///
/// Thruster FDIR (gnc/fdir.h): each cycle first tests the period just ended (the gyro and velocity
/// of this snapshot against the on-times the node commanded); an isolated thruster's latch valve is
/// closed (GNC_VALVE.iso_mask) and the allocation runs on its single-failure table
/// (thruster_lut_failed.h), the sub-minimum carry restarting.
/// Each cycle: the receiver's snapshot (gnc/rx.h: sensors with validity and freshness, the latest
/// complete ephemeris set, the ground command) -> gnc_mission_update (gnc/mission.h: navigation,
/// mode manager, guidance, SDRE in FINAL, attitude PID) -> body force and torque -> LUT allocation
/// with error feedback of sub-minimum pulses (gnc/alloc.h, gnc_alloc_run_carry) -> the force those
/// on-times really make (gnc_alloc_realised) is kept for the next cycle's mission input
/// (gnc_mission_input_t.applied_force_body_n) -> frames (gnc/tx.h): GNC_THR_A..D, GNC_TLM_TORQUE, GNC_TLM_FORCE, GNC_TLM_ATT_ERR,
/// GNC_TLM_RX, GNC_TLM_TIMING, GNC_TLM_NAV_XY/_Z/_VEL/_SIG, GNC_STATUS.
///
/// Memory. The struct is public so C callers can allocate it statically; Python allocates
/// gnc_node_sizeof() bytes (zeroed) and treats it as opaque. It holds the mission state, whose
/// SDRE solver keeps KLU objects in the SuiteSparse arena (gnc/arena.h). node.c owns a static arena
/// of GNC_NODE_ARENA_BYTES and installs it on the first gnc_node_init of the process, unless an
/// arena is already installed (the SuiteSparse hooks are process-global and take one arena only:
/// the unit tests install theirs first), in which case that one is used. Only gnc_node_init
/// allocates (once per init, from the arena); gnc_node_cycle allocates nothing (except a counted
/// KLU full-factor fallback inside the Riccati solver). Re-initialising a node releases its
/// previous solver first, so re-init never exhausts the arena; a node's memory that is dropped
/// or overwritten without re-init keeps its solver's blocks (about 60 kB, docs/flight_sw.md): the
/// static arena holds GNC_NODE_ARENA_BYTES / that many live nodes. When the arena is exhausted
/// gnc_node_init returns false and the node runs without the mission (zero thrust, mode SAFE,
/// reason SOLVER, counted in `mission_unavailable`). No heap, no callbacks.
#ifndef GNC_NODE_H
#define GNC_NODE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "gnc/alloc.h"
#include "gnc/fdir.h"
#include "gnc/frame.h"
#include "gnc/mission.h"
#include "gnc/modes.h"
#include "gnc/rx.h"
#include "gnc/tx.h"

#define GNC_NODE_MAX_TX GNC_TX_FRAMES  ///< Frames one cycle writes; `cap` must be at least this.

/// Control periods the node accepts (the control period is the PWM period, [B21] §5.2: 1 Hz and 2 Hz).
/// Shortest: 50 ms (20 Hz), where the valves' 10 ms minimum on-time is already a fifth of the period.
/// Longest: 1 s (1 Hz, [B21]'s slower PWM); the ICD's on-time field would carry up to 1.023875 s, but
/// the attitude tuning (rate crossover 0.9 rad/s) is not meant for slower sampling.
#define GNC_NODE_PERIOD_MIN_S 0.05
#define GNC_NODE_PERIOD_MAX_S 1.0

/// Node configuration. `gnc_node_default_config` fills it for the HERACLES LAE.
typedef struct {
    gnc_mission_config_t mission;  ///< The GNC cycle (mission.att.dt_s and guid.dt_s = alloc.pwm_period_s).
    gnc_alloc_config_t alloc;      ///< PWM period and minimum on-time.
    gnc_fdir_config_t fdir;        ///< Thruster FDIR (inertia and mass set from the mission's by the defaults).
} gnc_node_config_t;

/// Counters, all since init; plain uint32 fields so ctypes can mirror the struct.
typedef struct {
    uint32_t cycles;          ///< gnc_node_cycle runs.
    uint32_t rx_frames;       ///< Frames offered to gnc_node_receive.
    uint32_t rx_accepted;     ///< ... accepted.
    uint32_t rx_ignored;      ///< ... outside the ground->flight block.
    uint32_t rx_bad_value;    ///< ... passed E2E with impossible values.
    uint32_t rej_unknown_id;  ///< Reject kinds (docs/icd.md).
    uint32_t rej_dlc;
    uint32_t rej_crc;
    uint32_t rej_counter;
    uint32_t rej_stale;
    uint32_t tx_frames;       ///< Frames produced.
    uint32_t tx_nan;          ///< Non-finite output values replaced before encoding.
    uint32_t tx_saturated;    ///< Output values clamped to their signal range.
    uint32_t tx_pack_errors;  ///< Codec failures (expected 0).
    uint32_t missing_ticks;   ///< Cycles run without a tick since the previous one.
    uint32_t extra_ticks;     ///< Ticks beyond one per cycle.
    uint32_t attitude_invalid;  ///< Cycles with thrust inhibited for lack of a valid attitude (mission).
    uint32_t config_rejected;   ///< 1 if init was given an unusable config (defaults used).
    uint32_t eph_sets;          ///< Complete new ephemeris sets received.
    uint32_t eph_partial_dropped;  ///< Incomplete ephemeris sets abandoned for a newer set id.
    uint32_t eph_repeats;       ///< Complete sets repeating the previous set id (not used again).
    uint32_t commands;          ///< GND_CMD frames accepted.
    uint32_t mission_unavailable;  ///< Cycles run without the mission (its reset failed at init).
    uint32_t rej_counter_repeated;  ///< rej_counter split (gnc/rx.h): delta 0 ...
    uint32_t rej_counter_sequence;  ///< ... and beyond the E2E window.
    uint32_t rx_lost_total;         ///< Frames lost before accepted frames (E2E window), all IDs.
    uint32_t rx_lost[GNC_RX_ICD_IDS];  ///< ... per ID, index ID - 0x100.
    uint32_t untimed_max;       ///< Longest run of own periods without a tick (real time; 0 in lockstep).
    uint32_t fdir_detections;   ///< Thruster detections acted on (gnc/fdir.h).
    uint32_t fdir_swaps;        ///< ... of which revised an earlier isolation.
    uint32_t iso_mask;          ///< Latch valves closed now (bit j = thruster j).
} gnc_node_counters_t;

/// The node. Set up by gnc_node_init; touch only through the functions below.
typedef struct {
    uint32_t magic;               ///< Marks an initialised node (with `self`): re-init releases its solver.
    const void *self;
    gnc_node_config_t cfg;
    const gnc_alloc_table_t *table;
    const gnc_alloc_geometry_t *geom;  ///< Thruster geometry with the configured valves' efficiency.
    gnc_rx_t rx;
    gnc_tx_t tx;
    bool mission_ok;              ///< gnc_mission_reset succeeded.
    gnc_tx_outputs_t out;         ///< The latest cycle's outputs.
    gnc_mission_output_t mission_out;  ///< The latest cycle's mission outputs.
    gnc_alloc_carry_t carry;      ///< Sub-minimum impulse owed per thruster (gnc_alloc_run_carry).
    double realised_force_n[3];   ///< Body force the latest on-times make (the next cycle's mission input) [N].
    double realised_torque_nm[3]; ///< Body torque the latest on-times make [N m].
    double platform_cycle_time_s;
    uint32_t platform_deadline_misses;
    uint32_t untimed_periods;     ///< Own periods run since the latest tick (0 while every cycle has one).
    gnc_fdir_state_t fdir;        ///< Thruster FDIR: the isolation mask selects the allocation table.
    gnc_node_counters_t counters;
    gnc_mission_state_t mission;  ///< Last: kept across a re-init so that its solver is released.
} gnc_node_t;

/// Size of gnc_node_t in bytes (for callers that allocate it without the header, e.g. ctypes).
size_t gnc_node_sizeof(void);

/// Defaults: the mission's (gnc_mission_config_default: the vehicle's real valves), PWM period 0.5 s,
/// minimum on-time 10 ms (the valves' minimum, vehicle data).
void gnc_node_default_config(gnc_node_config_t *cfg);

/// True if GNC_NODE_PERIOD_MIN_S <= period_s <= GNC_NODE_PERIOD_MAX_S (and finite).
bool gnc_node_period_ok(double period_s);

/// The default configuration for control (= PWM) period `period_s` [s]: every period-dependent
/// field follows it, so that gnc_node_config_ok holds: alloc.pwm_period_s = period_s and the mission's
/// fields by gnc_mission_config_set_period (gnc/mission.h):
///   mission.guid.dt_s = mission.tgt_att.dt_s = period_s;
///   mission.att = gnc_attitude_default_config(inertia, torque limits of the default, period_s);
///   persistence counted in cycles keeps the default's TIME (rounded, at least 2 cycles):
///     modes.bad_input_cycles (3 s), modes.cone_cycles (2 s), tgt_att.max_coast_cycles (10 s),
///     berth.gate_dwell_cycles and berth.berth_dwell_cycles (3 s), sdre.hold_cycles_max (2.5 s) -- at 1 s:
///     3, 2, 10, 3, 3, 3 cycles.
/// gnc_node_default_config_period(cfg, 0.5) equals gnc_node_default_config(cfg) (unit-tested).
/// Returns false for a period outside [GNC_NODE_PERIOD_MIN_S, GNC_NODE_PERIOD_MAX_S] or not finite;
/// `cfg` then holds the 0.5 s defaults (never a half-set config).
bool gnc_node_default_config_period(gnc_node_config_t *cfg, double period_s);

/// Size of gnc_node_config_t in bytes (ctypes allocates it to call gnc_node_default_config_period).
size_t gnc_node_config_sizeof(void);

/// Configures `cfg` for the valves the vehicle really has, `model` (gnc_thrusters_t, gnc/alloc.h:
/// 0 = the vehicle's real valves, the default; 1 = ideal valves, as the simulator's `ideal: true`):
/// mission.thrusters and the attitude law's minimum pulse (gnc_mission_config_set_thrusters) and
/// alloc.min_on_s = the model's minimum on-time (10 ms / 0 s). Together with the node's use of the
/// model's efficiency (realised force for the navigation, FDIR): everything the flight sizes from its
/// valves. Call after gnc_node_default_config[_period] (they start from the defaults, the real valves);
/// a later gnc_mission_config_set_period keeps the model. Returns false (cfg unchanged) for an unknown
/// model. SIL: ground_sim SilLink (the scenario's ideal:); HIL: gnc_flight --thrusters.
bool gnc_node_config_set_thrusters(gnc_node_config_t *cfg, uint32_t model);

/// True if `cfg` is usable (mission and allocation configs valid, a known thruster model whose minimum
/// on-time alloc.min_on_s does not undercut, dt = PWM period).
bool gnc_node_config_ok(const gnc_node_config_t *cfg);

/// Starts `node` with `cfg` (copied) or the defaults if cfg is NULL: zeroes it (releasing the
/// solver of a previous init of the same node), resets the receiver, transmitter and mission.
/// Returns false if cfg was unusable (the defaults are used, counted in config_rejected) or the
/// mission could not be reset (arena exhausted: the node then runs without the mission).
bool gnc_node_init(gnc_node_t *node, const gnc_node_config_t *cfg);

/// Start mode, after gnc_node_init and before the first gnc_node_cycle: GNC_MODE_INIT (default:
/// INIT -> HOLD at the nearest hold point once the estimate exists) or GNC_MODE_FINAL (INIT ->
/// FINAL: the SDRE final approach from the first usable estimate, for scenarios that begin inside
/// the corridor; the ephemeris must have arrived by then or the SDRE faults to SAFE). Returns false
/// (nothing changed) for any other mode, after the first cycle, or without a mission.
bool gnc_node_set_start_mode(gnc_node_t *node, uint8_t mode);

/// Validates, counts and stores one frame (gnc/rx.h). Returns GNC_RX_TICK for a valid tick.
gnc_rx_result_t gnc_node_receive(gnc_node_t *node, const gnc_frame_t *frame);

/// Runs exactly one GNC cycle on the stored inputs and writes its frames (GNC_STATUS last) to
/// out[0..n-1]; returns n = GNC_NODE_MAX_TX. If cap < GNC_NODE_MAX_TX nothing runs and 0 is returned.
size_t gnc_node_cycle(gnc_node_t *node, gnc_frame_t *out, size_t cap);

/// Platform timing for the next GNC_TLM_TIMING: the previous cycle's duration [s] and the
/// deadline misses so far. Not used by GNC (and excluded from the deterministic telemetry).
void gnc_node_set_timing(gnc_node_t *node, double prev_cycle_time_s, uint32_t deadline_misses);

/// The thruster model the node runs with (gnc_thrusters_t).
uint32_t gnc_node_thrusters(const gnc_node_t *node);

/// The allocation config the node runs with (PWM period = control period, minimum on-time).
const gnc_alloc_config_t *gnc_node_alloc_config(const gnc_node_t *node);

/// Copies the counters.
void gnc_node_get_counters(const gnc_node_t *node, gnc_node_counters_t *out);

/// The thruster FDIR's margins, for SIL studies (not telemetry): out[0] the largest stuck-on S, out[1]
/// the largest stuck-off CUSUM g, out[2] the largest stuck-off window statistic, all without a
/// detection, out[3] the residual energy per axis against the noise model (chi2_sum / chi2_axes: below 1
/// when the model bounds the noise), out[4] the residuals formed. Returns the values written (5, or 0
/// if cap < 5).
size_t gnc_node_fdir_margins(const gnc_node_t *node, double *out, size_t cap);

/// The latest cycle's outputs (valid after the first gnc_node_cycle).
const gnc_tx_outputs_t *gnc_node_outputs(const gnc_node_t *node);

/// The latest cycle's mission outputs (valid after the first gnc_node_cycle).
const gnc_mission_output_t *gnc_node_mission_outputs(const gnc_node_t *node);

#endif
