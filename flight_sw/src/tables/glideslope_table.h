/// @file glideslope_table.h
/// Precomputed fuel-optimal glideslope plan for the close-range V-bar leg (HP3 -> HP4), fixed format.
///
/// Generated on the ground by `ground-sim tables generate` (ground_sim.tables.glideslope): the LP of [U17]
/// §4.6 (guidance law #3) solved with HiGHS, with per-arc ELERM transition matrices along the scenario's
/// target orbit for the planned epoch (seed notes G18) and excursion bounds checked in continuous time.
/// The flight code does not solve the LP: it flies the stored plan. Definitions are in the generated file
/// flight_sw/src/tables/glideslope_table.c (never edit; a test regenerates it and fails on drift).
///
/// Suggested on-board use (closed-loop node targeting): at node k (time node[k].t_s from the leg start) with
/// the estimated relative state (rho, v), command
///   v_cmd = phi_rv_inv[k] * (node[k+1].rho_m - phi_rr[k] * rho),   dv = v_cmd - v        (k < node_count-1)
///   dv = v_final_mps - v                                                                 (last node)
/// which equals node[k].dv_mps when the state is on the plan, and re-aims at the next node otherwise.
///
/// Frames and units: target LVLH (Fehse: x = V-bar, y = -H, z = R-bar toward the Moon), metres, seconds,
/// m/s. Times are relative to the leg start (leg_epoch_s after the scenario epoch).
#ifndef GNC_GLIDESLOPE_TABLE_H
#define GNC_GLIDESLOPE_TABLE_H

#include <stdint.h>

/// Largest number of impulse nodes a plan may hold (N + 1 with N arcs).
#define GNC_GLS_MAX_NODES 16

/// One impulse node of the plan.
typedef struct {
    double t_s;              ///< impulse time from the leg start [s]
    double rho_m[3];         ///< planned position at the node, LVLH [m]
    double v_plus_mps[3];    ///< planned velocity just after the impulse, LVLH [m/s]
    double dv_mps[3];        ///< nominal impulse at the node, LVLH [m/s]
} gnc_gls_node_t;

/// Transition data of arc k (node k to node k+1), rows/columns in LVLH x, y, z.
typedef struct {
    double phi_rr[3][3];     ///< position-from-position block of Phi(t_k+1, t_k) [-]
    double phi_rv_inv[3][3]; ///< inverse of the position-from-velocity block [1/s]
    double phi_vr[3][3];     ///< velocity-from-position block [1/s]
    double phi_vv[3][3];     ///< velocity-from-velocity block [-]
    double delta_m;          ///< excursion bound of this hump, normal to the line (y and z for V-bar) [m]
    double excursion_m;      ///< largest excursion of the nominal plan over the arc, dense propagation [m]
} gnc_gls_arc_t;

/// A complete glideslope plan.
typedef struct {
    uint32_t node_count;                     ///< N + 1 impulses (node[0] at t = 0, node[N] at t = T)
    double leg_epoch_s;                      ///< leg start after the scenario epoch [s]
    double duration_s;                       ///< T, transfer time [s]
    double v_initial_mps[3];                 ///< velocity before the first impulse assumed by the plan [m/s]
    double v_final_mps[3];                   ///< velocity after the last impulse [m/s]
    double cost_mps;                         ///< sum over impulses of the 1-norm of dv (x, y, z) [m/s]
    gnc_gls_node_t node[GNC_GLS_MAX_NODES];  ///< nodes 0..node_count-1 (the rest zero)
    gnc_gls_arc_t arc[GNC_GLS_MAX_NODES - 1];///< arcs 0..node_count-2 (the rest zero)
} gnc_gls_plan_t;

/// The HP3 -> HP4 V-bar plan of the default scenario.
extern const gnc_gls_plan_t gnc_gls_hp3_hp4;
/// Provenance: generator and version, inputs (scenario, epoch, model, bounds) and the data sha256.
extern const char gnc_gls_provenance[];

#endif
