// ARM semihosting calls (see semihost.h). The operation numbers and the
// ADP_Stopped_* reason codes are from the Arm "Semihosting for AArch32 and
// AArch64" specification, version 2.0.
#include "platform/baremetal/semihost.h"

#include <stddef.h>

enum {
    SYS_WRITE0 = 0x04,
    SYS_EXIT = 0x18,
    SYS_EXIT_EXTENDED = 0x20,
    ADP_STOPPED_APPLICATION_EXIT = 0x20026,
    ADP_STOPPED_RUN_TIME_ERROR = 0x20023,
};

/// One semihosting request: operation in r0, argument in r1, result in r0.
static uint32_t semihost_call(uint32_t operation, const void *argument)
{
    register uint32_t r0 __asm__("r0") = operation;
    register const void *r1 __asm__("r1") = argument;
    __asm__ __volatile__("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void semihost_write0(const char *text)
{
    if (text != NULL) {
        (void)semihost_call(SYS_WRITE0, text);
    }
}

void semihost_write_hex(const char *label, uint32_t value)
{
    static const char digits[] = "0123456789abcdef";
    char text[12];
    for (unsigned i = 0U; i < 8U; i++) {
        text[i] = digits[(value >> (28U - 4U * i)) & 0xFU];
    }
    text[8] = '\n';
    text[9] = '\0';
    semihost_write0(label);
    semihost_write0(text);
}

void semihost_exit(uint32_t code)
{
    // The parameter block of SYS_EXIT_EXTENDED: reason, then the exit status.
    const uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, code};
    (void)semihost_call(SYS_EXIT_EXTENDED, block);
    // Only reached if the extension is missing: SYS_EXIT takes the reason
    // itself, and any reason but ApplicationExit makes QEMU exit with 1.
    const uintptr_t reason = (code == 0U) ? ADP_STOPPED_APPLICATION_EXIT : ADP_STOPPED_RUN_TIME_ERROR;
    (void)semihost_call(SYS_EXIT, (const void *)reason);
    for (;;) {
        // No host to return to: stop here.
    }
}
