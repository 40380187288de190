/// @file gx_kernels.h
/// The ground simulator's numeric kernels, compiled ahead of time: the truth's segment dynamics and its
/// DOP853 step loop, the truth snapshot, the target's attitude limit cycle (gx_truth.c), and the
/// quantities derived from the truth every cycle: the sensors' measurement geometry, the telemetry
/// row's attitude terms, the contact screen and the Δv account's split (gx_derived.c).
///
/// Each function is the Python reference spelled again, operation for operation and in the same order
/// (one rounding per operation, no fused multiply-add: built with -ffp-contract=off; libm's pow, sin
/// and cos called as Python calls them: -fno-builtin-{pow,sin,cos}), so a run gives the same bits
/// as the Python path; tests/python/test_truth_kernels.py checks each kernel against its reference:
///   gxk_segment_coefficients   ground_sim.vehicle.thrusters.ThrusterSet.segment_reference
///   gxk_rhs, gxk_to_state      ground_sim.vehicle.truth_rhs.SegmentDynamics (rhs, to_state)
///   gxk_integrate              scipy.integrate.ode("dop853"), Hairer's code as scipy compiles it
///   gxk_snapshot               ground_sim.vehicle.truth.Truth._snapshot_numpy
///   gxk_target_state           ground_sim.vehicle.target_attitude.TargetLimitCycle.state
///   gxk_measurement            ground_sim.vehicle.sensors.SensorSuite.measure_numpy (after its draws)
///   gxk_pulse_axis             ground_sim.vehicle.thrusters.tilt and the lever of ThrusterSet.command
///   gxk_row_geometry           ground_sim.world: canonical q_c/l, pointing and relative-attitude angles
///   gxk_first_possible_touch   ground_sim.judge.hull_gap_m over interpolated substeps (a screen)
///   gxk_dv_split               ground_sim.dv_account.DeltaVAccount.command's element-by-element split
/// ground_sim.kernels binds them with ctypes. No state, no heap, no I/O: every array is the caller's.
///
/// A segment's parameters travel in one vector p[GXK_SEG_SIZE] (the layout below; Python's copy of it,
/// ground_sim.kernels, is checked against gxk_layout() when the library loads). The unit factors live
/// in p too, filled from ground_sim.dynamics.constants, so the constants have one source.
#ifndef GX_KERNELS_H
#define GX_KERNELS_H

#include <stddef.h>
#include <stdint.h>

// -- segment parameter vector ----------------------------------------------------------------------------
#define GXK_SEG_TA 0         ///< the transient's reference time (the segment's start), s
#define GXK_SEG_TC 1         ///< thrust time constant, s
#define GXK_SEG_TRANSIENT 2  ///< 1.0: the segment has a first-order rise/fall transient, 0.0: none
#define GXK_SEG_KN 3         ///< |k|
#define GXK_SEG_INV_KN 4     ///< 1/|k| (0 when k = 0)
#define GXK_SEG_K 5          ///< [3] k = I⁻¹ N_B (the transient torque's angular acceleration), rad/s²
#define GXK_SEG_F 8          ///< [3] f = F_B / m (the transient force per mass), m/s², body axes
#define GXK_SEG_FA 11        ///< [3] F_A / m (the steady force), m/s², body axes
#define GXK_SEG_NA 14        ///< [3] N_A (the steady torque), N m, body axes
#define GXK_SEG_I 17         ///< [9] inertia, row-major, kg m²
#define GXK_SEG_J 26         ///< [9] its inverse, row-major
#define GXK_SEG_MU 35        ///< Moon / (Earth + Moon) mass ratio
#define GXK_SEG_ECC 36       ///< Moon orbit eccentricity
#define GXK_SEG_NU0 37       ///< true anomaly at t = 0, rad
#define GXK_SEG_M0 38        ///< mean anomaly at t = 0, rad (0 on a circular orbit)
#define GXK_SEG_P 39         ///< p = 1 - e², then p^1.5, p³, sqrt(p), β (MoonOrbit._consts)
#define GXK_SEG_P15 40
#define GXK_SEG_P3 41
#define GXK_SEG_SQRTP 42
#define GXK_SEG_BETA 43
#define GXK_SEG_DU 44        ///< DU in m, VU in m/s, TU in s, AU in m/s² (ground_sim.dynamics.constants)
#define GXK_SEG_VU 45
#define GXK_SEG_TU 46
#define GXK_SEG_AU 47
#define GXK_SEG_INV_DU 48    ///< 1/DU, 1/VU, 1/TU (as Python computes them)
#define GXK_SEG_INV_VU 49
#define GXK_SEG_INV_TU 50
#define GXK_SEG_TU2 51       ///< TU**2 (Python's pow)
#define GXK_SEG_R_MOON 52    ///< mean lunar radius, m (the impact event)
#define GXK_SEG_SIZE 53

#define GXK_N_STATE 19       ///< [r_t (3), v_t (3), δ (3), δ̇ (3), q_c/i (4), ω_c/i (3)], SI, in M
#define GXK_WORK_ROWS 14     ///< gxk_integrate's scratch: GXK_WORK_ROWS x GXK_N_STATE doubles

// -- snapshot record (ground_sim.vehicle.truth.TruthSnapshot's fields) -------------------------------------
#define GXK_SN_RANGE 0
#define GXK_SN_RHO 1
#define GXK_SN_RHO_DOT 4
#define GXK_SN_Q_CL 7
#define GXK_SN_W_CI 11
#define GXK_SN_W_CL 14
#define GXK_SN_Q_CT 17
#define GXK_SN_RHO_PP 21
#define GXK_SN_RHO_PP_DOT 24
#define GXK_SN_TR 27
#define GXK_SN_TV 30
#define GXK_SN_CR 33
#define GXK_SN_CV 36
#define GXK_SN_NU 39
#define GXK_SN_C_LM 40
#define GXK_SN_W_LI 49
#define GXK_SN_W_LI_DOT 52
#define GXK_SN_R_L 55
#define GXK_SN_R_EM_L 58
#define GXK_SN_SIZE 61

/// gxk_integrate's return codes (scipy's idid where one exists).
#define GXK_DONE 1
#define GXK_CROSSED 2
#define GXK_TOO_MANY_STEPS (-2)
#define GXK_STEP_TOO_SMALL (-3)
#define GXK_STIFF (-4)

/// The layout above, in this order: SEG_SIZE, N_STATE, WORK_ROWS, SN_SIZE, then every SEG_* and SN_*
/// index in the order they are defined. Writes at most `n` entries; returns how many there are.
size_t gxk_layout(int32_t *out, size_t n);

// -- the truth (gx_truth.c) -------------------------------------------------------------------------------

/// Fill a segment's entries of p (the body, Moon and unit entries are set once by the caller):
/// k, f = the transient's angular acceleration and force per mass, force_a (N, divided here by the
/// mass: x * inv_mass), torque_a (N m).
void gxk_set_segment(double *p, double t_a, double tc, int transient, const double k[3], const double f[3],
                     const double force_a[3], const double torque_a[3], double inv_mass);

/// The pulses' force and torque on one breakpoint-free segment [a, b] (ThrusterSet.segment_reference):
/// X(t) = X_A + X_B exp(-(t - a)/tc), each pulse's first-order rise and fall (tc = 0: rectangular).
/// pulses: n rows of GXK_PULSE_COLS = [thruster, t_start, t_end, magnitude (N), axis (3), lever (3)], in
/// the order they fire. out: F_A (3), F_B (3), N_A (3), N_B (3), then the per-thruster thrust
/// coefficients A (n_thrusters) and B (n_thrusters). Returns 0, or -1 for a thruster index out of range.
#define GXK_PULSE_COLS 10
int gxk_segment_coefficients(const double *pulses, int32_t n, int32_t n_thrusters, double a, double b, double tc,
                             double *out);

/// ż = f(t, z) of one segment into out (SegmentDynamics.rhs).
void gxk_rhs(double t, const double *z, double *out, const double *p);

/// Integrate the segment [a, b] from the physical state y (overwritten with the state at b): scipy's
/// dop853 step loop (iout = 1, scalar atol = 1 on z / ATOL, fac1 0.3, fac2 6, safety 0.9, beta 0).
/// `h` is the first step, hmax <= 0 means b - a; at most nmax steps. After every accepted step the
/// impact functions (|r_c| - R, |r_t| - R) are tested; on a fall through zero it returns GXK_CROSSED
/// with *t_last the start of that step and last_z the physical state there. Otherwise GXK_DONE
/// (*t_last = b) or a negative code (*t_last where it stopped). work: GXK_WORK_ROWS x GXK_N_STATE.
int gxk_integrate(double a, double b, double *y, double h, double hmax, double rtol, int64_t nmax,
                  const double *p, const double *atol, const double *inv_atol, double *work, double *last_z,
                  double *t_last);

/// The physical state y at t from the segment variables z (SegmentDynamics.to_state, transient segments).
void gxk_to_state(double t, const double *z, const double *p, double *y);

/// TargetLimitCycle.state at t: out[0:4] = q_t/l, out[4:7] = ω_t/l (target axes).
void gxk_target_state(double t, const double amp[3], const double period[3], const double phase[3], double *out);

/// Truth.snapshot at t from the state y: the record above into out[GXK_SN_SIZE]. q_tl, w_tl: the
/// target's attitude and rate; rpc, rpt: the chaser's and target's ports (body axes, m).
void gxk_snapshot(double t, const double *y, const double *p, const double q_tl[4], const double w_tl[3],
                  const double rpc[3], const double rpt[3], double *out);

// -- derived each cycle (gx_derived.c) -------------------------------------------------------------------

/// SensorSuite.measure after its random draws. in (GXK_MEAS_IN doubles): ρ (3), ρ̇ (3), q_c/l (4),
/// ω_c/i (3), q_c/t (4), n_vel (3), n_att (3), n_rate (3), axis (3). r = |ρ|, valid: the range is
/// usable; r_meas, a1, a2: the drawn range and lateral angles, th = hypot(a1, a2) (Python's); wac: the
/// WAC is the active suite (then axis and u = the drawn attitude error). out (18): ρ̃ (3), ρ̃̇ (3),
/// q̃_c/l (4), ω̃ (3), q̃_c/t (4), |ρ̃|.
#define GXK_MEAS_IN 29
void gxk_measurement(const double *in, double r, int valid, double r_meas, double a1, double a2, double th,
                     int wac, double u, double *out);

/// A firing's thrust axis and lever (ThrusterSet.command): out[0:3] = tilt(d, a1, a2) (the mounted
/// direction d misaligned by the drawn internal angles, th = hypot(a1, a2) as Python computes it),
/// out[3:6] = pos × out[0:3] (the thruster's position, body axes, m).
void gxk_pulse_axis(const double d[3], double a1, double a2, double th, const double pos[3], double out[6]);

/// The telemetry row's attitude terms. in: q_c/l (4), ρ (3), q_c/t (4). out[0:4] = canonical(q_c/l),
/// out[4] = angle between body x and the line of sight to the target, out[5] = rotation angle of
/// q_c/t, both rad; out[6:10] scratch.
#define GXK_ROW_IN 11
void gxk_row_geometry(const double *in, double *out);

/// The first of the substeps i = 1..n of the interpolation from (ρ_a, q_a) to (ρ_b, q_b) (positions
/// linear, attitude normalised-linear) whose hull gap may be <= 0, i.e. is at most `margin`; 0 if none.
int32_t gxk_first_possible_touch(double ax, double ay, double az, double aw, double a1, double a2, double a3,
                                 double bx, double by, double bz, double bw, double b1, double b2, double b3,
                                 int32_t n, double half_length, double radius, double target_radius,
                                 double margin);

/// One firing cycle of DeltaVAccount.command. in: force (3), torque (3), on-times (n). pos, neg: the
/// LUT's 6 x n rows. Updates last_frac (n), writes att_frac (n) and split = [translation, attitude];
/// returns the number of thrusters commanded on.
int32_t gxk_dv_split(const double *in, int32_t n, const double *pos, const double *neg, double force_n,
                     double mass, double *last_frac, double *att_frac, double split[2]);

#endif
