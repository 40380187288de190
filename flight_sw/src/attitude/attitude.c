// Quaternion PID target pointing (see gnc/attitude.h for the law and its conventions).
#include "gnc/attitude.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "gnc/gnc_assert.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"

static const double POLE_RAD_S = 0.3;
static const double INTEGRAL_FRACTION = 0.3;
static const double DEG = 3.14159265358979323846 / 180.0;

void gnc_attitude_default_config(gnc_attitude_config_t *cfg, const double inertia_kgm2[3],
                                 const double torque_max_nm[3], double dt_s)
{
    GNC_ASSERT((cfg != NULL) && (inertia_kgm2 != NULL) && (torque_max_nm != NULL));
    memset(cfg, 0, sizeof *cfg);
    const double p = POLE_RAD_S;
    for (int i = 0; i < 3; i++) {
        cfg->kd[i] = 3.0 * p * inertia_kgm2[i];
        cfg->kp[i] = 6.0 * p * p * inertia_kgm2[i];
        cfg->ki[i] = INTEGRAL_FRACTION * 2.0 * p * p * p * inertia_kgm2[i];
        cfg->torque_max_nm[i] = torque_max_nm[i];
        // The integral may cancel at most half the authority of its axis.
        cfg->integral_max[i] = (cfg->ki[i] > 0.0) ? (0.5 * torque_max_nm[i] / cfg->ki[i]) : 0.0;
    }
    cfg->integral_zone = sin(0.5 * 2.0 * DEG);
    cfg->min_range_m = 1.0;
    cfg->singular_eps = 1e-9;
    cfg->dt_s = dt_s;
}

static bool nonneg3(const double v[3])
{
    return gnc_v3_is_finite(v) && (v[0] >= 0.0) && (v[1] >= 0.0) && (v[2] >= 0.0);
}

bool gnc_attitude_config_ok(const gnc_attitude_config_t *cfg)
{
    if (cfg == NULL) {
        return false;
    }
    const bool gains = nonneg3(cfg->kp) && nonneg3(cfg->kd) && nonneg3(cfg->ki) && nonneg3(cfg->integral_max);
    const bool limits = nonneg3(cfg->torque_max_nm) && (cfg->torque_max_nm[0] > 0.0) &&
                        (cfg->torque_max_nm[1] > 0.0) && (cfg->torque_max_nm[2] > 0.0);
    const bool scalars = (cfg->integral_zone >= 0.0) && (cfg->min_range_m >= 0.0) && (cfg->singular_eps > 0.0) &&
                         (cfg->dt_s > 0.0) && (isfinite(cfg->dt_s) != 0) && (isfinite(cfg->integral_zone) != 0);
    return gains && limits && scalars;
}

bool gnc_attitude_pointing(const double rho_m[3], double min_range_m, double singular_eps, double q_d_l[4])
{
    GNC_ASSERT((rho_m != NULL) && (q_d_l != NULL));
    if (!gnc_v3_is_finite(rho_m)) {
        return false;
    }
    double los[3];
    const double minus_rho[3] = {-rho_m[0], -rho_m[1], -rho_m[2]};
    if (!gnc_v3_normalize(minus_rho, min_range_m, los)) {
        return false;
    }
    const double i_l[3] = {1.0, 0.0, 0.0};
    double n[3];
    gnc_v3_cross(i_l, los, n);
    const double s = gnc_v3_norm(n);
    const double c = gnc_v3_dot(i_l, los);
    if (s < singular_eps) {
        if (c > 0.0) {
            gnc_q_identity(q_d_l);  // already pointing along +i_L (the nominal V-bar approach from -x)
        } else {
            const double j_l[3] = {0.0, 1.0, 0.0};
            gnc_q_from_axis_angle(j_l, 3.14159265358979323846, q_d_l);  // any axis normal to i_L works
        }
        return true;
    }
    gnc_v3_scale(n, 1.0 / s, n);
    gnc_q_from_axis_angle(n, atan2(s, c), q_d_l);  // theta in [0, pi]: eta >= 0 already
    return true;
}

void gnc_attitude_reset(gnc_attitude_state_t *state)
{
    GNC_ASSERT(state != NULL);
    memset(state, 0, sizeof *state);
    gnc_q_identity(state->q_d_l);
}

// Line-of-sight rate l x dl/dt in LVLH axes; zero when the velocity is not valid.
static void los_rate(const gnc_attitude_input_t *in, double w_los[3])
{
    gnc_v3_set(w_los, 0.0, 0.0, 0.0);
    const double r = gnc_v3_norm(in->rho_m);
    if (!in->rho_valid || !in->rho_dot_valid || !gnc_v3_is_finite(in->rho_dot_mps) || !(r > 0.0)) {
        return;
    }
    // l = -rho/r, so l x dl/dt = (rho x rho_dot) / r^2.
    gnc_v3_cross(in->rho_m, in->rho_dot_mps, w_los);
    gnc_v3_scale(w_los, 1.0 / (r * r), w_los);
}

// Scales `torque` so that every |torque_i| <= max_i; returns true if it had to.
static bool saturate(const double max_nm[3], double torque[3])
{
    double scale = 1.0;
    for (int i = 0; i < 3; i++) {
        const double a = fabs(torque[i]);
        if (a > max_nm[i]) {
            scale = fmin(scale, max_nm[i] / a);
        }
    }
    gnc_v3_scale(torque, scale, torque);
    return scale < 1.0;
}

static void integrate(const gnc_attitude_config_t *cfg, gnc_attitude_state_t *state, const double xi[3])
{
    const double m = fmax(fabs(xi[0]), fmax(fabs(xi[1]), fabs(xi[2])));
    if (!(m < cfg->integral_zone)) {
        return;
    }
    for (int i = 0; i < 3; i++) {
        const double v = state->integral[i] + (xi[i] * cfg->dt_s);
        state->integral[i] = fmax(-cfg->integral_max[i], fmin(cfg->integral_max[i], v));
    }
}

void gnc_attitude_update(const gnc_attitude_config_t *cfg, gnc_attitude_state_t *state,
                         const gnc_attitude_input_t *in, gnc_attitude_output_t *out)
{
    GNC_ASSERT((state != NULL) && (in != NULL) && (out != NULL));
    GNC_ASSERT(gnc_attitude_config_ok(cfg));
    memset(out, 0, sizeof *out);
    gnc_q_identity(out->q_e);
    out->status = GNC_ATT_OK;
    if (!(in->rho_valid && gnc_attitude_pointing(in->rho_m, cfg->min_range_m, cfg->singular_eps, state->q_d_l))) {
        out->status = GNC_ATT_HOLD_LOS;
    }
    gnc_q_copy(state->q_d_l, out->q_d_l);
    double q_c_l[4];
    const bool att_ok = in->att_valid && in->rate_valid && gnc_q_is_finite(in->q_c_l) && gnc_v3_is_finite(in->w_c_i) &&
                        gnc_v3_is_finite(in->w_l_i) && gnc_q_normalize(in->q_c_l, q_c_l);
    if (!att_ok) {
        out->status = GNC_ATT_NO_ATTITUDE;
        return;
    }
    double q_d_conj[4];
    gnc_q_conj(state->q_d_l, q_d_conj);
    gnc_q_mul(q_d_conj, q_c_l, out->q_e);
    gnc_q_positive(out->q_e, out->q_e);
    const double xi[3] = {out->q_e[1], out->q_e[2], out->q_e[3]};

    double w_l_c[3];  // LVLH rate in body axes
    double w_c_l[3];
    double w_los[3];
    gnc_q_rotate(q_c_l, in->w_l_i, w_l_c);
    gnc_v3_sub(in->w_c_i, w_l_c, w_c_l);
    los_rate(in, w_los);
    if (out->status == GNC_ATT_HOLD_LOS) {
        gnc_v3_set(w_los, 0.0, 0.0, 0.0);  // a held attitude does not move
    }
    gnc_q_rotate(q_c_l, w_los, out->w_d_l);

    for (int i = 0; i < 3; i++) {
        out->torque_nm[i] = -(cfg->kp[i] * xi[i]) - (cfg->kd[i] * (w_c_l[i] - out->w_d_l[i])) -
                            (cfg->ki[i] * state->integral[i]);
    }
    out->saturated = saturate(cfg->torque_max_nm, out->torque_nm);
    if (!out->saturated) {
        integrate(cfg, state, xi);  // conditional integration: no windup while saturated
    }
}
