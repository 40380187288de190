// Target attitude estimator: per-axis constant-rate Kalman filter on the WAC (see gnc/target_att.h).
#include "gnc/target_att.h"

#include <math.h>
#include <string.h>

#include "gnc/gnc_assert.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"
#include "vehicle_params.h"

static const double PI = 3.14159265358979323846;

gnc_target_att_config_t gnc_target_att_config_default(double dt_s)
{
    gnc_target_att_config_t c;
    c.dt_s = dt_s;
    c.meas_sigma_rad = (GNC_VEHICLE_WAC_ATTITUDE_MAX_DEG / 3.0) * PI / 180.0;  // the WAC's 5 deg bound as 3 sigma
    c.dcam_sigma_rad = GNC_VEHICLE_DCAM_ATTITUDE_SIGMA_DEG * PI / 180.0;
    c.accel_psd = 1e-9;
    c.init_rate_sigma_radps = 0.002;
    c.gate_sigma = 4.0;
    c.max_excursion_rad = 10.0 * PI / 180.0;
    c.max_coast_cycles = 20U;
    return c;
}

static bool pos(double v)
{
    return (v > 0.0) && isfinite(v);
}

bool gnc_target_att_config_ok(const gnc_target_att_config_t *cfg)
{
    return (cfg != NULL) && pos(cfg->dt_s) && pos(cfg->meas_sigma_rad) && pos(cfg->dcam_sigma_rad) &&
           (cfg->accel_psd >= 0.0) &&
           isfinite(cfg->accel_psd) && pos(cfg->init_rate_sigma_radps) && pos(cfg->gate_sigma) &&
           pos(cfg->max_excursion_rad) && (cfg->max_excursion_rad < PI) && (cfg->max_coast_cycles >= 1U);
}

void gnc_target_att_reset(gnc_target_att_state_t *st)
{
    GNC_ASSERT(st != NULL);
    (void)memset(st, 0, sizeof(*st));
}

static void restart(const gnc_target_att_config_t *cfg, gnc_target_att_state_t *st, const double z[3], double r)
{
    gnc_v3_copy(z, st->theta);
    gnc_v3_set(st->rate, 0.0, 0.0, 0.0);
    st->p00 = r;
    st->p01 = 0.0;
    st->p11 = cfg->init_rate_sigma_radps * cfg->init_rate_sigma_radps;
    st->running = true;
    st->coast = 0U;
    st->counters.restarts++;
}

// x <- F x, P <- F P F' + Q for F = [1 dt; 0 1] and the white-acceleration Q.
static void predict(const gnc_target_att_config_t *cfg, gnc_target_att_state_t *st)
{
    const double dt = cfg->dt_s;
    const double q = cfg->accel_psd;
    for (size_t i = 0U; i < 3U; i++) {
        st->theta[i] += st->rate[i] * dt;
    }
    const double p00 = st->p00 + (2.0 * dt * st->p01) + (dt * dt * st->p11) + (q * dt * dt * dt / 3.0);
    const double p01 = st->p01 + (dt * st->p11) + (q * dt * dt / 2.0);
    const double p11 = st->p11 + (q * dt);
    st->p00 = p00;
    st->p01 = p01;
    st->p11 = p11;
}

// Measurement z = theta: returns false (nothing changed) if an innovation is outside the gate.
static bool correct(const gnc_target_att_config_t *cfg, gnc_target_att_state_t *st, const double z[3], double r)
{
    const double s = st->p00 + r;
    const double gate = cfg->gate_sigma * sqrt(s);
    double nu[3];
    gnc_v3_sub(z, st->theta, nu);
    if ((fabs(nu[0]) > gate) || (fabs(nu[1]) > gate) || (fabs(nu[2]) > gate)) {
        return false;
    }
    const double k0 = st->p00 / s;
    const double k1 = st->p01 / s;
    for (size_t i = 0U; i < 3U; i++) {
        st->theta[i] += k0 * nu[i];
        st->rate[i] += k1 * nu[i];
    }
    // Joseph-free form is enough here: P stays symmetric by construction (three scalars).
    const double p00 = (1.0 - k0) * st->p00;
    const double p01 = (1.0 - k0) * st->p01;
    const double p11 = st->p11 - (k1 * st->p01);
    st->p00 = p00;
    st->p01 = p01;
    st->p11 = p11;
    return true;
}

// Validates the measurement and converts it to a rotation vector. False if unusable.
static bool measurement(const gnc_target_att_config_t *cfg, const double q_meas[4], double z[3])
{
    double q[4];
    if (!gnc_q_unit(q_meas, 1e-3, q)) {
        return false;
    }
    gnc_q_to_rotvec(q, z);
    return gnc_v3_norm(z) <= cfg->max_excursion_rad;
}

static void fill_output(const gnc_target_att_state_t *st, gnc_target_att_status_t status,
                        gnc_target_att_output_t *out)
{
    out->status = st->running ? status : GNC_TGT_ATT_INVALID;
    out->valid = st->running;
    if (st->running) {
        gnc_q_from_rotvec(st->theta, out->q_t_l);
        gnc_v3_copy(st->rate, out->w_t_l);
        out->sigma_rad = sqrt(fmax(st->p00, 0.0));
        out->sigma_radps = sqrt(fmax(st->p11, 0.0));
    } else {
        gnc_q_identity(out->q_t_l);
        gnc_v3_set(out->w_t_l, 0.0, 0.0, 0.0);
        out->sigma_rad = 0.0;
        out->sigma_radps = 0.0;
    }
}

void gnc_target_att_update(const gnc_target_att_config_t *cfg, gnc_target_att_state_t *st,
                           const gnc_target_att_input_t *in, gnc_target_att_output_t *out)
{
    GNC_ASSERT((st != NULL) && (in != NULL) && (out != NULL));
    GNC_ASSERT(gnc_target_att_config_ok(cfg));
    gnc_target_att_status_t status = GNC_TGT_ATT_PREDICT;
    if (st->running) {
        predict(cfg, st);
        st->coast++;
    }
    if (in->fresh) {
        const double sig = in->dcam ? cfg->dcam_sigma_rad : cfg->meas_sigma_rad;
        const double r = sig * sig;
        double z[3];
        if (!measurement(cfg, in->q_t_l_meas, z)) {
            st->counters.rejected_range++;
            status = GNC_TGT_ATT_REJECTED;
        } else if (!st->running) {
            restart(cfg, st, z, r);
            st->counters.updates++;
            st->counters.dcam_updates += in->dcam ? 1U : 0U;
            status = GNC_TGT_ATT_UPDATED;
        } else if (correct(cfg, st, z, r)) {
            st->coast = 0U;
            st->counters.updates++;
            st->counters.dcam_updates += in->dcam ? 1U : 0U;
            status = GNC_TGT_ATT_UPDATED;
        } else {
            st->counters.rejected_gate++;
            status = GNC_TGT_ATT_REJECTED;
        }
    }
    if (st->running && (st->coast > cfg->max_coast_cycles)) {
        st->running = false;  // stale: the next accepted measurement restarts the filter
    }
    fill_output(st, status, out);
}
