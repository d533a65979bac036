#pragma once
// Numbers in messages and notes: the shortest text of v to `digits` significant digits ("59.1", "0.003", "1e+06"),
// as std::ostream prints it. The one formatter of the pre-processing's errors and notes.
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

} // namespace galaxy
