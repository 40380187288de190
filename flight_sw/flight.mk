# Flight software build, included by the top-level Makefile.
# Layout: flight_sw/src/<layer>/*.c. Everything but src/platform is the portable
# core (libgnc_core.a); platform/linux holds SocketCAN and timers; app/ and tools/
# are host programs. Per-target settings come from mk/target-$(TARGET).mk, which
# sets CC, AR, SIZE, ARCH_CFLAGS, KLU_CFLAGS, KLU_LIBS, KLU_DEPS (files to make
# before linking), KLU_HEADERS (to make before compiling), RUN (runner prefix),
# HAS_LINUX, and optionally TEST_LDFLAGS, TEST_EXTRA_OBJ, TEST_EXTRA_DEPS.
# docs/targets.md describes the targets.

FSW := flight_sw
FLIGHT_WARN := -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow -Wstrict-prototypes -Wmissing-prototypes
# -fstack-usage / -fcallgraph-info=su: per-function frames and call graphs for
# the stack bound in $(BUILD)/size-report.txt (they write .su/.ci next to each .o).
FLIGHT_CFLAGS := -std=c99 $(FLIGHT_WARN) -O2 -g -ffp-contract=off -fno-strict-aliasing \
                 -fstack-usage -fcallgraph-info=su \
                 -I$(FSW)/include -I$(FSW)/src -I$(FSW)/src/tables -Iicd/c

ifeq ($(TARGET),host)
CC := gcc
AR := ar
SIZE := size
OBJDUMP := objdump
ARCH_CFLAGS :=
KLU_CFLAGS := -I/usr/include/suitesparse
KLU_LIBS := -lklu -lamd -lcolamd -lbtf -lsuitesparseconfig
KLU_DEPS :=
KLU_HEADERS :=
RUN :=
HAS_LINUX := 1
else
include mk/target-$(TARGET).mk
endif

CFLAGS_ALL = $(FLIGHT_CFLAGS) $(ARCH_CFLAGS) $(KLU_CFLAGS)

# The C codec generated from the ICD (icd/c, `cantools generate_c_source`) is part of the core.
CORE_SRC := $(shell find $(FSW)/src -name '*.c' -not -path '*/platform/*' | sort) icd/c/gnc_icd.c
CORE_OBJ := $(patsubst %.c,$(BUILD)/obj/%.o,$(CORE_SRC))
LINUX_SRC := $(sort $(wildcard $(FSW)/src/platform/linux/*.c))
LINUX_OBJ := $(patsubst %.c,$(BUILD)/obj/%.o,$(LINUX_SRC))
TOOL_SRC := $(sort $(wildcard $(FSW)/tools/*.c))
TOOL_BIN := $(patsubst $(FSW)/tools/%.c,$(BUILD)/bin/%,$(TOOL_SRC))
APP_SRC := $(sort $(wildcard $(FSW)/app/*.c))
APP_BIN := $(patsubst $(FSW)/app/%.c,$(BUILD)/bin/%,$(APP_SRC))
TEST_SRC := $(sort $(wildcard tests/c/*.c))
TEST_OBJ := $(patsubst %.c,$(BUILD)/obj/%.o,$(TEST_SRC))
SUITES := $(patsubst tests/c/test_%.c,%,$(filter tests/c/test_%.c,$(TEST_SRC)))
CORE_LIB := $(BUILD)/lib/libgnc_core.a
SIL_LIB := $(BUILD)/lib/libgnc_sil.so

.PHONY: flight
ifeq ($(HAS_LINUX),1)
flight: $(CORE_LIB) $(APP_BIN) $(TOOL_BIN) $(BUILD)/bin/unit_tests $(if $(filter host,$(TARGET)),$(SIL_LIB) $(GX_LIB) $(GX_ROWFMT_LIB) $(GX_KERNELS_LIB))
else
flight: $(CORE_LIB) $(BUILD)/bin/unit_tests
endif

$(BUILD)/obj/%.o: %.c | $(KLU_HEADERS)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -MMD -MP -c $< -o $@

$(CORE_LIB): $(CORE_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@ && $(AR) rcs $@ $^

# SIL: the same core sources, position-independent, in one shared library.
$(BUILD)/pic/%.o: %.c | $(KLU_HEADERS)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -fPIC -MMD -MP -c $< -o $@

$(SIL_LIB): $(patsubst %.c,$(BUILD)/pic/%.o,$(CORE_SRC)) $(KLU_DEPS)
	@mkdir -p $(dir $@)
	$(CC) -shared -o $@ $^ $(KLU_LIBS) -lm

# Programs: compiled to objects first, so the .su/.ci files stay next to the objects.
# Their objects are reached only through these pattern rules: keep them (make would delete them as
# intermediates and rebuild every program on every run).
.SECONDARY: $(patsubst %.c,$(BUILD)/obj/%.o,$(APP_SRC) $(TOOL_SRC))
$(BUILD)/bin/%: $(BUILD)/obj/$(FSW)/app/%.o $(LINUX_OBJ) $(CORE_LIB) $(KLU_DEPS)
	@mkdir -p $(dir $@)
	$(CC) -o $@ $< $(LINUX_OBJ) $(CORE_LIB) $(KLU_LIBS) -lm

$(BUILD)/bin/%: $(BUILD)/obj/$(FSW)/tools/%.o $(LINUX_OBJ) $(CORE_LIB) $(KLU_DEPS)
	@mkdir -p $(dir $@)
	$(CC) -o $@ $< $(LINUX_OBJ) $(CORE_LIB) $(KLU_LIBS) -lm

# The unit-test runner: one binary (one bare-metal image) with every suite.
$(BUILD)/gen/suites.h: $(TEST_SRC)
	@mkdir -p $(dir $@)
	@printf '%s\n' $(foreach s,$(SUITES),'SUITE($(s))') > $@.tmp && mv $@.tmp $@

$(BUILD)/obj/tests/c/%.o: tests/c/%.c $(BUILD)/gen/suites.h | $(KLU_HEADERS)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -I$(BUILD)/gen -Itests/c -MMD -MP -c $< -o $@

$(BUILD)/bin/unit_tests: $(TEST_OBJ) $(CORE_LIB) $(TEST_EXTRA_OBJ) $(KLU_DEPS) $(TEST_EXTRA_DEPS)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) $(TEST_LDFLAGS) -o $@ $(TEST_OBJ) $(TEST_EXTRA_OBJ) $(CORE_LIB) $(KLU_LIBS) -lm

.PHONY: test-c size-report
# Runs the suite (output kept in $(BUILD)/unit_tests.log, exit status kept: a
# failed test fails make), prints its wall time, writes the size report, and on
# cross targets compares the digest lines with the host's log (bit-identity).
test-c: $(BUILD)/bin/unit_tests
	@set -o pipefail; t0=$$(date +%s%N); \
	  $(RUN) $(BUILD)/bin/unit_tests 2>&1 | tee $(BUILD)/unit_tests.log; rc=$$?; \
	  ms=$$(( ($$(date +%s%N) - t0) / 1000000 )); \
	  echo "test-c: $(TARGET) unit_tests exit $$rc in $$ms ms"; \
	  exit $$rc
	@$(MAKE) --no-print-directory TARGET=$(TARGET) size-report
	@python3 scripts/compare-digests.py build/host/unit_tests.log $(BUILD)/unit_tests.log

size-report: $(BUILD)/size-report.txt
$(BUILD)/size-report.txt: $(BUILD)/bin/unit_tests scripts/size-report.py $(wildcard $(BUILD)/unit_tests.log)
	python3 scripts/size-report.py --target $(TARGET) --size $(SIZE) --objdump $(OBJDUMP) \
	  --image $(BUILD)/bin/unit_tests --lib $(CORE_LIB) $(if $(KLU_DEPS),--lib $(KLU_DEPS)) \
	  --su-dir $(BUILD) --log $(BUILD)/unit_tests.log --out $@

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
