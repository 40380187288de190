// socketcand_bridge: the guest end of the HIL bus when the simulator runs on the host.
//
//   socketcand_bridge --iface vcan0 --port vm.can [--log-port vm.canlog] [--batch-end ID] -- PROGRAM ARGS...
//
// Runs inside the micro-VM (statically linked: no ld.so work under TCG emulation). It carries CAN
// frames between a SocketCAN interface and a virtio-serial port whose host end is a TCP socket, in
// the socketcand protocol (raw mode), so the host's python-can opens it with its own `socketcand`
// interface:
//   bridge -> host   < hi >   < ok >   < frame ID SEC.USEC DATA >   < error TEXT >
//   host -> bridge   < open IFACE >   < rawmode >   < send ID LEN B0 B1 ... >
// ID is hex (3 digits: standard, 8: extended), LEN a hex digit, DATA hex bytes.
//
// Order of a run: wait for the host to connect (a write to a virtio-serial port blocks until the
// host end is open), greet, accept `open` and `rawmode`, then start PROGRAM (the flight process;
// it inherits stdout and stderr) and bridge. Every wake-up drains the CAN socket completely and
// sends what it read to the host in one write, so a flight cycle's frames cross as one batch.
// With --batch-end ID (hex; the ground's tick, which ends each of its batches), the host's frames
// are held until a frame with that ID arrives, or the host has sent nothing for HOLD_MS, and then
// go onto the bus together (one sendmmsg).
//
// Why batches: under TCG a switch between two guest processes costs about a millisecond (the
// emulated TLB and jump caches are flushed with every address-space change), far more than the
// frames themselves. The bridge and PROGRAM both run SCHED_BATCH (PROGRAM inherits it), so neither
// preempts the other on a wake-up: per lockstep cycle the vCPU switches bridge -> flight once
// (after the ground's batch) and flight -> bridge once (after the flight's), instead of once or
// twice per frame.
// When the host closes the connection the bridge sends SIGTERM to PROGRAM, keeps logging the bus
// until PROGRAM has exited (SIGKILL after 10 s) and exits with PROGRAM's status (128+N: signal N).
// If PROGRAM exits first, the bridge stops at once with its status.
//
// Bus log (--log-port): every frame on the interface, the host's as they reached the bus
// (CAN_RAW_RECV_OWN_MSGS) and the flight's, with the kernel's receive time, in `candump -L`
// format: "(SEC.USEC) IFACE ID#DATA". It is written in large blocks; nothing is dropped (the
// receive buffer is enlarged, and reads block on nothing but the host).
// Exit 3: bad options, 4: set-up failed (interface, ports, protocol), 5: a run-time I/O error.
#define _GNU_SOURCE 1

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define RX_BATCH 64                  // frames per recvmmsg call
#define HOST_BUF (256U * 1024U)      // bridge -> host batch
#define LOG_BUF (1024U * 1024U)      // bus log block
#define LOG_FLUSH (768U * 1024U)     // write the log block once it holds this much
#define CMD_BUF (64U * 1024U)        // host -> bridge bytes not yet parsed
#define TX_BATCH 256                 // frames per sendmmsg call
#define MAX_CMD 256                  // longest socketcand command accepted
#define STOP_GRACE_MS 10000          // SIGTERM -> SIGKILL
#define YIELD_ROUNDS 32              // bound on the yields that gather one batch for the host
#define HOLD_MS 5                    // host frames wait at most this long for the batch end

typedef struct {
    const char *iface;
    const char *port;
    const char *log_port;
    long batch_end;  // CAN ID that ends a batch of host frames; -1: none
    char **argv;     // PROGRAM ARGS..., NULL-terminated
} options_t;

typedef struct {
    unsigned long to_bus;     // frames from the host put on the bus
    unsigned long to_host;    // frames from the bus sent to the host
    unsigned long logged;     // lines in the bus log
    unsigned long bad_cmds;   // host commands not understood
    unsigned long tx_retries; // ENOBUFS waits on the CAN socket
} counts_t;

static int can_fd = -1;
static int port_fd = -1;
static int log_fd = -1;
static char ifname[IFNAMSIZ];
static counts_t counts;
static char host_buf[HOST_BUF];
static size_t host_len;
static char log_buf[LOG_BUF];
static size_t log_len;
static char cmd_buf[CMD_BUF];
static size_t cmd_len;
static struct can_frame tx_frames[TX_BATCH];
static size_t tx_count;
static long batch_end = -1;
static long long hold_since_ms;  // when the oldest held host frame came in

static void say(const char *fmt, ...)
{
    char line[512];
    va_list ap;
    va_start(ap, fmt);
    (void)vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    (void)fprintf(stderr, "socketcand_bridge: %s\n", line);
}

static int usage(void)
{
    (void)fprintf(stderr, "usage: socketcand_bridge --iface NAME --port VIRTIO_PORT_NAME [--log-port VIRTIO_PORT_NAME]"
                          " [--batch-end HEX_ID] -- PROGRAM ARGS...\n");
    return 3;
}

static int parse(int argc, char **argv, options_t *o)
{
    memset(o, 0, sizeof *o);
    o->batch_end = -1;
    int i = 1;
    for (; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--") == 0) {
            i++;
            break;
        }
        if ((i + 1) >= argc) {
            return -1;
        }
        if (strcmp(a, "--iface") == 0) {
            o->iface = argv[++i];
        } else if (strcmp(a, "--port") == 0) {
            o->port = argv[++i];
        } else if (strcmp(a, "--log-port") == 0) {
            o->log_port = argv[++i];
        } else if (strcmp(a, "--batch-end") == 0) {
            char *end = NULL;
            const char *v = argv[++i];
            o->batch_end = strtol(v, &end, 16);
            if ((end == v) || (*end != '\0') || (o->batch_end < 0) || (o->batch_end > (long)CAN_EFF_MASK)) {
                say("--batch-end wants a hex CAN ID, got %s", v);
                return -1;
            }
        } else {
            say("unknown option %s", a);
            return -1;
        }
    }
    if ((o->iface == NULL) || (o->port == NULL) || (i >= argc) || (strlen(o->iface) >= IFNAMSIZ)) {
        return -1;
    }
    o->argv = &argv[i];
    return 0;
}

// write() all of buf; 0 or -1 with errno (EPIPE: the host end closed).
// The ports are non-blocking once the host is connected: a blocking write to a virtio-serial port
// makes the guest kernel spin until QEMU has taken the buffer, and under TCG on a loaded host that
// spin takes the vCPU for milliseconds. Waiting in poll() instead lets the guest run meanwhile.
static int write_all(int fd, const char *buf, size_t len)
{
    while (len > 0U) {
        const ssize_t n = write(fd, buf, len);
        if (n < 0) {
            if (errno == EINTR) {
                continue;
            }
            if (errno == EAGAIN) {
                struct pollfd p = {fd, POLLOUT, 0};
                if ((poll(&p, 1U, 1000) > 0) && ((p.revents & (POLLHUP | POLLERR)) != 0) &&
                    ((p.revents & POLLOUT) == 0)) {
                    errno = EPIPE;
                    return -1;
                }
                continue;
            }
            return -1;
        }
        buf += n;
        len -= (size_t)n;
    }
    return 0;
}

// The /dev node of the virtio-serial port called `name` (the guest has no udev for /dev/virtio-ports).
static int open_port(const char *name, int flags)
{
    for (int attempt = 0; attempt < 200; attempt++) {  // ports are announced asynchronously: <= 2 s
        DIR *d = opendir("/sys/class/virtio-ports");
        if (d != NULL) {
            const struct dirent *e;
            while ((e = readdir(d)) != NULL) {
                if (e->d_name[0] == '.') {
                    continue;
                }
                char path[300];
                char got[128];
                (void)snprintf(path, sizeof path, "/sys/class/virtio-ports/%s/name", e->d_name);
                FILE *f = fopen(path, "r");
                if (f == NULL) {
                    continue;
                }
                const int ok = (fgets(got, sizeof got, f) != NULL);
                (void)fclose(f);
                got[strcspn(got, "\n")] = '\0';
                if (ok && (strcmp(got, name) == 0)) {
                    (void)snprintf(path, sizeof path, "/dev/%s", e->d_name);
                    (void)closedir(d);
                    const int fd = open(path, flags | O_CLOEXEC);
                    if (fd < 0) {
                        say("cannot open %s (port %s): %s", path, name, strerror(errno));
                    }
                    return fd;
                }
            }
            (void)closedir(d);
        }
        (void)usleep(10000);
    }
    say("no virtio-serial port named %s", name);
    return -1;
}

static int open_can(const char *iface)
{
    const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        say("socket(PF_CAN): %s", strerror(errno));
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    (void)snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", iface);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) != 0) {
        say("interface %s: %s", iface, strerror(errno));
        (void)close(fd);
        return -1;
    }
    const int one = 1;
    const int rcvbuf = 8 * 1024 * 1024;  // no drop while the host is slow to read
    if ((setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &one, sizeof one) != 0) ||
        (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one) != 0)) {
        say("setsockopt on %s: %s", iface, strerror(errno));
        (void)close(fd);
        return -1;
    }
    if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof rcvbuf) != 0) {
        (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);  // not root: what is allowed
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        say("bind %s: %s", iface, strerror(errno));
        (void)close(fd);
        return -1;
    }
    return fd;
}

static int flush_log(void)
{
    if ((log_fd < 0) || (log_len == 0U)) {
        log_len = 0U;
        return 0;
    }
    const int r = write_all(log_fd, log_buf, log_len);
    log_len = 0U;
    return r;
}

static int flush_host(void)
{
    if (host_len == 0U) {
        return 0;
    }
    const int r = write_all(port_fd, host_buf, host_len);
    host_len = 0U;
    return r;
}

static long long now_ms(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000LL + ts.tv_nsec / 1000000L;
}

static const char HEX[] = "0123456789ABCDEF";

// "ID" as socketcand and candump write it: 3 hex digits (standard) or 8 (extended).
static size_t put_id(char *p, canid_t id)
{
    const int ext = (id & CAN_EFF_FLAG) != 0U;
    const canid_t v = ext ? (id & CAN_EFF_MASK) : (id & CAN_SFF_MASK);
    const int digits = ext ? 8 : 3;
    for (int i = 0; i < digits; i++) {
        p[i] = HEX[(v >> (4 * (digits - 1 - i))) & 0xFU];
    }
    return (size_t)digits;
}

static size_t put_data(char *p, const struct can_frame *f)
{
    const size_t n = (f->can_dlc > 8U) ? 8U : f->can_dlc;
    for (size_t i = 0U; i < n; i++) {
        p[2U * i] = HEX[f->data[i] >> 4];
        p[2U * i + 1U] = HEX[f->data[i] & 0xFU];
    }
    return 2U * n;
}

static size_t put_time(char *p, size_t cap, const struct timeval *tv, int pad)
{
    const int n = snprintf(p, cap, pad ? "%010lld.%06ld" : "%lld.%06ld", (long long)tv->tv_sec, (long)tv->tv_usec);
    return (n > 0) ? (size_t)n : 0U;
}

static int log_frame(const struct can_frame *f, const struct timeval *tv)
{
    if (log_fd < 0) {
        return 0;
    }
    if ((LOG_BUF - log_len) < 96U) {
        if (flush_log() != 0) {
            return -1;
        }
    }
    char *p = &log_buf[log_len];
    size_t n = 0U;
    p[n++] = '(';
    n += put_time(&p[n], 32U, tv, 1);
    p[n++] = ')';
    p[n++] = ' ';
    const size_t il = strlen(ifname);
    memcpy(&p[n], ifname, il);
    n += il;
    p[n++] = ' ';
    n += put_id(&p[n], f->can_id);
    p[n++] = '#';
    if ((f->can_id & CAN_RTR_FLAG) != 0U) {
        p[n++] = 'R';
    } else {
        n += put_data(&p[n], f);
    }
    p[n++] = '\n';
    log_len += n;
    counts.logged++;
    return (log_len >= LOG_FLUSH) ? flush_log() : 0;
}

static int host_frame(const struct can_frame *f, const struct timeval *tv)
{
    if ((HOST_BUF - host_len) < 96U) {
        if (flush_host() != 0) {
            return -1;
        }
    }
    char *p = &host_buf[host_len];
    size_t n = 0U;
    memcpy(p, "< frame ", 8U);
    n = 8U;
    n += put_id(&p[n], f->can_id);
    p[n++] = ' ';
    n += put_time(&p[n], 32U, tv, 0);
    p[n++] = ' ';
    n += put_data(&p[n], f);
    memcpy(&p[n], " >", 2U);
    n += 2U;
    host_len += n;
    counts.to_host++;
    return 0;
}

// Reads the CAN socket empty: every frame is logged; the ones others sent are queued for the host
// (if `forward`). Returns 0, or -1 on an I/O error.
static int read_can(int forward)
{
    static struct mmsghdr msgs[RX_BATCH];
    static struct iovec iov[RX_BATCH];
    static struct can_frame frames[RX_BATCH];
    static char ctrl[RX_BATCH][CMSG_SPACE(sizeof(struct timeval))];
    for (;;) {
        for (int i = 0; i < RX_BATCH; i++) {
            iov[i].iov_base = &frames[i];
            iov[i].iov_len = sizeof frames[i];
            memset(&msgs[i].msg_hdr, 0, sizeof msgs[i].msg_hdr);
            msgs[i].msg_hdr.msg_iov = &iov[i];
            msgs[i].msg_hdr.msg_iovlen = 1;
            msgs[i].msg_hdr.msg_control = ctrl[i];
            msgs[i].msg_hdr.msg_controllen = sizeof ctrl[i];
        }
        const int n = recvmmsg(can_fd, msgs, RX_BATCH, MSG_DONTWAIT, NULL);
        if (n < 0) {
            if ((errno == EAGAIN) || (errno == EWOULDBLOCK)) {
                break;
            }
            if (errno == EINTR) {
                continue;
            }
            say("recvmmsg on %s: %s", ifname, strerror(errno));
            return -1;
        }
        for (int i = 0; i < n; i++) {
            struct timeval tv = {0, 0};
            struct msghdr *h = &msgs[i].msg_hdr;
            for (struct cmsghdr *c = CMSG_FIRSTHDR(h); c != NULL; c = CMSG_NXTHDR(h, c)) {
                if ((c->cmsg_level == SOL_SOCKET) && (c->cmsg_type == SCM_TIMESTAMP)) {
                    memcpy(&tv, CMSG_DATA(c), sizeof tv);
                }
            }
            if ((tv.tv_sec == 0) && (tv.tv_usec == 0)) {
                (void)gettimeofday(&tv, NULL);
            }
            if (log_frame(&frames[i], &tv) != 0) {
                say("bus log write: %s", strerror(errno));
                return -1;
            }
            // MSG_CONFIRM: this socket sent the frame (the host's): logged, not echoed back.
            if (forward && ((h->msg_flags & MSG_CONFIRM) == 0) && (host_frame(&frames[i], &tv) != 0)) {
                return -1;
            }
        }
        if (n < RX_BATCH) {
            break;
        }
    }
    return 0;
}

// Drains the CAN socket and sends the host what others put on the bus, as one write. While frames
// keep coming, the bridge yields first: on one vCPU the bridge's wake-up preempts the flight after
// its first frame of a cycle, and the yield lets it send the rest of the cycle's frames, so that the
// host gets them together (one virtio-serial transfer and one TCP segment instead of one per frame).
static int drain_can(int forward)
{
    for (int round = 0; round < YIELD_ROUNDS; round++) {
        const unsigned long before = counts.to_host;
        if (read_can(forward) != 0) {
            return -1;
        }
        if (!forward || (counts.to_host == before)) {
            break;
        }
        (void)sched_yield();
    }
    if (forward && (flush_host() != 0)) {
        if (errno == EPIPE || errno == ENODEV) {
            return 0;  // the host went away meanwhile: the loop sees the hang-up
        }
        say("write to the host: %s", strerror(errno));
        return -1;
    }
    host_len = 0U;
    return 0;
}

static int flush_tx(void)
{
    static struct mmsghdr msgs[TX_BATCH];
    static struct iovec iov[TX_BATCH];
    size_t done = 0U;
    while (done < tx_count) {
        const size_t n = tx_count - done;
        for (size_t i = 0U; i < n; i++) {
            iov[i].iov_base = &tx_frames[done + i];
            iov[i].iov_len = sizeof(struct can_frame);
            memset(&msgs[i], 0, sizeof msgs[i]);
            msgs[i].msg_hdr.msg_iov = &iov[i];
            msgs[i].msg_hdr.msg_iovlen = 1;
        }
        const int r = sendmmsg(can_fd, msgs, (unsigned)n, 0);
        if (r < 0) {
            if ((errno == ENOBUFS) || (errno == EAGAIN) || (errno == EINTR)) {
                // Socket send buffer full: the frames are still on their way through the stack.
                counts.tx_retries++;
                struct pollfd p = {can_fd, POLLOUT, 0};
                (void)poll(&p, 1U, 10);
                if (drain_can(1) != 0) {  // keep our own receive queue moving meanwhile
                    return -1;
                }
                continue;
            }
            say("send on %s: %s", ifname, strerror(errno));
            return -1;
        }
        done += (size_t)r;
        counts.to_bus += (unsigned long)r;
    }
    tx_count = 0U;
    return 0;
}

static int reply(const char *text)
{
    return write_all(port_fd, text, strlen(text));
}

static int hexval(char c)
{
    if ((c >= '0') && (c <= '9')) {
        return c - '0';
    }
    if ((c >= 'a') && (c <= 'f')) {
        return c - 'a' + 10;
    }
    if ((c >= 'A') && (c <= 'F')) {
        return c - 'A' + 10;
    }
    return -1;
}

// A hex token [p, end) as an unsigned number; -1 if empty, not hex or > max.
static long hex_token(const char *p, const char *end, unsigned long max)
{
    if ((p == end) || ((end - p) > 8)) {
        return -1;
    }
    unsigned long v = 0U;
    for (; p < end; p++) {
        const int h = hexval(*p);
        if (h < 0) {
            return -1;
        }
        v = (v << 4) | (unsigned long)h;
    }
    return (v > max) ? -1 : (long)v;
}

// Splits "a b c" (the text inside < >) into at most `cap` tokens.
static size_t tokens(const char *s, const char *end, const char **tb, const char **te, size_t cap)
{
    size_t n = 0U;
    while (s < end) {
        while ((s < end) && (*s == ' ')) {
            s++;
        }
        if (s == end) {
            break;
        }
        if (n == cap) {
            return cap + 1U;
        }
        tb[n] = s;
        while ((s < end) && (*s != ' ')) {
            s++;
        }
        te[n++] = s;
    }
    return n;
}

static int tok_is(const char *b, const char *e, const char *word)
{
    const size_t n = strlen(word);
    return ((size_t)(e - b) == n) && (memcmp(b, word, n) == 0);
}

// `< send ID LEN B0 ... >` -> a frame queued for the bus; 0 if it is not a valid send.
static int parse_send(const char **tb, const char **te, size_t n)
{
    if ((n < 3U) || !tok_is(tb[0], te[0], "send")) {
        return 0;
    }
    const int ext = (te[1] - tb[1]) == 8;
    const long id = hex_token(tb[1], te[1], ext ? CAN_EFF_MASK : CAN_SFF_MASK);
    const long len = hex_token(tb[2], te[2], 8U);
    if ((id < 0) || (len < 0) || (n != (size_t)(3 + len))) {
        return 0;
    }
    if (tx_count == 0U) {
        hold_since_ms = now_ms();
    }
    struct can_frame *f = &tx_frames[tx_count];
    memset(f, 0, sizeof *f);
    f->can_id = (canid_t)id | (ext ? CAN_EFF_FLAG : 0U);
    f->can_dlc = (uint8_t)len;
    for (long i = 0; i < len; i++) {
        const long b = hex_token(tb[3 + i], te[3 + i], 0xFFU);
        if (b < 0) {
            return 0;
        }
        f->data[i] = (uint8_t)b;
    }
    tx_count++;
    return 1;
}

// Parses the complete commands in cmd_buf. Before raw mode (`*raw` 0) only `open` and `rawmode`
// are accepted; in raw mode only `send`. Returns 0, or -1 on an I/O error.
static int handle_commands(int *raw)
{
    size_t start = 0U;
    for (;;) {
        const char *lt = memchr(&cmd_buf[start], '<', cmd_len - start);
        if (lt == NULL) {
            start = cmd_len;  // no command begins here: drop the noise
            break;
        }
        const size_t from = (size_t)(lt - cmd_buf);
        const char *gt = memchr(lt, '>', cmd_len - from);
        if (gt == NULL) {
            start = from;
            if ((cmd_len - from) > MAX_CMD) {  // never closed: drop it
                counts.bad_cmds++;
                start = cmd_len;
            }
            break;
        }
        const char *tb[12];
        const char *te[12];
        const size_t n = tokens(lt + 1, gt, tb, te, 12U);
        int ok = 0;
        if (*raw) {
            ok = (n <= 12U) && parse_send(tb, te, n);
            const int ends = ok && (batch_end >= 0) &&
                             ((tx_frames[tx_count - 1U].can_id & CAN_EFF_MASK) == (canid_t)batch_end);
            if ((ends || (tx_count == TX_BATCH)) && (flush_tx() != 0)) {
                return -1;
            }
        } else if ((n == 2U) && tok_is(tb[0], te[0], "open")) {
            ok = tok_is(tb[1], te[1], ifname);
            if (reply(ok ? "< ok >" : "< error unknown bus >") != 0) {
                return -1;
            }
            ok = 1;
        } else if ((n == 1U) && tok_is(tb[0], te[0], "rawmode")) {
            if (reply("< ok >") != 0) {
                return -1;
            }
            *raw = 1;
            ok = 1;
        }
        if (!ok) {
            counts.bad_cmds++;
            if (counts.bad_cmds <= 5U) {
                say("ignored a host command: %.*s", (int)(gt - lt + 1), lt);
            }
        }
        start = (size_t)(gt - cmd_buf) + 1U;
    }
    memmove(cmd_buf, &cmd_buf[start], cmd_len - start);
    cmd_len -= start;
    return (batch_end < 0) ? flush_tx() : 0;  // with a batch end, the rest waits for it (or HOLD_MS)
}

// Reads what the host sent; returns 1 while connected, 0 once the host has closed, -1 on error.
static int read_host(int *raw)
{
    if (cmd_len == CMD_BUF) {
        cmd_len = 0U;  // cannot happen with well-formed input (handle_commands drops long noise)
    }
    const ssize_t n = read(port_fd, &cmd_buf[cmd_len], CMD_BUF - cmd_len);
    if (n < 0) {
        if ((errno == EINTR) || (errno == EAGAIN)) {
            return 1;
        }
        say("read from the host: %s", strerror(errno));
        return -1;
    }
    if (n == 0) {
        return 0;
    }
    cmd_len += (size_t)n;
    return (handle_commands(raw) == 0) ? 1 : -1;
}

static pid_t start_program(char **argv)
{
    const pid_t pid = fork();
    if (pid == 0) {
        (void)execvp(argv[0], argv);
        (void)fprintf(stderr, "socketcand_bridge: cannot run %s: %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    if (pid < 0) {
        say("fork: %s", strerror(errno));
    }
    return pid;
}

static int exit_code(int status)
{
    if (WIFEXITED(status)) {
        return WEXITSTATUS(status);
    }
    return WIFSIGNALED(status) ? (128 + WTERMSIG(status)) : 5;
}

static double cpu_s(const struct rusage *ru)
{
    return (double)(ru->ru_utime.tv_sec + ru->ru_stime.tv_sec) +
           1e-6 * (double)(ru->ru_utime.tv_usec + ru->ru_stime.tv_usec);
}

// After the host closed: stop PROGRAM, log the bus until it has gone. Returns its status.
static int stop_program(pid_t pid, int pidfd)
{
    (void)kill(pid, SIGTERM);
    const long long t_kill = now_ms() + STOP_GRACE_MS;
    int killed = 0;
    int status = 0;
    for (;;) {
        const pid_t w = waitpid(pid, &status, WNOHANG);
        if (w == pid) {
            break;
        }
        if ((w < 0) && (errno != EINTR)) {
            status = 5 << 8;
            break;
        }
        if (!killed && (now_ms() > t_kill)) {
            say("the program did not stop within %d s of SIGTERM: SIGKILL", STOP_GRACE_MS / 1000);
            (void)kill(pid, SIGKILL);
            killed = 1;
        }
        struct pollfd p[2] = {{can_fd, POLLIN, 0}, {pidfd, POLLIN, 0}};
        (void)poll(p, (pidfd >= 0) ? 2U : 1U, 50);
        if (drain_can(0) != 0) {
            break;
        }
    }
    (void)drain_can(0);  // its last frames
    return status;
}

int main(int argc, char **argv)
{
    options_t o;
    if (parse(argc, argv, &o) != 0) {
        return usage();
    }
    (void)signal(SIGPIPE, SIG_IGN);
    (void)snprintf(ifname, sizeof ifname, "%s", o.iface);
    can_fd = open_can(o.iface);
    if (can_fd < 0) {
        return 4;
    }
    port_fd = open_port(o.port, O_RDWR);
    if (port_fd < 0) {
        return 4;
    }
    if (o.log_port != NULL) {
        log_fd = open_port(o.log_port, O_WRONLY);
        if (log_fd < 0) {
            return 4;
        }
    }
    batch_end = o.batch_end;
    // Inherited by PROGRAM through fork and exec (see the top of this file).
    const struct sched_param sp = {0};
    if (sched_setscheduler(0, SCHED_BATCH, &sp) != 0) {
        say("SCHED_BATCH refused (%s): more context switches per cycle", strerror(errno));
    }
    say("waiting for the host on port %s (bus %s)", o.port, o.iface);
    // Blocks until the host end of the port is connected.
    if (reply("< hi >") != 0) {
        say("greeting the host: %s", strerror(errno));
        return 4;
    }
    // From here on non-blocking (see write_all); reads then return -EAGAIN while the host is
    // connected and idle, 0 once it has closed.
    if ((fcntl(port_fd, F_SETFL, fcntl(port_fd, F_GETFL) | O_NONBLOCK) != 0) ||
        ((log_fd >= 0) && (fcntl(log_fd, F_SETFL, fcntl(log_fd, F_GETFL) | O_NONBLOCK) != 0))) {
        say("fcntl O_NONBLOCK: %s", strerror(errno));
        return 4;
    }
    int raw = 0;
    while (!raw) {
        struct pollfd hp = {port_fd, POLLIN, 0};
        (void)poll(&hp, 1U, 1000);
        const int r = read_host(&raw);
        if (r <= 0) {
            say("the host %s before raw mode", (r == 0) ? "closed the connection" : "failed");
            return 4;
        }
    }
    // Frames that were on the bus before the host took over (none expected) are logged, not sent.
    if (drain_can(0) != 0) {
        return 5;
    }
    const pid_t pid = start_program(o.argv);
    if (pid < 0) {
        return 4;
    }
    const int pidfd = (int)syscall(SYS_pidfd_open, pid, 0);
    say("bridging %s <-> host in raw mode; started %s (pid %d)", o.iface, o.argv[0], (int)pid);
    int status = 0;
    int rc = -1;
    int host_open = 1;
    while (host_open) {
        struct pollfd p[3] = {{can_fd, POLLIN, 0}, {port_fd, POLLIN, 0}, {pidfd, POLLIN, 0}};
        long long wait_ms = (pidfd >= 0) ? 1000 : 50;
        if (tx_count > 0U) {
            const long long left = hold_since_ms + HOLD_MS - now_ms();
            wait_ms = (left < 0) ? 0 : left;
        }
        const int r = poll(p, (pidfd >= 0) ? 3U : 2U, (int)wait_ms);
        if ((r < 0) && (errno != EINTR)) {
            say("poll: %s", strerror(errno));
            break;
        }
        if ((p[0].revents & POLLIN) != 0) {
            if (drain_can(1) != 0) {
                break;
            }
        }
        if ((p[1].revents & (POLLIN | POLLHUP)) != 0) {
            const int h = read_host(&raw);
            if (h < 0) {
                break;
            }
            host_open = (h == 1);
        }
        if ((tx_count > 0U) && (now_ms() >= (hold_since_ms + HOLD_MS)) && (flush_tx() != 0)) {
            break;  // held frames whose batch end has not come: out after HOLD_MS
        }
        if ((r == 0) && (flush_log() != 0)) {  // idle: bring the log up to date
            break;
        }
        // The program's end: its pidfd turns readable (or, without pidfd, a poll every 50 ms).
        const int check = (pidfd < 0) || ((p[2].revents & POLLIN) != 0);
        const pid_t w = check ? waitpid(pid, &status, WNOHANG) : 0;
        if (w == pid) {
            (void)drain_can(1);
            say("%s exited (status %d) while the host was connected", o.argv[0], exit_code(status));
            rc = exit_code(status);
            break;
        }
    }
    if (rc < 0) {
        status = stop_program(pid, pidfd);
        rc = host_open ? 5 : exit_code(status);
    }
    if (flush_log() != 0) {
        say("bus log write: %s", strerror(errno));
        rc = (rc == 0) ? 5 : rc;
    }
    struct rusage self_ru;
    struct rusage child_ru;
    (void)getrusage(RUSAGE_SELF, &self_ru);
    (void)getrusage(RUSAGE_CHILDREN, &child_ru);
    say("host->bus %lu frames, bus->host %lu, logged %lu, bad commands %lu, send retries %lu; "
        "cpu: bridge %.3f s, program %.3f s; exit %d",
        counts.to_bus, counts.to_host, counts.logged, counts.bad_cmds, counts.tx_retries, cpu_s(&self_ru),
        cpu_s(&child_ru), rc);
    return rc;
}
