#pragma once
// "Did you mean ...?" for a misspelt name (a CLI flag, a catalogue key).
//
//   const std::string best = galaxy::nearestName("inclinaton", {"inclination", "azimuth"}); // "inclination"
#include <cstddef>
#include <string>
#include <vector>

namespace galaxy {

/// The Levenshtein distance between a and b (insertions, deletions and substitutions of one character).
std::size_t editDistance(const std::string& a, const std::string& b);

/// The first of `known` nearest to `name` within maxEdits edits; "" when none is that near.
std::string nearestName(const std::string& name, const std::vector<std::string>& known, std::size_t maxEdits = 3);

} // namespace galaxy
