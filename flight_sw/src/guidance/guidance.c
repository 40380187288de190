// Hold-point sequencer and translational guidance (see gnc/guidance.h).
#include "gnc/guidance.h"

#include <math.h>
#include <string.h>

#include "gnc/cam.h"
#include "gnc/gnc_assert.h"
#include "gnc/mat.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"
#include "vehicle_params.h"

#define LATE_START_S 60.0

gnc_guid_config_t gnc_guid_config_default(void)
{
    gnc_guid_config_t c;
    (void)memset(&c, 0, sizeof(c));
    static const double hp[GNC_HP_COUNT][3] = {{-50000.0, -7602.4, 5994.6},
                                               {-11457.3, -7602.4, 5994.6},
                                               {-900.3, -1909.7, 477.7},
                                               {-100.0, 0.0, 0.0},
                                               {0.0, 0.0, 0.0}};
    (void)memcpy(c.hp_m, hp, sizeof(hp));
    c.legs = gnc_xfer_legs;
    c.plan = &gnc_gls_hp3_hp4;
    for (size_t k = 0U; k < (size_t)GNC_XFER_LEG_COUNT; k++) {
        c.hp_depart_s[k] = gnc_xfer_legs[k].leg_epoch_s;
    }
    c.hp_depart_s[3] = gnc_gls_hp3_hp4.leg_epoch_s;
    c.dt_s = 0.5;
    c.accel_max_mps2 = 0.02;
    c.box_frac = 0.02;
    c.box_min_m = 1.0;
    c.arrive_frac = 0.05;
    c.arrive_min_m = 2.0;
    c.arrive_vel_mps = 0.005;
    c.kp_per_s = 1.0e-3;
    c.v_max_mps = 0.5;
    c.kv_per_s = 0.1;
    c.v_deadband_mps = 0.002;
    c.hold_min_s = 600.0;
    // An open-loop transfer flies on the estimate at departure: a velocity error dv becomes an
    // arrival error of ~|Phi_rv| dv (~1e5 s on the 40 h leg), so 3 mm/s keeps HP0->HP1 inside its 5 %.
    c.depart_sigma_vel_mps = 0.003;
    c.gls_dv_deadband_mps = 1.0e-4;
    // Ports together with the chaser axes along the target's: rho = r_pt - r_pc (-2.9 m on x).
    gnc_v3_set(c.berth_rho_m, GNC_VEHICLE_TARGET_PORT_X_M - GNC_VEHICLE_CHASER_PORT_X_M,
               GNC_VEHICLE_TARGET_PORT_Y_M - GNC_VEHICLE_CHASER_PORT_Y_M,
               GNC_VEHICLE_TARGET_PORT_Z_M - GNC_VEHICLE_CHASER_PORT_Z_M);
    // Half the [B21] capture criteria (0.10 m, 0.01 m/s): contact is declared on the estimate, so the
    // truth keeps a margin for the navigation error.
    c.berth_pos_tol_m = 0.05;
    c.berth_vel_tol_mps = 0.005;
    c.retreat_speed_mps = 0.1;
    // Halfway, once the filter has recovered from the first burn's execution error, and at 90 %,
    // where the remaining lever |Phi_rv| ~ 0.1 duration turns the estimate's mm/s into metres.
    c.mcc_frac[0] = 0.5;
    c.mcc_frac[1] = 0.9;
    c.mcc_dv_min_mps = 5.0e-4;
    c.mcc_sigma_pos_frac = 0.01;
    c.mcc_sigma_vel_mps = 0.003;
    c.mcc_lead_s = 60.0;
    c.mcc_substep_max_s = 18.75;
    return c;
}

static bool positive(double v)
{
    return (v > 0.0) && isfinite(v);
}

bool gnc_guid_config_ok(const gnc_guid_config_t *cfg)
{
    if ((cfg == NULL) || (cfg->legs == NULL) || (cfg->plan == NULL)) {
        return false;
    }
    bool ok = (cfg->plan->node_count >= 2U) && (cfg->plan->node_count <= (uint32_t)GNC_GLS_MAX_NODES);
    for (size_t k = 0U; k < GNC_HP_COUNT; k++) {
        ok = ok && gnc_v3_is_finite(cfg->hp_m[k]);
    }
    for (size_t k = 0U; k + 1U < GNC_HP_COUNT; k++) {
        ok = ok && isfinite(cfg->hp_depart_s[k]);
    }
    ok = ok && positive(cfg->dt_s) && positive(cfg->accel_max_mps2) && (cfg->box_frac >= 0.0);
    ok = ok && positive(cfg->box_min_m) && (cfg->arrive_frac >= 0.0) && positive(cfg->arrive_min_m);
    ok = ok && positive(cfg->arrive_vel_mps) && positive(cfg->kp_per_s) && positive(cfg->v_max_mps);
    ok = ok && positive(cfg->kv_per_s) && (cfg->v_deadband_mps >= 0.0) && (cfg->hold_min_s >= 0.0);
    ok = ok && (cfg->gls_dv_deadband_mps >= 0.0) && gnc_v3_is_finite(cfg->berth_rho_m);
    ok = ok && positive(cfg->depart_sigma_vel_mps);
    ok = ok && positive(cfg->berth_pos_tol_m) && positive(cfg->berth_vel_tol_mps) && positive(cfg->retreat_speed_mps);
    double f_prev = 0.0;
    bool unused = false;
    for (size_t k = 0U; k < GNC_MCC_MAX; k++) {
        const double f = cfg->mcc_frac[k];
        ok = ok && isfinite(f) && (f >= 0.0) && (f < 1.0) && (unused ? (f == 0.0) : ((f == 0.0) || (f > f_prev)));
        unused = unused || (f == 0.0);
        f_prev = f;
    }
    ok = ok && (cfg->mcc_dv_min_mps >= 0.0) && isfinite(cfg->mcc_dv_min_mps) && positive(cfg->mcc_sigma_pos_frac);
    ok = ok && positive(cfg->mcc_sigma_vel_mps) && (cfg->mcc_lead_s >= 0.0) && isfinite(cfg->mcc_lead_s);
    ok = ok && positive(cfg->mcc_substep_max_s);
    for (size_t k = 0U; ok && (k < (size_t)GNC_XFER_LEG_COUNT); k++) {
        // the longest preparation must fit the squaring bound
        ok = positive(cfg->legs[k].duration_s) &&
             (cfg->legs[k].duration_s <= ldexp(cfg->mcc_substep_max_s, (int)GNC_MCC_SQUARINGS_MAX));
    }
    return ok;
}

void gnc_guid_reset(gnc_guid_state_t *st)
{
    GNC_ASSERT(st != NULL);
    (void)memset(st, 0, sizeof(*st));
}

gnc_guid_counters_t gnc_guid_counters(const gnc_guid_state_t *st)
{
    GNC_ASSERT(st != NULL);
    return st->counters;
}

gnc_mcc_record_t gnc_guid_mcc_record(const gnc_guid_state_t *st, uint32_t leg, uint32_t k)
{
    GNC_ASSERT(st != NULL);
    if ((leg >= (uint32_t)GNC_XFER_LEG_COUNT) || (k >= GNC_MCC_MAX)) {
        gnc_mcc_record_t none;
        (void)memset(&none, 0, sizeof(none));
        return none;
    }
    return st->mcc[leg][k];
}

bool gnc_guid_mcc_dv(const double phi[36], const double x[6], const double rho_f_m[3], double dv_mps[3],
                     double *miss_m)
{
    GNC_ASSERT((phi != NULL) && (x != NULL) && (rho_f_m != NULL) && (dv_mps != NULL));
    double e[3];
    double prv[9];
    for (size_t i = 0U; i < 3U; i++) {
        double r = -rho_f_m[i];
        for (size_t j = 0U; j < 6U; j++) {
            r += phi[(i * 6U) + j] * x[j];
        }
        e[i] = r;
        for (size_t j = 0U; j < 3U; j++) {
            prv[(i * 3U) + j] = phi[(i * 6U) + 3U + j];
        }
    }
    if (miss_m != NULL) {
        *miss_m = gnc_v3_norm(e);
    }
    gnc_v3_set(dv_mps, 0.0, 0.0, 0.0);
    size_t piv[3];
    if (!gnc_mat_lu_factor(prv, piv, 3U)) {
        return false;
    }
    gnc_mat_lu_solve(prv, piv, e, 3U);
    if (!gnc_v3_is_finite(e)) {
        return false;
    }
    gnc_v3_scale(e, -1.0, dv_mps);
    return true;
}

void gnc_guid_transfer_dv1(const gnc_xfer_leg_t *leg, const double x0[6], double dv1[3])
{
    GNC_ASSERT((leg != NULL) && (x0 != NULL) && (dv1 != NULL));
    double miss[3];
    for (size_t i = 0U; i < 3U; i++) {
        double xr = 0.0;
        for (size_t j = 0U; j < 6U; j++) {
            xr += leg->x_f0[i][j] * x0[j];
        }
        miss[i] = leg->rhof_m[i] - xr;
    }
    for (size_t i = 0U; i < 3U; i++) {
        dv1[i] = leg->y_rho_inv[i][0] * miss[0] + leg->y_rho_inv[i][1] * miss[1] + leg->y_rho_inv[i][2] * miss[2];
    }
}

void gnc_guid_gls_dv(const gnc_gls_plan_t *plan, uint32_t k, const double x[6], double dv[3])
{
    GNC_ASSERT((plan != NULL) && (x != NULL) && (dv != NULL) && (k < plan->node_count));
    if ((k + 1U) >= plan->node_count) {
        gnc_v3_sub(plan->v_final_mps, &x[3], dv);
        return;
    }
    const gnc_gls_arc_t *arc = &plan->arc[k];
    double miss[3];
    for (size_t i = 0U; i < 3U; i++) {
        miss[i] = plan->node[k + 1U].rho_m[i] -
                  (arc->phi_rr[i][0] * x[0] + arc->phi_rr[i][1] * x[1] + arc->phi_rr[i][2] * x[2]);
    }
    for (size_t i = 0U; i < 3U; i++) {
        const double v = arc->phi_rv_inv[i][0] * miss[0] + arc->phi_rv_inv[i][1] * miss[1] +
                         arc->phi_rv_inv[i][2] * miss[2];
        dv[i] = v - x[3U + i];
    }
}

double gnc_guid_cone_l(const double rho_m[3], const double q_t_l[4], double cos_beta)
{
    GNC_ASSERT((rho_m != NULL) && (q_t_l != NULL));
    double rho_t[3];
    gnc_q_rotate(q_t_l, rho_m, rho_t);
    return rho_t[0] + gnc_v3_norm(rho_m) * cos_beta;
}

static double sat(double v, double lim)
{
    return (v > lim) ? lim : ((v < -lim) ? -lim : v);
}

static void start_burn(gnc_guid_state_t *st, const double dv[3])
{
    gnc_v3_copy(dv, st->dv_rem);
    st->burning = gnc_v3_norm(dv) > 0.0;
    st->counters.burns += st->burning ? 1U : 0U;
}

// One cycle of a finite burn; returns true while it continues. The whole vector is scaled so that
// no axis exceeds the limit: the burn keeps its direction and costs |dv| (2-norm), as the impulse.
static bool burn_step(const gnc_guid_config_t *cfg, gnc_guid_state_t *st, double a[3])
{
    gnc_v3_set(a, 0.0, 0.0, 0.0);
    if (!st->burning) {
        return false;
    }
    const double m = fmax(fabs(st->dv_rem[0]), fmax(fabs(st->dv_rem[1]), fabs(st->dv_rem[2]))) / cfg->dt_s;
    const double s = (m > cfg->accel_max_mps2) ? (cfg->accel_max_mps2 / m) : 1.0;
    for (size_t i = 0U; i < 3U; i++) {
        a[i] = s * st->dv_rem[i] / cfg->dt_s;
        st->dv_rem[i] = (s < 1.0) ? (st->dv_rem[i] - a[i] * cfg->dt_s) : 0.0;
    }
    st->burning = s < 1.0;
    return true;
}

static uint32_t nearest_hp(const gnc_guid_config_t *cfg, const double rho[3], uint32_t last)
{
    uint32_t best = 0U;
    double best_d = INFINITY;
    for (uint32_t k = 0U; k <= last; k++) {
        double e[3];
        gnc_v3_sub(rho, cfg->hp_m[k], e);
        const double d = gnc_v3_norm(e);
        if (d < best_d) {
            best_d = d;
            best = k;
        }
    }
    return best;
}

static void begin_hold(const gnc_guid_config_t *cfg, gnc_guid_state_t *st, const gnc_guid_input_t *in,
                       gnc_mode_t prev)
{
    st->t_hold_start_s = in->t_s;
    st->burning = false;
    if (in->hold_kind == GNC_HOLD_IN_PLACE) {
        // resume toward the destination of what was interrupted (HP3 for the glideslope and FINAL)
        st->resume_hp = (prev == GNC_MODE_TRANSFER) ? (st->hp + 1U) : nearest_hp(cfg, in->x, 3U);
        st->resume_hp = ((prev == GNC_MODE_GLIDESLOPE) || (prev == GNC_MODE_FINAL)) ? 3U : st->resume_hp;
        st->on_hp = false;
        gnc_v3_copy(in->x, st->target);
        return;
    }
    if (in->hold_kind == GNC_HOLD_RESUME) {
        st->hp = st->resume_hp;
    } else if (prev == GNC_MODE_INIT) {
        st->hp = nearest_hp(cfg, in->x, 3U);
    } else {
        // AT_HP after a leg: the hold point was advanced when the leg completed
    }
    st->on_hp = true;
    gnc_v3_copy(cfg->hp_m[st->hp], st->target);
}

// The hold law's dead band on each axis (see gnc_guid_hold_reach): the position box and the
// velocity-error band, both widened by what the filter cannot resolve.
static void hold_band(const gnc_guid_config_t *cfg, double range_m, const double sigma[6], double box[3],
                      double vdb[3])
{
    for (size_t i = 0U; i < 3U; i++) {
        box[i] = fmax(cfg->box_min_m, cfg->box_frac * range_m) + 3.0 * sigma[i];
        vdb[i] = cfg->v_deadband_mps + 3.0 * sigma[3U + i];
    }
}

void gnc_guid_hold_reach(const gnc_guid_config_t *cfg, double range_m, const double sigma[6], double reach_m[3],
                         double vdb_mps[3])
{
    GNC_ASSERT((cfg != NULL) && (sigma != NULL) && (reach_m != NULL) && (vdb_mps != NULL));
    double box[3];
    hold_band(cfg, range_m, sigma, box, vdb_mps);
    for (size_t i = 0U; i < 3U; i++) {
        // outside the box the law asks for kp * out back, and acts only once that exceeds the velocity
        // band: at rest it leaves the chaser anywhere up to box + band / kp
        reach_m[i] = box[i] + (vdb_mps[i] / cfg->kp_per_s);
    }
}

void gnc_guid_arrival_tolerance(const gnc_guid_config_t *cfg, double range_m, const double sigma[6], double *pos_m,
                                double *vel_mps)
{
    GNC_ASSERT((cfg != NULL) && (sigma != NULL) && (pos_m != NULL) && (vel_mps != NULL));
    double reach[3];
    double vdb[3];
    gnc_guid_hold_reach(cfg, range_m, sigma, reach, vdb);
    // The precision asked for, unless the hold law's own dead band (its farthest corner) is wider:
    // a chaser the law leaves alone is arrived, by construction.
    const double need = fmax(cfg->arrive_min_m, cfg->arrive_frac * range_m);
    *pos_m = fmax(need, gnc_v3_norm(reach)) + 3.0 * gnc_v3_norm(sigma);
    *vel_mps = fmax(cfg->arrive_vel_mps, gnc_v3_norm(vdb)) + 3.0 * gnc_v3_norm(&sigma[3]);
}

static void hold_law(const gnc_guid_config_t *cfg, const gnc_guid_state_t *st, const gnc_guid_input_t *in,
                     double a[3])
{
    double box[3];
    double vdb[3];
    hold_band(cfg, gnc_v3_norm(st->target), in->sigma, box, vdb);
    for (size_t i = 0U; i < 3U; i++) {
        const double e = in->x[i] - st->target[i];
        const double out = (e > box[i]) ? (e - box[i]) : ((e < -box[i]) ? (e + box[i]) : 0.0);
        const double v_des = -sat(cfg->kp_per_s * out, cfg->v_max_mps);
        const double dv = v_des - in->x[3U + i];
        a[i] = (fabs(dv) > vdb[i]) ? sat(cfg->kv_per_s * dv, cfg->accel_max_mps2) : 0.0;
    }
}

static void hold_update(const gnc_guid_config_t *cfg, gnc_guid_state_t *st, const gnc_guid_input_t *in,
                        gnc_guid_output_t *out)
{
    hold_law(cfg, st, in, out->accel_mps2);
    double e[3];
    gnc_v3_sub(in->x, st->target, e);
    const double err = gnc_v3_norm(e);
    double tol;
    double vtol;
    gnc_guid_arrival_tolerance(cfg, gnc_v3_norm(st->target), in->sigma, &tol, &vtol);
    const bool arrived = (err <= tol) && (gnc_v3_norm(&in->x[3]) <= vtol);
    out->arrival_error_m = err;
    out->at_hp_arrived = st->on_hp && arrived;
    out->nav_ready = gnc_v3_norm(&in->sigma[3]) <= cfg->depart_sigma_vel_mps;
    out->off_hp_hold = !st->on_hp;
    out->departure_due = out->at_hp_arrived && out->nav_ready && (st->hp <= 3U) && (in->t_s >= cfg->hp_depart_s[st->hp]) &&
                         (in->t_s - st->t_hold_start_s >= cfg->hold_min_s);
}

static void mcc_close(gnc_guid_state_t *st, gnc_mcc_status_t status, double t_s)
{
    gnc_mcc_record_t *r = &st->mcc[st->leg][st->mcc_next];
    r->status = status;
    r->t_s = t_s;
    st->mcc_next++;
    st->mcc_prepping = false;
    st->mcc_ready = false;
}

// Number of squarings that bring the series sub-step of horizon tau below the configured one.
static uint32_t mcc_squarings(const gnc_guid_config_t *cfg, double tau_s)
{
    uint32_t n = 0U;
    while ((n < GNC_MCC_SQUARINGS_MAX) && (ldexp(tau_s, -(int)n) > cfg->mcc_substep_max_s)) {
        n++;
    }
    return n;
}

// The mid-course corrections of the coast (see the file comment): prepares Phi in bounded chunks,
// then solves and starts the burn at the opportunity. Called in stage 1 while no burn runs.
static void mcc_step(const gnc_guid_config_t *cfg, gnc_guid_state_t *st, const gnc_guid_input_t *in,
                     gnc_guid_output_t *out)
{
    const gnc_xfer_leg_t *leg = &cfg->legs[st->leg];
    if (st->mcc_next >= GNC_MCC_MAX) {
        return;
    }
    const double frac = cfg->mcc_frac[st->mcc_next];
    if (frac <= 0.0) {
        mcc_close(st, GNC_MCC_UNUSED, in->t_s);
        return;
    }
    const double tf = st->t0_s + leg->duration_s;
    const double tc = st->t0_s + (frac * leg->duration_s);
    if (!st->mcc_prepping && !st->mcc_ready) {
        if (in->t_s < tc - cfg->mcc_lead_s) {
            return;
        }
        if (!in->elerm_valid || !gnc_mat_all_finite(in->elerm_a, 36U)) {
            if (in->t_s >= tc) {
                st->counters.mcc_skipped_model++;
                mcc_close(st, GNC_MCC_SKIPPED_MODEL, in->t_s);
            }
            return;
        }
        // a preparation started late (the ephemeris came back) plans for now instead of t_i
        st->mcc_tau_s = tf - fmax(tc, in->t_s);
        (void)memcpy(st->mcc_a, in->elerm_a, sizeof(st->mcc_a));
        const uint32_t n = mcc_squarings(cfg, st->mcc_tau_s);
        const uint32_t k = (n < GNC_MCC_SQUARINGS_PER_CYCLE) ? n : GNC_MCC_SQUARINGS_PER_CYCLE;
        gnc_cam_transition(st->mcc_a, ldexp(st->mcc_tau_s, -(int)(n - k)), k, st->mcc_phi);
        out->mcc_products += 2U + k;
        st->mcc_sq_left = n - k;
        st->mcc_prepping = st->mcc_sq_left > 0U;
        st->mcc_ready = !st->mcc_prepping;
    } else if (st->mcc_prepping) {
        const uint32_t k = (st->mcc_sq_left < GNC_MCC_SQUARINGS_PER_CYCLE) ? st->mcc_sq_left : GNC_MCC_SQUARINGS_PER_CYCLE;
        gnc_cam_square(st->mcc_phi, k);
        out->mcc_products += k;
        st->mcc_sq_left -= k;
        st->mcc_prepping = st->mcc_sq_left > 0U;
        st->mcc_ready = !st->mcc_prepping;
    } else {
        // ready: wait for the opportunity
    }
    const double late_s = in->t_s - (tf - st->mcc_tau_s);
    if (!st->mcc_ready || (late_s < 0.0)) {
        return;
    }
    if (late_s > cfg->mcc_substep_max_s) {
        st->mcc_ready = false;  // the estimate was away for a while: prepare again from now
        return;
    }
    const double range = gnc_v3_norm(in->x);
    const bool nav_ready = (gnc_v3_norm(in->sigma) <= cfg->mcc_sigma_pos_frac * range) &&
                           (gnc_v3_norm(&in->sigma[3]) <= cfg->mcc_sigma_vel_mps);
    if (!nav_ready) {
        st->counters.mcc_skipped_nav++;
        mcc_close(st, GNC_MCC_SKIPPED_NAV, in->t_s);
        return;
    }
    // Phi(tf, t) = Phi(tf, t_i) Phi(t_i, t): the late part by the same series, backwards
    double back[36];
    double phi[36];
    gnc_cam_transition(st->mcc_a, -late_s, 0U, back);
    gnc_mat_mul(phi, st->mcc_phi, back, 6U, 6U, 6U);
    out->mcc_products += 3U;
    gnc_mcc_record_t *r = &st->mcc[st->leg][st->mcc_next];
    if (!gnc_guid_mcc_dv(phi, in->x, leg->rhof_m, r->dv_mps, &r->miss_m)) {
        st->counters.mcc_skipped_model++;
        mcc_close(st, GNC_MCC_SKIPPED_MODEL, in->t_s);
        return;
    }
    st->counters.mcc_computed++;
    if (gnc_v3_norm(r->dv_mps) < cfg->mcc_dv_min_mps) {
        st->counters.mcc_skipped_small++;
        mcc_close(st, GNC_MCC_SKIPPED_SMALL, in->t_s);
        return;
    }
    start_burn(st, r->dv_mps);
    st->counters.mcc_executed++;
    out->mcc_burn = true;
    mcc_close(st, GNC_MCC_EXECUTED, in->t_s);
}

static void transfer_update(const gnc_guid_config_t *cfg, gnc_guid_state_t *st, const gnc_guid_input_t *in,
                            gnc_guid_output_t *out)
{
    const gnc_xfer_leg_t *leg = &cfg->legs[st->leg];
    if ((st->stage == 1U) && !st->burning && (in->t_s < st->t0_s + leg->duration_s)) {
        mcc_step(cfg, st, in, out);
    }
    if ((st->stage == 1U) && (in->t_s >= st->t0_s + leg->duration_s)) {
        double dv2[3];
        gnc_v3_sub(leg->rhodotf_mps, &in->x[3], dv2);
        start_burn(st, dv2);
        st->stage = 2U;
    }
    const bool burning = burn_step(cfg, st, out->accel_mps2);
    if (!st->burning && (st->stage == 0U)) {
        st->stage = 1U;
    } else if (!st->burning && (st->stage == 2U)) {
        st->stage = 3U;
        st->hp = leg->to_hp;
        double e[3];
        gnc_v3_sub(in->x, cfg->hp_m[st->hp], e);
        st->last_arrival_error_m = gnc_v3_norm(e);
        const double tol = fmax(cfg->arrive_min_m, cfg->arrive_frac * gnc_v3_norm(cfg->hp_m[st->hp]));
        if (st->last_arrival_error_m <= tol) {
            st->counters.arrivals_ok++;
        } else {
            st->counters.arrivals_missed++;
        }
        out->leg_complete = true;
    } else {
        // burning or coasting
    }
    out->burn_active = burning;
    gnc_v3_copy(leg->rhof_m, out->target_m);
    out->arrival_error_m = st->last_arrival_error_m;
}

static void gls_update(const gnc_guid_config_t *cfg, gnc_guid_state_t *st, const gnc_guid_input_t *in,
                       gnc_guid_output_t *out)
{
    const gnc_gls_plan_t *plan = cfg->plan;
    const uint32_t k = st->stage;
    if (!st->burning && (k < plan->node_count) && (in->t_s >= st->t0_s + plan->node[k].t_s)) {
        double dv[3];
        gnc_guid_gls_dv(plan, k, in->x, dv);
        for (size_t i = 0U; i < 3U; i++) {
            dv[i] = (fabs(dv[i]) < cfg->gls_dv_deadband_mps) ? 0.0 : dv[i];
        }
        start_burn(st, dv);
        st->stage = k + 1U;
        st->counters.gls_nodes++;
    }
    out->burn_active = burn_step(cfg, st, out->accel_mps2);
    if (!st->burning && (st->stage >= plan->node_count)) {
        st->hp = 4U;
        out->plan_complete = true;
    }
    const uint32_t aim = (st->stage < plan->node_count) ? st->stage : (plan->node_count - 1U);
    gnc_v3_copy(plan->node[aim].rho_m, out->target_m);
}

static void on_entry(const gnc_guid_config_t *cfg, gnc_guid_state_t *st, const gnc_guid_input_t *in, gnc_mode_t prev)
{
    st->burning = false;
    st->stage = 0U;
    switch (in->mode) {
    case GNC_MODE_HOLD:
        begin_hold(cfg, st, in, prev);
        break;
    case GNC_MODE_TRANSFER: {
        st->leg = (st->hp < (uint32_t)GNC_XFER_LEG_COUNT) ? st->hp : ((uint32_t)GNC_XFER_LEG_COUNT - 1U);
        const gnc_xfer_leg_t *leg = &cfg->legs[st->leg];
        st->t0_s = in->t_s;
        st->counters.legs_started++;
        st->counters.legs_late += (in->t_s > leg->leg_epoch_s + LATE_START_S) ? 1U : 0U;
        st->mcc_next = 0U;
        st->mcc_prepping = false;
        st->mcc_ready = false;
        (void)memset(st->mcc[st->leg], 0, sizeof(st->mcc[st->leg]));
        double dv1[3];
        gnc_guid_transfer_dv1(leg, in->x, dv1);
        start_burn(st, dv1);
        break;
    }
    case GNC_MODE_GLIDESLOPE:
        st->t0_s = in->t_s;
        st->counters.legs_started++;
        st->counters.legs_late += (in->t_s > cfg->plan->leg_epoch_s + LATE_START_S) ? 1U : 0U;
        break;
    case GNC_MODE_SAFE:
        st->cam_holding = false;
        if (in->safe_action == GNC_SAFE_CAM) {
            start_burn(st, in->cam_dv_mps);
        } else if (in->safe_action == GNC_SAFE_RETREAT) {
            const double v_aim[3] = {-cfg->retreat_speed_mps, 0.0, 0.0};
            double dv[3];
            gnc_v3_sub(v_aim, &in->x[3], dv);
            start_burn(st, dv);
        }
        break;
    case GNC_MODE_INIT:
    case GNC_MODE_FINAL:
    case GNC_MODE_BERTHED:
    case GNC_MODE_ATTITUDE:
    default:
        break;
    }
}

void gnc_guid_update(const gnc_guid_config_t *cfg, gnc_guid_state_t *st, const gnc_guid_input_t *in,
                     gnc_guid_output_t *out)
{
    GNC_ASSERT((cfg != NULL) && (st != NULL) && (in != NULL) && (out != NULL));
    GNC_ASSERT(gnc_guid_config_ok(cfg));
    (void)memset(out, 0, sizeof(*out));
    const bool needs_nav = (in->mode == GNC_MODE_HOLD) || (in->mode == GNC_MODE_TRANSFER) ||
                           (in->mode == GNC_MODE_GLIDESLOPE) || (in->mode == GNC_MODE_FINAL);
    const bool x_ok = in->nav_usable && gnc_v3_is_finite(in->x) && gnc_v3_is_finite(&in->x[3]) &&
                      gnc_v3_is_finite(in->sigma) && gnc_v3_is_finite(&in->sigma[3]);
    if (in->entered) {
        st->entry_pending = true;
        st->entry_from = st->mode_prev;
    }
    st->mode_prev = in->mode;
    if (needs_nav && !x_ok) {
        // The mode manager goes to SAFE on a persistent loss; meanwhile coast (no command). A burn
        // in progress is paused, not lost: it resumes when the estimate returns.
        st->counters.no_estimate_cycles++;
        out->hp_index = st->hp;
        return;
    }
    if (st->entry_pending) {
        st->entry_pending = false;
        on_entry(cfg, st, in, st->entry_from);
    }
    out->hp_index = st->hp;
    gnc_v3_copy(st->target, out->target_m);
    switch (in->mode) {
    case GNC_MODE_HOLD:
        hold_update(cfg, st, in, out);
        break;
    case GNC_MODE_TRANSFER:
        transfer_update(cfg, st, in, out);
        break;
    case GNC_MODE_GLIDESLOPE:
        gls_update(cfg, st, in, out);
        break;
    case GNC_MODE_FINAL: {
        double e[3];
        gnc_v3_sub(in->x, in->berth_l_m, e);
        out->arrival_error_m = gnc_v3_norm(e);
        out->berthed = (out->arrival_error_m <= cfg->berth_pos_tol_m) &&
                       (gnc_v3_norm(&in->x[3]) <= cfg->berth_vel_tol_mps);
        gnc_v3_copy(in->berth_l_m, out->target_m);
        break;
    }
    case GNC_MODE_SAFE:
        out->burn_active = burn_step(cfg, st, out->accel_mps2);
        if ((in->safe_action == GNC_SAFE_CAM) && !st->burning && x_ok) {
            if (!st->cam_holding && (gnc_v3_norm(in->x) >= in->cam_hold_range_m)) {
                st->cam_holding = true;  // a safe point: hold it (the HOLD law) until the ground acts
                gnc_v3_copy(in->x, st->target);
            }
            if (st->cam_holding && !out->burn_active) {
                hold_law(cfg, st, in, out->accel_mps2);
                gnc_v3_copy(st->target, out->target_m);
            }
        }
        out->cam_holding = st->cam_holding;
        break;
    case GNC_MODE_INIT:
    case GNC_MODE_BERTHED:
    case GNC_MODE_ATTITUDE:
    default:
        break;
    }
    out->hp_index = st->hp;
}
