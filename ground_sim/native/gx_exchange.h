/// @file gx_exchange.h
/// The ground's half of one lockstep SIL cycle in one call: encode the ground's frames, hand them to
/// the in-process flight node, run its cycle on the tick, check and decode what it answers, and write
/// every frame to the run's bus log -- what ground_sim.icd, ground_sim.link.SilLink and
/// ground_sim.canlog do frame by frame in Python, with the same bytes and the same verdicts.
///
/// Nothing here knows the ICD. ground_sim.exchange fills the tables at start-up from the same cantools
/// database and the same derived constants as ground_sim.codec (signal layout, scale, offset,
/// saturation bounds, the CRC table and each ID's CRC register), so there is no second description of
/// the interface; tests/python/test_exchange.py checks the bytes against ground_sim.codec and the
/// telemetry of whole runs against the Python path (`ground-sim run --exchange python`).
///
/// Use (ctypes):
///   gx_init(gx, crc_table, node, receive, cycle, max_delta);  // the flight's entry points (gnc/node.h)
///   gx_add_signal(...) per signal, gx_add_message(...) per message (uplink: in the caller's value
///   order; downlink: each signal's decoded value lands in values[its index]);
///   gx_set_status(gx, msg, cycle_signal, cycle_bits);     // GNC_STATUS and its `cycle` signal
///   per cycle: rc = gx_exchange(gx, k, send, n, up, values, got, head, head_len, &log_len);
///              the bus log lines of the cycle are gx->log[0 .. log_len-1].
///
/// Encoding (ground -> flight), per value: refused unless finite (nothing of the cycle is sent, the
/// caller names the field: ground_sim.exchange re-encodes the cycle in Python, whose error it raises);
/// saturated to [lo, hi] as Python's min(max(v, lo), hi); raw = round-half-even((v - offset) / scale), or round-half-even(v) for an
/// identity signal (cantools' numeric_scaled_to_raw; nearbyint in the default rounding mode); two's
/// complement into `length` bits at `start`. Then the message's 4-bit counter (+1 mod 16 per frame of
/// the message, the first frame 0) and the CRC-8/SAE-J1850 in byte 7. Checking (flight -> ground),
/// in Icd.check's order: IDs outside 0x200..0x2FF ignored (not counted), unknown ID, DLC != 8, CRC,
/// counter (E2E window `max_delta`; delta 0 repeated, beyond the window wrong sequence and the new
/// reference; frames lost inside the window counted per message).
///
/// Memory: one gx_t, allocated by the caller (gx_sizeof bytes) and never resized; no heap.
#ifndef GX_EXCHANGE_H
#define GX_EXCHANGE_H

#include <stddef.h>
#include <stdint.h>

#include "gnc/frame.h"

#define GX_MAX_SIGNALS 512U
#define GX_MAX_MESSAGES 64U
#define GX_MAX_OUT 64U          ///< Frames the flight may write in one cycle (gnc_node_cycle's cap).
#define GX_MAX_SEND 64U         ///< Frames the ground may send in one exchange.
#define GX_SIGNAL_BITS_MAX 53U  ///< Longest signal: decoded values go through a double, exact to 2**53.
#define GX_LINE_MAX 40U         ///< Longest bus-log line beyond the head: "XXXXXXXX#" + 16 hex + "\n".
#define GX_HEAD_MAX 64U
#define GX_LOG_CAP ((GX_MAX_SEND + 2U * GX_MAX_OUT) * (GX_HEAD_MAX + GX_LINE_MAX))

/// What gx_exchange returns.
typedef enum {
    GX_STATUS_OK = 0,       ///< The flight's GNC_STATUS echoing cycle k was received.
    GX_NO_STATUS = 1,       ///< The frames went, but no status of cycle k came back (a timeout).
    GX_NONFINITE = 2,       ///< A value to encode is not finite: nothing sent.
    GX_BAD_REQUEST = 3,     ///< A message index, count or head length out of range: nothing sent.
    GX_OUT_OVERFLOW = 4,    ///< The flight wrote more frames than GX_MAX_OUT can hold.
} gx_result_t;

/// Signal conversion classes (cantools): raw as is, or raw * scale + offset.
typedef enum { GX_IDENTITY = 0, GX_LINEAR = 1 } gx_kind_t;

typedef struct {
    double scale;    ///< physical = raw * scale + offset (GX_LINEAR)
    double offset;
    double lo, hi;   ///< Saturation bounds of an uplink value (+-inf: none).
    uint8_t start, length, is_signed, kind;
} gx_signal_t;

typedef struct {
    uint32_t frame_id;
    uint16_t first, count;  ///< Signals [first, first + count) of the table (counter and CRC not included).
    uint8_t crc_register;   ///< CRC-8 register after the ID's two bytes.
    uint8_t counter_start;  ///< Bit of the 4-bit counter.
    uint8_t tx_counter;     ///< Last counter sent (15 before the first: the first frame carries 0).
    int8_t rx_last;         ///< Last accepted counter; -1 before the first frame (it synchronises).
    uint32_t lost;          ///< Frames lost inside the E2E window before accepted frames of this ID.
} gx_message_t;

/// Receiver counts (Icd.rejects and its counter split); tx/rx as SilLink counts them.
typedef struct {
    uint32_t tx, rx;
    uint32_t unknown_id, dlc, crc, counter;
    uint32_t counter_repeated, counter_wrong_sequence;
} gx_counts_t;

typedef int (*gx_receive_fn)(void *node, const gnc_frame_t *frame);
typedef size_t (*gx_cycle_fn)(void *node, gnc_frame_t *out, size_t cap);

typedef struct {
    uint8_t crc_table[256];
    void *node;
    gx_receive_fn receive;
    gx_cycle_fn cycle;
    uint8_t max_delta;              ///< E2E window (DBC E2EMaxDeltaCounter).
    uint16_t n_signals, n_messages;
    gx_signal_t signal[GX_MAX_SIGNALS];
    gx_message_t message[GX_MAX_MESSAGES];
    int16_t by_id[256];             ///< Flight->ground frame ID - 0x200 -> message index, -1: unknown.
    int16_t status_message;         ///< GNC_STATUS (-1 until gx_set_status).
    uint16_t status_cycle_signal;   ///< Its `cycle` signal.
    uint32_t status_cycle_mask;     ///< k is compared modulo this + 1.
    gnc_frame_t out[GX_MAX_OUT];    ///< The flight's frames of the cycle ...
    size_t out_next, out_n;         ///< ... [out_next, out_n) not yet taken (after our status: the next call's).
    gx_counts_t counts;
    size_t log_len;
    char log[GX_LOG_CAP];
} gx_t;

/// Size of gx_t in bytes (the caller allocates it, zeroed).
size_t gx_sizeof(void);

/// Starts `gx`: the CRC table (256 entries), the flight node and its gnc_node_receive/gnc_node_cycle,
/// the E2E window (1..7). Returns 0, or -1 if an argument is unusable.
int gx_init(gx_t *gx, const uint8_t *crc_table, void *node, gx_receive_fn receive, gx_cycle_fn cycle,
            uint32_t max_delta);

/// Appends one signal; returns its index or -1: table full, length outside 1..GX_SIGNAL_BITS_MAX or
/// start + length > 64, a kind other than GX_IDENTITY/GX_LINEAR, a zero or non-finite scale, a non-finite
/// offset, a NaN bound.
int gx_add_signal(gx_t *gx, uint32_t start, uint32_t length, uint32_t is_signed, uint32_t kind, double scale,
                  double offset, double lo, double hi);

/// Appends one message made of the `count` signals added last; returns its index or -1 (table full, an
/// ID above 0x7FF, a counter beyond bit 60, an uplink signal without finite bounds that scale into an
/// int64). Flight->ground IDs (0x200..0x2FF) enter the receiver's table.
int gx_add_message(gx_t *gx, uint32_t frame_id, uint32_t count, uint32_t crc_register, uint32_t counter_start);

/// Names the status message and its cycle signal (compared with k modulo 2**bits). Returns 0 or -1.
int gx_set_status(gx_t *gx, uint32_t message, uint32_t cycle_signal, uint32_t cycle_bits);

/// One lockstep cycle k: sends messages send[0..n-1] (values taken in order from `up`), the flight
/// running its cycle on the tick; then takes the flight's frames in order up to its status of cycle k
/// (a frame left after it is the next call's first), decoding accepted signals into values[signal]
/// and setting got[message] = 1 (got is cleared first). Every frame sent or taken is written to the
/// log as "<head>ID#DATA\n" (head: the candump -L stamp and channel), *log_len bytes (also on an
/// error). Returns a gx_result_t.
int gx_exchange(gx_t *gx, uint32_t k, const uint16_t *send, size_t n, const double *up, double *values,
                uint8_t *got, const char *head, size_t head_len, size_t *log_len);

/// One flight frame through the receiver alone (what gx_exchange does with each frame it takes):
/// returns 1 if accepted (decoded into values[], got[message] = 1), 0 if ignored or rejected (counted).
int gx_receive(gx_t *gx, const gnc_frame_t *frame, double *values, uint8_t *got);

/// The receiver's and transmitter's counts since gx_init.
void gx_counts(const gx_t *gx, gx_counts_t *out);

/// Frames of message `message` lost inside the E2E window since gx_init (0 for an unknown index).
uint32_t gx_lost(const gx_t *gx, uint32_t message);

/// The bus log buffer (the latest gx_exchange's lines).
const char *gx_log(const gx_t *gx);

/// The table sizes above (the Python side checks them against its own at load).
void gx_limits(uint32_t *signals, uint32_t *messages, uint32_t *send);

#endif
