/// @file check.h
/// Minimal unit-test harness shared by every target (host, qemu-user, bare metal).
///
/// A suite is a file tests/c/test_<name>.c that defines `void suite_<name>(void)`;
/// the build lists the suites in suites.h. A suite calls RUN_TEST(fn) for each
/// test; a test fails when any CHECK in it fails. The runner prints one line per
/// failed check and ends with "N passed, N failed".
#ifndef CHECK_H
#define CHECK_H

#include <stdbool.h>

void check_begin(const char *name);
void check_end(void);
bool check_record(bool ok, const char *expr, const char *file, int line);
bool check_near(double got, double want, double tol, const char *expr, const char *file, int line);

#define RUN_TEST(fn) do { check_begin(#fn); fn(); check_end(); } while (0)
#define CHECK(cond) check_record((cond), #cond, __FILE__, __LINE__)
/// |got - want| <= tol, reported with both values on failure.
#define CHECK_NEAR(got, want, tol) check_near((got), (want), (tol), #got " ~ " #want, __FILE__, __LINE__)

#endif
