// Collision avoidance manoeuvre: the passively safe SAFE burn (see gnc/cam.h).
#include "gnc/cam.h"

#include <math.h>
#include <string.h>

#include "gnc/gnc_assert.h"
#include "gnc/mat.h"
#include "gnc/nav.h"
#include "gnc/vec3.h"

#define NX 6U
#define CANDIDATES (GNC_CAM_SPEEDS * GNC_CAM_DIRECTIONS)
#define FINE 8U  // the first step is sampled in FINE parts

gnc_cam_config_t gnc_cam_config_default(void)
{
    gnc_cam_config_t c;
    (void)memset(&c, 0, sizeof c);
    c.horizon_s = 86400.0;
    c.step_s = 600.0;
    c.exit_max_s = 1800.0;
    c.speed_mps[0] = 0.1;
    c.speed_mps[1] = 0.2;
    c.sigma_k = 3.0;
    c.burn_sigma_frac = 0.05;
    c.accel_max_mps2 = 0.02;
    c.hold_range_m = 100.0;
    return c;
}

static bool pos_finite(double v)
{
    return (isfinite(v) != 0) && (v > 0.0);
}

bool gnc_cam_config_ok(const gnc_cam_config_t *cfg)
{
    if ((cfg == NULL) || !pos_finite(cfg->horizon_s) || !pos_finite(cfg->step_s) || !pos_finite(cfg->exit_max_s) ||
        !pos_finite(cfg->accel_max_mps2) || !pos_finite(cfg->hold_range_m) || !(cfg->sigma_k >= 0.0) ||
        !(cfg->burn_sigma_frac >= 0.0) || (isfinite(cfg->sigma_k) == 0) || (isfinite(cfg->burn_sigma_frac) == 0)) {
        return false;
    }
    for (size_t i = 0U; i < GNC_CAM_SPEEDS; i++) {
        if (!pos_finite(cfg->speed_mps[i]) || ((i > 0U) && !(cfg->speed_mps[i] > cfg->speed_mps[i - 1U]))) {
            return false;
        }
    }
    return (cfg->horizon_s / cfg->step_s) <= (double)GNC_CAM_STEPS_MAX;
}

// Running check of one candidate drift.
typedef struct {
    double x0[6];      // [rho; v] right after the (impulsive) burn
    double sigma_vel;  // velocity uncertainty including the burn's execution error [m/s]
    double burn_m;     // finite-burn displacement bound [m]
    double p_prev[3];
    double r_prev;
    double m_prev;     // uncertainty radius at the previous sample [m]
    bool exited;
    bool failed;
    double clear_min;  // after the exit [m]
    double t_min_s;
    double score;      // smallest clearance over the whole horizon (ranks failing candidates) [m]
} cand_t;

// An upper bound of the spectral norm of a 3 x 3 block: ||M||_2 <= sqrt(||M||_1 ||M||_inf).
static double norm2_bound(const double *a, size_t row0, size_t col0)
{
    double col_max = 0.0;
    double row_max = 0.0;
    for (size_t i = 0U; i < 3U; i++) {
        double r = 0.0;
        double c = 0.0;
        for (size_t j = 0U; j < 3U; j++) {
            r += fabs(a[(row0 + i) * NX + col0 + j]);
            c += fabs(a[(row0 + j) * NX + col0 + i]);
        }
        row_max = fmax(row_max, r);
        col_max = fmax(col_max, c);
    }
    return sqrt(row_max * col_max);
}

static void cand_init(const gnc_cam_config_t *cfg, const gnc_cam_input_t *in, const double v[3], cand_t *c)
{
    (void)memset(c, 0, sizeof *c);
    gnc_v3_copy(in->x, c->x0);
    gnc_v3_copy(v, &c->x0[3]);
    double dv[3];
    gnc_v3_sub(v, &in->x[3], dv);
    const double dvn = gnc_v3_norm(dv);
    const double dv_inf = fmax(fabs(dv[0]), fmax(fabs(dv[1]), fabs(dv[2])));
    const double p = in->p_diag[0] + in->p_diag[1] + in->p_diag[2];
    const double q = in->p_diag[3] + in->p_diag[4] + in->p_diag[5];
    c->sigma_vel = sqrt(fmax(q, 0.0)) + cfg->burn_sigma_frac * dvn;
    c->burn_m = 0.5 * dvn * (dv_inf / cfg->accel_max_mps2);
    gnc_v3_copy(in->x, c->p_prev);
    c->r_prev = gnc_v3_norm(in->x);
    c->m_prev = cfg->sigma_k * sqrt(fmax(p, 0.0));
    c->exited = (c->r_prev - c->m_prev - c->burn_m - in->keepout_m) > 0.0;
    c->clear_min = INFINITY;
    c->score = c->r_prev - c->m_prev - c->burn_m - in->keepout_m;
}

// c = a b for 6 x 6 row-major matrices (fixed size: the compiler unrolls it).
static void mul6(double c[36], const double a[36], const double b[36])
{
    for (size_t i = 0U; i < NX; i++) {
        for (size_t j = 0U; j < NX; j++) {
            double acc = 0.0;
            for (size_t k = 0U; k < NX; k++) {
                acc += a[(i * NX) + k] * b[(k * NX) + j];
            }
            c[(i * NX) + j] = acc;
        }
    }
}

void gnc_cam_square(double phi[36], uint32_t times)
{
    GNC_ASSERT(phi != NULL);
    double t[36];
    for (uint32_t k = 0U; k < times; k++) {
        mul6(t, phi, phi);
        (void)memcpy(phi, t, sizeof(t));
    }
}

void gnc_cam_transition(const double a[36], double tau_s, uint32_t squarings, double phi[36])
{
    GNC_ASSERT((a != NULL) && (phi != NULL) && (squarings <= GNC_CAM_SQUARINGS_MAX));
    double gamma[18];
    gnc_nav_discretise(a, ldexp(tau_s, -(int)squarings), phi, gamma);
    gnc_cam_square(phi, squarings);
}

static double dot3(const double a[3], const double b[3])
{
    return (a[0] * b[0]) + (a[1] * b[1]) + (a[2] * b[2]);
}

// One step of a candidate: the sample at time t. pr = Phi_rr(t) rho (shared by every candidate),
// phi the current Phi(t); n_rr, n_rv the norm bounds of its blocks, a_rr, a_rv those of A.
static void cand_step(const gnc_cam_config_t *cfg, const gnc_cam_input_t *in, const double phi[36], const double pr[3],
                      double sigma_pos, double n_rr, double n_rv, double a_rr, double a_rv, double t, double h,
                      cand_t *c)
{
    if (c->failed) {
        return;
    }
    const double *v = &c->x0[3];
    double p[3];
    double d[3];
    for (size_t i = 0U; i < 3U; i++) {
        const double *row = &phi[(i * NX) + 3U];
        p[i] = pr[i] + (row[0] * v[0]) + (row[1] * v[1]) + (row[2] * v[2]);
        d[i] = p[i] - c->p_prev[i];
    }
    const double m = cfg->sigma_k * ((n_rr * sigma_pos) + (n_rv * c->sigma_vel));
    const double r = sqrt(dot3(p, p));
    const double dd = dot3(d, d);
    const double arc = 2.0 * (h * h / 8.0) * ((a_rr * fmax(r, c->r_prev)) + (a_rv * sqrt(dd) / h));
    // distance of the chord p_prev -> p to the target centre
    double u = (dd > 0.0) ? (-dot3(c->p_prev, d) / dd) : 0.0;
    u = (u < 0.0) ? 0.0 : ((u > 1.0) ? 1.0 : u);
    const double q[3] = {c->p_prev[0] + (u * d[0]), c->p_prev[1] + (u * d[1]), c->p_prev[2] + (u * d[2])};
    // the uncertainty radius at that point of the chord: linear in time over the step (Phi_rv ~ t I)
    const double m_u = c->m_prev + (u * (m - c->m_prev));
    const double clear = sqrt(dot3(q, q)) - arc - m_u - c->burn_m - in->keepout_m;
    c->score = fmin(c->score, clear);
    if (c->exited) {
        if (clear < c->clear_min) {
            c->clear_min = clear;
            c->t_min_s = t;
        }
        c->failed = !(clear > 0.0);
    } else if (!(r > c->r_prev) || (t > cfg->exit_max_s)) {
        c->failed = true;  // closing again, or still inside too long
    } else {
        c->exited = (r - m - c->burn_m - in->keepout_m) > 0.0;
    }
    c->p_prev[0] = p[0];
    c->p_prev[1] = p[1];
    c->p_prev[2] = p[2];
    c->r_prev = r;
    c->m_prev = m;
}

// Propagates Phi over the horizon once and runs every candidate's check along it.
static void evaluate(const gnc_cam_config_t *cfg, const gnc_cam_input_t *in, cand_t *c, size_t n)
{
    // Phi of a fine step h/FINE (the first step h is sampled FINE times: near the target the chord
    // margin must be small) and of the step h, both from (gnc_nav_discretise(A, h/(4 FINE)))^4.
    double phi_f[36];
    double phi_h[36];
    double t1[36];
    gnc_cam_transition(in->a, cfg->step_s / (double)FINE, 2U, phi_f);
    (void)memcpy(phi_h, phi_f, sizeof(phi_h));
    gnc_cam_square(phi_h, 3U);  // FINE = 8 = 2^3
    const double sigma_pos = sqrt(fmax(in->p_diag[0] + in->p_diag[1] + in->p_diag[2], 0.0));
    const double a_rr = norm2_bound(in->a, 3U, 0U);
    const double a_rv = norm2_bound(in->a, 3U, 3U);
    double phi[36];
    gnc_mat_identity(phi, NX);
    const uint32_t steps = (uint32_t)ceil(cfg->horizon_s / cfg->step_s) + (FINE - 1U);
    double t = 0.0;
    for (uint32_t k = 1U; (k <= steps) && (k <= GNC_CAM_STEPS_MAX); k++) {
        const bool fine = k <= FINE;
        const double h = fine ? (cfg->step_s / (double)FINE) : cfg->step_s;
        mul6(t1, fine ? phi_f : phi_h, phi);
        (void)memcpy(phi, t1, sizeof(phi));
        const double n_rr = norm2_bound(phi, 0U, 0U);
        const double n_rv = norm2_bound(phi, 0U, 3U);
        t += h;
        double pr[3];
        for (size_t i = 0U; i < 3U; i++) {
            pr[i] = (phi[i * NX] * in->x[0]) + (phi[(i * NX) + 1U] * in->x[1]) + (phi[(i * NX) + 2U] * in->x[2]);
        }
        bool any = false;
        for (size_t i = 0U; i < n; i++) {
            cand_step(cfg, in, phi, pr, sigma_pos, n_rr, n_rv, a_rr, a_rv, t, h, &c[i]);
            any = any || !c[i].failed;
        }
        if (!any) {
            break;  // every candidate has failed: nothing left to rank but their scores so far
        }
    }
    for (size_t i = 0U; i < n; i++) {
        c[i].failed = c[i].failed || !c[i].exited;
    }
}

static bool input_ok(const gnc_cam_input_t *in)
{
    return gnc_mat_all_finite(in->x, NX) && gnc_mat_all_finite(in->p_diag, NX) && gnc_mat_all_finite(in->a, 36U) &&
           (gnc_v3_norm(in->x) > 1e-6) && (isfinite(in->keepout_m) != 0) && (in->keepout_m >= 0.0);
}

double gnc_cam_clearance(const gnc_cam_config_t *cfg, const gnc_cam_input_t *in, const double v_mps[3],
                         bool *passes, double *t_closest_s)
{
    GNC_ASSERT((cfg != NULL) && (in != NULL) && (v_mps != NULL) && (passes != NULL));
    GNC_ASSERT(gnc_cam_config_ok(cfg));
    *passes = false;
    if (!input_ok(in) || !gnc_v3_is_finite(v_mps)) {
        return -INFINITY;
    }
    cand_t c;
    cand_init(cfg, in, v_mps, &c);
    evaluate(cfg, in, &c, 1U);
    *passes = !c.failed;
    if (t_closest_s != NULL) {
        *t_closest_s = c.t_min_s;
    }
    return c.failed ? c.score : c.clear_min;
}

void gnc_cam_plan(const gnc_cam_config_t *cfg, const gnc_cam_input_t *in, gnc_cam_output_t *out)
{
    GNC_ASSERT((cfg != NULL) && (in != NULL) && (out != NULL));
    GNC_ASSERT(gnc_cam_config_ok(cfg));
    (void)memset(out, 0, sizeof *out);
    if (!input_ok(in)) {
        return;
    }
    double los[3];
    (void)gnc_v3_normalize(in->x, 1e-6, los);
    const double dirs[GNC_CAM_DIRECTIONS][3] = {{-1.0, 0.0, 0.0}, {los[0], los[1], los[2]}, {0.0, 0.0, -1.0},
                                                {0.0, 0.0, 1.0},  {0.0, -1.0, 0.0},         {0.0, 1.0, 0.0},
                                                {1.0, 0.0, 0.0}};
    cand_t c[CANDIDATES];
    uint32_t index[CANDIDATES];
    size_t n = 0U;
    for (uint32_t s = 0U; s < GNC_CAM_SPEEDS; s++) {
        for (uint32_t d = 0U; d < GNC_CAM_DIRECTIONS; d++) {
            if (!(gnc_v3_dot(in->x, dirs[d]) > 0.0)) {
                continue;  // does not open the range
            }
            double v[3];
            gnc_v3_scale(dirs[d], cfg->speed_mps[s], v);
            cand_init(cfg, in, v, &c[n]);
            index[n] = (s * GNC_CAM_DIRECTIONS) + d;
            n++;
        }
    }
    evaluate(cfg, in, c, n);
    size_t best = n;
    double best_score = -INFINITY;
    for (size_t i = 0U; i < n; i++) {
        if (!c[i].failed) {
            out->passing++;
            best = (best < n) ? best : i;  // the first in the order of preference
        }
    }
    out->proven = best < n;
    if (!out->proven) {
        for (size_t i = 0U; i < n; i++) {
            if (c[i].score > best_score) {
                best_score = c[i].score;
                best = i;
            }
        }
    }
    if (best >= n) {
        return;  // no candidate at all (cannot happen: the line of sight always opens the range)
    }
    out->valid = true;
    out->candidate = index[best];
    gnc_v3_copy(&c[best].x0[3], out->v_mps);
    gnc_v3_sub(out->v_mps, &in->x[3], out->dv_mps);
    out->clearance_m = out->proven ? c[best].clear_min : c[best].score;
    out->t_closest_s = c[best].t_min_s;
}
