// Quaternion attitude PID: profile, target pointing and relative references (see gnc/attitude.h).
#include "gnc/attitude.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "gnc/alloc.h"
#include "gnc/gnc_assert.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"
#include "thruster_lut.h"
#include "vehicle_params.h"

static const double POLE_RAD_S = 0.3;
static const double INTEGRAL_FRACTION = 0.3;
static const double DEG = 3.14159265358979323846 / 180.0;
// ASSUMPTION (the seeds give no field of view): a 1024 px NAC, half field 512 px.
static const double NAC_HALF_FIELD_PX = 512.0;
static const double LOS_SIGMAS = 3.0;             // line-of-sight error budgeted at 3 sigma
static const double WAC_ESTIMATE_SIGMA_DEG = 0.4;  // target-attitude estimate noise with the WAC (1 sigma)
static const double WAC_DEADBAND_SIGMAS = 2.5;

// Pointing dead band of a camera band whose inner edge is at `r_in_m` (attitude.h).
static double camera_band_deadband(double r_in_m)
{
    const double l = GNC_VEHICLE_TARGET_LENGTH_M;
    const double half_field = NAC_HALF_FIELD_PX * GNC_VEHICLE_ANG_PX_RAD;
    return 0.5 * (half_field - (LOS_SIGMAS * l / r_in_m) - (0.5 * l / r_in_m));
}

double gnc_attitude_band_deadband(gnc_attitude_ref_t ref)
{
    if (ref == GNC_ATT_REF_PROFILE) {
        return camera_band_deadband(GNC_VEHICLE_ISL_MIN_RANGE_M);
    }
    if (ref == GNC_ATT_REF_RELATIVE) {
        return WAC_DEADBAND_SIGMAS * WAC_ESTIMATE_SIGMA_DEG * DEG;
    }
    return camera_band_deadband(GNC_VEHICLE_WAC_MAX_RANGE_M);
}

// On-time of the law's minimum pulse for valve model `valve`. The law's impulse bit is the smallest the
// vehicle's real valves make, eta(t_min) t_min at full thrust: the limit cycle its rate limit and
// hand-over were sized and tested for. Valves that make that impulse with a shorter pulse (ideal ones:
// eta = 1, no minimum) fire that shorter pulse (whole ICD ticks, never below their own minimum), so the
// flight flies the same cycle on either, not a 1/eta times stronger one on the ideal valves.
static double pulse_on_time(const gnc_alloc_valve_t *valve, double dt_s)
{
    const gnc_alloc_valve_t *real = gnc_alloc_valve((uint32_t)GNC_THRUSTERS_NONIDEAL);
    if (valve == real) {
        return real->min_on_s;
    }
    const double t_min = real->min_on_s;
    const double bit_s = gnc_alloc_efficiency(gnc_alloc_flight_geometry(), t_min, dt_s - t_min) * t_min;
    const gnc_alloc_geometry_t g = {NULL, NULL, NULL, valve->eff_c1, valve->eff_c2};
    const double max_ticks = floor((dt_s / GNC_ALLOC_TICK_S) + 1e-9);
    double k = fmax(1.0, ceil((valve->min_on_s / GNC_ALLOC_TICK_S) - 1e-9));
    for (; k < max_ticks; k += 1.0) {  // bounded: at most 8191 ticks (alloc.h), once at configuration
        const double t = k * GNC_ALLOC_TICK_S;
        if ((gnc_alloc_efficiency(&g, t, dt_s - t) * t) >= bit_s) {
            break;
        }
    }
    return k * GNC_ALLOC_TICK_S;
}

// Minimum pulse about body axis `axis`: the torque command that fires the pure-torque thrusters of
// the flight LUT for exactly the pulse's on-time in one period, and its modelled angular impulse (attitude.h).
static void minimum_pulse(unsigned axis, double dt_s, uint32_t model, double *torque_nm, double *impulse_nms)
{
    double duty_max = 0.0;  // duty per N.m of the most loaded thruster (both signs: the layout is symmetric)
    for (unsigned j = 0U; j < GNC_THRUSTER_COUNT; j++) {
        duty_max = fmax(duty_max, fmax(gnc_thruster_lut_pos[3U + axis][j], gnc_thruster_lut_neg[3U + axis][j]));
    }
    GNC_ASSERT(duty_max > 0.0);
    const double t_on = pulse_on_time(gnc_alloc_valve(model), dt_s);
    const double eta = gnc_alloc_efficiency(gnc_alloc_geometry(model), t_on, dt_s - t_on);
    *torque_nm = t_on / (duty_max * dt_s);
    *impulse_nms = eta * (t_on / duty_max);  // eta x full-on torque of those thrusters x t_on
}

bool gnc_attitude_set_thrusters(gnc_attitude_config_t *cfg, uint32_t model)
{
    GNC_ASSERT(cfg != NULL);
    if (!gnc_alloc_thrusters_ok(model) || !(cfg->dt_s > (2.0 * GNC_ALLOC_TICK_S)) || (isfinite(cfg->dt_s) == 0)) {
        return false;
    }
    for (unsigned i = 0U; i < 3U; i++) {
        minimum_pulse(i, cfg->dt_s, model, &cfg->pulse_torque_nm[i], &cfg->impulse_bit_nms[i]);
    }
    return true;
}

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
    cfg->far_range_m = GNC_VEHICLE_ISL_MIN_RANGE_M;    // the sensor bands ([B21] 5.1): ISL + NAC above,
    cfg->close_range_m = GNC_VEHICLE_WAC_MAX_RANGE_M;  // WAC below
    cfg->ref_hysteresis_m = 100.0;
    cfg->deadband_rad = 0.25 * DEG;
    cfg->deadband_relative_rad = 1.0 * DEG;
    cfg->deadband_relative_radps = 0.04 * DEG;
    cfg->deadband_rate_radps = 0.02 * DEG;
    cfg->phase_plane = true;
    for (unsigned i = 0U; i < 3U; i++) {
        cfg->inertia_kgm2[i] = inertia_kgm2[i];
        minimum_pulse(i, dt_s, (uint32_t)GNC_THRUSTERS_NONIDEAL, &cfg->pulse_torque_nm[i], &cfg->impulse_bit_nms[i]);
        cfg->pp_deadband_rad[i] = gnc_attitude_band_deadband((gnc_attitude_ref_t)i);
    }
    cfg->pp_enter_factor = 2.0;
    cfg->pp_exit_factor = 4.0;
    cfg->pp_enter_radps = 0.05 * DEG;
    cfg->pp_exit_radps = 0.1 * DEG;
    cfg->pp_outward_factor = 0.0;  // off: the law as designed for HOLD, TRANSFER, GLIDESLOPE
}

static bool positive3(const double v[3])
{
    return gnc_v3_is_finite(v) && (v[0] > 0.0) && (v[1] > 0.0) && (v[2] > 0.0);
}

static bool phase_plane_ok(const gnc_attitude_config_t *cfg)
{
    const bool pos = positive3(cfg->inertia_kgm2) && positive3(cfg->pulse_torque_nm) &&
                     positive3(cfg->impulse_bit_nms) && positive3(cfg->pp_deadband_rad);
    const bool enter = (cfg->pp_enter_factor > 0.0) && (cfg->pp_enter_radps > 0.0) &&
                       (isfinite(cfg->pp_exit_factor) != 0) && (isfinite(cfg->pp_exit_radps) != 0);
    const bool hysteresis = (cfg->pp_exit_factor > cfg->pp_enter_factor) && (cfg->pp_exit_radps > cfg->pp_enter_radps);
    const bool outward = (cfg->pp_outward_factor >= 0.0) && (isfinite(cfg->pp_outward_factor) != 0);
    return !cfg->phase_plane || (pos && enter && hysteresis && outward);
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
    const bool deadband = (cfg->deadband_rad >= 0.0) && (cfg->deadband_rate_radps >= 0.0) &&
                          (cfg->deadband_relative_rad >= 0.0) && (isfinite(cfg->deadband_relative_rad) != 0) &&
                          (cfg->deadband_relative_radps >= 0.0) && (isfinite(cfg->deadband_relative_radps) != 0) &&
                          (isfinite(cfg->deadband_rad) != 0) && (isfinite(cfg->deadband_rate_radps) != 0);
    const bool bands = deadband && (cfg->close_range_m > 0.0) && (cfg->far_range_m > cfg->close_range_m) &&
                       (isfinite(cfg->far_range_m) != 0) && (cfg->ref_hysteresis_m >= 0.0) &&
                       (cfg->ref_hysteresis_m < (cfg->far_range_m - cfg->close_range_m));
    return gains && limits && scalars && bands && phase_plane_ok(cfg);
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

gnc_attitude_ref_t gnc_attitude_select_ref(const gnc_attitude_config_t *cfg, gnc_attitude_ref_t prev, double range_m,
                                           bool target_valid)
{
    GNC_ASSERT(cfg != NULL);
    if (!(isfinite(range_m) != 0)) {
        return ((prev == GNC_ATT_REF_RELATIVE) && !target_valid) ? GNC_ATT_REF_POINTING : prev;
    }
    const double h = cfg->ref_hysteresis_m;
    const double close = cfg->close_range_m + ((prev == GNC_ATT_REF_RELATIVE) ? h : -h);
    const double far = cfg->far_range_m + ((prev == GNC_ATT_REF_PROFILE) ? -h : h);
    if (target_valid && (range_m < close)) {
        return GNC_ATT_REF_RELATIVE;
    }
    if (range_m > far) {
        return GNC_ATT_REF_PROFILE;
    }
    return GNC_ATT_REF_POINTING;
}

void gnc_attitude_euler321_to_q(const double e_rad[3], double q[4])
{
    GNC_ASSERT((e_rad != NULL) && (q != NULL));
    const double ex[3] = {1.0, 0.0, 0.0};
    const double ey[3] = {0.0, 1.0, 0.0};
    const double ez[3] = {0.0, 0.0, 1.0};
    double qx[4];
    double qy[4];
    double qz[4];
    gnc_q_from_axis_angle(ex, e_rad[0], qx);
    gnc_q_from_axis_angle(ey, e_rad[1], qy);
    gnc_q_from_axis_angle(ez, e_rad[2], qz);
    // Frames l -> a (z), a -> b (y), b -> x (x): q_x/l = q_a/l (x) q_b/a (x) q_x/b (gnc/quat.h).
    double qzy[4];
    gnc_q_mul(qz, qy, qzy);
    gnc_q_mul(qzy, qx, q);
    gnc_q_positive(q, q);
}

void gnc_attitude_q_to_euler321(const double q[4], double e_rad[3])
{
    GNC_ASSERT((q != NULL) && (e_rad != NULL));
    gnc_mat3_t r;
    gnc_q_to_dcm(q, &r);
    // R = R1(phi) R2(theta) R3(psi): R01 = c(theta) s(psi), R00 = c(theta) c(psi), R02 = -s(theta),
    // R12 = s(phi) c(theta), R22 = c(phi) c(theta).
    const double s_theta = fmax(-1.0, fmin(1.0, -r.m[0][2]));
    e_rad[0] = atan2(r.m[1][2], r.m[2][2]);
    e_rad[1] = asin(s_theta);
    e_rad[2] = atan2(r.m[0][1], r.m[0][0]);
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

static const double REF_NORM_TOL = 1e-6;  // a reference quaternion must be unit to this

// The desired attitude of this cycle into state->q_d_l (held when unusable) and its rate w.r.t.
// LVLH in LVLH axes.
static gnc_attitude_status_t desired(const gnc_attitude_config_t *cfg, gnc_attitude_state_t *state,
                                     const gnc_attitude_input_t *in, double w_d_lvlh[3])
{
    gnc_v3_set(w_d_lvlh, 0.0, 0.0, 0.0);  // a held or profile attitude does not move w.r.t. LVLH
    if (in->ref == GNC_ATT_REF_PROFILE) {
        return gnc_q_unit(in->q_ref, REF_NORM_TOL, state->q_d_l) ? GNC_ATT_OK : GNC_ATT_BAD_REF;
    }
    if (in->ref == GNC_ATT_REF_RELATIVE) {
        double q_t_l[4];
        double q_d_t[4];
        if (!gnc_q_unit(in->q_t_l, REF_NORM_TOL, q_t_l) || !gnc_q_unit(in->q_ref, REF_NORM_TOL, q_d_t) || !gnc_v3_is_finite(in->w_t_l)) {
            return GNC_ATT_BAD_REF;
        }
        gnc_q_mul(q_t_l, q_d_t, state->q_d_l);  // q_d/l = q_t/l (x) q_d/t
        gnc_q_positive(state->q_d_l, state->q_d_l);
        double q_l_t[4];
        gnc_q_conj(q_t_l, q_l_t);
        gnc_q_rotate(q_l_t, in->w_t_l, w_d_lvlh);  // w_t/l to LVLH axes: R_lt w
        return GNC_ATT_OK;
    }
    if (!(in->rho_valid && gnc_attitude_pointing(in->rho_m, cfg->min_range_m, cfg->singular_eps, state->q_d_l))) {
        return GNC_ATT_HOLD_LOS;
    }
    los_rate(in, w_d_lvlh);
    return GNC_ATT_OK;
}

// The hand-over rule with hysteresis (attitude.h): true while the phase plane is in charge.
static bool use_phase_plane(const gnc_attitude_config_t *cfg, bool was_phase_plane, double angle_rad, double rate_radps,
                            double db_rad)
{
    if (!cfg->phase_plane) {
        return false;
    }
    if (was_phase_plane) {
        return (angle_rad <= (cfg->pp_exit_factor * db_rad)) && (rate_radps <= cfg->pp_exit_radps);
    }
    return (angle_rad < (cfg->pp_enter_factor * db_rad)) && (rate_radps < cfg->pp_enter_radps);
}

// One axis of the minimum-impulse phase-plane law: -1, 0 or +1 minimum pulse (attitude.h).
static int8_t phase_plane_pulse(double theta_rad, double w_radps, double dt_s, double db_rad, double dw_radps,
                                double rate_limit_radps, double outward_factor)
{
    if (fabs(w_radps) > rate_limit_radps) {
        return (w_radps > 0.0) ? (int8_t)-1 : (int8_t)1;
    }
    const double s = theta_rad + (dt_s * w_radps);
    const double side = (s > 0.0) ? 1.0 : -1.0;
    if ((fabs(s) > db_rad) && ((side * w_radps) > (-0.125 * dw_radps))) {
        return (s > 0.0) ? (int8_t)-1 : (int8_t)1;
    }
    // Optional (FINAL): moving away from the reference faster than outward_factor impulse bits, brake
    // anywhere in the band, so the rate error stays within about that many bits of the reference's.
    if ((outward_factor > 0.0) && ((side * w_radps) > (outward_factor * dw_radps))) {
        return (w_radps > 0.0) ? (int8_t)-1 : (int8_t)1;
    }
    return 0;
}

void gnc_attitude_update(const gnc_attitude_config_t *cfg, gnc_attitude_state_t *state,
                         const gnc_attitude_input_t *in, gnc_attitude_output_t *out)
{
    GNC_ASSERT((state != NULL) && (in != NULL) && (out != NULL));
    GNC_ASSERT(gnc_attitude_config_ok(cfg));
    memset(out, 0, sizeof *out);
    gnc_q_identity(out->q_e);
    double w_d_lvlh[3];  // desired rate w.r.t. LVLH, LVLH axes
    out->status = desired(cfg, state, in, w_d_lvlh);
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
    gnc_q_rotate(q_c_l, in->w_l_i, w_l_c);
    gnc_v3_sub(in->w_c_i, w_l_c, w_c_l);
    gnc_q_rotate(q_c_l, w_d_lvlh, out->w_d_l);
    double w_err[3];
    gnc_v3_sub(w_c_l, out->w_d_l, w_err);
    const bool rel = in->ref == GNC_ATT_REF_RELATIVE;
    const double angle = gnc_q_angle(out->q_e);
    const unsigned ref = ((unsigned)in->ref < (unsigned)GNC_ATT_REF_COUNT) ? (unsigned)in->ref : 0U;
    const double db_pp = cfg->pp_deadband_rad[ref];
    const bool was_pp = state->phase_plane;
    state->phase_plane = !in->pid_only && use_phase_plane(cfg, was_pp, angle, gnc_v3_norm(w_err), db_pp);
    if (state->phase_plane) {
        gnc_v3_set(state->integral, 0.0, 0.0, 0.0);  // the PID starts clean when it takes back
        out->phase_plane = true;
        bool fired = false;
        for (unsigned i = 0U; i < 3U; i++) {
            const double dw = cfg->impulse_bit_nms[i] / cfg->inertia_kgm2[i];
            // With the RELATIVE reference the rate error carries the target estimate's noise: the
            // rate limit is not below the PID's relative rate band.
            const double rate_limit = fmax(2.0 * dw, rel ? cfg->deadband_relative_radps : 0.0);
            out->pulse[i] = phase_plane_pulse(2.0 * xi[i], w_err[i], cfg->dt_s, db_pp, dw, rate_limit,
                                              cfg->pp_outward_factor);
            out->torque_nm[i] = (double)out->pulse[i] * cfg->pulse_torque_nm[i];
            fired = fired || (out->pulse[i] != 0);
        }
        out->in_deadband = !fired;
        return;
    }
    const double db = rel ? cfg->deadband_relative_rad : cfg->deadband_rad;
    const double db_rate = rel ? cfg->deadband_relative_radps : cfg->deadband_rate_radps;
    if ((angle < db) && (gnc_v3_norm(w_err) < db_rate)) {
        // Zero torque and a cleared integral: a bias the band absorbs needs no integral, and one kept
        // from before would kick the attitude out of the band as soon as the law acts again.
        out->in_deadband = true;
        gnc_v3_set(state->integral, 0.0, 0.0, 0.0);
        return;
    }

    for (int i = 0; i < 3; i++) {
        out->torque_nm[i] = -(cfg->kp[i] * xi[i]) - (cfg->kd[i] * (w_c_l[i] - out->w_d_l[i])) -
                            (cfg->ki[i] * state->integral[i]);
    }
    out->saturated = saturate(cfg->torque_max_nm, out->torque_nm);
    if (!out->saturated) {
        integrate(cfg, state, xi);  // conditional integration: no windup while saturated
    }
}
