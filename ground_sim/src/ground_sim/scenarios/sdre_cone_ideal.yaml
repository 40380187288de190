# [B21] Table 6: the SDRE with the approach-cone constraint from 10.8 km, 21.8 deg off the cone axis
# (inside the 25 deg cone), perfect sensors and actuators as in the paper. It must stay inside the cone and
# converge. q_c/l and q_t/l of Table 6 are normalised (seed notes 2.1); the target attitude follows the
# vehicle file's limit cycle (amplitude 1 deg here; Table 6 allows up to 5 deg).
name: sdre_cone_ideal
description: "final approach from 10.8 km inside the 25 deg approach cone ([B21] Table 6 start), perfect sensors and ideal thrusters"
seed: 6
duration_s: 21600.0
control_period_s: 0.5
ideal: true
vehicle: heracles_lae
flight: {start_mode: final}
truth:
  moon: {ecc: 0.0549, nu0_rad: 0.0}
  target: {mean_anomaly_deg: 180.0}
  chaser:
    rho_m: [-10000.0, 0.0, -4000.0]
    rho_dot_mps: [0.0, 0.0, 0.0]
    q_cl: [0.99996215, 0.0, 0.0, 0.00869967]
    w_cl_rps: [0.0, 0.01, 0.0]
success:
  kind: berthing
  pos_err_m: 0.10
  speed_mps: 0.01
  att_err_deg: 1.0
  rate_dps: 0.05
  cone_range_m: 20000.0
