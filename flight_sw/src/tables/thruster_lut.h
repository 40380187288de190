/// @file thruster_lut.h
/// Thruster allocation look-up table (generated data, fixed format).
///
/// The table is generated on the ground by `ground-sim tables generate` (module ground_sim.tables.thruster_lut)
/// from the vehicle file's 16-thruster layout: for each of the 12 signed unit demands it solves the
/// minimum-sum-duty LP of [B21] eq 33 (min sum(delta) s.t. F B_s delta = +-e_i, 0 <= delta <= 1) with HiGHS,
/// picks the most balanced optimal duty vector and stores it. The definitions live in the generated file
/// flight_sw/src/tables/thruster_lut.c; never edit that file by hand (a test regenerates it and fails on drift).
///
/// On-board law (seed notes G10): for a demanded body wrench tau = [Fx, Fy, Fz, Nx, Ny, Nz],
///   delta_j = sum_i max(tau_i, 0) * gnc_thruster_lut_pos[i][j] + max(-tau_i, 0) * gnc_thruster_lut_neg[i][j],
/// scaled down uniformly if any delta_j > 1; the on-time of thruster j over a PWM period T is delta_j * T.
/// Then F * B_s * delta = tau exactly (to rounding) whenever no scaling was needed.
///
/// Frames and units: chaser body axes at the CoM (principal axes; x = camera/docking axis). Forces in N,
/// torques in N*m, positions in m, duty fractions dimensionless.
#ifndef GNC_THRUSTER_LUT_H
#define GNC_THRUSTER_LUT_H

#include "vehicle_params.h"

/// Number of reaction-control thrusters ([B21] §5.2: 16 x 10 N), the vehicle file's (vehicle_params.h).
#define GNC_THRUSTER_COUNT GNC_VEHICLE_THRUSTER_COUNT
/// Number of allocated wrench axes: Fx, Fy, Fz (N), Nx, Ny, Nz (N*m), in this order.
#define GNC_ALLOC_AXES 6

/// Duty fraction of thruster j per unit of POSITIVE demand on axis i (per N for i < 3, per N*m for i >= 3).
/// All entries >= 0.
extern const double gnc_thruster_lut_pos[GNC_ALLOC_AXES][GNC_THRUSTER_COUNT];
/// Duty fraction of thruster j per unit of NEGATIVE demand on axis i (a demand of -1 N or -1 N*m).
/// All entries >= 0.
extern const double gnc_thruster_lut_neg[GNC_ALLOC_AXES][GNC_THRUSTER_COUNT];
/// Thrust of each thruster when on [N] (all thrusters equal).
extern const double gnc_thruster_force_n;
/// Thruster application point p_j, chaser body axes, from the CoM [m].
extern const double gnc_thruster_position_m[GNC_THRUSTER_COUNT][3];
/// Unit direction d_j of the force the thruster exerts on the chaser, chaser body axes [-].
/// Column j of B_s is [d_j; p_j x d_j].
extern const double gnc_thruster_direction[GNC_THRUSTER_COUNT][3];
/// Provenance: generator name and version, the inputs (vehicle data digest, LP settings) and the sha256
/// of the generated data text. NUL-terminated.
extern const char gnc_thruster_lut_provenance[];

#endif
