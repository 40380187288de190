// Unit tests: end-to-end protection (counter + CRC) round trip and every reject path.
#include <string.h>

#include "check.h"
#include "gnc/e2e.h"

void suite_e2e(void);

static void test_protect_check_round_trip_over_full_counter_cycle(void)
{
    gnc_e2e_rx_t rx;
    memset(&rx, 0, sizeof rx);
    unsigned ok = 0U;
    for (unsigned k = 0U; k < 40U; k++) {  // wraps 15 -> 0 twice
        uint8_t d[8] = {(uint8_t)k, 0xA5, 0x5A, 0x00, 0xFF, 0x10, 0x0F, 0x00};
        gnc_e2e_protect(0x105U, d, (uint8_t)(k + 7U));
        CHECK(gnc_e2e_counter(d) == ((k + 7U) & 0x0FU));
        CHECK((d[6] & 0x0FU) == 0x0FU);  // low nibble of byte 6 belongs to signals: untouched
        if (gnc_e2e_check(&rx, 0x105U, d) == GNC_E2E_OK) {
            ok++;
        }
    }
    CHECK(ok == 40U);
}

static void test_crc_covers_id_and_every_payload_bit(void)
{
    uint8_t d[8] = {1, 2, 3, 4, 5, 6, 0, 0};
    gnc_e2e_protect(0x101U, d, 3U);
    CHECK(gnc_e2e_crc(0x102U, d) != d[7]);  // same payload under another ID fails
    for (unsigned bit = 0U; bit < 56U; bit++) {
        gnc_e2e_rx_t rx;
        memset(&rx, 0, sizeof rx);
        uint8_t e[8];
        memcpy(e, d, sizeof e);
        e[bit / 8U] = (uint8_t)(e[bit / 8U] ^ (1U << (bit % 8U)));
        CHECK(gnc_e2e_check(&rx, 0x101U, e) == GNC_E2E_BAD_CRC);
        CHECK(!rx.synced);  // a bad frame never synchronises the counter
    }
}

static void test_counter_repeat_skip_and_resync(void)
{
    gnc_e2e_rx_t rx;
    memset(&rx, 0, sizeof rx);
    uint8_t d[8] = {0};
    gnc_e2e_protect(0x104U, d, 9U);
    CHECK(gnc_e2e_check(&rx, 0x104U, d) == GNC_E2E_OK);  // first frame synchronises
    CHECK(gnc_e2e_check(&rx, 0x104U, d) == GNC_E2E_BAD_COUNTER);  // repeat
    CHECK(gnc_e2e_check(&rx, 0x104U, d) == GNC_E2E_BAD_COUNTER);  // a repeat is always rejected
    gnc_e2e_protect(0x104U, d, 10U);
    CHECK(gnc_e2e_check(&rx, 0x104U, d) == GNC_E2E_OK);
    gnc_e2e_protect(0x104U, d, 13U);  // two frames lost
    CHECK(gnc_e2e_check(&rx, 0x104U, d) == GNC_E2E_BAD_COUNTER);
    gnc_e2e_protect(0x104U, d, 14U);  // resynchronised: one discontinuity costs one frame
    CHECK(gnc_e2e_check(&rx, 0x104U, d) == GNC_E2E_OK);
}

void suite_e2e(void)
{
    RUN_TEST(test_protect_check_round_trip_over_full_counter_cycle);
    RUN_TEST(test_crc_covers_id_and_every_payload_bit);
    RUN_TEST(test_counter_repeat_skip_and_resync);
}
