// Small dense matrix routines (see gnc/mat.h). Row-major, caller-owned buffers.
#include "gnc/mat.h"

#include <float.h>
#include <math.h>

#include "gnc/gnc_assert.h"

void gnc_mat_zero(double *a, size_t rows, size_t cols)
{
    GNC_ASSERT(a != NULL);
    for (size_t i = 0U; i < rows * cols; i++) {
        a[i] = 0.0;
    }
}

void gnc_mat_identity(double *a, size_t n)
{
    gnc_mat_zero(a, n, n);
    for (size_t i = 0U; i < n; i++) {
        a[i * n + i] = 1.0;
    }
}

void gnc_mat_copy(double *dst, const double *src, size_t rows, size_t cols)
{
    GNC_ASSERT((dst != NULL) && (src != NULL));
    if (dst != src) {
        for (size_t i = 0U; i < rows * cols; i++) {
            dst[i] = src[i];
        }
    }
}

void gnc_mat_transpose(double *at, const double *a, size_t rows, size_t cols)
{
    GNC_ASSERT((at != NULL) && (a != NULL) && (at != a));
    for (size_t i = 0U; i < rows; i++) {
        for (size_t j = 0U; j < cols; j++) {
            at[j * rows + i] = a[i * cols + j];
        }
    }
}

void gnc_mat_mul(double *restrict c, const double *restrict a, const double *restrict b, size_t m, size_t k, size_t n)
{
    GNC_ASSERT((c != NULL) && (a != NULL) && (b != NULL) && (c != a) && (c != b));
    gnc_mat_zero(c, m, n);
    // i-p-j order: the inner loop runs along contiguous rows of b and c. Zero factors are
    // skipped (the GNC matrices are sparse); with finite b that changes no result bit
    // except the sign of an exact zero.
    for (size_t i = 0U; i < m; i++) {
        for (size_t p = 0U; p < k; p++) {
            const double aip = a[i * k + p];
            if (aip == 0.0) {
                continue;
            }
            for (size_t j = 0U; j < n; j++) {
                c[i * n + j] += aip * b[p * n + j];
            }
        }
    }
}

void gnc_mat_mul_at_b(double *restrict c, const double *restrict a, const double *restrict b, size_t k, size_t m,
                  size_t n)
{
    GNC_ASSERT((c != NULL) && (a != NULL) && (b != NULL) && (c != a) && (c != b));
    gnc_mat_zero(c, m, n);
    for (size_t p = 0U; p < k; p++) {
        for (size_t i = 0U; i < m; i++) {
            const double api = a[p * m + i];
            if (api == 0.0) {
                continue;  // as in gnc_mat_mul
            }
            for (size_t j = 0U; j < n; j++) {
                c[i * n + j] += api * b[p * n + j];
            }
        }
    }
}

void gnc_mat_mul_a_bt(double *restrict c, const double *restrict a, const double *restrict b, size_t m, size_t k,
                  size_t n)
{
    GNC_ASSERT((c != NULL) && (a != NULL) && (b != NULL) && (c != a) && (c != b));
    for (size_t i = 0U; i < m; i++) {
        for (size_t j = 0U; j < n; j++) {
            double s = 0.0;
            for (size_t p = 0U; p < k; p++) {
                s += a[i * k + p] * b[j * k + p];
            }
            c[i * n + j] = s;
        }
    }
}

void gnc_mat_add(double *c, const double *a, const double *b, size_t rows, size_t cols)
{
    GNC_ASSERT((c != NULL) && (a != NULL) && (b != NULL));
    for (size_t i = 0U; i < rows * cols; i++) {
        c[i] = a[i] + b[i];
    }
}

void gnc_mat_sub(double *c, const double *a, const double *b, size_t rows, size_t cols)
{
    GNC_ASSERT((c != NULL) && (a != NULL) && (b != NULL));
    for (size_t i = 0U; i < rows * cols; i++) {
        c[i] = a[i] - b[i];
    }
}

void gnc_mat_scale(double *a, double s, size_t rows, size_t cols)
{
    GNC_ASSERT(a != NULL);
    for (size_t i = 0U; i < rows * cols; i++) {
        a[i] *= s;
    }
}

void gnc_mat_axpy(double *y, double alpha, const double *x, size_t count)
{
    GNC_ASSERT((y != NULL) && (x != NULL));
    for (size_t i = 0U; i < count; i++) {
        y[i] += alpha * x[i];
    }
}

void gnc_mat_symmetrize(double *a, size_t n)
{
    GNC_ASSERT(a != NULL);
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = i + 1U; j < n; j++) {
            const double s = 0.5 * (a[i * n + j] + a[j * n + i]);
            a[i * n + j] = s;
            a[j * n + i] = s;
        }
    }
}

double gnc_mat_max_asymmetry(const double *a, size_t n)
{
    GNC_ASSERT(a != NULL);
    double worst = 0.0;
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = i + 1U; j < n; j++) {
            const double d = fabs(a[i * n + j] - a[j * n + i]);
            // Written so that a NaN difference propagates (comparisons with NaN are false).
            worst = (d > worst) ? d : ((d == d) ? worst : d);
        }
    }
    return worst;
}

double gnc_mat_dot(const double *a, const double *b, size_t count)
{
    GNC_ASSERT((a != NULL) && (b != NULL));
    double s = 0.0;
    for (size_t i = 0U; i < count; i++) {
        s += a[i] * b[i];
    }
    return s;
}

double gnc_mat_norm_fro(const double *a, size_t rows, size_t cols)
{
    GNC_ASSERT(a != NULL);
    // Plain sum of squares first; only if it overflowed or underflowed, a second pass
    // scaled by the largest magnitude (safe for entries near DBL_MAX or DBL_MIN).
    double s = 0.0;
    double amax = 0.0;
    for (size_t i = 0U; i < rows * cols; i++) {
        const double v = fabs(a[i]);
        s += v * v;
        if (!(v <= amax)) {  // also catches NaN
            amax = v;
        }
    }
    if ((amax == 0.0) || !isfinite(amax)) {
        return amax;
    }
    if (isfinite(s) && (s >= DBL_MIN) && (s >= (amax * amax))) {
        return sqrt(s);
    }
    s = 0.0;
    for (size_t i = 0U; i < rows * cols; i++) {
        const double v = a[i] / amax;
        s += v * v;
    }
    return amax * sqrt(s);
}

double gnc_mat_norm_inf(const double *a, size_t rows, size_t cols)
{
    GNC_ASSERT(a != NULL);
    double worst = 0.0;
    for (size_t i = 0U; i < rows; i++) {
        double s = 0.0;
        for (size_t j = 0U; j < cols; j++) {
            s += fabs(a[i * cols + j]);
        }
        if (!(s <= worst)) {
            worst = s;
        }
    }
    return worst;
}

bool gnc_mat_all_finite(const double *a, size_t count)
{
    GNC_ASSERT(a != NULL);
    bool ok = true;
    for (size_t i = 0U; i < count; i++) {
        ok = ok && (isfinite(a[i]) != 0);
    }
    return ok;
}

bool gnc_mat_lu_factor(double *a, size_t *piv, size_t n)
{
    GNC_ASSERT((a != NULL) && (piv != NULL));
    for (size_t k = 0U; k < n; k++) {
        size_t p = k;
        double best = fabs(a[k * n + k]);
        for (size_t i = k + 1U; i < n; i++) {
            const double v = fabs(a[i * n + k]);
            if (v > best) {
                best = v;
                p = i;
            }
        }
        piv[k] = p;
        if (!(best > 0.0) || !isfinite(best)) {
            return false;
        }
        if (p != k) {
            for (size_t j = 0U; j < n; j++) {
                const double t = a[k * n + j];
                a[k * n + j] = a[p * n + j];
                a[p * n + j] = t;
            }
        }
        const double inv = 1.0 / a[k * n + k];
        for (size_t i = k + 1U; i < n; i++) {
            const double l = a[i * n + k] * inv;
            a[i * n + k] = l;
            if (l != 0.0) {
                for (size_t j = k + 1U; j < n; j++) {
                    a[i * n + j] -= l * a[k * n + j];
                }
            }
        }
    }
    return true;
}

void gnc_mat_lu_solve(const double *lu, const size_t *piv, double *b, size_t n)
{
    GNC_ASSERT((lu != NULL) && (piv != NULL) && (b != NULL));
    for (size_t k = 0U; k < n; k++) {
        const size_t p = piv[k];
        GNC_ASSERT(p < n);
        if (p != k) {
            const double t = b[k];
            b[k] = b[p];
            b[p] = t;
        }
    }
    for (size_t i = 0U; i < n; i++) {
        double s = b[i];
        for (size_t j = 0U; j < i; j++) {
            s -= lu[i * n + j] * b[j];
        }
        b[i] = s;
    }
    for (size_t ii = 0U; ii < n; ii++) {
        const size_t i = n - 1U - ii;
        double s = b[i];
        for (size_t j = i + 1U; j < n; j++) {
            s -= lu[i * n + j] * b[j];
        }
        b[i] = s / lu[i * n + i];
    }
}

bool gnc_mat_chol_factor(double *a, size_t n)
{
    GNC_ASSERT(a != NULL);
    for (size_t j = 0U; j < n; j++) {
        double d = a[j * n + j];
        for (size_t k = 0U; k < j; k++) {
            d -= a[j * n + k] * a[j * n + k];
        }
        if (!(d > 0.0) || !isfinite(d)) {
            return false;
        }
        const double ljj = sqrt(d);
        a[j * n + j] = ljj;
        for (size_t i = j + 1U; i < n; i++) {
            double s = a[i * n + j];
            for (size_t k = 0U; k < j; k++) {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / ljj;
        }
        for (size_t i = j + 1U; i < n; i++) {
            a[j * n + i] = 0.0;
        }
    }
    return true;
}

void gnc_mat_chol_forward(const double *l, double *b, size_t n)
{
    GNC_ASSERT((l != NULL) && (b != NULL));
    for (size_t i = 0U; i < n; i++) {
        double s = b[i];
        for (size_t k = 0U; k < i; k++) {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

void gnc_mat_chol_solve(const double *l, double *b, size_t n)
{
    gnc_mat_chol_forward(l, b, n);
    for (size_t ii = 0U; ii < n; ii++) {
        const size_t i = n - 1U - ii;
        double s = b[i];
        for (size_t k = i + 1U; k < n; k++) {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}
