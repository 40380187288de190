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
/// Per period and hypothesis: n = s' W r, d = s' W s (W = diag(1/sigma^2)).
/// Stuck-on: GLRT over the last window_cycles periods, N = sum n, D = sum d, alpha^ = N / D, statistic
/// S = N^2 / D, chi-square with one degree of freedom without a fault. A candidate has S above
/// threshold_chi2, alpha^ in [on_min_frac, alpha_max] and D at least min_information; the largest S wins.
/// Stuck-off / degraded, window sum (short sparse pulses): over the last window_blocks blocks of
/// block_cycles cycles, per axis the summed residual R, its variance V = 2 gyro_sigma^2 per unbroken run
/// of residuals (the gyro noise of consecutive differences telescopes) + the impulse variances, and per
/// thruster the delivered on-time E_j; signature s = -E_j tau_j / I, N = sum s R / V, D = sum s^2 / V,
/// z = N / sqrt(D), alpha^ = N / D, mu = sum |s| beta / V / sqrt(D) the largest shift of the worst-case
/// bias beta = bias_torque_nm n T / I (n residuals); each thruster's fixed misalignment adds
/// (misalign_frac |tau_j| E_j / I)^2 to V (coherent over the window). A candidate has (z - mu)^2
/// above window_threshold_chi2, alpha^ in [off_min_frac, alpha_max], and alpha^ E_j / max E_k at least
/// off_min_frac over the thrusters k with j's torque direction (they share z; a single loss below half of
/// the most used one must not pass for a large loss of a little used one).
/// Stuck-off / degraded: a CUSUM per thruster (Page's test; docs/fdir.md section 3 derives it), the
/// log-likelihood ratio of "delivers a1 less than commanded" (a1 = 2 off_min_frac = 1: nothing) against
/// "delivers its command", accumulated over the periods it is fired and never below zero:
///   g_j <- max(0, g_j + a1 min(n, alpha_max d) - a1^2 d / 2)
/// (the clip at alpha_max: a stuck-off valve cannot remove more than its command; it only lowers g, so the
/// false-alarm bound holds). Its drift is a1 d (alpha - a1 / 2): it grows for a thrust loss alpha above
/// off_min_frac and falls below it, whatever the pulse length, with no window. A candidate has g_j above
/// cusum_threshold (the Wald / Lorden bound: a false alarm per cycle and thruster at most exp(-h)); the
/// largest g wins. Stuck-on candidates win over stuck-off ones: a stuck-on valve shows whatever is
/// commanded, while the stuck-off of an opposite-torque thruster fired against it looks alike; and a
/// stuck-off candidate is acted on only after window_cycles cycles in a row with one (a stuck-on
/// valve's alpha^ reaches 1 only once the stuck-on window is full of stuck periods).
/// Isolation: its latch valve closes, every window and every g restarts. If anything is detected again
/// within confirm_cycles (stuck-on) or off_confirm_cycles (stuck-off: its evidence builds at the pace of
/// the pulses) of the isolation (the fault was not the isolated thruster: thrusters with the same torque,
/// or a stuck-off one firing against a stuck-on one, look alike on the rate), the valve reopens, that
/// thruster is not suspected again, and the new candidate is isolated (bounded: each thruster once).
/// Single fault: one isolated thruster at a time (the tables cover one); later detections are
/// counted, not acted on. Deterministic, no allocation; the window is a fixed ring buffer.
#ifndef GNC_FDIR_H
#define GNC_FDIR_H

#include <stdbool.h>
#include <stdint.h>

#include "gnc/alloc.h"

#define GNC_FDIR_WINDOW_MAX 16U  ///< longest stuck-on window [cycles]
#define GNC_FDIR_BLOCKS_MAX 16U  ///< most blocks of the stuck-off window sum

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
    uint32_t window_cycles;    ///< stuck-on GLRT window [cycles] (1..GNC_FDIR_WINDOW_MAX)
    double threshold_chi2;     ///< stuck-on detection threshold on S [-]
    double on_min_frac;        ///< stuck-on: alpha^ at least this [-]
    double off_min_frac;       ///< stuck-off / degraded: the CUSUM grows for a loss above this (1 - thrust factor) [-]
    double alpha_max;          ///< alpha above this is not the hypothesis (both kinds have alpha <= 1) [-]
    double min_information;    ///< stuck-on: D at least this for a decision [-]
    double cusum_threshold;    ///< stuck-off / degraded: detection threshold h on g [-] (log-likelihood ratio)
    uint32_t block_cycles;     ///< stuck-off window sum: cycles per block [cycles] (>= 1)
    uint32_t window_blocks;    ///< ... blocks in the window (2..GNC_FDIR_BLOCKS_MAX): (B - 1) K to B K cycles
    double window_threshold_chi2;  ///< ... detection threshold on the squared z (less its bias) [-]
    double bias_torque_nm;     ///< ... slowly varying unmodelled torque bound per axis, a worst-case bias [N m]
    double misalign_frac;      ///< ... fixed misalignment torque error per axis, 1 sigma, fraction of |tau_j| [-]
    uint32_t confirm_cycles;   ///< after a stuck-on isolation, a repeat within this many cycles means the wrong thruster [cycles]
    uint32_t off_confirm_cycles;  ///< the same after a stuck-off isolation [cycles]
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
    double max_stat;           ///< largest stuck-on S seen without a detection (the margin to the threshold)
    double max_cusum;          ///< largest stuck-off g seen without a detection (the margin to cusum_threshold)
    double max_window;         ///< largest stuck-off window (z - bias)^2 seen without a detection (its margin)
    double chi2_sum;           ///< sum over tested periods of r' W r (the residual against its noise model) [-]
    uint32_t chi2_axes;        ///< ... and the number of axes in it: chi2_sum / chi2_axes <= 1 if the model bounds the noise
    uint32_t last_cycle;       ///< cycle of the latest detection
} gnc_fdir_counters_t;

/// State; private.
typedef struct {
    double tau_nm[GNC_ALLOC_THRUSTERS][3];  ///< torque of each thruster when on
    uint16_t parallel[GNC_ALLOC_THRUSTERS]; ///< bit k: thruster k has the torque direction of j (j included)
    double f_n[GNC_ALLOC_THRUSTERS][3];     ///< force of each thruster when on
    double eff_c1;
    double eff_c2;
    double w_prev[3];
    double v_prev_body[3];
    bool have_w;
    bool have_v;
    double num[GNC_FDIR_WINDOW_MAX][GNC_ALLOC_THRUSTERS];  ///< stuck-on n per period
    double den[GNC_FDIR_WINDOW_MAX][GNC_ALLOC_THRUSTERS];  ///< stuck-on d per period
    double cusum[GNC_ALLOC_THRUSTERS];                     ///< stuck-off g per thruster
    struct {
        double r[3];                       ///< sum of the rate residuals [rad/s]
        double var_imp[3];                 ///< sum of their impulse-noise variances [rad^2/s^2]
        double e_s[GNC_ALLOC_THRUSTERS];   ///< sum of the delivered on-time per thruster [s]
        uint32_t periods;                  ///< residuals in the block
        uint32_t starts;                   ///< residuals not following a residual (gyro segments begun)
        bool first_cont;                   ///< the block's first residual follows one (its segment began before)
    } blk[GNC_FDIR_BLOCKS_MAX];            ///< stuck-off window sum, ring of blocks
    uint32_t blk_head;         ///< block being filled
    uint32_t blk_used;         ///< blocks in the window (the one being filled included)
    uint32_t blk_cycles;       ///< cycles into the block being filled
    bool prev_formed;          ///< the previous cycle formed a residual
    uint32_t off_streak;       ///< cycles in a row with a stuck-off candidate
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
    double stat_max;           ///< largest stuck-on S this cycle
    double cusum_max;          ///< largest stuck-off g this cycle
    double window_max;         ///< largest stuck-off window (z - bias)^2 this cycle
} gnc_fdir_output_t;

/// Defaults for the HERACLES LAE (docs/fdir.md): the vehicle file's inertia and mass, gyro 3.0e-5
/// rad/s (eq 24: 0.1/s times the attitude error, rms 3.0e-4 rad), velocity not used by default
/// (vel_sigma 0: its noise scales with the range), impulse 10 % (eq 27 saturation), disturbance
/// 0.05 N m, minimum off-time 10 ms; stuck-on: window 4 cycles, threshold 42.9 (chi-square 1 dof at
/// 5.8e-11: 5e-4 false-alarm probability over 16 tests per cycle for 75 h at 2 Hz), alpha >= 0.8,
/// information >= 100, confirmation 6 cycles; stuck-off: a1 = 2 x 0.5, CUSUM threshold 23.6
/// (ln(16 x 540 000 / 5e-4): the other 5e-4 over 16 CUSUMs for 75 h at 2 Hz), confirmation 240 cycles;
/// alpha <= 1.5.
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
