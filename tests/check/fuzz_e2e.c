// Deterministic fuzz of the flight receive path (gnc_rx_frame) and of the node (gnc_node_receive +
// gnc_node_cycle) against the reference model of the ICD rules in e2e_model.c.
//
// Frames come from a seeded generator that mixes in-sequence frames with lost frames (gaps of 1 to
// max_delta + 3), repeats, sender restarts (random counters), bit flips, wrong DLCs, unknown and
// foreign IDs and random bytes. After every frame the receiver's result and all its counters (each
// reject kind, the counter split, lost frames per ID, accepted, ignored, bad values, staleness at
// each cycle) must equal the model's; in the node part every cycle's output frames must carry a
// good CRC and a rolling counter +1 per ID. The receive part cycles the window through 1..7.
// Any difference prints the frame and exits 1. Usage:
//   fuzz_e2e [--seed N] [--frames N] [--node-frames N]
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "e2e_model.h"
#include "gnc/e2e.h"
#include "gnc/node.h"
#include "gnc/rx.h"

#define EPOCH_FRAMES 65536U  // receive part: a fresh receiver and the next window every EPOCH_FRAMES
#define SENSOR_FIRST 1U      // slots 1..6: the sensor frames that must arrive every cycle
#define SENSOR_LAST 6U

typedef struct {
    uint64_t s;
} rng_t;

// splitmix64: small, fast, and the same sequence on every platform.
static uint64_t rng_next(rng_t *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31U);
}

static uint32_t rnd(rng_t *r, uint32_t n)
{
    return (uint32_t)(rng_next(r) % n);
}

// The ground's transmit side, with the last frame of each ID kept for repeats.
typedef struct {
    uint8_t tx[MODEL_IDS];
    gnc_frame_t last[MODEL_IDS];
    bool have_last[MODEL_IDS];
} gen_t;

static gnc_frame_t valid_frame(gen_t *g, rng_t *r, unsigned slot)
{
    gnc_frame_t f;
    f.id = 0x100U + slot;
    f.dlc = 8U;
    for (unsigned i = 0U; i < 7U; i++) {
        f.data[i] = (uint8_t)rng_next(r);
    }
    f.data[6] = (uint8_t)((f.data[6] & 0x0FU) | (uint8_t)(g->tx[slot] << 4U));
    f.data[7] = model_crc(f.id, f.data);
    g->tx[slot] = (uint8_t)((g->tx[slot] + 1U) & 0x0FU);
    g->last[slot] = f;
    g->have_last[slot] = true;
    return f;
}

static gnc_frame_t next_frame(gen_t *g, rng_t *r)
{
    const unsigned slot = rnd(r, MODEL_IDS);
    const uint32_t kind = rnd(r, 100U);
    gnc_frame_t f;
    if (kind < 50U) {
        return valid_frame(g, r, slot);
    }
    if (kind < 62U) {  // a gap: 1..10 frames of this ID lost on the bus
        g->tx[slot] = (uint8_t)((g->tx[slot] + 1U + rnd(r, GNC_E2E_MAX_DELTA_LIMIT + 3U)) & 0x0FU);
        return valid_frame(g, r, slot);
    }
    if (kind < 67U) {
        return g->have_last[slot] ? g->last[slot] : valid_frame(g, r, slot);
    }
    if (kind < 71U) {  // sender restart
        g->tx[slot] = (uint8_t)rnd(r, 16U);
        return valid_frame(g, r, slot);
    }
    if (kind < 79U) {
        f = valid_frame(g, r, slot);
        const uint32_t flips = 1U + rnd(r, 3U);
        for (uint32_t k = 0U; k < flips; k++) {
            const uint32_t bit = rnd(r, 64U);
            f.data[bit / 8U] = (uint8_t)(f.data[bit / 8U] ^ (1U << (bit % 8U)));
        }
        return f;
    }
    if (kind < 84U) {
        f = valid_frame(g, r, slot);
        f.dlc = (uint8_t)rnd(r, 16U);
        if (f.dlc == 8U) {
            f.dlc = 9U;
        }
        return f;
    }
    f = valid_frame(g, r, slot);
    if (kind < 89U) {
        f.id = 0x100U + MODEL_IDS + rnd(r, 0x100U - MODEL_IDS);  // in the block, not in the ICD
    } else if (kind < 94U) {
        f.id = rnd(r, 0x700U);  // anywhere outside the block
        f.id = (f.id < 0x100U) ? f.id : (f.id + 0x100U);
    } else {
        for (unsigned i = 0U; i < 8U; i++) {
            f.data[i] = (uint8_t)rng_next(r);
        }
    }
    return f;
}

// Counters compared after every frame (the same layout for the flight and the model).
enum { C_FRAMES, C_ACCEPTED, C_IGNORED, C_BAD_VALUE, C_UNKNOWN, C_DLC, C_CRC, C_COUNTER, C_REPEATED, C_WRONG,
       C_STALE, C_LOST_TOTAL, C_LOST0, C_COUNT = C_LOST0 + MODEL_IDS };
typedef uint32_t counts_t[C_COUNT];

static void rx_counts(const gnc_rx_t *rx, counts_t c)
{
    c[C_FRAMES] = rx->frames;
    c[C_ACCEPTED] = rx->accepted;
    c[C_IGNORED] = rx->ignored;
    c[C_BAD_VALUE] = rx->bad_value;
    c[C_UNKNOWN] = rx->rejects.unknown_id;
    c[C_DLC] = rx->rejects.dlc;
    c[C_CRC] = rx->rejects.crc;
    c[C_COUNTER] = rx->rejects.counter;
    c[C_REPEATED] = rx->counter_repeated;
    c[C_WRONG] = rx->counter_wrong_sequence;
    c[C_STALE] = rx->rejects.stale;
    c[C_LOST_TOTAL] = rx->lost_total;
    for (unsigned i = 0U; i < MODEL_IDS; i++) {
        c[C_LOST0 + i] = rx->lost[i];
    }
}

static void node_counts(const gnc_node_t *node, counts_t c)
{
    gnc_node_counters_t n;
    gnc_node_get_counters(node, &n);
    c[C_FRAMES] = n.rx_frames;
    c[C_ACCEPTED] = n.rx_accepted;
    c[C_IGNORED] = n.rx_ignored;
    c[C_BAD_VALUE] = n.rx_bad_value;
    c[C_UNKNOWN] = n.rej_unknown_id;
    c[C_DLC] = n.rej_dlc;
    c[C_CRC] = n.rej_crc;
    c[C_COUNTER] = n.rej_counter;
    c[C_REPEATED] = n.rej_counter_repeated;
    c[C_WRONG] = n.rej_counter_sequence;
    c[C_STALE] = n.rej_stale;
    c[C_LOST_TOTAL] = n.rx_lost_total;
    for (unsigned i = 0U; i < MODEL_IDS; i++) {
        c[C_LOST0 + i] = n.rx_lost[i];
    }
}

// The model's side: its counters and the freshness of the sensor kinds since the last cycle.
typedef struct {
    model_rx_t rx;
    counts_t c;
    bool fresh[MODEL_IDS];
    uint64_t verdicts[MODEL_VERDICTS];
} model_t;

static void model_start(model_t *m, unsigned max_delta)
{
    model_reset(&m->rx, max_delta);
    memset(m->c, 0, sizeof m->c);
    memset(m->fresh, 0, sizeof m->fresh);
}

// Applies one frame to the model; returns the receiver result the ICD requires.
static gnc_rx_result_t model_apply(model_t *m, const gnc_frame_t *f)
{
    unsigned lost = 0U;
    const model_verdict_t v = model_frame(&m->rx, f->id, f->dlc, f->data, &lost);
    m->verdicts[v]++;
    m->c[C_FRAMES]++;
    switch (v) {
    case MODEL_IGNORED: m->c[C_IGNORED]++; return GNC_RX_IGNORED;
    case MODEL_UNKNOWN_ID: m->c[C_UNKNOWN]++; return GNC_RX_REJECTED;
    case MODEL_DLC: m->c[C_DLC]++; return GNC_RX_REJECTED;
    case MODEL_CRC: m->c[C_CRC]++; return GNC_RX_REJECTED;
    case MODEL_REPEATED: m->c[C_COUNTER]++; m->c[C_REPEATED]++; return GNC_RX_REJECTED;
    case MODEL_WRONG_SEQUENCE: m->c[C_COUNTER]++; m->c[C_WRONG]++; return GNC_RX_REJECTED;
    default: break;
    }
    const unsigned slot = f->id - 0x100U;
    m->c[C_LOST_TOTAL] += lost;
    m->c[C_LOST0 + slot] += lost;
    if (v == MODEL_BAD_VALUE) {
        m->c[C_BAD_VALUE]++;
        return GNC_RX_REJECTED;
    }
    m->c[C_ACCEPTED]++;
    m->fresh[slot] = true;
    return (slot == 0U) ? GNC_RX_TICK : GNC_RX_ACCEPTED;
}

// A cycle starts: every sensor kind not received since the previous one is stale once.
static void model_cycle(model_t *m)
{
    for (unsigned s = SENSOR_FIRST; s <= SENSOR_LAST; s++) {
        if (!m->fresh[s]) {
            m->c[C_STALE]++;
        }
    }
    memset(m->fresh, 0, sizeof m->fresh);
}

static const char *const COUNT_NAMES[C_LOST0] = {"frames", "accepted", "ignored", "bad_value", "unknown_id", "dlc",
                                                 "crc", "counter", "repeated", "wrong_sequence", "stale", "lost_total"};

static int mismatch(const char *part, uint64_t n, const gnc_frame_t *f, const char *what, uint32_t got, uint32_t want)
{
    fprintf(stderr, "fuzz_e2e: %s frame %" PRIu64 " id 0x%03" PRIX32 " dlc %u data", part, n, f->id, f->dlc);
    for (unsigned i = 0U; i < 8U; i++) {
        fprintf(stderr, " %02X", f->data[i]);
    }
    fprintf(stderr, ": %s is %" PRIu32 ", the model says %" PRIu32 "\n", what, got, want);
    return 1;
}

static int compare(const char *part, uint64_t n, const gnc_frame_t *f, const counts_t got, const counts_t want)
{
    for (unsigned i = 0U; i < (unsigned)C_COUNT; i++) {
        if (got[i] != want[i]) {
            char name[32];
            if (i < (unsigned)C_LOST0) {
                (void)snprintf(name, sizeof name, "%s", COUNT_NAMES[i]);
            } else {
                (void)snprintf(name, sizeof name, "lost[0x%03X]", 0x100U + i - (unsigned)C_LOST0);
            }
            return mismatch(part, n, f, name, got[i], want[i]);
        }
    }
    return 0;
}

static uint64_t fnv(uint64_t h, const uint8_t *p, size_t n)
{
    for (size_t i = 0U; i < n; i++) {
        h = (h ^ p[i]) * 0x100000001B3ULL;
    }
    return h;
}

static int fuzz_rx(rng_t *r, uint64_t frames, model_t *m, uint64_t *digest)
{
    static gnc_rx_t rx;
    gen_t g;
    memset(&g, 0, sizeof g);
    counts_t got;
    for (uint64_t n = 0U; n < frames; n++) {
        if ((n % EPOCH_FRAMES) == 0U) {
            const unsigned window = 1U + (unsigned)((n / EPOCH_FRAMES) % GNC_E2E_MAX_DELTA_LIMIT);
            gnc_rx_reset(&rx);
            if (!gnc_rx_set_max_delta(&rx, (uint8_t)window)) {
                fprintf(stderr, "fuzz_e2e: window %u refused\n", window);
                return 1;
            }
            model_start(m, window);
        }
        const gnc_frame_t f = next_frame(&g, r);
        const gnc_rx_result_t want = model_apply(m, &f);
        const gnc_rx_result_t res = gnc_rx_frame(&rx, &f);
        *digest = fnv(*digest, (const uint8_t *)&res, sizeof res);
        if (res != want) {
            return mismatch("rx", n, &f, "result", (uint32_t)res, (uint32_t)want);
        }
        if (res == GNC_RX_TICK) {
            gnc_meas_t meas;
            gnc_rx_snapshot(&rx, &meas);
            model_cycle(m);
        }
        rx_counts(&rx, got);
        if (compare("rx", n, &f, got, m->c) != 0) {
            return 1;
        }
    }
    return 0;
}

// The node's output frames: 8 bytes, in the flight->ground block, good CRC, counter +1 per ID.
static int check_outputs(uint64_t n, const gnc_frame_t *out, size_t count, int tx_counter[256])
{
    for (size_t i = 0U; i < count; i++) {
        const gnc_frame_t *o = &out[i];
        if ((o->id < 0x200U) || (o->id > 0x2FFU) || (o->dlc != 8U)) {
            return mismatch("node output", n, o, "id/dlc", o->id, 0x200U);
        }
        if (model_crc(o->id, o->data) != o->data[7]) {
            return mismatch("node output", n, o, "crc", o->data[7], model_crc(o->id, o->data));
        }
        const int c = o->data[6] >> 4;
        int *last = &tx_counter[o->id - 0x200U];
        if ((*last >= 0) && (c != ((*last + 1) % 16))) {
            return mismatch("node output", n, o, "counter", (uint32_t)c, (uint32_t)((*last + 1) % 16));
        }
        *last = c;
    }
    if (out[count - 1U].id != 0x200U) {
        return mismatch("node output", n, &out[count - 1U], "last frame id (GNC_STATUS)", out[count - 1U].id, 0x200U);
    }
    return 0;
}

static int fuzz_node(rng_t *r, uint64_t frames, model_t *m, uint64_t *digest, uint64_t *cycles)
{
    static gnc_node_t node;
    if (!gnc_node_init(&node, NULL)) {
        fprintf(stderr, "fuzz_e2e: gnc_node_init failed\n");
        return 1;
    }
    model_start(m, GNC_E2E_MAX_DELTA);
    gen_t g;
    memset(&g, 0, sizeof g);
    int tx_counter[256];
    for (unsigned i = 0U; i < 256U; i++) {
        tx_counter[i] = -1;
    }
    counts_t got;
    gnc_frame_t out[GNC_NODE_MAX_TX];
    for (uint64_t n = 0U; n < frames; n++) {
        const gnc_frame_t f = next_frame(&g, r);
        const gnc_rx_result_t want = model_apply(m, &f);
        const gnc_rx_result_t res = gnc_node_receive(&node, &f);
        if (res != want) {
            return mismatch("node", n, &f, "result", (uint32_t)res, (uint32_t)want);
        }
        if (res == GNC_RX_TICK) {
            const size_t k = gnc_node_cycle(&node, out, GNC_NODE_MAX_TX);
            model_cycle(m);
            (*cycles)++;
            if (k != GNC_NODE_MAX_TX) {
                return mismatch("node", n, &f, "frames out", (uint32_t)k, GNC_NODE_MAX_TX);
            }
            if (check_outputs(n, out, k, tx_counter) != 0) {
                return 1;
            }
            *digest = fnv(*digest, (const uint8_t *)out, sizeof out);
        }
        node_counts(&node, got);
        if (compare("node", n, &f, got, m->c) != 0) {
            return 1;
        }
    }
    return 0;
}

static int parse_u64(const char *s, uint64_t *v)
{
    char *end = NULL;
    const unsigned long long x = strtoull(s, &end, 0);
    if ((end == s) || (*end != '\0')) {
        return 1;
    }
    *v = (uint64_t)x;
    return 0;
}

int main(int argc, char **argv)
{
    uint64_t seed = 20260101U;
    uint64_t frames = 1000000U;
    uint64_t node_frames = 1000000U;
    for (int i = 1; i < argc; i++) {
        uint64_t *dst = NULL;
        if (strcmp(argv[i], "--seed") == 0) {
            dst = &seed;
        } else if (strcmp(argv[i], "--frames") == 0) {
            dst = &frames;
        } else if (strcmp(argv[i], "--node-frames") == 0) {
            dst = &node_frames;
        }
        if ((dst == NULL) || (i + 1 >= argc) || (parse_u64(argv[i + 1], dst) != 0)) {
            fprintf(stderr, "usage: fuzz_e2e [--seed N] [--frames N] [--node-frames N]\n");
            return 2;
        }
        i++;
    }
    // ID 0x3132 and "3456789" make the bytes "123456789": the CRC's published check value.
    const uint8_t check[8] = {'3', '4', '5', '6', '7', '8', '9', 0};
    if (model_crc(0x3132U, check) != 0x4BU) {
        fprintf(stderr, "fuzz_e2e: the model's CRC-8/SAE-J1850 fails its check value\n");
        return 1;
    }
    rng_t r = {seed};
    static model_t m;
    uint64_t digest = 0xCBF29CE484222325ULL;
    uint64_t cycles = 0U;
    if (fuzz_rx(&r, frames, &m, &digest) != 0) {
        return 1;
    }
    const model_t rx_part = m;
    if (fuzz_node(&r, node_frames, &m, &digest, &cycles) != 0) {
        return 1;
    }
    printf("fuzz_e2e: seed %" PRIu64 ": %" PRIu64 " receiver frames (windows 1..%u) and %" PRIu64
           " node frames (%" PRIu64 " cycles) agree with the model; digest %016" PRIx64 "\n",
           seed, frames, GNC_E2E_MAX_DELTA_LIMIT, node_frames, cycles, digest);
    printf("fuzz_e2e: verdicts");
    for (unsigned v = 0U; v < (unsigned)MODEL_VERDICTS; v++) {
        printf(" %s %" PRIu64, model_verdict_name((model_verdict_t)v), m.verdicts[v]);
    }
    printf("; lost frames in the last receiver epoch %" PRIu32 ", in the node %" PRIu32 "\n",
           rx_part.c[C_LOST_TOTAL], m.c[C_LOST_TOTAL]);
    return 0;
}
