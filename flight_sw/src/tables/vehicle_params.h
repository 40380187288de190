/* Physical facts of the chaser, the target and the sensors (the vehicle file).
 * GENERATED FILE - do not edit. Regenerate with: ground-sim tables generate
 * Source: ground_sim/src/ground_sim/vehicles/heracles_lae.yaml (provenance: file and sha256).
 * SI units unless the name says otherwise; body axes are principal axes at the CoM.
 * Generator: ground_sim.tables 1.0.0; data sha256: 94bafe072662bad5f82735a213eb472f2f2d5e1a31ddd1cfecaf75b511aed09a
 */
#ifndef GNC_VEHICLE_PARAMS_H
#define GNC_VEHICLE_PARAMS_H

#define GNC_VEHICLE_PARAMS_PROVENANCE \
    "generator=ground_sim.tables 1.0.0; inputs={\"vehicle\":\"heracles_lae.yaml (packaged)\",\"vehicle_sha256\":\"10117a86a3a1db4793ee8bdf79a42ac0ec29b4d31e0ae32a215ebba5a6d3b296\"}; sha256=94bafe072662bad5f82735a213eb472f2f2d5e1a31ddd1cfecaf75b511aed09a"

/* data: everything below this line is covered by sha256 in the provenance string */
/** chaser mass [kg] (chaser.mass_kg) */
#define GNC_VEHICLE_MASS_KG 1000.0
/** chaser principal moment about body x [kg m^2] (chaser.inertia_kgm2[0]) */
#define GNC_VEHICLE_INERTIA_X_KGM2 1100.0
/** chaser principal moment about body y [kg m^2] (chaser.inertia_kgm2[1]) */
#define GNC_VEHICLE_INERTIA_Y_KGM2 600.0
/** chaser principal moment about body z [kg m^2] (chaser.inertia_kgm2[2]) */
#define GNC_VEHICLE_INERTIA_Z_KGM2 600.0
/** chaser cylinder radius [m] (chaser.radius_m) */
#define GNC_VEHICLE_CHASER_RADIUS_M 1.5
/** chaser docking port r_pc, body x [m] (chaser.docking_port_m[0]) */
#define GNC_VEHICLE_CHASER_PORT_X_M 0.40000000000000002
/** chaser docking port r_pc, body y [m] (chaser.docking_port_m[1]) */
#define GNC_VEHICLE_CHASER_PORT_Y_M 0.0
/** chaser docking port r_pc, body z [m] (chaser.docking_port_m[2]) */
#define GNC_VEHICLE_CHASER_PORT_Z_M 0.0
/** reaction-control thrusters (chaser.thrusters.layout) */
#define GNC_VEHICLE_THRUSTER_COUNT 16U
/** shortest on-time the valves make; shorter commands are dropped [s] (thrusters.min_on_time_s) */
#define GNC_VEHICLE_THRUSTER_MIN_ON_S 0.01
/** impulse-bit efficiency c1, [B21] eq 26 [-] (thrusters.efficiency.c1) */
#define GNC_VEHICLE_THRUSTER_EFF_C1 5.0
/** impulse-bit efficiency c2, [B21] eq 26 [-] (thrusters.efficiency.c2) */
#define GNC_VEHICLE_THRUSTER_EFF_C2 50.0
/** ideal valves: shortest on-time they make [s] (vehicle.thrusters.ideal_valves) */
#define GNC_VEHICLE_THRUSTER_IDEAL_MIN_ON_S 0.0
/** ideal valves: efficiency c1, 0 = eta 1 [-] (vehicle.thrusters.ideal_valves) */
#define GNC_VEHICLE_THRUSTER_IDEAL_EFF_C1 0.0
/** ideal valves: efficiency c2 [-] (vehicle.thrusters.ideal_valves) */
#define GNC_VEHICLE_THRUSTER_IDEAL_EFF_C2 50.0
/** target length [m] (target.length_m) */
#define GNC_VEHICLE_TARGET_LENGTH_M 5.0
/** target docking port r_pt, target body x [m] (target.docking_port_m[0]) */
#define GNC_VEHICLE_TARGET_PORT_X_M (-2.5)
/** target docking port r_pt, target body y [m] (target.docking_port_m[1]) */
#define GNC_VEHICLE_TARGET_PORT_Y_M 0.0
/** target docking port r_pt, target body z [m] (target.docking_port_m[2]) */
#define GNC_VEHICLE_TARGET_PORT_Z_M 0.0
/** approach cone half-angle [deg] (target.approach_cone_half_angle_deg) */
#define GNC_VEHICLE_CONE_HALF_ANGLE_DEG 25.0
/** NAC pixel angular size [rad] (sensors.ang_px_rad) */
#define GNC_VEHICLE_ANG_PX_RAD 5.0000000000000002e-05
/** ISL + NAC above this range [m] (sensors.isl_min_range_m) */
#define GNC_VEHICLE_ISL_MIN_RANGE_M 10000.0
/** WAC below this range [m] (sensors.wac_max_range_m) */
#define GNC_VEHICLE_WAC_MAX_RANGE_M 1000.0
/** ISL range error, 1 sigma per metre of range [-] (sensors.isl_range_sigma_frac) */
#define GNC_VEHICLE_ISL_RANGE_SIGMA_FRAC 0.029999999999999999
/** NAC lateral error per target length [-] (sensors.far_lateral_frac_of_size) */
#define GNC_VEHICLE_FAR_LATERAL_FRAC_OF_SIZE 1.0
/** WAC range error, 1 sigma per metre of range [-] (sensors.wac_range_sigma_frac) */
#define GNC_VEHICLE_WAC_RANGE_SIGMA_FRAC 0.02
/** WAC relative-attitude error bound [deg] (sensors.wac_attitude_max_deg) */
#define GNC_VEHICLE_WAC_ATTITUDE_MAX_DEG 5.0
/** docking camera below this range [m] (sensors.dcam_max_range_m) */
#define GNC_VEHICLE_DCAM_MAX_RANGE_M 5.0
/** docking camera position error, 1 sigma floor per axis [m] (sensors.dcam_pos_floor_m) */
#define GNC_VEHICLE_DCAM_POS_FLOOR_M 0.001
/** docking camera position error, 1 sigma per metre of range [-] (sensors.dcam_pos_frac) */
#define GNC_VEHICLE_DCAM_POS_FRAC 0.001
/** docking camera relative-attitude error, 1 sigma per axis [deg] (sensors.dcam_attitude_sigma_deg) */
#define GNC_VEHICLE_DCAM_ATTITUDE_SIGMA_DEG 0.10000000000000001
/** velocity error per metre of position error, eq 23 [1/s] (sensors.velocity_noise_sigma_per_s) */
#define GNC_VEHICLE_VELOCITY_NOISE_SIGMA_PER_S 0.01

#endif /* GNC_VEHICLE_PARAMS_H */
