// The flight allocation table: a view of the generated look-up table (flight_sw/src/tables/thruster_lut.h).
#include "gnc/alloc.h"

#include <stddef.h>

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

// The two valve models of the vehicle file, indexed by gnc_thrusters_t.
static const gnc_alloc_valve_t valves[GNC_THRUSTER_MODELS] = {
    {GNC_VEHICLE_THRUSTER_MIN_ON_S, GNC_VEHICLE_THRUSTER_EFF_C1, GNC_VEHICLE_THRUSTER_EFF_C2},
    {GNC_VEHICLE_THRUSTER_IDEAL_MIN_ON_S, GNC_VEHICLE_THRUSTER_IDEAL_EFF_C1, GNC_VEHICLE_THRUSTER_IDEAL_EFF_C2}};
GNC_STATIC_ASSERT(GNC_THRUSTERS_NONIDEAL == 0, nonideal_is_valves_0);
GNC_STATIC_ASSERT(GNC_THRUSTERS_IDEAL == 1, ideal_is_valves_1);

static const gnc_alloc_geometry_t ideal_geometry = {gnc_thruster_position_m, gnc_thruster_direction,
                                                    &gnc_thruster_force_n, GNC_VEHICLE_THRUSTER_IDEAL_EFF_C1,
                                                    GNC_VEHICLE_THRUSTER_IDEAL_EFF_C2};

bool gnc_alloc_thrusters_ok(uint32_t model)
{
    return model < GNC_THRUSTER_MODELS;
}

const gnc_alloc_valve_t *gnc_alloc_valve(uint32_t model)
{
    return gnc_alloc_thrusters_ok(model) ? &valves[model] : NULL;
}

const gnc_alloc_geometry_t *gnc_alloc_geometry(uint32_t model)
{
    if (!gnc_alloc_thrusters_ok(model)) {
        return NULL;
    }
    return (model == (uint32_t)GNC_THRUSTERS_IDEAL) ? &ideal_geometry : &flight_geometry;
}
