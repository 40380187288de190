# Attitude slew: the chaser holds 100 m behind the Gateway on V-bar (HP3 of [B21] §7) with its camera
# axis 30 deg off the line of sight; the flight code's quaternion PID points it at the target.
# Passes when the final pointing error is below 0.5 deg (issue 2 acceptance).
name: attitude_slew_ideal
description: 30 deg initial pointing error at the HP3 V-bar hold converges by target-pointing PID
seed: 2
duration_s: 150.0          # 300 control cycles
control_period_s: 0.5      # PWM period (2 Hz), [B21] §5.2
ideal: true
vehicle: heracles_lae
truth:
  moon: {ecc: 0.0549, nu0_rad: 0.0}
  target: {mean_anomaly_deg: 180.0}          # NRHO aposelene
  chaser:
    rho_m: [-100.0, 0.0, 0.0]
    rho_dot_mps: [0.0, 0.0, 0.0]
    # 30 deg about the unit axis [0, 0.6, 0.8] (LVLH), scalar first
    q_cl: [0.965925826289, 0.0, 0.155291427062, 0.207055236082]
    w_cl_rps: [0.0, 0.0, 0.0]
sensors: {}
success:
  kind: attitude
  att_err_deg: 0.5
