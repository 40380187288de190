/// @file thruster_lut_failed.h
/// Thruster allocation look-up tables with one thruster isolated (generated data, fixed format).
///
/// Generated on the ground by `ground-sim tables generate` (ground_sim.tables.thruster_lut.build_failed_luts)
/// from the same vehicle layout as thruster_lut.h: for each thruster f, the nominal method (the [B21] eq 33
/// minimum-sum-duty LP per signed unit demand, then the most balanced optimal duty vector) run on the other
/// 15 thrusters; column f is zero, so an isolated thruster is never commanded. The definitions live in the
/// generated file flight_sw/src/tables/thruster_lut_failed.c (never edit it; a test regenerates it and fails
/// on drift). Same on-board law, frames and units as thruster_lut.h; the allocation switches to table f when
/// the thruster FDIR (gnc/fdir.h) isolates thruster f.
#ifndef GNC_THRUSTER_LUT_FAILED_H
#define GNC_THRUSTER_LUT_FAILED_H

#include "thruster_lut.h"

/// Duty of thruster j per unit POSITIVE demand on axis i with thruster f isolated: [f][i][j] (column f zero).
extern const double gnc_thruster_lut_failed_pos[GNC_THRUSTER_COUNT][GNC_ALLOC_AXES][GNC_THRUSTER_COUNT];
/// Same for a NEGATIVE unit demand.
extern const double gnc_thruster_lut_failed_neg[GNC_THRUSTER_COUNT][GNC_ALLOC_AXES][GNC_THRUSTER_COUNT];
/// Provenance: generator, inputs (vehicle data digest, method) and the sha256 of the data text.
extern const char gnc_thruster_lut_failed_provenance[];

#endif
