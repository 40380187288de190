/// @file cam.h
/// Collision avoidance manoeuvre (CAM): the burn SAFE makes on entry, chosen on board so that the
/// free drift after it stays outside the keep-out sphere for the check horizon (24 h by default)
/// with no further thrust (docs/fdir.md derives the margins).
///
/// Candidates: a velocity v = s d after the burn (dv = v - rho_dot, executed as a finite burn by
/// the guidance), for the speeds s in `speed_mps` and the directions, in order of preference:
///   -V-bar (-x: the approach axis of the glideslope and the final approach, so in the corridor the
///   CAM retreats along it), the line of sight away from the target (rho / |rho|), -R-bar, +R-bar,
///   -H-bar, +H-bar, +V-bar. Only directions that open the range (rho . d > 0) are candidates.
/// Check of one candidate, from the estimate x = [rho, rho_dot] and its covariance diagonal:
///   the drift x(t) = Phi(t) [rho; v] with the ELERM state matrix A of the current ephemeris held
///   over the horizon (gnc_nav_elerm_matrix; the double integrator without an ephemeris), Phi of
///   one step h = step_s built as (gnc_nav_discretise(A, h/32))^32 by squaring (|A| h/32 < 0.01 at
///   perilune), the first step sampled in 8 parts of h/8 (near the target the chord margin is small) and accumulated step by step;
///   the uncertainty radius m(t) = sigma_k (|Phi_rr(t)| sigma_pos + |Phi_rv(t)| sigma_vel), |M| the
///   bound sqrt(||M||_1 ||M||_inf) of the spectral norm,
///   sigma_pos = sqrt(P_xx + P_yy + P_zz), sigma_vel = sqrt(P_vxvx + P_vyvy + P_vzvz) +
///   burn_sigma_frac |dv| (the burn's execution error), a bound on what the true drift may differ;
///   the finite burn displaces the start from the impulsive one by at most |dv| t_burn / 2
///   (t_burn = max|dv_i| / accel_max), added to the margin;
///   between two samples the arc leaves the chord by at most h^2/8 max|rho''|, bounded by
///   2 (h^2/8) (|A_rr| r_max + |A_rv| |chord|/h) (factor 2: the endpoints stand for the arc);
///   each chord's distance to the target centre minus these margins (the uncertainty radius taken
///   at the chord's nearest point, linear in time over the step: Phi_rv ~ t I to first order) is its
///   clearance to the sphere.
///   A candidate passes when the range grows every step until the trajectory is out of the sphere
///   (plus margins) for the first time, within exit_max_s, and no later chord comes back in before
///   the horizon. The first passing candidate wins, slower speeds first, then the directions in the
///   order above (in the corridor: straight back along the approach axis); if
///   none passes, the one with the largest clearance is returned with `proven` false (counted by
///   the caller: no passively safe burn was found).
/// Cost: horizon / step steps of one 6 x 6 product and the candidates' chords; with the defaults
/// (144 steps, at most 14 candidates) below 0.5 M instructions, once per SAFE entry (docs/fdir.md).
#ifndef GNC_CAM_H
#define GNC_CAM_H

#include <stdbool.h>
#include <stdint.h>

#define GNC_CAM_SPEEDS 2U      ///< candidate speeds after the burn
#define GNC_CAM_DIRECTIONS 7U  ///< candidate directions (file comment)
#define GNC_CAM_STEPS_MAX 2048U ///< bound on horizon_s / step_s
#define GNC_CAM_SQUARINGS_MAX 30U ///< bound on the squarings of gnc_cam_transition

/// Configuration. SI units, LVLH.
typedef struct {
    double horizon_s;                  ///< passive-safety horizon [s]
    double step_s;                     ///< propagation and check step [s]
    double exit_max_s;                 ///< the trajectory must leave the sphere within this time [s]
    double speed_mps[GNC_CAM_SPEEDS];  ///< candidate speeds after the burn, increasing [m/s]
    double sigma_k;                    ///< uncertainty radius in standard deviations [-]
    double burn_sigma_frac;            ///< 1-sigma relative error of the executed dv [-]
    double accel_max_mps2;             ///< acceleration of the finite burn [m/s^2]
    double hold_range_m;               ///< after the burn, hold at the first point beyond this range [m]
} gnc_cam_config_t;

/// Inputs: the estimate (the last good one propagated when no measurement is fused) and the model.
typedef struct {
    double x[6];          ///< [rho m, rho_dot m/s], LVLH
    double p_diag[6];     ///< covariance diagonal [m^2, m^2/s^2]
    double a[36];         ///< ELERM state matrix (row-major) of the current ephemeris
    double keepout_m;     ///< keep-out sphere radius about the target centre [m]
} gnc_cam_input_t;

/// The chosen burn.
typedef struct {
    double dv_mps[3];     ///< velocity change, LVLH [m/s]
    double v_mps[3];      ///< velocity after the burn [m/s]
    uint32_t candidate;   ///< index: speed * GNC_CAM_DIRECTIONS + direction
    uint32_t passing;     ///< candidates that passed the check
    double clearance_m;   ///< smallest clearance of the chosen candidate over the horizon [m]
    double t_closest_s;   ///< time of that clearance after the burn [s]
    bool proven;          ///< the chosen candidate passed the check
    bool valid;           ///< an estimate and a candidate existed (false: no burn)
} gnc_cam_output_t;

/// The transition matrix exp(A tau) of a state matrix A held constant (6 x 6, row-major), by scaling
/// and squaring: Phi = (gnc_nav_discretise(A, tau / 2^squarings))^(2^squarings). The check's own
/// propagation (one step h: tau = h / 8, 2 squarings, then 3 more; sub-steps of h / 32), shared with
/// the mid-course corrections of the guidance (gnc/guidance.h). The third-order series is exact to
/// rounding while the sub-step stays below ~20 s on the NRHO. squarings <= GNC_CAM_SQUARINGS_MAX.
void gnc_cam_transition(const double a[36], double tau_s, uint32_t squarings, double phi[36]);

/// phi <- phi^(2^times) (6 x 6, row-major): `times` squarings, one 6 x 6 product each.
void gnc_cam_square(double phi[36], uint32_t times);

/// Defaults: 24 h, 600 s steps, exit within 1800 s, speeds 0.1 and 0.2 m/s (the mission sets the
/// guidance's retreat speed and twice it), 3 sigma, 5 % burn error (a CAM burn is long pulses: eq 27
/// gives <= 1.3 % at 250 ms and the eq 26 efficiency is within 5 % of 1 there; docs/fdir.md),
/// 0.02 m/s^2 (the mission sets the guidance's burn acceleration), hold beyond 100 m (HP3's range).
gnc_cam_config_t gnc_cam_config_default(void);

/// True if every field is finite and in range (horizon / step <= GNC_CAM_STEPS_MAX, speeds > 0).
bool gnc_cam_config_ok(const gnc_cam_config_t *cfg);

/// Chooses the burn (file comment). Deterministic, no allocation; `cfg` must pass gnc_cam_config_ok.
void gnc_cam_plan(const gnc_cam_config_t *cfg, const gnc_cam_input_t *in, gnc_cam_output_t *out);

/// The clearance of one drift from (rho, v) with the model and margins of gnc_cam_plan, for the
/// given dv magnitude (used for the margins only). Returns the smallest clearance [m] (negative: it
/// enters the sphere), and via `passes` whether it meets the rule; `t_closest_s` may be NULL.
double gnc_cam_clearance(const gnc_cam_config_t *cfg, const gnc_cam_input_t *in, const double v_mps[3],
                         bool *passes, double *t_closest_s);

#endif
