/// @file attitude.h
/// Quaternion attitude PID with the three references of [B21] §6.2 (eqs 39-41 with the
/// singularity fix of seed notes G22 for target pointing).
///
/// References (`gnc_attitude_ref_t`, scheduled on range by `gnc_attitude_select_ref`):
///   PROFILE  (far, > far_range_m): a user attitude profile, q_d/l given by the caller from Euler
///            angles w.r.t. LVLH (`gnc_attitude_euler321_to_q`); desired rate 0 (LVLH-fixed).
///   POINTING (medium): the camera axis on the line of sight, as below.
///   RELATIVE (close, < close_range_m, target attitude estimated): a user relative attitude q_d/t
///            to the target, q_d/l = q_t/l (x) q_d/t, desired rate = the target's rate.
///
/// Target pointing: q_d/l is the minimal rotation taking the LVLH x axis i_L onto the line of
/// sight l = -rho/|rho| (chaser to target), so the camera axis (body x) points at the target;
/// roll about the line of sight is held at zero. theta = atan2(|i x l|, i.l); if |i x l| < eps
/// the axis is undefined: q_d = identity when l ~ +i, a 180 deg turn about j_L when l ~ -i.
/// Without a usable line of sight (|rho| too small or position invalid) the last desired
/// attitude is held.
///
/// Error and law (all in chaser body axes):
///   q_e = q_d/l* (x) q_c/l, sign fixed so that eta_e >= 0 (shortest way round),
///   w_c/l = w_c/i(gyro) - R_cl w_l/i,   w_d/l = R_cl (l x dl/dt)  (line-of-sight rate feed-forward),
///   N = -Kp xi_e - Kd (w_c/l - w_d/l) - Ki integral(xi_e dt).
/// Dead band (thruster attitude control): while the error angle is below `deadband_rad` and the
/// rate error below `deadband_rate_radps`, the torque is zero and the integral cleared, so sensor and
/// estimate noise do not become pulses; the attitude then drifts inside the band and the law brings it
/// back with minimum impulses (a limit cycle of about the band, instead of firing every cycle).
/// Saturation scales the whole torque vector (direction kept) so that |N_i| <= N_max,i.
/// Anti-windup: the integral grows only while the output is unsaturated and every |xi_e,i| is
/// inside `integral_zone`, and each component is clamped to `integral_max`.
///
/// Basilisk-style module: a config (constant), a state (reset with `gnc_attitude_reset`) and one
/// `gnc_attitude_update` per control period. No clock: dt comes from the config.
#ifndef GNC_ATTITUDE_H
#define GNC_ATTITUDE_H

#include <stdbool.h>
#include <stdint.h>

/// Constant parameters. Units in brackets; xi_e is the vector part of q_e (sin(theta/2) axis) [-].
typedef struct {
    double kp[3];               ///< Proportional gain per body axis [N.m per unit xi_e].
    double kd[3];               ///< Derivative gain [N.m/(rad/s)].
    double ki[3];               ///< Integral gain [N.m/(unit xi_e . s)].
    double torque_max_nm[3];    ///< Torque authority per body axis [N.m] (> 0).
    double integral_max[3];     ///< Clamp of each integral(xi_e dt) component [s] (>= 0).
    double integral_zone;       ///< Integrate only while max |xi_e,i| < this [-] (0 disables the integral).
    double min_range_m;         ///< Below this |rho| the line of sight is not used [m].
    double singular_eps;        ///< |i_L x l| below this counts as parallel [-].
    double dt_s;                ///< Control period [s] (> 0).
    double far_range_m;         ///< PROFILE above this range [m] ([B21] §5.1: the ISL band).
    double close_range_m;       ///< RELATIVE below this range [m] (the WAC band; < far_range_m).
    double ref_hysteresis_m;    ///< A reference is left only this far beyond its boundary [m] (>= 0).
    double deadband_rad;        ///< No torque while the error angle is below this... [rad] (>= 0)
    double deadband_rate_radps; ///< ...and the rate error below this [rad/s] (>= 0; both 0: no dead band).
    double deadband_relative_rad;    ///< The same two with the RELATIVE reference, whose target estimate
    double deadband_relative_radps;  ///< carries the WAC's noise [rad, rad/s] (>= 0).
} gnc_attitude_config_t;

/// The desired attitude the PID tracks ([B21] §6.2).
typedef enum {
    GNC_ATT_REF_POINTING = 0,   ///< Camera axis on the line of sight (eqs 39-41).
    GNC_ATT_REF_PROFILE = 1,    ///< User profile: q_ref = q_d/l, LVLH-fixed.
    GNC_ATT_REF_RELATIVE = 2,   ///< User relative attitude: q_ref = q_d/t, with q_t/l and w_t/l.
    GNC_ATT_REF_COUNT = 3       ///< Number of references (GNC_STATUS.att_ref; checked in io/icd_checks.c).
} gnc_attitude_ref_t;

/// State carried between cycles. All-zero is not valid: use `gnc_attitude_reset`.
typedef struct {
    double integral[3];  ///< integral(xi_e dt) [s].
    double q_d_l[4];     ///< Last desired attitude (held when the line of sight is unusable).
} gnc_attitude_state_t;

/// Inputs of one cycle (measurements already decoded and validity-checked by rx).
typedef struct {
    double rho_m[3];        ///< Chaser CoM w.r.t. target CoM, LVLH axes [m].
    double rho_dot_mps[3];  ///< d(rho)/dt as seen in LVLH, LVLH axes [m/s].
    double q_c_l[4];        ///< Chaser attitude w.r.t. LVLH (unit, eta >= 0).
    double w_c_i[3];        ///< Gyro: chaser rate w.r.t. inertial, body axes [rad/s].
    double w_l_i[3];        ///< LVLH rate w.r.t. inertial, LVLH axes [rad/s] (0 until navigation supplies it).
    gnc_attitude_ref_t ref; ///< Which reference (POINTING uses only rho).
    double q_ref[4];        ///< PROFILE: q_d/l; RELATIVE: q_d/t (unit).
    double q_t_l[4];        ///< RELATIVE: estimated target attitude w.r.t. LVLH (unit).
    double w_t_l[3];        ///< RELATIVE: estimated target rate w.r.t. LVLH, target axes [rad/s].
    bool rho_valid;
    bool rho_dot_valid;
    bool att_valid;
    bool rate_valid;
} gnc_attitude_input_t;

/// Why the torque is what it is.
typedef enum {
    GNC_ATT_OK = 0,          ///< Pointing at the measured line of sight.
    GNC_ATT_HOLD_LOS = 1,    ///< No usable line of sight: holding the last desired attitude.
    GNC_ATT_NO_ATTITUDE = 2, ///< Attitude or rate invalid: zero torque, integral frozen.
    GNC_ATT_BAD_REF = 3,     ///< PROFILE/RELATIVE reference not a unit quaternion: last attitude held.
} gnc_attitude_status_t;

/// Outputs of one cycle.
typedef struct {
    double torque_nm[3];  ///< Commanded torque, body axes, after saturation [N.m].
    double q_e[4];        ///< Error quaternion q_d/l* (x) q_c/l, eta >= 0 (identity if NO_ATTITUDE).
    double q_d_l[4];      ///< Desired attitude used.
    double w_d_l[3];      ///< Desired rate w.r.t. LVLH in body axes [rad/s].
    bool saturated;       ///< The torque was scaled down this cycle.
    bool in_deadband;     ///< Inside the dead band: zero torque this cycle.
    gnc_attitude_status_t status;
} gnc_attitude_output_t;

/// Default tuning for a rigid body of principal inertia `inertia_kgm2` [kg.m^2] at period dt_s:
/// References: far 10 km, close 1 km (the sensor bands of [B21] §5.1), hysteresis 100 m. Dead band
/// 0.25 deg and 0.02 deg/s (about the rate step of a 10 ms pulse pair on the LAE); with the RELATIVE
/// reference 1 deg and 0.04 deg/s, because the target estimate itself carries ~0.4 deg and ~0.016 deg/s
/// (3 axes) of WAC noise, which a tighter band chases (the PID fired on 84 % of the glideslope cycles
/// at 0.25 deg / 0.02 deg/s). SIL, 3 h hold at HP0: 0.30 m/s of thruster delta-v with 0.02 deg/s,
/// 0.61 m/s with 0.04 deg/s. FINAL's attitude is the SDRE's (no dead band).
/// Closed-loop triple pole at -0.3 rad/s on each axis for the small-angle model
/// I theta'' = -Kp theta/2 - Kd theta' - Ki/2 integral(theta), i.e. Kd = 3 p I, Kp = 6 p^2 I,
/// with the integral at 0.3 of its triple-pole value (Ki = 0.6 p^3 I) so it removes bias without
/// overshoot. Rate-loop crossover Kd/I = 0.9 rad/s (0.14 Hz, ~14 % of the 1 Hz Nyquist rate of the
/// 2 Hz PWM). Torque authority `torque_max_nm` [N.m]; integral zone 2 deg; min range 1 m.
void gnc_attitude_default_config(gnc_attitude_config_t *cfg, const double inertia_kgm2[3],
                                 const double torque_max_nm[3], double dt_s);

/// True if every field of the config is usable (finite, gains >= 0, limits > 0, dt > 0).
bool gnc_attitude_config_ok(const gnc_attitude_config_t *cfg);

/// Desired attitude pointing body x along -rho (see the file comment). Returns false (and leaves
/// q_d_l untouched) if |rho| <= min_range_m or rho is not finite.
bool gnc_attitude_pointing(const double rho_m[3], double min_range_m, double singular_eps, double q_d_l[4]);

/// Range schedule of the reference with hysteresis: RELATIVE if the target attitude is known and
/// range < close_range_m, PROFILE if range > far_range_m, POINTING otherwise; `prev` keeps its
/// reference until the range is `ref_hysteresis_m` beyond the boundary. A non-finite range keeps prev
/// (RELATIVE falls back to POINTING without the target attitude).
gnc_attitude_ref_t gnc_attitude_select_ref(const gnc_attitude_config_t *cfg, gnc_attitude_ref_t prev, double range_m,
                                           bool target_valid);

/// q_x/y of the 3-2-1 Euler angles e = [phi (about x), theta (about y), psi (about z)] [rad]:
/// R_xy = R1(phi) R2(theta) R3(psi) ([B21] (12)), i.e. rotate about z by psi, then y, then x.
void gnc_attitude_euler321_to_q(const double e_rad[3], double q[4]);

/// Inverse of gnc_attitude_euler321_to_q: phi, psi in (-pi, pi], theta in [-pi/2, pi/2].
void gnc_attitude_q_to_euler321(const double q[4], double e_rad[3]);

/// Clears the integral and sets the held desired attitude to the identity.
void gnc_attitude_reset(gnc_attitude_state_t *state);

/// One control period. `cfg` must satisfy `gnc_attitude_config_ok` (asserted).
void gnc_attitude_update(const gnc_attitude_config_t *cfg, gnc_attitude_state_t *state,
                         const gnc_attitude_input_t *in, gnc_attitude_output_t *out);

#endif
