/// @file sdre.h
/// Coupled 6-DOF SDRE regulator with the approach-cone constraint ([B21] A22–A34, seed notes G12).
///
/// State (12): x = [rho (3) m, rho_dot (3) m/s, xi (3) -, omega (3) rad/s]
///   rho, rho_dot: chaser CoM relative to the regulation point, LVLH components;
///   xi: vector part of the attitude error quaternion (scalar part kept >= 0);
///   omega: chaser angular velocity relative to the reference, chaser body axes.
/// Input (6): u = [acceleration (3) m/s^2, LVLH; torque (3) N m, body].
///
/// SDC factorisation, x_dot = A(x) x + B u:
///   rho_dot' = A_rr rho - 2 [w_li]x rho_dot + a,   the ELERM (seed notes 1.6), with
///   A_rr = -[w_li_dot]x - [w_li]x^2 - GM_m/r^3 (I - 3 r^ r^') - GM_e/d^3 (I - 3 d^ d^'),
///   r = target w.r.t. the Moon, d = target w.r.t. the Earth = r - r_earth (LVLH, m);
///   xi_dot = 1/2 (eta I + [xi]x) omega;  omega_dot = -J^-1 [omega]x J omega + J^-1 N.
/// The LVLH-rate transport terms of the attitude model are neglected (|w_li| ~ 1e-6 rad/s).
///
/// Cone (A34, corrected in seed notes 1.13.3): l(x) = -rho_T . p + |rho| cos(beta) <= 0 with
/// rho_T = R_tl(q_t/l) rho, p = [-1, 0, 0] in target axes. Since grad l is orthogonal to B,
/// D = 0, R_bar = R, A_bar = A and the constraint enters only as Q_bar = Q + C' W_z C with
/// C = [0, grad_rho l, 0, 0] and W_z = w0 (d_perp / d_ref)^2, d_perp = |rho_T - (rho_T . p) p|.
///
/// Range schedule (state-dependent weights): with s(r) = 1 / (1 + |rho| / range_scale_m), the
/// position weights are q_rho s^2 and the cone's d_perp is taken as s d_perp. The LQR's cruise
/// speed |rho_dot| ~ (K_rho / K_v) |rho| then tends to a constant (~ 0.01 range_scale_m m/s with
/// the default weights) far out instead of growing with range, so the same regulator flies the
/// [B21] Table 6 approach from 10.8 km without saturating; near the berthing point s ~ 1.
///
/// Each update solves the CARE by Newton–Kleinman (gnc/riccati.h), warm-started from the
/// previous solution; the first solution comes from gnc_sdre_reset() at a nominal point (the LQR
/// of the ELERM at the hold point). On a solver failure the last good gain is held for at most
/// `hold_cycles_max` cycles, then `fault` is raised (u = 0) for the mode manager. The output
/// never contains NaN: a non-finite command is a fault.
///
/// Basilisk style: const config (units in comments), caller-owned state (large: make it
/// static), gnc_sdre_reset() then gnc_sdre_update() once per cycle. Deterministic, no allocation after
/// reset (the arena of gnc/arena.h must be installed before gnc_sdre_reset()).
#ifndef GNC_SDRE_H
#define GNC_SDRE_H

#include <stdbool.h>
#include <stdint.h>

#include "gnc/riccati.h"

#define GNC_SDRE_NX 12U
#define GNC_SDRE_NU 6U

/// Configuration. SI units throughout.
typedef struct {
    double q_diag[GNC_SDRE_NX];       ///< state weights: 1/m^2 (rho), s^2/m^2 (rho_dot), - (xi), s^2/rad^2 (omega)
    double r_diag[GNC_SDRE_NU];       ///< input weights: s^4/m^2 (acceleration), 1/(N m)^2 (torque)
    double inertia_kgm2[3];       ///< chaser principal inertia J (body axes) [kg m^2]
    double gm_moon_m3s2;          ///< Moon gravitational parameter [m^3/s^2]
    double gm_earth_m3s2;         ///< Earth gravitational parameter [m^3/s^2]
    double cone_half_angle_rad;   ///< beta [rad]
    double cone_w0;               ///< W_z scale on z = dl/dt [s^2/m^2]
    double cone_d_ref_m;          ///< W_z reference distance from the cone axis [m]
    double cone_min_range_m;      ///< below this |rho| the cone term is off (grad l undefined at 0) [m]
    double range_scale_m;         ///< range schedule scale (0 = off, weights constant) [m]
    double accel_max_mps2;        ///< per-axis limit of the commanded acceleration [m/s^2]
    double torque_max_nm;         ///< per-axis limit of the commanded torque [N m]
    uint32_t hold_cycles_max;     ///< failed cycles that may reuse the last good gain [-]
    gnc_riccati_backend_t backend;    ///< KLU (flight) or dense (comparison)
    bool factor_reuse;            ///< see gnc_riccati_config_t
    uint32_t max_iter;            ///< Newton steps per solve
} gnc_sdre_config_t;

/// Inputs of one cycle (navigation state and target/LVLH geometry). SI units.
typedef struct {
    double rho_m[3];              ///< chaser relative position, LVLH [m]
    double rho_dot_mps[3];        ///< its rate seen in LVLH [m/s]
    double q_err[4];              ///< attitude error quaternion, scalar first [-]
    double omega_radps[3];        ///< angular velocity relative to the reference, body [rad/s]
    double omega_li_radps[3];     ///< LVLH angular velocity w.r.t. inertial, LVLH [rad/s]
    double omega_li_dot_radps2[3];///< its derivative, LVLH [rad/s^2]
    double r_target_moon_m[3];    ///< target position w.r.t. the Moon, LVLH [m]
    double r_earth_moon_m[3];     ///< Earth position w.r.t. the Moon, LVLH [m]
    double q_tl[4];               ///< target attitude w.r.t. LVLH, scalar first (cone axis) [-]
} gnc_sdre_inputs_t;

/// Output of one cycle.
typedef struct {
    double u[GNC_SDRE_NU];            ///< command: acceleration LVLH [m/s^2] (3), torque body [N m] (3)
    double k[GNC_SDRE_NU * GNC_SDRE_NX];  ///< gain used this cycle (row-major 6 x 12), u = -K x before limits
    gnc_riccati_status_t solver_status;
    uint32_t iterations;          ///< Newton steps this cycle
    double residual;              ///< relative CARE residual this cycle (NaN if not formed)
    bool gain_held;               ///< the solver failed and the last good gain was used
    bool fault;                   ///< no usable gain: u = 0, the mode manager must act
    bool saturated;               ///< at least one axis was limited
    double cone_l_m;              ///< l(x) [m]; > 0 means outside the cone
    double cone_wz;               ///< W_z used this cycle [s^2/m^2]
} gnc_sdre_output_t;

/// Counters, cumulative since gnc_sdre_reset().
typedef struct {
    uint32_t cycles;
    uint32_t solver_failures;
    uint32_t held_cycles;
    uint32_t fault_cycles;
    uint32_t invalid_inputs;
    uint32_t saturations;
} gnc_sdre_counters_t;

/// One SDRE problem (A, B, Q_bar, R), row-major.
typedef struct {
    double a[GNC_SDRE_NX * GNC_SDRE_NX];
    double b[GNC_SDRE_NX * GNC_SDRE_NU];
    double q[GNC_SDRE_NX * GNC_SDRE_NX];
    double r[GNC_SDRE_NU * GNC_SDRE_NU];
    double x[GNC_SDRE_NX];            ///< the state the matrices were formed at
    double cone_l_m;
    double cone_wz;
} gnc_sdre_problem_t;

/// Module state; private. Zero-initialise before the first gnc_sdre_reset() (static storage is).
typedef struct {
    gnc_riccati_solver_t solver;
    gnc_sdre_problem_t prob;
    double x_prev[GNC_SDRE_NX * GNC_SDRE_NX];
    double x_new[GNC_SDRE_NX * GNC_SDRE_NX];
    double k_new[GNC_SDRE_NU * GNC_SDRE_NX];
    double k_good[GNC_SDRE_NU * GNC_SDRE_NX];
    bool have_x;
    bool have_gain;
    uint32_t fail_streak;
    double cos_beta;
    gnc_sdre_counters_t counters;
} gnc_sdre_state_t;

/// Defaults: HERACLES LAE inertia (seed notes G8), Bryson-rule weights for the final
/// approach (10 m, 0.1 m/s, 1 deg, 0.01 rad/s; 0.02 m/s^2, 1 N m), beta = 25 deg,
/// w0 = 100 s^2/m^2, d_ref = 10 m, range scale 100 m (cruise ~1 m/s far out), limits 0.04 m/s^2
/// and 30 N m, hold 5 cycles.
gnc_sdre_config_t gnc_sdre_config_default(void);

/// Result of gnc_sdre_reset().
typedef enum {
    GNC_SDRE_RESET_OK = 0,
    GNC_SDRE_RESET_BAD_CONFIG = -1,   ///< a weight, inertia, limit or angle out of range
    GNC_SDRE_RESET_SOLVER = -2,       ///< gnc_riccati_init failed (no arena installed, arena too small)
    GNC_SDRE_RESET_NOMINAL = -3       ///< the nominal problem had no converged solution
} gnc_sdre_reset_result_t;

/// Resets the module and, if `nominal` is not NULL, solves the CARE there (cold start) so
/// that the first update is warm-started and a good gain exists.
gnc_sdre_reset_result_t gnc_sdre_reset(const gnc_sdre_config_t *cfg, gnc_sdre_state_t *st, const gnc_sdre_inputs_t *nominal);

/// One control cycle: forms A(x), B, Q_bar(x), R, solves, applies the gain and limits.
void gnc_sdre_update(const gnc_sdre_config_t *cfg, gnc_sdre_state_t *st, const gnc_sdre_inputs_t *in, gnc_sdre_output_t *out);

/// Forms the SDRE problem of one cycle (no solve). False if an input is not finite or
/// degenerate (zero quaternion, target at the Moon's centre).
bool gnc_sdre_build_problem(const gnc_sdre_config_t *cfg, double cos_beta, const gnc_sdre_inputs_t *in, gnc_sdre_problem_t *p);

/// Structural patterns of A (12 x 12) and B (12 x 6) used by the solver (1 = may be nonzero).
void gnc_sdre_patterns(uint8_t *pattern_a, uint8_t *pattern_b);

/// Counters since the last reset.
gnc_sdre_counters_t gnc_sdre_counters(const gnc_sdre_state_t *st);

/// A representative final-approach operating point (30 m out, NRHO near aposelene, Table 6
/// target attitude), for tools and tests.
void gnc_sdre_example_inputs(gnc_sdre_inputs_t *in);

/// The SDRE problem at gnc_sdre_example_inputs() with gnc_sdre_config_default(). False on failure.
bool gnc_sdre_example_problem(gnc_sdre_problem_t *p);

#endif
