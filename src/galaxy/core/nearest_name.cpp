#include "galaxy/core/nearest_name.h"

#include <algorithm>

namespace galaxy {

std::size_t editDistance(const std::string& a, const std::string& b)
{
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diag = up;
        }
    }
    return row[b.size()];
}

std::string nearestName(const std::string& name, const std::vector<std::string>& known, std::size_t maxEdits)
{
    std::string best;
    std::size_t bestD = maxEdits + 1;
    for (const std::string& k : known)
        if (const std::size_t d = editDistance(name, k); d < bestD) bestD = d, best = k;
    return best;
}

} // namespace galaxy
