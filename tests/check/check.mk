# `make check`: the analysis that keeps the flight C honest (docs/analysis.md). Included by the
# top-level Makefile (host only); `make test` runs it. Gating:
#   check-cppcheck  cppcheck on flight_sw/src and ground_sim/native: zero findings (deviations: cppcheck-suppressions.txt);
#   check-unit      the host unit tests built with ASan+UBSan;
#   check-fuzz      the E2E fuzz smoke (fuzz_e2e.c against the reference model e2e_model.c), ASan+UBSan;
#   check-sil       a short SIL run on the ASan+UBSan libgnc_sil.so, libgx_exchange.so and libgx_kernels.so
#                   (the ground's compiled exchange and kernels, ground_sim/native), whose telemetry must
#                   equal the normal build's bit for bit.
# Informative, not part of `check` (30 s of CPU on a cold cache): `make misra`, the cppcheck MISRA
# C:2012 addon report (never fails).
#
# Sanitizer build: every core, test and harness source compiled once, position-independent, with
# -O1 (the sanitizers' recommended level, and half the compile time of -O2) into build/check; the
# same objects make the archive the programs link and the SIL library. -fno-sanitize-recover: the
# first report aborts the program, so any report fails make.
CHECK_BUILD := build/check
SAN_CFLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
CHECK_CFLAGS = $(FLIGHT_CFLAGS) -O1 -fPIC $(SAN_CFLAGS) $(KLU_CFLAGS)
# Python is not built with ASan: the instrumented SIL library needs the runtimes preloaded.
SAN_PRELOAD = $(shell $(CC) -print-file-name=libasan.so) $(shell $(CC) -print-file-name=libubsan.so)
SAN_ENV := ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# No leak check under Python: it would report the interpreter's own allocations (the flight has no heap).
SIL_SAN_ENV := ASAN_OPTIONS=detect_leaks=0:halt_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
FUZZ_SEED ?= 20260101
FUZZ_FRAMES ?= 1000000
FUZZ_NODE_FRAMES ?= 1000000
SIL_SMOKE_SCENARIO ?= final_approach_short
SIL_SMOKE_S ?= 60
CPPCHECK_FLAGS := --std=c99 --enable=warning,style,performance,portability --inline-suppr -q \
                  --suppressions-list=tests/check/cppcheck-suppressions.txt \
                  --template='{file}:{line}: {severity} [{id}] {message}' \
                  -Iflight_sw/include -Iflight_sw/src -Iflight_sw/src/tables -Iicd/c

CHECK_CORE_OBJ := $(patsubst %.c,$(CHECK_BUILD)/obj/%.o,$(CORE_SRC))
CHECK_TEST_OBJ := $(patsubst %.c,$(CHECK_BUILD)/obj/%.o,$(TEST_SRC))
CHECK_FUZZ_OBJ := $(CHECK_BUILD)/obj/tests/check/fuzz_e2e.o $(CHECK_BUILD)/obj/tests/check/e2e_model.o
CHECK_LIB := $(CHECK_BUILD)/lib/libgnc_core.a
CHECK_GX_LIB := $(CHECK_BUILD)/lib/libgx_exchange.so
CHECK_KERNELS_LIB := $(CHECK_BUILD)/lib/libgx_kernels.so
CHECK_BINS := $(CHECK_BUILD)/bin/unit_tests $(CHECK_BUILD)/bin/fuzz_e2e $(CHECK_BUILD)/lib/libgnc_sil.so $(CHECK_GX_LIB) \
              $(CHECK_KERNELS_LIB)

.PHONY: check check-steps check-cppcheck check-build check-unit check-fuzz check-sil misra
# Two jobs (the machine's cores); each step's output is kept together.
check: setup flight
	@t0=$$(date +%s); $(MAKE) --no-print-directory -j2 --output-sync=target check-steps && \
	  echo "check: cppcheck, ASan+UBSan unit tests, E2E fuzz and SIL smoke passed in $$(( $$(date +%s) - t0 )) s" && \
	  echo "check: the MISRA C:2012 report (informative) is \`make misra\`"
check-steps: check-cppcheck check-unit check-fuzz check-sil

check-cppcheck:
	@command -v cppcheck >/dev/null || { echo "check: cppcheck missing (scripts/apt-packages.txt)"; exit 1; }
	cppcheck $(CPPCHECK_FLAGS) --error-exitcode=1 flight_sw/src ground_sim/native

check-build: $(CHECK_BINS)

check-unit: $(CHECK_BUILD)/bin/unit_tests
	@set -o pipefail; $(SAN_ENV) $< 2>&1 | tail -n 1

check-fuzz: $(CHECK_BUILD)/bin/fuzz_e2e
	$(SAN_ENV) $< --seed $(FUZZ_SEED) --frames $(FUZZ_FRAMES) --node-frames $(FUZZ_NODE_FRAMES)

check-sil: $(SIL_LIB) $(GX_LIB) $(GX_KERNELS_LIB) $(CHECK_BUILD)/lib/libgnc_sil.so $(CHECK_GX_LIB) $(CHECK_KERNELS_LIB)
	@rm -rf $(CHECK_BUILD)/sil_ref $(CHECK_BUILD)/sil_ref.partial $(CHECK_BUILD)/sil_smoke $(CHECK_BUILD)/sil_smoke.partial
	$(VENV)/bin/ground-sim run --scenario $(SIL_SMOKE_SCENARIO) --mode sil --duration $(SIL_SMOKE_S) \
	  --out $(CHECK_BUILD)/sil_ref --no-progress > $(CHECK_BUILD)/sil_ref.log 2>&1 || test -f $(CHECK_BUILD)/sil_ref/summary.json
	LD_PRELOAD="$(SAN_PRELOAD)" $(SIL_SAN_ENV) $(PY) tests/check/sil_smoke.py --lib $(CHECK_BUILD)/lib/libgnc_sil.so \
	  --exchange-lib $(CHECK_GX_LIB) --kernels-lib $(CHECK_KERNELS_LIB) \
	  --scenario $(SIL_SMOKE_SCENARIO) --duration $(SIL_SMOKE_S) --out $(CHECK_BUILD)/sil_smoke \
	  --expect-same-as $(CHECK_BUILD)/sil_ref

misra:
	@mkdir -p $(CHECK_BUILD)
	@mkdir -p $(CHECK_BUILD)/cppcheck && cppcheck $(CPPCHECK_FLAGS) --cppcheck-build-dir=$(CHECK_BUILD)/cppcheck --addon=misra flight_sw/src 2> $(CHECK_BUILD)/misra.txt || true
	@python3 tests/check/misra_summary.py $(CHECK_BUILD)/misra.txt

$(CHECK_BUILD)/obj/%.o: %.c | $(KLU_HEADERS)
	@mkdir -p $(dir $@)
	$(CC) $(CHECK_CFLAGS) -I$(CHECK_BUILD)/gen -Itests/c -MMD -MP -c $< -o $@

$(CHECK_BUILD)/gen/suites.h: $(TEST_SRC)
	@mkdir -p $(dir $@)
	@printf '%s\n' $(foreach s,$(SUITES),'SUITE($(s))') > $@.tmp && mv $@.tmp $@
$(CHECK_TEST_OBJ): $(CHECK_BUILD)/gen/suites.h

$(CHECK_LIB): $(CHECK_CORE_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@ && $(AR) rcs $@ $^

$(CHECK_BUILD)/bin/unit_tests: $(CHECK_TEST_OBJ) $(CHECK_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CHECK_CFLAGS) -o $@ $(CHECK_TEST_OBJ) $(CHECK_LIB) $(KLU_LIBS) -lm

$(CHECK_BUILD)/bin/fuzz_e2e: $(CHECK_FUZZ_OBJ) $(CHECK_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CHECK_CFLAGS) -o $@ $(CHECK_FUZZ_OBJ) $(CHECK_LIB) $(KLU_LIBS) -lm

# Linked without the runtimes: the process that loads it preloads them (SAN_PRELOAD).
$(CHECK_BUILD)/lib/libgnc_sil.so: $(CHECK_CORE_OBJ)
	@mkdir -p $(dir $@)
	$(CC) -shared -o $@ $^ $(KLU_LIBS) -lm

$(CHECK_GX_LIB): $(GND_NATIVE)/gx_exchange.c $(GND_NATIVE)/gx_exchange.h flight_sw/include/gnc/frame.h
	@mkdir -p $(dir $@)
	$(CC) $(GX_CFLAGS) -O1 $(SAN_CFLAGS) -shared -o $@ $(GND_NATIVE)/gx_exchange.c -lm

$(CHECK_KERNELS_LIB): $(GX_KERNELS_SRC) $(GND_NATIVE)/gx_kernels.h $(GND_NATIVE)/gx_vec.h
	@mkdir -p $(dir $@)
	$(CC) $(GX_KERNELS_CFLAGS) -O1 $(SAN_CFLAGS) -shared -o $@ $(GX_KERNELS_SRC) -lm

# The harness without sanitizers, for long runs (docs/analysis.md): make build/host/bin/fuzz_e2e
HOST_FUZZ_OBJ := $(BUILD)/obj/tests/check/fuzz_e2e.o $(BUILD)/obj/tests/check/e2e_model.o
.SECONDARY: $(HOST_FUZZ_OBJ)
$(BUILD)/bin/fuzz_e2e: $(HOST_FUZZ_OBJ) $(CORE_LIB) $(KLU_DEPS)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -o $@ $(HOST_FUZZ_OBJ) $(CORE_LIB) $(KLU_LIBS) -lm

-include $(shell find $(CHECK_BUILD) -name '*.d' 2>/dev/null)
