/// @file quat.h
/// Quaternions, scalar first, Hamilton product, passive (frame-rotation) convention (seed notes G1).
///
/// A quaternion is `double q[4] = {eta, xi_x, xi_y, xi_z}`. `q_x/y` is the attitude of frame X
/// relative to frame Y:
///   - vector components transform as v_X = q_x/y* (x) v_Y (x) q_x/y, i.e. v_X = R_xy(q_x/y) v_Y,
///     where R_xy is the matrix of [B20] after (7) (`gnc_q_to_dcm`);
///   - composition: q_c/l = q_t/l (x) q_c/t, hence R(q_a (x) q_b) = R(q_b) R(q_a);
///   - relative attitude: q_c/t = q_t/l* (x) q_c/l (`gnc_q_relative`);
///   - kinematics: dq_x/y/dt = 1/2 q_x/y (x) [0; w_x/y in X axes] (`gnc_q_derivative`).
/// q and -q are the same attitude; the flight code keeps eta >= 0 (`gnc_q_normalize`).
/// As in vec3.h, outputs may alias inputs.
#ifndef GNC_QUAT_H
#define GNC_QUAT_H

#include <stdbool.h>

#include "gnc/vec3.h"

/// q = [1, 0, 0, 0].
void gnc_q_identity(double q[4]);
/// out = a.
void gnc_q_copy(const double a[4], double out[4]);
/// out = a (x) b (Hamilton product).
void gnc_q_mul(const double a[4], const double b[4], double out[4]);
/// out = q* = [eta, -xi].
void gnc_q_conj(const double q[4], double out[4]);
/// out = q / |q| with eta >= 0. If |q| is not a finite number above 1e-12 the result
/// is the identity and false is returned.
bool gnc_q_normalize(const double q[4], double out[4]);
/// out = +q or -q, whichever has eta >= 0 (no renormalisation).
void gnc_q_positive(const double q[4], double out[4]);
/// The rotation about the unit vector `axis` by `angle_rad` (right hand): [cos(a/2); axis sin(a/2)].
void gnc_q_from_axis_angle(const double axis[3], double angle_rad, double out[4]);
/// Principal rotation angle in [0, pi] of a unit quaternion (either sign).
double gnc_q_angle(const double q[4]);
/// R_xy(q_x/y): the matrix taking Y components to X components ([B20] after (7)).
void gnc_q_to_dcm(const double q[4], gnc_mat3_t *r);
/// The unit quaternion (eta >= 0) of a rotation matrix R_xy (Shepperd's branch choice, so no
/// division by a small number). R must be orthonormal; it is not checked.
void gnc_q_from_dcm(const gnc_mat3_t *r, double out[4]);
/// v_X = R_xy(q_x/y) v_Y, without forming the matrix.
void gnc_q_rotate(const double q_x_y[4], const double v_y[3], double v_x[3]);
/// dq/dt = 1/2 q (x) [0; w], w the rate of X w.r.t. Y in X axes [rad/s].
void gnc_q_derivative(const double q[4], const double w[3], double q_dot[4]);
/// q_c/t = q_t/l* (x) q_c/l (attitude of C relative to T when both are known relative to L).
void gnc_q_relative(const double q_t_l[4], const double q_c_l[4], double q_c_t[4]);
/// True if every component is finite.
bool gnc_q_is_finite(const double q[4]);
/// Validates a quaternion from outside (a measurement, a configured reference): finite and
/// | |q| - 1 | <= tol. On success writes the normalised copy (eta >= 0) and returns true; otherwise
/// leaves `out` untouched.
bool gnc_q_unit(const double q[4], double tol, double out[4]);
/// Rotation vector (axis * angle, angle in [0, pi]) of a unit quaternion of either sign [rad].
void gnc_q_to_rotvec(const double q[4], double v[3]);
/// The unit quaternion (eta >= 0) of the rotation vector v = axis * angle [rad], |v| <= pi.
void gnc_q_from_rotvec(const double v[3], double out[4]);

#endif
