#pragma once
// Small image filters shared by the pre-processing stages and recon's maps (NaN-aware).
#include "galaxy/core/stats.h" // median, quantile
#include "galaxy/image/image.h"

#include <vector>

namespace galaxy {

/// Channel c of img, as a one-channel image.
Image<float> channelOf(const Image<float>& img, int c);

/// Box blur of half-width r (separable), NaN pixels left out of each window; NaN where the whole window is NaN.
Image<float> boxBlur(const Image<float>& img, int r);

/// Gaussian blur of standard deviation sigma (px; separable, truncated at 3 sigma), NaN pixels and taps beyond the
/// edge left out and the weights renormalised; NaN where no finite pixel is in reach. sigma <= 0: a copy.
Image<float> gaussianBlur(const Image<float>& img, double sigma);

/// Median filter over a (2r+1)^2 window, NaN ignored (NaN where the whole window is NaN): windowMedians at every
/// pixel.
Image<float> medianFilter(const Image<float>& img, int r);

/// The medians of img's non-NaN pixels in the (2r+1)^2 windows (cut by the border) centred on every (xs[i], ys[j]),
/// at [j * xs.size() + i]: the middle value, or the mean of the two middle ones (as median()); NaN where a window
/// holds none. xs must not decrease. Each row of centres slides one window across a histogram of the picture's
/// ranks (its distinct values, radix-sorted once), so a step costs the columns that leave and enter it, whatever
/// the window's size.
std::vector<double> windowMedians(const Image<float>& img, int r, const std::vector<int>& xs, const std::vector<int>& ys);

/// The connected parts (4-neighbours) of the pixels set in `in`, each in raster order, the parts in the raster
/// order of their first pixels.
std::vector<std::vector<size_t>> connectedParts(const Mask& in);

/// Harmonic inpainting of the pixels listed in `holes` (flat pixel indices), every channel: an onion-peel first
/// guess from known neighbours, then successive over-relaxation of Laplace's equation with the surrounding pixels
/// fixed (image edges are reflecting). A hole with no known pixel anywhere becomes 0.
void inpaintHarmonic(Image<float>& img, const std::vector<size_t>& holes);

} // namespace galaxy
