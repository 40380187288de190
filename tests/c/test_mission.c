// Closed-loop tests of one GNC cycle (gnc/mission.h) in the ground simulator's ELERM: the end of the
// glideslope, the SDRE final approach to berthing, and every fault path, with no heap after reset.
#include <math.h>
#include <string.h>
#include <stdio.h>

#include "check.h"
#include "check_digest.h"
#include "data/mission_harness.h"
#include "gnc/arena.h"
#include "gnc/mission.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"

void suite_mission(void);
arena_t *test_shared_arena(void);  // test_arena.c

#define DT 0.5

static gnc_mission_config_t cfg;
static gnc_mission_state_t st;
static gnc_gls_plan_t short_plan;

/// Truth of the test world: relative state (ELERM), chaser attitude w.r.t. LVLH, its rate.
typedef struct {
    double t;
    double x[6];
    double q[4];
    double w[3];
    mh_rng_t rng;
    unsigned k;
    bool noise;
} sim_t;

// The last two nodes of the mission plan, flown from node `first`: a short leg ending at the hand-over.
static void configure(uint32_t first)
{
    gnc_mission_config_default(&cfg);
    const gnc_gls_plan_t *p = &gnc_gls_hp3_hp4;
    short_plan = *p;
    short_plan.node_count = p->node_count - first;
    for (uint32_t k = 0U; k < short_plan.node_count; k++) {
        short_plan.node[k] = p->node[first + k];
        short_plan.node[k].t_s -= p->node[first].t_s;
        if ((k + 1U) < short_plan.node_count) {
            short_plan.arc[k] = p->arc[first + k];
        }
    }
    short_plan.leg_epoch_s = p->leg_epoch_s + p->node[first].t_s;
    short_plan.duration_s = p->duration_s - p->node[first].t_s;
    cfg.guid.plan = &short_plan;
    gnc_v3_copy(short_plan.node[0].rho_m, cfg.guid.hp_m[3]);
    cfg.guid.hp_depart_s[3] = short_plan.leg_epoch_s;
}

static void sim_start(sim_t *s, const double rho[3], double t)
{
    (void)memset(s, 0, sizeof(*s));
    s->t = t;
    gnc_v3_copy(rho, s->x);
    gnc_q_identity(s->q);  // body x along LVLH x: the camera looks at the target from -V-bar
    s->rng.s = 0x9E3779B97F4A7C15ULL;
    s->noise = true;
}

static void sim_measure(sim_t *s, gnc_mission_input_t *in)
{
    (void)memset(in, 0, sizeof(*in));
    in->t_s = s->t;
    const double r = gnc_v3_norm(s->x);
    const double sp = 0.005 + 0.02 * r;
    const double sv = 1e-4 + 0.01 * 1.7320508075688772 * sp;
    for (size_t i = 0U; i < 3U; i++) {
        in->rel.rho_m[i] = s->x[i] + (s->noise ? sp * mh_normal(&s->rng) : 0.0);
        in->rel.rho_dot_mps[i] = s->x[3U + i] + (s->noise ? sv * mh_normal(&s->rng) : 0.0);
    }
    in->rel.suite = (uint8_t)GNC_SUITE_WAC;
    in->rel.pos_valid = in->rel.pos_fresh = in->rel.vel_valid = in->rel.vel_fresh = true;
    gnc_q_copy(s->q, in->q_c_l);
    gnc_ephem_t e;
    mh_ephem(s->t, &e);
    double wl[3];
    gnc_q_rotate(s->q, e.omega_li_radps, wl);
    gnc_v3_add(s->w, wl, in->w_c_i_radps);  // gyro: w_c/i = w_c/l + R_cl w_l/i
    in->att_valid = in->att_fresh = in->rate_valid = in->rate_fresh = true;
    gnc_q_copy(s->q, in->q_c_t);  // the target holds the LVLH attitude: q_c/t = q_c/l
    in->tgt_att_valid = in->tgt_att_fresh = true;
    in->ephem = e;
    in->ephem_fresh = (s->k % 20U) == 0U;  // uplinked every 10 s
}

// Applies one cycle's command over the period (ideal thrusters) and advances the truth.
static void sim_advance(sim_t *s, const gnc_mission_output_t *out)
{
    double qc[4];
    double a[3];
    gnc_q_conj(s->q, qc);
    gnc_q_rotate(qc, out->force_body_n, a);  // body -> LVLH
    gnc_v3_scale(a, 1.0 / cfg.mass_kg, a);
    mh_step(s->t, DT, a, s->x);
    const double *j = cfg.sdre.inertia_kgm2;
    for (unsigned k = 0U; k < 10U; k++) {  // Euler's equations and the kinematics, 0.05 s steps
        const double h = DT / 10.0;
        const double jw[3] = {j[0] * s->w[0], j[1] * s->w[1], j[2] * s->w[2]};
        double wxjw[3];
        gnc_v3_cross(s->w, jw, wxjw);
        double qd[4];
        gnc_q_derivative(s->q, s->w, qd);
        for (size_t i = 0U; i < 3U; i++) {
            s->w[i] += h * (out->torque_body_nm[i] - wxjw[i]) / j[i];
        }
        for (size_t i = 0U; i < 4U; i++) {
            s->q[i] += h * qd[i];
        }
        (void)gnc_q_normalize(s->q, s->q);
    }
    s->t += DT;
    s->k++;
}

static bool out_finite(const gnc_mission_output_t *o)
{
    return gnc_v3_is_finite(o->force_body_n) && gnc_v3_is_finite(o->torque_body_nm) && gnc_v3_is_finite(o->nav_x) &&
           gnc_v3_is_finite(&o->nav_x[3]) && gnc_v3_is_finite(o->nav_p_diag) && gnc_v3_is_finite(&o->nav_p_diag[3]);
}

static void reset_ok(gnc_mission_state_t *s)
{
    (void)test_shared_arena();
    CHECK(gnc_mission_reset(&cfg, s) == GNC_MISSION_RESET_OK);
}

// HOLD at the (shortened) HP3, automatic departure, glideslope to the hand-over, SDRE to berthing.
static void test_glideslope_final_berthing(void)
{
    configure(9U);
    reset_ok(&st);
    const uint64_t requests_after_reset = gnc_arena_stats(gnc_arena_installed()).requests;
    sim_t s;
    sim_start(&s, cfg.guid.hp_m[3], short_plan.leg_epoch_s - 700.0);
    gnc_mission_input_t in;
    gnc_mission_output_t out;
    bool finite = true;
    bool seen[8] = {false};
    double t_final = -1.0;
    unsigned final_cycles = 0U;
    uint32_t iter_max = 0U;
    double min_cone = INFINITY;
    for (unsigned k = 0U; k < 12000U; k++) {
        sim_measure(&s, &in);
        gnc_mission_update(&cfg, &st, &in, &out);
        finite = finite && out_finite(&out);
        seen[out.mode & 7U] = true;
        if (out.mode == (uint8_t)GNC_MODE_FINAL) {
            t_final = (t_final < 0.0) ? s.t : t_final;
            final_cycles++;
            iter_max = (out.sdre_iter > iter_max) ? out.sdre_iter : iter_max;
            CHECK(out.solver == (uint8_t)GNC_RICCATI_CONVERGED);
        }
        if (out.cone_l_m != 0.0) {
            min_cone = fmin(min_cone, -out.cone_l_m);
        }
        if (out.mode == (uint8_t)GNC_MODE_BERTHED || out.mode == (uint8_t)GNC_MODE_SAFE) {
            break;
        }
        sim_advance(&s, &out);
    }
    CHECK(finite);
    CHECK(seen[GNC_MODE_HOLD] && seen[GNC_MODE_GLIDESLOPE] && seen[GNC_MODE_FINAL]);
    CHECK(out.mode == (uint8_t)GNC_MODE_BERTHED && out.reason == (uint8_t)GNC_REASON_NONE);
    double e[3];
    gnc_v3_sub(s.x, cfg.guid.berth_rho_m, e);
    CHECK(gnc_v3_norm(e) < 0.2 && gnc_v3_norm(&s.x[3]) < 0.03);  // truth at the berthing point
    CHECK(gnc_q_angle(s.q) < 3.0 * 3.14159265358979323846 / 180.0);  // ports aligned within 3 deg
    CHECK(min_cone > 0.0);  // inside the cone throughout
    const gnc_mission_counters_t c = gnc_mission_counters(&st);
    CHECK(c.nonfinite_outputs == 0U && c.cone_violations == 0U && c.thrust_inhibited == 0U);
    // Zero allocations after reset over the whole run (the SDRE's KLU included).
    CHECK(gnc_arena_stats(gnc_arena_installed()).requests == requests_after_reset);
    CHECK(final_cycles > 0U && iter_max <= 40U);
    const gnc_riccati_counters_t rc = gnc_riccati_counters(&st.sdre.solver);
    CHECK(rc.not_converged == 0U && rc.singular == 0U);
    printf("mission: berthed %.1f s after FINAL entry (%u SDRE cycles, <= %u Newton steps), truth error %.3f m, "
           "%.4f m/s, %u KLU full factors (all at reset)\n",
           s.t - t_final, final_cycles, (unsigned)iter_max, gnc_v3_norm(e), gnc_v3_norm(&s.x[3]), (unsigned)rc.full_factors);
    CHECK_DIGEST("mission_berthing_truth", s.x, 6U);
}

// Bad inputs never reach the thrusters: a run fed corrupted measurements commands exactly what a
// run with those measurements missing commands (run A, recorded, then run B on the same world),
// until the persistent rule sends it to SAFE.
#define AB_CYCLES 400U
static double ab_force[AB_CYCLES][6];
static uint8_t ab_mode[AB_CYCLES];

// Cycle k of the A/B world: B's inputs corrupted where A's are simply missing.
static void ab_inputs(sim_t *s, unsigned k, bool corrupt, gnc_mission_input_t *in)
{
    sim_measure(s, in);
    const unsigned kind = k % 10U;
    if ((k <= 40U) || (kind < 7U)) {
        return;
    }
    if (!corrupt) {
        in->rel.pos_fresh = in->rel.vel_fresh = false;
        in->att_fresh = false;
    } else if (kind == 7U) {
        in->rel.rho_m[1] = NAN;
        in->q_c_l[0] = INFINITY;
    } else if (kind == 8U) {
        in->rel.rho_m[0] = -1.0e6;  // beyond the WAC range gate
        in->rel.rho_dot_mps[2] = NAN;
        in->q_c_l[1] += 0.3;        // not a unit quaternion
    } else {
        in->rel.rho_m[2] += 40.0;   // outlier: fails the innovation gate
        in->rel.vel_fresh = false;
        in->q_c_l[2] = NAN;
    }
}

static void test_bad_inputs_never_reach_thrusters(void)
{
    configure(9U);
    gnc_mission_input_t in;
    gnc_mission_output_t out;
    bool same = true;
    unsigned corrupted = 0U;
    for (unsigned run = 0U; run < 2U; run++) {
        reset_ok(&st);
        sim_t s;
        sim_start(&s, cfg.guid.hp_m[3], short_plan.leg_epoch_s - 200.0);
        s.x[0] += 1.0;  // off the hold point: station keeping thrusts
        for (unsigned k = 0U; k < AB_CYCLES; k++) {
            ab_inputs(&s, k, run == 1U, &in);
            gnc_mission_update(&cfg, &st, &in, &out);
            if (run == 0U) {
                gnc_v3_copy(out.force_body_n, ab_force[k]);
                gnc_v3_copy(out.torque_body_nm, &ab_force[k][3]);
                ab_mode[k] = out.mode;
            } else {
                corrupted += in.rel.pos_fresh && !out_finite(&out) ? 1000U : 0U;
                corrupted += ((k > 40U) && ((k % 10U) >= 7U)) ? 1U : 0U;
                same = same && (memcmp(out.force_body_n, ab_force[k], 3U * sizeof(double)) == 0) &&
                       (memcmp(out.torque_body_nm, &ab_force[k][3], 3U * sizeof(double)) == 0) &&
                       (out.mode == ab_mode[k]);
            }
            sim_advance(&s, &out);
        }
        if (run == 0U) {
            continue;
        }
        CHECK(corrupted > 100U && corrupted < 1000U && same);
        const gnc_nav_counters_t nb = gnc_nav_counters(&st.nav);
        CHECK(nb.rejects[GNC_NAV_REJ_NONFINITE] > 0U && nb.rejects[GNC_NAV_REJ_RANGE] > 0U &&
              nb.rejects[GNC_NAV_REJ_INNOVATION] > 0U);
        CHECK(gnc_mission_counters(&st).att_rejects == corrupted);
        CHECK(out.mode == (uint8_t)GNC_MODE_HOLD);  // intermittent: counted, never SAFE
        // Persistent: corrupted every cycle -> SAFE (BAD_INPUT) after 6 cycles.
        for (unsigned k = 0U; k < 8U; k++) {
            sim_measure(&s, &in);
            in.rel.rho_m[0] = NAN;
            gnc_mission_update(&cfg, &st, &in, &out);
            sim_advance(&s, &out);
        }
        CHECK(out.mode == (uint8_t)GNC_MODE_SAFE && out.reason == (uint8_t)GNC_REASON_BAD_INPUT);
        CHECK(gnc_v3_norm(out.force_body_n) == 0.0 || out.accel_lvlh_mps2[0] < 0.0);  // stop, or retreat
        CHECK(gnc_mission_counters(&st).nonfinite_outputs == 0U);
    }
}

static void run_cycles(sim_t *s, gnc_mission_state_t *m, unsigned n, gnc_mission_output_t *out)
{
    gnc_mission_input_t in;
    for (unsigned k = 0U; k < n; k++) {
        sim_measure(s, &in);
        gnc_mission_update(&cfg, m, &in, out);
        sim_advance(s, out);
    }
}

// The realised force of cycle k is an input of cycle k+1 (gnc_mission_input_t.applied_force_body_n):
// giving the commanded force back reproduces the commanded-force fallback bit for bit; a different
// realised force moves the next estimate in its direction; a non-finite one is not used (counted).
#define AF_CYCLES 24U
#define AF_CHANGED 16U
static double af_nav[AF_CYCLES][6];

// variant 0: no applied force; 1: the commanded force given back every cycle; 2: +1 N along body x
// at cycle AF_CHANGED; 3: a non-finite applied force at cycle AF_CHANGED.
static void af_run(unsigned variant, gnc_mission_output_t *out)
{
    reset_ok(&st);
    sim_t s;
    sim_start(&s, cfg.guid.hp_m[3], short_plan.leg_epoch_s - 200.0);
    s.x[0] += 1.0;  // off the hold point: station keeping thrusts
    s.noise = false;
    gnc_mission_input_t in;
    double prev_force[3] = {0.0, 0.0, 0.0};
    for (unsigned k = 0U; k < AF_CYCLES; k++) {
        sim_measure(&s, &in);
        const bool here = (k == AF_CHANGED);
        if ((variant == 1U) && (k > 0U)) {
            gnc_v3_copy(prev_force, in.applied_force_body_n);
            in.applied_force_valid = true;
        } else if ((variant == 2U) && here) {
            gnc_v3_copy(prev_force, in.applied_force_body_n);
            in.applied_force_body_n[0] += 1.0;
            in.applied_force_valid = true;
        } else if ((variant == 3U) && here) {
            gnc_v3_set(in.applied_force_body_n, NAN, 0.0, 0.0);
            in.applied_force_valid = true;
        }
        gnc_mission_update(&cfg, &st, &in, out);
        if ((variant == 0U) || (k < AF_CHANGED) || (variant == 1U)) {
            CHECK((variant == 0U) || (memcmp(out->nav_x, af_nav[k], sizeof af_nav[k]) == 0));
        }
        if (variant == 0U) {
            (void)memcpy(af_nav[k], out->nav_x, sizeof af_nav[k]);
        }
        if (here && (variant >= 2U)) {
            break;
        }
        gnc_v3_copy(out->force_body_n, prev_force);
        sim_advance(&s, out);
    }
}

static void test_applied_force_is_an_input(void)
{
    configure(9U);
    gnc_mission_output_t out;
    af_run(0U, &out);
    CHECK(out.mode == (uint8_t)GNC_MODE_HOLD);
    double dx_max = 0.0;
    af_run(1U, &out);  // bit-identical every cycle (checked inside)
    CHECK(gnc_mission_counters(&st).applied_force_rejects == 0U);
    af_run(2U, &out);
    // +1 N on 1000 kg for 0.5 s is 5e-4 m/s more along +x (body x = LVLH x here) before the update.
    const double dv = out.nav_x[3] - af_nav[AF_CHANGED][3];
    CHECK(dv > 0.0 && dv <= 0.5 / cfg.mass_kg + 1e-12);
    for (unsigned i = 0U; i < 3U; i++) {
        dx_max = fmax(dx_max, fabs(out.nav_x[i] - af_nav[AF_CHANGED][i]));
    }
    CHECK(dx_max > 0.0);
    af_run(3U, &out);
    CHECK(memcmp(out.nav_x, af_nav[AF_CHANGED], sizeof af_nav[AF_CHANGED]) == 0);
    CHECK(gnc_mission_counters(&st).applied_force_rejects == 1U);
}

// Missing frames -> SENSOR_LOSS with no thrust; missing attitude -> thrust inhibited, then SAFE.
static void test_sensor_loss_paths(void)
{
    configure(9U);
    reset_ok(&st);
    sim_t s;
    sim_start(&s, cfg.guid.hp_m[3], 1000.0);
    gnc_mission_output_t out;
    run_cycles(&s, &st, 10U, &out);
    CHECK(out.mode == (uint8_t)GNC_MODE_HOLD && out.hp_index == 3U);
    gnc_mission_input_t in;
    for (unsigned k = 0U; k < 32U; k++) {  // 16 s without the relative navigation frames: stale at 10 s, SAFE 5 s later
        sim_measure(&s, &in);
        in.rel.pos_fresh = in.rel.vel_fresh = false;
        gnc_mission_update(&cfg, &st, &in, &out);
        sim_advance(&s, &out);
    }
    // SAFE without measurements: the CAM from the last good estimate propagated, never a coast.
    CHECK(out.mode == (uint8_t)GNC_MODE_SAFE && out.reason == (uint8_t)GNC_REASON_SENSOR_LOSS);
    CHECK(out.nav_status == (uint8_t)GNC_NAV_STALE);
    CHECK(st.modes.safe_action == GNC_SAFE_CAM && st.cam.valid && st.cam.proven && st.counters.cam_planned == 1U);
    const double r_cam = gnc_v3_norm(s.x);
    for (unsigned k = 0U; k < 120U; k++) {  // one more minute of outage: the range opens
        sim_measure(&s, &in);
        in.rel.pos_fresh = in.rel.vel_fresh = false;
        gnc_mission_update(&cfg, &st, &in, &out);
        sim_advance(&s, &out);
    }
    CHECK(gnc_v3_norm(s.x) > r_cam + 4.0 && out.mode == (uint8_t)GNC_MODE_SAFE);

    reset_ok(&st);
    sim_start(&s, cfg.guid.hp_m[3], 1000.0);
    s.x[0] -= 3.0;  // 3 m out: station keeping wants to thrust
    run_cycles(&s, &st, 10U, &out);
    sim_measure(&s, &in);
    in.att_fresh = false;
    in.rate_fresh = false;
    // Attitude and rate age; within att_hold_s the last good ones are used.
    unsigned k = 0U;
    unsigned first_inhibited = 0U;
    while ((k < 30U) && (out.mode == (uint8_t)GNC_MODE_HOLD)) {
        gnc_mission_update(&cfg, &st, &in, &out);
        in.t_s += DT;
        k++;
        first_inhibited = ((first_inhibited == 0U) && out.thrust_inhibited) ? k : first_inhibited;
        // beyond att_hold_s (2 s = 4 cycles) every cycle commands nothing
        CHECK((k < 5U) || (out.thrust_inhibited && gnc_v3_norm(out.force_body_n) == 0.0 &&
                           gnc_v3_norm(out.torque_body_nm) == 0.0));
    }
    // Coasting from the cycle beyond att_hold_s; SAFE (STOP) at the cycle beyond att_loss_s (6 s = 12 cycles).
    CHECK(first_inhibited == 5U && k == 13U);
    CHECK(out.mode == (uint8_t)GNC_MODE_SAFE && out.reason == (uint8_t)GNC_REASON_SENSOR_LOSS);
    CHECK(out.thrust_inhibited && gnc_v3_norm(out.force_body_n) == 0.0 && gnc_v3_norm(out.torque_body_nm) == 0.0);
}

// Ground commands: ABORT in the glideslope retreats along -V-bar; a stale ephemeris in FINAL is a
// solver fault; repeated GO while moving is contradictory and ends in SAFE.
static void test_commands_and_solver_fault(void)
{
    configure(9U);
    reset_ok(&st);
    sim_t s;
    sim_start(&s, cfg.guid.hp_m[3], short_plan.leg_epoch_s - 620.0);
    gnc_mission_output_t out;
    run_cycles(&s, &st, 1300U, &out);
    CHECK(out.mode == (uint8_t)GNC_MODE_GLIDESLOPE);
    gnc_mission_input_t in;
    sim_measure(&s, &in);
    in.command = (uint8_t)GNC_CMD_ABORT;
    in.command_seq = 1U;
    in.command_fresh = true;
    gnc_mission_update(&cfg, &st, &in, &out);
    CHECK(out.mode == (uint8_t)GNC_MODE_SAFE && out.reason == (uint8_t)GNC_REASON_GROUND_ABORT);
    CHECK(out.accel_lvlh_mps2[0] < 0.0);  // retreat along -V-bar (range 18 m: outside keep-out + margin)
    sim_advance(&s, &out);
    run_cycles(&s, &st, 40U, &out);
    CHECK(s.x[3] < -0.09 && gnc_v3_norm(out.force_body_n) == 0.0);  // retreating, coasting

    // Contradictory commands, persistently.
    reset_ok(&st);
    sim_start(&s, cfg.guid.hp_m[3], short_plan.leg_epoch_s - 620.0);
    run_cycles(&s, &st, 1300U, &out);
    CHECK(out.mode == (uint8_t)GNC_MODE_GLIDESLOPE);
    for (unsigned k = 0U; k < 6U; k++) {
        sim_measure(&s, &in);
        in.command = (uint8_t)GNC_CMD_GO;
        in.command_seq = (uint8_t)(10U + k);
        in.command_fresh = true;
        gnc_mission_update(&cfg, &st, &in, &out);
        sim_advance(&s, &out);
    }
    CHECK(out.mode == (uint8_t)GNC_MODE_SAFE && out.reason == (uint8_t)GNC_REASON_BAD_INPUT);

    // Solver fault: FINAL with the ephemeris uplink stopped (stale after 30 s here).
    cfg.eph_max_age_s = 30.0;
    reset_ok(&st);
    sim_start(&s, cfg.guid.hp_m[3], short_plan.leg_epoch_s - 620.0);
    s.noise = false;
    unsigned k = 0U;
    for (; (k < 8000U) && (out.mode != (uint8_t)GNC_MODE_FINAL); k++) {
        run_cycles(&s, &st, 1U, &out);
    }
    CHECK(out.mode == (uint8_t)GNC_MODE_FINAL);
    for (k = 0U; (k < 1400U) && (out.mode == (uint8_t)GNC_MODE_FINAL); k++) {
        sim_measure(&s, &in);
        in.ephem_fresh = false;
        gnc_mission_update(&cfg, &st, &in, &out);
        sim_advance(&s, &out);
    }
    CHECK(out.mode == (uint8_t)GNC_MODE_SAFE && out.reason == (uint8_t)GNC_REASON_SOLVER);
}

// Far range: two hours at HP0 with ISL-class noise (1.5 km per axis). The filter converges, the hold
// is declared arrived, and station keeping does not chase the noise (the box and dead band widen
// with the filter's sigma).
static void test_far_hold_with_isl_noise(void)
{
    gnc_mission_config_default(&cfg);
    cfg.modes.auto_sequence = false;
    reset_ok(&st);
    sim_t s;
    sim_start(&s, cfg.guid.hp_m[0], 0.0);
    s.x[0] += 2500.0;  // 2.5 km off HP0: outside the 1 km box, so station keeping must act
    gnc_mission_input_t in;
    gnc_mission_output_t out;
    double dv = 0.0;
    double worst_off = 0.0;
    for (unsigned k = 0U; k < 14400U; k++) {
        sim_measure(&s, &in);
        const double r = gnc_v3_norm(s.x);
        double sp;
        double sv;
        gnc_nav_sigma(&cfg.nav.suite[GNC_SUITE_ISL], r, &sp, &sv);
        for (size_t i = 0U; i < 3U; i++) {  // ISL-class noise instead of the WAC's
            in.rel.rho_m[i] = s.x[i] + sp * mh_normal(&s.rng);
            in.rel.rho_dot_mps[i] = s.x[3U + i] + sv * mh_normal(&s.rng);
        }
        in.rel.suite = (uint8_t)GNC_SUITE_ISL;
        in.tgt_att_valid = false;
        gnc_mission_update(&cfg, &st, &in, &out);
        dv += gnc_v3_norm(out.accel_lvlh_mps2) * DT;
        double e[3];
        gnc_v3_sub(s.x, cfg.guid.hp_m[0], e);
        worst_off = fmax(worst_off, gnc_v3_norm(e));
        sim_advance(&s, &out);
    }
    CHECK(out.mode == (uint8_t)GNC_MODE_HOLD && out.hp_index == 0U);
    CHECK(st.guid_prev.at_hp_arrived);
    CHECK(sqrt(out.nav_p_diag[0]) < 60.0 && sqrt(out.nav_p_diag[3]) < 0.05);
    double e[3];
    gnc_v3_sub(out.nav_x, s.x, e);
    CHECK(gnc_v3_norm(e) < 4.0 * sqrt(out.nav_p_diag[0] + out.nav_p_diag[1] + out.nav_p_diag[2]));
    CHECK(dv > 0.01 && dv < 1.2);  // one correction (0.5 m/s each way at most), no chasing of the noise
    gnc_v3_sub(s.x, cfg.guid.hp_m[0], e);
    CHECK(gnc_v3_norm(e) < 1500.0);  // back inside the box (+ 3 sigma)
    CHECK(worst_off < 2600.0);
    printf("mission: 2 h hold at HP0 with ISL noise: sigma %.1f m, %.4f m/s; dv %.4f m/s; max offset %.0f m\n",
           sqrt(out.nav_p_diag[0]), sqrt(out.nav_p_diag[3]), dv, worst_off);
}

static void test_reset_and_config(void)
{
    gnc_mission_config_default(&cfg);
    CHECK(gnc_mission_config_ok(&cfg));
    gnc_mission_config_t bad = cfg;
    bad.mass_kg = NAN;
    CHECK(gnc_mission_reset(&bad, &st) == GNC_MISSION_RESET_BAD_CONFIG);
    bad = cfg;
    bad.nav.gate_chi2 = -1.0;
    CHECK(!gnc_mission_config_ok(&bad));
    bad = cfg;
    bad.att.dt_s = 1.0;  // the attitude period must be the control period
    CHECK(!gnc_mission_config_ok(&bad));
    // The phase plane flies HOLD, TRANSFER and GLIDESLOPE; FINAL is the SDRE's, SAFE keeps the PID.
    CHECK(cfg.att.phase_plane);
    CHECK(cfg.att_phase_plane_modes == ((1U << (uint32_t)GNC_MODE_HOLD) | (1U << (uint32_t)GNC_MODE_TRANSFER) |
                                        (1U << (uint32_t)GNC_MODE_GLIDESLOPE)));
    bad = cfg;
    bad.att_phase_plane_modes = 1U << (uint32_t)GNC_MODE_COUNT;  // no such mode
    CHECK(!gnc_mission_config_ok(&bad));
}

static void ground_command(gnc_mission_input_t *in, uint8_t command, uint8_t seq)
{
    in->command = command;
    in->command_seq = seq;
    in->command_fresh = true;
}

// A relative-navigation outage in the final approach (ISL/NAC/WAC frames all missing for
// `outage_s`): SAFE plans the CAM from the last good estimate propagated and retreats along the
// approach axis -- never a coast into the target -- then holds beyond the CAM hold range; with the
// sensors back, a ground HOLD then GO resumes from there (HP3, the glideslope, FINAL) to berthing.
static void final_outage_and_recovery(double outage_s)
{
    gnc_mission_config_default(&cfg);  // the full plan: HP3 at 100 m on -V-bar
    reset_ok(&st);
    CHECK(gnc_mission_set_start_mode(&st, (uint8_t)GNC_MODE_FINAL));
    sim_t s;
    const double handover[3] = {-10.0, 0.0, 0.0};
    sim_start(&s, handover, gnc_gls_hp3_hp4.leg_epoch_s + gnc_gls_hp3_hp4.duration_s);
    gnc_mission_input_t in;
    gnc_mission_output_t out;
    for (unsigned k = 0U; k < 4000U; k++) {  // the SDRE approach, to 6 m from the target centre
        sim_measure(&s, &in);
        gnc_mission_update(&cfg, &st, &in, &out);
        sim_advance(&s, &out);
        if ((out.mode == (uint8_t)GNC_MODE_FINAL) && (gnc_v3_norm(s.x) < 6.0)) {
            break;
        }
    }
    CHECK(out.mode == (uint8_t)GNC_MODE_FINAL && gnc_v3_norm(s.x) < 6.0);
    // Without a CAM the drift from here would reach the target: the check itself says so.
    gnc_cam_input_t ci;
    (void)memset(&ci, 0, sizeof(ci));
    (void)memcpy(ci.x, s.x, sizeof(ci.x));
    mh_a(s.t, ci.a);
    ci.keepout_m = cfg.modes.keepout_m;
    bool coast_passes = true;
    (void)gnc_cam_clearance(&cfg.cam, &ci, &s.x[3], &coast_passes, NULL);
    CHECK(!coast_passes);
    double r_min = INFINITY;
    bool safe_seen = false;
    const unsigned outage = (unsigned)(outage_s / DT);
    for (unsigned j = 0U; j < outage + 600U; j++) {  // the outage, then 5 minutes with sensors
        sim_measure(&s, &in);
        if (j < outage) {
            in.rel.pos_fresh = in.rel.vel_fresh = in.tgt_att_fresh = false;
        }
        gnc_mission_update(&cfg, &st, &in, &out);
        sim_advance(&s, &out);
        r_min = fmin(r_min, gnc_v3_norm(s.x));
        safe_seen = safe_seen || (out.mode == (uint8_t)GNC_MODE_SAFE);
    }
    CHECK(safe_seen && out.mode == (uint8_t)GNC_MODE_SAFE && out.reason == (uint8_t)GNC_REASON_SENSOR_LOSS);
    // back along -V-bar (the approach axis), at the slowest speed the 24 h check accepts
    CHECK(st.modes.safe_action == GNC_SAFE_CAM && st.cam.proven && (st.cam.candidate % GNC_CAM_DIRECTIONS) == 0U);
    CHECK(r_min > 4.5);  // never nearer than the approach had already come (contact: 2.9 m)
    CHECK(gnc_v3_norm(s.x) > 20.0 && s.x[3] < 0.0);  // opening
    for (unsigned j = 0U; (j < 4000U) && !st.guid_prev.cam_holding; j++) {  // coast out to the hold range
        sim_measure(&s, &in);
        gnc_mission_update(&cfg, &st, &in, &out);
        sim_advance(&s, &out);

    }
    // The hold begins where the ESTIMATE reaches the hold range: the truth within its 0.1 m (WAC at 100 m).
    CHECK(st.guid_prev.cam_holding && gnc_v3_norm(s.x) >= cfg.cam.hold_range_m - 0.1);
    for (unsigned j = 0U; j < 600U; j++) {  // holding there: the velocity is nulled
        sim_measure(&s, &in);
        gnc_mission_update(&cfg, &st, &in, &out);
        sim_advance(&s, &out);
    }
    CHECK(out.mode == (uint8_t)GNC_MODE_SAFE && gnc_v3_norm(&s.x[3]) < 0.01);
    // Recovery: ground HOLD (hold in place), then GO (resume toward HP3), GO again at HP3.
    sim_measure(&s, &in);
    ground_command(&in, (uint8_t)GNC_CMD_HOLD, 1U);
    gnc_mission_update(&cfg, &st, &in, &out);
    sim_advance(&s, &out);
    CHECK(out.mode == (uint8_t)GNC_MODE_HOLD);
    sim_measure(&s, &in);
    ground_command(&in, (uint8_t)GNC_CMD_GO, 2U);
    gnc_mission_update(&cfg, &st, &in, &out);
    sim_advance(&s, &out);
    CHECK(out.mode == (uint8_t)GNC_MODE_HOLD && st.modes.hold_kind == GNC_HOLD_RESUME && out.hp_index == 3U);
    uint8_t seq = 3U;
    unsigned j = 0U;
    for (; (j < 8000U) && (out.mode == (uint8_t)GNC_MODE_HOLD); j++) {
        sim_measure(&s, &in);
        if (st.guid_prev.at_hp_arrived && st.guid_prev.nav_ready && ((j % 20U) == 0U)) {
            ground_command(&in, (uint8_t)GNC_CMD_GO, seq++);
        }
        gnc_mission_update(&cfg, &st, &in, &out);
        sim_advance(&s, &out);
    }
    CHECK(out.mode == (uint8_t)GNC_MODE_GLIDESLOPE);  // the approach starts again from HP3
    printf("mission: %.0f s outage at 6 m in FINAL: CAM dv %.3f m/s, clearance %.1f m, closest %.2f m; "
           "held at %.0f m, HOLD + GO: at HP3 and on the glideslope %.0f s later\n",
           outage_s, gnc_v3_norm(st.cam.dv_mps), st.cam.clearance_m, r_min, cfg.cam.hold_range_m, (double)j * DT);
}

static void test_final_outage_cam_and_recovery(void)
{
    final_outage_and_recovery(30.0);
    final_outage_and_recovery(60.0);
}

void suite_mission(void)
{
    RUN_TEST(test_reset_and_config);
    RUN_TEST(test_glideslope_final_berthing);
    RUN_TEST(test_bad_inputs_never_reach_thrusters);
    RUN_TEST(test_applied_force_is_an_input);
    RUN_TEST(test_sensor_loss_paths);
    RUN_TEST(test_commands_and_solver_fault);
    RUN_TEST(test_far_hold_with_isl_noise);
    RUN_TEST(test_final_outage_cam_and_recovery);
}
