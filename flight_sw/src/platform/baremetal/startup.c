// Cortex-M7 start-up for the bare-metal test image on QEMU's mps2-an500.
//
// The vector table (section .vectors, placed at 0x0 by mps2_an500.ld) gives the
// initial stack pointer and reset_handler. reset_handler enables the
// double-precision FPU, initialises .data and .bss, paints the stack (to
// measure its high-water mark), turns on the configurable fault handlers and
// divide-by-zero trapping, opens newlib's semihosting stdio, runs main() and
// exits QEMU with main's return value. Any fault prints its status registers
// and exits with status 3, so a crash fails `make` instead of hanging it.
#include <stdint.h>
#include <stdio.h>

#include "platform/baremetal/baremetal.h"
#include "platform/baremetal/semihost.h"

int main(void);
void initialise_monitor_handles(void);  // newlib librdimon: stdio over semihosting
void fault_report(const uint32_t *frame, uint32_t exc_return);

// Symbols of mps2_an500.ld, as arrays of unknown size: each marks where a region starts or ends.
extern uint32_t __data_load[];
extern uint32_t __data_start[];
extern uint32_t __data_end[];
extern uint32_t __bss_start__[];
extern uint32_t __bss_end__[];
extern uint32_t __stack_limit[];
extern uint32_t __stack_top[];

// System control block registers (ARMv7-M Architecture Reference Manual, B3.2).
#define REG32(addr) (*(volatile uint32_t *)(addr))
#define SCB_CPACR REG32(0xE000ED88UL)
#define SCB_CCR REG32(0xE000ED14UL)
#define SCB_SHCSR REG32(0xE000ED24UL)
#define SCB_CFSR REG32(0xE000ED28UL)
#define SCB_HFSR REG32(0xE000ED2CUL)
#define SCB_MMFAR REG32(0xE000ED34UL)
#define SCB_BFAR REG32(0xE000ED38UL)
#define CPACR_CP10_CP11_FULL (0xFUL << 20U)
#define CCR_DIV_0_TRP (1UL << 4U)
#define SHCSR_FAULTS_ENABLE ((1UL << 16U) | (1UL << 17U) | (1UL << 18U))  // MemManage, BusFault, UsageFault

#define STACK_PAINT 0xA5A5A5A5UL
#define EXIT_FAULT 3U

typedef void (*vector_handler)(void);
typedef union {
    vector_handler handler;
    uint32_t *stack;
} vector_entry;

// The 16 system vectors; no device interrupt is ever enabled by the tests.
__attribute__((section(".vectors"), used)) static const vector_entry vector_table[16] = {
    {.stack = __stack_top},
    {.handler = reset_handler},
    {.handler = fault_handler},  // NMI
    {.handler = fault_handler},  // HardFault
    {.handler = fault_handler},  // MemManage
    {.handler = fault_handler},  // BusFault
    {.handler = fault_handler},  // UsageFault
    {.handler = NULL},
    {.handler = NULL},
    {.handler = NULL},
    {.handler = NULL},
    {.handler = fault_handler},  // SVCall
    {.handler = fault_handler},  // DebugMonitor
    {.handler = NULL},
    {.handler = fault_handler},  // PendSV
    {.handler = fault_handler},  // SysTick
};

// Words from linker symbol `from` up to `to`. The symbols are distinct objects to C, so their
// addresses are compared as integers, never as pointers (comparing pointers to different objects
// is undefined behaviour).
static size_t words_between(const uint32_t *from, const uint32_t *to)
{
    const uintptr_t a = (uintptr_t)from;
    const uintptr_t b = (uintptr_t)to;
    return (b > a) ? (size_t)((b - a) / sizeof(uint32_t)) : 0U;
}

/// Fills the unused part of the stack (below the current frame, less 16 words) with a pattern.
static void stack_paint(void)
{
    uint32_t *sp = NULL;
    __asm__ __volatile__("mov %0, sp" : "=r"(sp));
    const size_t n = words_between(__stack_limit, sp);
    for (size_t i = 0U; (i + 16U) < n; i++) {
        __stack_limit[i] = STACK_PAINT;
    }
}

/// Bytes of stack ever used: from the top down to the lowest overwritten word.
static uint32_t stack_high_water(void)
{
    const size_t n = words_between(__stack_limit, __stack_top);
    size_t i = 0U;
    while ((i < n) && (__stack_limit[i] == STACK_PAINT)) {
        i++;
    }
    return (uint32_t)((n - i) * sizeof(uint32_t));
}

static void memory_init(void)
{
    const size_t n_data = words_between(__data_start, __data_end);
    for (size_t i = 0U; i < n_data; i++) {
        __data_start[i] = __data_load[i];
    }
    const size_t n_bss = words_between(__bss_start__, __bss_end__);
    for (size_t i = 0U; i < n_bss; i++) {
        __bss_start__[i] = 0U;
    }
}

/// Runs main and reports the memory figures the size report quotes.
__attribute__((noinline, noreturn)) static void run_main(void)
{
    memory_init();
    stack_paint();
    SCB_SHCSR |= SHCSR_FAULTS_ENABLE;  // precise fault names instead of HardFault
    SCB_CCR |= CCR_DIV_0_TRP;          // integer x/0 faults instead of giving 0
    initialise_monitor_handles();
    const int rc = main();
    printf("baremetal: stack high-water %lu of %lu bytes, heap %lu bytes, main returned %d\n",
           (unsigned long)stack_high_water(),
           (unsigned long)((uintptr_t)__stack_top - (uintptr_t)__stack_limit),
           (unsigned long)baremetal_heap_bytes(), rc);
    (void)fflush(stdout);
    semihost_exit((rc >= 0 && rc <= 255) ? (uint32_t)rc : 255U);
}

void reset_handler(void)
{
    // The FPU first: GCC may use d-registers in any C function from here on.
    SCB_CPACR |= CPACR_CP10_CP11_FULL;
    __asm__ __volatile__("dsb\n\tisb" ::: "memory");
    run_main();
}

/// Entered from every fault vector: pass the stacked frame (MSP or PSP, by
/// EXC_RETURN bit 2) and EXC_RETURN to fault_report.
__attribute__((naked)) void fault_handler(void)
{
    __asm__ __volatile__(
        "tst lr, #4\n\t"
        "ite eq\n\t"
        "mrseq r0, msp\n\t"
        "mrsne r0, psp\n\t"
        "mov r1, lr\n\t"
        "b fault_report\n\t");
}

void fault_report(const uint32_t *frame, uint32_t exc_return)
{
    uint32_t ipsr = 0U;
    __asm__ __volatile__("mrs %0, ipsr" : "=r"(ipsr));
    semihost_write0("baremetal: FAULT\n");
    semihost_write_hex("  exception  0x", ipsr & 0x1FFU);
    semihost_write_hex("  pc         0x", frame[6]);
    semihost_write_hex("  lr         0x", frame[5]);
    semihost_write_hex("  exc_return 0x", exc_return);
    semihost_write_hex("  CFSR       0x", SCB_CFSR);
    semihost_write_hex("  HFSR       0x", SCB_HFSR);
    semihost_write_hex("  MMFAR      0x", SCB_MMFAR);
    semihost_write_hex("  BFAR       0x", SCB_BFAR);
    semihost_exit(EXIT_FAULT);
}
