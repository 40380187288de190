# The whole approach of [B21] §7: HP0 (50.9 km) -> HP1 -> HP2 -> HP3 -> HP4 berthing, transfers of 40, 12,
# 8 and 6 h, target on the 9:2 southern L2 NRHO with HP0 at mean anomaly 113 deg, non-ideal sensors and
# thrusters. Two-impulse transfers from the ELERM transfer table, glideslope LP table, SDRE at the end.
# The flight sequences itself (auto-sequence): each hold point is held until its planned departure
# (5 h at HP0, 1 h at HP1, 2 h at HP2, 1 h at HP3: ground_sim/tables/mission.py) and until its
# navigation is converged enough for an open-loop leg; no ground command is needed.
name: heracles_full
description: "the whole approach, hold points HP0 (50.9 km) to berthing ([B21] §7), non-ideal sensors and thrusters"
seed: 1
duration_s: 280800.0       # 78 h: 66 h of transfers, 9 h of holds, 3 h margin
control_period_s: 0.5
ideal: false
vehicle: heracles_lae
truth:
  moon: {ecc: 0.0549, nu0_rad: 0.0}
  target: {mean_anomaly_deg: 113.0}
  chaser:
    rho_m: [-50000.0, -7602.4, 5994.6]
    rho_dot_mps: [0.0, 0.0, 0.0]
    q_cl: [1.0, 0.0, 0.0, 0.0]
    w_cl_rps: [0.0, 0.0, 0.0]
success:
  kind: berthing
  pos_err_m: 0.10
  speed_mps: 0.01
  att_err_deg: 1.0
  rate_dps: 0.05
  cone_range_m: 15.0
