/// @file attitude.h
/// Quaternion PID target pointing ([B21] eqs 39-41 with the singularity fix of seed notes G22).
///
/// Desired attitude: q_d/l is the minimal rotation taking the LVLH x axis i_L onto the line of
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
} gnc_attitude_config_t;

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
} gnc_attitude_status_t;

/// Outputs of one cycle.
typedef struct {
    double torque_nm[3];  ///< Commanded torque, body axes, after saturation [N.m].
    double q_e[4];        ///< Error quaternion q_d/l* (x) q_c/l, eta >= 0 (identity if NO_ATTITUDE).
    double q_d_l[4];      ///< Desired attitude used.
    double w_d_l[3];      ///< Desired rate w.r.t. LVLH in body axes [rad/s].
    bool saturated;       ///< The torque was scaled down this cycle.
    gnc_attitude_status_t status;
} gnc_attitude_output_t;

/// Default tuning for a rigid body of principal inertia `inertia_kgm2` [kg.m^2] at period dt_s:
/// closed-loop triple pole at -0.3 rad/s on each axis for the small-angle model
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

/// Clears the integral and sets the held desired attitude to the identity.
void gnc_attitude_reset(gnc_attitude_state_t *state);

/// One control period. `cfg` must satisfy `gnc_attitude_config_ok` (asserted).
void gnc_attitude_update(const gnc_attitude_config_t *cfg, gnc_attitude_state_t *state,
                         const gnc_attitude_input_t *in, gnc_attitude_output_t *out);

#endif
