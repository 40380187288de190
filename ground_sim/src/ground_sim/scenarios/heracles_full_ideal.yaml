# The whole approach of [B21] §7: HP0 (50.9 km) -> HP1 -> HP2 -> HP3 -> HP4 berthing, transfers of 40, 12,
# 8 and 6 h, target on the 9:2 southern L2 NRHO with HP0 at mean anomaly 113 deg, non-ideal sensors and
# thrusters. Two-impulse transfers from the ELERM transfer table, glideslope LP table, SDRE at the end.
name: heracles_full_ideal
description: "the whole approach, hold points HP0 (50.9 km) to berthing ([B21] §7), perfect sensors and ideal thrusters"
seed: 1
duration_s: 280800.0       # 78 h: 66 h of transfers, 9 h of holds, 3 h margin
control_period_s: 0.5
ideal: true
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
