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

// Duty per thruster for `tau`, uniformly scaled into [0, 1]. Returns false if a component was not finite.
static bool duties(const gnc_alloc_table_t *table, const double tau[GNC_ALLOC_DOF], gnc_alloc_output_t *out)
{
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
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        out->duty[j] = fmin(1.0, out->duty[j] * out->scale);  // fmin: guards 1/peak*peak rounding above 1
    }
    return finite;
}

// Compare in ticks, with a little slack, so 5 ms is 40 ticks whatever the rounding of 5e-3/1.25e-4.
static double max_ticks_of(const gnc_alloc_config_t *cfg)
{
    return floor((cfg->pwm_period_s / GNC_ALLOC_TICK_S) + 1e-9);
}

static double min_ticks_of(const gnc_alloc_config_t *cfg)
{
    return ceil((cfg->min_on_s / GNC_ALLOC_TICK_S) - 1e-9);
}

bool gnc_alloc_run(const gnc_alloc_table_t *table, const gnc_alloc_config_t *cfg,
                   const double tau[GNC_ALLOC_DOF], gnc_alloc_output_t *out)
{
    GNC_ASSERT((table != NULL) && (tau != NULL) && (out != NULL) && config_ok(cfg));
    const bool finite = duties(table, tau, out);
    const double max_ticks = max_ticks_of(cfg);
    const double min_ticks = min_ticks_of(cfg);
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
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

void gnc_alloc_carry_reset(gnc_alloc_carry_t *carry)
{
    GNC_ASSERT(carry != NULL);
    memset(carry, 0, sizeof *carry);
}

bool gnc_alloc_run_carry(const gnc_alloc_table_t *table, const gnc_alloc_config_t *cfg,
                         const double tau[GNC_ALLOC_DOF], gnc_alloc_carry_t *carry, gnc_alloc_output_t *out)
{
    GNC_ASSERT((table != NULL) && (tau != NULL) && (carry != NULL) && (out != NULL) && config_ok(cfg));
    const bool finite = duties(table, tau, out);
    const double max_ticks = max_ticks_of(cfg);
    const double min_ticks = min_ticks_of(cfg);
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        double *owed = &carry->owed_ticks[j];
        if (!(out->duty[j] > 0.0) || (isfinite(*owed) == 0)) {
            *owed = 0.0;  // not asked for this period: an old remainder must not fire against the new demand
            out->on_ticks[j] = 0U;
            continue;
        }
        const double want = ((out->duty[j] * cfg->pwm_period_s) / GNC_ALLOC_TICK_S) + *owed;
        double ticks = fmin(max_ticks, round(want));
        if (ticks < min_ticks) {
            ticks = 0.0;
            out->dropped = (uint8_t)(out->dropped + 1U);
        }
        out->on_ticks[j] = (uint16_t)ticks;
        // Bounded: a deferred pulse owes less than one minimum pulse; rounding owes at most half a
        // tick; impulse lost to saturation (want > max_ticks) is not carried.
        *owed = fmax(-0.5, fmin(want - ticks, fmax(min_ticks - 1e-9, 0.5)));
    }
    return finite;
}

// [B21] eq 26: eta = exp(-c1 / (1000 t_on + c2 / (1000 t_off))); 1 for continuous firing, 0 for no pulse.
static double efficiency(const gnc_alloc_geometry_t *geom, double t_on_s, double t_off_s)
{
    if (!(t_on_s > 0.0)) {
        return 0.0;
    }
    if (!(geom->eff_c1 > 0.0) || !(t_off_s > 0.0)) {
        return 1.0;  // ideal valve, or firing through the period (the off-term is infinite)
    }
    return exp(-geom->eff_c1 / ((1000.0 * t_on_s) + (geom->eff_c2 / (1000.0 * t_off_s))));
}

double gnc_alloc_efficiency(const gnc_alloc_geometry_t *geom, double t_on_s, double t_off_s)
{
    GNC_ASSERT(geom != NULL);
    return efficiency(geom, t_on_s, t_off_s);
}

void gnc_alloc_realised(const gnc_alloc_geometry_t *geom, const uint16_t on_ticks[GNC_ALLOC_THRUSTERS],
                        double period_s, double force_n[3], double torque_nm[3])
{
    GNC_ASSERT((geom != NULL) && (geom->position_m != NULL) && (geom->direction != NULL) &&
               (geom->force_n != NULL) && (on_ticks != NULL) && (force_n != NULL) && (torque_nm != NULL) &&
               (period_s > 0.0));
    for (unsigned k = 0U; k < 3U; k++) {
        force_n[k] = 0.0;
        torque_nm[k] = 0.0;
    }
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        const double t_on = (double)on_ticks[j] * GNC_ALLOC_TICK_S;
        const double f = (*geom->force_n) * efficiency(geom, t_on, period_s - t_on) * t_on / period_s;
        const double *p = geom->position_m[j];
        const double *d = geom->direction[j];
        force_n[0] += f * d[0];
        force_n[1] += f * d[1];
        force_n[2] += f * d[2];
        torque_nm[0] += f * ((p[1] * d[2]) - (p[2] * d[1]));
        torque_nm[1] += f * ((p[2] * d[0]) - (p[0] * d[2]));
        torque_nm[2] += f * ((p[0] * d[1]) - (p[1] * d[0]));
    }
}
