// The last metres of FINAL: gate, closing, berthing decision (see gnc/berth.h).
#include "gnc/berth.h"

#include <math.h>
#include <string.h>

#include "gnc/gnc_assert.h"
#include "gnc/vec3.h"

static const double DEG = 3.14159265358979323846 / 180.0;

gnc_berth_config_t gnc_berth_config_default(double dt_s)
{
    gnc_berth_config_t c;
    (void)memset(&c, 0, sizeof(c));
    c.dt_s = dt_s;
    // The gate is outside the navigation's uncertainty of where contact is (the WAC's 2 % of 3 m per
    // sample, 1-3 cm after the filter: the estimate was 1.7 cm behind the truth at contact in
    // stuck_off_0, up to 3.6 cm ahead in SIL runs), and near enough that the closing lasts ~16 s.
    c.gate_standoff_m = 0.08;
    c.gate_pos_tol_m = 0.05;
    c.gate_vel_tol_mps = 0.002;
    c.gate_dwell_cycles = (uint32_t)floor((1.0 / dt_s) + 0.5);
    // 5 mm/s: the flight's own berthing tolerance, half the 10 mm/s criterion.
    c.close_speed_mps = 0.005;
    // Past the point by more than the estimate-decides overshoot (berth_pos_tol_m) and the navigation's
    // along-axis error: the direction stays within a few degrees of the docking axis to the end.
    c.close_lead_m = 0.10;
    // The last 4 cm (the navigation's along-axis uncertainty): no more holding for the attitude.
    c.commit_m = 0.04;
    c.att_tol_rad = 1.0 * DEG;
    c.rate_tol_radps = 0.05 * DEG;
    c.margin_k = 2.9;
    c.pause_k = 1.0;
    c.berth_pos_tol_m = 0.05;
    c.berth_vel_tol_mps = 0.005;
    c.berth_dwell_cycles = (uint32_t)floor((3.0 / dt_s) + 0.5);
    if (c.gate_dwell_cycles < 1U) {
        c.gate_dwell_cycles = 1U;
        c.berth_dwell_cycles = 1U;
    }
    return c;
}

static bool pos(double v)
{
    return (v > 0.0) && isfinite(v);
}

static bool nonneg(double v)
{
    return (v >= 0.0) && isfinite(v);
}

bool gnc_berth_config_ok(const gnc_berth_config_t *cfg)
{
    return (cfg != NULL) && pos(cfg->dt_s) && pos(cfg->gate_standoff_m) && pos(cfg->gate_pos_tol_m) &&
           pos(cfg->gate_vel_tol_mps) && (cfg->gate_dwell_cycles >= 1U) && pos(cfg->close_speed_mps) && pos(cfg->close_lead_m) &&
           nonneg(cfg->commit_m) && (cfg->commit_m < cfg->gate_standoff_m) &&
           pos(cfg->att_tol_rad) && pos(cfg->rate_tol_radps) && nonneg(cfg->margin_k) &&
           nonneg(cfg->pause_k) && (cfg->pause_k <= cfg->margin_k) &&
           pos(cfg->berth_pos_tol_m) && pos(cfg->berth_vel_tol_mps) && (cfg->berth_dwell_cycles >= 1U);
}

void gnc_berth_reset(const gnc_berth_config_t *cfg, gnc_berth_state_t *st)
{
    GNC_ASSERT((st != NULL) && gnc_berth_config_ok(cfg));
    (void)memset(st, 0, sizeof(*st));
    st->phase = GNC_BERTH_APPROACH;
    st->standoff_m = cfg->gate_standoff_m;
}

double gnc_berth_limit(double criterion, double k, double sigma)
{
    return criterion - (k * sigma);
}

// Distance of the estimate from the regulation point (berthing point + s p, p = -x_t).
static double from_point(const gnc_berth_input_t *in, double s)
{
    const double e[3] = {in->rel_t_m[0] + s, in->rel_t_m[1], in->rel_t_m[2]};
    return gnc_v3_norm(e);
}

static void approach(const gnc_berth_config_t *cfg, gnc_berth_state_t *st, const gnc_berth_input_t *in, bool inside)
{
    st->counters.gate_cycles++;
    const bool at_gate = (from_point(in, st->standoff_m) <= cfg->gate_pos_tol_m) &&
                         (gnc_v3_norm(in->rel_dot_t_mps) <= cfg->gate_vel_tol_mps);
    st->dwell = (at_gate && inside) ? (st->dwell + 1U) : 0U;
    if (st->dwell >= cfg->gate_dwell_cycles) {
        st->phase = GNC_BERTH_CLOSING;
        st->dwell = 0U;
    }
}

// Closing: in at close_speed_mps unless the attitude or rate are outside (then hold: speed 0) before
// the commit distance; returns the commanded closing speed.
static double closing(const gnc_berth_config_t *cfg, gnc_berth_state_t *st, const gnc_berth_input_t *in, bool inside,
                      bool bad)
{
    st->counters.closing_cycles++;
    const double to_go = -in->rel_t_m[0];  // along the docking axis, to the berthing point
    st->standoff_m = fmax(to_go, 0.0);
    const bool move = !bad || (to_go <= cfg->commit_m);
    if (!move) {
        st->counters.paused_cycles++;
    }
    // Without the mechanism's indication: the estimate at the berthing point, attitude and rate
    // inside, held (the rule before the gate existed, with the margins). While the indication arrives,
    // contact is its call: the estimate, 1-3 cm off the truth here, declared BERTHED with the ports still
    // apart in a third of the dispersed runs. It decides then only once it puts the chaser past the
    // berthing point by more than its tolerance (an indication that failed silent).
    const bool estimate_decides = !in->contact_valid || (to_go < -cfg->berth_pos_tol_m);
    // Past the point, the distance from it includes the overshoot itself: the tolerance is on the rest.
    const bool at_port = estimate_decides && (from_point(in, 0.0) <= cfg->berth_pos_tol_m + fmax(-to_go, 0.0)) &&
                         (gnc_v3_norm(in->rel_dot_t_mps) <= cfg->berth_vel_tol_mps) && inside;
    st->dwell = at_port ? (st->dwell + 1U) : 0U;
    return move ? cfg->close_speed_mps : 0.0;
}

void gnc_berth_update(const gnc_berth_config_t *cfg, gnc_berth_state_t *st, const gnc_berth_input_t *in,
                      gnc_berth_output_t *out)
{
    GNC_ASSERT((st != NULL) && (in != NULL) && (out != NULL));
    GNC_ASSERT(gnc_berth_config_ok(cfg));
    (void)memset(out, 0, sizeof(*out));
    const double att_lim = in->tgt_valid ? gnc_berth_limit(cfg->att_tol_rad, cfg->margin_k, in->tgt_sigma_rad) : 0.0;
    const double rate_lim =
        in->tgt_valid ? gnc_berth_limit(cfg->rate_tol_radps, cfg->margin_k, in->tgt_sigma_radps) : 0.0;
    // Non-finite errors fail the comparisons: never inside.
    const bool inside = (in->att_err_rad < att_lim) && (in->rate_err_radps < rate_lim);
    // Closing stops only for a tracking error that alone nearly reaches a criterion (pause_k sigma).
    const double att_pause = in->tgt_valid ? gnc_berth_limit(cfg->att_tol_rad, cfg->pause_k, in->tgt_sigma_rad) : 0.0;
    const double rate_pause =
        in->tgt_valid ? gnc_berth_limit(cfg->rate_tol_radps, cfg->pause_k, in->tgt_sigma_radps) : 0.0;
    const bool bad = !((in->att_err_rad < att_pause) && (in->rate_err_radps < rate_pause));
    double speed = 0.0;
    if (st->phase != GNC_BERTH_BERTHED) {
        if (in->contact_valid && in->contact) {
            st->phase = GNC_BERTH_BERTHED;  // the mechanism touched: whatever the estimate says
            st->counters.by_contact++;
        } else if (st->phase == GNC_BERTH_APPROACH) {
            approach(cfg, st, in, !bad);
        } else {
            speed = closing(cfg, st, in, inside, bad);
            if (st->dwell >= cfg->berth_dwell_cycles) {
                st->phase = GNC_BERTH_BERTHED;
                st->counters.by_estimate++;
            }
        }
    }
    out->phase = st->phase;
    out->standoff_m = st->standoff_m;
    out->ref_speed_mps = speed;
    out->att_limit_rad = att_lim;
    out->rate_limit_radps = rate_lim;
    out->inside = inside;
    out->berthed = st->phase == GNC_BERTH_BERTHED;
    out->stop = out->berthed;
}
