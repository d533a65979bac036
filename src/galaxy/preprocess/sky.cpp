// Sky background (paper §5 pre-processing): the border frame's sigma-clipped level and noise per channel.
#include "galaxy/core/error.h"
#include "galaxy/core/stats.h"
#include "galaxy/preprocess/preprocess.h"

#include <algorithm>
#include <cmath>

namespace galaxy {

SkyEstimate estimateSky(const Band& band, const SkyOptions& opt)
{
    const int w = band.width, h = band.height;
    SkyEstimate sky;
    sky.border = std::clamp(int(std::lround(opt.border_fraction * std::min(w, h))), 2, std::max(1, std::min(w, h) / 2));
    const int b = sky.border;
    std::vector<float> vals, dev;
    for (int c = 0; c < band.channels; ++c) {
        // The border frame's finite pixels
        vals.clear();
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                if (x >= b && x < w - b && y >= b && y < h - b) continue;
                const float v = band.at(x, y, c);
                if (std::isfinite(v)) vals.push_back(v);
            }
        if (vals.empty()) throw InputError(band.path + ": no finite pixel in the image border, so no sky estimate");

        // Sigma-clipped median: iterate median and robust sigma, drop pixels beyond clip_sigma
        double level = 0.0, sigma = 0.0;
        for (int it = 0; it < opt.max_iterations; ++it) {
            level = medianInPlace(vals);
            dev.resize(vals.size());
            for (size_t i = 0; i < vals.size(); ++i) dev[i] = float(std::abs(vals[i] - level));
            sigma = kMadToSigma * medianInPlace(dev);
            const double lim = opt.clip_sigma * sigma;
            const size_t before = vals.size();
            std::erase_if(vals, [&](float v) { return std::abs(v - level) > lim; });
            if (vals.size() == before || vals.empty()) break;
        }
        if (!vals.empty()) level = medianInPlace(vals); // the median of the kept pixels
        sky.level.push_back(level);
        sky.sigma.push_back(sigma);
        if (c == 0) sky.samples = vals.size();
    }
    return sky;
}

void subtractSky(Band& band, const SkyEstimate& sky)
{
    for (size_t i = 0; i < band.pixelCount(); ++i)
        for (int c = 0; c < band.channels; ++c) band.data[i * band.channels + c] -= float(sky.level[c]);
}

} // namespace galaxy
