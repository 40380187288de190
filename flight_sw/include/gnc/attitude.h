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
///
/// Phase-plane control with minimum impulses (small errors, `phase_plane` on): near the reference a
/// thruster ACS cannot make the PID's small continuous torques; it makes pulses of at least the valves'
/// minimum on-time t_min. Each body axis is then a double integrator J_i theta'' = N_i driven by
/// impulse bits, and the law works per axis on theta_i = 2 xi_e,i (small angle) and w_i = the rate error:
///   switching function  s_i = theta_i + dt w_i           (the angle one control period ahead)
///   rate limit          |w_i| > 2 dw_i                 -> one minimum pulse against w_i
///   switching line      |s_i| > db and w_i moves away   -> one minimum pulse towards the band
///                       (sign(s_i) w_i > -dw_i / 8: outward, or too slow inward to return by itself)
///   otherwise           no torque (coasting inside the band)
/// A "minimum pulse" is the torque command `pulse_torque_nm[i]` that makes the thrusters the allocation
/// uses for a pure torque about axis i fire exactly t_min in one period; its modelled angular impulse is
/// H_i = eta(t_min) F_pair,i t_min = `impulse_bit_nms[i]`, so dw_i = H_i / J_i. Without a disturbance the
/// limit cycle of a double integrator is then one pulse per half-period: the rate reverses from
/// -dw/2 to +dw/2 at each edge, half-period 4 db / dw, amplitude db (+ at most dw/2 dt of sampling).
/// A constant disturbance torque d gives the one-sided cycle: one pulse per period J dw / d at one edge.
/// A real impulse up to twice H (an ideal valve with eta = 1 against the modelled 0.61) still gives one
/// pulse per half-period: the rate alternates between w and dw_real - w.
///
/// Impulse-bit model: sized in `gnc_attitude_default_config` from the generated vehicle data, not
/// tuned: F_pair,i = 1 / max_j LUT[N_i][j] (the full-on torque of the thrusters the flight LUT uses for a
/// pure torque about i, thruster_lut.h), t_min = GNC_VEHICLE_THRUSTER_MIN_ON_S, eta = [B21] eq 26 with the
/// vehicle's c1, c2 (gnc_alloc_efficiency of the flight geometry: 0.61 at 10 ms on, 490 ms off).
/// HERACLES: x 60 N.m (4 tangential thrusters), y and z 30 N.m (2 axial); H = 0.366 / 0.183 / 0.183 N.m.s,
/// dw = 0.019 / 0.017 / 0.017 deg/s. The model is configuration: the flight is told which thrusters it
/// has (gnc_mission_config_t.thrusters; gnc_attitude_set_thrusters sizes the pulse for them: on ideal
/// valves the same H from a 6.125 ms pulse), and a vehicle with other valves sets impulse_bit_nms. A
/// flight configured for the real valves but flown on ideal ones sees each pulse 1/eta = 1.64 times H;
/// the law tolerates it, as above, but the limit cycle then costs about 1.64^2 times more.
///
/// Dead bands from the pointing requirement of each sensor band ([B21] §5.1; seed notes: FOVs not given,
/// ASSUMPTION: a 1024 px NAC, half field of view phi = 512 ang_px = 25.6 mrad = 1.47 deg). The target must
/// stay in the field with the line-of-sight error (3 sigma, NAC lateral error alpha = l / R, [B21] eq 22)
/// and its own half size l / 2R at the band's inner edge R_in; half of what remains is the pointing dead
/// band, the other half the limit-cycle overshoot, the reference's motion between updates and margin:
///   db = (phi - 3 l / R_in - l / (2 R_in)) / 2
///   PROFILE  (ISL + NAC, R_in = isl_min_range 10 km): 0.68 deg
///   POINTING (NAC,       R_in = wac_max_range 1 km):  0.23 deg
///   RELATIVE (WAC): the reference is the estimated target attitude, whose WAC noise is ~0.4 deg (1 sigma):
///            db = 2.5 sigma = 1 deg so the law does not fire on the estimate's noise (the WAC's wide field
///            then keeps the target in view with tens of degrees to spare).
/// Hand-over with hysteresis: the phase plane takes over from the PID when the error angle is below
/// `pp_enter_factor` db and the rate error below `pp_enter_radps`; the PID takes back when the angle
/// exceeds `pp_exit_factor` db or the rate `pp_exit_radps` (slews, reference jumps). Entering clears the
/// PID integral. FINAL does not use this module (the SDRE owns the attitude there).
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
    bool phase_plane;                ///< Minimum-impulse phase-plane law for small errors (file comment).
    double inertia_kgm2[3];          ///< Principal inertia J_i [kg.m^2] (> 0).
    double pulse_torque_nm[3];       ///< Torque command of one minimum pulse per axis in one period [N.m] (> 0).
    double impulse_bit_nms[3];       ///< Modelled angular impulse of that pulse, H_i [N.m.s] (> 0).
    double pp_deadband_rad[3];       ///< Phase-plane dead band per reference (index gnc_attitude_ref_t) [rad] (> 0).
    double pp_enter_factor;          ///< Hand-over to the phase plane below this many dead bands [-] (> 0)...
    double pp_enter_radps;           ///< ...and below this rate error [rad/s] (> 0).
    double pp_exit_factor;           ///< Back to the PID above this many dead bands [-] (> pp_enter_factor)...
    double pp_exit_radps;            ///< ...or above this rate error [rad/s] (> pp_enter_radps).
    /// Outward braking (0 = off, the default): a pulse against the rate error whenever the axis moves
    /// away from the reference faster than this many impulse bits Δω_i, anywhere in the band; bounds
    /// the rate error near that many bits when the reference's own rate wanders (FINAL) [-] (>= 0).
    double pp_outward_factor;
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
    bool phase_plane;    ///< The phase-plane law is in charge (else the PID).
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
    bool pid_only;          ///< The PID this cycle whatever cfg->phase_plane (a mode the caller keeps on it).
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
    bool phase_plane;     ///< The phase-plane law made this cycle's torque.
    int8_t pulse[3];      ///< Phase plane: -1, 0 or +1 minimum pulse per body axis this cycle.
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
/// Phase plane on, sized from the vehicle's real valves (GNC_THRUSTERS_NONIDEAL) and the sensor bands
/// (file comment); hand-over at 2 / 4 dead bands and 0.05 / 0.1 deg/s (above the 2 dw rate limit, so a
/// slew's residual rate is braked by minimum pulses, and far below the PID's slew rates).
void gnc_attitude_default_config(gnc_attitude_config_t *cfg, const double inertia_kgm2[3],
                                 const double torque_max_nm[3], double dt_s);

/// Sizes the minimum pulse (`pulse_torque_nm`, `impulse_bit_nms`) for the valves of `model`
/// (gnc_thrusters_t, gnc/alloc.h) at period cfg->dt_s. The law's impulse bit stays the one of the
/// vehicle's real valves, H_i = eta(t_min) F_pair,i t_min (the cycle it is sized and tested for);
/// each model makes it with its own on-time: the smallest whole number of ICD ticks, not below the
/// model's minimum on-time, whose modelled impulse reaches H_i. Real valves: t_min = 10 ms (H as in
/// the file comment); ideal valves (eta = 1, no minimum): 49 ticks = 6.125 ms, H 0.5 % above the real
/// one. Returns false (cfg unchanged) for an unknown model or a period not above two ticks.
bool gnc_attitude_set_thrusters(gnc_attitude_config_t *cfg, uint32_t model);

/// The phase-plane dead band of reference `ref` derived from the pointing requirement of its sensor band
/// (file comment) [rad].
double gnc_attitude_band_deadband(gnc_attitude_ref_t ref);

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
