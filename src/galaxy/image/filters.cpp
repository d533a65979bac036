// Small image filters: see filters.h.
//
// Written here, not taken from OpenImageIO's ImageBufAlgo::convolve and median_filter: those have no blank pixel (a
// NaN enters every window it touches), and here a masked star or the picture's border must simply be left out of
// the window. OpenImageIO is also a module opened on first use (oiio_module.h), which the pre-processing does not
// need to load.
#include "galaxy/image/filters.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace galaxy {

Image<float> boxBlur(const Image<float>& img, int r)
{
    const int w = img.width, h = img.height;
    std::vector<double> sum(img.size(), 0.0), cnt(img.size(), 0.0);
    std::vector<double> rs(img.size(), 0.0), rc(img.size(), 0.0);
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0, c = 0.0;
                for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) {
                    const float v = img[size_t(y) * w + xx];
                    if (!std::isnan(v)) s += v, c += 1.0;
                }
                rs[size_t(y) * w + x] = s;
                rc[size_t(y) * w + x] = c;
            }
    });
    Image<float> out(w, h);
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0, c = 0.0;
                for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) {
                    s += rs[size_t(yy) * w + x];
                    c += rc[size_t(yy) * w + x];
                }
                out[size_t(y) * w + x] = c > 0.0 ? float(s / c) : std::numeric_limits<float>::quiet_NaN();
            }
    });
    return out;
}

Image<float> medianFilter(const Image<float>& img, int r)
{
    // Each row slides a sorted window: one column leaves and one enters per pixel (binary search and a short
    // move of at most (2r + 1)^2 floats), instead of selecting the median afresh from the whole window (the
    // star finder's 15 x 15 window on a 512^2 photograph: a third of `galaxyvdb geometry`'s time). The same
    // median: the middle value, or the mean of the two middle ones.
    const int w = img.width, h = img.height;
    Image<float> out(w, h, 1, std::numeric_limits<float>::quiet_NaN());
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        std::vector<float> win;
        win.reserve(size_t(2 * r + 1) * (2 * r + 1));
        const auto column = [&](int y, int xx, bool add) {
            for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) {
                const float v = img[size_t(yy) * w + xx];
                if (std::isnan(v)) continue;
                const auto at = std::lower_bound(win.begin(), win.end(), v);
                if (add) win.insert(at, v);
                else win.erase(at);
            }
        };
        for (int y = rows.begin(); y < rows.end(); ++y) {
            win.clear();
            for (int xx = 0; xx <= std::min(w - 1, r); ++xx) column(y, xx, true);
            for (int x = 0; x < w; ++x) {
                if (x > 0 && x - r - 1 >= 0) column(y, x - r - 1, false);
                if (x > 0 && x + r < w) column(y, x + r, true);
                const size_t n = win.size(), k = n / 2;
                if (n) out[size_t(y) * w + x] = n % 2 ? win[k] : float(0.5 * (double(win[k - 1]) + double(win[k])));
            }
        }
    });
    return out;
}

} // namespace galaxy
