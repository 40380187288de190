# Top-level entry points (see README.md). Every target does its own set-up.
#   make                      build the host flight binaries into build/host/
#   make test                 the whole suite: C unit tests (host and every target), pytest, HIL smoke, make check, make misra
#   make check                cppcheck, unit tests and a SIL run under ASan+UBSan, E2E fuzz (docs/analysis.md)
#   make demo                 a short HIL scenario end to end; prints the report path
#   make hil SCENARIO=name [RUN_DIR=dir] [REALTIME=1]
#   make sil SCENARIO=name [RUN_DIR=dir]
#   make TARGET=<triple> test  build and run the C unit tests for one target
SHELL := /bin/bash
.DEFAULT_GOAL := all
TARGET ?= host
BUILD := build/$(TARGET)
VENV := .venv
PY := $(VENV)/bin/python
SCENARIO ?= attitude_slew
RUN_DIR ?= runs/$(SCENARIO)-$(shell date -u +%Y%m%dT%H%M%S)
CROSS_TARGETS := aarch64-linux-gnu riscv64-linux-gnu cortex-m7

.PHONY: all setup test demo hil sil clean test-c test-py test-cross test-hil

setup:
	@./scripts/setup.sh

include flight_sw/flight.mk
include tests/check/check.mk

all: setup flight

ifeq ($(TARGET),host)
test: setup flight check misra test-c test-py test-cross test-hil
else
test: setup flight test-c
endif

test-py: setup flight
	$(PY) -m pytest -q tests/python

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

demo: setup flight
	$(VENV)/bin/ground-sim run --scenario attitude_slew --mode hil --out runs/demo

clean:
	rm -rf build runs
