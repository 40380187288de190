// Telemetry CSV line with CPython's bytes (row_format.h). The shortest round-trip digits come from
// libstdc++'s std::to_chars (default) or, built with -DGX_ROWFMT_DOUBLE_CONVERSION, from Google
// double-conversion; the layout around them follows CPython's format_float_short for repr.
#include "row_format.h"

#include <cmath>
#include <cstring>

#ifdef GX_ROWFMT_DOUBLE_CONVERSION
#include <double-conversion/double-to-string.h>
#else
#include <charconv>
#endif

namespace {

// repr switches to exponent notation outside -4 < decpt <= 16 (CPython float_repr: 'r' mode).
constexpr int kFixedDecptMin = -3;
constexpr int kFixedDecptMax = 16;
constexpr double kIntLimit = 9007199254740992.0;  // 2**53: above it not every integer is a double

char digit_char(unsigned d) { return static_cast<char>('0' + d); }

size_t format_int(double v, char *out) {
    // Exact: |v| < 2**53 was checked, so the conversion neither rounds nor overflows.
    const long long i = static_cast<long long>(v);
    unsigned long long u = i < 0 ? 0ULL - static_cast<unsigned long long>(i) : static_cast<unsigned long long>(i);
    char rev[20];
    size_t nd = 0;
    do {
        rev[nd++] = digit_char(static_cast<unsigned>(u % 10U));
        u /= 10U;
    } while (u != 0U);
    size_t len = 0;
    if (i < 0) {
        out[len++] = '-';
    }
    while (nd > 0) {
        out[len++] = rev[--nd];
    }
    return len;
}

constexpr size_t kMaxDigits = 17;  // a double's shortest round trip never needs more

#ifdef GX_ROWFMT_DOUBLE_CONVERSION
// Google double-conversion (Grisu3, bignum fallback): nearest of the shortest, ties to the even digit.
size_t shortest_digits(double a, char *digits, int *decpt) {
    using double_conversion::DoubleToStringConverter;
    static_assert(static_cast<size_t>(DoubleToStringConverter::kBase10MaximalLength) == kMaxDigits, "digit buffer");
    bool negative = false;
    int nd = 0;
    DoubleToStringConverter::DoubleToAscii(a, DoubleToStringConverter::SHORTEST, 0, digits,
                                           static_cast<int>(kMaxDigits + 1), &negative, &nd, decpt);
    return static_cast<size_t>(nd);
}
#else
// libstdc++'s std::to_chars (Ryu, GCC >= 11): C++17 [charconv.to.chars] specifies the shortest
// representation that reads back exactly, the nearest of those, ties by round-to-nearest-even:
// CPython's dtoa mode 0 rule. Scientific form "d[.ddd]e[+-]XX[X]" gives digits and exponent.
size_t shortest_digits(double a, char *digits, int *decpt) {
    char sci[32];
    const std::to_chars_result r = std::to_chars(sci, sci + sizeof sci, a, std::chars_format::scientific);
    const char *p = sci;
    size_t nd = 0;
    digits[nd++] = *p++;
    if (*p == '.') {
        for (++p; *p != 'e'; ++p) {
            digits[nd++] = *p;
        }
    }
    ++p;  // 'e'
    const bool neg_exp = *p++ == '-';
    int e = 0;
    for (; p < r.ptr; ++p) {
        e = e * 10 + (*p - '0');
    }
    *decpt = (neg_exp ? -e : e) + 1;
    return nd;
}
#endif

size_t format_float(double v, char *out) {
    if (std::isnan(v)) {
        std::memcpy(out, "nan", 3);  // CPython ignores a NaN's sign bit
        return 3;
    }
    size_t len = 0;
    if (std::signbit(v)) {
        out[len++] = '-';  // -0.0 included
    }
    if (std::isinf(v)) {
        std::memcpy(out + len, "inf", 3);
        return len + 3;
    }
    char digits[kMaxDigits + 1];
    int decpt = 0;  // value = 0.digits * 10**decpt (0.0 gives "0", decpt 1, as CPython's dtoa)
    const size_t ndigits = shortest_digits(std::fabs(v), digits, &decpt);
    if (decpt < kFixedDecptMin || decpt > kFixedDecptMax) {
        // d[.ddd]e[+-]XX[X]: no ".0" in exponent notation
        out[len++] = digits[0];
        if (ndigits > 1) {
            out[len++] = '.';
            std::memcpy(out + len, digits + 1, ndigits - 1);
            len += ndigits - 1;
        }
        int e = decpt - 1;
        out[len++] = 'e';
        out[len++] = e < 0 ? '-' : '+';
        unsigned ue = static_cast<unsigned>(e < 0 ? -e : e);
        if (ue >= 100U) {
            out[len++] = digit_char(ue / 100U);
            ue %= 100U;
        }
        out[len++] = digit_char(ue / 10U);  // at least two exponent digits
        out[len++] = digit_char(ue % 10U);
        return len;
    }
    if (decpt <= 0) {
        // 0.000ddd
        const size_t zeros = static_cast<size_t>(-decpt);
        out[len++] = '0';
        out[len++] = '.';
        std::memset(out + len, '0', zeros);
        len += zeros;
        std::memcpy(out + len, digits, ndigits);
        return len + ndigits;
    }
    const size_t point = static_cast<size_t>(decpt);
    if (point >= ndigits) {
        // ddd000.0: integral, ".0" added
        std::memcpy(out + len, digits, ndigits);
        len += ndigits;
        std::memset(out + len, '0', point - ndigits);
        len += point - ndigits;
        out[len++] = '.';
        out[len++] = '0';
        return len;
    }
    // ddd.ddd
    std::memcpy(out + len, digits, point);
    len += point;
    out[len++] = '.';
    std::memcpy(out + len, digits + point, ndigits - point);
    return len + ndigits - point;
}

}  // namespace

extern "C" size_t gx_row_value_max_chars(void) { return GX_ROW_VALUE_MAX_CHARS; }

extern "C" size_t gx_format_value(double v, int is_int, char *out) {
    if (is_int != 0) {
        if (!(std::fabs(v) < kIntLimit) || std::trunc(v) != v) {
            return 0;  // NaN fails the first test
        }
        return format_int(v, out);
    }
    return format_float(v, out);
}

extern "C" size_t gx_format_row(const double *values, const uint8_t *is_int, size_t n, char *out,
                                size_t cap) {
    size_t len = 0;
    for (size_t i = 0; i < n; ++i) {
        const int as_int = is_int != nullptr && is_int[i] != 0U ? 1 : 0;
        size_t k = 0;
        if (cap - len > GX_ROW_VALUE_MAX_CHARS) {
            // room for any value and its separator: write in place
            k = gx_format_value(values[i], as_int, out + len);
            if (k == 0) {
                return 0;
            }
        } else {
            char tmp[GX_ROW_VALUE_MAX_CHARS];
            k = gx_format_value(values[i], as_int, tmp);
            if (k == 0 || cap - len < k + 1) {
                return 0;
            }
            std::memcpy(out + len, tmp, k);
        }
        len += k;
        out[len++] = i + 1 < n ? ',' : '\n';
    }
    if (n == 0) {
        if (cap < 1) {
            return 0;
        }
        out[len++] = '\n';
    }
    return len;
}

extern "C" size_t gx_format_rows(const double *values, const uint8_t *is_int, size_t n_cols,
                                 size_t n_rows, char *out, size_t cap) {
    size_t len = 0;
    for (size_t r = 0; r < n_rows; ++r) {
        const size_t k = gx_format_row(values + r * n_cols, is_int != nullptr ? is_int + r * n_cols : nullptr,
                                       n_cols, out + len, cap - len);
        if (k == 0) {
            return 0;
        }
        len += k;
    }
    return len;
}
