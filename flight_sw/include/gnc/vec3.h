/// @file vec3.h
/// 3-vectors as plain C arrays (`double v[3]`) and 3x3 matrices as `gnc_mat3_t` (row-major).
///
/// Matrices are wrapped in a struct because C99 cannot pass `double[3][3]` to a `const double[3][3]`
/// parameter without a cast; a struct also copies by assignment.
///
/// Every function reads all of its inputs before writing its output, so an output may alias
/// an input (e.g. `gnc_v3_cross(a, b, a)` is fine). No function allocates, none fails:
/// the ones that can meet a degenerate input (a zero vector) say so in their return value.
#ifndef GNC_VEC3_H
#define GNC_VEC3_H

#include <stdbool.h>

/// out = (x, y, z).
void gnc_v3_set(double out[3], double x, double y, double z);
/// out = a.
void gnc_v3_copy(const double a[3], double out[3]);
/// out = a + b.
void gnc_v3_add(const double a[3], const double b[3], double out[3]);
/// out = a - b.
void gnc_v3_sub(const double a[3], const double b[3], double out[3]);
/// out = s a.
void gnc_v3_scale(const double a[3], double s, double out[3]);
/// a . b
double gnc_v3_dot(const double a[3], const double b[3]);
/// out = a x b.
void gnc_v3_cross(const double a[3], const double b[3], double out[3]);
/// |a| (Euclidean).
double gnc_v3_norm(const double a[3]);
/// out = a / |a|. If |a| <= min_norm, out = 0 and the result is false (caller decides what
/// a direction of a zero vector means).
bool gnc_v3_normalize(const double a[3], double min_norm, double out[3]);
/// True if every component is finite (no NaN, no infinity).
bool gnc_v3_is_finite(const double a[3]);

/// A 3x3 matrix, m[row][column].
typedef struct {
    double m[3][3];
} gnc_mat3_t;

/// out = M v.
void gnc_m3_mul_v3(const gnc_mat3_t *m, const double v[3], double out[3]);
/// out = M^T v.
void gnc_m3_tmul_v3(const gnc_mat3_t *m, const double v[3], double out[3]);
/// out = A B.
void gnc_m3_mul(const gnc_mat3_t *a, const gnc_mat3_t *b, gnc_mat3_t *out);
/// out = M^T.
void gnc_m3_transpose(const gnc_mat3_t *m, gnc_mat3_t *out);
/// Largest |A_ij - B_ij|.
double gnc_m3_max_abs_diff(const gnc_mat3_t *a, const gnc_mat3_t *b);

#endif
