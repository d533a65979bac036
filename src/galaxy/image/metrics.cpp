// Image comparison metrics: see metrics.h.
//
// Ours, not OpenImageIO's ImageBufAlgo::compare: the channels' pixels must be left out where either image is NaN
// (no data, or a channel a single-band fit does not use), and the peak is the reference's, as fit.json documents.
#include "galaxy/image/metrics.h"

#include "galaxy/core/error.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace galaxy {

glm::dvec3 psnr(const ImageRGB& a, const ImageRGB& ref)
{
    if (a.width != ref.width || a.height != ref.height) throw InputError("PSNR of images of different sizes");
    glm::dvec3 out(0.0);
    for (int ch = 0; ch < 3; ++ch) {
        double peak = 0, se = 0;
        size_t cnt = 0;
        for (size_t q = 0; q < size_t(a.width) * a.height; ++q) {
            const float x = a.data[3 * q + ch], r = ref.data[3 * q + ch];
            if (!std::isfinite(x) || !std::isfinite(r)) continue;
            peak = std::max(peak, double(r));
            se += double(x - r) * (x - r);
            ++cnt;
        }
        if (cnt == 0) { out[ch] = std::numeric_limits<double>::quiet_NaN(); continue; }
        const double mse = se / cnt;
        out[ch] = mse > 0 ? 10.0 * std::log10(peak * peak / mse) : std::numeric_limits<double>::infinity();
    }
    return out;
}

ImageScores scores(const ImageRGB& render, const ImageRGB& target, bool mono)
{
    ImageRGB a = render, t = target;
    if (mono)
        for (size_t q = 0; q < t.data.size(); ++q)
            if (q % 3 != 1) t.data[q] = a.data[q] = std::numeric_limits<float>::quiet_NaN();
    ImageScores s;
    s.psnr_db = psnr(a, t);
    for (size_t q = 0; q < t.data.size(); ++q)
        if (std::isfinite(t.data[q]) && std::isfinite(a.data[q])) s.ssd[int(q % 3)] += double(a.data[q] - t.data[q]) * (a.data[q] - t.data[q]);
    return s;
}

} // namespace galaxy
