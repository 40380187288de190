/// @file fdir.h
/// Thruster failure detection and isolation: stuck-on and stuck-off/degraded thrusters found from
/// the attitude rate residual (and the measured relative velocity when it is valid), isolated by a
/// latch-valve command, allocation continuing on the other 15 (thruster_lut_failed.h).
///
/// Residual of one period (between two gyro samples T apart), body axes:
///   r = w_k+1 - w_k - T I^-1 (sum_j tau_j eta(t_j) t_j / T - w_k x I w_k)
/// with tau_j = F (p_j x d_j), t_j the on-time commanded for that period (0 for an isolated
/// thruster), eta the impulse-bit efficiency of gnc/alloc.h; a command within min_off_s of the
/// period fires continuously (the valve's minimum off-time). With a valid velocity on both ends the
/// translational residual rv = R_cl (v_k+1 - v_k) - T (sum_j F d_j eta t_j / T) / m joins it (body
/// axes; the relative dynamics over one period are below the noise and left out).
/// Noise per axis (docs/fdir.md derives every term): sigma_w^2 = 4 gyro_sigma^2 (the difference
/// of two samples, doubled for the lag-one correlation of consecutive differences) + sum_j
/// (impulse_sigma_frac I^-1 tau_j eta t_j)^2 + (dist_torque_nm T / I)^2; sigma_v^2 = 4 vel_sigma^2
/// + sum_j (impulse_sigma_frac F eta t_j / m)^2.
/// Hypotheses, per thruster j (not isolated), each a known signature s scaled by an unknown alpha:
///   STUCK_ON j:  s = the impulse a valve open the whole period adds, (T - eta t_j t_j) tau_j (and F d_j);
///   STUCK_OFF j: s = minus the commanded impulse, -eta t_j tau_j (and F d_j): off (alpha 1) or degraded.
/// GLRT over the last window_cycles periods: N = sum s' W r, D = sum s' W s (W = diag(1/sigma^2)),
/// alpha^ = N / D, statistic S = N^2 / D, chi-square with one degree of freedom without a fault.
/// Detection: the hypothesis with the largest S (stuck-on ones first: a stuck-on valve shows
/// whatever is commanded, while a stuck-off one shows only when fired) above threshold_chi2 whose
/// alpha^ is at least
/// on_min_frac (stuck-on) or off_min_frac (stuck-off/degraded) and at most alpha_max (a stuck-on
/// valve adds at most a full period, a stuck-off one removes at most its command: alpha <= 1; this
/// separates a stuck-on thruster from the stuck-off of one with the opposite torque that the rate
/// loop was firing against it), and with D at least
/// min_information (enough commanded impulse to judge). Isolation: its latch valve closes, every
/// window restarts. If anything is detected again within confirm_cycles (the fault was not the
/// isolated thruster: thrusters with the same torque, or a stuck-off one firing against a stuck-on
/// one, look alike on the rate), the valve reopens, that thruster is not suspected again, and the
/// new candidate is isolated (bounded: each thruster once).
/// Single fault: one isolated thruster at a time (the tables cover one); later detections are
/// counted, not acted on. Deterministic, no allocation; the window is a fixed ring buffer.
#ifndef GNC_FDIR_H
#define GNC_FDIR_H

#include <stdbool.h>
#include <stdint.h>

#include "gnc/alloc.h"

#define GNC_FDIR_WINDOW_MAX 16U  ///< longest window [cycles]
#define GNC_FDIR_HYPOTHESES (2U * GNC_ALLOC_THRUSTERS)

/// Kind of a detection (GNC_VALVE.fdir_kind).
typedef enum {
    GNC_FDIR_NONE = 0,
    GNC_FDIR_STUCK_ON = 1,
    GNC_FDIR_STUCK_OFF = 2
} gnc_fdir_kind_t;

/// Configuration. SI units, body axes.
typedef struct {
    double inertia_kgm2[3];    ///< principal inertia [kg m^2]
    double mass_kg;            ///< chaser mass [kg]
    double gyro_sigma_radps;   ///< gyro noise, 1 sigma per axis per sample [rad/s]
    double vel_sigma_mps;      ///< relative velocity noise, 1 sigma per axis per sample [m/s] (<= 0: not used)
    double impulse_sigma_frac; ///< pulse-to-pulse impulse error, 1 sigma relative [-]
    double dist_torque_nm;     ///< unmodelled torque, 1 sigma per axis [N m]
    double min_off_s;          ///< the valve's minimum off-time [s]
    uint32_t window_cycles;    ///< GLRT window [cycles] (1..GNC_FDIR_WINDOW_MAX)
    double threshold_chi2;     ///< detection threshold on S [-]
    double on_min_frac;        ///< stuck-on: alpha^ at least this [-]
    double off_min_frac;       ///< stuck-off / degraded: alpha^ at least this (1 - thrust factor) [-]
    double alpha_max;          ///< alpha^ above this is not the hypothesis (both kinds have alpha <= 1) [-]
    double min_information;    ///< D at least this for a decision [-]
    uint32_t confirm_cycles;   ///< a repeat within this many cycles means the wrong thruster [cycles]
} gnc_fdir_config_t;

/// Inputs of one cycle (the measurements at its start and the on-times of the period just ended).
typedef struct {
    double w_c_i_radps[3];     ///< gyro [rad/s]
    bool rate_valid;           ///< fresh and valid this cycle
    double q_c_l[4];           ///< chaser attitude (for the velocity residual)
    double v_mps[3];           ///< measured relative velocity, LVLH [m/s]
    bool vel_valid;            ///< fresh and valid this cycle
    uint16_t on_ticks[GNC_ALLOC_THRUSTERS];  ///< on-times commanded for the period just ended
    double period_s;           ///< that period [s]
} gnc_fdir_input_t;

/// Counters since gnc_fdir_reset (GNC_VALVE carries a summary).
typedef struct {
    uint32_t cycles_tested;    ///< periods with a residual formed
    uint32_t detections;       ///< detections acted on (isolations and swaps)
    uint32_t swaps;            ///< isolations revised (the valve reopened, another closed)
    uint32_t ignored;          ///< detections while a thruster was already confirmed isolated
    double max_stat;           ///< largest S seen without a detection (the margin to the threshold)
    uint32_t last_cycle;       ///< cycle of the latest detection
} gnc_fdir_counters_t;

/// State; private.
typedef struct {
    double tau_nm[GNC_ALLOC_THRUSTERS][3];  ///< torque of each thruster when on
    double f_n[GNC_ALLOC_THRUSTERS][3];     ///< force of each thruster when on
    double eff_c1;
    double eff_c2;
    double w_prev[3];
    double v_prev_body[3];
    bool have_w;
    bool have_v;
    double num[GNC_FDIR_WINDOW_MAX][GNC_FDIR_HYPOTHESES];
    double den[GNC_FDIR_WINDOW_MAX][GNC_FDIR_HYPOTHESES];
    uint32_t head;             ///< next ring slot
    uint32_t filled;           ///< slots in use
    uint16_t iso_mask;         ///< bit j: thruster j isolated
    uint16_t tried_mask;       ///< thrusters isolated and then cleared (not suspected again)
    uint32_t cycle;
    uint32_t since_isolation;  ///< cycles since the latest isolation (UINT32_MAX: none)
    uint8_t last_kind;         ///< gnc_fdir_kind_t
    uint8_t last_thruster;
    gnc_fdir_counters_t counters;
} gnc_fdir_state_t;

/// Output of one cycle.
typedef struct {
    uint16_t iso_mask;         ///< latch valves closed (bit j = thruster j)
    bool changed;              ///< the mask changed this cycle
    uint8_t kind;              ///< kind of the latest detection (gnc_fdir_kind_t)
    uint8_t thruster;          ///< its thruster
    double stat_max;           ///< largest S this cycle
} gnc_fdir_output_t;

/// Defaults for the HERACLES LAE (docs/fdir.md): the vehicle file's inertia and mass, gyro 3.0e-5
/// rad/s (eq 24: 0.1/s times the attitude error, rms 3.0e-4 rad), velocity not used by default
/// (vel_sigma 0: its noise scales with the range), impulse 10 % (eq 27 saturation), disturbance
/// 0.05 N m, minimum off-time 10 ms, window 4 cycles, threshold 42.9 (chi-square 1 dof at
/// 5.8e-11: a 1e-3 false-alarm probability over 32 tests per cycle for 75 h at 2 Hz), stuck-on
/// alpha >= 0.8, stuck-off alpha >= 0.5, alpha <= 1.5, information >= 100, confirmation 6 cycles.
gnc_fdir_config_t gnc_fdir_config_default(void);

/// True if every field is finite and in range.
bool gnc_fdir_config_ok(const gnc_fdir_config_t *cfg);

/// Nothing isolated, windows empty; the thruster torques and forces from `geom`.
void gnc_fdir_reset(gnc_fdir_state_t *st, const gnc_alloc_geometry_t *geom);

/// One cycle (file comment). `cfg` must pass gnc_fdir_config_ok (asserted).
void gnc_fdir_update(const gnc_fdir_config_t *cfg, gnc_fdir_state_t *st, const gnc_fdir_input_t *in,
                     gnc_fdir_output_t *out);

/// Counters since the last reset.
gnc_fdir_counters_t gnc_fdir_counters(const gnc_fdir_state_t *st);

/// The allocation table for an isolation mask: the nominal table with no bit set, the single-failure
/// table of thruster f with only bit f set (thruster_lut_failed.h); NULL for more than one bit.
const gnc_alloc_table_t *gnc_fdir_table(uint16_t iso_mask);

#endif
