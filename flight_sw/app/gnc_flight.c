// gnc_flight: the GNC flight process on a SocketCAN interface.
//
//   gnc_flight --iface vcan0 [--lockstep | --realtime] [--period 0.5|1.0] [--max-cycles N]
//              [--start-mode init|final] [--thrusters nonideal|ideal]
//
// Lockstep (default): block on the socket; every accepted GND_TICK runs exactly one GNC cycle
// and its frames are sent at once (GNC_STATUS last, echoing the tick's cycle index).
// Real time: a CLOCK_MONOTONIC timerfd runs one cycle per period on the latest inputs; timer
// overruns and cycles longer than the period are deadline misses; the node counts periods
// without a tick (missing) and extra ticks. The timer is phase-locked to the ground: the first
// accepted GND_TICK after a cycle re-arms it so that the next cycle runs TICK_DELAY_FRACTION of a
// period after that tick, then every period; without ticks it keeps cycling at the last phase.
// Prints "gnc_flight: ready ..." on stderr once the socket is bound; on SIGINT/SIGTERM (or after
// --max-cycles) prints one JSON summary line on stdout and exits 0. Exit 1: the interface is
// missing, down or AF_CAN is unsupported (one clear line on stderr); exit 2: bad options.
// The node runs the mission GNC cycle (gnc/node.h); --start-mode final starts the final approach
// (SDRE) from the first usable estimate instead of holding at the nearest hold point; --thrusters
// tells the flight which valves it has (gnc_node_config_set_thrusters: the vehicle's real ones by
// default, or ideal ones as the simulator's `ideal: true`).
// Memory: everything is static (the node, and the SuiteSparse arena inside node.c); nothing is
// allocated after start-up.
#define _DEFAULT_SOURCE 1

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gnc/node.h"
#include "platform/linux/cycle_stats.h"
#include "platform/linux/rt_clock.h"
#include "platform/linux/socketcan.h"

#define RX_BURST 64  // frames handled per wake-up before the timer is looked at again
// Real time: the cycle runs this fraction of a period after the tick that phased it (50 ms at 2 Hz).
// Why a delay and not the tick itself: the timer stays the only trigger of a cycle (one path, tick
// or not), and a tick that arrives up to this much later than one period after the previous one
// still finds its cycle not yet run (the re-arm moves it); later ticks cost one own-time cycle
// first (a missing tick, its status not the ground's period's). Measured in the micro-VM: tick
// intervals 487-510 ms (p1-p99), 451-563 ms at the extremes. Why not larger: the status must be
// back on the ground within the period (delay + cycle + both transports; cycle p99 7-47 ms there).
#define TICK_DELAY_FRACTION 0.1
#define STR_(x) #x
#define STR(x) STR_(x)
#define PERIOD_RANGE STR(GNC_NODE_PERIOD_MIN_S) ", " STR(GNC_NODE_PERIOD_MAX_S)  // "0.05, 1.0"

typedef struct {
    const char *iface;
    int realtime;
    double period_s;
    unsigned long max_cycles;  // 0: unlimited
    uint8_t start_mode;        // GNC_MODE_INIT or GNC_MODE_FINAL
    uint32_t thrusters;        // gnc_thrusters_t
} options_t;

typedef struct {
    uint32_t deadline_misses;
    uint32_t overruns;  // timer expirations beyond the first (real time)
    uint32_t long_cycles;  // cycle work longer than the period
    double prev_cycle_s;
    // real time: phase lock to the ground's ticks
    uint64_t tick_delay_ns;
    uint32_t rephasings;       // re-arms of the timer by a tick
    uint32_t rephase_errors;   // re-arms that failed (the timer kept its phase)
    uint64_t phase_shift_max_ns;  // the largest move of the cycle a re-arm made (after the first)
    int ticked;                // a tick has re-armed the timer since the last cycle
} timing_t;

static volatile sig_atomic_t stop_requested = 0;
static gnc_node_t node;
static gnc_cycle_stats_t stats;
static gnc_can_t can_if;
static gnc_timer_t timer;
static char stdout_buffer[4096];  // stdio would malloc its buffer at the first printf otherwise

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static void usage(FILE *to)
{
    (void)fprintf(to, "usage: gnc_flight --iface NAME [--lockstep | --realtime] [--period SECONDS] [--max-cycles N]\n"
                      "                  [--start-mode init|final] [--thrusters nonideal|ideal]\n"
                      "  --iface NAME      SocketCAN interface (e.g. vcan0), required\n"
                      "  --lockstep        one GNC cycle per received GND_TICK (default)\n"
                      "  --realtime        one GNC cycle per period of an own CLOCK_MONOTONIC timer,\n"
                      "                    phased by the ground's ticks (the cycle runs 0.1 period after one)\n"
                      "  --period SECONDS  control (= PWM) period in [" PERIOD_RANGE "] s (default 0.5);\n"
                      "                    lockstep too: on-times, attitude and guidance dt follow it\n"
                      "  --max-cycles N    exit after N cycles (default: run until SIGINT/SIGTERM)\n"
                      "  --start-mode M    init: hold at the nearest hold point once navigated (default);\n"
                      "                    final: start the final approach (SDRE) directly\n"
                      "  --thrusters T     the valves this vehicle has: nonideal (the vehicle's real valves,\n"
                      "                    default) or ideal (eta = 1, no minimum on-time)\n");
}

static int bad_option(const char *what, const char *value)
{
    (void)fprintf(stderr, "gnc_flight: %s%s%s\n", what, (value != NULL) ? ": " : "", (value != NULL) ? value : "");
    usage(stderr);
    return 2;
}

// Returns 0 to run, 1 if --help was printed, 2 on a bad command line.
static int parse(int argc, char **argv, options_t *o)
{
    memset(o, 0, sizeof *o);
    o->period_s = 0.5;
    o->start_mode = (uint8_t)GNC_MODE_INIT;
    o->thrusters = (uint32_t)GNC_THRUSTERS_NONIDEAL;
    int modes = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
        if ((strcmp(a, "--help") == 0) || (strcmp(a, "-h") == 0)) {
            usage(stdout);
            return 1;
        } else if (strcmp(a, "--lockstep") == 0) {
            o->realtime = 0;
            modes++;
        } else if (strcmp(a, "--realtime") == 0) {
            o->realtime = 1;
            modes++;
        } else if ((strcmp(a, "--iface") == 0) || (strcmp(a, "--period") == 0) || (strcmp(a, "--max-cycles") == 0) ||
                   (strcmp(a, "--start-mode") == 0) || (strcmp(a, "--thrusters") == 0)) {
            if (v == NULL) {
                return bad_option("missing value for", a);
            }
            i++;
            char *end = NULL;
            errno = 0;
            if (strcmp(a, "--iface") == 0) {
                if ((v[0] == '\0') || (strlen(v) >= 16U)) {
                    return bad_option("--iface needs an interface name of 1..15 characters, got", v);
                }
                o->iface = v;
            } else if (strcmp(a, "--start-mode") == 0) {
                if (strcmp(v, "init") == 0) {
                    o->start_mode = (uint8_t)GNC_MODE_INIT;
                } else if (strcmp(v, "final") == 0) {
                    o->start_mode = (uint8_t)GNC_MODE_FINAL;
                } else {
                    return bad_option("--start-mode must be init or final, got", v);
                }
            } else if (strcmp(a, "--thrusters") == 0) {
                if (strcmp(v, "nonideal") == 0) {
                    o->thrusters = (uint32_t)GNC_THRUSTERS_NONIDEAL;
                } else if (strcmp(v, "ideal") == 0) {
                    o->thrusters = (uint32_t)GNC_THRUSTERS_IDEAL;
                } else {
                    return bad_option("--thrusters must be nonideal or ideal, got", v);
                }
            } else if (strcmp(a, "--period") == 0) {
                o->period_s = strtod(v, &end);
                if ((errno != 0) || (end == v) || (*end != '\0') || !gnc_node_period_ok(o->period_s)) {
                    return bad_option("--period must be a number of seconds in [" PERIOD_RANGE "], got", v);
                }
            } else {
                o->max_cycles = strtoul(v, &end, 10);
                if ((errno != 0) || (end == v) || (*end != '\0') || (v[0] == '-')) {
                    return bad_option("--max-cycles must be a non-negative integer, got", v);
                }
            }
        } else {
            return bad_option("unknown option", a);
        }
    }
    if (modes > 1) {
        return bad_option("--lockstep and --realtime are exclusive", NULL);
    }
    if (o->iface == NULL) {
        return bad_option("--iface is required", NULL);
    }
    return 0;
}

static int install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;  // no SA_RESTART: poll() returns EINTR and the loop sees the flag
    (void)sigemptyset(&sa.sa_mask);
    return ((sigaction(SIGINT, &sa, NULL) == 0) && (sigaction(SIGTERM, &sa, NULL) == 0)) ? 0 : -1;
}

// One GNC cycle: hand over the previous cycle's timing, run, send, measure.
static void run_cycle(const options_t *o, timing_t *t)
{
    static gnc_frame_t out[GNC_NODE_MAX_TX];
    const uint64_t t0 = gnc_clock_now_ns();
    gnc_node_set_timing(&node, t->prev_cycle_s, t->deadline_misses);
    const size_t n = gnc_node_cycle(&node, out, GNC_NODE_MAX_TX);
    for (size_t i = 0U; i < n; i++) {
        (void)gnc_can_send(&can_if, &out[i]);  // failures are counted in can_if.tx_errors
    }
    const uint64_t dt_ns = gnc_clock_now_ns() - t0;
    gnc_cycle_stats_add(&stats, (dt_ns + 500U) / 1000U);
    t->prev_cycle_s = (double)dt_ns * 1e-9;
    if (o->realtime && (t->prev_cycle_s > o->period_s)) {
        t->long_cycles++;
        t->deadline_misses++;
    }
}

// Real time: the first tick since the last cycle moves the next cycle to TICK_DELAY_FRACTION of a
// period after it. Further ticks before that cycle leave it where it is (the node counts them as
// extra), so a ground that sends too fast cannot hold the cycle off.
static void rephase(timing_t *t, uint64_t rx_ns)
{
    if (t->ticked != 0) {
        return;
    }
    const uint64_t first = rx_ns + t->tick_delay_ns;
    if (t->rephasings != 0U) {
        // the move against the nearest expiry of the free-running schedule: the tick's jitter (or,
        // after a pause, the drift of the two clocks)
        const int64_t period = (int64_t)timer.period_ns;
        int64_t shift = (int64_t)(first - timer.next_ns);
        shift = (shift < -(period / 2)) ? (shift + period) : shift;
        const uint64_t mag = (uint64_t)((shift < 0) ? -shift : shift);
        t->phase_shift_max_ns = (mag > t->phase_shift_max_ns) ? mag : t->phase_shift_max_ns;
    }
    if (gnc_timer_rephase(&timer, first) != 0) {
        t->rephase_errors++;
        return;
    }
    t->rephasings++;
    t->ticked = 1;
}

// Drains up to RX_BURST frames; in lockstep each accepted tick runs a cycle at once, in real time it
// phases the timer.
static void drain_socket(const options_t *o, timing_t *t)
{
    for (int i = 0; i < RX_BURST; i++) {
        gnc_frame_t f;
        const int r = gnc_can_recv(&can_if, &f);
        if (r <= 0) {
            return;
        }
        const uint64_t rx_ns = gnc_clock_now_ns();
        if (gnc_node_receive(&node, &f) == GNC_RX_TICK) {
            if (o->realtime) {
                rephase(t, rx_ns);
                continue;
            }
            run_cycle(o, t);
            if ((o->max_cycles != 0U) && (node.counters.cycles >= o->max_cycles)) {
                return;
            }
        }
    }
}

static void on_timer(const options_t *o, timing_t *t)
{
    const int64_t n = gnc_timer_take(&timer);
    if (n <= 0) {
        return;
    }
    if (n > 1) {
        t->overruns += (uint32_t)(n - 1);
        t->deadline_misses += (uint32_t)(n - 1);
    }
    t->ticked = 0;
    run_cycle(o, t);
}

static int loop(const options_t *o, timing_t *t)
{
    struct pollfd p[2] = {{can_if.fd, POLLIN, 0}, {o->realtime ? timer.fd : -1, POLLIN, 0}};
    while (stop_requested == 0) {
        if ((o->max_cycles != 0U) && (node.counters.cycles >= o->max_cycles)) {
            break;
        }
        const int r = poll(p, 2U, 200);  // bounded wait: the stop flag is seen within 0.2 s
        if (r < 0) {
            if (errno == EINTR) {
                continue;
            }
            (void)fprintf(stderr, "gnc_flight: poll failed (errno %d: %s)\n", errno, strerror(errno));
            return 1;
        }
        if ((p[0].revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) {
            (void)fprintf(stderr, "gnc_flight: CAN interface %s failed (went down?)\n", can_if.name);
            return 1;
        }
        if ((p[0].revents & POLLIN) != 0) {
            drain_socket(o, t);
        }
        if ((p[1].revents & POLLIN) != 0) {
            on_timer(o, t);
        }
    }
    return 0;
}

// The counter rejects split by cause and the frames the E2E window counted as lost, by frame ID;
// closes the summary object.
static void print_e2e_detail(const gnc_node_counters_t *c)
{
    (void)printf("\"counter_rejects\":{\"repeated\":%u,\"wrong_sequence\":%u},\"lost\":{\"total\":%u,\"by_id\":{",
                 c->rej_counter_repeated, c->rej_counter_sequence, c->rx_lost_total);
    for (unsigned i = 0U; i < GNC_RX_ICD_IDS; i++) {
        (void)printf("%s\"0x%03X\":%u", (i == 0U) ? "" : ",", GNC_RX_FIRST_ID + i, c->rx_lost[i]);
    }
    (void)printf("}}}\n");
}

static const char *thrusters_name(uint32_t model)
{
    return (model == (uint32_t)GNC_THRUSTERS_IDEAL) ? "ideal" : "nonideal";
}

static void print_summary(const options_t *o, const timing_t *t, const char *why)
{
    gnc_node_counters_t c;
    gnc_node_get_counters(&node, &c);
    (void)printf("{\"mode\":\"%s\",\"iface\":\"%s\",\"period_s\":%.6g,\"exit\":\"%s\",\"cycles\":%u,"
                 "\"tx\":%u,\"rx\":%u,\"rx_accepted\":%u,\"ignored\":%u,\"bad_value\":%u,"
                 "\"rejects\":{\"crc\":%u,\"counter\":%u,\"dlc\":%u,\"stale\":%u,\"unknown_id\":%u},"
                 "\"deadline_misses\":%u,\"timer_overruns\":%u,\"long_cycles\":%u,\"missing_ticks\":%u,"
                 "\"extra_ticks\":%u,\"tx_errors\":%u,\"rx_errors\":%u,\"rx_nonstd\":%u,\"tx_nan\":%u,"
                 "\"tx_saturated\":%u,\"attitude_invalid\":%u,\"start_mode\":\"%s\",\"thrusters\":\"%s\",\"eph_sets\":%u,"
                 "\"eph_partial_dropped\":%u,\"eph_repeats\":%u,\"commands\":%u,\"mission_unavailable\":%u,"
                 "\"tick_delay_s\":%.6g,\"rephasings\":%u,\"rephase_errors\":%u,\"phase_shift_us_max\":%llu,"
                 "\"cycle_us\":{\"p50\":%llu,\"p99\":%llu,\"max\":%llu,\"count\":%u},",
                 o->realtime ? "realtime" : "lockstep", can_if.name, gnc_node_alloc_config(&node)->pwm_period_s, why, c.cycles, can_if.tx_frames,
                 can_if.rx_frames, c.rx_accepted, c.rx_ignored, c.rx_bad_value, c.rej_crc, c.rej_counter, c.rej_dlc,
                 c.rej_stale, c.rej_unknown_id, t->deadline_misses, t->overruns, t->long_cycles, c.missing_ticks,
                 c.extra_ticks, can_if.tx_errors, can_if.rx_errors, can_if.rx_nonstd, c.tx_nan, c.tx_saturated,
                 c.attitude_invalid, (o->start_mode == (uint8_t)GNC_MODE_FINAL) ? "final" : "init",
                 thrusters_name(gnc_node_thrusters(&node)), c.eph_sets,
                 c.eph_partial_dropped, c.eph_repeats, c.commands, c.mission_unavailable, (double)t->tick_delay_ns * 1e-9,
                 t->rephasings, t->rephase_errors, (unsigned long long)((t->phase_shift_max_ns + 500U) / 1000U),
                 (unsigned long long)gnc_cycle_stats_percentile(&stats, 50.0),
                 (unsigned long long)gnc_cycle_stats_percentile(&stats, 99.0), (unsigned long long)stats.max_us,
                 stats.count);
    print_e2e_detail(&c);
    (void)fflush(stdout);
}

int main(int argc, char **argv)
{
    (void)setvbuf(stdout, stdout_buffer, _IOFBF, sizeof stdout_buffer);
    options_t o;
    const int pr = parse(argc, argv, &o);
    if (pr != 0) {
        return (pr == 1) ? 0 : 2;
    }
    // The control period is the PWM period, in lockstep as in real time: every period-dependent
    // field (on-times, attitude and guidance dt, persistence counts) follows --period.
    static gnc_node_config_t cfg;
    if (!gnc_node_default_config_period(&cfg, o.period_s) || !gnc_node_config_set_thrusters(&cfg, o.thrusters)) {
        (void)fprintf(stderr, "gnc_flight: no usable node configuration for period %g s, thrusters %s\n", o.period_s,
                      thrusters_name(o.thrusters));
        return 2;
    }
    if (!gnc_node_init(&node, &cfg)) {
        gnc_node_counters_t c;
        gnc_node_get_counters(&node, &c);
        if (c.config_rejected != 0U) {
            (void)fprintf(stderr, "gnc_flight: the node rejected its configuration (period %g s)\n", o.period_s);
            return 2;
        }
        (void)fprintf(stderr, "gnc_flight: the mission could not be reset (SuiteSparse arena too small)\n");
        return 1;
    }
    if (!gnc_node_set_start_mode(&node, o.start_mode)) {
        (void)fprintf(stderr, "gnc_flight: the node refused start mode %u\n", (unsigned)o.start_mode);
        return 2;
    }
    gnc_cycle_stats_reset(&stats);
    char msg[256];
    if (gnc_can_open(&can_if, o.iface, msg, sizeof msg) != GNC_CAN_OK) {
        (void)fprintf(stderr, "gnc_flight: %s\n", msg);
        return 1;
    }
    if (install_signals() != 0) {
        (void)fprintf(stderr, "gnc_flight: sigaction failed (errno %d: %s)\n", errno, strerror(errno));
        gnc_can_close(&can_if);
        return 1;
    }
    if (o.realtime && (gnc_timer_start(&timer, o.period_s, msg, sizeof msg) != 0)) {
        (void)fprintf(stderr, "gnc_flight: %s\n", msg);
        gnc_can_close(&can_if);
        return 1;
    }
    (void)fprintf(stderr, "gnc_flight: ready on %s (%s, period %g s, start mode %s, thrusters %s, node %zu bytes)\n",
                  o.iface, o.realtime ? "realtime" : "lockstep", o.period_s,
                  (o.start_mode == (uint8_t)GNC_MODE_FINAL) ? "final" : "init", thrusters_name(gnc_node_thrusters(&node)),
                  gnc_node_sizeof());
    timing_t t;
    memset(&t, 0, sizeof t);
    t.tick_delay_ns = o.realtime ? (uint64_t)llround(o.period_s * TICK_DELAY_FRACTION * 1e9) : 0U;
    const int rc = loop(&o, &t);
    print_summary(&o, &t, (rc != 0) ? "error" : ((stop_requested != 0) ? "signal" : "max_cycles"));
    gnc_timer_stop(&timer);
    gnc_can_close(&can_if);
    return rc;
}
