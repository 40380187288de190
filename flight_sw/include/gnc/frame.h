/// @file frame.h
/// One classical CAN data frame as the flight core sees it (no transport flags).
/// Plain fixed-size struct so Python's ctypes can build arrays of it (ground_sim/link.py).
#ifndef GNC_FRAME_H
#define GNC_FRAME_H

#include <stdint.h>

typedef struct {
    uint32_t id;      ///< 11-bit identifier (0..0x7FF); larger values are not classical data frames.
    uint8_t dlc;      ///< Data length 0..8 (the ICD requires 8).
    uint8_t data[8];  ///< Payload; bytes beyond dlc are ignored.
} gnc_frame_t;

#endif
