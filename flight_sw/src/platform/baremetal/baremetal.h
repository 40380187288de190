/// @file baremetal.h
/// Entry points of the bare-metal test image (Cortex-M7, QEMU mps2-an500).
/// Layout: startup.c (vectors, reset, faults), syscalls.c (what newlib needs
/// beyond librdimon), semihost.c (exit status and fault output), and the
/// linker script mps2_an500.ld. docs/targets.md describes the target.
#ifndef GNC_BAREMETAL_H
#define GNC_BAREMETAL_H

#include <stdint.h>

/// The reset vector: FPU on, memory initialised, main() run, QEMU exited.
void reset_handler(void);

/// Every fault vector: prints the fault status and exits QEMU with status 3.
void fault_handler(void);

/// Bytes newlib has taken from the heap so far (stdio buffers; the flight
/// code itself allocates nothing after initialisation).
uint32_t baremetal_heap_bytes(void);

#endif
