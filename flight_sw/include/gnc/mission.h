/// @file mission.h
/// One GNC cycle of the rendezvous: the composition of navigation (gnc/nav.h), the mode manager
/// (gnc/modes.h), guidance (gnc/guidance.h), the SDRE (gnc/sdre.h) and the attitude PID
/// (gnc/attitude.h). The frame-level node calls gnc_mission_update() once per tick with this
/// cycle's decoded measurements and flags, and allocates the returned body force and torque to
/// the thrusters (gnc/alloc.h).
///
/// Cycle order (every step sees only this cycle's inputs and the previous cycle's outputs; each
/// module writes only its own outputs):
///   1. validate the chaser attitude, gyro and relative attitude (finite, unit, in range; counted);
///      hold the last good ephemeris for at most eph_max_age_s;
///   2. navigation: propagate with the acceleration applied last cycle (the realised force of the
///      previous cycle's on-times, an input of this cycle, else the previous commanded force), fuse
///      the measurements;
///      a new sensor suite is accepted while in HOLD (sensors switch only at hold points) or in
///      FINAL (the continuous SDRE approach has no hold point);
///   3. target attitude: the WAC's q_t/l = q_c/l (x) q_c/t* filtered by gnc/target_att.h (without
///      a valid estimate the target is taken to hold the LVLH attitude, q_t/l = identity); the
///      berthing point (ports together, chaser axes along the target's) rotates with it;
///      approach-cone check (GLIDESLOPE, FINAL) with the estimate relative to that point;
///   4. mode manager with the guidance events of the previous cycle and the faults of this one;
///   5. guidance (the translational acceleration, LVLH) or, in FINAL, the SDRE (acceleration and
///      torque, regulating to the berthing point and to the desired attitude q_d/l = q_t/l (x)
///      q_d/t(HP4), its rate the target's); in TRANSFER the guidance also gets the ELERM state
///      matrix of the current ephemeris for its mid-course corrections;
///   4b. on a SAFE entry with the CAM action (or a change to it), the CAM is planned (gnc/cam.h) from
///      the estimate and its covariance -- without measurements the last good estimate propagated --
///      with the ELERM of the current ephemeris, the keep-out radius of the mode manager, and handed
///      to the guidance;
///   6. outside FINAL the torque comes from the attitude PID (HOLD, TRANSFER, GLIDESLOPE, SAFE
///      retreat and CAM) with the [B21] §6.2 reference scheduled on the estimated range: the user profile
///      (att_profile_euler_rad of the current hold point) far, target pointing medium, the user
///      relative attitude (att_relative_q of the hold point) close; SAFE stop, INIT and BERTHED
///      command nothing;
///   7. body force F = m R_cl(q_c/l) a, limited per axis (direction kept); no thrust without a
///      valid attitude; a non-finite output is replaced by zero and counted.
/// Bad inputs never reach the thrusters: a rejected measurement is not fused, a rejected command
/// is not acted on, and both count toward the mode manager's persistent-bad-input rule.
///
/// Memory: the state holds the SDRE (and its Riccati solver): make it static. gnc_mission_reset()
/// needs the SuiteSparse arena installed (gnc_arena_install()) and is the only call that allocates
/// (from the arena, through klu_analyze / klu_factor); gnc_mission_update() allocates nothing.
#ifndef GNC_MISSION_H
#define GNC_MISSION_H

#include <stdbool.h>
#include <stdint.h>

#include "gnc/attitude.h"
#include "gnc/berth.h"
#include "gnc/cam.h"
#include "gnc/guidance.h"
#include "gnc/modes.h"
#include "gnc/nav.h"
#include "gnc/sdre.h"
#include "gnc/target_att.h"

/// Configuration of the whole cycle. SI units.
typedef struct {
    gnc_nav_config_t nav;
    gnc_guid_config_t guid;
    gnc_modes_config_t modes;
    gnc_sdre_config_t sdre;
    gnc_attitude_config_t att;
    /// Modes whose attitude the phase plane may fly (bit 1 << gnc_mode_t; with att.phase_plane): by
    /// default HOLD, TRANSFER and GLIDESLOPE. FINAL is the SDRE's; SAFE keeps the PID.
    uint32_t att_phase_plane_modes;
    gnc_target_att_config_t tgt_att;
    gnc_cam_config_t cam;           ///< SAFE's collision avoidance manoeuvre (speeds and acceleration
                                    ///< set from the guidance's by the defaults)
    /// Far-range user attitude profile ([B21] §6.2): 3-2-1 Euler angles [phi, theta, psi] of q_d/l
    /// per hold point (the one the chaser holds at or flies to) [rad].
    double att_profile_euler_rad[GNC_HP_COUNT][3];
    /// Close-range user relative attitude q_d/t per hold point (unit, scalar first); HP4 is the
    /// berthing attitude the SDRE regulates to.
    double att_relative_q[GNC_HP_COUNT][4];
    double mass_kg;                 ///< chaser mass [kg]
    /// The valves the flight is configured for (gnc_thrusters_t, gnc/alloc.h; default the vehicle's real
    /// ones). Set with gnc_mission_config_set_thrusters: it sizes the attitude law's minimum pulse, and
    /// the node takes the allocation's minimum on-time and its realised-force (and FDIR) efficiency
    /// model from it. Checked once, by gnc_mission_config_ok.
    uint32_t thrusters;
    double force_max_n;             ///< per-axis body force limit [N]
    double torque_max_nm;           ///< per-axis body torque limit [N m]
    double eph_max_age_s;           ///< an ephemeris older than this is not used [s]
    double att_hold_s;              ///< the last good attitude may be used this long [s]
    double att_loss_s;              ///< attitude or rate not received this long -> SAFE (SENSOR_LOSS); between
                                    ///< att_hold_s and this the cycle only coasts (docs/fdir.md section 1) [s]
    double rate_max_radps;          ///< gyro readings beyond this are rejected [rad/s]
    double quat_norm_tol;           ///< | |q| - 1 | accepted for a measured quaternion [-]
    double cone_min_range_m;        ///< cone checked from this range to the berthing point... [m]
    double cone_max_range_m;        ///< ...up to this one [m]
    double cone_margin_m;           ///< l(x) above this counts as a violation [m]
    gnc_berth_config_t berth;       ///< FINAL's gate, closing and berthing decision (gnc/berth.h)
    /// FINAL's last metres: the attitude module (gnc/attitude.h) with the RELATIVE reference (the
    /// estimated target attitude and rate, q_d/t = att_relative_q[HP4]) and a minimum-impulse phase
    /// plane of a small dead band replaces the SDRE's torque (the SDRE keeps the translation). Set
    /// from `att` by gnc_mission_config_default / _set_period (dead bands in mission.c).
    gnc_attitude_config_t att_final;
    double att_final_range_m;       ///< ...within this distance of the SDRE's regulation point [m]
} gnc_mission_config_t;

/// Inputs of one cycle: decoded frames with their flags. SI units.
typedef struct {
    double t_s;                     ///< tick time (GND_TICK.sim_time) [s]
    gnc_nav_meas_t rel;             ///< SNS_POS_XY, SNS_POS_Z, SNS_VEL
    double q_c_l[4];                ///< SNS_ATT, scalar first (eta recovered by the receiver)
    bool att_valid;                 ///< SNS_POS_Z.valid_att
    bool att_fresh;                 ///< SNS_ATT arrived this cycle
    double w_c_i_radps[3];          ///< SNS_RATE, body axes [rad/s]
    bool rate_valid;                ///< SNS_POS_Z.valid_rate
    bool rate_fresh;                ///< SNS_RATE arrived this cycle
    double q_c_t[4];                ///< SNS_TGT_ATT, scalar first
    bool tgt_att_valid;             ///< SNS_POS_Z.valid_tgt_att
    bool tgt_att_fresh;             ///< SNS_TGT_ATT arrived this cycle
    double q_c_t_dcam[4];           ///< SNS_DCAM_ATT (docking camera), scalar first; preferred to the WAC's
    bool dcam_att_valid;            ///< SNS_DCAM_ATT.valid
    bool dcam_att_fresh;            ///< SNS_DCAM_ATT arrived this cycle
    gnc_ephem_t ephem;              ///< target ephemeris uplink (GND_EPH_* frames)
    bool ephem_fresh;               ///< a complete ephemeris set arrived this cycle
    uint8_t command;                ///< GND_CMD.command
    uint8_t command_seq;            ///< GND_CMD.seq
    bool command_fresh;             ///< GND_CMD arrived this cycle
    /// The body force the thrusters really made from the previous cycle's command, after allocation,
    /// PWM quantisation and the minimum impulse bit (gnc_alloc_realised() of its on-times) [N]. This
    /// cycle's navigation propagates with it, rotated to LVLH with the attitude the previous command
    /// was formed with and divided by the mass: a commanded force the allocation cannot make
    /// (sub-minimum pulses, a dropped axis) would otherwise make the estimate drift from the truth.
    double applied_force_body_n[3];
    /// applied_force_body_n is given. Without it (first cycle, a caller with no allocation) the
    /// filter uses the previous cycle's commanded force; a non-finite force is not used either
    /// (counted in applied_force_rejects).
    bool applied_force_valid;
    /// DOCK_STATUS: the docking mechanism's soft-capture contact indication, latched by the
    /// mechanism. In FINAL it ends the approach at once (BERTHED this cycle, no force or torque).
    bool contact;
    bool contact_fresh;             ///< DOCK_STATUS arrived this cycle (else `contact` is not used)
} gnc_mission_input_t;

/// Outputs of one cycle.
typedef struct {
    double force_body_n[3];         ///< commanded force, chaser body axes [N]
    double torque_body_nm[3];       ///< commanded torque, chaser body axes [N m]
    double accel_lvlh_mps2[3];      ///< the translational command it came from, LVLH [m/s^2]
    uint8_t mode;                   ///< GNC_STATUS.mode (gnc_mode_t)
    uint8_t reason;                 ///< GNC_STATUS.reason (gnc_reason_t)
    uint8_t solver;                 ///< GNC_STATUS.solver (gnc_riccati_status_t; NOT_RUN outside FINAL)
    uint32_t sdre_iter;             ///< Newton steps this cycle (the node saturates it to the ICD's 15)
    uint32_t hp_index;              ///< current / destination hold point
    double nav_x[6];                ///< estimate [m, m/s]
    double nav_p_diag[6];           ///< covariance diagonal [m^2, m^2/s^2]
    uint8_t nav_status;             ///< gnc_nav_status_t
    double q_e[4];                  ///< attitude error used this cycle (identity if none)
    double cone_l_m;                ///< cone function (0 when not checked) [m]
    uint8_t att_ref;                ///< GNC_STATUS.att_ref (gnc_attitude_ref_t of the PID; RELATIVE in FINAL)
    uint8_t tgt_att_status;         ///< GNC_STATUS.tgt_att (gnc_target_att_status_t)
    bool thrust_inhibited;          ///< no valid attitude: force set to zero
    bool bad_input;                 ///< some input was rejected this cycle
    uint8_t berth_phase;            ///< gnc_berth_phase_t of this FINAL cycle (APPROACH outside FINAL)
} gnc_mission_output_t;

/// Counters since gnc_mission_reset() (the modules keep their own too).
typedef struct {
    uint32_t cycles;
    uint32_t att_rejects;           ///< attitude present but non-finite or not unit
    uint32_t rate_rejects;          ///< gyro present but non-finite or out of range
    uint32_t tgt_att_rejects;       ///< relative attitude present but non-finite or not unit
    uint32_t ephem_rejects;         ///< ephemeris set non-finite or out of range
    uint32_t ephem_stale_cycles;    ///< cycles without a usable ephemeris
    uint32_t thrust_inhibited;      ///< cycles with the force zeroed for lack of attitude
    uint32_t nonfinite_outputs;     ///< outputs replaced by zero (must stay 0)
    uint32_t cone_violations;       ///< cycles with l(x) > margin
    uint32_t force_limited;         ///< cycles with the force scaled to the axis limit
    uint32_t applied_force_rejects; ///< applied_force_body_n given but non-finite (commanded force used)
    uint32_t cam_planned;           ///< collision avoidance manoeuvres planned (gnc/cam.h)
    uint32_t cam_unproven;          ///< ... of which no candidate passed the passive-safety check
} gnc_mission_counters_t;

/// State; private. Large (SDRE and Riccati solver): static storage.
typedef struct {
    gnc_nav_state_t nav;
    gnc_modes_state_t modes;
    gnc_guid_state_t guid;
    gnc_sdre_state_t sdre;
    gnc_attitude_state_t att;
    gnc_target_att_state_t tgt_att;
    gnc_attitude_ref_t att_ref;
    double att_profile_q[GNC_HP_COUNT][4];  ///< cfg->att_profile_euler_rad as q_d/l, formed at reset
    gnc_guid_output_t guid_prev;
    gnc_sdre_output_t sdre_out;
    bool sdre_fault;
    double accel_prev[3];
    gnc_ephem_t ephem;
    bool have_ephem;
    double t_ephem_s;
    double q_c_l[4];
    double t_att_s;
    bool have_att;
    double w_c_i[3];
    double t_rate_s;
    bool have_rate;
    uint8_t mode_prev;
    gnc_berth_state_t berth;        ///< FINAL's gate and closing (gnc/berth.h)
    gnc_attitude_state_t att_final; ///< FINAL's last-metres attitude law
    bool berthed;                   ///< contact declared on the estimate this cycle (the mode manager
                                    ///< sees it next cycle; a contact indication acts this cycle)
    gnc_cam_output_t cam;           ///< the latest CAM plan
    gnc_mission_counters_t counters;
} gnc_mission_state_t;

/// Defaults: every module's default (but a 20 % thrust error in the nav, see mission.c); the far
/// profile of each hold point = the target-pointing attitude at its nominal position, relative
/// attitudes identity (chaser axes along the target's, the camera on the approach axis); mass 1000 kg, 30 N and 30 N m per axis, ephemeris 600 s,
/// attitude hold 2 s, gyro limit 0.3 rad/s, quaternion norm 1e-3, cone from 1 m to 150 m from the
/// berthing point with a 0.1 m margin; the berthing sequence of gnc/berth.h with its defaults (the
/// estimate-based contact with the guidance's position and speed tolerances).
void gnc_mission_config_default(gnc_mission_config_t *cfg);

/// Sets every period-dependent field for control period `dt_s` [s] (> 0): guidance, target-attitude
/// filter and attitude PID dt (the PID re-tuned by gnc_attitude_default_config at dt_s, keeping the
/// torque authority), and the persistence counts converted to the same times (bad input, cone,
/// target-attitude coast, the gate and berthing dwells, SDRE gain hold; at least 2 cycles). Call it on a default
/// configuration (it overwrites the attitude tuning).
void gnc_mission_config_set_period(gnc_mission_config_t *cfg, double dt_s);

/// Configures the cycle for the valves of `model` (gnc_thrusters_t): `thrusters` and the attitude
/// law's minimum pulse (gnc_attitude_set_thrusters at the config's period; gnc_mission_config_set_period
/// keeps the model). Returns false (cfg unchanged) for an unknown model.
bool gnc_mission_config_set_thrusters(gnc_mission_config_t *cfg, uint32_t model);

/// True if every module's config is usable and the mission fields are in range.
bool gnc_mission_config_ok(const gnc_mission_config_t *cfg);

/// Result of gnc_mission_reset().
typedef enum {
    GNC_MISSION_RESET_OK = 0,
    GNC_MISSION_RESET_BAD_CONFIG = -1,
    GNC_MISSION_RESET_SDRE = -2      ///< gnc_sdre_reset failed (arena not installed or too small)
} gnc_mission_reset_result_t;

/// Resets every module (mode INIT). The only call that allocates (from the installed arena).
gnc_mission_reset_result_t gnc_mission_reset(const gnc_mission_config_t *cfg, gnc_mission_state_t *st);

/// Start mode (see gnc_modes_set_start): GNC_MODE_INIT (default: INIT -> HOLD at the nearest hold
/// point) or GNC_MODE_FINAL (INIT -> FINAL: the SDRE from the first usable estimate). Call after
/// gnc_mission_reset() and before the first gnc_mission_update(); false otherwise or for other modes.
bool gnc_mission_set_start_mode(gnc_mission_state_t *st, uint8_t mode);

/// One GNC cycle. `cfg` must be the one given to gnc_mission_reset().
void gnc_mission_update(const gnc_mission_config_t *cfg, gnc_mission_state_t *st, const gnc_mission_input_t *in,
                        gnc_mission_output_t *out);

/// Counters since the last reset.
gnc_mission_counters_t gnc_mission_counters(const gnc_mission_state_t *st);

#endif
