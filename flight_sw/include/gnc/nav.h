/// @file nav.h
/// Relative navigation: measurement validation and a fixed-size Kalman filter on the
/// translational state x = [rho (3) m, rho_dot (3) m/s], LVLH (Fehse), chaser CoM w.r.t. target CoM.
///
/// Model (seed notes 1.6, the ELERM): x_dot = A(t) x + B u, B = [0; I], u = the commanded
/// acceleration that was applied over the period (LVLH, m/s^2). A(t) comes from the target
/// ephemeris (`gnc_ephem_t`, uplinked): omega_l/i, its derivative and the target and Earth
/// positions w.r.t. the Moon, all in LVLH. Without a usable ephemeris the model falls back to
/// the double integrator (A = [0 I; 0 0]); each such cycle is counted. Discretisation over the
/// step dt: Phi = I + A dt + (A dt)^2/2 + (A dt)^3/6 and Gamma = (I dt + A dt^2/2 + A^2 dt^3/6) B,
/// exact to rounding since |A| dt < 1e-3 on the NRHO (|omega_l/i| <= 5e-4 rad/s at perilune).
/// Steps longer than `dt_sub_max_s` are split into equal sub-steps (at most NAV_SUBSTEPS_MAX).
/// Process noise: white acceleration of PSD q = q_acc_psd + (thrust_sigma_frac |u|)^2 dt per axis,
///   Qd = q [dt^3/3 I, dt^2/2 I; dt^2/2 I, dt I].
///
/// Measurements (validated in this order, each rejection counted by kind):
///   1. present: the sensor's own valid flag and the frame's freshness (arrived this cycle);
///   2. finite (no NaN / infinity);
///   3. suite: equal to the suite the filter runs on. A new suite is accepted only when the caller
///      says the chaser is at a hold point (`suite_change_allowed`, [B21] §5.1: sensors switch only
///      at hold points); the filter is then re-initialised from that measurement (counted);
///   4. range gate of the suite: |rho| inside [range_min_m, range_max_m];
///   5. innovation gate: nu' S^-1 nu <= gate_chi2 (3 degrees of freedom; position and velocity
///      gated separately), S = H P H' + R.
/// Docking camera (close range, not a suite: it does not switch with the hold points): while its
/// position is usable (its own flag, fresh, finite, inside its range gate) and the filter runs, it
/// is THE position measurement and the suite's position is not examined; the suite's velocity is
/// still fused. Its first position, or its first after more than `stale_s` without it, or after
/// `reacquire_rejects` innovation rejects in a row, is a hand-over: the position and its covariance are replaced by the camera's,
/// the velocity and its covariance are kept (counted). A WAC whose position is biased across the
/// line of sight is thereby replaced at close range by an independent sensor, and the jump at the
/// hand-over is the WAC's error, not a gated reject.
/// Measurement noise per axis, per suite: sigma_pos = floor + frac |rho| + quad |rho|^2 and
/// sigma_vel = vel_floor + vel_per_s * sigma_pos ([B21] eq 23: velocity error ~ position error).
/// Update: sequential scalar updates (R diagonal, so identical to the batch update), each in
/// Joseph form P = (I - K h) P (I - K h)' + K r K'; P is symmetrised after every step.
///
/// Never NaN: after each cycle the state and covariance are checked (finite, diagonal > 0); on
/// failure the last good state and covariance are restored and the event counted. A position
/// measurement accepted after more than `reacquire_rejects` consecutive innovation rejects, or
/// after a gap longer than `dt_max_s`, re-initialises the filter (counted): a filter that has
/// lost the target must not stay locked out. The mode manager reacts first (persistent rejects
/// are bad input, a long silence is sensor loss).
///
/// Basilisk style: const config (units in comments), caller-owned state, gnc_nav_reset() once,
/// gnc_nav_update() once per GNC cycle. Time only from the input (tick time). No allocation.
#ifndef GNC_NAV_H
#define GNC_NAV_H

#include <stdbool.h>
#include <stdint.h>

#define GNC_NAV_NX 6U          ///< state dimension
#define NAV_SUBSTEPS_MAX 16U   ///< bound on propagation sub-steps per cycle

/// Relative sensor suites; values are the ICD's (SNS_POS_Z.suite).
typedef enum {
    GNC_SUITE_NONE = 0,
    GNC_SUITE_ISL = 1,  ///< inter-satellite link range + NAC line of sight (> 10 km)
    GNC_SUITE_NAC = 2,  ///< narrow-angle camera (10 km .. 1 km)
    GNC_SUITE_WAC = 3,  ///< wide-angle camera (< 1 km), also the relative attitude
    GNC_SUITE_COUNT = 4
} gnc_suite_t;

/// Target ephemeris in the target LVLH, for the ELERM (seed notes 1.5, 1.6). SI units.
typedef struct {
    double omega_li_radps[3];      ///< omega_l/i, LVLH [rad/s]
    double omega_li_dot_radps2[3]; ///< its derivative, LVLH [rad/s^2]
    double r_target_moon_m[3];     ///< target w.r.t. the Moon, LVLH [m]
    double r_earth_moon_m[3];      ///< Earth w.r.t. the Moon, LVLH [m]
} gnc_ephem_t;

/// Noise model and gates of one sensor suite.
typedef struct {
    double range_min_m;        ///< range gate, lower bound [m]
    double range_max_m;        ///< range gate, upper bound [m]
    double pos_floor_m;        ///< sigma_pos constant term [m]
    double pos_frac;           ///< sigma_pos term proportional to range [-]
    double pos_quad_per_m;     ///< sigma_pos term proportional to range^2 [1/m]
    double vel_floor_mps;      ///< sigma_vel constant term [m/s]
    double vel_per_s;          ///< sigma_vel per metre of sigma_pos [1/s]
} gnc_nav_suite_config_t;

/// Configuration. SI units.
typedef struct {
    gnc_nav_suite_config_t suite[GNC_SUITE_COUNT]; ///< indexed by gnc_suite_t (NONE unused)
    gnc_nav_suite_config_t dcam;   ///< docking camera (its velocity terms unused: it measures no velocity)
    double gm_moon_m3s2;       ///< Moon gravitational parameter of the ELERM [m^3/s^2]
    double gm_earth_m3s2;      ///< Earth gravitational parameter of the ELERM [m^3/s^2]
    double q_acc_psd;          ///< unmodelled acceleration PSD per axis [m^2/s^3]
    double thrust_sigma_frac;  ///< 1-sigma relative error of the applied acceleration [-]
    double gate_chi2;          ///< innovation gate on nu' S^-1 nu, 3 dof [-]
    double vel_init_sigma_mps; ///< initial velocity sigma when no velocity is measured [m/s]
    double dt_sub_max_s;       ///< longest propagation sub-step [s]
    double dt_max_s;           ///< longer steps are a gap: the filter re-initialises [s]
    double stale_s;            ///< no position accepted for longer: status STALE [s]
    uint32_t reacquire_rejects;///< innovation rejects in a row after which a measurement re-initialises [-]
} gnc_nav_config_t;

/// Why a measurement was not used (counters index; NONE = accepted).
typedef enum {
    GNC_NAV_REJ_NONE = 0,
    GNC_NAV_REJ_MISSING = 1,    ///< sensor flag invalid or frame not fresh
    GNC_NAV_REJ_NONFINITE = 2,
    GNC_NAV_REJ_SUITE = 3,      ///< suite differs from the running one away from a hold point
    GNC_NAV_REJ_RANGE = 4,      ///< outside the suite's range gate
    GNC_NAV_REJ_INNOVATION = 5, ///< failed the chi-square gate
    GNC_NAV_REJ_COUNT = 6
} gnc_nav_reject_t;

/// Filter status after a cycle; values are the ICD's (GNC_TLM_NAV_Z.nav_status).
typedef enum {
    GNC_NAV_UNINIT = 0,   ///< no position accepted yet: no estimate
    GNC_NAV_UPDATED = 1,  ///< a position measurement was fused this cycle
    GNC_NAV_PREDICT = 2,  ///< prediction only this cycle (estimate still usable)
    GNC_NAV_STALE = 3,    ///< no position fused for more than stale_s: estimate not trusted
    GNC_NAV_STATUS_COUNT = 4  ///< number of states (GNC_TLM_NAV_Z.nav_status; checked in io/icd_checks.c)
} gnc_nav_status_t;

/// Measurements of one cycle (decoded and E2E-checked frames). SI, LVLH.
typedef struct {
    double rho_m[3];          ///< measured relative position [m]
    double rho_dot_mps[3];    ///< measured relative velocity [m/s]
    double dcam_rho_m[3];     ///< docking camera's relative position [m]
    uint8_t suite;            ///< gnc_suite_t of the measurement
    bool pos_valid;           ///< sensor flag (SNS_POS_Z.valid_pos)
    bool pos_fresh;           ///< both position frames arrived this cycle
    bool vel_valid;           ///< sensor flag (SNS_POS_Z.valid_vel)
    bool vel_fresh;           ///< the velocity frame arrived this cycle
    bool dcam_valid;          ///< docking camera flag (SNS_DCAM_POS.valid)
    bool dcam_fresh;          ///< SNS_DCAM_POS arrived this cycle
} gnc_nav_meas_t;

/// Inputs of one cycle.
typedef struct {
    double t_s;                      ///< tick time [s]
    gnc_nav_meas_t meas;
    double accel_applied_mps2[3];    ///< acceleration commanded over the period just ended, LVLH [m/s^2]
    const gnc_ephem_t *ephem;        ///< usable ephemeris, or NULL (double integrator)
    bool suite_change_allowed;       ///< the chaser is at a hold point
} gnc_nav_input_t;

/// Outputs of one cycle.
typedef struct {
    double x[GNC_NAV_NX];        ///< estimate [rho m, rho_dot m/s] (zero while UNINIT)
    double p_diag[GNC_NAV_NX];   ///< covariance diagonal [m^2, m^2/s^2]
    gnc_nav_status_t status;
    gnc_nav_reject_t pos_reject; ///< NONE if the position was fused
    gnc_nav_reject_t vel_reject; ///< NONE if the velocity was fused
    bool bad_input;              ///< a measurement was present but wrong (nonfinite, suite, range, innovation)
    bool reinitialised;          ///< the filter restarted from a measurement this cycle
    bool dcam;                   ///< the docking camera's position was the measurement this cycle
    double nis_pos;              ///< normalised innovation squared of the position (0 if not formed)
    double since_update_s;       ///< time since the last fused position [s]
    uint8_t suite;               ///< suite the filter runs on
} gnc_nav_output_t;

/// Counters, cumulative since gnc_nav_reset().
typedef struct {
    uint32_t cycles;
    uint32_t pos_fused;
    uint32_t vel_fused;
    uint32_t rejects[GNC_NAV_REJ_COUNT];   ///< position and velocity rejects by kind
    uint32_t reinits;                      ///< restarts from a measurement (suite change, reacquire, gap)
    uint32_t suite_changes;
    uint32_t dcam_fused;                   ///< docking-camera positions fused (hand-overs not included)
    uint32_t dcam_handovers;               ///< positions replaced by the docking camera's
    uint32_t model_fallbacks;              ///< cycles propagated without an ephemeris
    uint32_t accel_nonfinite;              ///< non-finite applied accelerations (treated as 0)
    uint32_t time_errors;                  ///< tick time not increasing, or a gap > dt_max_s
    uint32_t numeric_fallbacks;            ///< non-finite or non-positive results replaced by the last good ones
} gnc_nav_counters_t;

/// Module state; private.
typedef struct {
    double x[GNC_NAV_NX];
    double p[GNC_NAV_NX * GNC_NAV_NX];
    double x_good[GNC_NAV_NX];
    double p_good[GNC_NAV_NX * GNC_NAV_NX];
    bool initialised;
    bool have_time;
    double t_prev_s;
    double t_fused_s;
    uint8_t suite;
    uint32_t innovation_streak;
    bool dcam_tracking;          ///< a docking-camera position has been used...
    double t_dcam_s;             ///< ...last at this time [s]
    gnc_nav_counters_t counters;
} gnc_nav_state_t;

/// Defaults from the vehicle file's sensor model (ISL 3 % R; NAC 5 m lateral + eq 20 range error;
/// WAC 2 % R; velocity error 0.01/s x position error), gates ISL [1, 120] km, NAC [50 m, 25 km],
/// WAC [1 m, 3 km], docking camera [0.5 m, 1.2 x its range] with its floor + fraction of the range,
/// the ELERM constants of the ground simulator (mu = 0.01215, n, a), q = 1e-12 m^2/s^3,
/// 5 % thrust error, chi2 gate 16.27 (99.9 %), stale after 10 s, reacquire after 20 rejects.
gnc_nav_config_t gnc_nav_config_default(void);

/// True if every config field is finite and in range (gates ordered, sigmas >= 0 with a positive floor).
bool gnc_nav_config_ok(const gnc_nav_config_t *cfg);

/// Forgets the estimate (status UNINIT until a position is accepted) and clears the counters.
void gnc_nav_reset(gnc_nav_state_t *st);

/// One GNC cycle: propagate to in->t_s, validate and fuse the measurements. `cfg` must pass
/// gnc_nav_config_ok (asserted).
void gnc_nav_update(const gnc_nav_config_t *cfg, gnc_nav_state_t *st, const gnc_nav_input_t *in,
                    gnc_nav_output_t *out);

/// The ELERM state matrix A (6 x 6, row-major) for an ephemeris, or the double integrator if
/// `ephem` is NULL. False (and the double integrator) if the ephemeris is not finite or degenerate.
bool gnc_nav_elerm_matrix(const gnc_nav_config_t *cfg, const gnc_ephem_t *ephem, double a[36]);

/// Phi (6 x 6) and Gamma (6 x 3) of one step dt for the state matrix A (see the file comment).
void gnc_nav_discretise(const double a[36], double dt_s, double phi[36], double gamma[18]);

/// Per-axis position and velocity sigma of a suite at range `range_m`.
void gnc_nav_sigma(const gnc_nav_suite_config_t *sc, double range_m, double *sigma_pos_m, double *sigma_vel_mps);

/// Counters since the last reset.
gnc_nav_counters_t gnc_nav_counters(const gnc_nav_state_t *st);

#endif
