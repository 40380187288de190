// Thruster failure detection and isolation (see gnc/fdir.h).
#include "gnc/fdir.h"

#include <math.h>
#include <string.h>

#include "gnc/gnc_assert.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"
#include "thruster_lut.h"
#include "thruster_lut_failed.h"

#define NT GNC_ALLOC_THRUSTERS

gnc_fdir_config_t gnc_fdir_config_default(void)
{
    gnc_fdir_config_t c;
    (void)memset(&c, 0, sizeof c);
    c.inertia_kgm2[0] = 1100.0;  // vehicle file (heracles_lae.yaml), as the SDRE's
    c.inertia_kgm2[1] = 600.0;
    c.inertia_kgm2[2] = 600.0;
    c.mass_kg = 1000.0;
    c.gyro_sigma_radps = 3.0e-5;
    c.vel_sigma_mps = 0.0;
    c.impulse_sigma_frac = 0.1;
    c.dist_torque_nm = 0.05;
    c.min_off_s = 0.010;
    c.window_cycles = 4U;
    c.threshold_chi2 = 42.9;
    c.on_min_frac = 0.8;
    c.off_min_frac = 0.5;
    c.alpha_max = 1.5;
    c.min_information = 100.0;
    c.confirm_cycles = 6U;
    return c;
}

static bool nonneg(double v)
{
    return (isfinite(v) != 0) && (v >= 0.0);
}

bool gnc_fdir_config_ok(const gnc_fdir_config_t *cfg)
{
    if (cfg == NULL) {
        return false;
    }
    for (size_t i = 0U; i < 3U; i++) {
        if (!nonneg(cfg->inertia_kgm2[i]) || !(cfg->inertia_kgm2[i] > 0.0)) {
            return false;
        }
    }
    return nonneg(cfg->mass_kg) && (cfg->mass_kg > 0.0) && nonneg(cfg->gyro_sigma_radps) &&
           (cfg->gyro_sigma_radps > 0.0) && nonneg(cfg->vel_sigma_mps) && nonneg(cfg->impulse_sigma_frac) &&
           nonneg(cfg->dist_torque_nm) && nonneg(cfg->min_off_s) && (cfg->window_cycles >= 1U) &&
           (cfg->window_cycles <= GNC_FDIR_WINDOW_MAX) && nonneg(cfg->threshold_chi2) && (cfg->threshold_chi2 > 0.0) &&
           nonneg(cfg->on_min_frac) && nonneg(cfg->off_min_frac) && nonneg(cfg->alpha_max) &&
           (cfg->alpha_max > fmax(cfg->on_min_frac, cfg->off_min_frac)) && nonneg(cfg->min_information) &&
           (cfg->confirm_cycles >= 1U);
}

void gnc_fdir_reset(gnc_fdir_state_t *st, const gnc_alloc_geometry_t *geom)
{
    GNC_ASSERT((st != NULL) && (geom != NULL));
    (void)memset(st, 0, sizeof *st);
    const double f = *geom->force_n;
    for (size_t j = 0U; j < NT; j++) {
        const double *p = geom->position_m[j];
        const double *d = geom->direction[j];
        double t[3];
        gnc_v3_cross(p, d, t);
        gnc_v3_scale(t, f, st->tau_nm[j]);
        gnc_v3_scale(d, f, st->f_n[j]);
    }
    st->eff_c1 = geom->eff_c1;
    st->eff_c2 = geom->eff_c2;
    st->since_isolation = UINT32_MAX;
}

gnc_fdir_counters_t gnc_fdir_counters(const gnc_fdir_state_t *st)
{
    GNC_ASSERT(st != NULL);
    return st->counters;
}

static const gnc_alloc_table_t nominal_table = {gnc_thruster_lut_pos, gnc_thruster_lut_neg};

#define FAILED_TABLE(f) {gnc_thruster_lut_failed_pos[f], gnc_thruster_lut_failed_neg[f]}
static const gnc_alloc_table_t failed_tables[NT] = {
    FAILED_TABLE(0),  FAILED_TABLE(1),  FAILED_TABLE(2),  FAILED_TABLE(3),  FAILED_TABLE(4),  FAILED_TABLE(5),
    FAILED_TABLE(6),  FAILED_TABLE(7),  FAILED_TABLE(8),  FAILED_TABLE(9),  FAILED_TABLE(10), FAILED_TABLE(11),
    FAILED_TABLE(12), FAILED_TABLE(13), FAILED_TABLE(14), FAILED_TABLE(15)};

const gnc_alloc_table_t *gnc_fdir_table(uint16_t iso_mask)
{
    if (iso_mask == 0U) {
        return &nominal_table;
    }
    for (uint32_t f = 0U; f < NT; f++) {
        if (iso_mask == (uint16_t)(1U << f)) {
            return &failed_tables[f];
        }
    }
    return NULL;
}

// The impulse [N s per N of thrust, i.e. s] the valve of one thruster delivers over the period
// for on-time t: eq 26 efficiency, continuous firing within min_off_s of the period.
static double delivered_s(const gnc_fdir_config_t *cfg, const gnc_fdir_state_t *st, double t, double period)
{
    if (!(t > 0.0)) {
        return 0.0;
    }
    if (t >= period - cfg->min_off_s) {
        return period;
    }
    const gnc_alloc_geometry_t g = {NULL, NULL, NULL, st->eff_c1, st->eff_c2};
    return gnc_alloc_efficiency(&g, t, period - t) * t;
}

static void restart_windows(gnc_fdir_state_t *st)
{
    st->head = 0U;
    st->filled = 0U;
}

// Acts on a detection of hypothesis h (thruster h % NT, kind by h / NT).
static void act(const gnc_fdir_config_t *cfg, gnc_fdir_state_t *st, uint32_t h, gnc_fdir_output_t *out)
{
    const uint32_t j = h % NT;
    const uint8_t kind = (h < NT) ? (uint8_t)GNC_FDIR_STUCK_ON : (uint8_t)GNC_FDIR_STUCK_OFF;
    const bool recent = (st->iso_mask != 0U) && (st->since_isolation < cfg->confirm_cycles);
    if ((st->iso_mask != 0U) && !recent) {
        st->counters.ignored++;  // single fault: a confirmed isolation stays
        return;
    }
    if (st->iso_mask != 0U) {
        st->tried_mask = (uint16_t)(st->tried_mask | st->iso_mask);  // it was not that one: reopen it
        st->counters.swaps++;
    }
    st->iso_mask = (uint16_t)(1U << j);
    st->last_kind = kind;
    st->last_thruster = (uint8_t)j;
    st->since_isolation = 0U;
    st->counters.detections++;
    st->counters.last_cycle = st->cycle;
    out->changed = true;
    restart_windows(st);
}

void gnc_fdir_update(const gnc_fdir_config_t *cfg, gnc_fdir_state_t *st, const gnc_fdir_input_t *in,
                     gnc_fdir_output_t *out)
{
    GNC_ASSERT((cfg != NULL) && (st != NULL) && (in != NULL) && (out != NULL));
    GNC_ASSERT(gnc_fdir_config_ok(cfg));
    (void)memset(out, 0, sizeof *out);
    st->cycle++;
    st->since_isolation = (st->since_isolation < UINT32_MAX) ? (st->since_isolation + 1U) : UINT32_MAX;
    const double period = in->period_s;
    const bool w_ok = in->rate_valid && gnc_v3_is_finite(in->w_c_i_radps) && (period > 0.0);
    double v_body[3] = {0.0, 0.0, 0.0};
    const bool v_ok = in->vel_valid && (cfg->vel_sigma_mps > 0.0) && gnc_v3_is_finite(in->v_mps);
    if (v_ok) {
        gnc_q_rotate(in->q_c_l, in->v_mps, v_body);  // LVLH -> body
    }
    if (w_ok && st->have_w) {
        const double *inertia = cfg->inertia_kgm2;
        // commanded angular impulse and velocity change, and the per-axis noise variances
        double dw_pred[3] = {0.0, 0.0, 0.0};
        double dv_pred[3] = {0.0, 0.0, 0.0};
        double var_w[3];
        double var_v[3];
        double delivered[NT];
        for (size_t i = 0U; i < 3U; i++) {
            const double dist = cfg->dist_torque_nm * period / inertia[i];
            var_w[i] = (4.0 * cfg->gyro_sigma_radps * cfg->gyro_sigma_radps) + (dist * dist);
            var_v[i] = 4.0 * cfg->vel_sigma_mps * cfg->vel_sigma_mps;
        }
        for (size_t j = 0U; j < NT; j++) {
            const double t = (double)in->on_ticks[j] * GNC_ALLOC_TICK_S;
            delivered[j] = ((((uint32_t)st->iso_mask) >> j) & 1U) != 0U ? 0.0 : delivered_s(cfg, st, t, period);
            for (size_t i = 0U; i < 3U; i++) {
                const double a = st->tau_nm[j][i] * delivered[j] / inertia[i];
                const double b = st->f_n[j][i] * delivered[j] / cfg->mass_kg;
                dw_pred[i] += a;
                dv_pred[i] += b;
                var_w[i] += (cfg->impulse_sigma_frac * a) * (cfg->impulse_sigma_frac * a);
                var_v[i] += (cfg->impulse_sigma_frac * b) * (cfg->impulse_sigma_frac * b);
            }
        }
        const double *w = st->w_prev;
        const double jw[3] = {inertia[0] * w[0], inertia[1] * w[1], inertia[2] * w[2]};
        double gyro[3];
        gnc_v3_cross(w, jw, gyro);
        double rw[3];
        double rv[3] = {0.0, 0.0, 0.0};
        for (size_t i = 0U; i < 3U; i++) {
            rw[i] = in->w_c_i_radps[i] - w[i] - dw_pred[i] + (gyro[i] * period / inertia[i]);
            rv[i] = (v_ok && st->have_v) ? (v_body[i] - st->v_prev_body[i] - dv_pred[i]) : 0.0;
        }
        const bool use_v = v_ok && st->have_v;
        // this period's GLRT terms of every hypothesis, into the ring
        double *num = st->num[st->head];
        double *den = st->den[st->head];
        for (uint32_t h = 0U; h < GNC_FDIR_HYPOTHESES; h++) {
            const uint32_t j = h % NT;
            const double t = (double)in->on_ticks[j] * GNC_ALLOC_TICK_S;
            // stuck-on adds what a valve open all period delivers beyond the command; stuck-off removes the command
            const double k = (h < NT) ? (period - delivered_s(cfg, st, t, period)) : -delivered[j];
            double n = 0.0;
            double d = 0.0;
            for (size_t i = 0U; i < 3U; i++) {
                const double s = st->tau_nm[j][i] * k / inertia[i];
                n += s * rw[i] / var_w[i];
                d += s * s / var_w[i];
                if (use_v) {
                    const double sv = st->f_n[j][i] * k / cfg->mass_kg;
                    n += sv * rv[i] / var_v[i];
                    d += sv * sv / var_v[i];
                }
            }
            num[h] = n;
            den[h] = d;
        }
        st->head = (st->head + 1U) % cfg->window_cycles;
        st->filled = (st->filled < cfg->window_cycles) ? (st->filled + 1U) : cfg->window_cycles;
        st->counters.cycles_tested++;
        // the window statistics and the decision
        // Stuck-on hypotheses win over stuck-off ones: a stuck-on valve shows whatever is commanded,
        // and a stuck-off one of the opposite torque (fired by the rate loop against it) looks alike.
        uint32_t best = GNC_FDIR_HYPOTHESES;
        double best_s = 0.0;
        uint32_t best_off = GNC_FDIR_HYPOTHESES;
        double best_off_s = 0.0;
        for (uint32_t h = 0U; h < GNC_FDIR_HYPOTHESES; h++) {
            const uint32_t j = h % NT;
            if (((((uint32_t)st->iso_mask | (uint32_t)st->tried_mask) >> j) & 1U) != 0U) {
                continue;  // isolated, or cleared once already
            }
            double n = 0.0;
            double d = 0.0;
            for (uint32_t s = 0U; s < st->filled; s++) {
                n += st->num[s][h];
                d += st->den[s][h];
            }
            const double stat = (d > 0.0) ? ((n * n) / d) : 0.0;
            out->stat_max = fmax(out->stat_max, stat);
            const double alpha = (d > 0.0) ? (n / d) : 0.0;
            const double amin = (h < NT) ? cfg->on_min_frac : cfg->off_min_frac;
            // alpha beyond alpha_max is not this fault (a stuck-off valve cannot remove more than it was
            // commanded); parallel signatures tie on S: the earlier hypothesis (stuck-on first) keeps it
            const bool pass = (stat > cfg->threshold_chi2) && (alpha >= amin) && (alpha <= cfg->alpha_max) &&
                              (d >= cfg->min_information);
            if (pass && (h < NT) && (stat > best_s * (1.0 + 1e-9))) {
                best_s = stat;
                best = h;
            } else if (pass && (h >= NT) && (stat > best_off_s * (1.0 + 1e-9))) {
                best_off_s = stat;
                best_off = h;
            } else {
                // not a candidate
            }
        }
        best = (best < GNC_FDIR_HYPOTHESES) ? best : best_off;
        if (best < GNC_FDIR_HYPOTHESES) {
            act(cfg, st, best, out);
        } else {
            st->counters.max_stat = fmax(st->counters.max_stat, out->stat_max);
        }
    }
    if (w_ok) {
        gnc_v3_copy(in->w_c_i_radps, st->w_prev);
    }
    st->have_w = w_ok;
    if (v_ok) {
        gnc_v3_copy(v_body, st->v_prev_body);
    }
    st->have_v = v_ok;
    out->iso_mask = st->iso_mask;
    out->kind = st->last_kind;
    out->thruster = st->last_thruster;
}
