/// @file gnc_assert.h
/// The assertion macros of the flight software: one at run time, one at compile time.
///
/// Assertions guard programming errors (broken invariants), never bad input:
/// input errors are counted and reported through status codes instead.
/// Define GNC_ASSERT before including any flight header to route it elsewhere
/// (a flight build maps it to a fault handler; the default is the C library's).
///
/// GNC_STATIC_ASSERT(cond, name) fails the build when the integer constant expression `cond` is
/// false; C99 has no _Static_assert, so it declares an array type of size -1. The compiler's message
/// quotes the type's name, gnc_static_assert_<name>: make `name` say what does not match, e.g.
///   GNC_STATIC_ASSERT(GNC_MODE_SAFE == 5, mode_SAFE_differs_from_the_ICD);
///   -> error: size of array 'gnc_static_assert_mode_SAFE_differs_from_the_ICD' is negative
/// Use it at file scope, each `name` once per translation unit.
#ifndef GNC_ASSERT_H
#define GNC_ASSERT_H

#ifndef GNC_ASSERT
#include <assert.h>
#define GNC_ASSERT(x) assert(x)  // NOLINT: the single replaceable assertion point
#endif

#define GNC_STATIC_ASSERT(cond, name) typedef char gnc_static_assert_##name[(cond) ? 1 : -1]

#endif
