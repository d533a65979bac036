#pragma once
// Numbers in messages, notes and reports: formatNumber, the shortest text of v to `digits` significant digits ("59.1",
// "0.003", "1e+06"), as std::ostream prints it (the pre-processing's errors and notes); formatWith, v through a printf
// format with one floating-point conversion ("%.2f dB"), as report.html and batch's index.html print their tables.
#include <cstdio>
#include <sstream>
#include <string>

namespace galaxy {

inline std::string formatNumber(double v, int digits = 3)
{
    std::ostringstream s;
    s.precision(digits);
    s << v;
    return s.str();
}

inline std::string formatWith(const char* printfFormat, double v)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, printfFormat, v);
    return buf;
}

} // namespace galaxy
