// Unit tests: CRC-8/SAE-J1850 against its catalogue check value and hand-computed vectors.
#include <stdint.h>

#include "check.h"
#include "gnc/crc8.h"

void suite_crc8(void);

static void test_check_value(void)
{
    const uint8_t s[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    CHECK(gnc_crc8_j1850(s, sizeof s) == 0x4BU);  // reveng catalogue: CRC-8/SAE-J1850 check
}

static void test_empty_and_single_bytes(void)
{
    CHECK(gnc_crc8_j1850(NULL, 0U) == 0x00U);  // init 0xFF xor out 0xFF
    const uint8_t zero = 0x00U;
    const uint8_t ff = 0xFFU;
    // Worked by hand: 0xFF^0x00 = 0xFF shifted 8 times with poly 0x1D -> 0xC4, ^0xFF = 0x3B.
    CHECK(gnc_crc8_j1850(&zero, 1U) == 0x3BU);
    CHECK(gnc_crc8_j1850(&ff, 1U) == 0xFFU);  // 0xFF^0xFF = 0 -> register 0 -> out 0xFF
}

static void test_detects_every_single_bit_flip(void)
{
    uint8_t buf[9] = {0x01, 0x00, 0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC, 0xDE};
    const uint8_t ref = gnc_crc8_j1850(buf, sizeof buf);
    unsigned undetected = 0U;
    for (unsigned i = 0U; i < 72U; i++) {
        buf[i / 8U] = (uint8_t)(buf[i / 8U] ^ (1U << (i % 8U)));
        if (gnc_crc8_j1850(buf, sizeof buf) == ref) {
            undetected++;
        }
        buf[i / 8U] = (uint8_t)(buf[i / 8U] ^ (1U << (i % 8U)));
    }
    CHECK(undetected == 0U);
}

void suite_crc8(void)
{
    RUN_TEST(test_check_value);
    RUN_TEST(test_empty_and_single_bytes);
    RUN_TEST(test_detects_every_single_bit_flip);
}
