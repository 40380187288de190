// 3-vectors and 3x3 matrices (see gnc/vec3.h). Results go through locals so outputs may alias inputs.
#include "gnc/vec3.h"

#include <math.h>

void gnc_v3_set(double out[3], double x, double y, double z)
{
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

void gnc_v3_copy(const double a[3], double out[3])
{
    gnc_v3_set(out, a[0], a[1], a[2]);
}

void gnc_v3_add(const double a[3], const double b[3], double out[3])
{
    gnc_v3_set(out, a[0] + b[0], a[1] + b[1], a[2] + b[2]);
}

void gnc_v3_sub(const double a[3], const double b[3], double out[3])
{
    gnc_v3_set(out, a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

void gnc_v3_scale(const double a[3], double s, double out[3])
{
    gnc_v3_set(out, s * a[0], s * a[1], s * a[2]);
}

double gnc_v3_dot(const double a[3], const double b[3])
{
    return (a[0] * b[0]) + (a[1] * b[1]) + (a[2] * b[2]);
}

void gnc_v3_cross(const double a[3], const double b[3], double out[3])
{
    gnc_v3_set(out, (a[1] * b[2]) - (a[2] * b[1]), (a[2] * b[0]) - (a[0] * b[2]), (a[0] * b[1]) - (a[1] * b[0]));
}

double gnc_v3_norm(const double a[3])
{
    return sqrt(gnc_v3_dot(a, a));
}

bool gnc_v3_normalize(const double a[3], double min_norm, double out[3])
{
    const double n = gnc_v3_norm(a);
    if (!(n > min_norm)) {  // also catches NaN
        gnc_v3_set(out, 0.0, 0.0, 0.0);
        return false;
    }
    gnc_v3_scale(a, 1.0 / n, out);
    return true;
}

bool gnc_v3_is_finite(const double a[3])
{
    return (isfinite(a[0]) != 0) && (isfinite(a[1]) != 0) && (isfinite(a[2]) != 0);
}

void gnc_m3_mul_v3(const gnc_mat3_t *m, const double v[3], double out[3])
{
    gnc_v3_set(out, gnc_v3_dot(m->m[0], v), gnc_v3_dot(m->m[1], v), gnc_v3_dot(m->m[2], v));
}

void gnc_m3_tmul_v3(const gnc_mat3_t *m, const double v[3], double out[3])
{
    const double x = (m->m[0][0] * v[0]) + (m->m[1][0] * v[1]) + (m->m[2][0] * v[2]);
    const double y = (m->m[0][1] * v[0]) + (m->m[1][1] * v[1]) + (m->m[2][1] * v[2]);
    const double z = (m->m[0][2] * v[0]) + (m->m[1][2] * v[1]) + (m->m[2][2] * v[2]);
    gnc_v3_set(out, x, y, z);
}

void gnc_m3_mul(const gnc_mat3_t *a, const gnc_mat3_t *b, gnc_mat3_t *out)
{
    gnc_mat3_t t;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            t.m[i][j] = (a->m[i][0] * b->m[0][j]) + (a->m[i][1] * b->m[1][j]) + (a->m[i][2] * b->m[2][j]);
        }
    }
    *out = t;
}

void gnc_m3_transpose(const gnc_mat3_t *m, gnc_mat3_t *out)
{
    gnc_mat3_t t;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            t.m[i][j] = m->m[j][i];
        }
    }
    *out = t;
}

double gnc_m3_max_abs_diff(const gnc_mat3_t *a, const gnc_mat3_t *b)
{
    double d = 0.0;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            d = fmax(d, fabs(a->m[i][j] - b->m[i][j]));
        }
    }
    return d;
}
