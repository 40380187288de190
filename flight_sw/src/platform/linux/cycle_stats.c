// Fixed-memory cycle-time histogram (see cycle_stats.h).
#include "platform/linux/cycle_stats.h"

#include <math.h>
#include <string.h>

void gnc_cycle_stats_reset(gnc_cycle_stats_t *s)
{
    memset(s, 0, sizeof *s);
}

void gnc_cycle_stats_add(gnc_cycle_stats_t *s, uint64_t us)
{
    if (us < GNC_CYCLE_STATS_BINS) {
        s->bins[us]++;
    } else {
        s->overflow++;
    }
    s->count++;
    if (us > s->max_us) {
        s->max_us = us;
    }
}

uint64_t gnc_cycle_stats_percentile(const gnc_cycle_stats_t *s, double p)
{
    if (s->count == 0U) {
        return 0U;
    }
    const double want = ceil((p / 100.0) * (double)s->count);  // rank of the sample, 1-based
    uint64_t seen = 0U;
    for (uint32_t b = 0U; b < GNC_CYCLE_STATS_BINS; b++) {
        seen += s->bins[b];
        if ((double)seen >= want) {
            return b;
        }
    }
    return s->max_us;
}
