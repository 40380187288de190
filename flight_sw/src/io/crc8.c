// CRC-8/SAE-J1850, bitwise: 9 bytes per frame make a 256-byte table not worth its flash.
#include "gnc/crc8.h"

uint8_t gnc_crc8_j1850(const uint8_t *data, size_t len)
{
    uint8_t crc = 0xFFU;
    for (size_t i = 0U; i < len; i++) {
        crc = (uint8_t)(crc ^ data[i]);
        for (unsigned bit = 0U; bit < 8U; bit++) {
            const uint8_t msb = (uint8_t)(crc & 0x80U);
            crc = (uint8_t)(crc << 1U);
            if (msb != 0U) {
                crc = (uint8_t)(crc ^ 0x1DU);
            }
        }
    }
    return (uint8_t)(crc ^ 0xFFU);
}
