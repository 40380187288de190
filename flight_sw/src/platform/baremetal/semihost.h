/// @file semihost.h
/// ARM semihosting for the bare-metal test image (Cortex-M7 under
/// qemu-system-arm -semihosting-config enable=on,target=native).
///
/// Semihosting traps to the debugger (here QEMU) with `bkpt 0xAB`; QEMU
/// performs the request on the host. newlib's librdimon (--specs=rdimon.specs)
/// already routes stdio through it; this header adds what the runner needs on
/// top: an exit that carries the status code to the host, and an output path
/// that needs no C library (for fault handlers).
#ifndef GNC_SEMIHOST_H
#define GNC_SEMIHOST_H

#include <stdint.h>

/// Writes a NUL-terminated string to the host's stdout (SYS_WRITE0). Safe in
/// a fault handler: no C library, no buffering.
void semihost_write0(const char *text);

/// Writes `label` followed by `value` as 8 hex digits and a newline.
void semihost_write_hex(const char *label, uint32_t value);

/// Ends the QEMU process with exit status `code` (0..255): SYS_EXIT_EXTENDED
/// with ADP_Stopped_ApplicationExit, falling back to SYS_EXIT (which can only
/// tell 0 from "error", exit status 1) if the host lacks the extension.
/// Never returns.
void semihost_exit(uint32_t code) __attribute__((noreturn));

#endif
