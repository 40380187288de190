// Unit-test harness: counting and reporting (see check.h).
#include "check.h"

#include <math.h>
#include <stdio.h>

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
