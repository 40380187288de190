/// @file e2e.h
/// End-to-end protection of every ICD frame (docs/icd.md, the ground side does the same in Python):
///   - bits 52..55 (high nibble of byte 6) carry a 4-bit rolling counter, +1 mod 16 per
///     transmitted frame of that ID;
///   - byte 7 carries CRC-8/SAE-J1850 over [id >> 8, id & 0xFF, data[0] .. data[6]].
/// A receiver keeps one `gnc_e2e_rx_t` per ID. The first frame after reset is accepted and
/// synchronises the counter; afterwards a counter other than last+1 is rejected and the
/// receiver resynchronises to it (one discontinuity costs one frame; a repeat is always rejected).
#ifndef GNC_E2E_H
#define GNC_E2E_H

#include <stdbool.h>
#include <stdint.h>

#define GNC_E2E_PAYLOAD 8U  ///< Every ICD frame has 8 data bytes.

/// Receiver counter state for one frame ID. All-zero (memset) is the reset state.
typedef struct {
    uint8_t last;  ///< Last accepted (or resynchronised) counter value.
    bool synced;   ///< False until the first frame with a good CRC.
} gnc_e2e_rx_t;

/// Result of `gnc_e2e_check`.
typedef enum {
    GNC_E2E_OK = 0,       ///< CRC and counter good.
    GNC_E2E_BAD_CRC = 1,  ///< CRC mismatch; counter state untouched.
    GNC_E2E_BAD_COUNTER = 2,  ///< Counter not last+1 (mod 16); state resynchronised to it.
} gnc_e2e_result_t;

/// CRC-8 of a frame as the ICD defines it (over the ID and bytes 0..6).
uint8_t gnc_e2e_crc(uint32_t id, const uint8_t data[GNC_E2E_PAYLOAD]);
/// The counter carried by a frame.
uint8_t gnc_e2e_counter(const uint8_t data[GNC_E2E_PAYLOAD]);
/// Writes `counter` (mod 16) into bits 52..55 and the CRC into byte 7; other bits untouched.
void gnc_e2e_protect(uint32_t id, uint8_t data[GNC_E2E_PAYLOAD], uint8_t counter);
/// Checks CRC, then counter, updating `rx` as described above.
gnc_e2e_result_t gnc_e2e_check(gnc_e2e_rx_t *rx, uint32_t id, const uint8_t data[GNC_E2E_PAYLOAD]);

#endif
