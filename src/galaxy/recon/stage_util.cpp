// What several stages share (recon_stages.h): the quality presets, the map's size and coarse-to-fine levels, the
// area-weighted resampling of a square onto the map and a map as an image.
#include "galaxy/recon/recon_stages.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace galaxy::recon_detail {

Preset preset(Quality q)
{
    switch (q) {
    case Quality::Draft: return {128, 1e-3, 6, 3e-3};
    case Quality::Standard: return {256, 5e-4, 12, 1e-3};
    case Quality::Final: return {512, 2e-4, 20, 3e-4};
    }
    return {256, 1e-4, 12, 1e-3};
}

int requestedMapRes(const ReconOptions& opt) { return opt.map_res > 0 ? opt.map_res : preset(opt.quality).map_res; }

int fitLevels(int n, bool dense)
{
    int levels = 1;
    if (!dense)
        while ((n >> levels) >= 32 && (n >> levels) % 2 == 0 && levels < 4) ++levels;
    return levels;
}

std::vector<float> resampleSquare(const std::vector<float>& src, int F, int c, int n)
{
    std::vector<float> dst(size_t(n) * n * c, std::numeric_limits<float>::quiet_NaN());
    const double s = double(F) / n;
    for (int j = 0; j < n; ++j) {
        const double y0 = j * s, y1 = (j + 1) * s;
        for (int i = 0; i < n; ++i) {
            const double x0 = i * s, x1 = (i + 1) * s;
            for (int ch = 0; ch < c; ++ch) {
                double sum = 0, wsum = 0, area = 0;
                for (int y = int(std::floor(y0)); y < int(std::ceil(y1)) && y < F; ++y) {
                    const double wy = std::min(y1, y + 1.0) - std::max(y0, double(y));
                    for (int x = int(std::floor(x0)); x < int(std::ceil(x1)) && x < F; ++x) {
                        const double wx = std::min(x1, x + 1.0) - std::max(x0, double(x));
                        const double w = wx * wy;
                        if (w <= 0) continue;
                        area += w;
                        const float v = src[(size_t(y) * F + x) * c + ch];
                        if (!std::isfinite(v)) continue;
                        sum += w * v;
                        wsum += w;
                    }
                }
                if (wsum >= 0.5 * area && wsum > 0) dst[(size_t(j) * n + i) * c + ch] = float(sum / wsum);
            }
        }
    }
    return dst;
}

ImageRGB toImage(const std::vector<float>& rgb, int n)
{
    ImageRGB img(n, n);
    img.data = rgb;
    return img;
}

} // namespace galaxy::recon_detail
