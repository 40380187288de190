/// @file node.h
/// The frame-level GNC node: the one entry point shared by the flight process (gnc_flight, over
/// SocketCAN) and SIL (build/host/lib/libgnc_sil.so, called from Python with ctypes).
///
/// Use:
///   gnc_node_init(node, NULL);                     // once; NULL = the default configuration
///   for each received frame:
///       if (gnc_node_receive(node, &frame) == GNC_RX_TICK) {     // lockstep: one cycle per tick
///           n = gnc_node_cycle(node, out, cap);    // THR_A..D, TLM_*, GNC_STATUS last
///           send out[0..n-1];
///       }
/// In real time the platform calls gnc_node_cycle from its own timer instead, on the latest
/// inputs; the node counts cycles that saw no tick (`missing_ticks`) or more than one (`extra_ticks`).
/// The node never reads a clock: time comes from the tick, and the platform hands over its own
/// timing with gnc_node_set_timing (sent in GNC_TLM_TIMING). Same frames in, same bytes out.
///
/// The struct is public so C callers can allocate it statically; Python allocates
/// gnc_node_sizeof() bytes and treats it as opaque. No heap, no callbacks.
/// Today the mode is ATTITUDE (target pointing on the measured relative position); translation
/// guidance, SDRE and the mode manager plug in behind gnc_node_cycle (see node.c, step_gnc).
#ifndef GNC_NODE_H
#define GNC_NODE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "gnc/alloc.h"
#include "gnc/attitude.h"
#include "gnc/frame.h"
#include "gnc/rx.h"
#include "gnc/tx.h"

#define GNC_NODE_MAX_TX GNC_TX_FRAMES  ///< Frames one cycle writes; `cap` must be at least this.

/// GNC_STATUS.mode values (ICD VAL_ table).
typedef enum {
    GNC_MODE_INIT = 0,
    GNC_MODE_HOLD = 1,
    GNC_MODE_TRANSFER = 2,
    GNC_MODE_GLIDESLOPE = 3,
    GNC_MODE_FINAL = 4,
    GNC_MODE_SAFE = 5,
    GNC_MODE_BERTHED = 6,
    GNC_MODE_ATTITUDE = 7,
} gnc_mode_t;

/// Node configuration. `gnc_node_default_config` fills it for the HERACLES LAE.
typedef struct {
    gnc_attitude_config_t attitude;  ///< Attitude law (dt_s must equal alloc.pwm_period_s).
    gnc_alloc_config_t alloc;        ///< PWM period and minimum on-time.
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
    uint32_t attitude_invalid;  ///< Cycles without a usable attitude or rate (zero torque).
    uint32_t config_rejected;   ///< 1 if init was given an unusable config (defaults used).
} gnc_node_counters_t;

/// The node. Zeroed and set up by gnc_node_init; touch only through the functions below.
typedef struct {
    gnc_node_config_t cfg;
    const gnc_alloc_table_t *table;
    gnc_rx_t rx;
    gnc_tx_t tx;
    gnc_attitude_state_t attitude;
    gnc_mode_t mode;
    gnc_tx_outputs_t out;      ///< The latest cycle's outputs.
    double platform_cycle_time_s;
    uint32_t platform_deadline_misses;
    gnc_node_counters_t counters;
} gnc_node_t;

/// Size of gnc_node_t in bytes (for callers that allocate it without the header, e.g. ctypes).
size_t gnc_node_sizeof(void);

/// Defaults: inertia 1e3 diag(1.1, 0.6, 0.6) kg.m^2 (seed notes G8), torque authority of the G9
/// layout (60, 30, 30 N.m), PWM period 0.5 s, minimum on-time 5 ms.
void gnc_node_default_config(gnc_node_config_t *cfg);

/// True if `cfg` is usable (attitude and allocation configs valid, dt = PWM period).
bool gnc_node_config_ok(const gnc_node_config_t *cfg);

/// Zeroes `node` and starts it with `cfg` (copied) or the defaults if cfg is NULL. An unusable
/// cfg is replaced by the defaults, counted in config_rejected, and false is returned.
bool gnc_node_init(gnc_node_t *node, const gnc_node_config_t *cfg);

/// Validates, counts and stores one frame (gnc/rx.h). Returns GNC_RX_TICK for a valid tick.
gnc_rx_result_t gnc_node_receive(gnc_node_t *node, const gnc_frame_t *frame);

/// Runs exactly one GNC cycle on the stored inputs and writes its frames (GNC_STATUS last) to
/// out[0..n-1]; returns n = GNC_NODE_MAX_TX. If cap < GNC_NODE_MAX_TX nothing runs and 0 is returned.
size_t gnc_node_cycle(gnc_node_t *node, gnc_frame_t *out, size_t cap);

/// Platform timing for the next GNC_TLM_TIMING: the previous cycle's duration [s] and the
/// deadline misses so far. Not used by GNC (and excluded from the deterministic telemetry).
void gnc_node_set_timing(gnc_node_t *node, double prev_cycle_time_s, uint32_t deadline_misses);

/// Copies the counters.
void gnc_node_get_counters(const gnc_node_t *node, gnc_node_counters_t *out);

/// The latest cycle's outputs (valid after the first gnc_node_cycle).
const gnc_tx_outputs_t *gnc_node_outputs(const gnc_node_t *node);

#endif
