// The shortest text that reads back as the same double, in orjson's layout, for
// record/msgjson.c: the digits from the C++ library's std::to_chars (shortest round trip,
// the nearest on ties: the digits Python's repr writes), laid out as orjson lays them out:
// fixed notation for decimal exponents -5 to 15 ("0.000015", "1000000000000000.0"),
// otherwise d.ddd e+X / e-X without zero padding ("1e+16", "1e-7").
#include <charconv>

extern "C" int climb_format_double(double v, char *out) {
    char sci[40];
    auto r = std::to_chars(sci, sci + sizeof sci, v, std::chars_format::scientific);
    if (r.ec != std::errc()) return -1;
    // sci = [-]d[.ddd]e(+|-)XX, at most 17 significant digits
    const char *p = sci, *end = r.ptr;
    int k = 0;
    if (*p == '-') out[k++] = *p++;
    char digits[20];
    int n = 0;
    digits[n++] = *p++;
    if (*p == '.')
        for (p++; *p != 'e'; p++) digits[n++] = *p;
    bool neg = p[1] == '-';
    int x = 0;
    for (const char *q = p + 2; q < end; q++) x = 10 * x + (*q - '0');
    if (neg) x = -x;
    if (x >= -5 && x < 16) {
        if (x >= 0) {
            for (int i = 0; i <= x; i++) out[k++] = i < n ? digits[i] : '0';
            out[k++] = '.';
            if (n > x + 1) {
                for (int i = x + 1; i < n; i++) out[k++] = digits[i];
            } else {
                out[k++] = '0';
            }
        } else {
            out[k++] = '0';
            out[k++] = '.';
            for (int i = 0; i < -x - 1; i++) out[k++] = '0';
            for (int i = 0; i < n; i++) out[k++] = digits[i];
        }
    } else {
        out[k++] = digits[0];
        if (n > 1) {
            out[k++] = '.';
            for (int i = 1; i < n; i++) out[k++] = digits[i];
        }
        out[k++] = 'e';
        out[k++] = neg ? '-' : '+';
        // the exponent's digits as to_chars wrote them, without its leading zero when
        // negative ("e-07" -> "e-7"; "e+16" keeps both digits, as repr)
        const char *q = p + 2;
        if (neg)
            while (q < end - 1 && *q == '0') q++;
        while (q < end) out[k++] = *q++;
    }
    return k;
}
