/// @file mat.h
/// Small dense matrix routines for the flight core.
///
/// Matrices are plain `double` arrays in row-major order with explicit
/// dimensions: element (i, j) of an r x c matrix `a` is `a[i * c + j]`.
/// The caller owns every buffer (fixed-size arrays sized at compile time);
/// nothing here allocates, recurses or loops without a bound (every loop is
/// bounded by the dimensions passed in).
///
/// Output buffers must not alias inputs unless a function says otherwise (the products
/// declare it with `restrict`). Products skip zero factors: the GNC matrices are sparse.
/// Pointer arguments are programming contracts checked with GNC_ASSERT;
/// numerical failures (zero pivot, not positive definite) are return values.
#ifndef GNC_MAT_H
#define GNC_MAT_H

#include <stdbool.h>
#include <stddef.h>

/// a = 0 (rows x cols).
void gnc_mat_zero(double *a, size_t rows, size_t cols);

/// a = I (n x n).
void gnc_mat_identity(double *a, size_t n);

/// dst = src (rows x cols); dst and src may be the same buffer.
void gnc_mat_copy(double *dst, const double *src, size_t rows, size_t cols);

/// at = a' where a is rows x cols (at is cols x rows).
void gnc_mat_transpose(double *at, const double *a, size_t rows, size_t cols);

/// c = a b with a m x k, b k x n, c m x n.
void gnc_mat_mul(double *restrict c, const double *restrict a, const double *restrict b, size_t m, size_t k, size_t n);

/// c = a' b with a k x m, b k x n, c m x n.
void gnc_mat_mul_at_b(double *restrict c, const double *restrict a, const double *restrict b, size_t k, size_t m,
                  size_t n);

/// c = a b' with a m x k, b n x k, c m x n.
void gnc_mat_mul_a_bt(double *restrict c, const double *restrict a, const double *restrict b, size_t m, size_t k,
                  size_t n);

/// c = a + b (any of the three may alias).
void gnc_mat_add(double *c, const double *a, const double *b, size_t rows, size_t cols);

/// c = a - b (any of the three may alias).
void gnc_mat_sub(double *c, const double *a, const double *b, size_t rows, size_t cols);

/// a = s a.
void gnc_mat_scale(double *a, double s, size_t rows, size_t cols);

/// y = y + alpha x over `count` elements.
void gnc_mat_axpy(double *y, double alpha, const double *x, size_t count);

/// a = (a + a') / 2 for a square n x n matrix, in place.
void gnc_mat_symmetrize(double *a, size_t n);

/// Largest |a_ij - a_ji| of a square matrix (0 for a symmetric one).
double gnc_mat_max_asymmetry(const double *a, size_t n);

/// Frobenius inner product sum_ij a_ij b_ij over `count` elements.
double gnc_mat_dot(const double *a, const double *b, size_t count);

/// Frobenius norm, computed with scaling so that it neither overflows nor
/// underflows for representable entries. NaN in, NaN out.
double gnc_mat_norm_fro(const double *a, size_t rows, size_t cols);

/// Infinity norm (largest absolute row sum).
double gnc_mat_norm_inf(const double *a, size_t rows, size_t cols);

/// True when all `count` elements are finite (no NaN, no infinity).
bool gnc_mat_all_finite(const double *a, size_t count);

/// In-place LU factorisation with partial (row) pivoting, P a = L U.
/// On return a holds L (unit lower, below the diagonal) and U; piv[k] is the
/// row swapped with row k at step k. Returns false when a pivot is zero or
/// not finite (a is then partly overwritten and must not be solved with).
bool gnc_mat_lu_factor(double *a, size_t *piv, size_t n);

/// Solves a x = b in place (b becomes x) with the factors of gnc_mat_lu_factor.
void gnc_mat_lu_solve(const double *lu, const size_t *piv, double *b, size_t n);

/// In-place Cholesky factorisation a = L L' of a symmetric matrix (only the
/// lower triangle is read). On return the lower triangle holds L and the
/// strict upper triangle is zeroed. Returns false when a is not (numerically)
/// positive definite or not finite.
bool gnc_mat_chol_factor(double *a, size_t n);

/// Solves (L L') x = b in place for one right-hand side.
void gnc_mat_chol_solve(const double *l, double *b, size_t n);

/// Forward substitution L y = b in place (L lower triangular from gnc_mat_chol_factor).
void gnc_mat_chol_forward(const double *l, double *b, size_t n);

#endif
