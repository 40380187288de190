// LUT allocation with PWM quantisation and minimum impulse bit (see gnc/alloc.h).
#include "gnc/alloc.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "gnc/gnc_assert.h"

static bool config_ok(const gnc_alloc_config_t *cfg)
{
    // 8191 ticks is the largest on-time the ICD can carry.
    return (cfg != NULL) && (cfg->pwm_period_s > 0.0) && (cfg->pwm_period_s <= (8191.0 * GNC_ALLOC_TICK_S)) &&
           (cfg->min_on_s >= 0.0) && (isfinite(cfg->min_on_s) != 0);
}

bool gnc_alloc_check(const gnc_alloc_table_t *table, const gnc_alloc_config_t *cfg)
{
    if ((table == NULL) || (table->pos == NULL) || (table->neg == NULL) || !config_ok(cfg)) {
        return false;
    }
    for (unsigned i = 0U; i < GNC_ALLOC_DOF; i++) {
        for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
            const double p = table->pos[i][j];
            const double n = table->neg[i][j];
            if (!((p >= 0.0) && (n >= 0.0) && (isfinite(p) != 0) && (isfinite(n) != 0))) {
                return false;
            }
        }
    }
    return true;
}

bool gnc_alloc_run(const gnc_alloc_table_t *table, const gnc_alloc_config_t *cfg,
                   const double tau[GNC_ALLOC_DOF], gnc_alloc_output_t *out)
{
    GNC_ASSERT((table != NULL) && (tau != NULL) && (out != NULL) && config_ok(cfg));
    memset(out, 0, sizeof *out);
    bool finite = true;
    double peak = 0.0;
    for (unsigned i = 0U; i < GNC_ALLOC_DOF; i++) {
        const double t = (isfinite(tau[i]) != 0) ? tau[i] : 0.0;
        finite = finite && (isfinite(tau[i]) != 0);
        const double (*row)[GNC_ALLOC_THRUSTERS] = (t >= 0.0) ? &table->pos[i] : &table->neg[i];
        for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
            out->duty[j] += fabs(t) * (*row)[j];
        }
    }
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        peak = fmax(peak, out->duty[j]);
    }
    out->scale = (peak > 1.0) ? (1.0 / peak) : 1.0;
    // Compare in ticks, with a little slack, so 5 ms is 40 ticks whatever the rounding of 5e-3/1.25e-4.
    const double max_ticks = floor((cfg->pwm_period_s / GNC_ALLOC_TICK_S) + 1e-9);
    const double min_ticks = ceil((cfg->min_on_s / GNC_ALLOC_TICK_S) - 1e-9);
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        out->duty[j] = fmin(1.0, out->duty[j] * out->scale);  // fmin: guards 1/peak*peak rounding above 1
        const double ticks = fmin(max_ticks, round((out->duty[j] * cfg->pwm_period_s) / GNC_ALLOC_TICK_S));
        if (ticks < min_ticks) {
            out->dropped = (uint8_t)(out->dropped + ((ticks > 0.0) ? 1U : 0U));
            out->on_ticks[j] = 0U;
        } else {
            out->on_ticks[j] = (uint16_t)ticks;
        }
    }
    return finite;
}
