// Scalar-first Hamilton passive quaternions (see gnc/quat.h for the convention).
#include "gnc/quat.h"

#include <math.h>

#include "gnc/vec3.h"

static void q_set(double out[4], double w, double x, double y, double z)
{
    out[0] = w;
    out[1] = x;
    out[2] = y;
    out[3] = z;
}

void gnc_q_identity(double q[4])
{
    q_set(q, 1.0, 0.0, 0.0, 0.0);
}

void gnc_q_copy(const double a[4], double out[4])
{
    q_set(out, a[0], a[1], a[2], a[3]);
}

void gnc_q_mul(const double a[4], const double b[4], double out[4])
{
    const double w = (a[0] * b[0]) - (a[1] * b[1]) - (a[2] * b[2]) - (a[3] * b[3]);
    const double x = (a[0] * b[1]) + (a[1] * b[0]) + (a[2] * b[3]) - (a[3] * b[2]);
    const double y = (a[0] * b[2]) - (a[1] * b[3]) + (a[2] * b[0]) + (a[3] * b[1]);
    const double z = (a[0] * b[3]) + (a[1] * b[2]) - (a[2] * b[1]) + (a[3] * b[0]);
    q_set(out, w, x, y, z);
}

void gnc_q_conj(const double q[4], double out[4])
{
    q_set(out, q[0], -q[1], -q[2], -q[3]);
}

void gnc_q_positive(const double q[4], double out[4])
{
    const double s = (q[0] < 0.0) ? -1.0 : 1.0;
    q_set(out, s * q[0], s * q[1], s * q[2], s * q[3]);
}

bool gnc_q_normalize(const double q[4], double out[4])
{
    const double n = sqrt((q[0] * q[0]) + (q[1] * q[1]) + (q[2] * q[2]) + (q[3] * q[3]));
    if (!(n > 1e-12) || (isfinite(n) == 0)) {
        gnc_q_identity(out);
        return false;
    }
    const double s = ((q[0] < 0.0) ? -1.0 : 1.0) / n;
    q_set(out, s * q[0], s * q[1], s * q[2], s * q[3]);
    return true;
}

void gnc_q_from_axis_angle(const double axis[3], double angle_rad, double out[4])
{
    const double s = sin(0.5 * angle_rad);
    q_set(out, cos(0.5 * angle_rad), s * axis[0], s * axis[1], s * axis[2]);
}

double gnc_q_angle(const double q[4])
{
    const double xi = sqrt((q[1] * q[1]) + (q[2] * q[2]) + (q[3] * q[3]));
    return 2.0 * atan2(xi, fabs(q[0]));  // atan2 stays accurate near 0 and pi, unlike acos
}

void gnc_q_to_dcm(const double q[4], gnc_mat3_t *dcm)
{
    const double w = q[0];
    const double x = q[1];
    const double y = q[2];
    const double z = q[3];
    dcm->m[0][0] = 1.0 - (2.0 * ((y * y) + (z * z)));
    dcm->m[0][1] = 2.0 * ((x * y) + (w * z));
    dcm->m[0][2] = 2.0 * ((x * z) - (w * y));
    dcm->m[1][0] = 2.0 * ((x * y) - (w * z));
    dcm->m[1][1] = 1.0 - (2.0 * ((x * x) + (z * z)));
    dcm->m[1][2] = 2.0 * ((y * z) + (w * x));
    dcm->m[2][0] = 2.0 * ((x * z) + (w * y));
    dcm->m[2][1] = 2.0 * ((y * z) - (w * x));
    dcm->m[2][2] = 1.0 - (2.0 * ((x * x) + (y * y)));
}

void gnc_q_from_dcm(const gnc_mat3_t *dcm, double out[4])
{
    const double(*r)[3] = dcm->m;
    // Shepperd: pick the largest of 4 eta^2, 4 xi_i^2 (all >= 1/4 of the sum) and divide only by it.
    const double tr = r[0][0] + r[1][1] + r[2][2];
    double q[4];
    if ((tr >= r[0][0]) && (tr >= r[1][1]) && (tr >= r[2][2])) {
        const double f = 2.0 * sqrt(1.0 + tr);  // 4 eta
        q_set(q, 0.25 * f, (r[1][2] - r[2][1]) / f, (r[2][0] - r[0][2]) / f, (r[0][1] - r[1][0]) / f);
    } else if ((r[0][0] >= r[1][1]) && (r[0][0] >= r[2][2])) {
        const double f = 2.0 * sqrt(1.0 + r[0][0] - r[1][1] - r[2][2]);  // 4 xi_x
        q_set(q, (r[1][2] - r[2][1]) / f, 0.25 * f, (r[0][1] + r[1][0]) / f, (r[0][2] + r[2][0]) / f);
    } else if (r[1][1] >= r[2][2]) {
        const double f = 2.0 * sqrt(1.0 - r[0][0] + r[1][1] - r[2][2]);  // 4 xi_y
        q_set(q, (r[2][0] - r[0][2]) / f, (r[0][1] + r[1][0]) / f, 0.25 * f, (r[1][2] + r[2][1]) / f);
    } else {
        const double f = 2.0 * sqrt(1.0 - r[0][0] - r[1][1] + r[2][2]);  // 4 xi_z
        q_set(q, (r[0][1] - r[1][0]) / f, (r[0][2] + r[2][0]) / f, (r[1][2] + r[2][1]) / f, 0.25 * f);
    }
    (void)gnc_q_normalize(q, out);  // cannot fail: one component is >= 1/2
}

void gnc_q_rotate(const double q_x_y[4], const double v_y[3], double v_x[3])
{
    // v_X = q* (x) v (x) q = v - 2 eta (xi x v) + 2 xi x (xi x v)
    const double xi[3] = {q_x_y[1], q_x_y[2], q_x_y[3]};
    double t[3];
    double u[3];
    gnc_v3_cross(xi, v_y, t);
    gnc_v3_cross(xi, t, u);
    const double out[3] = {
        v_y[0] - (2.0 * q_x_y[0] * t[0]) + (2.0 * u[0]),
        v_y[1] - (2.0 * q_x_y[0] * t[1]) + (2.0 * u[1]),
        v_y[2] - (2.0 * q_x_y[0] * t[2]) + (2.0 * u[2]),
    };
    gnc_v3_copy(out, v_x);
}

void gnc_q_derivative(const double q[4], const double w[3], double q_dot[4])
{
    const double wq[4] = {0.0, w[0], w[1], w[2]};
    double t[4];
    gnc_q_mul(q, wq, t);
    q_set(q_dot, 0.5 * t[0], 0.5 * t[1], 0.5 * t[2], 0.5 * t[3]);
}

void gnc_q_relative(const double q_t_l[4], const double q_c_l[4], double q_c_t[4])
{
    double c[4];
    gnc_q_conj(q_t_l, c);
    gnc_q_mul(c, q_c_l, q_c_t);
}

bool gnc_q_is_finite(const double q[4])
{
    return (isfinite(q[0]) != 0) && (isfinite(q[1]) != 0) && (isfinite(q[2]) != 0) && (isfinite(q[3]) != 0);
}

void gnc_q_to_rotvec(const double q[4], double v[3])
{
    double p[4];
    gnc_q_positive(q, p);
    const double s = sqrt((p[1] * p[1]) + (p[2] * p[2]) + (p[3] * p[3]));
    // angle / sin(angle / 2); its limit 2 at s -> 0 (1e-8 keeps the series error below 1e-16).
    const double k = (s > 1e-8) ? (2.0 * atan2(s, p[0]) / s) : (2.0 / p[0]);
    gnc_v3_scale(&p[1], k, v);
}

void gnc_q_from_rotvec(const double v[3], double out[4])
{
    const double a = gnc_v3_norm(v);
    // sin(a / 2) / a, series below 1e-8 rad (error < 1e-17).
    const double k = (a > 1e-8) ? (sin(0.5 * a) / a) : 0.5;
    q_set(out, cos(0.5 * a), k * v[0], k * v[1], k * v[2]);
}

bool gnc_q_unit(const double q[4], double tol, double out[4])
{
    if (!gnc_q_is_finite(q)) {
        return false;
    }
    const double n = sqrt((q[0] * q[0]) + (q[1] * q[1]) + (q[2] * q[2]) + (q[3] * q[3]));
    double tmp[4];
    if (!(fabs(n - 1.0) <= tol) || !gnc_q_normalize(q, tmp)) {
        return false;
    }
    gnc_q_copy(tmp, out);
    return true;
}
