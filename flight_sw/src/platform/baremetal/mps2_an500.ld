/* Linker script for the bare-metal test image on QEMU's mps2-an500
 * (Arm MPS2 FPGA image AN500: Cortex-M7 with double-precision FPU).
 * Memory map as QEMU models it (hw/arm/mps2.c, checked with `info mtree`):
 *   0x00000000  4 MiB  ZBT SSRAM1   -> FLASH: vectors, code, constants, .data image
 *   0x20000000  4 MiB  ZBT SSRAM2/3 -> RAM:   .data, .bss, heap, stack
 * The reset vector table must sit at 0x0 (VTOR resets to 0).
 * Real Cortex-M7 parts have less (often 1-2 MiB flash, 0.5-1 MiB RAM): the
 * size report gives the figures to compare with.
 */
ENTRY(reset_handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* Reserved at the top of RAM for the one stack (no RTOS, no interrupts). */
STACK_SIZE = DEFINED(STACK_SIZE) ? STACK_SIZE : 64K;

SECTIONS
{
  .vectors :
  {
    KEEP(*(.vectors))
  } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init))
    KEEP(*(.fini))
    . = ALIGN(8);
  } > FLASH

  /* Unwind tables newlib's libgcc objects carry. */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  /* Constructor tables newlib's __libc_init_array walks (empty in C). */
  .preinit_array :
  {
    PROVIDE_HIDDEN(__preinit_array_start = .);
    KEEP(*(.preinit_array*))
    PROVIDE_HIDDEN(__preinit_array_end = .);
  } > FLASH
  .init_array :
  {
    PROVIDE_HIDDEN(__init_array_start = .);
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array*))
    PROVIDE_HIDDEN(__init_array_end = .);
  } > FLASH
  .fini_array :
  {
    PROVIDE_HIDDEN(__fini_array_start = .);
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array*))
    PROVIDE_HIDDEN(__fini_array_end = .);
  } > FLASH

  /* Initialised data: runs in RAM, its image is stored in FLASH (startup.c copies it). */
  .data : ALIGN(8)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(8);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  /* Load address = run address: otherwise ld puts .bss in the .data segment with the FLASH load
   * address, and QEMU's ELF loader zero-fills the whole .bss size THERE — past the end of the 4 MiB
   * SSRAM1 into its alias at 0x400000, i.e. over the vector table and code (startup.c zeroes .bss). */
  .bss (NOLOAD) : AT(ADDR(.bss)) ALIGN(8)
  {
    __bss_start__ = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(8);
    __bss_end__ = .;
  } > RAM

  /* newlib's heap (stdio buffers only) runs from `end` up to the stack. */
  . = ALIGN(8);
  end = .;
  __end__ = .;

  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
  __stack_limit = __stack_top - STACK_SIZE;
  ASSERT(end <= __stack_limit, "mps2_an500.ld: .data + .bss overlap the reserved stack")
}
