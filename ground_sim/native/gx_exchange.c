/// @file gx_exchange.c
/// The ground's half of a SIL cycle (gx_exchange.h). Every rule here mirrors ground_sim.codec /
/// ground_sim.icd.Icd.check line for line; the comments name the Python they mirror.
#include "gx_exchange.h"

#include <math.h>
#include <string.h>

#define GX_FLIGHT_FIRST 0x200U   // ICD block flight -> ground (ground_sim.icd.FLIGHT_TO_GROUND)
#define GX_FLIGHT_LAST 0x2FFU
#define GX_FRAME_BYTES 8U
#define GX_COUNTER_MODULUS 16U
#define GX_RAW_LIMIT 4.0e18      // |raw| an int64 holds with margin (uplink bounds are checked against it)

size_t gx_sizeof(void) { return sizeof(gx_t); }

int gx_init(gx_t *gx, const uint8_t *crc_table, void *node, gx_receive_fn receive, gx_cycle_fn cycle,
            uint32_t max_delta)
{
    if (gx == NULL || crc_table == NULL || node == NULL || receive == NULL || cycle == NULL ||
        max_delta < 1U || max_delta > GX_COUNTER_MODULUS / 2U - 1U) {
        return -1;
    }
    memset(gx, 0, sizeof(*gx));
    memcpy(gx->crc_table, crc_table, sizeof(gx->crc_table));
    gx->node = node;
    gx->receive = receive;
    gx->cycle = cycle;
    gx->max_delta = (uint8_t)max_delta;
    for (size_t i = 0; i < 256U; i++) {
        gx->by_id[i] = -1;
    }
    gx->status_message = -1;
    return 0;
}

int gx_add_signal(gx_t *gx, uint32_t start, uint32_t length, uint32_t is_signed, uint32_t kind, double scale,
                  double offset, double lo, double hi)
{
    if (gx == NULL || gx->n_signals >= GX_MAX_SIGNALS || length < 1U || length > GX_SIGNAL_BITS_MAX ||
        start + length > 64U ||
        kind > (uint32_t)GX_LINEAR || !isfinite(scale) || scale == 0.0 || !isfinite(offset) || isnan(lo) ||
        isnan(hi)) {
        return -1;
    }
    gx_signal_t *s = &gx->signal[gx->n_signals];
    s->start = (uint8_t)start;
    s->length = (uint8_t)length;
    s->is_signed = (uint8_t)(is_signed != 0U);
    s->kind = (uint8_t)kind;
    s->scale = scale;
    s->offset = offset;
    s->lo = lo;
    s->hi = hi;
    return (int)gx->n_signals++;
}

/// An uplink signal's saturated values must scale into an int64 (Python's integers have no limit).
static int gx_bounded(const gx_signal_t *s)
{
    if (!isfinite(s->lo) || !isfinite(s->hi)) {
        return 0;
    }
    const double a = s->kind == (uint8_t)GX_IDENTITY ? s->lo : (s->lo - s->offset) / s->scale;
    const double b = s->kind == (uint8_t)GX_IDENTITY ? s->hi : (s->hi - s->offset) / s->scale;
    return fabs(a) < GX_RAW_LIMIT && fabs(b) < GX_RAW_LIMIT;
}

int gx_add_message(gx_t *gx, uint32_t frame_id, uint32_t count, uint32_t crc_register, uint32_t counter_start)
{
    if (gx == NULL || gx->n_messages >= GX_MAX_MESSAGES || count > gx->n_signals || crc_register > 0xFFU ||
        counter_start + 4U > 64U || frame_id > 0x7FFU) {
        return -1;
    }
    const uint16_t first = (uint16_t)(gx->n_signals - count);
    const int downlink = frame_id >= GX_FLIGHT_FIRST && frame_id <= GX_FLIGHT_LAST;
    for (uint32_t i = 0; i < count && !downlink; i++) {
        if (!gx_bounded(&gx->signal[first + i])) {
            return -1;
        }
    }
    gx_message_t *m = &gx->message[gx->n_messages];
    m->frame_id = frame_id;
    m->first = first;
    m->count = (uint16_t)count;
    m->crc_register = (uint8_t)crc_register;
    m->counter_start = (uint8_t)counter_start;
    m->tx_counter = (uint8_t)(GX_COUNTER_MODULUS - 1U);
    m->rx_last = -1;
    if (downlink) {
        gx->by_id[frame_id - GX_FLIGHT_FIRST] = (int16_t)gx->n_messages;
    }
    return (int)gx->n_messages++;
}

int gx_set_status(gx_t *gx, uint32_t message, uint32_t cycle_signal, uint32_t cycle_bits)
{
    if (gx == NULL || message >= gx->n_messages || cycle_bits < 1U || cycle_bits > 32U) {
        return -1;
    }
    const gx_message_t *m = &gx->message[message];
    if (cycle_signal < m->first || cycle_signal >= (uint32_t)m->first + m->count) {
        return -1;
    }
    gx->status_message = (int16_t)message;
    gx->status_cycle_signal = (uint16_t)cycle_signal;
    gx->status_cycle_mask = cycle_bits == 32U ? 0xFFFFFFFFU : (uint32_t)((1UL << cycle_bits) - 1UL);
    return 0;
}

static uint64_t gx_mask(uint8_t length) { return length >= 64U ? ~(uint64_t)0 : (((uint64_t)1 << length) - 1U); }

/// CRC-8/SAE-J1850 register over bytes 0..6 of the frame from the ID's register (ground_sim.codec).
static uint8_t gx_crc(const gx_t *gx, uint8_t reg, uint64_t x)
{
    uint8_t c = reg;
    for (unsigned i = 0; i < 7U; i++) {
        c = gx->crc_table[(uint8_t)(c ^ (uint8_t)(x >> (8U * i)))];
    }
    return (uint8_t)(c ^ 0xFFU);
}

/// Saturate, scale and round one finite value (codec._generate's encode_<message>: min(max(v, lo), hi)
/// then round((v - offset) / scale), Python's round being half to even like nearbyint).
static uint64_t gx_encode_value(const gx_signal_t *s, double v)
{
    double x = v;
    if (s->lo > x) {   // Python max(x, lo): x unless lo > x
        x = s->lo;
    }
    if (s->hi < x) {   // Python min(x, hi): x unless hi < x
        x = s->hi;
    }
    const double r = s->kind == (uint8_t)GX_IDENTITY ? nearbyint(x) : nearbyint((x - s->offset) / s->scale);
    const int64_t raw = (int64_t)r;   // |r| < GX_RAW_LIMIT: gx_bounded at gx_add_message
    return ((uint64_t)raw & gx_mask(s->length)) << s->start;
}

/// Decode one signal (codec._generate's unpack_<message>: sign extension, raw * scale + offset).
static double gx_decode_value(const gx_signal_t *s, uint64_t x)
{
    const uint64_t mask = gx_mask(s->length);
    uint64_t raw = (x >> s->start) & mask;
    int64_t v;
    if (s->is_signed != 0U && s->length < 64U) {
        const uint64_t half = (uint64_t)1 << (s->length - 1U);
        v = (int64_t)(raw ^ half) - (int64_t)half;
    } else {
        v = (int64_t)raw;
    }
    return s->kind == (uint8_t)GX_IDENTITY ? (double)v : (double)v * s->scale + s->offset;
}

static const char GX_HEX[] = "0123456789ABCDEF";

/// "<head>ID#DATA\n" as canlog.CanLog writes it ("%03X" for the ID, upper-case hex bytes).
static void gx_log_frame(gx_t *gx, const char *head, size_t head_len, uint32_t id, const uint8_t *data,
                         size_t len)
{
    char *p = gx->log + gx->log_len;
    memcpy(p, head, head_len);
    p += head_len;
    unsigned digits = 3U;
    while (digits < 8U && (id >> (4U * digits)) != 0U) {
        digits++;
    }
    for (unsigned d = digits; d > 0U; d--) {
        *p++ = GX_HEX[(id >> (4U * (d - 1U))) & 0xFU];
    }
    *p++ = '#';
    for (size_t i = 0; i < len; i++) {
        *p++ = GX_HEX[data[i] >> 4];
        *p++ = GX_HEX[data[i] & 0xFU];
    }
    *p++ = '\n';
    gx->log_len = (size_t)(p - gx->log);
}

/// One received frame through Icd.check's rules; decoded into values[] if accepted. Returns 1 if taken.
static int gx_take(gx_t *gx, const gnc_frame_t *f, double *values, uint8_t *got)
{
    if (f->id < GX_FLIGHT_FIRST || f->id > GX_FLIGHT_LAST) {
        return 0;   // not ours: ignored, not counted
    }
    const int16_t idx = gx->by_id[f->id - GX_FLIGHT_FIRST];
    if (idx < 0) {
        gx->counts.unknown_id++;
        return 0;
    }
    if ((f->dlc < GX_FRAME_BYTES ? f->dlc : GX_FRAME_BYTES) != GX_FRAME_BYTES) {
        gx->counts.dlc++;
        return 0;
    }
    uint64_t x = 0;
    for (unsigned i = 0; i < GX_FRAME_BYTES; i++) {
        x |= (uint64_t)f->data[i] << (8U * i);
    }
    gx_message_t *m = &gx->message[idx];
    if (gx_crc(gx, m->crc_register, x) != (uint8_t)(x >> 56)) {
        gx->counts.crc++;
        return 0;
    }
    const int ctr = (int)((x >> m->counter_start) & 0xFU);
    if (m->rx_last >= 0) {
        const int delta = (ctr - m->rx_last + (int)GX_COUNTER_MODULUS) % (int)GX_COUNTER_MODULUS;
        if (delta == 0) {   // counter_verdict "repeated": rejected, the reference stays
            gx->counts.counter++;
            gx->counts.counter_repeated++;
            return 0;
        }
        m->rx_last = (int8_t)ctr;
        if (delta > (int)gx->max_delta) {   // "wrong_sequence": rejected, the new reference
            gx->counts.counter++;
            gx->counts.counter_wrong_sequence++;
            return 0;
        }
        m->lost += (uint32_t)(delta - 1);
    } else {
        m->rx_last = (int8_t)ctr;   // the first frame of an ID synchronises the receiver
    }
    for (uint16_t i = 0; i < m->count; i++) {
        const uint16_t s = (uint16_t)(m->first + i);
        values[s] = gx_decode_value(&gx->signal[s], x);
    }
    got[idx] = 1U;
    return 1;
}

static int gx_run(gx_t *gx, uint32_t k, const uint16_t *send, size_t n, const double *up, double *values,
                  uint8_t *got, const char *head, size_t head_len)
{
    gx->log_len = 0;
    if (n > GX_MAX_SEND || head_len > GX_HEAD_MAX || gx->status_message < 0) {
        return (int)GX_BAD_REQUEST;
    }
    // Every value checked before anything is sent or counted (Icd.encode refuses a frame whole).
    size_t v = 0;
    for (size_t i = 0; i < n; i++) {
        if (send[i] >= gx->n_messages) {
            return (int)GX_BAD_REQUEST;
        }
        const gx_message_t *m = &gx->message[send[i]];
        for (uint16_t j = 0; j < m->count; j++, v++) {
            if (!isfinite(up[v])) {
                return (int)GX_NONFINITE;
            }
        }
    }
    gnc_frame_t frames[GX_MAX_SEND];
    v = 0;
    for (size_t i = 0; i < n; i++) {
        gx_message_t *m = &gx->message[send[i]];
        uint64_t x = 0;
        for (uint16_t j = 0; j < m->count; j++, v++) {
            x |= gx_encode_value(&gx->signal[m->first + j], up[v]);
        }
        m->tx_counter = (uint8_t)((m->tx_counter + 1U) & 0xFU);
        x |= (uint64_t)m->tx_counter << m->counter_start;
        x |= (uint64_t)gx_crc(gx, m->crc_register, x) << 56;
        frames[i].id = m->frame_id;
        frames[i].dlc = (uint8_t)GX_FRAME_BYTES;
        for (unsigned b = 0; b < GX_FRAME_BYTES; b++) {
            frames[i].data[b] = (uint8_t)(x >> (8U * b));
        }
        gx_log_frame(gx, head, head_len, frames[i].id, frames[i].data, GX_FRAME_BYTES);   // logged as sent
    }
    for (size_t i = 0; i < n; i++) {
        gx->counts.tx++;
        if (gx->receive(gx->node, &frames[i]) == 1) {   // GNC_RX_TICK: the flight runs one cycle
            // what is still queued stays first (SilLink's deque), the new cycle's frames after it
            const size_t left = gx->out_n - gx->out_next;
            memmove(gx->out, gx->out + gx->out_next, left * sizeof(gnc_frame_t));
            gx->out_next = 0;
            gx->out_n = left;
            if (GX_MAX_OUT - left < 16U) {
                return (int)GX_OUT_OVERFLOW;
            }
            const size_t cap = GX_MAX_OUT - left;
            const size_t got_n = gx->cycle(gx->node, gx->out + left, cap);
            if (got_n > cap) {   // a node that claims more than it was given room for
                return (int)GX_OUT_OVERFLOW;
            }
            gx->out_n += got_n;
        }
    }
    memset(got, 0, gx->n_messages);
    const uint32_t want = k & gx->status_cycle_mask;
    while (gx->out_next < gx->out_n) {
        const gnc_frame_t *f = &gx->out[gx->out_next++];
        gx->counts.rx++;
        const size_t len = f->dlc < GX_FRAME_BYTES ? f->dlc : GX_FRAME_BYTES;
        gx_log_frame(gx, head, head_len, f->id, f->data, len);
        if (gx_take(gx, f, values, got) != 0 && got[gx->status_message] != 0U) {
            if ((uint32_t)values[gx->status_cycle_signal] == want) {
                return (int)GX_STATUS_OK;
            }
            got[gx->status_message] = 0U;   // a status of an older cycle: keep waiting for ours
        }
    }
    gx->out_next = gx->out_n = 0;
    return (int)GX_NO_STATUS;
}

int gx_exchange(gx_t *gx, uint32_t k, const uint16_t *send, size_t n, const double *up, double *values,
                uint8_t *got, const char *head, size_t head_len, size_t *log_len)
{
    const int rc = gx_run(gx, k, send, n, up, values, got, head, head_len);
    *log_len = gx->log_len;
    return rc;
}

int gx_receive(gx_t *gx, const gnc_frame_t *frame, double *values, uint8_t *got)
{
    return gx_take(gx, frame, values, got);
}

void gx_counts(const gx_t *gx, gx_counts_t *out) { *out = gx->counts; }

uint32_t gx_lost(const gx_t *gx, uint32_t message)
{
    return message < gx->n_messages ? gx->message[message].lost : 0U;
}

const char *gx_log(const gx_t *gx) { return gx->log; }

void gx_limits(uint32_t *signals, uint32_t *messages, uint32_t *send)
{
    *signals = GX_MAX_SIGNALS;
    *messages = GX_MAX_MESSAGES;
    *send = GX_MAX_SEND;
}
