// Reference model of the ICD's receive rules for the fuzz harness: written from docs/icd.md, not
// from flight_sw/src/io, so that the flight receiver is checked against an independent reading.
#ifndef CHECK_E2E_MODEL_H
#define CHECK_E2E_MODEL_H

#include <stdbool.h>
#include <stdint.h>

#define MODEL_IDS 15U  // ICD ground->flight frames 0x100..0x10E

// What the ICD says happens to one frame at the flight receiver.
typedef enum {
    MODEL_IGNORED = 0,  // outside 0x100..0x1FF
    MODEL_UNKNOWN_ID,
    MODEL_DLC,
    MODEL_CRC,
    MODEL_REPEATED,
    MODEL_WRONG_SEQUENCE,
    MODEL_BAD_VALUE,    // E2E good, an attitude vector part with |v|^2 > 1 + 1e-3
    MODEL_ACCEPTED,
    MODEL_VERDICTS,
} model_verdict_t;

typedef struct {
    int ref[MODEL_IDS];  // reference counter per ID, -1 before the first good frame
    unsigned max_delta;
} model_rx_t;

void model_reset(model_rx_t *m, unsigned max_delta);
// CRC-8/SAE-J1850 (table-driven) over [id >> 8, id & 0xFF, data[0..6]].
uint8_t model_crc(uint32_t id, const uint8_t data[8]);
// Verdict for one frame; updates the model's counters. *lost: frames lost before an accepted one.
model_verdict_t model_frame(model_rx_t *m, uint32_t id, uint8_t dlc, const uint8_t data[8], unsigned *lost);
const char *model_verdict_name(model_verdict_t v);

#endif
