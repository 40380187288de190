/// @file transfer_table.h
/// Two-impulse hold-point transfer data (HP0 -> HP1 -> HP2 -> HP3), fixed format.
///
/// Generated on the ground by `ground-sim tables generate` (ground_sim.tables.transfer) from ELERM transition
/// matrices along the scenario's target orbit; the adjoint (dual-system) method of [B21] A1-A19 and the
/// forward STM give the same data (tested to 1e-9 relative). Definitions are in the generated file
/// flight_sw/src/tables/transfer_table.c (never edit; a test regenerates it and fails on drift).
///
/// On-board use, with the estimated state x0 = [rho; rhodot] at the leg start (first impulse at t = 0,
/// second at t = duration_s, seed notes G11):
///   d1 = y_rho_inv * (rho_f - X_rho * x0)           X_rho = rows 0..2 of x_f0
///   d2 = rhodot_f - (X_rhodot * x0 + y_rhodot * d1)  X_rhodot = rows 3..5 of x_f0
/// which gives dv1_mps / dv2_mps for the nominal x0.
///
/// Frames and units: target LVLH (Fehse: x = V-bar, y = -H, z = R-bar toward the Moon), metres, seconds,
/// m/s; state order [x, y, z, vx, vy, vz]. Times relative to the leg start (leg_epoch_s after the epoch).
#ifndef GNC_TRANSFER_TABLE_H
#define GNC_TRANSFER_TABLE_H

#include <stdint.h>

/// Number of open-loop two-impulse legs (HP0->HP1, HP1->HP2, HP2->HP3).
#define GNC_XFER_LEG_COUNT 3

/// One transfer leg.
typedef struct {
    uint32_t from_hp;            ///< index of the departure hold point
    uint32_t to_hp;              ///< index of the arrival hold point
    double leg_epoch_s;          ///< leg start after the scenario epoch [s]
    double duration_s;           ///< time of flight t_f - t_0 [s]
    double rho0_m[3];            ///< nominal departure position (the HP) [m]
    double rhodot0_mps[3];       ///< nominal departure velocity (before the first impulse) [m/s]
    double rhof_m[3];            ///< aim position at t_f [m]
    double rhodotf_mps[3];       ///< aim velocity after the second impulse [m/s]
    double x_f0[6][6];           ///< Xbar(t_f - t_0) = Phi(t_f, t_0), units m, s, m/s [mixed]
    double y_rho_inv[3][3];      ///< inverse of Ybar_rho(t_f - t_1) = Phi_rho,rhodot(t_f, t_1) [1/s]
    double y_rhodot[3][3];       ///< Ybar_rhodot(t_f - t_1) = Phi_rhodot,rhodot(t_f, t_1) [-]
    double dv1_mps[3];           ///< nominal first impulse at t = 0 [m/s]
    double dv2_mps[3];           ///< nominal second impulse at t = duration_s [m/s]
} gnc_xfer_leg_t;

/// The legs in flight order.
extern const gnc_xfer_leg_t gnc_xfer_legs[GNC_XFER_LEG_COUNT];
/// Provenance: generator and version, inputs (scenario, epoch, hold points, TOFs) and the data sha256.
extern const char gnc_xfer_provenance[];

#endif
