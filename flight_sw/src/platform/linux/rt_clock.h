/// @file rt_clock.h
/// CLOCK_MONOTONIC time and a periodic timerfd for the real-time mode. Platform only: the GNC
/// core never reads a clock.
#ifndef GNC_PLATFORM_RT_CLOCK_H
#define GNC_PLATFORM_RT_CLOCK_H

#include <stddef.h>
#include <stdint.h>

/// Monotonic time [ns].
uint64_t gnc_clock_now_ns(void);

typedef struct {
    int fd;
    uint64_t period_ns;
    uint64_t next_ns;  ///< The next expiry as armed [CLOCK_MONOTONIC ns]; advanced by gnc_timer_take.
} gnc_timer_t;

/// Starts a periodic timer (first expiry one period from now). Returns 0, or -1 with `msg` set.
int gnc_timer_start(gnc_timer_t *t, double period_s, char *msg, size_t msg_len);

/// Moves the timer's phase: next expiry at `first_ns` (absolute CLOCK_MONOTONIC), then every period.
/// Expirations not yet taken are discarded (the kernel resets the count). Returns 0, or -1 (errno).
int gnc_timer_rephase(gnc_timer_t *t, uint64_t first_ns);

/// Consumes pending expirations without blocking; returns their number (0 if none; more than 1
/// means periods were missed), or -1 on error.
int64_t gnc_timer_take(gnc_timer_t *t);

/// Stops the timer (idempotent).
void gnc_timer_stop(gnc_timer_t *t);

#endif
