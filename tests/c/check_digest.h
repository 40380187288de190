/// @file check_digest.h
/// Cross-target bit-identity evidence for the unit-test runner.
///
/// A test that computes a result which must agree across x86-64, aarch64,
/// riscv64 and Cortex-M7 (a golden cycle, a KLU solve) checks it against its
/// reference with a tolerance as usual, then calls CHECK_DIGEST on the computed
/// values. The runner prints one line
///     digest <label> <n> <fnv1a-64 of the IEEE-754 bit patterns, 16 hex digits>
/// and `make TARGET=<t> test-c` compares those lines with the host's log
/// (build/host/unit_tests.log), reporting which labels are bit-identical.
/// The digest is independent of the target's byte order. Labels must be unique.
#ifndef CHECK_DIGEST_H
#define CHECK_DIGEST_H

#include <stddef.h>
#include <stdint.h>

/// FNV-1a 64 over the 8 bytes (least significant first) of each value's bits.
uint64_t check_digest_of(const double *values, size_t count);

/// Prints the digest line for `count` values under `label` (no spaces in it).
void check_digest(const char *label, const double *values, size_t count);

#define CHECK_DIGEST(label, values, count) check_digest((label), (values), (count))

#endif
