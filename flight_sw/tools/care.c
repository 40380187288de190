// care: solve one continuous algebraic Riccati equation with exactly the flight solver.
//
//   care --json FILE [--repeat N] [--backend klu|dense] [--no-reuse] [--full-pattern]
//   care --sdre-problem          print the 12-state SDRE problem of a representative
//                                final-approach state as JSON (input for the above)
//
// --full-pattern declares A and B dense (default: the structural pattern of the given values).
// FILE holds {"A": [[...]], "B": [[...]], "Q": [[...]], "R": [[...]]} (row-major nested
// lists), optionally "X0" (warm start). Output, one JSON object on stdout:
//   {"status": "converged", "X": [[...]], "K": [[...]], "iterations": k, "residual": r, ...}
// With --repeat N also solve_us_cold_cpu(_median) (thread CPU time of the cold solves, immune to
// preemption on a loaded machine) and solve_us_cold (mean wall time of a solve without warm start) and
// solve_us_warm (mean time of a re-solve warm-started from the previous solution of a
// slightly perturbed problem, as in the GNC loop), with medians and mean iterations.
// Exit status: 0 converged, 1 solver reported another status, 2 bad input or usage.
// A host tool: it may use the heap and the clock; the solver it calls does neither.
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gnc/arena.h"
#include "gnc/riccati.h"
#include "gnc/sdre.h"

#define ARENA_BYTES (8U * 1024U * 1024U)

static unsigned char arena_buf[ARENA_BYTES];
static arena_t arena;
static gnc_riccati_solver_t solver;

// ---------------------------------------------------------------------------------------------
// Minimal JSON reader: enough for an object of numeric matrices; other values are skipped.

typedef struct {
    const char *start;
    const char *p;
    const char *end;
    char err[160];
} json_t;

typedef struct {
    size_t rows;
    size_t cols;
    double v[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    int present;
} matrix_t;

static void skip_ws(json_t *j)
{
    while ((j->p < j->end) && ((*j->p == ' ') || (*j->p == '\t') || (*j->p == '\n') || (*j->p == '\r'))) {
        j->p++;
    }
}

static int fail(json_t *j, const char *msg)
{
    if (j->err[0] == '\0') {
        (void)snprintf(j->err, sizeof(j->err), "%s at byte %ld", msg, (long)(j->p - j->start));
    }
    return 0;
}

static int expect(json_t *j, char c)
{
    skip_ws(j);
    if ((j->p < j->end) && (*j->p == c)) {
        j->p++;
        return 1;
    }
    char msg[32];
    (void)snprintf(msg, sizeof(msg), "expected '%c'", c);
    return fail(j, msg);
}

// JSON number grammar checked first (strtod alone would accept "nan", "inf", hex).
static int parse_number(json_t *j, double *out)
{
    skip_ws(j);
    const char *s = j->p;
    const char *q = s;
    if ((q < j->end) && (*q == '-')) {
        q++;
    }
    if ((q >= j->end) || !isdigit((unsigned char)*q)) {
        return fail(j, "expected a number");
    }
    if (*q == '0') {
        q++;
    } else {
        while ((q < j->end) && isdigit((unsigned char)*q)) {
            q++;
        }
    }
    if ((q < j->end) && (*q == '.')) {
        q++;
        if ((q >= j->end) || !isdigit((unsigned char)*q)) {
            return fail(j, "bad fraction");
        }
        while ((q < j->end) && isdigit((unsigned char)*q)) {
            q++;
        }
    }
    if ((q < j->end) && ((*q == 'e') || (*q == 'E'))) {
        q++;
        if ((q < j->end) && ((*q == '+') || (*q == '-'))) {
            q++;
        }
        if ((q >= j->end) || !isdigit((unsigned char)*q)) {
            return fail(j, "bad exponent");
        }
        while ((q < j->end) && isdigit((unsigned char)*q)) {
            q++;
        }
    }
    char buf[64];
    const size_t len = (size_t)(q - s);
    if (len >= sizeof(buf)) {
        return fail(j, "number too long");
    }
    memcpy(buf, s, len);
    buf[len] = '\0';
    errno = 0;
    *out = strtod(buf, NULL);
    if (!isfinite(*out)) {
        return fail(j, "number out of range");
    }
    j->p = q;
    return 1;
}

static int parse_string(json_t *j, char *out, size_t cap)
{
    if (!expect(j, '"')) {
        return 0;
    }
    size_t n = 0U;
    while ((j->p < j->end) && (*j->p != '"')) {
        if (*j->p == '\\') {
            j->p++;  // escapes are kept verbatim; keys here are plain ASCII
            if (j->p >= j->end) {
                break;
            }
        }
        if ((out != NULL) && ((n + 1U) < cap)) {
            out[n++] = *j->p;
        }
        j->p++;
    }
    if (out != NULL) {
        out[n] = '\0';
    }
    return expect(j, '"');
}

static int skip_value(json_t *j, int depth);

static int skip_container(json_t *j, char open, char close, int depth)
{
    if (!expect(j, open)) {
        return 0;
    }
    skip_ws(j);
    if ((j->p < j->end) && (*j->p == close)) {
        j->p++;
        return 1;
    }
    for (;;) {
        if (open == '{') {
            if (!parse_string(j, NULL, 0U) || !expect(j, ':')) {
                return 0;
            }
        }
        if (!skip_value(j, depth + 1)) {
            return 0;
        }
        skip_ws(j);
        if ((j->p < j->end) && (*j->p == ',')) {
            j->p++;
            continue;
        }
        return expect(j, close);
    }
}

static int skip_value(json_t *j, int depth)
{
    if (depth > 64) {
        return fail(j, "nesting too deep");
    }
    skip_ws(j);
    if (j->p >= j->end) {
        return fail(j, "unexpected end");
    }
    const char c = *j->p;
    if (c == '{') {
        return skip_container(j, '{', '}', depth);
    }
    if (c == '[') {
        return skip_container(j, '[', ']', depth);
    }
    if (c == '"') {
        return parse_string(j, NULL, 0U);
    }
    const char *words[3] = {"true", "false", "null"};
    for (int w = 0; w < 3; w++) {
        const size_t len = strlen(words[w]);
        if (((size_t)(j->end - j->p) >= len) && (strncmp(j->p, words[w], len) == 0)) {
            j->p += len;
            return 1;
        }
    }
    double dummy;
    return parse_number(j, &dummy);
}

static int parse_matrix(json_t *j, matrix_t *m)
{
    m->rows = 0U;
    m->cols = 0U;
    m->present = 1;
    if (!expect(j, '[')) {
        return 0;
    }
    for (;;) {
        skip_ws(j);
        if ((m->rows == 0U) && (j->p < j->end) && (*j->p == ']')) {
            break;
        }
        if (!expect(j, '[')) {
            return 0;
        }
        size_t cols = 0U;
        for (;;) {
            double v;
            if (!parse_number(j, &v)) {
                return 0;
            }
            if ((m->rows < GNC_RICCATI_N_MAX) && (cols < GNC_RICCATI_N_MAX)) {
                m->v[m->rows * GNC_RICCATI_N_MAX + cols] = v;  // larger matrices: counted, reported below
            }
            cols++;
            skip_ws(j);
            if ((j->p < j->end) && (*j->p == ',')) {
                j->p++;
                continue;
            }
            if (!expect(j, ']')) {
                return 0;
            }
            break;
        }
        if ((m->rows > 0U) && (cols != m->cols)) {
            (void)snprintf(j->err, sizeof(j->err), "row %zu has %zu entries, row 0 has %zu", m->rows, cols, m->cols);
            return 0;
        }
        m->cols = cols;
        m->rows++;
        skip_ws(j);
        if ((j->p < j->end) && (*j->p == ',')) {
            j->p++;
            continue;
        }
        break;
    }
    return expect(j, ']');
}

// Compacts the padded rows (stride GNC_RICCATI_N_MAX) into a dense row-major block.
static void compact(const matrix_t *m, double *out)
{
    for (size_t i = 0U; i < m->rows; i++) {
        for (size_t k = 0U; k < m->cols; k++) {
            out[i * m->cols + k] = m->v[i * GNC_RICCATI_N_MAX + k];
        }
    }
}

typedef struct {
    matrix_t a, b, q, r, x0;
} problem_t;

static int parse_problem(const char *text, size_t len, problem_t *pr, char *err, size_t errcap)
{
    json_t j = {text, text, text + len, {0}};
    memset(pr, 0, sizeof(*pr));
    int ok = expect(&j, '{');
    skip_ws(&j);
    if (ok && (j.p < j.end) && (*j.p == '}')) {
        j.p++;
    } else {
        while (ok) {
            char key[32];
            ok = parse_string(&j, key, sizeof(key)) && expect(&j, ':');
            if (!ok) {
                break;
            }
            matrix_t *target = NULL;
            if (strcmp(key, "A") == 0) {
                target = &pr->a;
            } else if (strcmp(key, "B") == 0) {
                target = &pr->b;
            } else if (strcmp(key, "Q") == 0) {
                target = &pr->q;
            } else if (strcmp(key, "R") == 0) {
                target = &pr->r;
            } else if (strcmp(key, "X0") == 0) {
                target = &pr->x0;
            }
            ok = (target != NULL) ? parse_matrix(&j, target) : skip_value(&j, 0);
            skip_ws(&j);
            if (ok && (j.p < j.end) && (*j.p == ',')) {
                j.p++;
                continue;
            }
            ok = ok && expect(&j, '}');
            break;
        }
    }
    skip_ws(&j);
    if (ok && (j.p != j.end)) {
        ok = fail(&j, "trailing characters after the object");
    }
    if (!ok) {
        (void)snprintf(err, errcap, "malformed JSON: %s", j.err);
        return 0;
    }
    const size_t n = pr->a.rows;
    const size_t m = pr->b.cols;
    // Sizes above the compile-time bound: a limit of this build, not a malformed file.
    const matrix_t *all[5] = {&pr->a, &pr->b, &pr->q, &pr->r, &pr->x0};
    size_t big = 0U;
    for (int i = 0; i < 5; i++) {
        big = (all[i]->rows > big) ? all[i]->rows : big;
        big = (all[i]->cols > big) ? all[i]->cols : big;
    }
    if (big > GNC_RICCATI_N_MAX) {
        if (n > GNC_RICCATI_N_MAX) {
            (void)snprintf(err, errcap, "n = %zu exceeds the compiled bound %d", n, GNC_RICCATI_N_MAX);
        } else {
            (void)snprintf(err, errcap, "m = %zu exceeds the compiled bound %d", (m > n) ? m : big, GNC_RICCATI_N_MAX);
        }
        return 0;
    }
    const struct {
        const matrix_t *mat;
        const char *name;
        size_t rows, cols;
        int required;
    } want[5] = {{&pr->a, "A", n, n, 1}, {&pr->b, "B", n, m, 1}, {&pr->q, "Q", n, n, 1}, {&pr->r, "R", m, m, 1},
                 {&pr->x0, "X0", n, n, 0}};
    for (int i = 0; i < 5; i++) {
        if (!want[i].mat->present) {
            if (want[i].required) {
                (void)snprintf(err, errcap, "missing field \"%s\"", want[i].name);
                return 0;
            }
            continue;
        }
        if ((want[i].mat->rows != want[i].rows) || (want[i].mat->cols != want[i].cols) || (want[i].rows == 0U) ||
            (want[i].cols == 0U)) {
            (void)snprintf(err, errcap, "field \"%s\" is %zu x %zu, expected %zu x %zu", want[i].name,
                           want[i].mat->rows, want[i].mat->cols, want[i].rows, want[i].cols);
            return 0;
        }
    }
    return 1;
}

// ---------------------------------------------------------------------------------------------
// Output

static void print_matrix(const char *name, const double *v, size_t rows, size_t cols)
{
    printf("\"%s\": [", name);
    for (size_t i = 0U; i < rows; i++) {
        printf("%s[", (i == 0U) ? "" : ", ");
        for (size_t k = 0U; k < cols; k++) {
            printf("%s%.17g", (k == 0U) ? "" : ", ", v[i * cols + k]);
        }
        printf("]");
    }
    printf("]");
}

static double now_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return ((double)ts.tv_sec * 1e6) + ((double)ts.tv_nsec * 1e-3);
}

static double cpu_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ((double)ts.tv_sec * 1e6) + ((double)ts.tv_nsec * 1e-3);
}

static int cmp_double(const void *x, const void *y)
{
    const double a = *(const double *)x;
    const double b = *(const double *)y;
    return (a < b) ? -1 : ((a > b) ? 1 : 0);
}

static double median(double *v, size_t count)
{
    qsort(v, count, sizeof(double), cmp_double);
    return ((count % 2U) == 1U) ? v[count / 2U] : 0.5 * (v[count / 2U - 1U] + v[count / 2U]);
}

static double mean(const double *v, size_t count)
{
    double s = 0.0;
    for (size_t i = 0U; i < count; i++) {
        s += v[i];
    }
    return s / (double)count;
}

// ---------------------------------------------------------------------------------------------

static char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        return NULL;
    }
    size_t cap = 65536U;
    char *buf = malloc(cap + 1U);
    size_t n = 0U;
    while (buf != NULL) {
        const size_t got = fread(buf + n, 1U, cap - n, f);
        n += got;
        if (n < cap) {
            break;
        }
        cap *= 2U;
        char *nb = realloc(buf, cap + 1U);
        if (nb == NULL) {
            free(buf);
            buf = NULL;
        }
        buf = nb;
    }
    (void)fclose(f);
    if (buf != NULL) {
        buf[n] = '\0';
        *len = n;
    }
    return buf;
}

static int usage(void)
{
    fprintf(stderr, "usage: care --json FILE [--repeat N] [--backend klu|dense] [--no-reuse] [--full-pattern]\n"
                    "       care --sdre-problem\n");
    return 2;
}

// Deterministic perturbation factors in [-1, 1) for the warm-start timing.
static double lcg(unsigned *state)
{
    *state = (*state * 1664525U) + 1013904223U;
    return ((double)(*state >> 8) / 8388608.0) - 1.0;
}

typedef struct {
    double *t_us;
    double *cpu_us;
    double iterations;
    long failures;
} timing_t;

__attribute__((noinline)) static void time_cold(long repeat, const double *a, const double *b, const double *q, const double *r, timing_t *tm)
{
    static double x[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    gnc_riccati_result_t res;
    for (long i = 0; i < repeat; i++) {
        const double c0 = cpu_us();
        const double t0 = now_us();
        const gnc_riccati_status_t st = gnc_riccati_solve(&solver, a, b, q, r, NULL, x, NULL, &res);
        tm->t_us[i] = now_us() - t0;
        tm->cpu_us[i] = cpu_us() - c0;
        tm->iterations += (double)res.iterations;
        tm->failures += (st == GNC_RICCATI_CONVERGED) ? 0 : 1;
    }
}

// As in the GNC loop: each problem is the base one with every entry of A changed by up to
// 1e-4 relative (same pattern), warm-started from the solution of the previous problem.
__attribute__((noinline)) static void time_warm(long repeat, const double *a, const double *b, const double *q, const double *r, size_t n,
                      const double *x_ref, timing_t *tm)
{
    static double x[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    static double xprev[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    static double ap[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX];
    gnc_riccati_result_t res;
    memcpy(xprev, x_ref, sizeof(double) * n * n);
    unsigned seed = 1U;
    for (long i = 0; i < repeat; i++) {
        for (size_t e = 0U; e < n * n; e++) {
            ap[e] = a[e] * (1.0 + (1e-4 * lcg(&seed)));
        }
        const double t0 = now_us();
        const gnc_riccati_status_t st = gnc_riccati_solve(&solver, ap, b, q, r, xprev, x, NULL, &res);
        tm->t_us[i] = now_us() - t0;
        tm->iterations += (double)res.iterations;
        tm->failures += (st == GNC_RICCATI_CONVERGED) ? 0 : 1;
        if (st == GNC_RICCATI_CONVERGED) {
            memcpy(xprev, x, sizeof(double) * n * n);
        }
    }
}

static int run_repeat(long repeat, const double *a, const double *b, const double *q, const double *r, size_t n,
                      const double *x_ref)
{
    timing_t cold = {malloc(sizeof(double) * (size_t)repeat), malloc(sizeof(double) * (size_t)repeat), 0.0, 0};
    timing_t warm = {malloc(sizeof(double) * (size_t)repeat), NULL, 0.0, 0};
    if ((cold.t_us == NULL) || (cold.cpu_us == NULL) || (warm.t_us == NULL)) {
        return 0;
    }
    time_cold(repeat, a, b, q, r, &cold);
    time_warm(repeat, a, b, q, r, n, x_ref, &warm);
    const size_t nr = (size_t)repeat;
    printf(", \"repeat\": %ld, \"solve_us_cold\": %.3f, \"solve_us_warm\": %.3f", repeat, mean(cold.t_us, nr),
           mean(warm.t_us, nr));
    printf(", \"solve_us_cold_median\": %.3f, \"solve_us_warm_median\": %.3f", median(cold.t_us, nr),
           median(warm.t_us, nr));
    printf(", \"solve_us_cold_cpu\": %.3f, \"solve_us_cold_cpu_median\": %.3f", mean(cold.cpu_us, nr),
           median(cold.cpu_us, nr));
    printf(", \"iterations_cold_mean\": %.3f, \"iterations_warm_mean\": %.3f, \"repeat_failures\": %ld",
           cold.iterations / (double)repeat, warm.iterations / (double)repeat, cold.failures + warm.failures);
    free(cold.t_us);
    free(cold.cpu_us);
    free(warm.t_us);
    return 1;
}

static int print_sdre_problem(void)
{
    static gnc_sdre_problem_t p;
    if (!gnc_sdre_example_problem(&p)) {
        fprintf(stderr, "care: could not build the SDRE example problem\n");
        return 1;
    }
    printf("{");
    print_matrix("A", p.a, GNC_SDRE_NX, GNC_SDRE_NX);
    printf(", ");
    print_matrix("B", p.b, GNC_SDRE_NX, GNC_SDRE_NU);
    printf(", ");
    print_matrix("Q", p.q, GNC_SDRE_NX, GNC_SDRE_NX);
    printf(", ");
    print_matrix("R", p.r, GNC_SDRE_NU, GNC_SDRE_NU);
    printf("}\n");
    return 0;
}

int main(int argc, char **argv)
{
    const char *path = NULL;
    long repeat = 0;
    gnc_riccati_backend_t backend = GNC_RICCATI_BACKEND_KLU;
    int reuse = 1;
    int full_pattern = 0;
    for (int i = 1; i < argc; i++) {
        if ((strcmp(argv[i], "--json") == 0) && ((i + 1) < argc)) {
            path = argv[++i];
        } else if ((strcmp(argv[i], "--repeat") == 0) && ((i + 1) < argc)) {
            char *endp = NULL;
            repeat = strtol(argv[++i], &endp, 10);
            if ((endp == NULL) || (*endp != '\0') || (repeat < 1) || (repeat > 10000000)) {
                fprintf(stderr, "care: --repeat needs a positive integer\n");
                return 2;
            }
        } else if ((strcmp(argv[i], "--backend") == 0) && ((i + 1) < argc)) {
            const char *bk = argv[++i];
            if (strcmp(bk, "klu") == 0) {
                backend = GNC_RICCATI_BACKEND_KLU;
            } else if (strcmp(bk, "dense") == 0) {
                backend = GNC_RICCATI_BACKEND_DENSE;
            } else {
                fprintf(stderr, "care: --backend must be klu or dense\n");
                return 2;
            }
        } else if (strcmp(argv[i], "--no-reuse") == 0) {
            reuse = 0;
        } else if (strcmp(argv[i], "--full-pattern") == 0) {
            full_pattern = 1;
        } else if (strcmp(argv[i], "--sdre-problem") == 0) {
            return print_sdre_problem();
        } else {
            return usage();
        }
    }
    if (path == NULL) {
        return usage();
    }
    size_t len = 0U;
    char *text = read_file(path, &len);
    if (text == NULL) {
        fprintf(stderr, "care: cannot read %s\n", path);
        return 2;
    }
    static problem_t pr;
    char err[256];
    const int parsed = parse_problem(text, len, &pr, err, sizeof(err));
    free(text);
    if (!parsed) {
        fprintf(stderr, "care: %s\n", err);
        return 2;
    }
    const size_t n = pr.a.rows;
    const size_t m = pr.b.cols;
    static double a[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX], b[GNC_RICCATI_N_MAX * GNC_RICCATI_M_MAX], q[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX],
        r[GNC_RICCATI_M_MAX * GNC_RICCATI_M_MAX], x0[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX], x[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX],
        k[GNC_RICCATI_M_MAX * GNC_RICCATI_N_MAX];
    compact(&pr.a, a);
    compact(&pr.b, b);
    compact(&pr.q, q);
    compact(&pr.r, r);
    compact(&pr.x0, x0);
    if (!gnc_arena_init(&arena, arena_buf, sizeof(arena_buf)) || (gnc_arena_install(&arena) != GNC_ARENA_INSTALL_OK)) {
        fprintf(stderr, "care: arena set-up failed\n");
        return 1;
    }
    gnc_riccati_config_t cfg = gnc_riccati_config_default(n, m);
    cfg.backend = backend;
    cfg.factor_reuse = (reuse != 0);
    // The pattern is the problem's own: structural zeros of A and B stay zero in --repeat.
    static uint8_t pat_a[GNC_RICCATI_N_MAX * GNC_RICCATI_N_MAX], pat_b[GNC_RICCATI_N_MAX * GNC_RICCATI_M_MAX];
    for (size_t i = 0U; i < n * n; i++) {
        pat_a[i] = (a[i] != 0.0) ? 1U : 0U;
    }
    for (size_t i = 0U; i < n * m; i++) {
        pat_b[i] = (b[i] != 0.0) ? 1U : 0U;
    }
    const gnc_riccati_init_result_t ir =
        gnc_riccati_init(&solver, &cfg, full_pattern ? NULL : pat_a, full_pattern ? NULL : pat_b);
    if (ir != GNC_RICCATI_INIT_OK) {
        fprintf(stderr, "care: solver init failed (%d)\n", (int)ir);
        return 1;
    }
    gnc_riccati_result_t res;
    const gnc_riccati_status_t st = gnc_riccati_solve(&solver, a, b, q, r, pr.x0.present ? x0 : NULL, x, k, &res);
    printf("{\"status\": \"%s\", ", gnc_riccati_status_name(st));
    if (st == GNC_RICCATI_CONVERGED) {
        print_matrix("X", x, n, n);
        printf(", ");
        print_matrix("K", k, m, n);
    } else {
        printf("\"X\": null, \"K\": null");
    }
    printf(", \"iterations\": %u", res.iterations);
    if (isfinite(res.residual)) {
        printf(", \"residual\": %.6e", res.residual);
    } else {
        printf(", \"residual\": null");
    }
    printf(", \"backend\": \"%s\", \"factor_reuse\": %s, \"refactors\": %u, \"full_factors\": %u, \"warm\": %s",
           (backend == GNC_RICCATI_BACKEND_KLU) ? "klu" : "dense", reuse ? "true" : "false", res.refactors,
           res.full_factors, res.warm ? "true" : "false");
    static const char *const start_names[4] = {"none", "warm", "sign", "bass"};
    printf(", \"start\": \"%s\", \"sign_steps\": %u, \"stagnated\": %s, \"marginal\": %s",
           start_names[(unsigned)res.start & 3U], res.sign_steps, res.stagnated ? "true" : "false",
           res.marginal ? "true" : "false");
    if (isfinite(res.cl_abscissa_bound)) {
        printf(", \"cl_abscissa_bound\": %.6e", res.cl_abscissa_bound);
    } else {
        printf(", \"cl_abscissa_bound\": null");
    }
    if ((repeat > 0) && (st == GNC_RICCATI_CONVERGED)) {
        if (!run_repeat(repeat, a, b, q, r, n, x)) {
            fprintf(stderr, "care: out of memory\n");
            return 1;
        }
    }
    const gnc_arena_stats_t as = gnc_arena_stats(&arena);
    printf(", \"arena_peak_bytes\": %zu, \"arena_requests\": %llu}\n", as.peak_bytes,
           (unsigned long long)as.requests);
    if (st == GNC_RICCATI_INVALID_INPUT) {
        fprintf(stderr, "care: the solver rejected the input (NaN, asymmetric Q/R, R not positive definite)\n");
        return 2;
    }
    return (st == GNC_RICCATI_CONVERGED) ? 0 : 1;
}
