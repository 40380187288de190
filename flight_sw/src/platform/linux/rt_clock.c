// CLOCK_MONOTONIC and timerfd (see rt_clock.h).
#define _DEFAULT_SOURCE 1

#include "platform/linux/rt_clock.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

uint64_t gnc_clock_now_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);  // cannot fail for CLOCK_MONOTONIC with a valid pointer
    return ((uint64_t)ts.tv_sec * 1000000000ULL) + (uint64_t)ts.tv_nsec;
}

int gnc_timer_start(gnc_timer_t *t, double period_s, char *msg, size_t msg_len)
{
    memset(t, 0, sizeof *t);
    t->fd = -1;
    if (!(period_s > 0.0) || (period_s > 3600.0)) {
        (void)snprintf(msg, msg_len, "timer period %g s out of range", period_s);
        return -1;
    }
    t->period_ns = (uint64_t)llround(period_s * 1e9);
    t->fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
    if (t->fd < 0) {
        (void)snprintf(msg, msg_len, "timerfd_create failed (errno %d: %s)", errno, strerror(errno));
        return -1;
    }
    struct itimerspec its;
    memset(&its, 0, sizeof its);
    its.it_interval.tv_sec = (time_t)(t->period_ns / 1000000000ULL);
    its.it_interval.tv_nsec = (long)(t->period_ns % 1000000000ULL);
    its.it_value = its.it_interval;
    t->next_ns = gnc_clock_now_ns() + t->period_ns;
    if (timerfd_settime(t->fd, 0, &its, NULL) != 0) {
        (void)snprintf(msg, msg_len, "timerfd_settime failed (errno %d: %s)", errno, strerror(errno));
        gnc_timer_stop(t);
        return -1;
    }
    return 0;
}

int gnc_timer_rephase(gnc_timer_t *t, uint64_t first_ns)
{
    struct itimerspec its;
    memset(&its, 0, sizeof its);
    its.it_interval.tv_sec = (time_t)(t->period_ns / 1000000000ULL);
    its.it_interval.tv_nsec = (long)(t->period_ns % 1000000000ULL);
    its.it_value.tv_sec = (time_t)(first_ns / 1000000000ULL);
    its.it_value.tv_nsec = (long)(first_ns % 1000000000ULL);
    if (timerfd_settime(t->fd, TFD_TIMER_ABSTIME, &its, NULL) != 0) {
        return -1;
    }
    t->next_ns = first_ns;
    return 0;
}

int64_t gnc_timer_take(gnc_timer_t *t)
{
    uint64_t n = 0U;
    const ssize_t r = read(t->fd, &n, sizeof n);
    if (r < 0) {
        return ((errno == EAGAIN) || (errno == EINTR)) ? 0 : -1;
    }
    if (r != (ssize_t)sizeof n) {
        return -1;
    }
    t->next_ns += n * t->period_ns;
    return (int64_t)n;
}

void gnc_timer_stop(gnc_timer_t *t)
{
    if (t->fd >= 0) {
        (void)close(t->fd);
        t->fd = -1;
    }
}
