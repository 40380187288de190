// Unit tests: FINAL's gate, closing and berthing decision (gnc/berth.h): the sequence, the contact
// indication, the estimate fallback, the margins and the probability they stand for.
#include <math.h>
#include <string.h>

#include "check.h"
#include "gnc/berth.h"

void suite_berth(void);

static const double DEG = 3.14159265358979323846 / 180.0;
static const double SIGMA_ATT = 0.276 * 3.14159265358979323846 / 180.0;    // target filter, steady state
static const double SIGMA_RATE = 0.0108 * 3.14159265358979323846 / 180.0;  // (gnc/target_att.h defaults)

// Deterministic uniform (0, 1) (64-bit LCG, Knuth's constants).
static double uniform(unsigned long long *s)
{
    *s = (*s * 6364136223846793005ULL) + 1442695040888963407ULL;
    return ((double)(*s >> 11) + 0.5) / 9007199254740992.0;
}

static double gauss(unsigned long long *s)
{
    const double u = uniform(s);
    const double v = uniform(s);
    return sqrt(-2.0 * log(u)) * cos(2.0 * 3.14159265358979323846 * v);
}

// The estimate `x` m before the berthing point on the docking axis, at rest, tracking errors given.
static gnc_berth_input_t at(double x, double att_deg, double rate_dps)
{
    gnc_berth_input_t in;
    memset(&in, 0, sizeof in);
    in.rel_t_m[0] = -x;
    in.att_err_rad = att_deg * DEG;
    in.rate_err_radps = rate_dps * DEG;
    in.tgt_sigma_rad = SIGMA_ATT;
    in.tgt_sigma_radps = SIGMA_RATE;
    in.tgt_valid = true;
    return in;
}

static void test_defaults_and_limits(void)
{
    const gnc_berth_config_t c = gnc_berth_config_default(0.5);
    CHECK(gnc_berth_config_ok(&c));
    CHECK(c.gate_dwell_cycles == 2U && c.berth_dwell_cycles == 6U);  // 1 s and 3 s at 2 Hz
    // The limits at the filter's steady-state sigma: 1 - 2.9 x 0.276 = 0.20 deg, 0.05 - 2.9 x 0.0108.
    CHECK_NEAR(gnc_berth_limit(c.att_tol_rad, c.margin_k, SIGMA_ATT) / DEG, 0.200, 0.001);
    CHECK_NEAR(gnc_berth_limit(c.rate_tol_radps, c.margin_k, SIGMA_RATE) / DEG, 0.0187, 0.0001);
    gnc_berth_config_t bad = c;
    bad.commit_m = c.gate_standoff_m;  // the commit zone must lie inside the gate
    CHECK(!gnc_berth_config_ok(&bad));
    bad = c;
    bad.pause_k = c.margin_k + 0.1;  // pausing cannot be stricter than starting
    CHECK(!gnc_berth_config_ok(&bad));
    bad = c;
    bad.close_speed_mps = NAN;
    CHECK(!gnc_berth_config_ok(&bad));
    CHECK(!gnc_berth_config_ok(NULL));
}

// The margin's meaning: a tracking error AT the attitude limit plus the estimate's 3-D Gaussian error
// (sigma per axis, random direction) leaves the 1 deg criterion with probability ~1 %; no tracking
// error: the estimate alone, ~0.5 %.
static void test_margin_is_one_percent_at_the_limit(void)
{
    const gnc_berth_config_t c = gnc_berth_config_default(0.5);
    const double lim = gnc_berth_limit(c.att_tol_rad, c.margin_k, SIGMA_ATT);
    unsigned long long s = 12345ULL;
    const unsigned n = 40000U;
    unsigned out_at_limit = 0U;
    unsigned out_zero = 0U;
    for (unsigned i = 0U; i < n; i++) {
        double d[3] = {gauss(&s), gauss(&s), gauss(&s)};
        const double dn = sqrt((d[0] * d[0]) + (d[1] * d[1]) + (d[2] * d[2]));
        const double e[3] = {gauss(&s) * SIGMA_ATT, gauss(&s) * SIGMA_ATT, gauss(&s) * SIGMA_ATT};
        double t2 = 0.0;
        double e2 = 0.0;
        for (unsigned k = 0U; k < 3U; k++) {
            const double v = e[k] + (lim * d[k] / dn);
            t2 += v * v;
            e2 += e[k] * e[k];
        }
        out_at_limit += (sqrt(t2) > c.att_tol_rad) ? 1U : 0U;
        out_zero += (sqrt(e2) > c.att_tol_rad) ? 1U : 0U;
    }
    const double p_limit = (double)out_at_limit / (double)n;
    const double p_zero = (double)out_zero / (double)n;
    CHECK(p_limit > 0.006 && p_limit < 0.016);
    CHECK(p_zero > 0.002 && p_zero < 0.009);
}

static void test_gate_needs_dwell_then_closes(void)
{
    const gnc_berth_config_t c = gnc_berth_config_default(0.5);
    gnc_berth_state_t st;
    gnc_berth_output_t out;
    gnc_berth_reset(&c, &st);
    gnc_berth_input_t in = at(1.0, 0.05, 0.005);  // far from the gate: approach, regulation point at the gate
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.phase == GNC_BERTH_APPROACH && out.standoff_m == c.gate_standoff_m && out.ref_speed_mps == 0.0);
    in = at(c.gate_standoff_m, 0.4, 0.005);  // at the gate, 0.4 deg (outside the 0.2 deg margin limit,
    gnc_berth_update(&c, &st, &in, &out);     // inside the 1-sigma hold limit): one cycle is not enough
    CHECK(out.phase == GNC_BERTH_APPROACH && !out.inside);
    in.att_err_rad = 0.8 * DEG;  // one cycle beyond criterion - 1 sigma (0.72 deg): the dwell starts again
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.phase == GNC_BERTH_APPROACH);
    in.att_err_rad = 0.05 * DEG;
    for (uint32_t k = 0U; k + 1U < c.gate_dwell_cycles; k++) {
        gnc_berth_update(&c, &st, &in, &out);
        CHECK(out.phase == GNC_BERTH_APPROACH);
    }
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.phase == GNC_BERTH_CLOSING);
    CHECK(st.counters.gate_cycles == c.gate_dwell_cycles + 3U);
    // Moving: the closing speed toward the target.
    in = at(c.gate_standoff_m - 0.01, 0.05, 0.005);
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.phase == GNC_BERTH_CLOSING && out.ref_speed_mps == c.close_speed_mps && !out.berthed && !out.stop);
}

static void test_gate_shut_without_a_good_estimate(void)
{
    const gnc_berth_config_t c = gnc_berth_config_default(0.5);
    gnc_berth_state_t st;
    gnc_berth_output_t out;
    gnc_berth_reset(&c, &st);
    gnc_berth_input_t in = at(c.gate_standoff_m, 0.0, 0.0);
    in.tgt_valid = false;  // no target estimate: the limits are 0, nothing is inside
    for (unsigned k = 0U; k < 20U; k++) {
        gnc_berth_update(&c, &st, &in, &out);
    }
    CHECK(out.phase == GNC_BERTH_APPROACH && out.att_limit_rad == 0.0 && !out.inside);
    in.tgt_valid = true;
    in.tgt_sigma_rad = 1.1 * DEG;  // an estimate too uncertain for the criterion: limits < 0
    for (unsigned k = 0U; k < 20U; k++) {
        gnc_berth_update(&c, &st, &in, &out);
    }
    CHECK(out.phase == GNC_BERTH_APPROACH && out.att_limit_rad < 0.0);
    gnc_berth_reset(&c, &st);
    in = at(c.gate_standoff_m, 0.0, 0.0);
    in.rel_dot_t_mps[0] = 0.003;  // still moving faster than the gate's 2 mm/s
    for (unsigned k = 0U; k < 20U; k++) {
        gnc_berth_update(&c, &st, &in, &out);
    }
    CHECK(out.phase == GNC_BERTH_APPROACH);
    gnc_berth_reset(&c, &st);
    in = at(c.gate_standoff_m, 0.0, 0.0);
    in.rel_t_m[1] = 0.06;  // 6 cm off the axis
    for (unsigned k = 0U; k < 20U; k++) {
        gnc_berth_update(&c, &st, &in, &out);
    }
    CHECK(out.phase == GNC_BERTH_APPROACH);
    in.att_err_rad = NAN;  // a non-finite error is never inside
    in.rel_t_m[1] = 0.0;
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(!out.inside);
}

static void to_closing(const gnc_berth_config_t *c, gnc_berth_state_t *st)
{
    gnc_berth_output_t out;
    gnc_berth_reset(c, st);
    const gnc_berth_input_t in = at(c->gate_standoff_m, 0.0, 0.0);
    for (uint32_t k = 0U; k < c->gate_dwell_cycles; k++) {
        gnc_berth_update(c, st, &in, &out);
    }
    CHECK(out.phase == GNC_BERTH_CLOSING);
}

static void test_closing_pauses_except_in_the_commit_zone(void)
{
    const gnc_berth_config_t c = gnc_berth_config_default(0.5);
    gnc_berth_state_t st;
    gnc_berth_output_t out;
    to_closing(&c, &st);
    // Outside the gate's limit but inside the pause limit (criterion - 1 sigma): goes on.
    gnc_berth_input_t in = at(0.07, 0.4, 0.03);
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.ref_speed_mps == c.close_speed_mps && !out.inside);
    // Beyond the pause limit before the commit zone: holds.
    in = at(0.07, 0.8, 0.01);
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.ref_speed_mps == 0.0 && st.counters.paused_cycles == 1U);
    in = at(0.07, 0.1, 0.045);
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.ref_speed_mps == 0.0 && st.counters.paused_cycles == 2U);
    // Inside the commit zone (nearer than the navigation knows where contact is): goes on regardless.
    in = at(c.commit_m - 0.005, 0.8, 0.045);
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.ref_speed_mps == c.close_speed_mps && out.phase == GNC_BERTH_CLOSING);
}

static void test_contact_indication_berths_at_once(void)
{
    const gnc_berth_config_t c = gnc_berth_config_default(0.5);
    gnc_berth_state_t st;
    gnc_berth_output_t out;
    to_closing(&c, &st);
    gnc_berth_input_t in = at(0.02, 0.9, 0.045);  // whatever the estimate says
    in.contact = true;
    in.contact_valid = false;  // an indication that did not arrive this cycle is not used
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(!out.berthed && !out.stop);
    in.contact_valid = true;
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.berthed && out.stop && out.phase == GNC_BERTH_BERTHED && out.ref_speed_mps == 0.0);
    CHECK(st.counters.by_contact == 1U && st.counters.by_estimate == 0U);
    // Terminal: the next cycles stay berthed (no force, no torque) even without the indication.
    in.contact_valid = false;
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.berthed && out.stop && st.counters.by_contact == 1U);
    // In APPROACH too: the mechanism touched (an early contact), stop pushing.
    gnc_berth_reset(&c, &st);
    in = at(0.5, 0.0, 0.0);
    in.contact = true;
    in.contact_valid = true;
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.berthed && out.stop);
}

static void test_estimate_fallback_needs_port_and_dwell(void)
{
    const gnc_berth_config_t c = gnc_berth_config_default(0.5);
    gnc_berth_state_t st;
    gnc_berth_output_t out;
    to_closing(&c, &st);
    gnc_berth_input_t in = at(0.0, 0.05, 0.005);  // at the port per the estimate, slow, inside
    in.rel_dot_t_mps[0] = 0.004;
    for (uint32_t k = 0U; k + 1U < c.berth_dwell_cycles; k++) {
        gnc_berth_update(&c, &st, &in, &out);
        CHECK(!out.berthed);
    }
    gnc_berth_update(&c, &st, &in, &out);
    CHECK(out.berthed && out.stop && st.counters.by_estimate == 1U);
    // While the mechanism's indication arrives (and says no contact), the estimate at the port does not
    // decide; it does once it puts the chaser past the berthing point by more than its tolerance.
    to_closing(&c, &st);
    in.contact_valid = true;
    in.contact = false;
    for (uint32_t k = 0U; k < (2U * c.berth_dwell_cycles); k++) {
        gnc_berth_update(&c, &st, &in, &out);
        CHECK(!out.berthed);
    }
    in.rel_t_m[0] = c.berth_pos_tol_m + 0.01;   // 6 cm past the berthing point, no contact reported
    for (uint32_t k = 0U; k < c.berth_dwell_cycles; k++) {
        gnc_berth_update(&c, &st, &in, &out);
    }
    CHECK(out.berthed && st.counters.by_estimate == 1U && st.counters.by_contact == 0U);
    // Not with the attitude outside the gate's limit, nor too fast, nor 6 cm away.
    gnc_berth_input_t bad[3] = {at(0.0, 0.3, 0.005), at(0.0, 0.05, 0.005), at(0.06, 0.05, 0.005)};
    bad[1].rel_dot_t_mps[0] = 0.006;
    for (unsigned b = 0U; b < 3U; b++) {
        to_closing(&c, &st);
        for (uint32_t k = 0U; k < (2U * c.berth_dwell_cycles); k++) {
            gnc_berth_update(&c, &st, &bad[b], &out);
        }
        CHECK(!out.berthed);
    }
}

void suite_berth(void)
{
    RUN_TEST(test_defaults_and_limits);
    RUN_TEST(test_margin_is_one_percent_at_the_limit);
    RUN_TEST(test_gate_needs_dwell_then_closes);
    RUN_TEST(test_gate_shut_without_a_good_estimate);
    RUN_TEST(test_closing_pauses_except_in_the_commit_zone);
    RUN_TEST(test_contact_indication_berths_at_once);
    RUN_TEST(test_estimate_fallback_needs_port_and_dwell);
}
