// Raw SocketCAN (see socketcan.h). POSIX/Linux only: this file is not part of the portable core.
#define _DEFAULT_SOURCE 1

#include "platform/linux/socketcan.h"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

static gnc_can_status_t fail(gnc_can_t *can, gnc_can_status_t st, char *msg, size_t len, const char *what, int err)
{
    if (err != 0) {
        (void)snprintf(msg, len, "cannot open CAN interface %s: %s (errno %d: %s)", can->name, what, err, strerror(err));
    } else {
        (void)snprintf(msg, len, "cannot open CAN interface %s: %s", can->name, what);
    }
    gnc_can_close(can);
    return st;
}

static gnc_can_status_t check_iface(gnc_can_t *can, struct ifreq *ifr, char *msg, size_t len)
{
    if (ioctl(can->fd, SIOCGIFINDEX, ifr) != 0) {
        const int e = errno;
        return fail(can, (e == ENODEV) ? GNC_CAN_NO_IFACE : GNC_CAN_SYSTEM, msg, len,
                    (e == ENODEV) ? "no such interface" : "SIOCGIFINDEX failed", e);
    }
    const int index = ifr->ifr_ifindex;
    if (ioctl(can->fd, SIOCGIFHWADDR, ifr) != 0) {
        return fail(can, GNC_CAN_SYSTEM, msg, len, "SIOCGIFHWADDR failed", errno);
    }
    if (ifr->ifr_hwaddr.sa_family != ARPHRD_CAN) {
        return fail(can, GNC_CAN_NOT_CAN, msg, len, "not a CAN interface", 0);
    }
    if (ioctl(can->fd, SIOCGIFFLAGS, ifr) != 0) {
        return fail(can, GNC_CAN_SYSTEM, msg, len, "SIOCGIFFLAGS failed", errno);
    }
    if ((ifr->ifr_flags & IFF_UP) == 0) {
        return fail(can, GNC_CAN_IFACE_DOWN, msg, len, "interface is down (ip link set <iface> up)", 0);
    }
    ifr->ifr_ifindex = index;
    return GNC_CAN_OK;
}

gnc_can_status_t gnc_can_open(gnc_can_t *can, const char *ifname, char *msg, size_t msg_len)
{
    memset(can, 0, sizeof *can);
    can->fd = -1;
    (void)snprintf(can->name, sizeof can->name, "%s", ifname);
    if (strlen(ifname) >= IFNAMSIZ) {
        return fail(can, GNC_CAN_NO_IFACE, msg, msg_len, "interface name too long", 0);
    }
    can->fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (can->fd < 0) {
        const int e = errno;
        return fail(can, (e == EAFNOSUPPORT) ? GNC_CAN_NO_AF_CAN : GNC_CAN_SYSTEM, msg, msg_len,
                    (e == EAFNOSUPPORT) ? "AF_CAN sockets are not supported by this kernel (no CAN support; use "
                                          "hil/vm/run.sh)"
                                        : "socket(PF_CAN) failed",
                    e);
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    (void)snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    const gnc_can_status_t st = check_iface(can, &ifr, msg, msg_len);
    if (st != GNC_CAN_OK) {
        return st;
    }
    // Standard-ID data frames with ID & 0x700 == 0x100, i.e. 0x100..0x1FF.
    const struct can_filter filter = {0x100U, 0x700U | CAN_EFF_FLAG | CAN_RTR_FLAG};
    if (setsockopt(can->fd, SOL_CAN_RAW, CAN_RAW_FILTER, &filter, sizeof filter) != 0) {
        return fail(can, GNC_CAN_SYSTEM, msg, msg_len, "CAN_RAW_FILTER failed", errno);
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(can->fd, (const struct sockaddr *)&addr, sizeof addr) != 0) {
        return fail(can, GNC_CAN_SYSTEM, msg, msg_len, "bind failed", errno);
    }
    (void)snprintf(msg, msg_len, "CAN interface %s open", ifname);
    return GNC_CAN_OK;
}

int gnc_can_recv(gnc_can_t *can, gnc_frame_t *f)
{
    struct can_frame cf;
    const ssize_t n = recv(can->fd, &cf, sizeof cf, MSG_DONTWAIT);
    if (n < 0) {
        if ((errno == EAGAIN) || (errno == EWOULDBLOCK) || (errno == EINTR)) {
            return 0;
        }
        can->rx_errors++;
        return -1;
    }
    if ((size_t)n != sizeof cf) {
        can->rx_errors++;
        return -1;
    }
    if ((cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0U) {
        can->rx_nonstd++;
        return 0;
    }
    memset(f, 0, sizeof *f);
    f->id = cf.can_id & CAN_SFF_MASK;
    f->dlc = cf.can_dlc;  // the validator rejects anything but 8
    memcpy(f->data, cf.data, sizeof f->data);
    can->rx_frames++;
    return 1;
}

int gnc_can_send(gnc_can_t *can, const gnc_frame_t *f)
{
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id & CAN_SFF_MASK;
    cf.can_dlc = (f->dlc <= 8U) ? f->dlc : 8U;
    memcpy(cf.data, f->data, sizeof cf.data);
    for (int attempt = 0; attempt < 20; attempt++) {  // bounded: 20 x 1 ms for the queue to drain
        const ssize_t n = send(can->fd, &cf, sizeof cf, MSG_DONTWAIT);
        if (n == (ssize_t)sizeof cf) {
            can->tx_frames++;
            return 0;
        }
        if ((n < 0) && (errno != ENOBUFS) && (errno != EAGAIN) && (errno != EINTR)) {
            break;
        }
        struct pollfd p = {can->fd, POLLOUT, 0};
        (void)poll(&p, 1U, 1);
    }
    can->tx_errors++;
    return -1;
}

void gnc_can_close(gnc_can_t *can)
{
    if (can->fd >= 0) {
        (void)close(can->fd);
        can->fd = -1;
    }
}
