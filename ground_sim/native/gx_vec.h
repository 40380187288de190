/// @file gx_vec.h
/// Small vector and quaternion helpers shared by gx_truth.c and gx_derived.c, each in the order of
/// ground_sim/dynamics/vec3.py and ground_sim/quaternion.py (left to right, one rounding per operation).
/// Quaternions are scalar first.
#ifndef GX_VEC_H
#define GX_VEC_H

#include <math.h>

static inline double gxv_dot(double a0, double a1, double a2, double b0, double b1, double b2) {
    return a0 * b0 + a1 * b1 + a2 * b2;
}

static inline void gxv_cross(double a0, double a1, double a2, double b0, double b1, double b2, double out[3]) {
    out[0] = a1 * b2 - a2 * b1;
    out[1] = a2 * b0 - a0 * b2;
    out[2] = a0 * b1 - a1 * b0;
}

/// out = m v (m row-major 3x3), vec3.mv.
static inline void gxv_mv(const double m[9], double v0, double v1, double v2, double out[3]) {
    for (int i = 0; i < 3; i++) {
        out[i] = m[3 * i] * v0 + m[3 * i + 1] * v1 + m[3 * i + 2] * v2;
    }
}

/// out = mᵀ v, vec3.mtv.
static inline void gxv_mtv(const double m[9], double v0, double v1, double v2, double out[3]) {
    for (int i = 0; i < 3; i++) {
        out[i] = m[i] * v0 + m[3 + i] * v1 + m[6 + i] * v2;
    }
}

/// quaternion.canonical: unit norm (vec3.norm4), scalar part >= 0.
static inline void gxv_canonical4(double q0, double q1, double q2, double q3, double out[4]) {
    const double n = sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3);
    double a0 = q0 / n;
    double a1 = q1 / n;
    double a2 = q2 / n;
    double a3 = q3 / n;
    if (a0 < 0.0) {
        a0 = -a0;
        a1 = -a1;
        a2 = -a2;
        a3 = -a3;
    }
    out[0] = a0;
    out[1] = a1;
    out[2] = a2;
    out[3] = a3;
}

/// quaternion.mul (Hamilton product a ⊗ b).
static inline void gxv_qmul(double a0, double a1, double a2, double a3, double b0, double b1, double b2, double b3,
                            double out[4]) {
    out[0] = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3;
    out[1] = a0 * b1 + b0 * a1 + a2 * b3 - a3 * b2;
    out[2] = a0 * b2 + b0 * a2 + a3 * b1 - a1 * b3;
    out[3] = a0 * b3 + b0 * a3 + a1 * b2 - a2 * b1;
}

/// quaternion.dcm (R_xy from q_x/y: maps y components to x components), row-major.
static inline void gxv_dcm(const double q[4], double m[9]) {
    const double q1 = q[0];
    const double q2 = q[1];
    const double q3 = q[2];
    const double q4 = q[3];
    m[0] = 1.0 - 2.0 * (q3 * q3 + q4 * q4);
    m[1] = 2.0 * (q2 * q3 + q1 * q4);
    m[2] = 2.0 * (q2 * q4 - q1 * q3);
    m[3] = 2.0 * (q2 * q3 - q1 * q4);
    m[4] = 1.0 - 2.0 * (q2 * q2 + q4 * q4);
    m[5] = 2.0 * (q3 * q4 + q1 * q2);
    m[6] = 2.0 * (q2 * q4 + q1 * q3);
    m[7] = 2.0 * (q3 * q4 - q1 * q2);
    m[8] = 1.0 - 2.0 * (q2 * q2 + q3 * q3);
}

/// Python's max(a, b) and min(a, b) for floats: the first unless the second compares greater (less).
static inline double gxv_max(double a, double b) { return (b > a) ? b : a; }
static inline double gxv_min(double a, double b) { return (b < a) ? b : a; }

#endif
