// Suite `platform`: the properties of each target (x86-64, aarch64, riscv64,
// Cortex-M7) that the flight code and its cross-target bit-identity rely on,
// and a KLU factor/refactor/solve through a fixed arena, so the whole chain
// (KLU built for the target, link, run, exit status) is proven on every target.
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "check_digest.h"
#include "klu.h"

void suite_platform(void);

// ---------------------------------------------------------------------------
// IEEE-754 double behaviour

// volatile: the arithmetic must happen at run time on the target, not in the
// compiler's constant folder.
static volatile double vol_one_plus = 1.0 + 0x1p-30;
static volatile double vol_one_minus = 1.0 - 0x1p-30;
static volatile double vol_minus_one = -1.0;

static void test_double_is_ieee_binary64(void)
{
    CHECK(FLT_RADIX == 2);
    CHECK(DBL_MANT_DIG == 53);
    CHECK(DBL_MAX_EXP == 1024);
    CHECK(DBL_EPSILON == 0x1p-52);
    CHECK(sizeof(double) == 8U);
    CHECK(sizeof(float) == 4U);
    // 0: every operation rounds to its own type (no x87-style excess precision).
    CHECK(FLT_EVAL_METHOD == 0);
    double one = 1.0;
    uint64_t bits = 0U;
    memcpy(&bits, &one, sizeof bits);
    CHECK(bits == 0x3FF0000000000000ULL);
    double minus_zero = -0.0;
    memcpy(&bits, &minus_zero, sizeof bits);
    CHECK(bits == 0x8000000000000000ULL);
}

static void test_no_fused_multiply_add(void)
{
    // (1 + 2^-30)(1 - 2^-30) = 1 - 2^-60 rounds to 1, so a*b + c with two
    // roundings is exactly 0; a fused multiply-add would give -2^-60. aarch64,
    // riscv64 and Cortex-M7 all have FMA: -ffp-contract=off must keep it out.
    const double a = vol_one_plus;
    const double b = vol_one_minus;
    const double c = vol_minus_one;
    const double product = a * b;
    CHECK(product == 1.0);
    const double sum = a * b + c;
    CHECK(sum == 0.0);
    CHECK(sum != -0x1p-60);
}

static volatile double vol_dbl_min = DBL_MIN;
static volatile double vol_eps_half = 0x1p-53;
static volatile double vol_big = DBL_MAX;

static void test_rounding_and_special_values(void)
{
    // Round to nearest, ties to even.
    CHECK(1.0 + vol_eps_half == 1.0);
    CHECK(1.0 + 3.0 * vol_eps_half == 1.0 + 0x1p-51);
    // Subnormals are kept: no flush-to-zero (Cortex-M7 FPSCR.FZ must be off).
    const double sub = vol_dbl_min / 4.0;
    CHECK(sub > 0.0);
    CHECK(sub * 4.0 == DBL_MIN);
    // Overflow to infinity, NaN compares unequal to itself.
    const double inf = vol_big * 2.0;
    CHECK(isinf(inf));
    const double nan_value = inf - inf;
    CHECK(isnan(nan_value));
    CHECK(!(nan_value == nan_value));
    // sqrt is correctly rounded by IEEE-754: bit-exact on every target.
    const double root2 = sqrt(2.0 * vol_one_plus / vol_one_plus);
    uint64_t bits = 0U;
    memcpy(&bits, &root2, sizeof bits);
    CHECK(bits == 0x3FF6A09E667F3BCDULL);
}

// ---------------------------------------------------------------------------
// Integer model and layout assumed by the codec and the tables

static volatile int32_t vol_minus_eight = -8;
static volatile uint32_t vol_all_ones = 0xFFFFFFFFU;

static void test_integer_model(void)
{
    CHECK(CHAR_BIT == 8);
    CHECK(sizeof(int) == 4U);
    CHECK(sizeof(int32_t) == 4U);
    CHECK(sizeof(uint64_t) == 8U);
    CHECK(sizeof(size_t) == sizeof(void *));
    // Two's complement, arithmetic right shift, modulo conversion to signed
    // (implementation-defined in C99; GCC defines them this way on all targets).
    CHECK((vol_minus_eight >> 1) == -4);
    CHECK((int32_t)vol_all_ones == -1);
    CHECK((uint8_t)(vol_all_ones >> 4U) == 0xFFU);
}

struct layout_probe {
    uint8_t byte;
    double value;
};

static void test_byte_order_and_alignment(void)
{
    // All four targets are little-endian: any memcpy of a multi-byte value into a
    // CAN payload gives the same bytes everywhere (the codec should still shift).
    const uint32_t word = 0x01020304U;
    uint8_t bytes[4];
    memcpy(bytes, &word, sizeof bytes);
    CHECK(bytes[0] == 0x04U);
    CHECK(bytes[3] == 0x01U);
    // double is 8-aligned everywhere (AAPCS, LP64): structs of doubles have the
    // same layout on every target.
    CHECK(offsetof(struct layout_probe, value) == 8U);
    CHECK(sizeof(struct layout_probe) == 16U);
}

// ---------------------------------------------------------------------------
// libm: the results that may differ between glibc and newlib

#define LIBM_SAMPLES 64U

static void test_libm_digests(void)
{
    // Reported, not asserted bit-exact: glibc and newlib differ in their last
    // bits for some arguments. The assertions are error bounds.
    double s[LIBM_SAMPLES];
    double c[LIBM_SAMPLES];
    double e[LIBM_SAMPLES];
    double l[LIBM_SAMPLES];
    double a[LIBM_SAMPLES];
    for (unsigned i = 0U; i < LIBM_SAMPLES; i++) {
        const double x = -3.0 + 0.1 * (double)i * vol_one_plus / vol_one_plus;
        s[i] = sin(x);
        c[i] = cos(x);
        e[i] = exp(x);
        l[i] = log(1.0 + fabs(x));
        a[i] = atan2(x, 1.5);
        CHECK_NEAR(s[i] * s[i] + c[i] * c[i], 1.0, 4.0 * DBL_EPSILON);
        CHECK_NEAR(log(e[i]), x, 4.0 * DBL_EPSILON * fmax(1.0, fabs(x)));
        CHECK_NEAR(tan(a[i]) * 1.5, x, 16.0 * DBL_EPSILON * fmax(1.0, fabs(x)));
    }
    CHECK_DIGEST("libm.sin", s, LIBM_SAMPLES);
    CHECK_DIGEST("libm.cos", c, LIBM_SAMPLES);
    CHECK_DIGEST("libm.exp", e, LIBM_SAMPLES);
    CHECK_DIGEST("libm.log", l, LIBM_SAMPLES);
    CHECK_DIGEST("libm.atan2", a, LIBM_SAMPLES);
}

// ---------------------------------------------------------------------------
// KLU through a fixed arena

// A bump arena: every SuiteSparse allocation is served from this static block,
// nothing is reused. Enough to prove that the target's KLU runs without a heap
// and to count allocations; the flight arena lives in the core.
#define ARENA_BYTES 32768U
#define GNC_ARENA_ALIGN 16U

typedef union {
    double d;
    uint64_t u;
    void *p;
    uint8_t bytes[GNC_ARENA_ALIGN];
} arena_cell;

static arena_cell arena_cells[ARENA_BYTES / GNC_ARENA_ALIGN];

static struct {
    size_t used;        // bytes handed out, headers included
    unsigned allocs;    // successful malloc/calloc/realloc
    unsigned frees;     // free of a non-NULL pointer
    unsigned failures;  // requests the arena could not serve
} arena;

static void *arena_malloc(size_t size)
{
    // A header cell in front of each block remembers its size for realloc.
    const size_t cells = 1U + (size + GNC_ARENA_ALIGN - 1U) / GNC_ARENA_ALIGN;
    const size_t first = arena.used / GNC_ARENA_ALIGN;
    if ((size == 0U) || (cells > (ARENA_BYTES / GNC_ARENA_ALIGN) - first)) {
        arena.failures++;
        return NULL;
    }
    arena_cells[first].u = (uint64_t)size;
    arena.used += cells * GNC_ARENA_ALIGN;
    arena.allocs++;
    return &arena_cells[first + 1U];
}

static void *gnc_arena_calloc(size_t count, size_t size)
{
    if ((size != 0U) && (count > SIZE_MAX / size)) {
        arena.failures++;
        return NULL;
    }
    void *p = arena_malloc(count * size);
    if (p != NULL) {
        memset(p, 0, count * size);
    }
    return p;
}

static void gnc_arena_free(void *p)
{
    if (p != NULL) {
        arena.frees++;
    }
}

static void *gnc_arena_realloc(void *p, size_t size)
{
    if (p == NULL) {
        return arena_malloc(size);
    }
    const arena_cell *header = (const arena_cell *)p - 1;
    const size_t old_size = (size_t)header->u;
    void *q = arena_malloc(size);
    if (q != NULL) {
        memcpy(q, p, (old_size < size) ? old_size : size);
        gnc_arena_free(p);
    }
    return q;
}

// The test matrix: block upper triangular after permutation (blocks {0,1,2},
// {3,4}, {5}, so BTF has work), a structurally zero diagonal entry in the first
// block (so KLU must pivot), and a known solution.
#define KLU_N 6
static const double klu_dense[KLU_N][KLU_N] = {
    {0.0, 2.0, 1.0, 0.0, 3.0, 0.0},
    {4.0, 0.0, -1.0, 1.0, 0.0, 0.0},
    {1.0, 3.0, 0.0, 0.0, 0.0, 2.0},
    {0.0, 0.0, 0.0, 5.0, -2.0, 1.0},
    {0.0, 0.0, 0.0, 1.0, 4.0, 0.0},
    {0.0, 0.0, 0.0, 0.0, 0.0, -3.0},
};
static const double klu_x_true[KLU_N] = {1.0, -2.0, 3.0, 0.5, -0.25, 2.0};

typedef struct {
    int ap[KLU_N + 1];
    int ai[KLU_N * KLU_N];
    double ax[KLU_N * KLU_N];
} csc_matrix;

/// Compressed-column form of `scale * klu_dense` (same pattern for any scale).
static void csc_from_dense(csc_matrix *m, double scale)
{
    int nz = 0;
    for (int j = 0; j < KLU_N; j++) {
        m->ap[j] = nz;
        for (int i = 0; i < KLU_N; i++) {
            if (klu_dense[i][j] != 0.0) {
                m->ai[nz] = i;
                m->ax[nz] = scale * klu_dense[i][j];
                nz++;
            }
        }
    }
    m->ap[KLU_N] = nz;
}

static void csc_multiply(const csc_matrix *m, const double *x, double *y)
{
    for (int i = 0; i < KLU_N; i++) {
        y[i] = 0.0;
    }
    for (int j = 0; j < KLU_N; j++) {
        for (int k = m->ap[j]; k < m->ap[j + 1]; k++) {
            y[m->ai[k]] += m->ax[k] * x[j];
        }
    }
}

static void check_solution(const double *x)
{
    for (int i = 0; i < KLU_N; i++) {
        CHECK_NEAR(x[i], klu_x_true[i], 1e-14);
    }
}

static void klu_factor_refactor_solve(void)
{
    csc_matrix m;
    csc_from_dense(&m, 1.0);
    double x[KLU_N];
    csc_multiply(&m, klu_x_true, x);  // x holds b; klu_solve overwrites it

    klu_common common;
    CHECK(klu_defaults(&common) == 1);
    klu_symbolic *symbolic = klu_analyze(KLU_N, m.ap, m.ai, &common);
    CHECK(symbolic != NULL);
    if (symbolic == NULL) {
        return;
    }
    CHECK(symbolic->nblocks == 3);
    klu_numeric *numeric = klu_factor(m.ap, m.ai, m.ax, symbolic, &common);
    CHECK((numeric != NULL) && (common.status == KLU_OK));
    if (numeric != NULL) {
        CHECK(klu_solve(symbolic, numeric, KLU_N, 1, x, &common) == 1);
        check_solution(x);
        CHECK_DIGEST("platform.klu_solve", x, KLU_N);

        // Refactor with new values on the same pattern: no allocation.
        const unsigned allocs_after_factor = arena.allocs;
        csc_from_dense(&m, 1.5);
        m.ax[m.ap[3]] = 6.5;  // column 3 starts with row 1: A[1][3]
        csc_multiply(&m, klu_x_true, x);
        CHECK(klu_refactor(m.ap, m.ai, m.ax, symbolic, numeric, &common) == 1);
        CHECK(common.status == KLU_OK);
        CHECK(klu_rgrowth(m.ap, m.ai, m.ax, symbolic, numeric, &common) == 1);
        CHECK(common.rgrowth > 1e-3);
        CHECK(klu_solve(symbolic, numeric, KLU_N, 1, x, &common) == 1);
        check_solution(x);
        CHECK_DIGEST("platform.klu_refactor", x, KLU_N);
        CHECK(arena.allocs == allocs_after_factor);
        CHECK(klu_free_numeric(&numeric, &common) == 1);
    }
    CHECK(klu_free_symbolic(&symbolic, &common) == 1);
    CHECK(common.memusage == 0U);
}

static void test_klu_in_fixed_arena(void)
{
    // Install the arena for this test only and restore the previous hooks, so
    // later suites see SuiteSparse as they left it.
    const struct SuiteSparse_config_struct saved = SuiteSparse_config;
    memset(&arena, 0, sizeof arena);
    SuiteSparse_config.malloc_func = arena_malloc;
    SuiteSparse_config.calloc_func = gnc_arena_calloc;
    SuiteSparse_config.realloc_func = gnc_arena_realloc;
    SuiteSparse_config.free_func = gnc_arena_free;

    klu_factor_refactor_solve();

    SuiteSparse_config = saved;
    CHECK(arena.allocs > 0U);
    CHECK(arena.frees == arena.allocs);  // everything KLU took it gave back
    CHECK(arena.failures == 0U);
    printf("platform: KLU %d.%d.%d, %u arena allocations, %lu arena bytes\n", KLU_MAIN_VERSION,
           KLU_SUB_VERSION, KLU_SUBSUB_VERSION, arena.allocs, (unsigned long)arena.used);
}

// ---------------------------------------------------------------------------

static void print_platform(void)
{
    // For the log: what differs between targets but must not matter.
    printf("platform: sizeof(void*)=%u sizeof(long)=%u sizeof(long double)=%u FLT_EVAL_METHOD=%d\n",
           (unsigned)sizeof(void *), (unsigned)sizeof(long), (unsigned)sizeof(long double),
           (int)FLT_EVAL_METHOD);
}

void suite_platform(void)
{
    print_platform();
    RUN_TEST(test_double_is_ieee_binary64);
    RUN_TEST(test_no_fused_multiply_add);
    RUN_TEST(test_rounding_and_special_values);
    RUN_TEST(test_integer_model);
    RUN_TEST(test_byte_order_and_alignment);
    RUN_TEST(test_libm_digests);
    RUN_TEST(test_klu_in_fixed_arena);
}
