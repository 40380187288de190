/// @file row_format.h
/// The telemetry CSV line, formatted in compiled code with the same bytes as the Python simulator's
/// (ground_sim.rundir.TelemetryWriter._line): for a row of plain ints and floats that line is
/// `",".join(("%r",) * n) % tuple(row) + "\n"`, i.e. per value CPython's `repr(float)` (short
/// round-trip repr, `sys.float_repr_style == 'short'`) or `str(int)`, comma-separated, one '\n'.
/// `telemetry_sha256` is over those bytes, so every double must come out bit for bit as CPython's.
///
/// Use (from Python with ctypes, build/host/lib/libgx_rowfmt.so; or from C/C++):
///   g++ -std=c++17 -O2 -fPIC -shared row_format.cpp -o libgx_rowfmt.so   (flags: docs/performance.md)
///   char line[GX_ROW_CHARS_MAX(58)];
///   size_t len = gx_format_row(values, is_int, 58, line, sizeof line);   // 0 = refused
///   write(line, len);                                     // not NUL-terminated
///
/// Floats, as CPython's float_repr (Python/pystrtod.c format_float_short, mode 'r', Py_DTSF_ADD_DOT_0):
///   * digits: the shortest decimal that reads back as the same double, the nearest to it if several,
///     an exact tie to the even digit (CPython's dtoa mode 0), from libstdc++'s std::to_chars (C++17,
///     GCC >= 11; Ryu) or, built with -DGX_ROWFMT_DOUBLE_CONVERSION and linked with
///     -ldouble-conversion, from Google double-conversion (DoubleToAscii, SHORTEST): the same bytes,
///     tests/python/test_row_format.py; decpt = the decimal point's place (value = 0.d1...dn * 10**decpt);
///   * fixed notation when -4 < decpt <= 16, with ".0" added to an integral value (`2.0`,
///     `9999999999999998.0`, `0.0001`); otherwise exponent notation `d[.ddd]e<sign><at least two
///     digits>` without ".0" (`1e+16`, `1e-05`, `5e-324`, `1.7976931348623157e+308`);
///   * the sign of zero kept (`-0.0`); `nan` for every NaN (whatever its sign bit), `inf`, `-inf`.
/// Ints (is_int[i] != 0): the value is an integer held in the double, |v| < 2**53 (every such
///   integer is exact), printed as Python's str(int): optional '-', decimal digits, no ".0"
///   (-0.0 flagged as an int prints `0`, as Python's int has no negative zero).
///
/// No heap, no locale, no global state: safe to call from several threads at once.
#ifndef GX_ROW_FORMAT_H
#define GX_ROW_FORMAT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/// Longest text of one value: `-2.2250738585072014e-308` (sign, 17 digits, '.', 'e', sign, 3 digits).
#define GX_ROW_VALUE_MAX_CHARS 24

/// Enough room for a line of `n` values (each with its ',' or final '\n'): n * 25, at least 1.
#define GX_ROW_CHARS_MAX(n) ((n) > 0 ? (size_t)(n) * (GX_ROW_VALUE_MAX_CHARS + 1) : (size_t)1)

/// GX_ROW_VALUE_MAX_CHARS, for callers without this header (ctypes).
size_t gx_row_value_max_chars(void);

/// Writes one value's text (no separator) to out[0..len-1], out having at least
/// GX_ROW_VALUE_MAX_CHARS bytes; returns len (>= 1), or 0 if `is_int` is set and `v` is not an
/// integer with |v| < 2**53 (nothing meaningful is written then).
size_t gx_format_value(double v, int is_int, char *out);

/// Writes the line of values[0..n-1] to out[0..len-1]: the values' texts joined by ',', then '\n'
/// (n = 0 gives "\n", as Python's). is_int[i] != 0 marks values[i] as an int; is_int may be NULL
/// (all floats). Returns len, or 0 if the line does not fit in `cap` bytes or an is_int value is
/// not an integer with |v| < 2**53; out[0..cap-1] may then have been written. The line is not
/// NUL-terminated; cap = GX_ROW_CHARS_MAX(n) always fits.
size_t gx_format_row(const double *values, const uint8_t *is_int, size_t n, char *out, size_t cap);

/// Writes n_rows lines back to back (row r: values[r*n_cols .. r*n_cols+n_cols-1], its int marks
/// is_int[r*n_cols ...], is_int may be NULL), i.e. the concatenation of gx_format_row's lines.
/// Returns the total length, or 0 (all or nothing) if they do not fit in `cap` or a row is refused
/// (and 0 for n_rows = 0); cap = n_rows * GX_ROW_CHARS_MAX(n_cols) always fits.
size_t gx_format_rows(const double *values, const uint8_t *is_int, size_t n_cols, size_t n_rows,
                      char *out, size_t cap);

#ifdef __cplusplus
}
#endif

#endif
