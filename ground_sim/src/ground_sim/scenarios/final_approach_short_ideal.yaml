# The last part of the approach: the chaser enters the final corridor 12 m behind the Gateway (9 m port to
# port) and the flight code's SDRE (Newton-Kleinman on KLU, every cycle) brings the ports together inside the
# 25 deg approach cone. At least 1 000 control cycles with the SDRE active ([B21] §6.3).
name: final_approach_short_ideal
description: SDRE final approach from 12 m to port contact, perfect sensors and ideal thrusters
seed: 11
duration_s: 900.0          # 1 800 cycles at most; the run ends at contact (flight mode BERTHED)
control_period_s: 0.5
ideal: true
vehicle: heracles_lae
flight: {start_mode: final}
truth:
  moon: {ecc: 0.0549, nu0_rad: 0.0}
  target: {mean_anomaly_deg: 180.0}
  chaser:
    rho_m: [-12.0, 0.4, -0.3]
    rho_dot_mps: [0.02, 0.0, 0.0]
    q_cl: [1.0, 0.0, 0.0, 0.0]
    w_cl_rps: [0.0, 0.0, 0.0]
success:
  kind: berthing
  pos_err_m: 0.10
  speed_mps: 0.01
  att_err_deg: 1.0
  rate_dps: 0.05
  cone_range_m: 15.0
