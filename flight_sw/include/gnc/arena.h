/// @file arena.h
/// Fixed-buffer memory arena, and the hook that gives it to SuiteSparse.
///
/// The flight core allocates nothing from the C heap. SuiteSparse (KLU, AMD,
/// BTF, COLAMD) does need malloc/calloc/realloc/free, so it is given an arena:
/// a first-fit allocator with block coalescing over one caller-owned buffer.
/// Every request is counted, so a test can show that the GNC loop makes none
/// after initialisation (klu_refactor and klu_solve never allocate; klu_analyze
/// and klu_factor do, and run only at init or as a counted fallback).
///
/// Process-global state, by SuiteSparse's design: SuiteSparse 5.x keeps its
/// allocator as four function pointers in the global `SuiteSparse_config`, with
/// no context argument. gnc_arena_install() therefore records ONE arena in a single
/// static pointer and points the hooks at it, right after SuiteSparse_start().
/// It is idempotent (installing the same arena again does nothing) and refuses a
/// different arena later: the hooks are never changed once set, since blocks
/// already handed out must be freed by the allocator that made them.
/// Not thread-safe: use SuiteSparse from one thread (the GNC thread).
///
/// Costs: every operation walks the block list, bounded by
/// capacity / GNC_ARENA_ALIGN steps; SuiteSparse keeps a few dozen blocks.
#ifndef GNC_ARENA_H
#define GNC_ARENA_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/// Alignment of every block handed out [bytes]; enough for double and pointers.
#define GNC_ARENA_ALIGN 16U

/// Counters; every field only grows except `in_use_bytes`.
typedef struct {
    uint64_t requests;     ///< malloc + calloc + realloc calls (each is an allocation event)
    uint64_t frees;        ///< free calls with a non-NULL pointer
    uint64_t failures;     ///< requests that could not be served (out of memory, overflow)
    uint64_t bad_frees;    ///< free/realloc of a pointer the arena did not hand out (ignored)
    size_t in_use_bytes;   ///< bytes in live blocks, headers included
    size_t peak_bytes;     ///< largest in_use_bytes seen
    size_t capacity_bytes; ///< usable size of the buffer after alignment
} gnc_arena_stats_t;

/// One arena over one caller-owned buffer. Treat the fields as private.
typedef struct {
    unsigned char *base;
    size_t capacity;
    gnc_arena_stats_t stats;
} arena_t;

/// Sets up an arena over `buffer` (`size` bytes; aligned internally).
/// Returns false when a pointer is NULL or the buffer is too small to hold a block.
bool gnc_arena_init(arena_t *arena, void *buffer, size_t size);

/// malloc: `size` bytes aligned to GNC_ARENA_ALIGN, or NULL when out of memory.
void *gnc_arena_alloc(arena_t *arena, size_t size);

/// calloc: zeroed `count * size` bytes, or NULL (also on multiplication overflow).
void *gnc_arena_calloc(arena_t *arena, size_t count, size_t size);

/// realloc: grows in place when the next block is free, shrinks in place;
/// otherwise moves. NULL `ptr` behaves as gnc_arena_alloc. Returns NULL (and keeps
/// the old block) when it cannot grow.
void *gnc_arena_realloc(arena_t *arena, void *ptr, size_t size);

/// free: NULL is ignored; a pointer not from this arena is counted in bad_frees.
void gnc_arena_free(arena_t *arena, void *ptr);

/// A copy of the counters.
gnc_arena_stats_t gnc_arena_stats(const arena_t *arena);

/// Result of gnc_arena_install().
typedef enum {
    GNC_ARENA_INSTALL_OK = 0,          ///< installed now, or this arena was already installed
    GNC_ARENA_INSTALL_BAD_ARG = -1,    ///< NULL or uninitialised arena
    GNC_ARENA_INSTALL_OTHER = -2       ///< a different arena is installed; hooks left unchanged
} gnc_arena_install_result_t;

/// Calls SuiteSparse_start() once and points SuiteSparse's allocator hooks at
/// `arena`. Call before any other SuiteSparse call; idempotent for the same arena.
gnc_arena_install_result_t gnc_arena_install(arena_t *arena);

/// The installed arena, or NULL before gnc_arena_install().
arena_t *gnc_arena_installed(void);

#endif
