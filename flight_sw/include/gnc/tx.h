/// @file tx.h
/// Encoding of one cycle's flight->ground frames with the generated codec, saturation and E2E.
///
/// cantools encoders wrap on overflow, so every physical value is first checked: a NaN or
/// infinity is replaced by 0 and counted in `nan`; a value outside its DBC signal range is
/// clamped to the range and counted in `saturated`. Counters (deadline misses, status fields,
/// GNC_STATUS.rx_rejects) saturate at their field maximum. The reject counts of GNC_TLM_RX are sent
/// modulo 2^10 (the ground unwraps them into run totals, exact while fewer than 1024 rejects of one
/// kind fall within one cycle); the echoed cycle index wraps at 2^24 as the tick's does. Each frame then gets its rolling counter and CRC (gnc/e2e.h).
#ifndef GNC_TX_H
#define GNC_TX_H

#include <stddef.h>
#include <stdint.h>

#include "gnc/alloc.h"
#include "gnc/frame.h"
#include "gnc/rx.h"

/// Frames per cycle, in this order: GNC_THR_A..D, GNC_TLM_TORQUE, GNC_TLM_FORCE, GNC_TLM_ATT_ERR,
/// GNC_TLM_RX, GNC_TLM_TIMING, GNC_TLM_NAV_XY, GNC_TLM_NAV_Z, GNC_TLM_NAV_VEL, GNC_TLM_NAV_SIG, GNC_VALVE,
/// GNC_STATUS.
#define GNC_TX_FRAMES 15U
#define GNC_TX_STATUS_INDEX 14U  ///< GNC_STATUS is last: in lockstep it tells the ground the cycle is complete.

/// Everything one cycle reports.
typedef struct {
    uint32_t cycle;       ///< Echoed tick cycle index.
    uint8_t mode;         ///< GNC_STATUS.mode (ICD VAL_ table).
    uint8_t solver;       ///< GNC_STATUS.solver.
    uint8_t reason;       ///< GNC_STATUS.reason.
    uint8_t sdre_iter;    ///< Newton-Kleinman iterations this cycle.
    uint8_t att_ref;      ///< GNC_STATUS.att_ref (gnc_attitude_ref_t).
    uint8_t tgt_att;      ///< GNC_STATUS.tgt_att (gnc_target_att_status_t).
    double torque_nm[3];  ///< Commanded torque, body axes [N.m].
    double force_n[3];    ///< Commanded force, body axes [N].
    double q_e[4];        ///< Attitude error quaternion (vector part is sent).
    uint16_t on_ticks[GNC_ALLOC_THRUSTERS];  ///< On-times in 0.125 ms ticks.
    gnc_rx_rejects_t rejects;  ///< Receiver rejects since start.
    double cycle_time_s;       ///< Duration of the previous cycle (platform) [s].
    uint32_t deadline_misses;  ///< Real-time deadline misses since start (platform).
    double nav_x[6];           ///< Navigation estimate: rho [m], rho_dot [m/s], LVLH.
    double sig_pos_m;          ///< sqrt(P_xx + P_yy + P_zz) [m].
    double sig_vel_mps;        ///< sqrt(P_vxvx + P_vyvy + P_vzvz) [m/s].
    uint32_t hp_index;         ///< Current / destination hold point (saturates at 7).
    uint8_t nav_status;        ///< gnc_nav_status_t (saturates at 3).
    uint16_t iso_mask;         ///< GNC_VALVE: latch valves closed (bit j = thruster j).
    uint8_t fdir_kind;         ///< GNC_VALVE: kind of the latest thruster detection (gnc_fdir_kind_t).
    uint8_t fdir_thruster;     ///< GNC_VALVE: its thruster.
    uint32_t fdir_detections;  ///< GNC_VALVE: detections acted on (saturates at 63).
    uint32_t untimed;          ///< GNC_VALVE: own periods since the latest tick (saturates at 255).
    uint32_t stale_cycles;     ///< GNC_VALVE: cycles with a stale attitude or rate (saturates at 255).
    uint32_t cam_count;        ///< GNC_VALVE: collision avoidance manoeuvres planned (saturates at 15).
    bool cam_proven;           ///< GNC_VALVE: the latest one passed the passive-safety check.
    uint8_t safe_action;       ///< GNC_VALVE: gnc_safe_action_t.
} gnc_tx_outputs_t;

/// Transmitter state: one rolling counter per flight->ground frame. Reset = memset 0.
typedef struct {
    uint8_t counter[GNC_TX_FRAMES];
    uint32_t frames;     ///< Frames encoded.
    uint32_t nan;        ///< Non-finite values replaced by 0.
    uint32_t saturated;  ///< Values clamped to their signal range.
    uint32_t pack_errors;  ///< Codec pack failures (none expected; counted, never ignored).
} gnc_tx_t;

/// Resets the transmitter.
void gnc_tx_reset(gnc_tx_t *tx);

/// Encodes the cycle's frames into out[0..GNC_TX_FRAMES-1], GNC_STATUS last.
/// Returns the number written: GNC_TX_FRAMES, or 0 if cap < GNC_TX_FRAMES (nothing written).
size_t gnc_tx_encode(gnc_tx_t *tx, const gnc_tx_outputs_t *o, gnc_frame_t *out, size_t cap);

#endif
