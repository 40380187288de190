/// @file e2e.h
/// End-to-end protection of every ICD frame (docs/icd.md, the ground side does the same in Python):
///   - bits 52..55 (high nibble of byte 6) carry a 4-bit rolling counter, +1 mod 16 per
///     transmitted frame of that ID;
///   - byte 7 carries CRC-8/SAE-J1850 over [id >> 8, id & 0xFF, data[0] .. data[6]].
///
/// Counter window (AUTOSAR E2E profile 1 style). A receiver keeps one `gnc_e2e_rx_t` per ID and
/// a maximum counter delta `max_delta` (1..GNC_E2E_MAX_DELTA_LIMIT). For a frame with a good CRC:
///   - the first frame after reset is accepted and becomes the reference;
///   - delta = (counter - reference) mod 16;
///   - delta 1: accepted (`GNC_E2E_OK`);
///   - delta 2..max_delta: accepted, delta - 1 frames were lost (`GNC_E2E_OK_SOME_LOST`);
///   - delta 0: a repeat, rejected, reference unchanged (`GNC_E2E_REPEATED`);
///   - delta > max_delta: rejected (`GNC_E2E_WRONG_SEQUENCE`), and the frame's counter becomes the
///     reference: the next frame within the window of it is accepted again. So one lost frame costs
///     exactly that frame, a longer gap or a sender restart costs one extra frame, and a stray old
///     frame (delta 16 - age) costs at most the next good frame.
/// Accepted frames move the reference; a bad CRC touches nothing.
#ifndef GNC_E2E_H
#define GNC_E2E_H

#include <stdbool.h>
#include <stdint.h>

#define GNC_E2E_PAYLOAD 8U  ///< Every ICD frame has 8 data bytes.

/// The maximum counter delta both receivers use: the ICD's network attribute E2EMaxDeltaCounter
/// (icd/gnc_icd.dbc; tests/python/test_codec_drift.py checks the two agree). 3 accepts up to two
/// consecutive lost frames of one ID (1 s at 2 Hz).
#define GNC_E2E_MAX_DELTA 3U
/// Largest allowed `max_delta`: below half the counter range, so that a frame up to 8 frames
/// old (delta 8..15) is never taken for a newer one.
#define GNC_E2E_MAX_DELTA_LIMIT 7U

/// Receiver counter state for one frame ID. All-zero (memset) is the reset state.
typedef struct {
    uint8_t last;  ///< Reference counter: the last accepted one, or the last out-of-window one.
    bool synced;   ///< False until the first frame with a good CRC.
} gnc_e2e_rx_t;

/// Result of `gnc_e2e_check`.
typedef enum {
    GNC_E2E_OK = 0,              ///< CRC good, counter = reference + 1 (or the first frame).
    GNC_E2E_OK_SOME_LOST = 1,    ///< CRC good, counter jumped by 2..max_delta: accepted, frames lost.
    GNC_E2E_BAD_CRC = 2,         ///< CRC mismatch; counter state untouched.
    GNC_E2E_REPEATED = 3,        ///< Counter equals the reference: rejected.
    GNC_E2E_WRONG_SEQUENCE = 4,  ///< Counter jumped beyond max_delta: rejected, becomes the reference.
} gnc_e2e_result_t;

/// CRC-8 of a frame as the ICD defines it (over the ID and bytes 0..6).
uint8_t gnc_e2e_crc(uint32_t id, const uint8_t data[GNC_E2E_PAYLOAD]);
/// The counter carried by a frame.
uint8_t gnc_e2e_counter(const uint8_t data[GNC_E2E_PAYLOAD]);
/// Writes `counter` (mod 16) into bits 52..55 and the CRC into byte 7; other bits untouched.
void gnc_e2e_protect(uint32_t id, uint8_t data[GNC_E2E_PAYLOAD], uint8_t counter);
/// True if the frame's result means it is accepted (GNC_E2E_OK or GNC_E2E_OK_SOME_LOST).
bool gnc_e2e_accepted(gnc_e2e_result_t result);
/// Checks CRC, then counter, updating `rx` as described above, with window `max_delta`
/// (1..GNC_E2E_MAX_DELTA_LIMIT, asserted). `*lost` receives the frames lost before this one
/// (delta - 1 when accepted with a jump, else 0).
gnc_e2e_result_t gnc_e2e_check(gnc_e2e_rx_t *rx, uint8_t max_delta, uint32_t id,
                               const uint8_t data[GNC_E2E_PAYLOAD], uint8_t *lost);

#endif
