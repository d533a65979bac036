#pragma once
// Small image filters shared by the pre-processing stages (single-channel Image<float>s, NaN-aware).
#include "galaxy/core/stats.h" // median, quantile
#include "galaxy/image/image.h"

#include <vector>

namespace galaxy {

/// Box blur of half-width r (separable), NaN pixels left out of each window; NaN where the whole window is NaN.
Image<float> boxBlur(const Image<float>& img, int r);

/// Median filter over a (2r+1)^2 window, NaN ignored (NaN where the whole window is NaN).
Image<float> medianFilter(const Image<float>& img, int r);

} // namespace galaxy
