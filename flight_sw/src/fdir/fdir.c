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
    c.cusum_threshold = 24.3;
    c.block_cycles = 8U;
    c.window_blocks = 16U;
    c.window_threshold_chi2 = 44.2;
    c.bias_torque_nm = 1.0e-3;
    c.misalign_frac = 0.005;
    c.confirm_cycles = 6U;
    c.off_confirm_cycles = 240U;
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
           (cfg->off_min_frac > 0.0) && nonneg(cfg->cusum_threshold) && (cfg->cusum_threshold > 0.0) &&
           (cfg->confirm_cycles >= 1U) && (cfg->off_confirm_cycles >= 1U) && (cfg->block_cycles >= 1U) &&
           (cfg->window_blocks >= 2U) && (cfg->window_blocks <= GNC_FDIR_BLOCKS_MAX) &&
           nonneg(cfg->window_threshold_chi2) && (cfg->window_threshold_chi2 > 0.0) && nonneg(cfg->bias_torque_nm) &&
           nonneg(cfg->misalign_frac);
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
    for (size_t j = 0U; j < NT; j++) {
        const double nj = gnc_v3_norm(st->tau_nm[j]);
        for (size_t k = 0U; k < NT; k++) {
            const double nk = gnc_v3_norm(st->tau_nm[k]);
            const bool same = (nj > 0.0) && (nk > 0.0) && (gnc_v3_dot(st->tau_nm[j], st->tau_nm[k]) > 0.9999 * nj * nk);
            st->parallel[j] = (uint16_t)(st->parallel[j] | (same ? (1U << k) : 0U));
        }
    }
    st->eff_c1 = geom->eff_c1;
    st->eff_c2 = geom->eff_c2;
    st->since_isolation = UINT32_MAX;
    st->blk_used = 1U;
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

// Every stuck-on window and every stuck-off CUSUM starts again (the evidence before an isolation was
// formed with the old valve set).
static void restart_windows(gnc_fdir_state_t *st)
{
    st->head = 0U;
    st->filled = 0U;
    for (size_t j = 0U; j < NT; j++) {
        st->cusum[j] = 0.0;
    }
    (void)memset(st->blk, 0, sizeof st->blk);
    st->blk_head = 0U;
    st->blk_used = 1U;
    st->blk_cycles = 0U;
    st->off_streak = 0U;
}

// Adds this period's residual to the block being filled (the window sum of the stuck-off test).
static void window_add(gnc_fdir_state_t *st, const double rw[3], const double var_imp[3],
                       const double delivered[NT])
{
    GNC_ASSERT(st->blk_head < GNC_FDIR_BLOCKS_MAX);
    if (st->blk[st->blk_head].periods == 0U) {
        st->blk[st->blk_head].first_cont = st->prev_formed;
    }
    st->blk[st->blk_head].starts += st->prev_formed ? 0U : 1U;
    st->blk[st->blk_head].periods++;
    for (size_t i = 0U; i < 3U; i++) {
        st->blk[st->blk_head].r[i] += rw[i];
        st->blk[st->blk_head].var_imp[i] += var_imp[i];
    }
    for (size_t j = 0U; j < NT; j++) {
        st->blk[st->blk_head].e_s[j] += delivered[j];
    }
}

// One cycle of the block ring: after block_cycles cycles the next block (the oldest) is cleared.
static void window_advance(const gnc_fdir_config_t *cfg, gnc_fdir_state_t *st)
{
    st->blk_cycles++;
    if (st->blk_cycles < cfg->block_cycles) {
        return;
    }
    st->blk_cycles = 0U;
    st->blk_head = (st->blk_head + 1U) % cfg->window_blocks;
    (void)memset(&st->blk[st->blk_head], 0, sizeof st->blk[st->blk_head]);
    st->blk_used = (st->blk_used < cfg->window_blocks) ? (st->blk_used + 1U) : cfg->window_blocks;
}

// The window-sum test of "thruster j delivered alpha of nothing" over the blocks in use: the rate
// residuals summed over the window, whose gyro noise telescopes to 2 sigma^2 per unbroken run of
// residuals (docs/fdir.md section 3). Returns (z - mu)^2 with z = N / sqrt(D) and mu the largest shift
// a bias_torque_nm torque makes (0 if z <= mu or nothing was commanded); *alpha = N / D; *e_ratio its
// on-time over that of the most used thruster with the same torque (the window sum cannot tell them apart).
typedef struct {
    double r[3];
    double var[3];
    double periods;
    double e_s[NT];  ///< delivered on-time per thruster in the window [s]
} window_sum_t;

static void window_total(const gnc_fdir_config_t *cfg, const gnc_fdir_state_t *st, window_sum_t *w)
{
    (void)memset(w, 0, sizeof *w);
    double segments = 0.0;
    const uint32_t oldest = (st->blk_head + cfg->window_blocks + 1U - st->blk_used) % cfg->window_blocks;
    for (uint32_t b = 0U; b < st->blk_used; b++) {
        const uint32_t k = (oldest + b) % cfg->window_blocks;
        for (size_t i = 0U; i < 3U; i++) {
            w->r[i] += st->blk[k].r[i];
            w->var[i] += st->blk[k].var_imp[i];
        }
        w->periods += (double)st->blk[k].periods;
        for (size_t j = 0U; j < NT; j++) {
            w->e_s[j] += st->blk[k].e_s[j];
        }
        segments += (double)st->blk[k].starts;
        segments += ((b == 0U) && st->blk[k].first_cont && (st->blk[k].periods > 0U)) ? 1.0 : 0.0;
    }
    for (size_t i = 0U; i < 3U; i++) {
        w->var[i] += 2.0 * cfg->gyro_sigma_radps * cfg->gyro_sigma_radps * segments;
        // each thruster's misalignment is fixed over the run: its error adds up over the window coherently
        for (size_t j = 0U; j < NT; j++) {
            const double m = cfg->misalign_frac * gnc_v3_norm(st->tau_nm[j]) * w->e_s[j] / cfg->inertia_kgm2[i];
            w->var[i] += m * m;
        }
    }
}

static double window_stat(const gnc_fdir_config_t *cfg, const gnc_fdir_state_t *st, const window_sum_t *w, uint32_t j,
                          double period, double *alpha, double *e_ratio)
{
    *alpha = 0.0;
    *e_ratio = 0.0;
    const double e = w->e_s[j];
    double e_max = 0.0;  // the most used thruster of the same torque
    for (uint32_t k = 0U; k < NT; k++) {
        e_max = ((((uint32_t)st->parallel[j] >> k) & 1U) != 0U) ? fmax(e_max, w->e_s[k]) : e_max;
    }
    if (!(e > 0.0)) {
        return 0.0;
    }
    *e_ratio = e / e_max;
    double n = 0.0;
    double d = 0.0;
    double shift = 0.0;
    for (size_t i = 0U; i < 3U; i++) {
        if (!(w->var[i] > 0.0)) {
            continue;
        }
        const double sig = -e * st->tau_nm[j][i] / cfg->inertia_kgm2[i];
        const double bias = cfg->bias_torque_nm * w->periods * period / cfg->inertia_kgm2[i];  // worst case
        n += sig * w->r[i] / w->var[i];
        d += sig * sig / w->var[i];
        shift += fabs(sig) * bias / w->var[i];
    }
    if (!(d > 0.0)) {
        return 0.0;
    }
    *alpha = n / d;
    const double excess = (n - shift) / sqrt(d);
    return (excess > 0.0) ? (excess * excess) : 0.0;
}

// Acts on a detection of thruster j of the given kind.
static void act(const gnc_fdir_config_t *cfg, gnc_fdir_state_t *st, uint32_t j, uint8_t kind, gnc_fdir_output_t *out)
{
    // a stuck-off isolation's evidence builds at the pace of the pulses: the wrong one of thrusters
    // with the same torque is found again only after as long
    const uint32_t confirm = (st->last_kind == (uint8_t)GNC_FDIR_STUCK_OFF) ? cfg->off_confirm_cycles : cfg->confirm_cycles;
    const bool recent = (st->iso_mask != 0U) && (st->since_isolation < confirm);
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
    const bool had_w = st->have_w;
    if (w_ok && had_w) {
        const double *inertia = cfg->inertia_kgm2;
        // commanded angular impulse and velocity change, and the per-axis noise variances
        double dw_pred[3] = {0.0, 0.0, 0.0};
        double dv_pred[3] = {0.0, 0.0, 0.0};
        double var_w[3];
        double var_v[3];
        double var_imp[3] = {0.0, 0.0, 0.0};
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
                var_imp[i] += (cfg->impulse_sigma_frac * a) * (cfg->impulse_sigma_frac * a);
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
        for (size_t i = 0U; i < 3U; i++) {
            st->counters.chi2_sum += rw[i] * rw[i] / var_w[i];
            st->counters.chi2_sum += use_v ? (rv[i] * rv[i] / var_v[i]) : 0.0;
        }
        st->counters.chi2_axes += use_v ? 6U : 3U;
        // this period's terms of every hypothesis: stuck-on into the ring, stuck-off into its CUSUM
        double *num = st->num[st->head];
        double *den = st->den[st->head];
        const uint32_t skip = (uint32_t)st->iso_mask | (uint32_t)st->tried_mask;
        const double a1 = 2.0 * cfg->off_min_frac;
        for (uint32_t j = 0U; j < NT; j++) {
            const double t = (double)in->on_ticks[j] * GNC_ALLOC_TICK_S;
            // stuck-on adds what a valve open all period delivers beyond the command; stuck-off removes the command
            const double k_on = period - delivered_s(cfg, st, t, period);
            const double k_off = -delivered[j];
            double n_on = 0.0;
            double d_on = 0.0;
            double n_off = 0.0;
            double d_off = 0.0;
            for (size_t i = 0U; i < 3U; i++) {
                const double u = st->tau_nm[j][i] / inertia[i];  // signature per second of thrust
                n_on += u * k_on * rw[i] / var_w[i];
                d_on += u * k_on * u * k_on / var_w[i];
                n_off += u * k_off * rw[i] / var_w[i];
                d_off += u * k_off * u * k_off / var_w[i];
                if (use_v) {
                    const double uv = st->f_n[j][i] / cfg->mass_kg;
                    n_on += uv * k_on * rv[i] / var_v[i];
                    d_on += uv * k_on * uv * k_on / var_v[i];
                    n_off += uv * k_off * rv[i] / var_v[i];
                    d_off += uv * k_off * uv * k_off / var_v[i];
                }
            }
            num[j] = n_on;
            den[j] = d_on;
            if ((((skip >> j) & 1U) == 0U) && (d_off > 0.0)) {
                // Page's CUSUM of the log-likelihood ratio (a1 loss against none); the clip only lowers it
                const double inc = (a1 * fmin(n_off, cfg->alpha_max * d_off)) - (0.5 * a1 * a1 * d_off);
                st->cusum[j] = fmax(0.0, st->cusum[j] + inc);
            }
        }
        window_add(st, rw, var_imp, delivered);
        st->head = (st->head + 1U) % cfg->window_cycles;
        st->filled = (st->filled < cfg->window_cycles) ? (st->filled + 1U) : cfg->window_cycles;
        st->counters.cycles_tested++;
        // the decision. Stuck-on hypotheses win over stuck-off ones: a stuck-on valve shows whatever is
        // commanded, and a stuck-off one of the opposite torque (fired by the rate loop against it) looks alike.
        uint32_t best_on = NT;
        double best_s = 0.0;
        uint32_t best_off = NT;
        double best_g = -1.0;
        bool off_window = false;  // a stuck-off candidate passed the window-sum test
        window_sum_t wsum;
        window_total(cfg, st, &wsum);
        for (uint32_t j = 0U; j < NT; j++) {
            if (((skip >> j) & 1U) != 0U) {
                continue;  // isolated, or cleared once already
            }
            double n = 0.0;
            double d = 0.0;
            for (uint32_t s = 0U; s < st->filled; s++) {
                n += st->num[s][j];
                d += st->den[s][j];
            }
            const double stat = (d > 0.0) ? ((n * n) / d) : 0.0;
            const double alpha = (d > 0.0) ? (n / d) : 0.0;
            out->stat_max = fmax(out->stat_max, stat);
            out->cusum_max = fmax(out->cusum_max, st->cusum[j]);
            // alpha beyond alpha_max is not this fault; parallel signatures tie: the earlier thruster keeps it
            const bool pass_on = (stat > cfg->threshold_chi2) && (alpha >= cfg->on_min_frac) &&
                                 (alpha <= cfg->alpha_max) && (d >= cfg->min_information);
            if (pass_on && (stat > best_s * (1.0 + 1e-9))) {
                best_s = stat;
                best_on = j;
            }
            // stuck-off: the window sum detects (sparse short pulses), the per-period CUSUM detects and
            // tells apart thrusters with the same torque (they tie on the window sum); a window-sum
            // candidate wins over a CUSUM-only one, the larger g among equals
            double aw = 0.0;
            double ratio = 0.0;
            const double zw = window_stat(cfg, st, &wsum, j, period, &aw, &ratio);
            out->window_max = fmax(out->window_max, zw);
            // single fault: the missing impulse must also be at least off_min_frac of the most used thruster
            // of this torque, or a mild loss of that one would pass for a large loss of a little used one
            const bool pass_w = (zw > cfg->window_threshold_chi2) && (aw >= cfg->off_min_frac) &&
                                (aw <= cfg->alpha_max) && (aw * ratio >= cfg->off_min_frac);
            const bool pass_g = st->cusum[j] > cfg->cusum_threshold;
            const bool better = (pass_w && !off_window) || ((pass_w == off_window) && (st->cusum[j] > best_g * (1.0 + 1e-9)));
            if ((pass_w || pass_g) && better) {
                best_g = st->cusum[j];
                best_off = j;
                off_window = off_window || pass_w;
            }
        }
        // A stuck-off candidate must persist for a stuck-on window: a stuck-on valve's alpha^ reaches 1
        // only when the window is full of stuck periods, while the window sum of an opposite-torque
        // thruster fired every other period can match one stuck period at once.
        st->off_streak = (best_off < NT) ? (st->off_streak + 1U) : 0U;
        if (best_on < NT) {
            act(cfg, st, best_on, (uint8_t)GNC_FDIR_STUCK_ON, out);
        } else if ((best_off < NT) && (st->off_streak >= cfg->window_cycles)) {
            act(cfg, st, best_off, (uint8_t)GNC_FDIR_STUCK_OFF, out);
        } else {
            st->counters.max_stat = fmax(st->counters.max_stat, out->stat_max);
            st->counters.max_cusum = fmax(st->counters.max_cusum, out->cusum_max);
            st->counters.max_window = fmax(st->counters.max_window, out->window_max);
        }
    }
    st->prev_formed = w_ok && had_w;
    window_advance(cfg, st);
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
