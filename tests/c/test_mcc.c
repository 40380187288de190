// Mid-course corrections of the transfer legs (gnc/guidance.h): the targeting solve, a dispersed
// departure corrected in the ELERM, the threshold and readiness rules, the bounded work per cycle.
// Truth: the flight's own ELERM (gnc_nav_elerm_matrix) on the ground simulator's ephemeris of the
// HP2 -> HP3 leg (tests/c/data/mission_harness.h), integrated by RK4.
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "data/mission_harness.h"
#include "gnc/cam.h"
#include "gnc/guidance.h"
#include "gnc/mat.h"
#include "gnc/nav.h"
#include "gnc/vec3.h"

void suite_mcc(void);

#define LEG 2U  // HP2 -> HP3, 8 h: the leg the harness ephemeris covers

static gnc_nav_config_t nav_cfg;

static void elerm_at(double t_s, double a[36])
{
    gnc_ephem_t e;
    mh_ephem(t_s, &e);
    CHECK(gnc_nav_elerm_matrix(&nav_cfg, &e, a));
}

static void rhs(double t_s, const double x[6], const double u[3], double dx[6])
{
    double a[36];
    elerm_at(t_s, a);
    for (size_t i = 0U; i < 6U; i++) {
        double s = (i >= 3U) ? u[i - 3U] : 0.0;
        for (size_t j = 0U; j < 6U; j++) {
            s += a[(i * 6U) + j] * x[j];
        }
        dx[i] = s;
    }
}

// One RK4 step of the truth with the acceleration u held over h.
static void truth_step(double t_s, double h, const double u[3], double x[6])
{
    double k1[6];
    double k2[6];
    double k3[6];
    double k4[6];
    double y[6];
    rhs(t_s, x, u, k1);
    for (size_t i = 0U; i < 6U; i++) {
        y[i] = x[i] + (0.5 * h * k1[i]);
    }
    rhs(t_s + (0.5 * h), y, u, k2);
    for (size_t i = 0U; i < 6U; i++) {
        y[i] = x[i] + (0.5 * h * k2[i]);
    }
    rhs(t_s + (0.5 * h), y, u, k3);
    for (size_t i = 0U; i < 6U; i++) {
        y[i] = x[i] + (h * k3[i]);
    }
    rhs(t_s + h, y, u, k4);
    for (size_t i = 0U; i < 6U; i++) {
        x[i] += h / 6.0 * (k1[i] + (2.0 * k2[i]) + (2.0 * k3[i]) + k4[i]);
    }
}

/// What the flown leg sees and does.
typedef struct {
    double exec_gain;          ///< the thrusters deliver this times the command (execution error) [-]
    double exec_cross;         ///< ... plus this times the command turned about z by 90 deg [-]
    double nav_offset[6];      ///< estimate - truth at departure (the first impulse is planned on it)
    double nav_noise[2];       ///< then white estimate noise, 1 sigma per axis [m, m/s]
    double sigma[2];           ///< the 1-sigma the estimate claims, per axis, before / after sigma_switch_s
    double sigma_late[2];
    double sigma_switch_s;     ///< after the leg start [s]
    bool ephem_valid;
} leg_case_t;

typedef struct {
    double arrival_m;          ///< truth |rho - HP3| when the leg completes [m]
    double dv_flown_mps;       ///< sum of |a| dt commanded [m/s]
    uint32_t max_products;     ///< largest per-cycle correction work [6 x 6 products]
    uint32_t prep_cycles;      ///< cycles with correction work before the first decision
    bool complete;
    gnc_guid_counters_t counters;
    gnc_mcc_record_t rec[GNC_MCC_MAX];
} leg_result_t;

static leg_case_t nominal_case(void)
{
    leg_case_t c;
    (void)memset(&c, 0, sizeof(c));
    c.exec_gain = 1.0;
    c.sigma[0] = 0.5;
    c.sigma[1] = 2e-4;
    c.sigma_late[0] = 0.5;
    c.sigma_late[1] = 2e-4;
    c.ephem_valid = true;
    return c;
}

// A dispersed departure: the first burn 4 % long and 3 % sideways, the estimate at departure 3 m
// and 1 mm/s off (tens of metres at HP3 without corrections).
static leg_case_t dispersed_case(void)
{
    leg_case_t c = nominal_case();
    c.exec_gain = 1.04;
    c.exec_cross = 0.03;
    const double off[6] = {3.0, -2.0, 1.5, 1.0e-3, -0.6e-3, 0.4e-3};
    (void)memcpy(c.nav_offset, off, sizeof(off));
    c.nav_noise[0] = 0.2;
    c.nav_noise[1] = 1e-4;
    return c;
}

static void fly_leg(const gnc_guid_config_t *cfg, const leg_case_t *c, leg_result_t *r)
{
    static gnc_guid_state_t st;
    (void)memset(r, 0, sizeof(*r));
    gnc_guid_reset(&st);
    const gnc_xfer_leg_t *leg = &cfg->legs[LEG];
    const double dt = cfg->dt_s;
    double x[6];
    gnc_v3_copy(cfg->hp_m[LEG], x);
    gnc_v3_set(&x[3], 0.0, 0.0, 0.0);
    mh_rng_t rng = {0x9e3779b97f4a7c15ULL};
    gnc_guid_input_t in;
    gnc_guid_output_t out;
    (void)memset(&in, 0, sizeof(in));
    in.hold_kind = GNC_HOLD_AT_HP;
    in.safe_action = GNC_SAFE_STOP;
    in.nav_usable = true;
    in.t_s = leg->leg_epoch_s - dt;
    in.mode = GNC_MODE_HOLD;
    in.entered = true;
    (void)memcpy(in.x, x, sizeof(in.x));
    gnc_guid_update(cfg, &st, &in, &out);
    CHECK(out.hp_index == LEG);
    double t = leg->leg_epoch_s;
    bool decided = false;
    const uint32_t n_max = (uint32_t)((leg->duration_s + 600.0) / dt);
    for (uint32_t k = 0U; (k < n_max) && !r->complete; k++) {
        in.t_s = t;
        in.mode = GNC_MODE_TRANSFER;
        in.entered = k == 0U;
        for (size_t i = 0U; i < 6U; i++) {
            const double s = (i < 3U) ? c->nav_noise[0] : c->nav_noise[1];
            in.x[i] = x[i] + ((k == 0U) ? c->nav_offset[i] : (s * mh_normal(&rng)));
        }
        const bool late = (t - leg->leg_epoch_s) >= c->sigma_switch_s;
        for (size_t i = 0U; i < 6U; i++) {
            in.sigma[i] = late ? c->sigma_late[i / 3U] : c->sigma[i / 3U];
        }
        in.elerm_valid = c->ephem_valid;
        elerm_at(t, in.elerm_a);
        gnc_guid_update(cfg, &st, &in, &out);
        r->complete = out.leg_complete;
        r->max_products = (out.mcc_products > r->max_products) ? out.mcc_products : r->max_products;
        decided = decided || (gnc_guid_mcc_record(&st, LEG, 0U).status != GNC_MCC_PENDING);
        r->prep_cycles += (!decided && (out.mcc_products > 0U)) ? 1U : 0U;
        r->dv_flown_mps += gnc_v3_norm(out.accel_mps2) * dt;
        const double *a = out.accel_mps2;
        const double u[3] = {(c->exec_gain * a[0]) - (c->exec_cross * a[1]),
                             (c->exec_gain * a[1]) + (c->exec_cross * a[0]), c->exec_gain * a[2]};
        truth_step(t, dt, u, x);
        t += dt;
    }
    double e[3];
    gnc_v3_sub(x, cfg->hp_m[leg->to_hp], e);
    r->arrival_m = gnc_v3_norm(e);
    r->counters = gnc_guid_counters(&st);
    for (uint32_t i = 0U; i < GNC_MCC_MAX; i++) {
        r->rec[i] = gnc_guid_mcc_record(&st, LEG, i);
    }
}

static gnc_guid_config_t test_config(void)
{
    gnc_guid_config_t cfg = gnc_guid_config_default();
    cfg.dt_s = 2.0;  // a coarser period than the flight's 0.5 s keeps the 8 h legs quick on every target
    return cfg;
}

// The solve: after dv, Phi_rr rho + Phi_rv (rho_dot + dv) lands on the aim point; a singular Phi_rv
// is refused. Phi from the CAM's propagation, checked against RK4 of the same held A.
static void test_solve_and_transition(void)
{
    nav_cfg = gnc_nav_config_default();
    const gnc_xfer_leg_t *leg = &gnc_xfer_legs[LEG];
    const double tc = leg->leg_epoch_s + (0.5 * leg->duration_s);
    const double tau = 0.5 * leg->duration_s;
    double a[36];
    elerm_at(tc, a);
    double phi[36];
    gnc_cam_transition(a, tau, 11U, phi);  // sub-steps of 7 s
    // RK4 with the same A held, from a test state
    double x[6] = {-600.0, -1200.0, 300.0, 0.02, 0.05, -0.01};
    double y[6];
    (void)memcpy(y, x, sizeof(y));
    for (unsigned k = 0U; k < (unsigned)(tau / 5.0); k++) {
        double k1[6];
        double k2[6];
        double k3[6];
        double k4[6];
        double z[6];
        gnc_mat_mul(k1, a, y, 6U, 6U, 1U);
        for (size_t i = 0U; i < 6U; i++) {
            z[i] = y[i] + (2.5 * k1[i]);
        }
        gnc_mat_mul(k2, a, z, 6U, 6U, 1U);
        for (size_t i = 0U; i < 6U; i++) {
            z[i] = y[i] + (2.5 * k2[i]);
        }
        gnc_mat_mul(k3, a, z, 6U, 6U, 1U);
        for (size_t i = 0U; i < 6U; i++) {
            z[i] = y[i] + (5.0 * k3[i]);
        }
        gnc_mat_mul(k4, a, z, 6U, 6U, 1U);
        for (size_t i = 0U; i < 6U; i++) {
            y[i] += 5.0 / 6.0 * (k1[i] + (2.0 * k2[i]) + (2.0 * k3[i]) + k4[i]);
        }
    }
    double px[6];
    gnc_mat_mul(px, phi, x, 6U, 6U, 1U);
    double d[3];
    gnc_v3_sub(px, y, d);
    CHECK(gnc_v3_norm(d) < 1e-6 * gnc_v3_norm(y));
    double dv[3];
    double miss = 0.0;
    CHECK(gnc_guid_mcc_dv(phi, x, leg->rhof_m, dv, &miss));
    CHECK(miss > 100.0);  // the test state is far off the leg
    double x2[6];
    (void)memcpy(x2, x, sizeof(x2));
    gnc_v3_add(&x2[3], dv, &x2[3]);
    gnc_mat_mul(px, phi, x2, 6U, 6U, 1U);
    gnc_v3_sub(px, leg->rhof_m, d);
    CHECK(gnc_v3_norm(d) < 1e-6);
    double sing[36];
    (void)memcpy(sing, phi, sizeof(sing));
    for (size_t j = 3U; j < 6U; j++) {
        sing[(1U * 6U) + j] = 0.0;  // a zero row of Phi_rv
    }
    CHECK(!gnc_guid_mcc_dv(sing, x, leg->rhof_m, dv, NULL));
    CHECK(gnc_v3_norm(dv) == 0.0);
}

// A dispersed departure corrected to HP3's bound (5 m) in the ELERM; uncorrected it misses.
static void test_dispersed_departure_corrected(void)
{
    nav_cfg = gnc_nav_config_default();
    const leg_case_t c = dispersed_case();
    gnc_guid_config_t off = test_config();
    off.mcc_frac[0] = 0.0;
    off.mcc_frac[1] = 0.0;
    static leg_result_t open_loop;
    fly_leg(&off, &c, &open_loop);
    const gnc_guid_config_t cfg = test_config();
    static leg_result_t corrected;
    fly_leg(&cfg, &c, &corrected);
    CHECK(open_loop.complete && corrected.complete);
    CHECK(open_loop.arrival_m > 20.0);
    CHECK(corrected.arrival_m < 5.0);
    CHECK(corrected.arrival_m < 0.1 * open_loop.arrival_m);
    CHECK(open_loop.counters.mcc_computed == 0U);
    CHECK(open_loop.rec[0].status == GNC_MCC_UNUSED && open_loop.rec[1].status == GNC_MCC_UNUSED);
    CHECK(corrected.rec[0].status == GNC_MCC_EXECUTED);
    CHECK(corrected.counters.mcc_computed == 2U);
    CHECK(corrected.counters.mcc_executed >= 1U);
    CHECK(corrected.counters.burns == 2U + corrected.counters.mcc_executed);
    // the first correction sees most of the miss; the second only what the first left
    CHECK(corrected.rec[0].miss_m > 0.5 * open_loop.arrival_m);
    CHECK(corrected.rec[1].miss_m < 0.2 * corrected.rec[0].miss_m);
    // the corrections cost little next to the leg's impulses
    const double dv_mcc = gnc_v3_norm(corrected.rec[0].dv_mps) + gnc_v3_norm(corrected.rec[1].dv_mps);
    CHECK(dv_mcc < 0.1 * open_loop.dv_flown_mps);
    printf("mcc: HP2->HP3 dispersed departure: arrival %.2f m open loop, %.3f m corrected; corrections %.2f / %.2f mm/s "
           "(predicted misses %.1f / %.2f m), leg dv %.4f / %.4f m/s\n",
           open_loop.arrival_m, corrected.arrival_m, 1e3 * gnc_v3_norm(corrected.rec[0].dv_mps),
           1e3 * gnc_v3_norm(corrected.rec[1].dv_mps), corrected.rec[0].miss_m, corrected.rec[1].miss_m,
           open_loop.dv_flown_mps, corrected.dv_flown_mps);
}

// Threshold: an undisturbed leg computes both corrections and flies neither; a threshold above
// the needed correction leaves the dispersed leg uncorrected.
static void test_threshold_rule(void)
{
    nav_cfg = gnc_nav_config_default();
    const gnc_guid_config_t cfg = test_config();
    const leg_case_t nominal = nominal_case();
    static leg_result_t r;
    fly_leg(&cfg, &nominal, &r);
    CHECK(r.complete && (r.arrival_m < 1.0));
    CHECK(r.counters.mcc_computed == 2U && r.counters.mcc_executed == 0U && r.counters.mcc_skipped_small == 2U);
    CHECK(r.rec[0].status == GNC_MCC_SKIPPED_SMALL && r.rec[1].status == GNC_MCC_SKIPPED_SMALL);
    CHECK(gnc_v3_norm(r.rec[0].dv_mps) < cfg.mcc_dv_min_mps);
    CHECK(r.counters.burns == 2U);
    gnc_guid_config_t high = test_config();
    high.mcc_dv_min_mps = 1.0;
    const leg_case_t c = dispersed_case();
    fly_leg(&high, &c, &r);
    CHECK(r.counters.mcc_computed == 2U && r.counters.mcc_skipped_small == 2U && r.counters.mcc_executed == 0U);
    CHECK(gnc_v3_norm(r.rec[0].dv_mps) > 1e-3);  // a real correction, refused by the threshold
    CHECK(r.arrival_m > 20.0);
}

// Readiness: an estimate claiming too much velocity uncertainty at the first opportunity passes it
// to the second, which corrects; never ready (or no ephemeris): nothing is flown, counted by reason.
static void test_readiness_rule(void)
{
    nav_cfg = gnc_nav_config_default();
    const gnc_guid_config_t cfg = test_config();
    leg_case_t c = dispersed_case();
    c.sigma[1] = 2.0 * cfg.mcc_sigma_vel_mps;  // |sigma_vel| = 2 sqrt(3) x the bound
    c.sigma_switch_s = 0.7 * gnc_xfer_legs[LEG].duration_s;
    static leg_result_t r;
    fly_leg(&cfg, &c, &r);
    CHECK(r.rec[0].status == GNC_MCC_SKIPPED_NAV && r.rec[1].status == GNC_MCC_EXECUTED);
    CHECK(r.counters.mcc_skipped_nav == 1U && r.counters.mcc_computed == 1U && r.counters.mcc_executed == 1U);
    const double late_arrival = r.arrival_m;
    c.sigma_late[1] = c.sigma[1];  // never ready
    fly_leg(&cfg, &c, &r);
    CHECK(r.counters.mcc_skipped_nav == 2U && r.counters.mcc_computed == 0U && r.counters.burns == 2U);
    CHECK(r.arrival_m > 20.0);
    // one late correction, itself flown with the 4 % + 3 % execution error, removes over 90 % of the miss
    CHECK(late_arrival < 0.1 * r.arrival_m);
    c = dispersed_case();  // position uncertainty above 1 % of the range
    c.sigma[0] = 0.02 * gnc_v3_norm(cfg.hp_m[LEG]);
    c.sigma_late[0] = c.sigma[0];
    fly_leg(&cfg, &c, &r);
    CHECK(r.counters.mcc_skipped_nav == 2U && r.counters.mcc_executed == 0U);
    c = dispersed_case();
    c.ephem_valid = false;
    fly_leg(&cfg, &c, &r);
    CHECK(r.counters.mcc_skipped_model == 2U && r.counters.mcc_computed == 0U);
    CHECK(r.rec[0].status == GNC_MCC_SKIPPED_MODEL && r.rec[1].status == GNC_MCC_SKIPPED_MODEL);
    printf("mcc: readiness: second opportunity only: arrival %.3f m\n", late_arrival);
}

// Bounded work: no cycle does more than GNC_MCC_PRODUCTS_MAX products; the preparation of the
// 4 h horizon (10 squarings at <= 18.75 s sub-steps) is spread over cycles ahead of the opportunity.
static void test_bounded_work_per_cycle(void)
{
    nav_cfg = gnc_nav_config_default();
    const gnc_guid_config_t cfg = test_config();
    const leg_case_t c = dispersed_case();
    static leg_result_t r;
    fly_leg(&cfg, &c, &r);
    CHECK(r.max_products > 0U && r.max_products <= GNC_MCC_PRODUCTS_MAX);
    const double tau = 0.5 * gnc_xfer_legs[LEG].duration_s;
    uint32_t n = 0U;
    while (ldexp(tau, -(int)n) > cfg.mcc_substep_max_s) {
        n++;
    }
    const uint32_t chunks = (n + GNC_MCC_SQUARINGS_PER_CYCLE - 1U) / GNC_MCC_SQUARINGS_PER_CYCLE;
    CHECK(r.prep_cycles == chunks && chunks >= 2U);
    CHECK((double)chunks * cfg.dt_s <= cfg.mcc_lead_s);  // ready before the opportunity
    // the configuration refuses legs the squaring bound cannot cover, and bad fractions
    gnc_guid_config_t bad = gnc_guid_config_default();
    bad.mcc_substep_max_s = 1e-3;
    CHECK(!gnc_guid_config_ok(&bad));
    bad = gnc_guid_config_default();
    bad.mcc_frac[0] = 0.9;
    bad.mcc_frac[1] = 0.5;
    CHECK(!gnc_guid_config_ok(&bad));
    bad = gnc_guid_config_default();
    bad.mcc_frac[0] = 0.0;
    bad.mcc_frac[1] = 0.5;
    CHECK(!gnc_guid_config_ok(&bad));
    bad = gnc_guid_config_default();
    bad.mcc_frac[1] = 1.0;
    CHECK(!gnc_guid_config_ok(&bad));
    printf("mcc: work: %u preparation cycles, at most %u products per cycle (bound %u)\n", (unsigned)r.prep_cycles,
           (unsigned)r.max_products, (unsigned)GNC_MCC_PRODUCTS_MAX);
}

void suite_mcc(void)
{
    RUN_TEST(test_solve_and_transition);
    RUN_TEST(test_dispersed_departure_corrected);
    RUN_TEST(test_threshold_rule);
    RUN_TEST(test_readiness_rule);
    RUN_TEST(test_bounded_work_per_cycle);
}
