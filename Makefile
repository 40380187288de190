# Top-level entry points (see README.md and `make help`). Every target does its own set-up.
# Lines starting with "##" are the help text.
##   make                       build the host flight binaries into build/host/
##   make test                  the whole suite: C unit tests (host and every target), pytest, HIL in the VM,
##                              make check and make misra
##   make check                 cppcheck, unit tests and a SIL run under ASan+UBSan, E2E fuzz (docs/analysis.md)
##   make misra                 the MISRA C:2012 addon report, informative (docs/analysis.md)
##   make demo                  a short HIL scenario end to end; prints the outcome and the report path
##   make sil SCENARIO=name [RUN_DIR=dir]             one run with the flight code in-process
##   make hil SCENARIO=name [RUN_DIR=dir] [REALTIME=1] one run over SocketCAN (the micro-VM if no vcan)
##   make TARGET=<triple> test  the C unit tests for one target (aarch64-linux-gnu, riscv64-linux-gnu, cortex-m7)
##   make clean                 remove build/ (run directories in runs/ are kept)
##   make help                  this list; `.venv/bin/ground-sim scenarios` lists the scenarios
##   make bench [BASELINE=dir] [BENCH_CYCLES=n]  SIL cycles/s (hold, final approach), RSS slope
SHELL := /bin/bash
.DEFAULT_GOAL := all
TARGET ?= host
BUILD := build/$(TARGET)
VENV := .venv
PY := $(VENV)/bin/python
SCENARIO ?= attitude_slew
RUN_DIR ?= runs/$(SCENARIO)-$(shell date -u +%Y%m%dT%H%M%S)
CROSS_TARGETS := aarch64-linux-gnu riscv64-linux-gnu cortex-m7

.PHONY: all setup test demo hil sil clean help test-c test-py test-cross test-hil bench

setup:
	@./scripts/setup.sh

include ground_sim/native/native.mk
include flight_sw/flight.mk
include tests/check/check.mk

all: setup flight

ifeq ($(TARGET),host)
test: setup flight check misra test-c test-py test-cross test-hil
else
test: setup flight test-c
endif

test-py: setup flight
	$(PY) -m pytest -q tests/python tests/studies

test-cross: setup
	@set -e; for t in $(CROSS_TARGETS); do \
	  if [ -f mk/target-$$t.mk ]; then $(MAKE) --no-print-directory TARGET=$$t test-c; \
	  else echo "test-cross: no build rules for $$t yet"; exit 1; fi; done

test-hil: setup flight
	$(PY) -m pytest -q tests/integration

hil: setup flight
	$(VENV)/bin/ground-sim run --scenario $(SCENARIO) --mode hil --out $(RUN_DIR) $(if $(REALTIME),--realtime,)

sil: setup flight
	$(VENV)/bin/ground-sim run --scenario $(SCENARIO) --mode sil --out $(RUN_DIR)

bench: setup flight
	$(PY) scripts/bench.py $(if $(BASELINE),--baseline $(BASELINE),) $(if $(BENCH_CYCLES),--hold-cycles $(BENCH_CYCLES),)

demo: setup flight
	$(VENV)/bin/ground-sim run --scenario attitude_slew --mode hil --out runs/demo --force

# Run directories are the user's results: clean never touches runs/.
clean:
	rm -rf build

help:
	@sed -n 's/^##//p' $(firstword $(MAKEFILE_LIST))
