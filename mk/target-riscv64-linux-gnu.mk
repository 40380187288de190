# riscv64 Linux (Debian gcc-riscv64-linux-gnu, rv64gc lp64d, glibc), run under qemu-user.
# The D extension has fmadd.d: -ffp-contract=off keeps it out of the compiled code.
CC := riscv64-linux-gnu-gcc
AR := riscv64-linux-gnu-ar
SIZE := riscv64-linux-gnu-size
OBJDUMP := riscv64-linux-gnu-objdump
ARCH_CFLAGS :=
RUN := timeout 1500 qemu-riscv64 -L /usr/riscv64-linux-gnu
HAS_LINUX := 1
include mk/suitesparse.mk
