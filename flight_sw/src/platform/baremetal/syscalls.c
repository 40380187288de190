// What newlib needs from a -nostartfiles image beyond librdimon's semihosting
// system calls: the _init/_fini hooks of __libc_init_array/__libc_fini_array
// (crt0 would supply them), and a heap bounded by the reserved stack.
#include <errno.h>
#include <stddef.h>
#include <stdint.h>

#include "platform/baremetal/baremetal.h"

void _init(void);
void _fini(void);
void *_sbrk(ptrdiff_t increment);

extern char end;            // mps2_an500.ld: first byte after .bss
extern char __stack_limit;  // mps2_an500.ld: lowest byte of the reserved stack

static char *heap_top = &end;

void _init(void) {}

void _fini(void) {}

// Replaces librdimon's weak _sbrk, whose only bound is the current stack
// pointer: here the heap may not grow into the reserved stack.
void *_sbrk(ptrdiff_t increment)
{
    char *const previous = heap_top;
    if ((increment > 0) && ((size_t)increment > (size_t)(&__stack_limit - heap_top))) {
        errno = ENOMEM;
        return (void *)-1;
    }
    heap_top += increment;
    return previous;
}

uint32_t baremetal_heap_bytes(void) { return (uint32_t)(heap_top - &end); }
