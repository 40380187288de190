// Unit tests: target attitude estimator (gnc/target_att.h) on a 1 deg dead-band limit cycle seen by
// a WAC with up to 5 deg error, its gates, coasting and restart; rotation-vector helpers.
#include <math.h>
#include <string.h>

#include "check.h"
#include "gnc/quat.h"
#include "gnc/target_att.h"
#include "gnc/vec3.h"

void suite_target_att(void);

static const double DEG = 3.14159265358979323846 / 180.0;

// Deterministic uniform [0, 1) (64-bit LCG, Knuth's constants): the test must not depend on libc rand.
static double uniform(unsigned long long *s)
{
    *s = (*s * 6364136223846793005ULL) + 1442695040888963407ULL;
    return (double)(*s >> 11) / 9007199254740992.0;
}

// Triangle wave of amplitude a [rad] and rate w [rad/s] (period 4a/w), value and slope, phase f.
static void tri(double t, double a, double w, double f, double *v, double *dv)
{
    const double p = 4.0 * a / w;
    const double x = fmod((t / p) + f + 0.25, 1.0);
    *v = (x < 0.5) ? (a * ((4.0 * x) - 1.0)) : (a * (3.0 - (4.0 * x)));
    *dv = (x < 0.5) ? w : -w;
}

// WAC-like measurement: the truth turned by an angle uniform in [0, 5 deg] about a random axis.
static void measure(const double theta[3], unsigned long long *seed, double q[4])
{
    double axis[3] = {uniform(seed) - 0.5, uniform(seed) - 0.5, uniform(seed) - 0.5};
    (void)gnc_v3_normalize(axis, 1e-12, axis);
    double qt[4];
    double qe[4];
    gnc_q_from_rotvec(theta, qt);
    gnc_q_from_axis_angle(axis, 5.0 * DEG * uniform(seed), qe);
    gnc_q_mul(qt, qe, q);
}

static void test_rotvec_round_trip(void)
{
    const double v[3] = {0.3, -1.1, 0.7};
    double q[4];
    double back[3];
    gnc_q_from_rotvec(v, q);
    CHECK_NEAR(gnc_q_angle(q), gnc_v3_norm(v), 1e-15);
    gnc_q_to_rotvec(q, back);
    for (unsigned i = 0U; i < 3U; i++) {
        CHECK_NEAR(back[i], v[i], 1e-14);
    }
    const double q_neg[4] = {-q[0], -q[1], -q[2], -q[3]};  // same attitude
    gnc_q_to_rotvec(q_neg, back);
    CHECK_NEAR(back[1], v[1], 1e-14);
    const double tiny[3] = {1e-10, -2e-10, 3e-10};
    gnc_q_from_rotvec(tiny, q);
    gnc_q_to_rotvec(q, back);
    CHECK_NEAR(back[2], tiny[2], 1e-24);
}

static void test_config_checks(void)
{
    gnc_target_att_config_t c = gnc_target_att_config_default(0.5);
    CHECK(gnc_target_att_config_ok(&c));
    c.meas_sigma_rad = 0.0;
    CHECK(!gnc_target_att_config_ok(&c));
    c = gnc_target_att_config_default(0.5);
    c.dcam_sigma_rad = -1.0;
    CHECK(!gnc_target_att_config_ok(&c));
    c = gnc_target_att_config_default(0.5);
    c.max_excursion_rad = 4.0;  // beyond pi
    CHECK(!gnc_target_att_config_ok(&c));
    c = gnc_target_att_config_default(0.5);
    c.max_coast_cycles = 0U;
    CHECK(!gnc_target_att_config_ok(&c));
    CHECK(!gnc_target_att_config_ok(NULL));
}

// Gaussian N(0, 1) from the LCG (Box-Muller).
static double normal(unsigned long long *s)
{
    const double u1 = 1.0 - uniform(s);
    const double u2 = uniform(s);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * 3.14159265358979323846 * u2);
}

// Errors of the estimate after the first 5 min of a 20 min run.
typedef struct {
    double worst_att;
    double worst_rate;
    double rms_att;
    double rms_rate;
    gnc_target_att_output_t last;
} track_errors_t;

// 1 deg, 0.01 deg/s limit cycle (the scenario default) at 2 Hz for 20 min, seen by the WAC (5 deg
// uniform about a random axis) or by the docking camera (Gaussian, its sigma per axis).
static track_errors_t track(const gnc_target_att_config_t *c, gnc_target_att_state_t *st, bool dcam,
                            unsigned long long seed, const double phase[3])
{
    track_errors_t e;
    memset(&e, 0, sizeof e);
    double sum_att = 0.0;
    double sum_rate = 0.0;
    unsigned n = 0U;
    for (unsigned k = 0U; k < 2400U; k++) {
        const double t = 0.5 * (double)k;
        double th[3];
        double w[3];
        for (unsigned i = 0U; i < 3U; i++) {
            tri(t, 1.0 * DEG, 0.01 * DEG, phase[i], &th[i], &w[i]);
        }
        gnc_target_att_input_t in;
        memset(&in, 0, sizeof in);
        if (dcam) {
            double z[3];
            for (unsigned i = 0U; i < 3U; i++) {
                z[i] = th[i] + (c->dcam_sigma_rad * normal(&seed));
            }
            gnc_q_from_rotvec(z, in.q_t_l_meas);
        } else {
            measure(th, &seed, in.q_t_l_meas);
        }
        in.fresh = true;
        in.dcam = dcam;
        gnc_target_att_update(c, st, &in, &e.last);
        CHECK(e.last.valid);
        if (t < 300.0) {
            continue;
        }
        double q_true[4];
        double q_err[4];
        double q_conj[4];
        gnc_q_from_rotvec(th, q_true);
        gnc_q_conj(q_true, q_conj);
        gnc_q_mul(q_conj, e.last.q_t_l, q_err);
        const double e_att = gnc_q_angle(q_err);
        double dw[3];
        gnc_v3_sub(e.last.w_t_l, w, dw);
        const double e_rate = gnc_v3_norm(dw);
        e.worst_att = fmax(e.worst_att, e_att);
        e.worst_rate = fmax(e.worst_rate, e_rate);
        sum_att += e_att * e_att;
        sum_rate += e_rate * e_rate;
        n++;
    }
    e.rms_att = sqrt(sum_att / (double)n);
    e.rms_rate = sqrt(sum_rate / (double)n);
    return e;
}

// Through the WAC: after the first 5 min the estimate is within 1 deg of the truth and its rate
// within 0.05 deg/s (the berthing criteria) at every cycle, and the RMS errors are well inside them.
static void test_tracks_limit_cycle_through_wac_noise(void)
{
    const gnc_target_att_config_t c = gnc_target_att_config_default(0.5);
    gnc_target_att_state_t st;
    gnc_target_att_reset(&st);
    const double phase[3] = {0.0, 0.25, 0.5};
    const track_errors_t e = track(&c, &st, false, 42ULL, phase);
    CHECK(e.worst_att < 1.0 * DEG);
    CHECK(e.worst_rate < 0.05 * DEG);
    CHECK(e.rms_att < 0.6 * DEG);
    CHECK(e.rms_rate < 0.025 * DEG);
    CHECK(st.counters.rejected_gate == 0U);  // the 5 deg bound is inside the 4 sigma gate
    CHECK(st.counters.restarts == 1U && st.counters.dcam_updates == 0U);
}

// Through the docking camera (0.1 deg per axis): tighter than the WAC by the ratio the berthing
// margins need (docs/gnc.md §3.3): within 0.3 deg and 0.03 deg/s at every cycle after 5 min, RMS below
// 0.1 deg and 0.01 deg/s, every update counted as the camera's, and the reported sigma is the camera's
// steady state, not the WAC's.
static void test_tracks_limit_cycle_through_docking_camera(void)
{
    const gnc_target_att_config_t c = gnc_target_att_config_default(0.5);
    gnc_target_att_state_t st;
    gnc_target_att_reset(&st);
    const double phase[3] = {0.1, 0.35, 0.6};
    const track_errors_t e = track(&c, &st, true, 7ULL, phase);
    CHECK(e.worst_att < 0.3 * DEG);
    CHECK(e.worst_rate < 0.03 * DEG);
    CHECK(e.rms_att < 0.1 * DEG);
    CHECK(e.rms_rate < 0.01 * DEG);
    // a rate reversal may leave one innovation outside the 4 sigma gate; the filter never restarts
    CHECK(st.counters.dcam_updates == st.counters.updates && st.counters.rejected_gate <= 2U);
    CHECK(st.counters.updates + st.counters.rejected_gate == 2400U && st.counters.restarts == 1U);
    CHECK(e.last.sigma_rad < 0.05 * DEG && e.last.sigma_radps < 0.01 * DEG);
}

static gnc_target_att_input_t fresh_meas(const double rotvec[3])
{
    gnc_target_att_input_t in;
    memset(&in, 0, sizeof in);
    gnc_q_from_rotvec(rotvec, in.q_t_l_meas);
    in.fresh = true;
    return in;
}

// Rejected measurements change nothing: the state after a rejected one is bit-identical to the
// state after a cycle without a measurement; each kind is counted.
static void test_rejections_leave_the_estimate_untouched(void)
{
    const gnc_target_att_config_t c = gnc_target_att_config_default(0.5);
    gnc_target_att_state_t a;
    gnc_target_att_state_t b;
    gnc_target_att_reset(&a);
    const double small[3] = {0.3 * DEG, -0.2 * DEG, 0.1 * DEG};
    gnc_target_att_output_t out;
    for (unsigned k = 0U; k < 200U; k++) {
        gnc_target_att_input_t in = fresh_meas(small);
        gnc_target_att_update(&c, &a, &in, &out);
    }
    b = a;
    gnc_target_att_input_t none;
    memset(&none, 0, sizeof none);
    gnc_target_att_update(&c, &b, &none, &out);
    CHECK(out.status == GNC_TGT_ATT_PREDICT);

    gnc_target_att_state_t r = a;
    const double jump[3] = {8.0 * DEG, 0.0, 0.0};  // inside the 10 deg excursion, outside the gate
    gnc_target_att_input_t in = fresh_meas(jump);
    gnc_target_att_update(&c, &r, &in, &out);
    CHECK(out.status == GNC_TGT_ATT_REJECTED);
    CHECK(out.valid);
    CHECK(r.counters.rejected_gate == 1U);
    CHECK(memcmp(r.theta, b.theta, sizeof r.theta) == 0 && memcmp(r.rate, b.rate, sizeof r.rate) == 0);

    r = a;
    const double far[3] = {0.0, 0.0, 30.0 * DEG};  // the target is not in its dead band
    in = fresh_meas(far);
    gnc_target_att_update(&c, &r, &in, &out);
    CHECK(r.counters.rejected_range == 1U);
    CHECK(memcmp(r.theta, b.theta, sizeof r.theta) == 0);

    r = a;
    in.q_t_l_meas[0] = NAN;
    gnc_target_att_update(&c, &r, &in, &out);
    CHECK(r.counters.rejected_range == 1U);
    CHECK(isfinite(out.q_t_l[0]) && memcmp(r.theta, b.theta, sizeof r.theta) == 0);

    r = a;
    const double not_unit[4] = {0.9, 0.0, 0.0, 0.0};
    memcpy(in.q_t_l_meas, not_unit, sizeof not_unit);
    gnc_target_att_update(&c, &r, &in, &out);
    CHECK(r.counters.rejected_range == 1U);
}

// Without measurements the estimate coasts max_coast_cycles, then is invalid (identity, zero rate);
// the next accepted measurement restarts it there.
static void test_coast_then_invalid_then_restart(void)
{
    const gnc_target_att_config_t c = gnc_target_att_config_default(0.5);
    gnc_target_att_state_t st;
    gnc_target_att_reset(&st);
    gnc_target_att_output_t out;
    gnc_target_att_input_t none;
    memset(&none, 0, sizeof none);
    gnc_target_att_update(&c, &st, &none, &out);
    CHECK(!out.valid && out.status == GNC_TGT_ATT_INVALID && out.q_t_l[0] == 1.0);
    const double v[3] = {0.5 * DEG, 0.0, 0.0};
    gnc_target_att_input_t in = fresh_meas(v);
    gnc_target_att_update(&c, &st, &in, &out);
    CHECK(out.valid && out.status == GNC_TGT_ATT_UPDATED);
    CHECK_NEAR(gnc_q_angle(out.q_t_l), 0.5 * DEG, 1e-15);
    for (unsigned k = 0U; k < c.max_coast_cycles; k++) {
        gnc_target_att_update(&c, &st, &none, &out);
        CHECK(out.valid);
    }
    CHECK(out.sigma_rad > c.meas_sigma_rad * 0.99);  // the uncertainty grew while coasting
    gnc_target_att_update(&c, &st, &none, &out);
    CHECK(!out.valid && out.status == GNC_TGT_ATT_INVALID);
    CHECK(out.w_t_l[0] == 0.0 && out.q_t_l[0] == 1.0);
    const double v2[3] = {0.0, -0.7 * DEG, 0.0};
    in = fresh_meas(v2);
    gnc_target_att_update(&c, &st, &in, &out);
    CHECK(out.valid && st.counters.restarts == 2U);
    CHECK_NEAR(out.q_t_l[2], sin(-0.35 * DEG), 1e-15);
}

void suite_target_att(void)
{
    RUN_TEST(test_rotvec_round_trip);
    RUN_TEST(test_config_checks);
    RUN_TEST(test_tracks_limit_cycle_through_wac_noise);
    RUN_TEST(test_tracks_limit_cycle_through_docking_camera);
    RUN_TEST(test_rejections_leave_the_estimate_untouched);
    RUN_TEST(test_coast_then_invalid_then_restart);
}
