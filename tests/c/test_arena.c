// Unit tests: fixed-buffer arena and its SuiteSparse hooks (gnc/arena.h).
//
// test_shared_arena() is the one arena every suite of this runner gives to
// SuiteSparse (the hooks are process-global and set once); other suites declare
// it themselves.
#include <stdint.h>
#include <string.h>

#include <klu.h>

#include "check.h"
#include "gnc/arena.h"

void suite_arena(void);
arena_t *test_shared_arena(void);

// Sized for every KLU user in the runner (peak measured: see docs/riccati.md).
#define SHARED_ARENA_BYTES (1536U * 1024U)
static unsigned char shared_buf[SHARED_ARENA_BYTES];
static arena_t shared_arena;

arena_t *test_shared_arena(void)
{
    if (gnc_arena_installed() == NULL) {
        (void)gnc_arena_init(&shared_arena, shared_buf, sizeof(shared_buf));
        (void)gnc_arena_install(&shared_arena);
    }
    return gnc_arena_installed();
}

static unsigned char local_buf[4096];

static void test_alloc_free_coalesce(void)
{
    arena_t a;
    CHECK(gnc_arena_init(&a, local_buf, sizeof(local_buf)));
    const size_t cap = gnc_arena_stats(&a).capacity_bytes;
    CHECK(cap >= 4000U);
    void *p1 = gnc_arena_alloc(&a, 100U);
    void *p2 = gnc_arena_alloc(&a, 200U);
    void *p3 = gnc_arena_alloc(&a, 300U);
    CHECK((p1 != NULL) && (p2 != NULL) && (p3 != NULL));
    CHECK(((uintptr_t)p1 % GNC_ARENA_ALIGN) == 0U);
    CHECK(((uintptr_t)p2 % GNC_ARENA_ALIGN) == 0U);
    // Blocks do not overlap: writing one leaves the others intact.
    (void)memset(p1, 0x11, 100U);
    (void)memset(p2, 0x22, 200U);
    (void)memset(p3, 0x33, 300U);
    CHECK(((unsigned char *)p1)[99] == 0x11U);
    CHECK(((unsigned char *)p2)[0] == 0x22U);
    gnc_arena_free(&a, p2);
    gnc_arena_free(&a, p1);
    gnc_arena_free(&a, p3);
    gnc_arena_stats_t st = gnc_arena_stats(&a);
    CHECK(st.in_use_bytes == 0U);
    CHECK(st.requests == 3U);
    CHECK(st.frees == 3U);
    // Everything coalesced back: one allocation of nearly the whole arena fits.
    void *big = gnc_arena_alloc(&a, cap - 64U);
    CHECK(big != NULL);
    gnc_arena_free(&a, big);
}

static void test_exhaustion_and_bad_free(void)
{
    arena_t a;
    CHECK(gnc_arena_init(&a, local_buf, sizeof(local_buf)));
    CHECK(gnc_arena_alloc(&a, 1000000U) == NULL);
    CHECK(gnc_arena_calloc(&a, SIZE_MAX / 2U, 4U) == NULL);  // overflow
    int outside = 0;
    gnc_arena_free(&a, &outside);
    const gnc_arena_stats_t st = gnc_arena_stats(&a);
    CHECK(st.failures == 2U);
    CHECK(st.bad_frees == 1U);
    CHECK(st.in_use_bytes == 0U);
}

static void test_realloc_keeps_data(void)
{
    arena_t a;
    CHECK(gnc_arena_init(&a, local_buf, sizeof(local_buf)));
    unsigned char *p = gnc_arena_alloc(&a, 64U);
    CHECK(p != NULL);
    for (unsigned i = 0U; i < 64U; i++) {
        p[i] = (unsigned char)i;
    }
    unsigned char *blocker = gnc_arena_alloc(&a, 32U);  // forces the next grow to move
    unsigned char *q = gnc_arena_realloc(&a, p, 512U);
    CHECK(q != NULL);
    bool same = (q != NULL);
    for (unsigned i = 0U; (q != NULL) && (i < 64U); i++) {
        same = same && (q[i] == (unsigned char)i);
    }
    CHECK(same);
    unsigned char *r = gnc_arena_realloc(&a, q, 16U);  // shrink in place
    CHECK(r == q);
    CHECK(gnc_arena_realloc(&a, r, 100000U) == NULL);  // cannot grow: old block kept
    CHECK(r[5] == 5U);
    gnc_arena_free(&a, r);
    gnc_arena_free(&a, blocker);
    unsigned char *z = gnc_arena_calloc(&a, 10U, 10U);
    bool zero = (z != NULL);
    for (unsigned i = 0U; (z != NULL) && (i < 100U); i++) {
        zero = zero && (z[i] == 0U);
    }
    CHECK(zero);
    gnc_arena_free(&a, z);
    CHECK(gnc_arena_stats(&a).in_use_bytes == 0U);
}

static void test_install_is_idempotent_and_klu_uses_it(void)
{
    arena_t *shared = test_shared_arena();
    CHECK(shared != NULL);
    CHECK(gnc_arena_install(shared) == GNC_ARENA_INSTALL_OK);
    arena_t other;
    CHECK(gnc_arena_init(&other, local_buf, sizeof(local_buf)));
    CHECK(gnc_arena_install(&other) == GNC_ARENA_INSTALL_OTHER);
    CHECK(gnc_arena_install(NULL) == GNC_ARENA_INSTALL_BAD_ARG);
    CHECK(gnc_arena_installed() == shared);
    // A KLU analyse + factor of a 3x3 matrix draws from the arena and returns all of it.
    int ap[4] = {0, 2, 4, 6};
    int ai[6] = {0, 1, 0, 1, 1, 2};
    double ax[6] = {4.0, 1.0, 1.0, 3.0, 1.0, 2.0};
    klu_common common;
    (void)klu_defaults(&common);
    const gnc_arena_stats_t before = gnc_arena_stats(shared);
    klu_symbolic *sym = klu_analyze(3, ap, ai, &common);
    klu_numeric *num = klu_factor(ap, ai, ax, sym, &common);
    CHECK((sym != NULL) && (num != NULL));
    const gnc_arena_stats_t during = gnc_arena_stats(shared);
    CHECK(during.requests > before.requests);
    CHECK(during.in_use_bytes > before.in_use_bytes);
    // Refactor and solve make no request at all.
    double b[3] = {1.0, 2.0, 3.0};
    CHECK(klu_refactor(ap, ai, ax, sym, num, &common) == 1);
    CHECK(klu_solve(sym, num, 3, 1, b, &common) == 1);
    CHECK(gnc_arena_stats(shared).requests == during.requests);
    (void)klu_free_numeric(&num, &common);
    (void)klu_free_symbolic(&sym, &common);
    CHECK(gnc_arena_stats(shared).in_use_bytes == before.in_use_bytes);
}

void suite_arena(void)
{
    RUN_TEST(test_alloc_free_coalesce);
    RUN_TEST(test_exhaustion_and_bad_free);
    RUN_TEST(test_realloc_keeps_data);
    RUN_TEST(test_install_is_idempotent_and_klu_uses_it);
}
