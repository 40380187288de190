/// @file alloc.h
/// Look-up-table thruster allocation with PWM quantisation (seed notes G10).
///
/// For a demand tau = [Fx, Fy, Fz, Nx, Ny, Nz] (body axes, N and N.m) and a table of duty
/// vectors per unit positive / negative demand on each axis:
///   delta = sum_i max(tau_i, 0) L_i+ + max(-tau_i, 0) L_i-       (16 duty cycles)
///   if max(delta) > 1: delta /= max(delta)                        (uniform scaling keeps the direction)
///   t_on,j = round(delta_j T_PWM / q) q, q = 0.125 ms             (the ICD resolution)
///   t_on,j < t_min  ->  t_on,j = 0                                (minimum impulse bit)
/// The minimum-impulse rule drops (never rounds up) pulses shorter than t_min: the valve cannot
/// make them repeatably, and dropping keeps the delivered impulse <= the demand. The cost is a
/// dead band of about t_min/T_PWM of the axis authority. Every duty stays in [0, 1].
/// On-times are returned as integer ticks of q, the unit the ICD carries.
///
/// gnc_alloc_run_carry() removes the dead band by error feedback (a first-order sigma-delta per
/// thruster): the impulse a thruster owes (a dropped sub-minimum pulse, or the rounding remainder)
/// is added to its next demand, so a small steady command is delivered as a minimum-length pulse
/// every few periods and the average impulse follows the command to within one minimum pulse.
/// Why per thruster and not "fewer thrusters": the LUT pairs thrusters so that a force makes no
/// torque; carrying each thruster's own remainder keeps the pairs firing together (equal duties
/// accumulate identically), whereas concentrating a force on one thruster would add a torque.
/// The owed impulse is bounded (below one minimum pulse, above -half a tick) and forgotten when
/// the demand stops asking that thruster (duty 0): a remainder never fires against a new command.
/// gnc_alloc_realised() gives the wrench the on-times actually make (for the navigation filter).
#ifndef GNC_ALLOC_H
#define GNC_ALLOC_H

#include <stdbool.h>
#include <stdint.h>

#include "vehicle_params.h"

#define GNC_ALLOC_THRUSTERS GNC_VEHICLE_THRUSTER_COUNT  ///< Thrusters on the chaser (the vehicle file).
#define GNC_ALLOC_DOF 6U         ///< Demand axes Fx, Fy, Fz [N], Nx, Ny, Nz [N.m].
#define GNC_ALLOC_TICK_S 0.000125  ///< On-time resolution of the ICD [s].

/// A duty table: pos[i][j] / neg[i][j] = duty of thruster j per unit positive / negative demand
/// on axis i [1/N or 1/(N.m)]. Points at constant data (e.g. the generated thruster_lut.h arrays).
typedef struct {
    const double (*pos)[GNC_ALLOC_THRUSTERS];  ///< [GNC_ALLOC_DOF][GNC_ALLOC_THRUSTERS]
    const double (*neg)[GNC_ALLOC_THRUSTERS];  ///< [GNC_ALLOC_DOF][GNC_ALLOC_THRUSTERS]
} gnc_alloc_table_t;

/// Constant parameters.
typedef struct {
    double pwm_period_s;  ///< T_PWM, the control period the on-times start from [s] (> 0, <= 1.0238 s).
    double min_on_s;      ///< Minimum on-time; shorter pulses are dropped [s] (>= 0).
} gnc_alloc_config_t;

/// Result of one allocation.
typedef struct {
    uint16_t on_ticks[GNC_ALLOC_THRUSTERS];  ///< On-time from the period start, in GNC_ALLOC_TICK_S.
    double duty[GNC_ALLOC_THRUSTERS];        ///< Duty after scaling, before quantisation, in [0, 1].
    double scale;                            ///< Uniform scale applied (1 if not saturated).
    uint8_t dropped;                         ///< Thrusters zeroed by the minimum-impulse rule.
} gnc_alloc_output_t;

/// Error-feedback state of gnc_alloc_run_carry(): the impulse each thruster owes, in ticks.
typedef struct {
    double owed_ticks[GNC_ALLOC_THRUSTERS];  ///< in [-0.5, min on-time) ticks
} gnc_alloc_carry_t;

/// Thruster geometry (points at constant data, e.g. the generated thruster_lut.h arrays).
typedef struct {
    const double (*position_m)[3];  ///< [GNC_ALLOC_THRUSTERS][3] application points, body, from the CoM [m]
    const double (*direction)[3];   ///< [GNC_ALLOC_THRUSTERS][3] unit force directions on the chaser, body [-]
    const double *force_n;          ///< thrust of each thruster when on [N]
    double eff_c1;                  ///< impulse-bit efficiency eta = exp(-c1 / (1000 t_on + c2 / (1000 t_off))) [-]
    double eff_c2;                  ///< ([B21] eq 26, t in s); c1 = 0 is an ideal valve (eta = 1) [-]
} gnc_alloc_geometry_t;

/// The valve models the flight can be configured for (the vehicle file, vehicle_params.h): the real
/// valves of the vehicle ([B21] eqs 25-29: a minimum on-time, the eq 26 impulse-bit efficiency) and the
/// simulator's ideal ones (scenario `ideal: true`: any on-time fired as commanded, eta = 1). The flight
/// is told which it has (gnc_mission_config_t.thrusters); everything sized from the valves follows it.
typedef enum {
    GNC_THRUSTERS_NONIDEAL = 0,  ///< the vehicle's real valves (default)
    GNC_THRUSTERS_IDEAL = 1      ///< ideal valves
} gnc_thrusters_t;
#define GNC_THRUSTER_MODELS 2U  ///< Number of gnc_thrusters_t values.

/// One valve model (generated vehicle data, SI units).
typedef struct {
    double min_on_s;  ///< shortest on-time the valves make; shorter commands are dropped [s] (>= 0)
    double eff_c1;    ///< [B21] eq 26 efficiency c1 [-] (0: eta = 1)
    double eff_c2;    ///< [B21] eq 26 efficiency c2 [-]
} gnc_alloc_valve_t;

/// True if `model` is a gnc_thrusters_t value.
bool gnc_alloc_thrusters_ok(uint32_t model);

/// The valve model `model` (vehicle_params.h), or NULL if it is not one.
const gnc_alloc_valve_t *gnc_alloc_valve(uint32_t model);

/// The flight thruster geometry with the efficiency of valve model `model`, or NULL if it is not one
/// (GNC_THRUSTERS_NONIDEAL gives gnc_alloc_flight_geometry()).
const gnc_alloc_geometry_t *gnc_alloc_geometry(uint32_t model);

/// True if the table entries are finite and >= 0 and the config is usable.
bool gnc_alloc_check(const gnc_alloc_table_t *table, const gnc_alloc_config_t *cfg);

/// Allocates `tau` (non-finite components are treated as 0 and reported by the return value:
/// false if any was). Table and config must pass `gnc_alloc_check` (asserted on the config).
bool gnc_alloc_run(const gnc_alloc_table_t *table, const gnc_alloc_config_t *cfg,
                   const double tau[GNC_ALLOC_DOF], gnc_alloc_output_t *out);

/// Forgets every owed impulse.
void gnc_alloc_carry_reset(gnc_alloc_carry_t *carry);

/// gnc_alloc_run() with error feedback of the sub-minimum and rounding remainders (file comment).
/// Deterministic: the result depends only on `tau` and `carry`. `dropped` counts the thrusters
/// whose pulse was deferred this period. Same return value as gnc_alloc_run().
bool gnc_alloc_run_carry(const gnc_alloc_table_t *table, const gnc_alloc_config_t *cfg,
                         const double tau[GNC_ALLOC_DOF], gnc_alloc_carry_t *carry, gnc_alloc_output_t *out);

/// Period-average body force [N] and torque about the CoM [N m] that `on_ticks` make:
/// sum_j eta(t_on,j, T - t_on,j) (t_on,j / T) F [d_j; p_j x d_j], eta the geometry's impulse-bit
/// efficiency (short pulses deliver less than F t_on). `period_s` > 0 (asserted).
void gnc_alloc_realised(const gnc_alloc_geometry_t *geom, const uint16_t on_ticks[GNC_ALLOC_THRUSTERS],
                        double period_s, double force_n[3], double torque_nm[3]);

/// The impulse-bit efficiency eta(t_on, t_off) of the geometry ([B21] eq 26, as gnc_alloc_realised
/// uses it): 0 for no pulse, 1 for an ideal valve or a pulse through the whole period.
double gnc_alloc_efficiency(const gnc_alloc_geometry_t *geom, double t_on_s, double t_off_s);

/// The flight thruster geometry (flight_sw/src/tables/thruster_lut.h) with the calibrated efficiency
/// of the HERACLES RCS (c1 = 5, c2 = 50: 0.61 at 10 ms, 0.95 at 100 ms; the vehicle data file's
/// thruster characterisation, ground_sim/src/ground_sim/vehicles/heracles_lae.yaml).
const gnc_alloc_geometry_t *gnc_alloc_flight_geometry(void);

/// The flight table: the generated flight_sw/src/tables/thruster_lut.h (ground LP, [B21] eq 33).
const gnc_alloc_table_t *gnc_alloc_flight_table(void);

#endif
