# Monte Carlo of the whole approach HP0 -> HP4 (heracles_full, 78 h simulated per run): 100 dispersed runs.
# Sources and reasoning in docs/campaigns.md; the per-run simulator seed redraws the noise processes.
description: "[B21] hold-point sequence HP0 -> HP4: HP0 state, epoch, mass properties, thrust and target motion dispersed"
scenario: heracles_full
runs: 100
seed: 2
run_timeout_s: 86400
dispersions:
  # Arrival at HP0 (50.9 km) as delivered by the far-range phase: 3-sigma 1.5 km per axis, 0.15 m/s.
  truth.chaser.rho_m: {normal: {sigma: 500.0, truncate_sigma: 3}, apply: add}
  truth.chaser.rho_dot_mps: {normal: {sigma: 0.05, truncate_sigma: 3}, apply: add}
  truth.chaser.w_cl_rps: {normal: {sigma: 1.0e-4, truncate_sigma: 3}, apply: add}
  truth.moon.nu0_rad: {uniform: {low: 0.0, high: 6.283185307179586}, apply: set}
  truth.target.mean_anomaly_deg: {uniform: {low: -2.0, high: 2.0}, apply: add}
  vehicle.chaser.mass_kg: {uniform: {low: -0.05, high: 0.05}, apply: scale}
  vehicle.chaser.inertia_kgm2: {normal: {sigma: 0.01, truncate_sigma: 3}, apply: scale}
  vehicle.chaser.thrusters.force_n: {normal: {sigma: 0.01, truncate_sigma: 3}, apply: scale}
  vehicle.chaser.sensors.isl_range_sigma_frac: {uniform: {low: -0.2, high: 0.5}, apply: scale}
  vehicle.chaser.sensors.wac_range_sigma_frac: {uniform: {low: -0.2, high: 0.5}, apply: scale}
  vehicle.chaser.sensors.wac_lateral_sigma_frac: {uniform: {low: -0.2, high: 0.5}, apply: scale}
  vehicle.target.attitude_limit_cycle.amplitude_deg: {uniform: {low: 0.5, high: 1.0}, apply: set}
  vehicle.target.attitude_limit_cycle.rate_rps: {uniform: {low: -0.3, high: 0.3}, apply: scale}
  vehicle.target.attitude_limit_cycle.phase: {uniform: {low: 0.0, high: 1.0}, apply: set}
