#pragma once
// Small image filters shared by the pre-processing stages (single channel, row-major, NaN-aware).
#include <vector>

namespace galaxy {

/// Box blur of half-width r (separable), NaN pixels left out of each window; NaN where the whole window is NaN.
std::vector<float> boxBlur(const std::vector<float>& img, int w, int h, int r);

/// Median filter over a (2r+1)^2 window, NaN ignored (NaN where the whole window is NaN).
std::vector<float> medianFilter(const std::vector<float>& img, int w, int h, int r);

/// Median of v (reorders v; v must not be empty; the mean of the two middle values for an even size).
double median(std::vector<float>& v);

} // namespace galaxy
