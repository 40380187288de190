# Real-time HIL: attitude_slew with the ground silent for 30 s from 50 s (the slew done, holding).
# The flight must coast on its own time: zero torque and thrust within 3 periods of the 2 s input
# age, SAFE (SENSOR_LOSS) 6 s after the last input; no FDIR detection. docs/fdir.md §1.
#   ground-sim run --scenario tests/integration/data/rt_ground_pause.yaml --mode hil --realtime
#
# Attitude slew: the chaser holds at HP2 of [B21] §7 (2.2 km, the medium range where [B21] §6.2 points
# the camera at the target; at HP3 the close-range relative attitude applies) with its camera axis
# 30 deg off the line of sight; the flight code's quaternion PID points it at the target.
# Passes when the final pointing error is below 0.5 deg.
name: attitude_slew_ground_pause_held
description: camera axis 30 deg off the target at the 2.2 km hold; the attitude controller points it at the target, non-ideal sensors and thrusters
seed: 2
duration_s: 150.0          # 300 control cycles
control_period_s: 0.5      # PWM period (2 Hz), [B21] §5.2
ideal: false
vehicle: heracles_lae
truth:
  moon: {ecc: 0.0549, nu0_rad: 0.0}
  target: {mean_anomaly_deg: 180.0}          # NRHO aposelene
  chaser:
    rho_m: [-900.3, -1909.7, 477.7]      # HP2 ([B21] §7): medium range, the target-pointing band
    rho_dot_mps: [0.0, 0.0, 0.0]
    # 30 deg about [0, 0.6, 0.8] (desired axes) from the pointing attitude at HP2 (65.4 deg from LVLH),
    # q_c/l = q_d/l (x) q_err, scalar first
    q_cl: [0.68381552, -0.05425958, 0.25733393, 0.68061111]
    w_cl_rps: [0.0, 0.0, 0.0]
success:
  kind: attitude
  att_err_deg: 0.5
faults:
  # the ground goes silent for 30 s in real time (a paused ground process): no tick, no sensor, no ephemeris
  - {type: tick_stop, start_s: 50.0, end_s: 80.0}
  - {type: frame_loss, frames: ground, probability: 1.0, start_s: 50.0, end_s: 80.0}
