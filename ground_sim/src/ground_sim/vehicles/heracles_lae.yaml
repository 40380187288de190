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
target:
  length_m: 5.0                    # [B21] §5.1 camera model
  docking_port_m: [-2.5, 0.0, 0.0] # r_pt in target body axes; the approach axis is p = [-1, 0, 0] (cone axis)
  approach_cone_half_angle_deg: 25.0
