// One GNC cycle of the rendezvous: nav, modes, guidance, SDRE, attitude (see gnc/mission.h).
#include "gnc/mission.h"

#include <math.h>
#include <string.h>

#include "gnc/alloc.h"
#include "gnc/gnc_assert.h"
#include "gnc/mat.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"
#include "vehicle_params.h"

// FINAL's last-metres attitude law from the mission's attitude tuning: the phase plane on, about the
// RELATIVE reference with a dead band per axis equal to the gate's attitude limit at the target
// filter's steady-state sigma (1 deg - 2.9 x 0.28 deg = 0.2 deg, gnc/berth.h); smaller dead bands
// (0.1, 0.12 deg) fired on the estimate's own per-cycle jumps (~0.04 deg) and raised the rate error
// (SIL, final_approach_mc runs 0-21). The PID's relative band is the same, its rate band half the
// gate's rate limit (0.05 - 2.9 x 0.011 = 0.019 deg/s).
static void final_attitude_config(gnc_mission_config_t *cfg)
{
    const double deg = 3.14159265358979323846 / 180.0;
    cfg->att_final = cfg->att;
    cfg->att_final.phase_plane = true;
    cfg->att_final.pp_deadband_rad[GNC_ATT_REF_RELATIVE] = 0.2 * deg;
    cfg->att_final.deadband_relative_rad = 0.2 * deg;
    cfg->att_final.deadband_relative_radps = 0.01 * deg;
    // The relative rate at contact is the judged one: keep the rate error within ~0.6 impulse bits
    // (0.011 deg/s about x, 0.010 about y, z) instead of the +-1.1 bits a wandering reference leaves.
    cfg->att_final.pp_outward_factor = 0.6;
    // The phase plane keeps the small errors of the last metres (its hand-over at 2 and 4 dead bands
    // would give the PID every estimate jump of ~0.3 deg, and the PID's continuous torque the rate):
    // the PID only for a slew-sized error (> 1.9 deg) or rate (> 0.2 deg/s).
    cfg->att_final.pp_enter_factor = 8.0;
    cfg->att_final.pp_exit_factor = 16.0;
    cfg->att_final.pp_enter_radps = 0.1 * deg;
    cfg->att_final.pp_exit_radps = 0.2 * deg;
}

void gnc_mission_config_default(gnc_mission_config_t *cfg)
{
    GNC_ASSERT(cfg != NULL);
    (void)memset(cfg, 0, sizeof(*cfg));
    cfg->nav = gnc_nav_config_default();
    // The filter propagates with the modelled impulse of the realised on-times (gnc_alloc_realised);
    // the HERACLES pulses are mostly short (10-40 ms) where eq 27's pulse-to-pulse noise reaches
    // 10 % and the eq 26 efficiency model is least certain: 20 % (1 sigma) keeps the velocity
    // covariance honest so the gates do not reject the truth (SIL: 5 % sent the filter to SAFE).
    cfg->nav.thrust_sigma_frac = 0.2;
    cfg->guid = gnc_guid_config_default();
    cfg->modes = gnc_modes_config_default();
    cfg->sdre = gnc_sdre_config_default();
    cfg->mass_kg = GNC_VEHICLE_MASS_KG;
    cfg->thrusters = (uint32_t)GNC_THRUSTERS_NONIDEAL;  // the attitude default below is sized for these
    cfg->force_max_n = 30.0;
    cfg->torque_max_nm = 30.0;
    const double tmax[3] = {cfg->torque_max_nm, cfg->torque_max_nm, cfg->torque_max_nm};
    gnc_attitude_default_config(&cfg->att, cfg->sdre.inertia_kgm2, tmax, cfg->guid.dt_s);
    // The minimum-impulse phase plane (attitude.h) flies the small errors of the modes below; the hold
    // law's arrival tolerance contains its own dead band (gnc_guid_arrival_tolerance), so the chaser the
    // quieter attitude loop no longer jostles still departs on time (docs/gnc.md §3).
    cfg->att.phase_plane = true;
    cfg->att_phase_plane_modes = (1U << (uint32_t)GNC_MODE_HOLD) | (1U << (uint32_t)GNC_MODE_TRANSFER) |
                                 (1U << (uint32_t)GNC_MODE_GLIDESLOPE);
    final_attitude_config(cfg);
    cfg->att_final_range_m = 2.0;
    cfg->tgt_att = gnc_target_att_config_default(cfg->guid.dt_s);
    cfg->cam = gnc_cam_config_default();
    // One source per fact: the CAM flies at the guidance's retreat speed (and twice it) with the
    // guidance's burn acceleration.
    cfg->cam.speed_mps[0] = cfg->guid.retreat_speed_mps;
    cfg->cam.speed_mps[1] = 2.0 * cfg->guid.retreat_speed_mps;
    cfg->cam.accel_max_mps2 = cfg->guid.accel_max_mps2;
    for (size_t k = 0U; k < GNC_HP_COUNT; k++) {
        // Far profile: the pointing attitude at the nominal hold point (the camera sees the target
        // there); a user replaces these Euler angles with their own profile.
        double q[4];
        if (!gnc_attitude_pointing(cfg->guid.hp_m[k], cfg->att.min_range_m, cfg->att.singular_eps, q)) {
            gnc_q_identity(q);
        }
        gnc_attitude_q_to_euler321(q, cfg->att_profile_euler_rad[k]);
        gnc_q_identity(cfg->att_relative_q[k]);
    }
    cfg->eph_max_age_s = 600.0;
    cfg->att_hold_s = 2.0;
    // Random loss of 10 % of every frame must not end the mission: the age exceeds 6 s after 13 misses in
    // a row of SNS_ATT or SNS_RATE (the E2E window rejects the frame after 3 lost ones), 8.5e-10 per
    // cycle, 4.6e-4 over 75 h at 2 Hz (docs/fdir.md section 1); the 2 s rule alone: 185 per mission.
    cfg->att_loss_s = 6.0;
    cfg->rate_max_radps = 0.3;
    cfg->quat_norm_tol = 1e-3;
    cfg->cone_min_range_m = 1.0;
    cfg->cone_max_range_m = 150.0;
    cfg->cone_margin_m = 0.1;
    cfg->berth = gnc_berth_config_default(cfg->guid.dt_s);
    // One source per fact: without a contact indication, the guidance's berthing tolerances.
    cfg->berth.berth_pos_tol_m = cfg->guid.berth_pos_tol_m;
    cfg->berth.berth_vel_tol_mps = cfg->guid.berth_vel_tol_mps;
}

// A persistence of `cycles` cycles at period `from_s`, as cycles at `to_s` (the same time, rounded,
// at least 2 cycles so one bad sample never decides alone).
static uint32_t same_time_cycles(uint32_t cycles, double from_s, double to_s)
{
    const double c = floor((((double)cycles * from_s) / to_s) + 0.5);
    return (c < 2.0) ? 2U : (uint32_t)c;
}

void gnc_mission_config_set_period(gnc_mission_config_t *cfg, double dt_s)
{
    GNC_ASSERT((cfg != NULL) && (dt_s > 0.0));
    const double from = cfg->guid.dt_s;
    cfg->guid.dt_s = dt_s;
    cfg->tgt_att.dt_s = dt_s;
    // The attitude tuning at the new period, from the same inertia and torque authority.
    const double tmax[3] = {cfg->att.torque_max_nm[0], cfg->att.torque_max_nm[1], cfg->att.torque_max_nm[2]};
    const bool phase_plane = cfg->att.phase_plane;
    gnc_attitude_default_config(&cfg->att, cfg->sdre.inertia_kgm2, tmax, dt_s);
    cfg->att.phase_plane = phase_plane;  // a choice of the mission, not a tuning of the period
    (void)gnc_attitude_set_thrusters(&cfg->att, cfg->thrusters);  // nor are the valves; false: checked by _ok
    final_attitude_config(cfg);
    cfg->modes.bad_input_cycles = same_time_cycles(cfg->modes.bad_input_cycles, from, dt_s);
    cfg->modes.cone_cycles = same_time_cycles(cfg->modes.cone_cycles, from, dt_s);
    cfg->tgt_att.max_coast_cycles = same_time_cycles(cfg->tgt_att.max_coast_cycles, from, dt_s);
    cfg->berth.dt_s = dt_s;
    cfg->berth.gate_dwell_cycles = same_time_cycles(cfg->berth.gate_dwell_cycles, from, dt_s);
    cfg->berth.berth_dwell_cycles = same_time_cycles(cfg->berth.berth_dwell_cycles, from, dt_s);
    cfg->sdre.hold_cycles_max = same_time_cycles(cfg->sdre.hold_cycles_max, from, dt_s);
}

bool gnc_mission_config_set_thrusters(gnc_mission_config_t *cfg, uint32_t model)
{
    GNC_ASSERT(cfg != NULL);
    if (!gnc_attitude_set_thrusters(&cfg->att, model) || !gnc_attitude_set_thrusters(&cfg->att_final, model)) {
        return false;
    }
    cfg->thrusters = model;
    return true;
}

static bool pos(double v)
{
    return (v > 0.0) && isfinite(v);
}

static bool attitude_tables_ok(const gnc_mission_config_t *cfg)
{
    bool ok = true;
    for (size_t k = 0U; k < GNC_HP_COUNT; k++) {
        double q[4];
        ok = ok && gnc_v3_is_finite(cfg->att_profile_euler_rad[k]) && gnc_q_unit(cfg->att_relative_q[k], 1e-9, q);
    }
    return ok;
}

bool gnc_mission_config_ok(const gnc_mission_config_t *cfg)
{
    return (cfg != NULL) && gnc_nav_config_ok(&cfg->nav) && gnc_cam_config_ok(&cfg->cam) && gnc_target_att_config_ok(&cfg->tgt_att) &&
           (fabs(cfg->tgt_att.dt_s - cfg->guid.dt_s) < 1e-12) && attitude_tables_ok(cfg) && gnc_guid_config_ok(&cfg->guid) &&
           gnc_modes_config_ok(&cfg->modes) && gnc_attitude_config_ok(&cfg->att) &&
           gnc_attitude_config_ok(&cfg->att_final) && (fabs(cfg->guid.dt_s - cfg->att_final.dt_s) < 1e-12) &&
           (cfg->att_final_range_m >= 0.0) && isfinite(cfg->att_final_range_m) && pos(cfg->mass_kg) &&
           pos(cfg->force_max_n) && pos(cfg->torque_max_nm) && pos(cfg->eph_max_age_s) && pos(cfg->att_hold_s) &&
           (cfg->att_loss_s >= cfg->att_hold_s) &&
           pos(cfg->rate_max_radps) && pos(cfg->quat_norm_tol) && (cfg->cone_min_range_m >= 0.0) &&
           isfinite(cfg->cone_max_range_m) && (cfg->cone_max_range_m > cfg->cone_min_range_m) &&
           isfinite(cfg->cone_margin_m) && (fabs(cfg->guid.dt_s - cfg->att.dt_s) < 1e-12) &&
           gnc_berth_config_ok(&cfg->berth) && (fabs(cfg->berth.dt_s - cfg->guid.dt_s) < 1e-12) &&
           (cfg->att_phase_plane_modes < (1U << (uint32_t)GNC_MODE_COUNT)) && gnc_alloc_thrusters_ok(cfg->thrusters);
}

gnc_mission_reset_result_t gnc_mission_reset(const gnc_mission_config_t *cfg, gnc_mission_state_t *st)
{
    if ((st == NULL) || !gnc_mission_config_ok(cfg)) {
        return GNC_MISSION_RESET_BAD_CONFIG;
    }
    // The SDRE keeps its solver (and KLU objects) across resets: release them before clearing.
    if (st->sdre.solver.magic != 0U) {
        gnc_riccati_release(&st->sdre.solver);
    }
    (void)memset(st, 0, sizeof(*st));
    gnc_nav_reset(&st->nav);
    gnc_modes_reset(&st->modes);
    gnc_guid_reset(&st->guid);
    gnc_attitude_reset(&st->att);
    gnc_target_att_reset(&st->tgt_att);
    gnc_berth_reset(&cfg->berth, &st->berth);
    gnc_attitude_reset(&st->att_final);
    st->att_ref = GNC_ATT_REF_POINTING;
    for (size_t k = 0U; k < GNC_HP_COUNT; k++) {
        gnc_attitude_euler321_to_q(cfg->att_profile_euler_rad[k], st->att_profile_q[k]);  // once, not per cycle
    }
    gnc_q_identity(st->q_c_l);
    // First solution at a nominal hand-over point (the SDRE's example NRHO geometry, at rest 10 m out
    // on the approach axis): FINAL then starts warm, and KLU's pivot sequence comes from a
    // representative operator (a refactor far from it could need the allocating full factor).
    gnc_sdre_inputs_t nominal;
    gnc_sdre_example_inputs(&nominal);
    gnc_v3_sub(cfg->guid.plan->node[cfg->guid.plan->node_count - 1U].rho_m, cfg->guid.berth_rho_m, nominal.rho_m);
    gnc_v3_set(nominal.rho_dot_mps, 0.0, 0.0, 0.0);
    gnc_q_identity(nominal.q_err);
    gnc_v3_set(nominal.omega_radps, 0.0, 0.0, 0.0);
    if (gnc_sdre_reset(&cfg->sdre, &st->sdre, &nominal) != GNC_SDRE_RESET_OK) {
        return GNC_MISSION_RESET_SDRE;
    }
    return GNC_MISSION_RESET_OK;
}

bool gnc_mission_set_start_mode(gnc_mission_state_t *st, uint8_t mode)
{
    GNC_ASSERT(st != NULL);
    if ((st->counters.cycles != 0U) || ((mode != (uint8_t)GNC_MODE_INIT) && (mode != (uint8_t)GNC_MODE_FINAL))) {
        return false;
    }
    return gnc_modes_set_start(&st->modes, (gnc_mode_t)mode);
}

gnc_mission_counters_t gnc_mission_counters(const gnc_mission_state_t *st)
{
    GNC_ASSERT(st != NULL);
    return st->counters;
}

// Plausible ephemeris: finite, target 1e5..1e9 m from the Moon, Earth 1e8..1e9 m, rates < 1e-2 rad/s.
static bool ephem_plausible(const gnc_ephem_t *e)
{
    const double r = gnc_v3_norm(e->r_target_moon_m);
    const double re = gnc_v3_norm(e->r_earth_moon_m);
    const double w = gnc_v3_norm(e->omega_li_radps);
    const double wd = gnc_v3_norm(e->omega_li_dot_radps2);
    return isfinite(r) && isfinite(re) && isfinite(w) && isfinite(wd) && (r > 1e5) && (r < 1e9) && (re > 1e8) &&
           (re < 1e9) && (w < 1e-2) && (wd < 1e-4);
}

// Step 1: attitude, gyro, ephemeris. Returns true if something present was rejected.
static bool validate_attitude(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, const gnc_mission_input_t *in)
{
    bool bad = false;
    if (in->att_valid && in->att_fresh) {
        double q[4];
        if (gnc_q_unit(in->q_c_l, cfg->quat_norm_tol, q)) {
            gnc_q_copy(q, st->q_c_l);
            st->t_att_s = in->t_s;
            st->have_att = true;
        } else {
            st->counters.att_rejects++;
            bad = true;
        }
    }
    if (in->rate_valid && in->rate_fresh) {
        const bool ok = gnc_v3_is_finite(in->w_c_i_radps) && (fabs(in->w_c_i_radps[0]) <= cfg->rate_max_radps) &&
                        (fabs(in->w_c_i_radps[1]) <= cfg->rate_max_radps) &&
                        (fabs(in->w_c_i_radps[2]) <= cfg->rate_max_radps);
        if (ok) {
            gnc_v3_copy(in->w_c_i_radps, st->w_c_i);
            st->t_rate_s = in->t_s;
            st->have_rate = true;
        } else {
            st->counters.rate_rejects++;
            bad = true;
        }
    }
    if (in->ephem_fresh) {
        if (ephem_plausible(&in->ephem)) {
            st->ephem = in->ephem;
            st->t_ephem_s = in->t_s;
            st->have_ephem = true;
        } else {
            st->counters.ephem_rejects++;
            bad = true;
        }
    }
    return bad;
}

static bool recent(bool have, double t_then, double t_now, double max_age)
{
    return have && (t_now - t_then <= max_age) && (t_now >= t_then);
}

// Step 3: the target attitude estimate from the docking camera's q_c/t when it arrives, else the
// WAC's (validated here, filtered by gnc/target_att.h). Without a valid estimate the target is taken to hold the LVLH attitude
// (its limit cycle is ~1 deg): q_t/l = identity, w_t/l = 0.
static void target_attitude(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, const gnc_mission_input_t *in,
                            gnc_target_att_output_t *est, bool *bad)
{
    gnc_target_att_input_t ti;
    (void)memset(&ti, 0, sizeof(ti));
    const bool dcam = in->dcam_att_valid && in->dcam_att_fresh;
    if (dcam || (in->tgt_att_valid && in->tgt_att_fresh)) {
        double q[4];
        ti.dcam = dcam;
        if (gnc_q_unit(dcam ? in->q_c_t_dcam : in->q_c_t, cfg->quat_norm_tol, q)) {
            double conj[4];
            gnc_q_conj(q, conj);
            gnc_q_mul(st->q_c_l, conj, ti.q_t_l_meas);  // q_t/l = q_c/l (x) q_c/t*
            ti.fresh = true;
        } else {
            st->counters.tgt_att_rejects++;
            *bad = true;
        }
    }
    gnc_target_att_update(&cfg->tgt_att, &st->tgt_att, &ti, est);
}

// The desired chaser attitude relative to the target of hold point k, as q_d/l, and the desired
// rate w.r.t. LVLH in chaser body axes (the target's rate).
static void relative_reference(const gnc_mission_config_t *cfg, const gnc_mission_state_t *st,
                               const gnc_target_att_output_t *est, size_t k, double q_d_l[4], double w_d_body[3])
{
    double q_l_t[4];
    double w_l[3];
    gnc_q_mul(est->q_t_l, cfg->att_relative_q[k], q_d_l);
    gnc_q_positive(q_d_l, q_d_l);
    gnc_q_conj(est->q_t_l, q_l_t);
    gnc_q_rotate(q_l_t, est->w_t_l, w_l);
    gnc_q_rotate(st->q_c_l, w_l, w_d_body);
}

// The berthing point (CoM offset with the ports together and the chaser axes along the target's),
// LVLH axes: berth_rho_m is given in target axes; it turns with the estimated target attitude.
static void berth_point(const gnc_mission_config_t *cfg, const gnc_target_att_output_t *est, double berth_l[3])
{
    double q_l_t[4];
    gnc_q_conj(est->q_t_l, q_l_t);
    gnc_q_rotate(q_l_t, cfg->guid.berth_rho_m, berth_l);
}

// Step 7 helper: limits each axis to `lim`, scaling the vector (direction kept). True if limited.
static bool limit_vec(double v[3], double lim)
{
    const double m = fmax(fabs(v[0]), fmax(fabs(v[1]), fabs(v[2])));
    if (m > lim) {
        gnc_v3_scale(v, lim / m, v);
        return true;
    }
    return false;
}

// The berthing sequence of this cycle (gnc/berth.h) from the estimate relative to the berthing
// point and the attitude and rate tracking errors of the SDRE inputs; returns its output.
static void berth_step(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, const gnc_nav_output_t *nav,
                       const gnc_target_att_output_t *est, const double berth_l[3], const gnc_sdre_inputs_t *si,
                       const gnc_mission_input_t *in, gnc_berth_output_t *bo)
{
    gnc_berth_input_t bi;
    (void)memset(&bi, 0, sizeof(bi));
    double rel_l[3];
    gnc_v3_sub(nav->x, berth_l, rel_l);
    gnc_q_rotate(est->q_t_l, rel_l, bi.rel_t_m);          // LVLH -> target axes
    gnc_q_rotate(est->q_t_l, &nav->x[3], bi.rel_dot_t_mps);
    bi.att_err_rad = gnc_q_angle(si->q_err);
    bi.rate_err_radps = gnc_v3_norm(si->omega_radps);
    bi.tgt_sigma_rad = est->sigma_rad;
    bi.tgt_sigma_radps = est->sigma_radps;
    bi.tgt_valid = est->valid;
    bi.contact_valid = in->contact_fresh;
    bi.contact = in->contact;
    gnc_berth_update(&cfg->berth, &st->berth, &bi, bo);
    st->berthed = bo->berthed;
}

// FINAL's last metres: the torque from the attitude module about the estimated target (RELATIVE,
// q_d/t of HP4), replacing the SDRE's.
static void final_attitude(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, const gnc_nav_output_t *nav,
                           const gnc_target_att_output_t *est, const double w_l_i[3], gnc_mission_output_t *out)
{
    gnc_attitude_input_t ai;
    gnc_attitude_output_t ao;
    (void)memset(&ai, 0, sizeof(ai));
    ai.ref = GNC_ATT_REF_RELATIVE;
    gnc_q_copy(cfg->att_relative_q[GNC_HP_COUNT - 1U], ai.q_ref);
    gnc_q_copy(est->q_t_l, ai.q_t_l);
    gnc_v3_copy(est->w_t_l, ai.w_t_l);
    gnc_v3_copy(nav->x, ai.rho_m);
    gnc_v3_copy(&nav->x[3], ai.rho_dot_mps);
    gnc_q_copy(st->q_c_l, ai.q_c_l);
    gnc_v3_copy(st->w_c_i, ai.w_c_i);
    gnc_v3_copy(w_l_i, ai.w_l_i);
    ai.rho_valid = true;
    ai.rho_dot_valid = true;
    ai.att_valid = true;
    ai.rate_valid = true;
    gnc_attitude_update(&cfg->att_final, &st->att_final, &ai, &ao);
    gnc_v3_copy(ao.torque_nm, out->torque_body_nm);
    gnc_q_copy(ao.q_e, out->q_e);
}

// The closing (gnc/berth.h): the velocity toward the point close_lead_m past the berthing point on
// the docking axis at the commanded speed (0: hold), reached with a 2 s time constant and left alone
// within 0.3 mm/s (no pulses against the attitude while coasting in), replacing the SDRE's translation.
static void closing_accel(const gnc_mission_config_t *cfg, const gnc_nav_output_t *nav,
                          const gnc_target_att_output_t *est, const double berth_l[3], double speed_mps,
                          double accel_lvlh[3])
{
    double q_l_t[4];
    double axis_l[3];
    const double x_t[3] = {1.0, 0.0, 0.0};
    gnc_q_conj(est->q_t_l, q_l_t);
    gnc_q_rotate(q_l_t, x_t, axis_l);
    double aim[3];
    double to[3];
    gnc_v3_scale(axis_l, cfg->berth.close_lead_m, aim);
    gnc_v3_add(berth_l, aim, aim);
    gnc_v3_sub(aim, nav->x, to);
    const double d = gnc_v3_norm(to);
    double v_ref[3] = {0.0, 0.0, 0.0};
    if (d > 1e-6) {
        gnc_v3_scale(to, speed_mps / d, v_ref);
    }
    double dv[3];
    gnc_v3_sub(v_ref, &nav->x[3], dv);
    gnc_v3_set(accel_lvlh, 0.0, 0.0, 0.0);
    if (gnc_v3_norm(dv) > 3e-4) {
        gnc_v3_scale(dv, 0.5, accel_lvlh);
        (void)limit_vec(accel_lvlh, cfg->guid.accel_max_mps2);
    }
}

static void run_sdre(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, const gnc_nav_output_t *nav,
                     bool eph_ok, const gnc_target_att_output_t *est, const double berth_l[3], const double w_c_l[3],
                     const double w_l_i[3], const gnc_mission_input_t *in, gnc_mission_output_t *out)
{
    gnc_sdre_inputs_t si;
    (void)memset(&si, 0, sizeof(si));
    // Berthing attitude: q_d/l = q_t/l (x) q_d/t(HP4); error q_e = q_d/l* (x) q_c/l, rate error
    // w_c/l - w_d/l in body axes (the chaser turns with the target's limit cycle).
    double q_d_l[4];
    double w_d[3];
    double q_d_conj[4];
    relative_reference(cfg, st, est, GNC_HP_COUNT - 1U, q_d_l, w_d);
    gnc_q_conj(q_d_l, q_d_conj);
    gnc_q_mul(q_d_conj, st->q_c_l, si.q_err);
    gnc_q_positive(si.q_err, si.q_err);
    gnc_v3_sub(w_c_l, w_d, si.omega_radps);
    gnc_berth_output_t bo;
    berth_step(cfg, st, nav, est, berth_l, &si, in, &bo);
    out->berth_phase = (uint8_t)bo.phase;

    // The regulation point: the berthing point moved standoff_m out along the docking axis
    // p = -x_t, moving in at ref_speed_mps while closing (the SDRE regulates the velocity to it).
    const double ref_t[3] = {cfg->guid.berth_rho_m[0] - bo.standoff_m, cfg->guid.berth_rho_m[1],
                             cfg->guid.berth_rho_m[2]};
    const double vref_t[3] = {bo.ref_speed_mps, 0.0, 0.0};
    double q_l_t[4];
    double ref_l[3];
    double vref_l[3];
    gnc_q_conj(est->q_t_l, q_l_t);
    gnc_q_rotate(q_l_t, ref_t, ref_l);
    gnc_q_rotate(q_l_t, vref_t, vref_l);
    gnc_v3_sub(nav->x, ref_l, si.rho_m);
    gnc_v3_sub(&nav->x[3], vref_l, si.rho_dot_mps);
    gnc_q_copy(est->q_t_l, si.q_tl);
    if (eph_ok) {  // without it the inputs are degenerate: the SDRE reports INVALID_INPUT and faults
        gnc_v3_copy(st->ephem.omega_li_radps, si.omega_li_radps);
        gnc_v3_copy(st->ephem.omega_li_dot_radps2, si.omega_li_dot_radps2);
        gnc_v3_copy(st->ephem.r_target_moon_m, si.r_target_moon_m);
        gnc_v3_copy(st->ephem.r_earth_moon_m, si.r_earth_moon_m);
    }
    gnc_sdre_update(&cfg->sdre, &st->sdre, &si, &st->sdre_out);
    st->sdre_fault = st->sdre_out.fault;
    out->solver = (uint8_t)st->sdre_out.solver_status;
    out->sdre_iter = st->sdre_out.iterations;
    gnc_v3_copy(st->sdre_out.u, out->accel_lvlh_mps2);
    gnc_v3_copy(&st->sdre_out.u[3], out->torque_body_nm);
    gnc_q_copy(si.q_err, out->q_e);
    if (bo.phase == GNC_BERTH_CLOSING) {
        closing_accel(cfg, nav, est, berth_l, bo.ref_speed_mps, out->accel_lvlh_mps2);
    }
    if (est->valid && (gnc_v3_norm(si.rho_m) <= cfg->att_final_range_m)) {
        final_attitude(cfg, st, nav, est, w_l_i, out);
    } else {
        gnc_attitude_reset(&st->att_final);  // enters clean (PID integral, hand-over state)
    }
    if (bo.stop) {  // contact: nothing more toward the target, no torque against the mechanism
        gnc_v3_set(out->accel_lvlh_mps2, 0.0, 0.0, 0.0);
        gnc_v3_set(out->torque_body_nm, 0.0, 0.0, 0.0);
    }
}

// The [B21] §6.2 reference of the PID for this cycle: scheduled on the estimated range, tables
// indexed by the current (or destination) hold point.
static void attitude_reference(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, const gnc_nav_output_t *nav,
                               const gnc_target_att_output_t *est, gnc_attitude_input_t *ai)
{
    const bool nav_ok = (nav->status == GNC_NAV_UPDATED) || (nav->status == GNC_NAV_PREDICT);
    const double range = nav_ok ? gnc_v3_norm(nav->x) : NAN;
    st->att_ref = gnc_attitude_select_ref(&cfg->att, st->att_ref, range, est->valid);
    const size_t k = (st->guid_prev.hp_index < GNC_HP_COUNT) ? (size_t)st->guid_prev.hp_index : (GNC_HP_COUNT - 1U);
    ai->ref = st->att_ref;
    if (st->att_ref == GNC_ATT_REF_PROFILE) {
        gnc_q_copy(st->att_profile_q[k], ai->q_ref);
    } else {
        gnc_q_copy(cfg->att_relative_q[k], ai->q_ref);
    }
    gnc_q_copy(est->q_t_l, ai->q_t_l);
    gnc_v3_copy(est->w_t_l, ai->w_t_l);
}

static void run_attitude(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, gnc_mode_t mode,
                         const gnc_nav_output_t *nav, bool att_ok, const double w_l_i[3],
                         const gnc_target_att_output_t *est, gnc_mission_output_t *out)
{
    gnc_attitude_input_t ai;
    gnc_attitude_output_t ao;
    (void)memset(&ai, 0, sizeof(ai));
    attitude_reference(cfg, st, nav, est, &ai);
    gnc_v3_copy(nav->x, ai.rho_m);
    gnc_v3_copy(&nav->x[3], ai.rho_dot_mps);
    gnc_q_copy(st->q_c_l, ai.q_c_l);
    gnc_v3_copy(st->w_c_i, ai.w_c_i);
    gnc_v3_copy(w_l_i, ai.w_l_i);
    ai.rho_valid = (nav->status == GNC_NAV_UPDATED) || (nav->status == GNC_NAV_PREDICT);
    ai.rho_dot_valid = ai.rho_valid;
    ai.att_valid = att_ok;
    ai.rate_valid = att_ok;
    ai.pid_only = (cfg->att_phase_plane_modes & (1U << (uint32_t)mode)) == 0U;
    gnc_attitude_update(&cfg->att, &st->att, &ai, &ao);
    gnc_v3_copy(ao.torque_nm, out->torque_body_nm);
    gnc_q_copy(ao.q_e, out->q_e);
}

// The CAM from this cycle's estimate (fused or propagated) and its covariance (gnc/cam.h).
static void plan_cam(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, const gnc_nav_output_t *nav, bool eph_ok)
{
    gnc_cam_input_t ci;
    (void)memset(&ci, 0, sizeof(ci));
    (void)memcpy(ci.x, nav->x, sizeof(ci.x));
    (void)memcpy(ci.p_diag, nav->p_diag, sizeof(ci.p_diag));
    (void)gnc_nav_elerm_matrix(&cfg->nav, eph_ok ? &st->ephem : NULL, ci.a);  // double integrator without one
    ci.keepout_m = cfg->modes.keepout_m;
    gnc_cam_plan(&cfg->cam, &ci, &st->cam);
    st->counters.cam_planned++;
    st->counters.cam_unproven += st->cam.proven ? 0U : 1U;
}

static void fill_modes_input(const gnc_mission_state_t *st, const gnc_mission_input_t *in, const gnc_nav_output_t *nav,
                             bool nav_ok, bool att_ok, bool bad, bool cone_bad, gnc_modes_input_t *mi)
{
    (void)memset(mi, 0, sizeof(*mi));
    const gnc_guid_output_t *g = &st->guid_prev;
    mi->t_s = in->t_s;
    mi->command = in->command;
    mi->command_seq = in->command_seq;
    mi->command_fresh = in->command_fresh;
    mi->nav_usable = nav_ok;
    mi->have_estimate = nav->status != GNC_NAV_UNINIT;
    mi->att_usable = att_ok;
    mi->bad_input = bad;
    mi->cone_violated = cone_bad;
    mi->sdre_fault = st->sdre_fault;
    mi->at_hp_arrived = g->at_hp_arrived;
    mi->nav_ready = g->nav_ready;
    mi->off_hp_hold = g->off_hp_hold;
    mi->hp_index = g->hp_index;
    mi->departure_due = g->departure_due;
    mi->leg_complete = g->leg_complete;
    mi->plan_complete = g->plan_complete;
    // The mission's contact decision (gnc/berth.h; the estimate's is seen a cycle late), and in FINAL
    // the docking mechanism's contact indication of this very cycle.
    mi->berthed = st->berthed || ((st->mode_prev == (uint8_t)GNC_MODE_FINAL) && in->contact_fresh && in->contact);
    gnc_v3_copy(nav->x, mi->rho_m);
}

static void finish(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, bool att_ok, gnc_mission_output_t *out)
{
    // Body force from the LVLH command: F_C = m R_cl(q_c/l) a_L.
    double f[3];
    gnc_q_rotate(st->q_c_l, out->accel_lvlh_mps2, f);
    gnc_v3_scale(f, cfg->mass_kg, f);
    if (!att_ok) {
        gnc_v3_set(f, 0.0, 0.0, 0.0);
        gnc_v3_set(out->torque_body_nm, 0.0, 0.0, 0.0);
        out->thrust_inhibited = true;
        st->counters.thrust_inhibited++;
    }
    st->counters.force_limited += limit_vec(f, cfg->force_max_n) ? 1U : 0U;
    (void)limit_vec(out->torque_body_nm, cfg->torque_max_nm);
    if (!gnc_v3_is_finite(f) || !gnc_v3_is_finite(out->torque_body_nm)) {
        gnc_v3_set(f, 0.0, 0.0, 0.0);
        gnc_v3_set(out->torque_body_nm, 0.0, 0.0, 0.0);
        st->counters.nonfinite_outputs++;
    }
    gnc_v3_copy(f, out->force_body_n);
    // The limited force back in LVLH: what the next cycle's filter propagates with unless it is
    // given the realised force (gnc_mission_input_t.applied_force_body_n).
    double a_l[3];
    double q_conj[4];
    gnc_q_conj(st->q_c_l, q_conj);
    gnc_q_rotate(q_conj, f, a_l);
    gnc_v3_scale(a_l, 1.0 / cfg->mass_kg, st->accel_prev);
    gnc_v3_copy(st->accel_prev, out->accel_lvlh_mps2);
}

// Step 2 input: the acceleration the previous cycle really applied, LVLH. st->q_c_l is still the
// attitude finish() formed that cycle's body force with (call before validate_attitude).
static void applied_accel(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, const gnc_mission_input_t *in,
                          double a_l[3])
{
    if (!in->applied_force_valid) {
        gnc_v3_copy(st->accel_prev, a_l);
        return;
    }
    if (!gnc_v3_is_finite(in->applied_force_body_n)) {
        st->counters.applied_force_rejects++;
        gnc_v3_copy(st->accel_prev, a_l);
        return;
    }
    double q_conj[4];
    double f_l[3];
    gnc_q_conj(st->q_c_l, q_conj);
    gnc_q_rotate(q_conj, in->applied_force_body_n, f_l);
    gnc_v3_scale(f_l, 1.0 / cfg->mass_kg, a_l);
}

void gnc_mission_update(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, const gnc_mission_input_t *in,
                        gnc_mission_output_t *out)
{
    GNC_ASSERT((cfg != NULL) && (st != NULL) && (in != NULL) && (out != NULL));
    (void)memset(out, 0, sizeof(*out));
    gnc_q_identity(out->q_e);
    st->counters.cycles++;
    const double t = in->t_s;
    double accel_applied[3];
    applied_accel(cfg, st, in, accel_applied);
    bool bad = validate_attitude(cfg, st, in);
    const bool att_ok = recent(st->have_att, st->t_att_s, t, cfg->att_hold_s) &&
                        recent(st->have_rate, st->t_rate_s, t, cfg->att_hold_s);
    // SAFE only when they stay away beyond att_loss_s (runs of lost frames); before, the cycle coasts
    const bool att_live = recent(st->have_att, st->t_att_s, t, cfg->att_loss_s) &&
                          recent(st->have_rate, st->t_rate_s, t, cfg->att_loss_s);
    const bool eph_ok = recent(st->have_ephem, st->t_ephem_s, t, cfg->eph_max_age_s);
    st->counters.ephem_stale_cycles += eph_ok ? 0U : 1U;

    // 2. navigation
    gnc_nav_input_t ni;
    gnc_nav_output_t nav;
    ni.t_s = t;
    ni.meas = in->rel;
    gnc_v3_copy(accel_applied, ni.accel_applied_mps2);
    ni.ephem = eph_ok ? &st->ephem : NULL;
    ni.suite_change_allowed = (st->mode_prev == (uint8_t)GNC_MODE_HOLD) || (st->mode_prev == (uint8_t)GNC_MODE_FINAL);
    gnc_nav_update(&cfg->nav, &st->nav, &ni, &nav);
    bad = bad || nav.bad_input;
    const bool nav_ok = (nav.status == GNC_NAV_UPDATED) || (nav.status == GNC_NAV_PREDICT);

    // 3. cone (relative to the berthing point: the SDRE's regulation point and cone apex)
    gnc_target_att_output_t est;
    target_attitude(cfg, st, in, &est, &bad);
    out->tgt_att_status = (uint8_t)est.status;
    double berth_l[3];
    berth_point(cfg, &est, berth_l);
    bool cone_bad = false;
    const bool near = (st->mode_prev == (uint8_t)GNC_MODE_GLIDESLOPE) || (st->mode_prev == (uint8_t)GNC_MODE_FINAL);
    double rel[3];
    gnc_v3_sub(nav.x, berth_l, rel);
    const double r_apex = gnc_v3_norm(rel);
    if (near && nav_ok && (r_apex >= cfg->cone_min_range_m) && (r_apex <= cfg->cone_max_range_m)) {
        out->cone_l_m = gnc_guid_cone_l(rel, est.q_t_l, cos(cfg->sdre.cone_half_angle_rad));
        cone_bad = out->cone_l_m > cfg->cone_margin_m;
        st->counters.cone_violations += cone_bad ? 1U : 0U;
    }

    // 4. modes
    gnc_modes_input_t mi;
    gnc_modes_output_t mo;
    fill_modes_input(st, in, &nav, nav_ok, att_live, bad, cone_bad, &mi);
    gnc_modes_update(&cfg->modes, &st->modes, &mi, &mo);

    // 4b. the collision avoidance manoeuvre, planned once when SAFE takes the CAM action
    gnc_guid_input_t gi;
    (void)memset(&gi, 0, sizeof(gi));
    const bool cam_start = (mo.mode == GNC_MODE_SAFE) && (mo.safe_action == GNC_SAFE_CAM) && (mo.entered || mo.action_changed);
    if (cam_start) {
        plan_cam(cfg, st, &nav, eph_ok);
    }
    gnc_v3_copy(st->cam.dv_mps, gi.cam_dv_mps);
    gi.cam_hold_range_m = cfg->cam.hold_range_m;

    // 5. guidance (every mode: it tracks entries and the hold-point sequence)
    gi.t_s = t;
    gi.mode = mo.mode;
    gi.entered = mo.entered || mo.action_changed;
    gi.hold_kind = mo.hold_kind;
    gi.safe_action = mo.safe_action;
    (void)memcpy(gi.x, nav.x, sizeof(gi.x));
    for (size_t i = 0U; i < 6U; i++) {
        gi.sigma[i] = sqrt(fmax(nav.p_diag[i], 0.0));
    }
    gi.nav_usable = nav_ok;
    gnc_v3_copy(berth_l, gi.berth_l_m);
    if (mo.mode == GNC_MODE_TRANSFER) {  // the mid-course corrections' model (gnc/guidance.h)
        gi.elerm_valid = eph_ok && gnc_nav_elerm_matrix(&cfg->nav, &st->ephem, gi.elerm_a);
    }
    gnc_guid_update(&cfg->guid, &st->guid, &gi, &st->guid_prev);
    gnc_v3_copy(st->guid_prev.accel_mps2, out->accel_lvlh_mps2);
    st->sdre_fault = (mo.mode == GNC_MODE_FINAL) ? st->sdre_fault : false;

    // 5-6. FINAL by the SDRE, the other thrusting modes with the attitude PID
    double w_l_i[3] = {0.0, 0.0, 0.0};
    if (eph_ok) {
        gnc_v3_copy(st->ephem.omega_li_radps, w_l_i);
    }
    double w_l_c[3];
    double w_c_l[3];
    gnc_q_rotate(st->q_c_l, w_l_i, w_l_c);
    gnc_v3_sub(st->w_c_i, w_l_c, w_c_l);
    const bool retreat = (mo.mode == GNC_MODE_SAFE) && (mo.safe_action != GNC_SAFE_STOP);
    st->berthed = false;  // declared only in FINAL, with this cycle's SDRE inputs (gnc/berth.h)
    if ((mo.mode == GNC_MODE_FINAL) && mo.entered) {
        gnc_berth_reset(&cfg->berth, &st->berth);  // every FINAL starts at the gate
    }
    if ((mo.mode == GNC_MODE_FINAL) && nav_ok && att_ok) {
        run_sdre(cfg, st, &nav, eph_ok, &est, berth_l, w_c_l, w_l_i, in, out);
        out->att_ref = (uint8_t)GNC_ATT_REF_RELATIVE;
    } else if ((mo.mode == GNC_MODE_HOLD) || (mo.mode == GNC_MODE_TRANSFER) || (mo.mode == GNC_MODE_GLIDESLOPE) ||
               retreat) {
        run_attitude(cfg, st, mo.mode, &nav, att_ok, w_l_i, &est, out);
        out->att_ref = (uint8_t)st->att_ref;
    } else {
        gnc_v3_set(out->accel_lvlh_mps2, 0.0, 0.0, 0.0);  // INIT, SAFE stop, BERTHED, FINAL without inputs
    }
    finish(cfg, st, att_ok, out);

    st->mode_prev = (uint8_t)mo.mode;
    out->mode = (uint8_t)mo.mode;
    out->reason = (uint8_t)mo.reason;
    out->hp_index = st->guid_prev.hp_index;
    (void)memcpy(out->nav_x, nav.x, sizeof(out->nav_x));
    (void)memcpy(out->nav_p_diag, nav.p_diag, sizeof(out->nav_p_diag));
    out->nav_status = (uint8_t)nav.status;
    out->bad_input = bad || mo.command_rejected;
}
