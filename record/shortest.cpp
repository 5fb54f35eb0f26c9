// The shortest text that reads back as the same double, in orjson's layout, for
// record/msgjson.c: the digits from the C++ library's std::to_chars (shortest round trip,
// the nearest on ties: the digits Python's repr writes), laid out as orjson lays them out:
// fixed notation for decimal exponents -5 to 15 ("0.000015", "1000000000000000.0"),
// otherwise d.ddd e+X / e-X without zero padding ("1e+16", "1e-7").
#include <charconv>
#include <cstdlib>
#include <cstring>

extern "C" int climb_format_double(double v, char *out) {
    char sci[40];
    auto r = std::to_chars(sci, sci + sizeof sci, v, std::chars_format::scientific);
    if (r.ec != std::errc()) return -1;
    *r.ptr = '\0';
    // sci = [-]d[.ddd]e(+|-)XX
    const char *p = sci;
    int k = 0;
    if (*p == '-') out[k++] = *p++;
    char digits[24];
    int n = 0;
    const char *e = std::strchr(p, 'e');
    for (const char *q = p; q < e; q++)
        if (*q != '.') digits[n++] = *q;
    int x = std::atoi(e + 1);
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
        out[k++] = x < 0 ? '-' : '+';
        int ax = x < 0 ? -x : x;
        char tmp[8];
        int m = 0;
        do { tmp[m++] = (char)('0' + ax % 10); ax /= 10; } while (ax);
        if (x > 0 && m < 2) tmp[m++] = '0';  // repr's "e+16" has two digits at least
        while (m) out[k++] = tmp[--m];
    }
    return k;
}
