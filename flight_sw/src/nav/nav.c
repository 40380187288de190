// Relative navigation: measurement validation and the 6-state Kalman filter (see gnc/nav.h).
#include "gnc/nav.h"

#include <math.h>
#include <string.h>

#include "gnc/gnc_assert.h"
#include "gnc/mat.h"
#include "vehicle_params.h"

#define NX GNC_NAV_NX

// Ground-simulator normalisation (seed notes 1.2): G (M_e + M_m) = n^2 a^3 in SI, split by mu.
#define NAV_MU 1.215e-2
#define NAV_N_RADPS 2.661699e-6
#define NAV_A_M 3.844e8

static void suite_set(gnc_nav_suite_config_t *s, double rmin, double rmax, double floor_m, double frac,
                      double quad)
{
    s->range_min_m = rmin;
    s->range_max_m = rmax;
    s->pos_floor_m = floor_m;
    s->pos_frac = frac;
    s->pos_quad_per_m = quad;
    s->vel_floor_mps = 1e-4;
    s->vel_per_s = GNC_VEHICLE_VELOCITY_NOISE_SIGMA_PER_S * 1.7320508075688772;  // |position error| (3 axes), eq 23
}

gnc_nav_config_t gnc_nav_config_default(void)
{
    gnc_nav_config_t c;
    (void)memset(&c, 0, sizeof(c));
    suite_set(&c.suite[GNC_SUITE_NONE], 0.0, 0.0, 1.0, 0.0, 0.0);
    // NAC lateral error: a fraction of the target's size (100 % of 5 m).
    const double nac_lateral_m = GNC_VEHICLE_FAR_LATERAL_FRAC_OF_SIZE * GNC_VEHICLE_TARGET_LENGTH_M;
    // ISL: 3 % R along the line of sight, NAC lateral.
    suite_set(&c.suite[GNC_SUITE_ISL], 1000.0, 120000.0, nac_lateral_m, GNC_VEHICLE_ISL_RANGE_SIGMA_FRAC, 0.0);
    // NAC: eq 20 range error 0.5 ang_px/(2 alpha1) R with alpha1 = L/(2R): 0.5 ang_px/L R^2 = 5e-6 R^2
    // (uniform: /sqrt 3), lateral as above.
    suite_set(&c.suite[GNC_SUITE_NAC], 50.0, 25000.0, nac_lateral_m, 0.0,
              (0.5 * GNC_VEHICLE_ANG_PX_RAD / GNC_VEHICLE_TARGET_LENGTH_M) / 1.7320508075688772);
    // WAC: 2 % R range (its 0.2 % R lateral is inside that).
    suite_set(&c.suite[GNC_SUITE_WAC], 1.0, 3000.0, 0.005, GNC_VEHICLE_WAC_RANGE_SIGMA_FRAC, 0.0);
    // Docking camera: its own per-axis model; the gate leaves 20 % for its range noise.
    suite_set(&c.dcam, 0.5, 1.2 * GNC_VEHICLE_DCAM_MAX_RANGE_M, GNC_VEHICLE_DCAM_POS_FLOOR_M, GNC_VEHICLE_DCAM_POS_FRAC,
              0.0);
    const double gm = NAV_N_RADPS * NAV_N_RADPS * NAV_A_M * NAV_A_M * NAV_A_M;
    c.gm_moon_m3s2 = NAV_MU * gm;
    c.gm_earth_m3s2 = (1.0 - NAV_MU) * gm;
    c.q_acc_psd = 1e-12;
    c.thrust_sigma_frac = 0.05;
    c.gate_chi2 = 16.27;
    c.vel_init_sigma_mps = 1.0;
    c.dt_sub_max_s = 1.0;
    c.dt_max_s = 8.0;
    c.stale_s = 10.0;
    c.reacquire_rejects = 20U;
    return c;
}

static bool pos_finite(double v)
{
    return isfinite(v) && (v >= 0.0);
}

bool gnc_nav_config_ok(const gnc_nav_config_t *cfg)
{
    if (cfg == NULL) {
        return false;
    }
    bool ok = true;
    for (size_t s = 1U; s <= (size_t)GNC_SUITE_COUNT; s++) {
        const gnc_nav_suite_config_t *sc = (s < (size_t)GNC_SUITE_COUNT) ? &cfg->suite[s] : &cfg->dcam;
        ok = ok && pos_finite(sc->range_min_m) && isfinite(sc->range_max_m) && (sc->range_max_m > sc->range_min_m);
        ok = ok && (sc->pos_floor_m > 0.0) && isfinite(sc->pos_floor_m) && pos_finite(sc->pos_frac);
        ok = ok && pos_finite(sc->pos_quad_per_m) && (sc->vel_floor_mps > 0.0) && isfinite(sc->vel_floor_mps);
        ok = ok && pos_finite(sc->vel_per_s);
    }
    ok = ok && (cfg->gm_moon_m3s2 > 0.0) && isfinite(cfg->gm_moon_m3s2);
    ok = ok && (cfg->gm_earth_m3s2 > 0.0) && isfinite(cfg->gm_earth_m3s2);
    ok = ok && pos_finite(cfg->q_acc_psd) && pos_finite(cfg->thrust_sigma_frac);
    ok = ok && (cfg->gate_chi2 > 0.0) && isfinite(cfg->gate_chi2);
    ok = ok && (cfg->vel_init_sigma_mps > 0.0) && isfinite(cfg->vel_init_sigma_mps);
    ok = ok && (cfg->dt_sub_max_s > 0.0) && isfinite(cfg->dt_sub_max_s);
    ok = ok && (cfg->dt_max_s > 0.0) && (cfg->dt_max_s <= cfg->dt_sub_max_s * (double)NAV_SUBSTEPS_MAX);
    ok = ok && (cfg->stale_s > 0.0) && isfinite(cfg->stale_s);
    return ok;
}

void gnc_nav_reset(gnc_nav_state_t *st)
{
    GNC_ASSERT(st != NULL);
    (void)memset(st, 0, sizeof(*st));
    st->suite = (uint8_t)GNC_SUITE_NONE;
}

gnc_nav_counters_t gnc_nav_counters(const gnc_nav_state_t *st)
{
    GNC_ASSERT(st != NULL);
    return st->counters;
}

// out += s * (I - 3 u u') / |u|^3 with the sign convention of the gravity-gradient term.
static bool add_gravity_gradient(double a21[9], const double u[3], double gm)
{
    const double n2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    if (!(n2 > 1.0) || !isfinite(n2)) {
        return false;  // a target at the primary's centre is a corrupt ephemeris
    }
    const double k = gm / (n2 * sqrt(n2));
    for (size_t i = 0U; i < 3U; i++) {
        for (size_t j = 0U; j < 3U; j++) {
            const double d = (i == j) ? 1.0 : 0.0;
            a21[i * 3U + j] -= k * (d - 3.0 * u[i] * u[j] / n2);
        }
    }
    return true;
}

static void double_integrator(double a[36])
{
    gnc_mat_zero(a, NX, NX);
    for (size_t i = 0U; i < 3U; i++) {
        a[i * NX + 3U + i] = 1.0;
    }
}

bool gnc_nav_elerm_matrix(const gnc_nav_config_t *cfg, const gnc_ephem_t *ephem, double a[36])
{
    GNC_ASSERT((cfg != NULL) && (a != NULL));
    double_integrator(a);
    if (ephem == NULL) {
        return false;
    }
    const double *w = ephem->omega_li_radps;
    const double *wd = ephem->omega_li_dot_radps2;
    const bool finite = gnc_mat_all_finite(w, 3U) && gnc_mat_all_finite(wd, 3U) &&
                        gnc_mat_all_finite(ephem->r_target_moon_m, 3U) && gnc_mat_all_finite(ephem->r_earth_moon_m, 3U);
    if (!finite) {
        return false;
    }
    // A21 = -[wd]x - [w]x^2 - GM_m/r^3 (I - 3 r^ r^') - GM_e/d^3 (I - 3 d^ d^'), d = r - r_earth.
    const double wx[9] = {0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0};
    const double wdx[9] = {0.0, -wd[2], wd[1], wd[2], 0.0, -wd[0], -wd[1], wd[0], 0.0};
    double a21[9];
    gnc_mat_mul(a21, wx, wx, 3U, 3U, 3U);
    for (size_t i = 0U; i < 9U; i++) {
        a21[i] = -a21[i] - wdx[i];
    }
    double d[3];
    for (size_t i = 0U; i < 3U; i++) {
        d[i] = ephem->r_target_moon_m[i] - ephem->r_earth_moon_m[i];
    }
    if (!add_gravity_gradient(a21, ephem->r_target_moon_m, cfg->gm_moon_m3s2) ||
        !add_gravity_gradient(a21, d, cfg->gm_earth_m3s2)) {
        double_integrator(a);
        return false;
    }
    for (size_t i = 0U; i < 3U; i++) {
        for (size_t j = 0U; j < 3U; j++) {
            a[(3U + i) * NX + j] = a21[i * 3U + j];
            a[(3U + i) * NX + 3U + j] = -2.0 * wx[i * 3U + j];
        }
    }
    return true;
}

void gnc_nav_discretise(const double a[36], double dt_s, double phi[36], double gamma[18])
{
    GNC_ASSERT((a != NULL) && (phi != NULL) && (gamma != NULL));
    double a2[36];
    double a3[36];
    double g[36];  // I dt + A dt^2/2 + A^2 dt^3/6, its right half times B = [0; I] is Gamma
    gnc_mat_mul(a2, a, a, NX, NX, NX);
    gnc_mat_mul(a3, a2, a, NX, NX, NX);
    const double dt2 = dt_s * dt_s;
    const double dt3 = dt2 * dt_s;
    for (size_t i = 0U; i < NX * NX; i++) {
        const double id = ((i % (NX + 1U)) == 0U) ? 1.0 : 0.0;
        phi[i] = id + a[i] * dt_s + a2[i] * (dt2 / 2.0) + a3[i] * (dt3 / 6.0);
        g[i] = id * dt_s + a[i] * (dt2 / 2.0) + a2[i] * (dt3 / 6.0);
    }
    for (size_t i = 0U; i < NX; i++) {
        for (size_t j = 0U; j < 3U; j++) {
            gamma[i * 3U + j] = g[i * NX + 3U + j];
        }
    }
}

void gnc_nav_sigma(const gnc_nav_suite_config_t *sc, double range_m, double *sigma_pos_m, double *sigma_vel_mps)
{
    GNC_ASSERT((sc != NULL) && (sigma_pos_m != NULL) && (sigma_vel_mps != NULL));
    const double r = fabs(range_m);
    const double sp = sc->pos_floor_m + sc->pos_frac * r + sc->pos_quad_per_m * r * r;
    *sigma_pos_m = sp;
    *sigma_vel_mps = sc->vel_floor_mps + sc->vel_per_s * sp;
}

// One propagation step of length dt with applied acceleration u.
static void predict_step(const gnc_nav_config_t *cfg, gnc_nav_state_t *st, const double a[36], double dt,
                         const double u[3])
{
    double phi[36];
    double gamma[18];
    double xn[NX];
    double t1[36];
    gnc_nav_discretise(a, dt, phi, gamma);
    gnc_mat_mul(xn, phi, st->x, NX, NX, 1U);
    double gu[NX];
    gnc_mat_mul(gu, gamma, u, NX, 3U, 1U);
    gnc_mat_add(st->x, xn, gu, NX, 1U);
    gnc_mat_mul(t1, phi, st->p, NX, NX, NX);
    gnc_mat_mul_a_bt(st->p, t1, phi, NX, NX, NX);
    const double un = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    const double q = cfg->q_acc_psd + (cfg->thrust_sigma_frac * un) * (cfg->thrust_sigma_frac * un) * dt;
    for (size_t i = 0U; i < 3U; i++) {
        st->p[i * NX + i] += q * dt * dt * dt / 3.0;
        st->p[i * NX + 3U + i] += q * dt * dt / 2.0;
        st->p[(3U + i) * NX + i] += q * dt * dt / 2.0;
        st->p[(3U + i) * NX + 3U + i] += q * dt;
    }
    gnc_mat_symmetrize(st->p, NX);
}

// Scalar Joseph update of component `k` with measurement z and variance r.
static void joseph_scalar(gnc_nav_state_t *st, size_t k, double z, double r)
{
    double kg[NX];
    const double s = st->p[k * NX + k] + r;
    const double nu = z - st->x[k];
    for (size_t i = 0U; i < NX; i++) {
        kg[i] = st->p[i * NX + k] / s;
        st->x[i] += kg[i] * nu;
    }
    // P = (I - K h) P (I - K h)' + K r K', h = e_k.
    double m[36];
    double t1[36];
    gnc_mat_identity(m, NX);
    for (size_t i = 0U; i < NX; i++) {
        m[i * NX + k] -= kg[i];
    }
    gnc_mat_mul(t1, m, st->p, NX, NX, NX);
    gnc_mat_mul_a_bt(st->p, t1, m, NX, NX, NX);
    for (size_t i = 0U; i < NX; i++) {
        for (size_t j = 0U; j < NX; j++) {
            st->p[i * NX + j] += kg[i] * r * kg[j];
        }
    }
    gnc_mat_symmetrize(st->p, NX);
}

// nu' S^-1 nu for the 3-block at offset `o` (0 position, 3 velocity); S = P_oo + diag(r).
static double nis3(const gnc_nav_state_t *st, size_t o, const double z[3], double r)
{
    double s[9];
    double nu[3];
    double y[3];
    for (size_t i = 0U; i < 3U; i++) {
        for (size_t j = 0U; j < 3U; j++) {
            s[i * 3U + j] = st->p[(o + i) * NX + o + j] + ((i == j) ? r : 0.0);
        }
        nu[i] = z[i] - st->x[o + i];
        y[i] = nu[i];
    }
    if (!gnc_mat_chol_factor(s, 3U)) {
        return INFINITY;
    }
    gnc_mat_chol_solve(s, y, 3U);
    return nu[0] * y[0] + nu[1] * y[1] + nu[2] * y[2];
}

static void initialise_from(const gnc_nav_config_t *cfg, gnc_nav_state_t *st, const gnc_nav_meas_t *m,
                            bool use_vel, double sp, double sv)
{
    gnc_mat_zero(st->p, NX, NX);
    for (size_t i = 0U; i < 3U; i++) {
        st->x[i] = m->rho_m[i];
        st->x[3U + i] = use_vel ? m->rho_dot_mps[i] : 0.0;
        st->p[i * NX + i] = sp * sp;
        const double v0 = use_vel ? sv : cfg->vel_init_sigma_mps;
        st->p[(3U + i) * NX + 3U + i] = v0 * v0;
    }
    st->initialised = true;
    st->innovation_streak = 0U;
    st->dcam_tracking = false;
    st->counters.reinits++;
}

static bool state_healthy(const gnc_nav_state_t *st)
{
    if (!gnc_mat_all_finite(st->x, NX) || !gnc_mat_all_finite(st->p, NX * NX)) {
        return false;
    }
    for (size_t i = 0U; i < NX; i++) {
        if (!(st->p[i * NX + i] > 0.0)) {
            return false;
        }
    }
    return true;
}

static double range_of(const double r[3])
{
    return sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
}

// Checks 1-4 of the file comment for the position; returns the rejection kind.
static gnc_nav_reject_t check_position(const gnc_nav_config_t *cfg, const gnc_nav_state_t *st,
                                       const gnc_nav_input_t *in, bool *suite_change)
{
    const gnc_nav_meas_t *m = &in->meas;
    *suite_change = false;
    if (!m->pos_valid || !m->pos_fresh) {
        return GNC_NAV_REJ_MISSING;
    }
    if (!gnc_mat_all_finite(m->rho_m, 3U)) {
        return GNC_NAV_REJ_NONFINITE;
    }
    if ((m->suite == (uint8_t)GNC_SUITE_NONE) || (m->suite >= (uint8_t)GNC_SUITE_COUNT)) {
        return GNC_NAV_REJ_SUITE;
    }
    if (st->initialised && (m->suite != st->suite)) {
        if (!in->suite_change_allowed) {
            return GNC_NAV_REJ_SUITE;
        }
        *suite_change = true;
    }
    const gnc_nav_suite_config_t *sc = &cfg->suite[m->suite];
    const double r = range_of(m->rho_m);
    if ((r < sc->range_min_m) || (r > sc->range_max_m)) {
        *suite_change = false;
        return GNC_NAV_REJ_RANGE;
    }
    return GNC_NAV_REJ_NONE;
}

static void propagate(const gnc_nav_config_t *cfg, gnc_nav_state_t *st, const gnc_nav_input_t *in, double dt)
{
    double a[36];
    if (!gnc_nav_elerm_matrix(cfg, in->ephem, a)) {
        st->counters.model_fallbacks++;
    }
    double u[3] = {0.0, 0.0, 0.0};
    if (gnc_mat_all_finite(in->accel_applied_mps2, 3U)) {
        u[0] = in->accel_applied_mps2[0];
        u[1] = in->accel_applied_mps2[1];
        u[2] = in->accel_applied_mps2[2];
    } else {
        st->counters.accel_nonfinite++;
    }
    uint32_t n = 1U;
    while ((n < NAV_SUBSTEPS_MAX) && ((dt / (double)n) > cfg->dt_sub_max_s)) {
        n++;
    }
    for (uint32_t k = 0U; k < n; k++) {
        predict_step(cfg, st, a, dt / (double)n, u);
    }
}

// The docking camera's position is usable this cycle: its flag, fresh, finite, inside its gate.
static bool dcam_usable(const gnc_nav_config_t *cfg, const gnc_nav_meas_t *m)
{
    if (!m->dcam_valid || !m->dcam_fresh || !gnc_mat_all_finite(m->dcam_rho_m, 3U)) {
        return false;
    }
    const double r = range_of(m->dcam_rho_m);
    return (r >= cfg->dcam.range_min_m) && (r <= cfg->dcam.range_max_m);
}

// Hand-over: the position and its covariance become the camera's; the velocity block is kept.
static void dcam_handover(gnc_nav_state_t *st, const double z[3], double sp)
{
    for (size_t i = 0U; i < 3U; i++) {
        st->x[i] = z[i];
        for (size_t j = 0U; j < NX; j++) {
            st->p[i * NX + j] = 0.0;
            st->p[j * NX + i] = 0.0;
        }
        st->p[i * NX + i] = sp * sp;
    }
    st->innovation_streak = 0U;
    st->counters.dcam_handovers++;
}

// The docking camera's position (the filter runs): hand-over or gated fusion; returns the rejection.
static gnc_nav_reject_t fuse_dcam(const gnc_nav_config_t *cfg, gnc_nav_state_t *st, const gnc_nav_input_t *in,
                                  gnc_nav_output_t *out)
{
    const gnc_nav_meas_t *m = &in->meas;
    const bool tracking = st->dcam_tracking && ((in->t_s - st->t_dcam_s) <= cfg->stale_s);
    double sp = 0.0;
    double unused = 0.0;
    gnc_nav_sigma(&cfg->dcam, range_of(m->dcam_rho_m), &sp, &unused);
    out->dcam = true;
    if (!tracking || (st->innovation_streak >= cfg->reacquire_rejects)) {
        dcam_handover(st, m->dcam_rho_m, sp);
        st->dcam_tracking = true;
        st->t_dcam_s = in->t_s;
        return GNC_NAV_REJ_NONE;
    }
    out->nis_pos = nis3(st, 0U, m->dcam_rho_m, sp * sp);
    if (out->nis_pos > cfg->gate_chi2) {
        st->innovation_streak++;
        return GNC_NAV_REJ_INNOVATION;
    }
    for (size_t i = 0U; i < 3U; i++) {
        joseph_scalar(st, i, m->dcam_rho_m[i], sp * sp);
    }
    st->innovation_streak = 0U;
    st->t_dcam_s = in->t_s;
    st->counters.dcam_fused++;
    return GNC_NAV_REJ_NONE;
}

// Velocity fusion (after the position); returns the rejection kind.
static gnc_nav_reject_t fuse_velocity(const gnc_nav_config_t *cfg, gnc_nav_state_t *st, const gnc_nav_meas_t *m,
                                      double sv)
{
    if (!m->vel_valid || !m->vel_fresh) {
        return GNC_NAV_REJ_MISSING;
    }
    if (!gnc_mat_all_finite(m->rho_dot_mps, 3U)) {
        return GNC_NAV_REJ_NONFINITE;
    }
    if (nis3(st, 3U, m->rho_dot_mps, sv * sv) > cfg->gate_chi2) {
        return GNC_NAV_REJ_INNOVATION;
    }
    for (size_t i = 0U; i < 3U; i++) {
        joseph_scalar(st, 3U + i, m->rho_dot_mps[i], sv * sv);
    }
    st->counters.vel_fused++;
    return GNC_NAV_REJ_NONE;
}

static bool is_bad(gnc_nav_reject_t r)
{
    return (r != GNC_NAV_REJ_NONE) && (r != GNC_NAV_REJ_MISSING);
}

// Time handling; returns false if the cycle must not propagate (time error).
static bool advance_time(const gnc_nav_config_t *cfg, gnc_nav_state_t *st, const gnc_nav_input_t *in, bool *gap)
{
    *gap = false;
    if (!isfinite(in->t_s)) {
        st->counters.time_errors++;
        return false;
    }
    if (!st->have_time) {
        st->have_time = true;
        st->t_prev_s = in->t_s;
        return true;
    }
    const double dt = in->t_s - st->t_prev_s;
    if (!(dt > 0.0)) {
        st->counters.time_errors++;
        return false;
    }
    if (dt > cfg->dt_max_s) {
        st->counters.time_errors++;
        *gap = true;
    } else if (st->initialised) {
        propagate(cfg, st, in, dt);
    } else {
        // no estimate to propagate yet
    }
    st->t_prev_s = in->t_s;
    return true;
}

void gnc_nav_update(const gnc_nav_config_t *cfg, gnc_nav_state_t *st, const gnc_nav_input_t *in,
                    gnc_nav_output_t *out)
{
    GNC_ASSERT((cfg != NULL) && (st != NULL) && (in != NULL) && (out != NULL));
    GNC_ASSERT(gnc_nav_config_ok(cfg));
    (void)memset(out, 0, sizeof(*out));
    st->counters.cycles++;
    bool gap = false;
    const bool time_ok = advance_time(cfg, st, in, &gap);
    bool suite_change = false;
    const bool dcam = time_ok && !gap && st->initialised && dcam_usable(cfg, &in->meas);
    gnc_nav_reject_t pr = GNC_NAV_REJ_MISSING;
    gnc_nav_reject_t vr = GNC_NAV_REJ_MISSING;
    double sp = 0.0;
    double sv = 0.0;
    if (dcam) {
        pr = fuse_dcam(cfg, st, in, out);
        if ((pr == GNC_NAV_REJ_NONE) && (st->suite > (uint8_t)GNC_SUITE_NONE) && (st->suite < (uint8_t)GNC_SUITE_COUNT)) {
            // the suite's velocity, with the suite's own error model at this range
            gnc_nav_sigma(&cfg->suite[st->suite], range_of(in->meas.dcam_rho_m), &sp, &sv);
            vr = fuse_velocity(cfg, st, &in->meas, sv);
        }
    } else if (time_ok) {
        pr = check_position(cfg, st, in, &suite_change);
    } else {
        // a time error: prediction only
    }
    if (!dcam && (pr == GNC_NAV_REJ_NONE)) {
        gnc_nav_sigma(&cfg->suite[in->meas.suite], range_of(in->meas.rho_m), &sp, &sv);
        const bool restart = !st->initialised || suite_change || gap ||
                             (st->innovation_streak >= cfg->reacquire_rejects);
        if (restart) {
            const bool vel_ok = in->meas.vel_valid && in->meas.vel_fresh && gnc_mat_all_finite(in->meas.rho_dot_mps, 3U);
            initialise_from(cfg, st, &in->meas, vel_ok, sp, sv);
            st->counters.suite_changes += suite_change ? 1U : 0U;
            st->suite = in->meas.suite;
            out->reinitialised = true;
            vr = vel_ok ? GNC_NAV_REJ_NONE : GNC_NAV_REJ_MISSING;
        } else {
            out->nis_pos = nis3(st, 0U, in->meas.rho_m, sp * sp);
            if (out->nis_pos > cfg->gate_chi2) {
                pr = GNC_NAV_REJ_INNOVATION;
                st->innovation_streak++;
            } else {
                for (size_t i = 0U; i < 3U; i++) {
                    joseph_scalar(st, i, in->meas.rho_m[i], sp * sp);
                }
                st->innovation_streak = 0U;
                vr = fuse_velocity(cfg, st, &in->meas, sv);
            }
        }
    } else if (gap) {
        st->initialised = false;  // a long silence: the next accepted position restarts the filter
    } else {
        // rejected or missing: prediction only
    }
    if (pr == GNC_NAV_REJ_NONE) {
        st->t_fused_s = in->t_s;
        st->counters.pos_fused++;
    }
    if (st->initialised && !state_healthy(st)) {
        (void)memcpy(st->x, st->x_good, sizeof(st->x));
        (void)memcpy(st->p, st->p_good, sizeof(st->p));
        st->counters.numeric_fallbacks++;
    }
    if (st->initialised) {
        (void)memcpy(st->x_good, st->x, sizeof(st->x));
        (void)memcpy(st->p_good, st->p, sizeof(st->p));
    }
    st->counters.rejects[pr] += (pr != GNC_NAV_REJ_NONE) ? 1U : 0U;
    // the velocity is examined only with an accepted position: count its rejection only then
    st->counters.rejects[vr] += ((pr == GNC_NAV_REJ_NONE) && (vr != GNC_NAV_REJ_NONE)) ? 1U : 0U;
    out->pos_reject = pr;
    out->vel_reject = vr;
    out->bad_input = is_bad(pr) || is_bad(vr) || !time_ok;
    out->suite = st->suite;
    if (!st->initialised) {
        out->status = GNC_NAV_UNINIT;
        return;
    }
    (void)memcpy(out->x, st->x, sizeof(out->x));
    for (size_t i = 0U; i < NX; i++) {
        out->p_diag[i] = st->p[i * NX + i];
    }
    out->since_update_s = in->t_s - st->t_fused_s;
    if (!isfinite(out->since_update_s)) {
        out->since_update_s = INFINITY;
    }
    if (pr == GNC_NAV_REJ_NONE) {
        out->status = GNC_NAV_UPDATED;
    } else if (out->since_update_s > cfg->stale_s) {
        out->status = GNC_NAV_STALE;
    } else {
        out->status = GNC_NAV_PREDICT;
    }
}
