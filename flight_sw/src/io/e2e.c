// End-to-end protection: rolling counter and CRC-8 over ID and payload (see gnc/e2e.h).
#include "gnc/e2e.h"

#include <stddef.h>

#include "gnc/crc8.h"
#include "gnc/gnc_assert.h"

uint8_t gnc_e2e_crc(uint32_t id, const uint8_t data[GNC_E2E_PAYLOAD])
{
    uint8_t buf[9];
    buf[0] = (uint8_t)((id >> 8U) & 0xFFU);
    buf[1] = (uint8_t)(id & 0xFFU);
    for (size_t i = 0U; i < 7U; i++) {
        buf[2U + i] = data[i];
    }
    return gnc_crc8_j1850(buf, sizeof buf);
}

uint8_t gnc_e2e_counter(const uint8_t data[GNC_E2E_PAYLOAD])
{
    return (uint8_t)((data[6] >> 4U) & 0x0FU);
}

void gnc_e2e_protect(uint32_t id, uint8_t data[GNC_E2E_PAYLOAD], uint8_t counter)
{
    GNC_ASSERT(data != NULL);
    data[6] = (uint8_t)((data[6] & 0x0FU) | ((counter & 0x0FU) << 4U));
    data[7] = gnc_e2e_crc(id, data);
}

bool gnc_e2e_accepted(gnc_e2e_result_t result)
{
    return (result == GNC_E2E_OK) || (result == GNC_E2E_OK_SOME_LOST);
}

gnc_e2e_result_t gnc_e2e_check(gnc_e2e_rx_t *rx, uint8_t max_delta, uint32_t id,
                               const uint8_t data[GNC_E2E_PAYLOAD], uint8_t *lost)
{
    GNC_ASSERT((rx != NULL) && (data != NULL) && (lost != NULL));
    GNC_ASSERT((max_delta >= 1U) && (max_delta <= GNC_E2E_MAX_DELTA_LIMIT));
    *lost = 0U;
    if (gnc_e2e_crc(id, data) != data[7]) {
        return GNC_E2E_BAD_CRC;
    }
    const uint8_t c = gnc_e2e_counter(data);
    if (!rx->synced) {
        rx->last = c;
        rx->synced = true;
        return GNC_E2E_OK;
    }
    const uint8_t delta = (uint8_t)((uint8_t)(c - rx->last) & 0x0FU);
    if (delta == 0U) {
        return GNC_E2E_REPEATED;
    }
    rx->last = c;  // accepted, or out of the window: either way the new reference
    if (delta > max_delta) {
        return GNC_E2E_WRONG_SEQUENCE;
    }
    *lost = (uint8_t)(delta - 1U);
    return (delta == 1U) ? GNC_E2E_OK : GNC_E2E_OK_SOME_LOST;
}
