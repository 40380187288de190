# HP3 -> HP4 of [B21] §7: hold 100 m behind the Gateway on V-bar, then the fuel-optimal glideslope plan from
# the precomputed LP table (ELERM transition matrices), then the SDRE to berthing; 6 h planned.
name: final_approach
description: from the 100 m hold (HP3) along the glideslope, then the final approach to berthing, non-ideal sensors and thrusters
seed: 5
duration_s: 25200.0
control_period_s: 0.5
ideal: false
vehicle: heracles_lae
truth:
  moon: {ecc: 0.0549, nu0_rad: 0.0}
  target: {mean_anomaly_deg: 180.0}
  chaser:
    rho_m: [-100.0, 0.0, 0.0]
    rho_dot_mps: [0.0, 0.0, 0.0]
    q_cl: [1.0, 0.0, 0.0, 0.0]
    w_cl_rps: [0.0, 0.0, 0.0]
# GO after 5 min of hold: the flight departs only on a converged navigation (|sigma_v| <= 3 mm/s,
# about 2 min on the WAC at 100 m) and rejects an earlier GO.
commands:
  - {t_s: 300.0, command: GO}
success:
  kind: berthing
  pos_err_m: 0.10
  speed_mps: 0.01
  att_err_deg: 1.0
  rate_dps: 0.05
  cone_range_m: 15.0
