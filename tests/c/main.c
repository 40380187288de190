// Unit-test runner: calls every suite listed in the generated suites.h.
#include <stdio.h>

#include "check.h"

#define SUITE(name) void suite_##name(void);
#include "suites.h"
#undef SUITE

unsigned check_failed_count(void);
unsigned check_passed_count(void);

int main(void)
{
#define SUITE(name) do { printf("suite %s\n", #name); suite_##name(); } while (0);
#include "suites.h"
#undef SUITE
    const unsigned failed = check_failed_count();
    printf("%u passed, %u failed\n", check_passed_count(), failed);
    return (failed == 0U) ? 0 : 1;
}
