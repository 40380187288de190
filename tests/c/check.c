// Unit-test harness: counting and reporting (see check.h).
#include "check.h"
#include "check_digest.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static const char *current_test = "?";
static bool current_ok = true;
static unsigned tests_passed = 0U;
static unsigned tests_failed = 0U;

void check_begin(const char *name)
{
    current_test = name;
    current_ok = true;
}

void check_end(void)
{
    if (current_ok) {
        tests_passed++;
    } else {
        tests_failed++;
        printf("FAIL %s\n", current_test);
    }
}

bool check_record(bool ok, const char *expr, const char *file, int line)
{
    if (!ok) {
        current_ok = false;
        printf("  %s:%d: %s: check failed: %s\n", file, line, current_test, expr);
    }
    return ok;
}

bool check_near(double got, double want, double tol, const char *expr, const char *file, int line)
{
    const bool ok = (fabs(got - want) <= tol);  // NaN fails
    if (!ok) {
        current_ok = false;
        printf("  %s:%d: %s: %s: got %.17g want %.17g tol %.3g\n", file, line, current_test, expr, got, want, tol);
    }
    return ok;
}

unsigned check_failed_count(void);
unsigned check_failed_count(void) { return tests_failed; }

unsigned check_passed_count(void);
unsigned check_passed_count(void) { return tests_passed; }

// Digest lines for cross-target comparison (see check_digest.h).
uint64_t check_digest_of(const double *values, size_t count)
{
    uint64_t h = 14695981039346656037ULL;  // FNV-1a 64 offset basis
    for (size_t i = 0U; i < count; i++) {
        uint64_t bits = 0U;
        memcpy(&bits, &values[i], sizeof bits);
        for (unsigned k = 0U; k < 8U; k++) {
            h ^= (bits >> (8U * k)) & 0xFFU;
            h *= 1099511628211ULL;  // FNV prime
        }
    }
    return h;
}

void check_digest(const char *label, const double *values, size_t count)
{
    const uint64_t h = check_digest_of(values, count);
    // Two 32-bit halves: newlib and glibc agree on %lx, not all printf have %llx.
    printf("digest %s %lu %08lx%08lx\n", label, (unsigned long)count,
           (unsigned long)(h >> 32U), (unsigned long)(h & 0xFFFFFFFFU));
}
