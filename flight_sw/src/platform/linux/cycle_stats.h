/// @file cycle_stats.h
/// Cycle-time statistics in fixed memory: a histogram of 1 us bins up to 50 ms plus an overflow
/// bin, and the exact maximum. Percentiles are read from the histogram (1 us resolution).
#ifndef GNC_PLATFORM_CYCLE_STATS_H
#define GNC_PLATFORM_CYCLE_STATS_H

#include <stdint.h>

#define GNC_CYCLE_STATS_BINS 50000U  ///< 1 us bins: 0 .. 49 999 us; longer cycles go to the overflow bin.

typedef struct {
    uint32_t bins[GNC_CYCLE_STATS_BINS];
    uint32_t overflow;
    uint32_t count;
    uint64_t max_us;
} gnc_cycle_stats_t;

/// Clears the statistics.
void gnc_cycle_stats_reset(gnc_cycle_stats_t *s);
/// Adds one cycle duration [us].
void gnc_cycle_stats_add(gnc_cycle_stats_t *s, uint64_t us);
/// The p-th percentile (0 < p <= 100) [us]: the smallest bin value with at least p % of the
/// samples at or below it; the maximum if it falls in the overflow bin; 0 if there are no samples.
uint64_t gnc_cycle_stats_percentile(const gnc_cycle_stats_t *s, double p);

#endif
