/// @file rx.h
/// Frame validation and the latest decoded measurements, with freshness (docs/icd.md).
///
/// Every frame is checked in this order and dropped on the first failure, counting the kind:
///   1. ID outside the ground->flight block 0x100..0x1FF: not ours, `ignored` (not a reject);
///   2. ID in the block but not in the ICD: `unknown_id`;  3. DLC != 8: `dlc`;
///   4. CRC mismatch: `crc`;  5. counter outside the window (gnc/e2e.h): `counter`, split in
///      `counter_repeated` (delta 0) and `counter_wrong_sequence` (delta > max_delta, which
///      resynchronises). A frame accepted after a jump of 2..max_delta adds delta - 1 to `lost[slot]`
///      (slot = ID - 0x100, per frame kind) and to `lost_total`: lost frames are not rejects.
/// The window is GNC_E2E_MAX_DELTA after reset; gnc_rx_set_max_delta changes it.
/// An accepted frame is decoded with the generated codec and stored. A decoded value that
/// cannot be a measurement (an attitude vector part with |v| > 1) is dropped and counted in
/// `bad_value` (not an ICD reject kind).
/// At each cycle `gnc_rx_snapshot` hands GNC the measurements: a sensor frame not received since
/// the previous snapshot is `stale` (counted once per frame kind per cycle) and its data are
/// marked invalid. Validity also needs the sensor's flag in the latest accepted SNS_POS_Z (the
/// docking camera's SNS_DCAM_POS and SNS_DCAM_ATT carry their own `valid`; an SNS_DCAM_ATT whose
/// attitude is not one is `bad_value` only when it says valid).
///
/// Low-rate and event frames are not stale-checked:
///  - Ephemeris uplink GND_EPH_W, _WDOT, _R, _E (one set every 10 s): the parts are assembled by
///    their 4-bit `set` id. A part with a set id other than the one being assembled starts a new
///    assembly and drops the incomplete parts of the old one (`eph_partial_dropped`); the newest
///    set wins. When all four parts of one id have arrived the set is complete: it becomes the
///    snapshot's `ephem` with `ephem_fresh` true for exactly one snapshot (`eph_sets`). A complete
///    set with the same id as the previous complete set is a repeat: not fresh again
///    (`eph_repeats`). The target lies at [0, 0, -r] from the Moon in its own LVLH (z = R-bar),
///    so r_target_moon_m = [0, 0, -r]. Its age is the mission's business (eph_max_age_s).
///  - GND_CMD (event): `command_new` for one snapshot after it was accepted (the latest one wins
///    if several arrive in one cycle; the mode manager drops repeated sequence numbers).
///  - SNS_DOCK (the docking mechanism, every cycle): `contact` with `contact_fresh` for one snapshot
///    after it was accepted. Not stale-checked: only the final approach uses it, and a cycle without
///    it is a cycle without the indication (the mission then decides on its estimate).
#ifndef GNC_RX_H
#define GNC_RX_H

#include <stdbool.h>
#include <stdint.h>

#include "gnc/e2e.h"
#include "gnc/frame.h"
#include "gnc/nav.h"

#define GNC_RX_FIRST_ID 0x100U  ///< First ID of the ground->flight block.
#define GNC_RX_LAST_ID 0x1FFU   ///< Last ID of the ground->flight block.
#define GNC_RX_ICD_IDS 15U      ///< ICD frames 0x100 (tick) .. 0x107 (command), 0x108..0x10B (ephemeris),
                                ///< 0x10C (docking mechanism), 0x10D..0x10E (docking camera).
#define GNC_RX_EPH_PARTS 4U     ///< GND_EPH_W, _WDOT, _R, _E.

/// Sensor frames with freshness and a validity flag; the first GNC_RX_STALE_KINDS must arrive every
/// cycle (stale-checked), the docking camera's are sent every cycle but used only at close range, so
/// a cycle without them is not counted (like SNS_DOCK).
typedef enum {
    GNC_RX_POS_XY = 0,
    GNC_RX_POS_Z = 1,
    GNC_RX_VEL = 2,
    GNC_RX_ATT = 3,
    GNC_RX_RATE = 4,
    GNC_RX_TGT_ATT = 5,
    GNC_RX_DCAM_POS = 6,   ///< SNS_DCAM_POS (its validity is its own `valid` signal)
    GNC_RX_DCAM_ATT = 7,   ///< SNS_DCAM_ATT (likewise)
    GNC_RX_SENSOR_KINDS = 8,
} gnc_rx_sensor_t;
#define GNC_RX_STALE_KINDS 6U   ///< POS_XY .. TGT_ATT: counted `stale` when missing from a cycle.

/// What one received frame was.
typedef enum {
    GNC_RX_ACCEPTED = 0,  ///< Valid, stored.
    GNC_RX_TICK = 1,      ///< A valid GND_TICK: a cycle is due (lockstep).
    GNC_RX_REJECTED = 2,  ///< Dropped and counted (one of the reject kinds, or bad_value).
    GNC_RX_IGNORED = 3,   ///< Not in our block: dropped, counted in `ignored`.
} gnc_rx_result_t;

/// Rejected frames by kind since reset (the GNC_TLM_RX frame carries them).
typedef struct {
    uint32_t unknown_id;
    uint32_t dlc;
    uint32_t crc;
    uint32_t counter;
    uint32_t stale;
} gnc_rx_rejects_t;

/// Measurements handed to GNC at one cycle. SI units, frames as in the ICD.
typedef struct {
    double pos_m[3];     ///< rho: chaser CoM w.r.t. target CoM, LVLH [m].
    double vel_mps[3];   ///< d(rho)/dt seen in LVLH, LVLH axes [m/s].
    double q_c_l[4];     ///< Chaser attitude w.r.t. LVLH, unit, eta >= 0.
    double w_c_i[3];     ///< Gyro rate w.r.t. inertial, body axes [rad/s].
    double q_c_t[4];     ///< Chaser attitude w.r.t. target (camera), unit, eta >= 0.
    double dcam_pos_m[3];///< Docking camera: rho, LVLH [m].
    double dcam_q_c_t[4];///< Docking camera: q_c/t, unit, eta >= 0.
    bool pos_valid;      ///< Both position frames fresh and the sensor flag set (likewise below).
    bool vel_valid;
    bool att_valid;
    bool rate_valid;
    bool tgt_att_valid;
    bool dcam_pos_valid;
    bool dcam_att_valid;
    bool pos_fresh;      ///< Both position frames arrived since the previous snapshot (likewise below).
    bool vel_fresh;
    bool att_fresh;
    bool rate_fresh;
    bool tgt_att_fresh;
    bool dcam_pos_fresh;
    bool dcam_att_fresh;
    uint8_t suite;       ///< Active relative sensor suite (ICD VAL_ table).
    uint32_t tick_cycle;     ///< Cycle index of the latest accepted tick.
    double tick_time_s;      ///< Simulation time of the latest accepted tick [s].
    uint32_t ticks;          ///< Ticks accepted since the previous snapshot (1 in lockstep).
    bool command_new;        ///< A GND_CMD was accepted since the previous snapshot.
    uint8_t command;         ///< Its command (ICD VAL_ table).
    uint8_t command_seq;     ///< Its sequence number.
    gnc_ephem_t ephem;       ///< Latest complete ephemeris set (all zero before the first).
    bool ephem_fresh;        ///< `ephem` completed since the previous snapshot.
    bool have_ephem;         ///< A set has ever been completed.
    uint8_t ephem_set;       ///< Set id of `ephem`.
    bool contact;            ///< SNS_DOCK.contact of the latest accepted frame.
    bool contact_fresh;      ///< An SNS_DOCK was accepted since the previous snapshot.
} gnc_meas_t;

/// Ephemeris set being assembled from its four parts.
typedef struct {
    gnc_ephem_t parts;       ///< Decoded parts of set `set` so far.
    uint8_t set;             ///< Set id being assembled.
    uint8_t mask;            ///< Bit p: part p (W, WDOT, R, E) received for `set`.
    bool have_complete;      ///< A set was completed before (for the repeat check).
    uint8_t last_complete;   ///< Its id.
} gnc_rx_eph_t;

/// Receiver state. Reset with `gnc_rx_reset` (all-zero plus identity attitudes, default window).
typedef struct {
    gnc_e2e_rx_t e2e[GNC_RX_ICD_IDS];
    uint8_t max_delta;                      ///< E2E counter window (gnc/e2e.h).
    gnc_meas_t latest;                      ///< Latest decoded values (validity not yet applied).
    bool fresh[GNC_RX_SENSOR_KINDS];        ///< Received since the previous snapshot.
    bool flag[GNC_RX_SENSOR_KINDS];         ///< Validity flags of the latest SNS_POS_Z (XY/Z share valid_pos).
    gnc_rx_rejects_t rejects;
    uint32_t frames;     ///< Every frame offered.
    uint32_t accepted;   ///< Accepted and stored.
    uint32_t ignored;    ///< Outside the block.
    uint32_t bad_value;  ///< Passed E2E but not a possible measurement.
    uint32_t counter_repeated;        ///< Counter rejects with delta 0 (part of rejects.counter).
    uint32_t counter_wrong_sequence;  ///< Counter rejects beyond the window (part of rejects.counter).
    uint32_t lost[GNC_RX_ICD_IDS];    ///< Frames lost before an accepted frame, per ID (slot).
    uint32_t lost_total;              ///< Sum of `lost`.
    gnc_rx_eph_t eph;
    uint32_t eph_sets;             ///< Complete new ephemeris sets.
    uint32_t eph_partial_dropped;  ///< Incomplete sets abandoned for a newer set id.
    uint32_t eph_repeats;          ///< Complete sets with the previous set's id (not fresh again).
    uint32_t commands;             ///< GND_CMD frames accepted.
} gnc_rx_t;

/// Resets the receiver (counters synchronise again on the next frame of each ID).
void gnc_rx_reset(gnc_rx_t *rx);
/// Sets the E2E counter window; false (nothing changed) outside 1..GNC_E2E_MAX_DELTA_LIMIT.
bool gnc_rx_set_max_delta(gnc_rx_t *rx, uint8_t max_delta);
/// Validates one frame and stores its content (see the file comment).
gnc_rx_result_t gnc_rx_frame(gnc_rx_t *rx, const gnc_frame_t *frame);
/// The measurements for the cycle that starts now; applies staleness and validity, then starts
/// a new freshness period.
void gnc_rx_snapshot(gnc_rx_t *rx, gnc_meas_t *out);
/// Total of all reject kinds.
uint32_t gnc_rx_reject_total(const gnc_rx_t *rx);

#endif
