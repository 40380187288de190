/// @file target_att.h
/// Target (Gateway) attitude estimator from the WAC relative attitude ([B21] §5.1, §6.2 close range).
///
/// Why: at close range the chaser must hold a relative attitude to the target (berthing: its axes
/// along the target's), but the WAC measures q_c/t with an error of up to 5 deg per sample while
/// the berthing criterion is 1 deg and 0.05 deg/s. Feeding the raw measurement to the controller
/// passes that noise straight to the thrusters; this filter averages it with a model of how the
/// target moves.
///
/// Model: the target holds the LVLH attitude inside a small dead band (limit cycle of ~1 deg), so
/// its attitude is parametrised by the rotation vector theta of q_t/l (|theta| << 1 rad) and each
/// axis is an independent constant-rate process driven by white angular acceleration of spectral
/// density `accel_psd` (a dead-band bounce is a rate step every half period):
///   theta_i' = omega_i,  omega_i' = w_i,  E[w w] = accel_psd delta(t).
/// The small-angle kinematics omega_t/l ~ d(theta)/dt are exact to O(|theta| |omega|), a few
/// 1e-6 rad/s for a 1 deg, 0.01 deg/s limit cycle. Measurement: z = theta(q_c/l (x) q_c/t*), the
/// measured target attitude, isotropic noise of `meas_sigma_rad` per axis (the WAC), or of
/// `dcam_sigma_rad` when the measurement is the docking camera's (close range: the caller prefers
/// it when both arrive). Because noise and model are the same on every axis, the three axes share
/// one 2x2 covariance.
///
/// Validation: a measurement whose innovation exceeds `gate_sigma` standard deviations on any axis,
/// or that puts the target more than `max_excursion_rad` away from LVLH, is rejected and counted
/// (never used). Without an accepted measurement the estimate coasts for `max_coast_cycles` cycles,
/// then becomes invalid; the next accepted measurement restarts the filter.
///
/// Basilisk-style module: constant config, caller-owned state, reset then one update per cycle.
/// No clock (dt from the config), no allocation, bounded work.
#ifndef GNC_TARGET_ATT_H
#define GNC_TARGET_ATT_H

#include <stdbool.h>
#include <stdint.h>

/// Constant parameters (SI units).
typedef struct {
    double dt_s;                 ///< Control period [s] (> 0).
    double meas_sigma_rad;       ///< WAC relative-attitude error, 1 sigma per axis [rad] (> 0).
    double dcam_sigma_rad;       ///< Docking-camera relative-attitude error, 1 sigma per axis [rad] (> 0).
    double accel_psd;            ///< Target angular-acceleration noise density [rad^2/s^3] (>= 0).
    double init_rate_sigma_radps;///< 1 sigma of the rate at (re)start [rad/s] (> 0).
    double gate_sigma;           ///< Innovation gate per axis [sigma of the innovation] (> 0).
    double max_excursion_rad;    ///< Measurements with |theta| above this are rejected [rad] (> 0).
    uint32_t max_coast_cycles;   ///< Cycles without an accepted measurement before invalid (>= 1).
} gnc_target_att_config_t;

/// Counters since reset.
typedef struct {
    uint32_t updates;            ///< Measurements accepted...
    uint32_t dcam_updates;       ///< ...of which the docking camera's.
    uint32_t rejected_gate;      ///< ... rejected by the innovation gate.
    uint32_t rejected_range;     ///< ... not a unit quaternion, or beyond max_excursion_rad.
    uint32_t restarts;           ///< Filter (re)initialisations from a measurement.
} gnc_target_att_counters_t;

/// State; private. Use gnc_target_att_reset.
typedef struct {
    double theta[3];             ///< Rotation vector of q_t/l [rad].
    double rate[3];              ///< Its rate = omega_t/l, target axes [rad/s].
    double p00, p01, p11;        ///< Shared per-axis covariance [rad^2, rad^2/s, rad^2/s^2].
    bool running;                ///< A measurement has started the filter and it has not expired.
    uint32_t coast;              ///< Cycles since the last accepted measurement.
    gnc_target_att_counters_t counters;
} gnc_target_att_state_t;

/// Inputs of one cycle.
typedef struct {
    double q_t_l_meas[4];        ///< Measured target attitude w.r.t. LVLH = q_c/l (x) q_c/t* [-].
    bool fresh;                  ///< A new measurement arrived this cycle.
    bool dcam;                   ///< It is the docking camera's (else the WAC's).
} gnc_target_att_input_t;

typedef enum {
    GNC_TGT_ATT_INVALID = 0,     ///< Never started or coasted too long: do not use.
    GNC_TGT_ATT_UPDATED = 1,     ///< Measurement accepted this cycle.
    GNC_TGT_ATT_PREDICT = 2,     ///< Coasting on the model (no measurement this cycle).
    GNC_TGT_ATT_REJECTED = 3,    ///< A measurement was rejected this cycle (coasting).
    GNC_TGT_ATT_COUNT = 4        ///< Number of states (GNC_STATUS.tgt_att; checked in io/icd_checks.c).
} gnc_target_att_status_t;

/// Outputs of one cycle.
typedef struct {
    double q_t_l[4];             ///< Estimated target attitude w.r.t. LVLH (identity if invalid).
    double w_t_l[3];             ///< Estimated rate of the target w.r.t. LVLH, target axes [rad/s].
    double sigma_rad;            ///< 1 sigma per axis of the attitude estimate [rad].
    double sigma_radps;          ///< 1 sigma per axis of the rate estimate [rad/s].
    bool valid;                  ///< Usable (status UPDATED, PREDICT or REJECTED while running).
    gnc_target_att_status_t status;
} gnc_target_att_output_t;

/// Defaults for the HERACLES WAC at 2 Hz: 5 deg / 3 per axis (the per-axis sigma of an error angle
/// uniform in [0, 5 deg] about a random axis), the docking camera's sigma from the vehicle file, accel_psd 1e-9 rad^2/s^3, rate 0.002 rad/s at start,
/// gate 4 sigma, excursion 10 deg, coast 20 cycles.
gnc_target_att_config_t gnc_target_att_config_default(double dt_s);

/// True if every field is usable.
bool gnc_target_att_config_ok(const gnc_target_att_config_t *cfg);

/// Clears the estimate (invalid until the next accepted measurement) and the counters.
void gnc_target_att_reset(gnc_target_att_state_t *st);

/// One cycle: predict by dt_s, then validate and apply the measurement if fresh.
/// `cfg` must satisfy gnc_target_att_config_ok (asserted).
void gnc_target_att_update(const gnc_target_att_config_t *cfg, gnc_target_att_state_t *st,
                           const gnc_target_att_input_t *in, gnc_target_att_output_t *out);

#endif
