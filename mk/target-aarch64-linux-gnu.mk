# aarch64 Linux (Debian gcc-aarch64-linux-gnu, glibc), run under qemu-user.
# ARMv8-A has fused multiply-add: -ffp-contract=off (flight.mk, suitesparse.mk)
# keeps it out of the compiled code so results match x86-64.
CC := aarch64-linux-gnu-gcc
AR := aarch64-linux-gnu-ar
SIZE := aarch64-linux-gnu-size
OBJDUMP := aarch64-linux-gnu-objdump
ARCH_CFLAGS :=
# -L: the dynamic loader and glibc of the cross sysroot. timeout: no hung runs.
RUN := timeout 1500 qemu-aarch64 -L /usr/aarch64-linux-gnu
HAS_LINUX := 1
include mk/suitesparse.mk
