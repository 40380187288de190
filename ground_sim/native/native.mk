# The ground simulator's compiled part (host only), included by the top-level Makefile before
# flight_sw/flight.mk (whose host `flight` target builds it): the SIL cycle's
# codec, link and bus log in one call (gx_exchange.h), loaded by ground_sim.exchange with ctypes.
# Built with the flight's warnings and -ffp-contract=off (its arithmetic must round like Python's).
GND_NATIVE := ground_sim/native
GX_LIB := build/host/lib/libgx_exchange.so
GX_CFLAGS = -std=c99 $(FLIGHT_WARN) -O2 -g -ffp-contract=off -fno-strict-aliasing -fPIC -Iflight_sw/include

$(GX_LIB): $(GND_NATIVE)/gx_exchange.c $(GND_NATIVE)/gx_exchange.h flight_sw/include/gnc/frame.h
	@mkdir -p $(dir $@)
	gcc $(GX_CFLAGS) -shared -o $@ $(GND_NATIVE)/gx_exchange.c -lm
