// The flight allocation table: a view of the generated look-up table (flight_sw/src/tables/thruster_lut.h).
#include "gnc/alloc.h"
#include "gnc/gnc_assert.h"
#include "thruster_lut.h"

// The generated table must have the shape this module allocates for.
GNC_STATIC_ASSERT(GNC_THRUSTER_COUNT == GNC_ALLOC_THRUSTERS, lut_thruster_count_differs_from_GNC_ALLOC_THRUSTERS);
GNC_STATIC_ASSERT(GNC_ALLOC_AXES == GNC_ALLOC_DOF, lut_axes_differ_from_GNC_ALLOC_DOF);

static const gnc_alloc_table_t flight_table = {gnc_thruster_lut_pos, gnc_thruster_lut_neg};

const gnc_alloc_table_t *gnc_alloc_flight_table(void)
{
    return &flight_table;
}

static const gnc_alloc_geometry_t flight_geometry = {gnc_thruster_position_m, gnc_thruster_direction,
                                                     &gnc_thruster_force_n, GNC_VEHICLE_THRUSTER_EFF_C1,
                                                     GNC_VEHICLE_THRUSTER_EFF_C2};

const gnc_alloc_geometry_t *gnc_alloc_flight_geometry(void)
{
    return &flight_geometry;
}
