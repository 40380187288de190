/// @file mission_harness.h
/// Test harness for the guidance and mission tests: the ELERM of the ground simulator as truth.
///
/// The state matrix A(t) is the ground simulator's (mission_golden.h, mg_a_ref, every 300 s from
/// MG_LEG_EPOCH_S), linearly interpolated in time; the relative state is integrated with RK4 at the
/// control period, the commanded acceleration held over each period (a zero-order hold, as the
/// thrusters deliver it on average). Also the ephemeris at any time (same interpolation) and a
/// deterministic noise source (xorshift64 + Box-Muller) for measurement noise.
#ifndef MISSION_HARNESS_H
#define MISSION_HARNESS_H

#include <math.h>
#include <stdint.h>

#include "data/mission_golden.h"
#include "gnc/nav.h"

/// Interpolation weight and index of time t (s after the scenario epoch), clamped to the table.
static inline double mh_index(double t_s, unsigned *i)
{
    double s = (t_s - MG_LEG_EPOCH_S) / MG_EPH_STEP_S;
    s = (s < 0.0) ? 0.0 : s;
    const double last = (double)(MG_EPH_COUNT - 2U);
    if (s > last) {
        *i = MG_EPH_COUNT - 2U;
        return 1.0;
    }
    *i = (unsigned)s;
    return s - (double)*i;
}

static inline void mh_a(double t_s, double a[36])
{
    unsigned i;
    const double w = mh_index(t_s, &i);
    for (unsigned k = 0U; k < 36U; k++) {
        a[k] = (1.0 - w) * mg_a_ref[i][k] + w * mg_a_ref[i + 1U][k];
    }
}

static inline void mh_ephem(double t_s, gnc_ephem_t *e)
{
    unsigned i;
    const double w = mh_index(t_s, &i);
    double v[12];
    for (unsigned k = 0U; k < 12U; k++) {
        v[k] = (1.0 - w) * mg_ephem[i][k] + w * mg_ephem[i + 1U][k];
    }
    for (unsigned k = 0U; k < 3U; k++) {
        e->omega_li_radps[k] = v[k];
        e->omega_li_dot_radps2[k] = v[3U + k];
        e->r_target_moon_m[k] = v[6U + k];
        e->r_earth_moon_m[k] = v[9U + k];
    }
}

static inline void mh_rhs(double t_s, const double x[6], const double u[3], double dx[6])
{
    double a[36];
    mh_a(t_s, a);
    for (unsigned i = 0U; i < 6U; i++) {
        double s = 0.0;
        for (unsigned j = 0U; j < 6U; j++) {
            s += a[i * 6U + j] * x[j];
        }
        dx[i] = s + ((i >= 3U) ? u[i - 3U] : 0.0);
    }
}

/// One RK4 step of length h from t with the acceleration u held.
static inline void mh_step(double t_s, double h, const double u[3], double x[6])
{
    double k1[6], k2[6], k3[6], k4[6], y[6];
    mh_rhs(t_s, x, u, k1);
    for (unsigned i = 0U; i < 6U; i++) {
        y[i] = x[i] + 0.5 * h * k1[i];
    }
    mh_rhs(t_s + 0.5 * h, y, u, k2);
    for (unsigned i = 0U; i < 6U; i++) {
        y[i] = x[i] + 0.5 * h * k2[i];
    }
    mh_rhs(t_s + 0.5 * h, y, u, k3);
    for (unsigned i = 0U; i < 6U; i++) {
        y[i] = x[i] + h * k3[i];
    }
    mh_rhs(t_s + h, y, u, k4);
    for (unsigned i = 0U; i < 6U; i++) {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// Deterministic standard normal draws.
typedef struct {
    uint64_t s;
} mh_rng_t;

static inline double mh_uniform(mh_rng_t *r)
{
    r->s ^= r->s << 13;
    r->s ^= r->s >> 7;
    r->s ^= r->s << 17;
    return ((double)(r->s >> 11) + 0.5) / 9007199254740992.0;  // (0, 1)
}

static inline double mh_normal(mh_rng_t *r)
{
    const double u1 = mh_uniform(r);
    const double u2 = mh_uniform(r);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

#endif
