/// @file crc8.h
/// CRC-8/SAE-J1850: poly 0x1D, init 0xFF, xorout 0xFF, not reflected; check("123456789") = 0x4B.
/// The ground side computes the same with crccheck.crc.Crc8SaeJ1850.
#ifndef GNC_CRC8_H
#define GNC_CRC8_H

#include <stddef.h>
#include <stdint.h>

/// CRC-8/SAE-J1850 of `len` bytes at `data` (data may be NULL only if len is 0).
uint8_t gnc_crc8_j1850(const uint8_t *data, size_t len);

#endif
