/// @file riccati.h
/// Continuous algebraic Riccati equation by Newton–Kleinman, fixed memory.
///
///     A'X + XA - X G X + Q = 0,   G = B R^-1 B',   K = R^-1 B' X
///
/// Each Newton step solves the Lyapunov equation for the increment N,
///     Acl' N + N Acl = -Res(X),   Acl = A - G X,   X <- X + t N,
/// in half-vectorised Kronecker form: the n(n+1)/2 unknowns N_ij (i <= j), one
/// equation per (i, j), i <= j. The operator is a sparse matrix whose pattern
/// follows from the structural pattern of Acl (pattern of A, the rows reached by
/// B, and the diagonal) and is fixed at gnc_riccati_init(): symbolic analysis and a
/// first factor there, klu_refactor + klu_solve per step, a singular-status and
/// reciprocal-pivot-growth check after every refactor with a full klu_factor as
/// a counted fallback. All SuiteSparse memory comes from the arena installed by
/// gnc_arena_install() (see gnc/arena.h); install it before gnc_riccati_init().
/// A dense-LU backend (same API, GNC_RICCATI_BACKEND_DENSE) is kept for comparison.
///
/// Scaling: every solve first balances the Hamiltonian [A -G; -Q -A'] by a
/// symplectic diagonal similarity diag(D, D^-1), D = diag(2^e_i) (Parlett-Reinsch
/// sweeps on the row/column 1-norms, powers of two, so exact): the iteration runs
/// on D^-1 A D, D^-1 B, D Q D and X = D^-1 Xs D^-1 is exact. R enters only
/// through G = B R^-1 B' and K.
///
/// Start: the caller's X0 (warm start, e.g. the previous GNC cycle). Without one
/// (or when it fails and `cold_fallback` is set), in this order:
///  1. Matrix sign function of the balanced Hamiltonian (Newton, Frobenius-norm
///     scaling, dense 2n x 2n LU, at most GNC_RICCATI_SIGN_ITER_MAX steps); X from
///     the least-squares system [W12; W22 + I] X = -[W11 + I; W21] (Householder
///     QR). It exists whenever the stabilising solution does (stabilisable pair,
///     no imaginary-axis Hamiltonian eigenvalue) and is already accurate for
///     well-conditioned problems: Newton-Kleinman then takes 0 to 2 steps.
///  2. Bass's gain on the controllable part, if the sign iteration fails: with
///     beta above the spread of A's spectrum, (A + beta I) Z + Z (A + beta I)' = 2G;
///     Z = V diag(lambda) V' (Jacobi). Range(Z) is the controllable subspace; the
///     closed loop A - G Z^+ is Hurwitz on it (poles at real part -beta) and equal
///     to A on the rest, whose dynamics U2' A U2 (U2: eigenvectors of the
///     eigenvalues below 1e-10 lambda_max) are tested by a Lyapunov equation.
///     Not Hurwitz proves an unstable mode that B cannot reach: NOT_STABILISABLE.
/// X0 = 0 is never used for an unstable A.
///
/// Step length: t = 1 unless the residual would grow, then the exact line
/// search of Benner & Byers (1998): Res(X + tN) = (1 - t) Res(X) - t^2 N G N,
/// so ||Res||_F^2 is a quartic in t, minimised on [0, 2].
///
/// Factor reuse (config `factor_reuse`): a step may reuse the last factor of
/// the operator (a simplified-Newton step) when the problem has moved little
/// since it was made (the warm-started GNC loop); the step is kept only if it
/// cuts the residual by `reuse_ratio`, else it is discarded and a fresh
/// refactor + Newton step is taken. The fixed point, Res(X) = 0, is the same.
///
/// Stopping rule: relative residual ||Res||_F / (||Q||_F + 2||A'X||_F +
/// ||XGX||_F) <= tol, where the iteration stops, or stagnation: two Newton steps
/// in a row that do not halve the best residual so far (rounding level reached,
/// or no progress). The best iterate is kept; the status is CONVERGED only if
/// its residual, recomputed on the caller's (unbalanced) A, B, Q, R, is <= tol.
/// Otherwise NOT_CONVERGED with that residual and the step count.
///
/// Closed-loop check: X finite and Acl = A - G X Hurwitz, certified by Lyapunov:
/// X > 0 and M = Q + XGX > 0 give Re lambda(Acl) <= -1/(2 ||X||_F ||M^-1||_F);
/// else (or if that margin is small) Acl'P + P Acl = -I with P > 0 gives
/// Re lambda(Acl) <= -1/(2 ||P||_F). The better bound is reported
/// (`cl_abscissa_bound`); a certified margin below GNC_RICCATI_MARGINAL_REL
/// max(1, ||A_bal||_F) sets `marginal` (a slow but stable pole, e.g. -1e-7): still
/// CONVERGED. Only a failed certificate is NOT_CONVERGED. A failed warm start
/// retries cold once (config).
///
/// Memory: everything is inside gnc_riccati_solver_t, sized by GNC_RICCATI_N_MAX at
/// compile time; the caller owns it (make it static: it is large). Not
/// re-entrant per instance; separate instances are independent apart from the
/// shared arena.
#ifndef GNC_RICCATI_H
#define GNC_RICCATI_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <klu.h>

/// Largest state dimension n (override with -DRICCATI_N_MAX=...; at least 12 for the SDRE).
#ifndef GNC_RICCATI_N_MAX
#define GNC_RICCATI_N_MAX 16
#endif
/// Largest input dimension m.
#define GNC_RICCATI_M_MAX GNC_RICCATI_N_MAX
/// Unknowns of the half-vectorised Lyapunov operator.
#define GNC_RICCATI_NH_MAX ((GNC_RICCATI_N_MAX * (GNC_RICCATI_N_MAX + 1)) / 2)
/// Bound on the operator's nonzeros (each equation couples at most 2n unknowns).
#define GNC_RICCATI_NNZ_MAX (GNC_RICCATI_NH_MAX * 2 * GNC_RICCATI_N_MAX)
/// Hard bound on Newton steps per solve (config max_iter is clipped to it).
#define GNC_RICCATI_ITER_MAX 100U
/// Bound on matrix-sign-function steps of the cold start.
#define GNC_RICCATI_SIGN_ITER_MAX 60U
/// Certified closed-loop margin, relative to max(1, ||A_bal||_F), below which a result is `marginal`.
#define GNC_RICCATI_MARGINAL_REL 1e-6

/// Solver status. The values are the ICD's (icd/gnc_icd.dbc, GNC_STATUS.solver).
typedef enum {
    GNC_RICCATI_NOT_RUN = 0,              ///< no solve yet
    GNC_RICCATI_CONVERGED = 1,            ///< X solves the CARE to tolerance and is stabilising
    GNC_RICCATI_NOT_CONVERGED = 2,        ///< iteration bound reached, or converged to a non-stabilising X
    GNC_RICCATI_NO_STABILISING_START = 3, ///< (A, B) not stabilisable (name kept for the ICD; see below)
    GNC_RICCATI_SINGULAR = 4,             ///< the Lyapunov operator was singular even after a full factor
    GNC_RICCATI_INVALID_INPUT = 5         ///< NaN/inf, wrong sizes, R not positive definite, off-pattern entry
} gnc_riccati_status_t;

/// Status 3 under its meaning: an unstable mode of A is not reachable from B
/// (proven by the Bass construction, see the file comment). Name "not_stabilisable".
#define GNC_RICCATI_NOT_STABILISABLE GNC_RICCATI_NO_STABILISING_START

/// Which start produced the accepted X (gnc_riccati_result_t.start).
typedef enum {
    GNC_RICCATI_START_NONE = 0,  ///< no X accepted
    GNC_RICCATI_START_WARM = 1,  ///< the caller's X0
    GNC_RICCATI_START_SIGN = 2,  ///< matrix sign function of the Hamiltonian
    GNC_RICCATI_START_BASS = 3   ///< Bass's gain on the controllable part
} gnc_riccati_start_t;

/// Linear-algebra backend for the Lyapunov steps.
typedef enum {
    GNC_RICCATI_BACKEND_KLU = 0,   ///< sparse LU, SuiteSparse KLU (flight default)
    GNC_RICCATI_BACKEND_DENSE = 1  ///< dense LU with partial pivoting (comparison)
} gnc_riccati_backend_t;

/// Configuration (all dimensionless unless stated).
typedef struct {
    size_t n;                   ///< state dimension, 1..GNC_RICCATI_N_MAX
    size_t m;                   ///< input dimension, 1..GNC_RICCATI_M_MAX
    gnc_riccati_backend_t backend;  ///< KLU or dense
    uint32_t max_iter;          ///< Newton steps per solve attempt (<= GNC_RICCATI_ITER_MAX)
    double tol;                 ///< relative residual accepted as converged
    double rgrowth_min;         ///< reciprocal pivot growth below which a full factor is redone
    bool factor_reuse;          ///< allow simplified-Newton steps on the last factor
    double reuse_ratio;         ///< a reused-factor step must cut the residual by this factor (0..1)
    bool cold_fallback;         ///< retry from the stabilising start when a warm start fails
} gnc_riccati_config_t;

/// Outcome of one gnc_riccati_solve().
typedef struct {
    gnc_riccati_status_t status;
    uint32_t iterations;    ///< Newton steps taken (all attempts)
    uint32_t refactors;     ///< operator factorisations (refactor or dense LU) this solve
    uint32_t full_factors;  ///< KLU full-factor fallbacks this solve (allocate from the arena)
    uint32_t reused_steps;  ///< steps taken on a reused factor
    double residual;        ///< final relative residual (see file comment); NaN if never formed
    bool warm;              ///< the accepted X came from the caller's X0
    bool cold_retry;        ///< a warm start failed and the cold start was used
    bool stagnated;         ///< the last attempt stopped on stagnation, not on tol
    bool marginal;          ///< CONVERGED, but the certified closed-loop margin is small
    double cl_abscissa_bound;  ///< every closed-loop eigenvalue has Re <= this (< 0); NaN if not certified
    uint32_t sign_steps;    ///< matrix-sign-function steps (cold start)
    gnc_riccati_start_t start;  ///< start of the accepted X
} gnc_riccati_result_t;

/// Error counters, cumulative over the solver's life.
typedef struct {
    uint32_t solves;
    uint32_t invalid_inputs;
    uint32_t no_start;
    uint32_t not_converged;
    uint32_t singular;
    uint32_t full_factors;      ///< KLU full-factor fallbacks (after init)
    uint32_t klu_errors;        ///< KLU calls that failed (status < 0)
    uint32_t warm_failures;     ///< warm starts that did not converge
    uint32_t sign_failures;     ///< cold starts where the sign iteration failed (Bass used)
    uint32_t marginal;          ///< CONVERGED results flagged marginal
} gnc_riccati_counters_t;

/// Solver instance; fields are private. Zero-initialise before the first
/// gnc_riccati_init() (static storage is).
typedef struct {
    uint32_t magic;
    gnc_riccati_config_t cfg;
    size_t nh;
    // Structural patterns (1 = may be nonzero): of A and B as declared, and of Acl.
    uint8_t pat_a[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    uint8_t pat_b[GNC_RICCATI_N_MAX * GNC_RICCATI_M_MAX];
    uint8_t pat_acl[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    // Operator assembly: value Ax[pos[c]] += Acl[src[c]] for every contribution c.
    size_t ncontrib;
    int32_t contrib_pos[GNC_RICCATI_NNZ_MAX];
    uint16_t contrib_src[GNC_RICCATI_NNZ_MAX];
    // KLU (compressed column, structural zeros kept explicit).
    int32_t nnz;
    int ap[GNC_RICCATI_NH_MAX + 1];
    int ai[GNC_RICCATI_NNZ_MAX];
    double ax[GNC_RICCATI_NNZ_MAX];
    klu_symbolic *symbolic;
    klu_numeric *numeric;
    klu_common common;
    // Dense backend (also used for the stabilising start).
    double dense[GNC_RICCATI_NH_MAX * GNC_RICCATI_NH_MAX];
    size_t dpiv[GNC_RICCATI_NH_MAX];
    bool factor_valid;  ///< the backend holds a usable factor (reusable)
    // Work matrices.
    double g[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];   ///< G, balanced
    double qs[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];  ///< symmetrised Q of the current solve, balanced
    double q_norm;                             ///< ||Q||_F, balanced
    double y[GNC_RICCATI_M_MAX * GNC_RICCATI_N_MAX];   ///< W'X, W = B L^-T (balanced)
    double rchol[GNC_RICCATI_M_MAX * GNC_RICCATI_M_MAX];
    double x[2][GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double gx[2][GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double res[2][GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double acl[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double step[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double t1[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double t2[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double bw[GNC_RICCATI_N_MAX * GNC_RICCATI_M_MAX];
    double rhs[GNC_RICCATI_NH_MAX];
    // Balancing (exponents of D) and the unbalanced data for the final check.
    int bal_exp[GNC_RICCATI_N_MAX];
    bool bal_valid;  ///< bal_exp is of an earlier solve (kept by warm starts)
    double as[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];   ///< D^-1 A D
    double bw0[GNC_RICCATI_N_MAX * GNC_RICCATI_M_MAX];  ///< W = B L^-T, unbalanced
    double q0[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];   ///< symmetrised Q, unbalanced
    double q0_norm;
    double xbest[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double gxbest[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    // Cold start: sign function (2n x 2n) and the Bass eigenvectors.
    double hw[4 * GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double hi[4 * GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double hlu[4 * GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    size_t hpiv[2 * GNC_RICCATI_N_MAX];
    double ev[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    double eval[GNC_RICCATI_N_MAX];
    gnc_riccati_counters_t counters;
} gnc_riccati_solver_t;

/// Defaults for an n-state, m-input problem: KLU, 40 steps, tol 1e-12,
/// rgrowth_min 1e-10, factor reuse on with ratio 0.1, cold fallback on.
gnc_riccati_config_t gnc_riccati_config_default(size_t n, size_t m);

/// Result codes of gnc_riccati_init().
typedef enum {
    GNC_RICCATI_INIT_OK = 0,
    GNC_RICCATI_INIT_BAD_CONFIG = -1,  ///< sizes, tolerances or backend out of range
    GNC_RICCATI_INIT_NO_ARENA = -2,    ///< KLU backend but no arena installed
    GNC_RICCATI_INIT_KLU = -3          ///< klu_analyze / klu_factor failed (e.g. arena too small)
} gnc_riccati_init_result_t;

/// Prepares a solver: fixes the structural patterns of A (n x n) and B (n x m),
/// row-major, nonzero = may be nonzero (NULL = dense), builds the operator
/// pattern and, for KLU, runs klu_analyze and a first klu_factor on
/// representative values. Re-initialising releases the previous KLU objects.
gnc_riccati_init_result_t gnc_riccati_init(gnc_riccati_solver_t *s, const gnc_riccati_config_t *cfg, const uint8_t *pattern_a,
                                   const uint8_t *pattern_b);

/// Returns the KLU objects to the arena; the solver must be re-initialised before use.
void gnc_riccati_release(gnc_riccati_solver_t *s);

/// Solves the CARE. A n x n, B n x m, Q n x n symmetric >= 0, R m x m symmetric
/// > 0, all row-major; X0 (n x n) a warm start or NULL. On CONVERGED writes
/// X (n x n) and, if not NULL, K = R^-1 B' X (m x n); otherwise leaves them
/// untouched. Entries of A or B outside the declared patterns are INVALID_INPUT.
/// `result` may be NULL. Never allocates except the counted KLU fallback.
gnc_riccati_status_t gnc_riccati_solve(gnc_riccati_solver_t *s, const double *a, const double *b, const double *q,
                               const double *r, const double *x0, double *x, double *k,
                               gnc_riccati_result_t *result);

/// Cumulative counters.
gnc_riccati_counters_t gnc_riccati_counters(const gnc_riccati_solver_t *s);

/// Lower-case name of a status ("converged", "not_converged", ...).
const char *gnc_riccati_status_name(gnc_riccati_status_t status);

#endif
