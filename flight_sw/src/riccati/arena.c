// Fixed-buffer first-fit allocator with coalescing, and SuiteSparse hooks (see gnc/arena.h).
//
// Layout: the buffer is a sequence of blocks that exactly tile it. Each block
// starts with a header holding its total size (header included, a multiple of
// GNC_ARENA_ALIGN), the size of the block before it (0 for the first) and a used
// flag. Neighbours are found by address arithmetic, so free() coalesces in O(1)
// and allocation walks at most capacity / GNC_ARENA_ALIGN blocks.
#include "gnc/arena.h"

#include <string.h>

#include <SuiteSparse_config.h>

#include "gnc/gnc_assert.h"

typedef struct {
    size_t size;       // whole block [bytes], header included
    size_t prev_size;  // size of the previous block, 0 for the first
    size_t used;       // 1 when handed out
} block_t;

#define HDR (((sizeof(block_t) + GNC_ARENA_ALIGN - 1U) / GNC_ARENA_ALIGN) * GNC_ARENA_ALIGN)
#define MIN_BLOCK (HDR + GNC_ARENA_ALIGN)

static block_t *block_at(const arena_t *a, size_t off) { return (block_t *)(void *)(a->base + off); }

static size_t offset_of(const arena_t *a, const block_t *b)
{
    return (size_t)((const unsigned char *)b - a->base);
}

// Total block size for a payload request, or 0 on overflow.
static size_t block_size_for(size_t payload)
{
    const size_t p = (payload == 0U) ? 1U : payload;
    if (p > ((size_t)-1) - HDR - GNC_ARENA_ALIGN) {
        return 0U;
    }
    return HDR + (((p + GNC_ARENA_ALIGN - 1U) / GNC_ARENA_ALIGN) * GNC_ARENA_ALIGN);
}

static void set_next_prev(arena_t *a, const block_t *b)
{
    const size_t next = offset_of(a, b) + b->size;
    if (next < a->capacity) {
        block_at(a, next)->prev_size = b->size;
    }
}

// Cuts block b to `need` bytes when the rest can form a block; the rest becomes free.
static void split(arena_t *a, block_t *b, size_t need)
{
    if (b->size >= (need + MIN_BLOCK)) {
        block_t *rest = block_at(a, offset_of(a, b) + need);
        rest->size = b->size - need;
        rest->prev_size = need;
        rest->used = 0U;
        b->size = need;
        set_next_prev(a, rest);
        // The rest may touch a free block: merge so free space stays in one piece.
        const size_t after = offset_of(a, rest) + rest->size;
        if ((after < a->capacity) && (block_at(a, after)->used == 0U)) {
            rest->size += block_at(a, after)->size;
            set_next_prev(a, rest);
        }
    }
}

static void note_in_use(arena_t *a, size_t add, size_t sub)
{
    a->stats.in_use_bytes = a->stats.in_use_bytes + add - sub;
    if (a->stats.in_use_bytes > a->stats.peak_bytes) {
        a->stats.peak_bytes = a->stats.in_use_bytes;
    }
}

// The block of a payload pointer, or NULL when the pointer is not a live block of this arena.
static block_t *block_of(const arena_t *a, const void *ptr)
{
    const unsigned char *p = (const unsigned char *)ptr;
    if ((p < (a->base + HDR)) || (p >= (a->base + a->capacity))) {
        return NULL;
    }
    const size_t off = (size_t)(p - a->base) - HDR;
    if ((off % GNC_ARENA_ALIGN) != 0U) {
        return NULL;
    }
    block_t *b = block_at(a, off);
    const bool sane = (b->used == 1U) && (b->size >= MIN_BLOCK) && (b->size <= (a->capacity - off));
    return sane ? b : NULL;
}

bool gnc_arena_init(arena_t *arena, void *buffer, size_t size)
{
    if ((arena == NULL) || (buffer == NULL)) {
        return false;
    }
    const uintptr_t addr = (uintptr_t)buffer;
    const size_t skip = (size_t)((GNC_ARENA_ALIGN - (addr % GNC_ARENA_ALIGN)) % GNC_ARENA_ALIGN);
    if (size < (skip + MIN_BLOCK)) {
        return false;
    }
    (void)memset(arena, 0, sizeof(*arena));
    arena->base = (unsigned char *)buffer + skip;
    arena->capacity = ((size - skip) / GNC_ARENA_ALIGN) * GNC_ARENA_ALIGN;
    block_t *first = block_at(arena, 0U);
    first->size = arena->capacity;
    first->prev_size = 0U;
    first->used = 0U;
    arena->stats.capacity_bytes = arena->capacity;
    return true;
}

// First fit over the block list; bounded by the number of blocks that can exist.
static void *alloc_block(arena_t *a, size_t payload)
{
    const size_t need = block_size_for(payload);
    size_t off = 0U;
    const size_t max_steps = a->capacity / GNC_ARENA_ALIGN;
    for (size_t step = 0U; (need != 0U) && (step < max_steps) && (off < a->capacity); step++) {
        block_t *b = block_at(a, off);
        if ((b->used == 0U) && (b->size >= need)) {
            split(a, b, need);
            b->used = 1U;
            note_in_use(a, b->size, 0U);
            return (unsigned char *)b + HDR;
        }
        off += b->size;
    }
    a->stats.failures++;
    return NULL;
}

void *gnc_arena_alloc(arena_t *arena, size_t size)
{
    GNC_ASSERT((arena != NULL) && (arena->base != NULL));
    arena->stats.requests++;
    return alloc_block(arena, size);
}

void *gnc_arena_calloc(arena_t *arena, size_t count, size_t size)
{
    GNC_ASSERT((arena != NULL) && (arena->base != NULL));
    arena->stats.requests++;
    if ((size != 0U) && (count > (((size_t)-1) / size))) {
        arena->stats.failures++;
        return NULL;
    }
    void *p = alloc_block(arena, count * size);
    if (p != NULL) {
        (void)memset(p, 0, count * size);
    }
    return p;
}

static void free_block(arena_t *a, block_t *b)
{
    note_in_use(a, 0U, b->size);
    b->used = 0U;
    const size_t next = offset_of(a, b) + b->size;
    if ((next < a->capacity) && (block_at(a, next)->used == 0U)) {
        b->size += block_at(a, next)->size;
    }
    if (b->prev_size != 0U) {
        block_t *prev = block_at(a, offset_of(a, b) - b->prev_size);
        if (prev->used == 0U) {
            prev->size += b->size;
            b = prev;
        }
    }
    set_next_prev(a, b);
}

void gnc_arena_free(arena_t *arena, void *ptr)
{
    GNC_ASSERT((arena != NULL) && (arena->base != NULL));
    if (ptr == NULL) {
        return;
    }
    block_t *b = block_of(arena, ptr);
    if (b == NULL) {
        arena->stats.bad_frees++;
        return;
    }
    arena->stats.frees++;
    free_block(arena, b);
}

void *gnc_arena_realloc(arena_t *arena, void *ptr, size_t size)
{
    GNC_ASSERT((arena != NULL) && (arena->base != NULL));
    if (ptr == NULL) {
        return gnc_arena_alloc(arena, size);
    }
    arena->stats.requests++;
    block_t *b = block_of(arena, ptr);
    const size_t need = block_size_for(size);
    if ((b == NULL) || (need == 0U)) {
        arena->stats.bad_frees += (b == NULL) ? 1U : 0U;
        arena->stats.failures++;
        return NULL;
    }
    const size_t old = b->size;
    const size_t next = offset_of(arena, b) + b->size;
    if ((need > b->size) && (next < arena->capacity) && (block_at(arena, next)->used == 0U) &&
        ((b->size + block_at(arena, next)->size) >= need)) {
        b->size += block_at(arena, next)->size;  // absorb the free neighbour
        set_next_prev(arena, b);
    }
    if (need <= b->size) {
        split(arena, b, need);
        note_in_use(arena, b->size, old);
        return ptr;
    }
    void *moved = alloc_block(arena, size);
    if (moved != NULL) {
        (void)memcpy(moved, ptr, old - HDR);
        free_block(arena, b);
    }
    return moved;
}

gnc_arena_stats_t gnc_arena_stats(const arena_t *arena)
{
    GNC_ASSERT(arena != NULL);
    return arena->stats;
}

// ---- SuiteSparse hooks: the only process-global state of the flight core. ----

static arena_t *g_installed = NULL;

static void *ss_malloc(size_t size) { return gnc_arena_alloc(g_installed, size); }
static void *ss_calloc(size_t count, size_t size) { return gnc_arena_calloc(g_installed, count, size); }
static void *ss_realloc(void *ptr, size_t size) { return gnc_arena_realloc(g_installed, ptr, size); }
static void ss_free(void *ptr) { gnc_arena_free(g_installed, ptr); }

gnc_arena_install_result_t gnc_arena_install(arena_t *arena)
{
    if ((arena == NULL) || (arena->base == NULL)) {
        return GNC_ARENA_INSTALL_BAD_ARG;
    }
    if (g_installed == arena) {
        return GNC_ARENA_INSTALL_OK;
    }
    if (g_installed != NULL) {
        return GNC_ARENA_INSTALL_OTHER;
    }
    SuiteSparse_start();  // resets the hooks to the C library: set ours right after, once
    SuiteSparse_config.malloc_func = ss_malloc;
    SuiteSparse_config.calloc_func = ss_calloc;
    SuiteSparse_config.realloc_func = ss_realloc;
    SuiteSparse_config.free_func = ss_free;
    g_installed = arena;
    return GNC_ARENA_INSTALL_OK;
}

arena_t *gnc_arena_installed(void) { return g_installed; }
