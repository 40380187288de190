# Fault campaign of the SDRE final approach (final_approach_short, 12 m to contact): each run draws one
# fault family below (weights: a nominal run in eight) and its parameters, from the campaign seed and the
# run index, on top of the run's own simulator seed (sensor noise, thrust noise and misalignment). Nothing
# else is dispersed, so a failure is the fault's. The families and their ranges are argued in
# docs/campaigns.md; the single-fault cases of the fault matrix (docs/validation.md) are the seeded corners.
description: SDRE final approach from 12 m with one drawn fault per run (thrusters, sensors, frames, restart)
scenario: final_approach_short
runs: 200
seed: 3
run_timeout_s: 3600
faults:
  - {type: none, weight: 1}
  - type: thruster_stuck_off
    thruster: {integers: {low: 0, high: 15}}
    start_s: {uniform: {low: 10.0, high: 450.0}}
  - type: thruster_degraded
    thruster: {integers: {low: 0, high: 15}}
    factor: {uniform: {low: 0.2, high: 0.8}}
    start_s: {uniform: {low: 10.0, high: 450.0}}
  - type: thruster_stuck_on
    thruster: {integers: {low: 0, high: 15}}
    start_s: {uniform: {low: 10.0, high: 450.0}}
  - type: sensor_outage
    sensor: {choice: [wac, star_tracker, gyro]}
    start_s: {uniform: {low: 10.0, high: 400.0}}
    duration_s: {uniform: {low: 2.0, high: 60.0}}
  - type: frame_loss
    frames: {choice: [all, sensors, ticks, commands, flight]}
    probability: {uniform: {low: 0.0, high: 0.1}}
  - type: frame_corrupt
    frames: all
    probability: {uniform: {low: 0.0, high: 0.05}}
    bits: {integers: {low: 1, high: 3}}
  - type: flight_restart
    t_s: {uniform: {low: 10.0, high: 450.0}}
