# HERACLES Lunar Ascent Element (chaser) and Lunar Gateway (target): vehicle data.
# Sources: [B21] §5.2 and §6.3; assumptions where the seeds are silent are marked
# (seed notes G8, G9). SI units; body axes are principal axes at the CoM.
chaser:
  mass_kg: 1000.0                 # ASSUMPTION (G8): not given in the seeds
  inertia_kgm2: [1100.0, 600.0, 600.0]   # 1e3*diag(1.1, 0.6, 0.6) (G8: printed 1e-3)
  # Squat uniform cylinder, symmetry axis = body x = camera axis.
  radius_m: 1.5
  length_m: 0.8
  docking_port_m: [0.4, 0.0, 0.0]          # r_pc in chaser body axes (front face, on the camera axis)
  thrusters:
    force_n: 10.0                 # [B21] §5.2: 16 x 10 N
    # G9 layout: 8 axial at (+-h/2, R cos(phi), R sin(phi)) firing -+x, and 8 tangential at x = 0 firing +-phi_hat,
    # phi in {0, 90, 180, 270} deg. position_m and direction (unit force direction) in chaser body axes.
    layout:
      - {position_m: [ 0.4,  1.5,  0.0], direction: [-1.0,  0.0,  0.0]}
      - {position_m: [ 0.4,  0.0,  1.5], direction: [-1.0,  0.0,  0.0]}
      - {position_m: [ 0.4, -1.5,  0.0], direction: [-1.0,  0.0,  0.0]}
      - {position_m: [ 0.4,  0.0, -1.5], direction: [-1.0,  0.0,  0.0]}
      - {position_m: [-0.4,  1.5,  0.0], direction: [ 1.0,  0.0,  0.0]}
      - {position_m: [-0.4,  0.0,  1.5], direction: [ 1.0,  0.0,  0.0]}
      - {position_m: [-0.4, -1.5,  0.0], direction: [ 1.0,  0.0,  0.0]}
      - {position_m: [-0.4,  0.0, -1.5], direction: [ 1.0,  0.0,  0.0]}
      - {position_m: [ 0.0,  1.5,  0.0], direction: [ 0.0,  0.0,  1.0]}
      - {position_m: [ 0.0,  0.0,  1.5], direction: [ 0.0, -1.0,  0.0]}
      - {position_m: [ 0.0, -1.5,  0.0], direction: [ 0.0,  0.0, -1.0]}
      - {position_m: [ 0.0,  0.0, -1.5], direction: [ 0.0,  1.0,  0.0]}
      - {position_m: [ 0.0,  1.5,  0.0], direction: [ 0.0,  0.0, -1.0]}
      - {position_m: [ 0.0,  0.0,  1.5], direction: [ 0.0,  1.0,  0.0]}
      - {position_m: [ 0.0, -1.5,  0.0], direction: [ 0.0,  0.0,  1.0]}
      - {position_m: [ 0.0,  0.0, -1.5], direction: [ 0.0, -1.0,  0.0]}
    # Non-idealities ([B21] §5.2, eqs 25-29; seed notes G20). The seeds give the model forms, not the
    # constants: every value below is an ASSUMPTION chosen to be plausible for a 10 N bipropellant RCS.
    min_on_time_s: 0.010          # ASSUMPTION: shorter commands are dropped (minimum impulse bit)
    min_off_time_s: 0.010         # ASSUMPTION: commands closer than this to the full period fire continuously
    efficiency:                   # eq (26): eta = exp(-c1 / (1000 t_on + c2 / (1000 t_off)))
      c1: 5.0                     # ASSUMPTION (gives eta = 0.61 at 10 ms, 0.95 at 100 ms)
      c2: 50.0                    # ASSUMPTION
    efficiency_noise:             # eq (27): sigma = min(max(s_min, coef1 (1000 t_on)^coef2), s_sat)
      sigma_min: 0.005            # ASSUMPTION
      coef1: 0.2                  # ASSUMPTION
      coef2: -0.5                 # ASSUMPTION
      sigma_sat: 0.1              # ASSUMPTION
    misalignment:                 # about the two axes normal to the nominal direction
      internal_sigma_deg: 0.1     # ASSUMPTION: Gaussian, redrawn at every firing (G20 suggests <= 0.5 deg)
      external_max_deg: 0.5       # ASSUMPTION: uniform in +-max, drawn once per run (G20 suggests <= 1 deg)
    rise_fall:                    # eq (28) with A = b (unit steady-state gain) and a pure delay
      time_constant_s: 0.005      # ASSUMPTION: 1/b
      delay_s: 0.002              # ASSUMPTION: tau
  sensors:                        # [B21] §5.1, eqs 20-24; seed notes 1.11, G19
    ang_px_rad: 5.0e-5            # INFERRED (seed notes 1.11): NAC pixel angular size
    isl_min_range_m: 10000.0      # above: ISL range + NAC lateral
    wac_max_range_m: 1000.0       # below: WAC
    isl_range_sigma_frac: 0.03    # sigma_R = 3 % R (Gaussian: ASSUMPTION on the distribution)
    far_lateral_frac_of_size: 1.0 # NAC lateral error = 100 % of the target angular size (Gaussian sigma: ASSUMPTION)
    wac_range_sigma_frac: 0.02    # 2 % R (Gaussian sigma: ASSUMPTION on the distribution)
    wac_lateral_sigma_frac: 0.002 # 0.2 % R per lateral axis (Gaussian sigma: ASSUMPTION)
    wac_attitude_max_deg: 5.0     # relative attitude error <= 5 deg (uniform angle, random axis: ASSUMPTION)
    velocity_noise_sigma_per_s: 0.01   # n_rho_dot of eq (23), 1/s per axis: ASSUMPTION
    rate_noise_sigma_per_s: 0.1        # n_omega of eq (24), 1/s per axis: ASSUMPTION
    attitude_sigma_deg: 0.01      # chaser q_c/l (star tracker + navigation) per axis: ASSUMPTION
    # Docking camera on the target's docking-port pattern (ATV's videometer, the video guidance sensors):
    # the seeds' sensor bands end at 5 m ([B21] §5.1: WAC 1 km - 5 m), so the last metres need their own
    # sensor. ASSUMPTION on every figure (docs/gnc.md §3.3): a pattern of ~0.5 m seen with the NAC's
    # 50 urad pixels gives ~0.02 deg and ~1 mm at 3 m; the values below are 5x that, Gaussian per axis.
    dcam_max_range_m: 5.0         # centre-to-centre range below which the pattern is tracked
    dcam_pos_floor_m: 0.001       # position error per axis, 1 sigma: floor ...
    dcam_pos_frac: 0.001          # ... plus this fraction of the range
    dcam_attitude_sigma_deg: 0.1  # relative attitude q_c/t error per axis, 1 sigma
target:
  length_m: 5.0                    # [B21] §5.1 camera model
  docking_port_m: [-2.5, 0.0, 0.0] # r_pt in target body axes; the approach axis is p = [-1, 0, 0] (cone axis)
  approach_cone_half_angle_deg: 25.0
  attitude_limit_cycle:            # seed notes G7: per-axis triangular dead-band bounce about the LVLH
    amplitude_deg: [1.0, 1.0, 1.0] # [B21] §3.3: one degree
    # ASSUMPTION (seeds silent, G7): 0.01 deg/s per axis, a station holding LVLH in a 1 deg dead band
    # (period 4A/rate = 400 s). [B21] Table 6's 0.0019 rad/s (0.11 deg/s) belongs to its 5 deg SDRE
    # example (scenario sdre_cone); with 1 deg it would reverse every 18 s, and no chaser whose only
    # relative-attitude sensor is the 5 deg WAC could then meet the 0.05 deg/s berthing rate
    # (docs/validation.md: berthing against the target rate).
    rate_rps: [1.7453292519943296e-4, 1.7453292519943296e-4, 1.7453292519943296e-4]
    phase: [0.0, 0.25, 0.5]        # ASSUMPTION: fraction of a period per axis
