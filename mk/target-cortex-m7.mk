# Bare-metal Cortex-M7 with double-precision FPU (Arm GNU toolchain + newlib),
# run under qemu-system-arm -M mps2-an500 with semihosting.
#
# The unit tests become one ELF image: flight_sw/src/platform/baremetal/
# supplies the vector table, reset, fault handlers and exit status; newlib's
# librdimon (rdimon.specs) does stdio over semihosting; -nostartfiles because
# startup.c replaces crt0. Full newlib (not nano): printf("%g") of doubles works
# without -u _printf_float. A failing test, a fault or an assertion gives a
# non-zero QEMU exit status; timeout stops a hung image.
CC := arm-none-eabi-gcc
AR := arm-none-eabi-ar
SIZE := arm-none-eabi-size
OBJDUMP := arm-none-eabi-objdump
# -ffunction-sections/-fdata-sections + --gc-sections: flash holds only what is called.
ARCH_CFLAGS := -mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard \
               -ffunction-sections -fdata-sections
HAS_LINUX := 0

BAREMETAL_DIR := flight_sw/src/platform/baremetal
BAREMETAL_LD := $(BAREMETAL_DIR)/mps2_an500.ld
TEST_EXTRA_OBJ := $(patsubst %.c,$(BUILD)/obj/%.o,$(sort $(wildcard $(BAREMETAL_DIR)/*.c)))
TEST_EXTRA_DEPS := $(BAREMETAL_LD)
TEST_LDFLAGS := --specs=rdimon.specs -nostartfiles -T$(BAREMETAL_LD) -Wl,--gc-sections \
                -Wl,-Map=$(BUILD)/bin/unit_tests.map

# -serial none -monitor none: only semihosting talks; stdin is not read.
QEMU_M7 := qemu-system-arm -M mps2-an500 -nographic -serial none -monitor none \
           -semihosting-config enable=on,target=native
RUN := timeout 1200 $(QEMU_M7) -kernel

include mk/suitesparse.mk
