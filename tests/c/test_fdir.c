// Unit tests: thruster FDIR (gnc/fdir.h) in closed loop with a rigid-body plant whose noise follows
// the vehicle file's models (gyro: eq 24, 0.1/s times the attitude error of a 0.01 deg star tracker;
// impulse: eq 26 efficiency with the eq 27 spread saturated at 10 %), the LUT allocation and a rate
// controller that fights any torque it sees. No false alarm over three hours; every stuck-on thruster
// isolated within 5 s; every stuck-off and a strongly degraded thruster isolated; a mild degradation
// left alone; the tables follow the mask.
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "data/mission_harness.h"
#include "gnc/alloc.h"
#include "gnc/fdir.h"
#include "gnc/vec3.h"

void suite_fdir(void);

#define T_S 0.5
#define ATT_SIGMA_RAD 1.7453292519943296e-4  // 0.01 deg

typedef enum { FAULT_NONE, FAULT_ON, FAULT_OFF, FAULT_FACTOR } fault_t;

typedef struct {
    double w[3];
    mh_rng_t rng;
    fault_t fault;
    unsigned thruster;
    double factor;
    uint32_t start;
} plant_t;

static gnc_fdir_config_t cfg;
static gnc_fdir_state_t st;

// One period of the plant: the valves as commanded (a stuck valve overriding, a closed latch valve
// winning over both), each pulse with its eq 27 spread, Euler's equations over T.
static void plant_step(plant_t *p, const uint16_t on[GNC_ALLOC_THRUSTERS], uint16_t iso_mask, uint32_t k)
{
    const gnc_alloc_geometry_t *g = gnc_alloc_flight_geometry();
    double torque_impulse[3] = {0.0, 0.0, 0.0};
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        double t = (double)on[j] * GNC_ALLOC_TICK_S;
        const bool faulty = (p->fault != FAULT_NONE) && (j == p->thruster) && (k >= p->start);
        double gain = 1.0;
        if (faulty && (p->fault == FAULT_ON)) {
            t = T_S;
        } else if (faulty && (p->fault == FAULT_OFF)) {
            t = 0.0;
        } else if (faulty) {
            gain = p->factor;
        } else {
            // healthy
        }
        if (((((uint32_t)iso_mask) >> j) & 1U) != 0U) {
            t = 0.0;  // latch valve closed
        }
        if (!(t > 0.0)) {
            continue;
        }
        const double eta = (t >= T_S - 0.010) ? 1.0 : gnc_alloc_efficiency(g, t, T_S - t);
        const double spread = fmin(fmax(0.005, 0.2 / sqrt(1000.0 * t)), 0.1);
        const double imp = (*g->force_n) * eta * t * gain * (1.0 + spread * mh_normal(&p->rng));
        double tau[3];
        gnc_v3_cross(g->position_m[j], g->direction[j], tau);
        for (unsigned i = 0U; i < 3U; i++) {
            torque_impulse[i] += tau[i] * imp;
        }
    }
    const double *inertia = cfg.inertia_kgm2;
    const double jw[3] = {inertia[0] * p->w[0], inertia[1] * p->w[1], inertia[2] * p->w[2]};
    double gyro[3];
    gnc_v3_cross(p->w, jw, gyro);
    for (unsigned i = 0U; i < 3U; i++) {
        p->w[i] += (torque_impulse[i] - gyro[i] * T_S) / inertia[i];
    }
}

// The gyro as the ground simulator makes it: w + |attitude error| * N(0, 0.1) per axis.
static void gyro(plant_t *p, double out[3])
{
    const double e[3] = {ATT_SIGMA_RAD * mh_normal(&p->rng), ATT_SIGMA_RAD * mh_normal(&p->rng),
                         ATT_SIGMA_RAD * mh_normal(&p->rng)};
    const double a = gnc_v3_norm(e);
    for (unsigned i = 0U; i < 3U; i++) {
        out[i] = p->w[i] + a * 0.1 * mh_normal(&p->rng);
    }
}

typedef struct {
    uint32_t first_detection;  // cycle after the fault start (0: none)
    uint32_t isolated_at;      // cycle after the fault start when the right thruster was isolated (0: never)
    uint16_t mask;
    double max_rate;
    double max_stat;
} run_t;


// One FDIR cycle on the plant's gyro with last period's on-times (what the node hands it); the gyro
// sample it used goes to w_meas.
static void fdir_step(plant_t *p, const uint16_t on[GNC_ALLOC_THRUSTERS], double w_meas[3], gnc_fdir_output_t *out)
{
    gnc_fdir_input_t in;
    (void)memset(&in, 0, sizeof in);
    gyro(p, in.w_c_i_radps);
    (void)memcpy(w_meas, in.w_c_i_radps, sizeof in.w_c_i_radps);
    in.rate_valid = true;
    in.q_c_l[0] = 1.0;
    (void)memcpy(in.on_ticks, on, sizeof in.on_ticks);
    in.period_s = T_S;
    gnc_fdir_update(&cfg, &st, &in, out);
}

// Closed loop for n cycles: a rate damper plus a slowly turning force and torque demand (every
// thruster gets work), allocated with the table of the current mask.
static run_t run(plant_t *p, uint32_t n)
{
    gnc_fdir_reset(&st, gnc_alloc_flight_geometry());
    gnc_alloc_config_t ac = {T_S, 0.010};
    gnc_alloc_carry_t carry;
    gnc_alloc_carry_reset(&carry);
    run_t r;
    (void)memset(&r, 0, sizeof r);
    uint16_t on[GNC_ALLOC_THRUSTERS] = {0};
    uint16_t mask = 0U;
    for (uint32_t k = 0U; k < n; k++) {
        gnc_fdir_output_t out;
        double w_meas[3];
        fdir_step(p, on, w_meas, &out);
        if (out.changed) {
            gnc_alloc_carry_reset(&carry);
            if ((r.first_detection == 0U) && (k >= p->start)) {
                r.first_detection = k - p->start + 1U;
            }
        }
        mask = out.iso_mask;
        if ((p->fault != FAULT_NONE) && (r.isolated_at == 0U) && (mask == (uint16_t)(1U << p->thruster))) {
            r.isolated_at = k - p->start + 1U;
        }
        r.max_stat = fmax(r.max_stat, (k < p->start) ? out.stat_max : 0.0);
        const double phase = 0.01 * (double)k;
        double wrench[6];
        wrench[0] = 6.0 * sin(phase);
        wrench[1] = 6.0 * sin(1.3 * phase + 1.0);
        wrench[2] = 6.0 * sin(0.7 * phase + 2.0);
        for (unsigned i = 0U; i < 3U; i++) {
            wrench[3U + i] = -cfg.inertia_kgm2[i] * (w_meas[i] / 5.0) + 2.0 * sin((0.9 + 0.3 * i) * phase);
        }
        gnc_alloc_output_t ao;
        (void)gnc_alloc_run_carry(gnc_fdir_table(mask), &ac, wrench, &carry, &ao);
        (void)memcpy(on, ao.on_ticks, sizeof on);
        plant_step(p, on, mask, k);
        r.max_rate = fmax(r.max_rate, gnc_v3_norm(p->w));
    }
    r.mask = mask;
    return r;
}


static void plant_init(plant_t *p, fault_t f, unsigned j, double factor, uint32_t start, uint64_t seed)
{
    (void)memset(p, 0, sizeof *p);
    p->rng.s = seed;
    p->fault = f;
    p->thruster = j;
    p->factor = factor;
    p->start = start;
}

static void test_no_false_alarm(void)
{
    cfg = gnc_fdir_config_default();
    CHECK(gnc_fdir_config_ok(&cfg));
    plant_t p;
    plant_init(&p, FAULT_NONE, 0U, 1.0, UINT32_MAX, 0x1234567887654321ULL);
    const run_t r = run(&p, 21600U);  // three hours
    const gnc_fdir_counters_t c = gnc_fdir_counters(&st);
    CHECK(r.mask == 0U && c.detections == 0U && c.cycles_tested == 21599U);
    CHECK(c.max_stat < cfg.threshold_chi2 && c.max_cusum < cfg.cusum_threshold);
    // the noise model bounds the residual: its normalised energy per axis is below 1 (docs/fdir.md)
    const double chi2_axis = c.chi2_sum / (double)c.chi2_axes;
    CHECK(chi2_axis > 0.1 && chi2_axis < 1.0);
    printf("fdir: 3 h without a fault: largest statistic %.1f (threshold %.1f), largest CUSUM %.1f (threshold %.1f), "
           "residual energy %.2f of the model per axis\n",
           c.max_stat, cfg.threshold_chi2, c.max_cusum, cfg.cusum_threshold, chi2_axis);
}

// The final approach's pulses, open loop: in each period thruster j fires one 10-20 ms pulse with the
// probability measured in the nominal final_approach_short SIL run (100 s to contact: thrusters 0-3 in
// 17 % of the periods, 4-15 in 5 %, 11-12 ms mean). Returns the cycle of the first isolation after the
// fault (0: none) and the faulty thruster's pulses commanded from the fault to it.
static uint32_t run_final_pulses(plant_t *p, uint32_t n, uint32_t *pulses)
{
    gnc_fdir_reset(&st, gnc_alloc_flight_geometry());
    mh_rng_t pattern = {p->rng.s ^ 0x9E3779B97F4A7C15ULL};
    uint16_t on[GNC_ALLOC_THRUSTERS] = {0};
    uint16_t mask = 0U;
    uint32_t isolated_at = 0U;
    *pulses = 0U;
    for (uint32_t k = 0U; k < n; k++) {
        gnc_fdir_output_t out;
        double w_meas[3];
        fdir_step(p, on, w_meas, &out);
        mask = out.iso_mask;
        if ((isolated_at == 0U) && (mask != 0U) && (k >= p->start)) {
            isolated_at = k - p->start + 1U;
        }
        for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
            const double prob = (j < 4U) ? 0.17 : 0.05;
            const double u = 0.5 * (1.0 + erf(mh_normal(&pattern) / sqrt(2.0)));  // uniform from the normal draw
            const double len_s = 0.010 + 0.010 * 0.5 * (1.0 + erf(mh_normal(&pattern) / sqrt(2.0)));
            const bool fire = (u < prob) && ((((uint32_t)mask >> j) & 1U) == 0U);
            on[j] = fire ? (uint16_t)lround(len_s / GNC_ALLOC_TICK_S) : 0U;
            if (fire && (j == p->thruster) && (k >= p->start) && (isolated_at == 0U)) {
                *pulses += 1U;
            }
        }
        plant_step(p, on, mask, k);
    }
    return isolated_at;
}

// FINAL's pulses: three hours without a fault, no detection; every stuck-off thruster isolated, the
// right one, within 60 s for thrusters 0-3 (17 % duty) and within 150 s for 4-15 (5 %: about 8 of
// their pulses, docs/fdir.md); every thruster at 30 % within 300 s; at 90 % none.
static void test_final_like_short_pulses(void)
{
    cfg = gnc_fdir_config_default();
    plant_t p;
    uint32_t pulses = 0U;
    plant_init(&p, FAULT_NONE, 0U, 1.0, UINT32_MAX, 0x2468ACE013579BDFULL);
    (void)run_final_pulses(&p, 21600U, &pulses);
    gnc_fdir_counters_t c = gnc_fdir_counters(&st);
    CHECK(c.detections == 0U && c.max_stat < cfg.threshold_chi2 && c.max_cusum < cfg.cusum_threshold &&
          c.max_window < cfg.window_threshold_chi2);
    const double chi2_axis = c.chi2_sum / (double)c.chi2_axes;
    CHECK(chi2_axis < 1.0);
    printf("fdir: FINAL's pulses, 3 h without a fault: largest window statistic %.1f (threshold %.1f), CUSUM %.1f "
           "(threshold %.1f), residual energy %.2f of the model\n",
           c.max_window, cfg.window_threshold_chi2, c.max_cusum, cfg.cusum_threshold, chi2_axis);
    uint32_t worst[2] = {0U, 0U};
    uint32_t most_pulses[2] = {0U, 0U};
    uint32_t worst_deg = 0U;
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        const unsigned grp = (j < 4U) ? 0U : 1U;
        plant_init(&p, FAULT_OFF, j, 0.0, 200U, 0x0F1E2D3C4B5A6978ULL + j);
        uint32_t at = run_final_pulses(&p, 200U + 600U, &pulses);
        CHECK(st.iso_mask == (uint16_t)(1U << j) && st.last_kind == (uint8_t)GNC_FDIR_STUCK_OFF && at >= 1U);
        CHECK((double)at * T_S <= ((grp == 0U) ? 60.0 : 150.0));
        worst[grp] = (at > worst[grp]) ? at : worst[grp];
        most_pulses[grp] = (pulses > most_pulses[grp]) ? pulses : most_pulses[grp];
        plant_init(&p, FAULT_FACTOR, j, 0.3, 200U, 0x1F2E3D4C5B6A7988ULL + j);
        at = run_final_pulses(&p, 200U + 600U, &pulses);
        CHECK(st.iso_mask == (uint16_t)(1U << j) && at >= 1U && (double)at * T_S <= 300.0);
        worst_deg = (at > worst_deg) ? at : worst_deg;
        plant_init(&p, FAULT_FACTOR, j, 0.9, 200U, 0x2F3E4D5C6B7A8998ULL + j);
        (void)run_final_pulses(&p, 200U + 600U, &pulses);
        CHECK(st.iso_mask == 0U);
    }
    printf("fdir: FINAL's pulses, stuck-off: thrusters 0-3 isolated within %.1f s (at most %u of their pulses), "
           "4-15 within %.1f s (%u pulses); at 30 %% within %.1f s; at 90 %% none\n",
           (double)worst[0] * T_S, (unsigned)most_pulses[0], (double)worst[1] * T_S, (unsigned)most_pulses[1],
           (double)worst_deg * T_S);
}

static void test_stuck_on_isolated_within_5_s(void)
{
    cfg = gnc_fdir_config_default();
    uint32_t worst = 0U;
    unsigned swaps = 0U;
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        plant_t p;
        plant_init(&p, FAULT_ON, j, 1.0, 200U, 0xABCDEF0123456789ULL + j);
        const run_t r = run(&p, 600U);
        CHECK(r.mask == (uint16_t)(1U << j));
        CHECK(r.isolated_at >= 1U && (double)r.isolated_at * T_S <= 5.0);
        CHECK(r.max_rate < 0.1 && gnc_v3_norm(p.w) < 0.03);  // no spin-up: the valve closes, the damper recovers
        worst = (r.isolated_at > worst) ? r.isolated_at : worst;
        swaps += gnc_fdir_counters(&st).swaps;
    }
    printf("fdir: stuck-on, all 16 thrusters: isolated within %.1f s (worst), %u revised isolations in all\n",
           (double)worst * T_S, swaps);
}

static void test_stuck_off_and_degraded(void)
{
    cfg = gnc_fdir_config_default();
    uint32_t worst = 0U;
    for (unsigned j = 0U; j < GNC_ALLOC_THRUSTERS; j++) {
        plant_t p;
        plant_init(&p, FAULT_OFF, j, 0.0, 200U, 0x0F0F0F0F12345678ULL + j);
        const run_t r = run(&p, 2400U);
        CHECK(r.mask == (uint16_t)(1U << j) && r.isolated_at >= 1U);
        worst = (r.isolated_at > worst) ? r.isolated_at : worst;
    }
    printf("fdir: stuck-off, all 16 thrusters: isolated within %.1f s (worst)\n", (double)worst * T_S);
    plant_t p;
    plant_init(&p, FAULT_FACTOR, 5U, 0.3, 200U, 0x5555AAAA5555AAAAULL);  // 30 % of its thrust
    run_t r = run(&p, 1400U);
    CHECK(r.mask == (uint16_t)(1U << 5U));
    plant_init(&p, FAULT_FACTOR, 5U, 0.9, 200U, 0x5555AAAA5555AAAAULL);  // 90 %: within what the allocation absorbs
    r = run(&p, 1400U);
    CHECK(r.mask == 0U);
}

static void test_tables_follow_the_mask(void)
{
    CHECK(gnc_fdir_table(0U) != NULL && gnc_fdir_table(0U)->pos[3][0] == gnc_alloc_flight_table()->pos[3][0]);
    for (unsigned f = 0U; f < GNC_ALLOC_THRUSTERS; f++) {
        const gnc_alloc_table_t *t = gnc_fdir_table((uint16_t)(1U << f));
        CHECK(t != NULL);
        double col = 0.0;
        for (unsigned i = 0U; i < GNC_ALLOC_DOF; i++) {
            col += t->pos[i][f] + t->neg[i][f];
        }
        CHECK(col == 0.0);  // the isolated thruster is never commanded
    }
    CHECK(gnc_fdir_table(0x0003U) == NULL);
    gnc_fdir_config_t c = gnc_fdir_config_default();
    c.window_cycles = GNC_FDIR_WINDOW_MAX + 1U;
    CHECK(!gnc_fdir_config_ok(&c));
    c = gnc_fdir_config_default();
    c.gyro_sigma_radps = 0.0;
    CHECK(!gnc_fdir_config_ok(&c));
}

void suite_fdir(void)
{
    RUN_TEST(test_no_false_alarm);
    RUN_TEST(test_stuck_on_isolated_within_5_s);
    RUN_TEST(test_stuck_off_and_degraded);
    RUN_TEST(test_final_like_short_pulses);
    RUN_TEST(test_tables_follow_the_mask);
}
