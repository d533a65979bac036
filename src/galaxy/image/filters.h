#pragma once
// Small image filters shared by the pre-processing stages (single channel, row-major, NaN-aware).
#include "galaxy/core/stats.h" // median, quantile

#include <vector>

namespace galaxy {

/// Box blur of half-width r (separable), NaN pixels left out of each window; NaN where the whole window is NaN.
std::vector<float> boxBlur(const std::vector<float>& img, int w, int h, int r);

/// Median filter over a (2r+1)^2 window, NaN ignored (NaN where the whole window is NaN).
std::vector<float> medianFilter(const std::vector<float>& img, int w, int h, int r);

} // namespace galaxy
