// Coupled 6-DOF SDRE regulator with the approach-cone constraint (see gnc/sdre.h).
#include "gnc/sdre.h"

#include <math.h>
#include <string.h>

#include "gnc/gnc_assert.h"
#include "gnc/mat.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"
#include "vehicle_params.h"

#define NX GNC_SDRE_NX
#define NU GNC_SDRE_NU
#define IX_RHO 0U
#define IX_VEL 3U
#define IX_XI 6U
#define IX_OMG 9U

gnc_sdre_config_t gnc_sdre_config_default(void)
{
    gnc_sdre_config_t c;
    (void)memset(&c, 0, sizeof(c));
    const double deg = 3.14159265358979323846 / 180.0;
    const double xi_ref = sin(0.5 * deg);  // 1 deg attitude error
    for (size_t i = 0U; i < 3U; i++) {
        c.q_diag[IX_RHO + i] = 1.0 / (10.0 * 10.0);       // 10 m
        c.q_diag[IX_VEL + i] = 1.0 / (0.1 * 0.1);         // 0.1 m/s
        c.q_diag[IX_XI + i] = 1.0 / (xi_ref * xi_ref);    // 1 deg
        c.q_diag[IX_OMG + i] = 1.0 / (0.01 * 0.01);       // 0.01 rad/s
        c.r_diag[i] = 1.0 / (0.02 * 0.02);                // 0.02 m/s^2
        c.r_diag[3U + i] = 1.0;                           // 1 N m
    }
    c.inertia_kgm2[0] = GNC_VEHICLE_INERTIA_X_KGM2;  // the vehicle file (seed notes G8)
    c.inertia_kgm2[1] = GNC_VEHICLE_INERTIA_Y_KGM2;
    c.inertia_kgm2[2] = GNC_VEHICLE_INERTIA_Z_KGM2;
    c.gm_moon_m3s2 = 4.9028e12;
    c.gm_earth_m3s2 = 3.986004418e14;
    c.cone_half_angle_rad = GNC_VEHICLE_CONE_HALF_ANGLE_DEG * deg;
    c.cone_w0 = 100.0;
    c.cone_d_ref_m = 10.0;
    c.cone_min_range_m = 0.5;
    c.range_scale_m = 100.0;
    c.accel_max_mps2 = 0.04;
    c.torque_max_nm = 30.0;
    c.hold_cycles_max = 5U;
    c.backend = GNC_RICCATI_BACKEND_KLU;
    c.factor_reuse = true;
    c.max_iter = 40U;
    return c;
}

static bool config_ok(const gnc_sdre_config_t *c)
{
    bool ok = true;
    for (size_t i = 0U; i < NX; i++) {
        ok = ok && (c->q_diag[i] >= 0.0) && isfinite(c->q_diag[i]);
    }
    for (size_t i = 0U; i < NU; i++) {
        ok = ok && (c->r_diag[i] > 0.0) && isfinite(c->r_diag[i]);
    }
    for (size_t i = 0U; i < 3U; i++) {
        ok = ok && (c->inertia_kgm2[i] > 0.0) && isfinite(c->inertia_kgm2[i]);
    }
    ok = ok && (c->gm_moon_m3s2 >= 0.0) && (c->gm_earth_m3s2 >= 0.0) && isfinite(c->gm_moon_m3s2) &&
         isfinite(c->gm_earth_m3s2);
    ok = ok && (c->cone_half_angle_rad > 0.0) && (c->cone_half_angle_rad < 1.5707963267948966);
    ok = ok && (c->cone_w0 >= 0.0) && isfinite(c->cone_w0) && (c->cone_d_ref_m > 0.0) && isfinite(c->cone_d_ref_m);
    ok = ok && (c->range_scale_m >= 0.0) && isfinite(c->range_scale_m);
    ok = ok && (c->cone_min_range_m > 0.0) && (c->accel_max_mps2 > 0.0) && (c->torque_max_nm > 0.0);
    ok = ok && (c->max_iter >= 1U) && (c->max_iter <= GNC_RICCATI_ITER_MAX);
    return ok;
}

void gnc_sdre_patterns(uint8_t *pattern_a, uint8_t *pattern_b)
{
    GNC_ASSERT((pattern_a != NULL) && (pattern_b != NULL));
    (void)memset(pattern_a, 0, NX * NX);
    (void)memset(pattern_b, 0, NX * NU);
    for (size_t i = 0U; i < 3U; i++) {
        pattern_a[(IX_RHO + i) * NX + IX_VEL + i] = 1U;  // rho' = rho_dot
        for (size_t j = 0U; j < 3U; j++) {
            pattern_a[(IX_VEL + i) * NX + IX_RHO + j] = 1U;  // A_rr
            pattern_a[(IX_VEL + i) * NX + IX_VEL + j] = 1U;  // -2 [w]x (zero diagonal kept explicit)
            pattern_a[(IX_XI + i) * NX + IX_OMG + j] = 1U;   // 1/2 (eta I + [xi]x)
            pattern_a[(IX_OMG + i) * NX + IX_OMG + j] = 1U;  // -J^-1 [omega]x J
        }
        pattern_b[(IX_VEL + i) * NU + i] = 1U;
        pattern_b[(IX_OMG + i) * NU + 3U + i] = 1U;
    }
}

static void skew(const double v[3], double m[9])
{
    m[0] = 0.0;
    m[1] = -v[2];
    m[2] = v[1];
    m[3] = v[2];
    m[4] = 0.0;
    m[5] = -v[0];
    m[6] = -v[1];
    m[7] = v[0];
    m[8] = 0.0;
}

// out -= gm / |p|^3 (I - 3 p^ p^') : the gravity-gradient term of one primary.
static void sub_gravity_gradient(double gm, const double p[3], double out[9])
{
    const double pn = gnc_v3_norm(p);
    const double k = gm / (pn * pn * pn);
    for (size_t i = 0U; i < 3U; i++) {
        for (size_t j = 0U; j < 3U; j++) {
            const double delta = (i == j) ? 1.0 : 0.0;
            out[i * 3U + j] -= k * (delta - (3.0 * p[i] * p[j] / (pn * pn)));
        }
    }
}

static bool inputs_finite(const gnc_sdre_inputs_t *in)
{
    return gnc_v3_is_finite(in->rho_m) && gnc_v3_is_finite(in->rho_dot_mps) && gnc_q_is_finite(in->q_err) &&
           gnc_v3_is_finite(in->omega_radps) && gnc_v3_is_finite(in->omega_li_radps) &&
           gnc_v3_is_finite(in->omega_li_dot_radps2) && gnc_v3_is_finite(in->r_target_moon_m) &&
           gnc_v3_is_finite(in->r_earth_moon_m) && gnc_q_is_finite(in->q_tl);
}

static void translation_block(const gnc_sdre_config_t *cfg, const gnc_sdre_inputs_t *in, const double d[3], double *a)
{
    double w[9];
    double wd[9];
    double arr[9];
    skew(in->omega_li_radps, w);
    skew(in->omega_li_dot_radps2, wd);
    gnc_mat_mul(arr, w, w, 3U, 3U, 3U);  // [w]x^2
    for (size_t i = 0U; i < 9U; i++) {
        arr[i] = -wd[i] - arr[i];
    }
    sub_gravity_gradient(cfg->gm_moon_m3s2, in->r_target_moon_m, arr);
    sub_gravity_gradient(cfg->gm_earth_m3s2, d, arr);
    for (size_t i = 0U; i < 3U; i++) {
        a[(IX_RHO + i) * NX + IX_VEL + i] = 1.0;
        for (size_t j = 0U; j < 3U; j++) {
            a[(IX_VEL + i) * NX + IX_RHO + j] = arr[i * 3U + j];
            a[(IX_VEL + i) * NX + IX_VEL + j] = -2.0 * w[i * 3U + j];
        }
    }
}

static void attitude_block(const gnc_sdre_config_t *cfg, const double q[4], const double omega[3], double *a)
{
    double xs[9];
    double ws[9];
    skew(&q[1], xs);
    skew(omega, ws);
    for (size_t i = 0U; i < 3U; i++) {
        for (size_t j = 0U; j < 3U; j++) {
            const double eta = (i == j) ? q[0] : 0.0;
            a[(IX_XI + i) * NX + IX_OMG + j] = 0.5 * (eta + xs[i * 3U + j]);
            // -J^-1 [omega]x J, J diagonal: element (i, j) = -[omega]x_ij J_j / J_i.
            a[(IX_OMG + i) * NX + IX_OMG + j] = -ws[i * 3U + j] * cfg->inertia_kgm2[j] / cfg->inertia_kgm2[i];
        }
    }
}

// Range schedule s(r) = 1 / (1 + r / range_scale_m) (1 when the schedule is off).
static double range_factor(const gnc_sdre_config_t *cfg, const double rho_m[3])
{
    return (cfg->range_scale_m > 0.0) ? (1.0 / (1.0 + (gnc_v3_norm(rho_m) / cfg->range_scale_m))) : 1.0;
}

// Q_bar = Q + W_z C'C on the rho_dot block; returns l(x) and W_z through p.
static void cone_weight(const gnc_sdre_config_t *cfg, double cos_beta, const gnc_sdre_inputs_t *in, const double q_tl[4],
                        double s_range, gnc_sdre_problem_t *p)
{
    gnc_mat3_t r_tl;
    gnc_q_to_dcm(q_tl, &r_tl);
    double rho_t[3];
    gnc_m3_mul_v3(&r_tl, in->rho_m, rho_t);
    const double axis[3] = {-1.0, 0.0, 0.0};  // p in target axes ([B21] 6.3)
    const double rn = gnc_v3_norm(rho_t);
    const double along = gnc_v3_dot(rho_t, axis);
    p->cone_l_m = -along + (rn * cos_beta);
    p->cone_wz = 0.0;
    if (rn < cfg->cone_min_range_m) {
        return;
    }
    double perp[3];
    double grad_t[3];
    double grad_l[3];
    for (size_t i = 0U; i < 3U; i++) {
        perp[i] = rho_t[i] - (along * axis[i]);
        grad_t[i] = -axis[i] + (cos_beta * rho_t[i] / rn);
    }
    gnc_m3_tmul_v3(&r_tl, grad_t, grad_l);  // back to LVLH components
    const double dp = s_range * gnc_v3_norm(perp) / cfg->cone_d_ref_m;
    p->cone_wz = cfg->cone_w0 * dp * dp;
    for (size_t i = 0U; i < 3U; i++) {
        for (size_t j = 0U; j < 3U; j++) {
            p->q[(IX_VEL + i) * NX + IX_VEL + j] += p->cone_wz * grad_l[i] * grad_l[j];
        }
    }
}

bool gnc_sdre_build_problem(const gnc_sdre_config_t *cfg, double cos_beta, const gnc_sdre_inputs_t *in, gnc_sdre_problem_t *p)
{
    GNC_ASSERT((cfg != NULL) && (in != NULL) && (p != NULL));
    double q_err[4];
    double q_tl[4];
    double d[3];
    if (!inputs_finite(in) || !gnc_q_normalize(in->q_err, q_err) || !gnc_q_normalize(in->q_tl, q_tl)) {
        return false;
    }
    gnc_v3_sub(in->r_target_moon_m, in->r_earth_moon_m, d);  // target w.r.t. the Earth
    if (!(gnc_v3_norm(in->r_target_moon_m) > 1.0) || !(gnc_v3_norm(d) > 1.0)) {
        return false;
    }
    gnc_mat_zero(p->a, NX, NX);
    gnc_mat_zero(p->b, NX, NU);
    gnc_mat_zero(p->q, NX, NX);
    gnc_mat_zero(p->r, NU, NU);
    translation_block(cfg, in, d, p->a);
    attitude_block(cfg, q_err, in->omega_radps, p->a);
    for (size_t i = 0U; i < 3U; i++) {
        p->b[(IX_VEL + i) * NU + i] = 1.0;
        p->b[(IX_OMG + i) * NU + 3U + i] = 1.0 / cfg->inertia_kgm2[i];
    }
    for (size_t i = 0U; i < NX; i++) {
        p->q[i * NX + i] = cfg->q_diag[i];
    }
    const double s = range_factor(cfg, in->rho_m);
    for (size_t i = 0U; i < 3U; i++) {
        p->q[(IX_RHO + i) * NX + IX_RHO + i] *= s * s;
    }
    for (size_t i = 0U; i < NU; i++) {
        p->r[i * NU + i] = cfg->r_diag[i];
    }
    cone_weight(cfg, cos_beta, in, q_tl, s, p);
    for (size_t i = 0U; i < 3U; i++) {
        p->x[IX_RHO + i] = in->rho_m[i];
        p->x[IX_VEL + i] = in->rho_dot_mps[i];
        p->x[IX_XI + i] = q_err[1U + i];
        p->x[IX_OMG + i] = in->omega_radps[i];
    }
    return gnc_mat_all_finite(p->a, NX * NX) && gnc_mat_all_finite(p->q, NX * NX);
}

static gnc_riccati_status_t solve(const gnc_sdre_config_t *cfg, gnc_sdre_state_t *st, gnc_riccati_result_t *res)
{
    (void)cfg;
    const gnc_riccati_status_t s = gnc_riccati_solve(&st->solver, st->prob.a, st->prob.b, st->prob.q, st->prob.r,
                                             st->have_x ? st->x_prev : NULL, st->x_new, st->k_new, res);
    if (s == GNC_RICCATI_CONVERGED) {
        gnc_mat_copy(st->x_prev, st->x_new, NX, NX);
        gnc_mat_copy(st->k_good, st->k_new, NU, NX);
        st->have_x = true;
        st->have_gain = true;
    }
    return s;
}

gnc_sdre_reset_result_t gnc_sdre_reset(const gnc_sdre_config_t *cfg, gnc_sdre_state_t *st, const gnc_sdre_inputs_t *nominal)
{
    if ((cfg == NULL) || (st == NULL) || !config_ok(cfg)) {
        return GNC_SDRE_RESET_BAD_CONFIG;
    }
    gnc_riccati_config_t rc = gnc_riccati_config_default(NX, NU);
    rc.backend = cfg->backend;
    rc.factor_reuse = cfg->factor_reuse;
    rc.max_iter = cfg->max_iter;
    uint8_t pat_a[NX * NX];
    uint8_t pat_b[NX * NU];
    gnc_sdre_patterns(pat_a, pat_b);
    if (gnc_riccati_init(&st->solver, &rc, pat_a, pat_b) != GNC_RICCATI_INIT_OK) {
        return GNC_SDRE_RESET_SOLVER;
    }
    st->have_x = false;
    st->have_gain = false;
    st->fail_streak = 0U;
    st->cos_beta = cos(cfg->cone_half_angle_rad);
    (void)memset(&st->counters, 0, sizeof(st->counters));
    if (nominal != NULL) {
        gnc_riccati_result_t res;
        if (!gnc_sdre_build_problem(cfg, st->cos_beta, nominal, &st->prob) ||
            (solve(cfg, st, &res) != GNC_RICCATI_CONVERGED)) {
            return GNC_SDRE_RESET_NOMINAL;
        }
    }
    return GNC_SDRE_RESET_OK;
}

static double clamp(double v, double lim, bool *hit)
{
    if (v > lim) {
        *hit = true;
        return lim;
    }
    if (v < -lim) {
        *hit = true;
        return -lim;
    }
    return v;
}

void gnc_sdre_update(const gnc_sdre_config_t *cfg, gnc_sdre_state_t *st, const gnc_sdre_inputs_t *in, gnc_sdre_output_t *out)
{
    GNC_ASSERT((cfg != NULL) && (st != NULL) && (in != NULL) && (out != NULL));
    (void)memset(out, 0, sizeof(*out));
    out->residual = NAN;
    st->counters.cycles++;
    gnc_riccati_result_t res;
    (void)memset(&res, 0, sizeof(res));
    gnc_riccati_status_t s = GNC_RICCATI_INVALID_INPUT;
    const bool built = gnc_sdre_build_problem(cfg, st->cos_beta, in, &st->prob);
    if (built) {
        s = solve(cfg, st, &res);
    } else {
        st->counters.invalid_inputs++;
    }
    out->solver_status = s;
    out->iterations = res.iterations;
    out->residual = built ? res.residual : NAN;
    out->cone_l_m = built ? st->prob.cone_l_m : 0.0;
    out->cone_wz = built ? st->prob.cone_wz : 0.0;
    if (s == GNC_RICCATI_CONVERGED) {
        st->fail_streak = 0U;
    } else {
        st->counters.solver_failures++;
        st->fail_streak = (st->fail_streak < UINT32_MAX) ? (st->fail_streak + 1U) : st->fail_streak;
        out->gain_held = st->have_gain && (st->fail_streak <= cfg->hold_cycles_max) && built;
        out->fault = !out->gain_held;
        st->counters.held_cycles += out->gain_held ? 1U : 0U;
    }
    if (!out->fault) {
        gnc_mat_copy(out->k, st->k_good, NU, NX);
        double u[NU];
        gnc_mat_mul(u, st->k_good, st->prob.x, NU, NX, 1U);
        bool hit = false;
        for (size_t i = 0U; i < NU; i++) {
            const double lim = (i < 3U) ? cfg->accel_max_mps2 : cfg->torque_max_nm;
            out->u[i] = clamp(-u[i], lim, &hit);
        }
        out->saturated = hit;
        st->counters.saturations += hit ? 1U : 0U;
        out->fault = !gnc_mat_all_finite(out->u, NU);
    }
    if (out->fault) {
        gnc_mat_zero(out->u, NU, 1U);
        gnc_mat_zero(out->k, NU, NX);
        out->gain_held = false;
        st->counters.fault_cycles++;
    }
}

gnc_sdre_counters_t gnc_sdre_counters(const gnc_sdre_state_t *st)
{
    GNC_ASSERT(st != NULL);
    return st->counters;
}

void gnc_sdre_example_inputs(gnc_sdre_inputs_t *in)
{
    GNC_ASSERT(in != NULL);
    (void)memset(in, 0, sizeof(*in));
    // 30 m out on the approach axis with a small offset, closing at 0.1 m/s.
    gnc_v3_set(in->rho_m, -30.0, 2.0, -3.0);
    gnc_v3_set(in->rho_dot_mps, 0.1, -0.01, 0.02);
    const double q[4] = {1.0, 0.01, -0.02, 0.005};
    (void)gnc_q_normalize(q, in->q_err);
    gnc_v3_set(in->omega_radps, 0.001, -0.002, 0.0015);
    // NRHO near aposelene (seed notes G4): LVLH rate and the Moon/Earth geometry, SI.
    gnc_v3_set(in->omega_li_radps, 0.0, -9.9e-7, 2.62e-6);
    gnc_v3_set(in->omega_li_dot_radps2, 1e-13, -2e-12, 5e-13);
    gnc_v3_set(in->r_target_moon_m, 0.0, 0.0, -7.117e7);
    gnc_v3_set(in->r_earth_moon_m, 0.0, -3.7786e8, 7.064e7);
    const double qt[4] = {0.9999, -0.0061, -0.0061, -0.0061};  // [B21] Table 6
    (void)gnc_q_normalize(qt, in->q_tl);
}

bool gnc_sdre_example_problem(gnc_sdre_problem_t *p)
{
    const gnc_sdre_config_t cfg = gnc_sdre_config_default();
    gnc_sdre_inputs_t in;
    gnc_sdre_example_inputs(&in);
    return gnc_sdre_build_problem(&cfg, cos(cfg.cone_half_angle_rad), &in, p);
}
