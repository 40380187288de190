/// @file socketcan.h
/// Raw SocketCAN for the flight process: one socket bound to one interface, kernel filter on the
/// ground->flight block 0x100..0x1FF (so unknown IDs inside the block still reach the validator
/// and get counted), classical data frames only.
#ifndef GNC_PLATFORM_SOCKETCAN_H
#define GNC_PLATFORM_SOCKETCAN_H

#include <stddef.h>
#include <stdint.h>

#include "gnc/frame.h"

/// Why gnc_can_open failed.
typedef enum {
    GNC_CAN_OK = 0,
    GNC_CAN_NO_AF_CAN = 1,    ///< The kernel has no AF_CAN (errno 97 on the development machines).
    GNC_CAN_NO_IFACE = 2,     ///< No interface of that name.
    GNC_CAN_IFACE_DOWN = 3,   ///< The interface exists but is not up.
    GNC_CAN_NOT_CAN = 4,      ///< The interface is not a CAN interface.
    GNC_CAN_SYSTEM = 5,       ///< Any other system call failure (message says which).
} gnc_can_status_t;

typedef struct {
    int fd;
    char name[16];
    uint32_t tx_frames;
    uint32_t rx_frames;
    uint32_t tx_errors;    ///< Frames that could not be sent (buffer full past the retry bound, or error).
    uint32_t rx_errors;    ///< Failed reads.
    uint32_t rx_nonstd;    ///< Extended, remote or error frames received (dropped; the filter should stop them).
} gnc_can_t;

/// Opens, checks and binds. On failure `msg` holds one clear line naming the interface.
gnc_can_status_t gnc_can_open(gnc_can_t *can, const char *ifname, char *msg, size_t msg_len);

/// Reads one frame without blocking. Returns 1 with a classical data frame in `f`, 0 if nothing
/// was pending or the frame was dropped (counted), -1 on a read error (counted).
int gnc_can_recv(gnc_can_t *can, gnc_frame_t *f);

/// Sends one frame; if the transmit queue is full it waits for room up to 20 ms. Returns 0 or
/// -1 (counted in tx_errors).
int gnc_can_send(gnc_can_t *can, const gnc_frame_t *f);

/// Closes the socket (idempotent).
void gnc_can_close(gnc_can_t *can);

#endif
