# The ground simulator's compiled parts (host only), included by the top-level Makefile before
# flight_sw/flight.mk (whose host `flight` target builds them), loaded with ctypes:
#   libgx_exchange.so  the SIL cycle's codec, link and bus log in one call (gx_exchange.h, C99;
#                      ground_sim.exchange), the flight's warnings and -ffp-contract=off (its
#                      arithmetic must round like Python's);
#   libgx_rowfmt.so    the telemetry line as CPython formats it (row_format.h, C++17 for
#                      std::to_chars' shortest round-trip digits; ground_sim.row_format).
GND_NATIVE := ground_sim/native
GX_LIB := build/host/lib/libgx_exchange.so
GX_ROWFMT_LIB := build/host/lib/libgx_rowfmt.so
GX_CXXFLAGS := -std=c++17 -O2 -g -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow -ffp-contract=off -fPIC
GX_CFLAGS = -std=c99 $(FLIGHT_WARN) -O2 -g -ffp-contract=off -fno-strict-aliasing -fPIC -Iflight_sw/include

$(GX_LIB): $(GND_NATIVE)/gx_exchange.c $(GND_NATIVE)/gx_exchange.h flight_sw/include/gnc/frame.h
	@mkdir -p $(dir $@)
	$(CC) $(GX_CFLAGS) -shared -o $@ $(GND_NATIVE)/gx_exchange.c -lm

$(GX_ROWFMT_LIB): $(GND_NATIVE)/row_format.cpp $(GND_NATIVE)/row_format.h
	@mkdir -p $(dir $@)
	$(CXX) $(GX_CXXFLAGS) -I$(GND_NATIVE) -shared -o $@ $(GND_NATIVE)/row_format.cpp

# libgx_kernels.so: the truth, sensor, telemetry, contact and Δv kernels (gx_kernels.h, C99;
# ground_sim.kernels). -fno-builtin-{pow,sin,cos}: libm's own calls, as Python makes them (gcc would
# otherwise turn pow(x, 2.0) into x * x and sin/cos pairs into sincos).
GX_KERNELS_LIB := build/host/lib/libgx_kernels.so
GX_KERNELS_SRC := $(GND_NATIVE)/gx_truth.c $(GND_NATIVE)/gx_derived.c
GX_KERNELS_CFLAGS = $(GX_CFLAGS) -fno-builtin-pow -fno-builtin-sin -fno-builtin-cos

$(GX_KERNELS_LIB): $(GX_KERNELS_SRC) $(GND_NATIVE)/gx_kernels.h $(GND_NATIVE)/gx_vec.h
	@mkdir -p $(dir $@)
	$(CC) $(GX_KERNELS_CFLAGS) -shared -o $@ $(GX_KERNELS_SRC) -lm
