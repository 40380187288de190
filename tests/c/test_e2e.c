// Unit tests: end-to-end protection (counter + CRC) round trip, the counter window and every reject path.
#include <string.h>

#include "check.h"
#include "gnc/e2e.h"

void suite_e2e(void);

static const uint32_t ID = 0x104U;

// Protects a payload with `counter` and checks it with window `max_delta`; *lost gets the lost count.
static gnc_e2e_result_t send(gnc_e2e_rx_t *rx, uint8_t max_delta, uint8_t counter, uint8_t *lost)
{
    uint8_t d[8] = {counter, 0x11, 0x22, 0x33, 0x44, 0x55, 0x06, 0x00};
    gnc_e2e_protect(ID, d, counter);
    return gnc_e2e_check(rx, max_delta, ID, d, lost);
}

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
        uint8_t lost = 99U;
        if ((gnc_e2e_check(&rx, GNC_E2E_MAX_DELTA, 0x105U, d, &lost) == GNC_E2E_OK) && (lost == 0U)) {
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
        uint8_t lost = 0U;
        CHECK(gnc_e2e_check(&rx, GNC_E2E_MAX_DELTA, 0x101U, e, &lost) == GNC_E2E_BAD_CRC);
        CHECK(!rx.synced);  // a bad frame never synchronises the counter
    }
}

static void test_one_lost_frame_costs_exactly_one(void)
{
    gnc_e2e_rx_t rx;
    memset(&rx, 0, sizeof rx);
    uint8_t lost = 0U;
    unsigned accepted = 0U;
    unsigned lost_sum = 0U;
    for (unsigned k = 0U; k < 64U; k++) {
        if ((k % 5U) == 2U) {
            continue;  // every fifth frame never arrives
        }
        const gnc_e2e_result_t r = send(&rx, GNC_E2E_MAX_DELTA, (uint8_t)(k & 0x0FU), &lost);
        CHECK(gnc_e2e_accepted(r));
        CHECK(r == ((lost == 0U) ? GNC_E2E_OK : GNC_E2E_OK_SOME_LOST));
        accepted += gnc_e2e_accepted(r) ? 1U : 0U;
        lost_sum += lost;
    }
    CHECK(accepted == 64U - 13U);  // 13 frames dropped (k = 2, 7, ..., 62), none rejected
    CHECK(lost_sum == 13U);
}

static void test_repeat_is_rejected_and_changes_nothing(void)
{
    gnc_e2e_rx_t rx;
    memset(&rx, 0, sizeof rx);
    uint8_t lost = 0U;
    CHECK(send(&rx, GNC_E2E_MAX_DELTA, 9U, &lost) == GNC_E2E_OK);  // first frame synchronises
    CHECK(send(&rx, GNC_E2E_MAX_DELTA, 9U, &lost) == GNC_E2E_REPEATED);
    CHECK(send(&rx, GNC_E2E_MAX_DELTA, 9U, &lost) == GNC_E2E_REPEATED);  // a repeat is always rejected
    CHECK(rx.last == 9U && lost == 0U);
    CHECK(send(&rx, GNC_E2E_MAX_DELTA, 10U, &lost) == GNC_E2E_OK && lost == 0U);  // no loss counted
}

// Every delta from one reference, with the default window: the ICD's table (docs/icd.md).
static void test_every_delta_and_resynchronisation(void)
{
    for (unsigned delta = 0U; delta < 16U; delta++) {
        gnc_e2e_rx_t rx;
        memset(&rx, 0, sizeof rx);
        uint8_t lost = 0U;
        const uint8_t ref = 14U;  // the jumps wrap through 15 -> 0
        const uint8_t c = (uint8_t)((ref + delta) & 0x0FU);
        CHECK(send(&rx, GNC_E2E_MAX_DELTA, ref, &lost) == GNC_E2E_OK);
        const gnc_e2e_result_t r = send(&rx, GNC_E2E_MAX_DELTA, c, &lost);
        if (delta == 0U) {
            CHECK(r == GNC_E2E_REPEATED && rx.last == ref);
        } else if (delta == 1U) {
            CHECK(r == GNC_E2E_OK && lost == 0U);
        } else if (delta <= GNC_E2E_MAX_DELTA) {
            CHECK(r == GNC_E2E_OK_SOME_LOST && lost == (uint8_t)(delta - 1U));
        } else {
            CHECK(r == GNC_E2E_WRONG_SEQUENCE && lost == 0U);
            CHECK(rx.last == c);  // resynchronised to the rejected frame ...
            CHECK(send(&rx, GNC_E2E_MAX_DELTA, c, &lost) == GNC_E2E_REPEATED);  // ... so it cannot repeat
            CHECK(send(&rx, GNC_E2E_MAX_DELTA, (uint8_t)(c + 1U), &lost) == GNC_E2E_OK);  // next accepted
        }
    }
}

static void test_window_is_configurable(void)
{
    gnc_e2e_rx_t rx;
    memset(&rx, 0, sizeof rx);
    uint8_t lost = 0U;
    // Window 1: any gap costs the next frame too (strict sequence).
    CHECK(send(&rx, 1U, 0U, &lost) == GNC_E2E_OK);
    CHECK(send(&rx, 1U, 2U, &lost) == GNC_E2E_WRONG_SEQUENCE);
    CHECK(send(&rx, 1U, 3U, &lost) == GNC_E2E_OK);
    // The widest window: 6 lost are accepted, 7 lost are not.
    CHECK(send(&rx, GNC_E2E_MAX_DELTA_LIMIT, 10U, &lost) == GNC_E2E_OK_SOME_LOST && lost == 6U);
    CHECK(send(&rx, GNC_E2E_MAX_DELTA_LIMIT, 2U, &lost) == GNC_E2E_WRONG_SEQUENCE);  // delta 8
    CHECK(GNC_E2E_MAX_DELTA >= 1U && GNC_E2E_MAX_DELTA <= GNC_E2E_MAX_DELTA_LIMIT);
}

void suite_e2e(void)
{
    RUN_TEST(test_protect_check_round_trip_over_full_counter_cycle);
    RUN_TEST(test_crc_covers_id_and_every_payload_bit);
    RUN_TEST(test_one_lost_frame_costs_exactly_one);
    RUN_TEST(test_repeat_is_rejected_and_changes_nothing);
    RUN_TEST(test_every_delta_and_resynchronisation);
    RUN_TEST(test_window_is_configurable);
}
