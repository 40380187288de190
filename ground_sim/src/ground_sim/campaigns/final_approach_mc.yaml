# Monte Carlo of the SDRE final approach (final_approach_short): 1 000 dispersed runs. Each dispersion's
# source or reasoning is written down in docs/campaigns.md. Besides these draws, every run's own simulator
# seed (drawn per run) redraws the sensor noise, the per-firing thrust-efficiency noise and internal
# misalignment, and the once-per-run external thruster misalignment of the vehicle file.
description: SDRE final approach from 12 m, initial state, epoch, mass properties, thrust and target motion dispersed
scenario: final_approach_short
runs: 1000
seed: 1
run_timeout_s: 3600
dispersions:
  # Hand-over state at the corridor entry, 12 m behind the port: 3-sigma 0.9 m along track, 0.3 m across.
  truth.chaser.rho_m: {normal: {sigma: [0.3, 0.1, 0.1], truncate_sigma: 3}, apply: add}
  truth.chaser.rho_dot_mps: {normal: {sigma: [0.003, 0.002, 0.002], truncate_sigma: 3}, apply: add}
  truth.chaser.w_cl_rps: {normal: {sigma: 1.0e-4, truncate_sigma: 3}, apply: add}
  # Epoch: the Moon anywhere on its orbit; the approach within +-5 deg of the NRHO apolune.
  truth.moon.nu0_rad: {uniform: {low: 0.0, high: 6.283185307179586}, apply: set}
  truth.target.mean_anomaly_deg: {uniform: {low: -5.0, high: 5.0}, apply: add}
  # Chaser mass properties and thrust (truth only: the flight keeps its nominal model).
  vehicle.chaser.mass_kg: {uniform: {low: -0.05, high: 0.05}, apply: scale}
  vehicle.chaser.inertia_kgm2: {normal: {sigma: 0.01, truncate_sigma: 3}, apply: scale}
  vehicle.chaser.thrusters.force_n: {normal: {sigma: 0.01, truncate_sigma: 3}, apply: scale}
  # WAC noise levels: up to 50 % worse than the nominal, 20 % better.
  vehicle.chaser.sensors.wac_range_sigma_frac: {uniform: {low: -0.2, high: 0.5}, apply: scale}
  vehicle.chaser.sensors.wac_lateral_sigma_frac: {uniform: {low: -0.2, high: 0.5}, apply: scale}
  # Docking camera noise levels (truth only; the flight keeps its nominal model): as the WAC's.
  vehicle.chaser.sensors.dcam_pos_frac: {uniform: {low: -0.2, high: 0.5}, apply: scale}
  vehicle.chaser.sensors.dcam_attitude_sigma_deg: {uniform: {low: -0.2, high: 0.5}, apply: scale}
  # Gateway attitude limit cycle: amplitude within its 1 deg dead band, rate +-30 %, phase unknown.
  vehicle.target.attitude_limit_cycle.amplitude_deg: {uniform: {low: 0.5, high: 1.0}, apply: set}
  vehicle.target.attitude_limit_cycle.rate_rps: {uniform: {low: -0.3, high: 0.3}, apply: scale}
  vehicle.target.attitude_limit_cycle.phase: {uniform: {low: 0.0, high: 1.0}, apply: set}
