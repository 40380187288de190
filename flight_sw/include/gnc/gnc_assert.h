/// @file gnc_assert.h
/// The one assertion macro of the flight software.
///
/// Assertions guard programming errors (broken invariants), never bad input:
/// input errors are counted and reported through status codes instead.
/// Define GNC_ASSERT before including any flight header to route it elsewhere
/// (a flight build maps it to a fault handler; the default is the C library's).
#ifndef GNC_ASSERT_H
#define GNC_ASSERT_H

#ifndef GNC_ASSERT
#include <assert.h>
#define GNC_ASSERT(x) assert(x)  // NOLINT: the single replaceable assertion point
#endif

#endif
