// Geometric moments up to second order and the disk geometry they imply (paper §5).
#include "galaxy/core/error.h"
#include "galaxy/image/filters.h"
#include "galaxy/core/format.h"
#include "galaxy/preprocess/preprocess.h"

#include <glm/trigonometric.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace galaxy {

void checkHasSignal(const Band& band)
{
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (float v : band.data)
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    if (lo > hi) throw InputError(band.path + ": every pixel is blank (NaN or infinite): no image to reconstruct");
    if (lo == hi) throw InputError(band.path + ": the image is constant (every pixel is " + formatNumber(lo) + "): no galaxy in it");
}

namespace {

// The galaxy's detection: the blurred image, its sky and its brightest pixel.
struct Detection {
    Image<float> blurred;
    double level = 0.0, sigma = 0.0, height = 0.0;
    size_t peak = 0;
};

// Finds the galaxy: the blurred image's peak must stand well above the blurred noise.
Detection detectPeak(const Band& band, const Image<float>& L, const MomentOptions& opt, Moments& m)
{
    Band blurred(boxBlur(L, std::max(0, opt.smooth_radius)));
    blurred.path = band.path;
    const SkyEstimate sky = estimateSky(blurred);
    Detection d;
    d.level = sky.level[0];
    double peakValue = -std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < blurred.data.size(); ++i)
        if (blurred.data[i] > peakValue) peakValue = blurred.data[i], d.peak = i;
    d.height = peakValue - d.level;
    if (!(d.height > 0.0)) throw InputError(band.path + ": no light above the sky: no galaxy in the image");
    d.sigma = std::max(sky.sigma[0], opt.sigma_floor * d.height);
    m.peak_sigma = d.height / d.sigma;
    if (m.peak_sigma < opt.min_peak_sigma) {
        throw InputError(band.path + ": no galaxy found: the brightest (blurred) feature is only " + formatNumber(m.peak_sigma) +
                         " noise sigmas above the sky, " + formatNumber(opt.min_peak_sigma) + " needed (pure noise?)");
    }
    d.blurred = std::move(blurred);
    return d;
}

// The galaxy region: blurred pixels above the threshold, 8-connected to the peak (m.region, m.pixels).
void growRegion(const Band& band, const Detection& d, const MomentOptions& opt, Moments& m)
{
    const int w = band.width, h = band.height;
    const double t = d.level + std::max(opt.threshold_sigma * d.sigma, opt.threshold_fraction * d.height);
    m.region = Mask(w, h);
    std::vector<size_t> stack(1, d.peak);
    m.region[d.peak] = 1;
    while (!stack.empty()) {
        const size_t i = stack.back();
        stack.pop_back();
        ++m.pixels;
        const int x = int(i % w), y = int(i / w);
        for (int yy = std::max(0, y - 1); yy <= std::min(h - 1, y + 1); ++yy)
            for (int xx = std::max(0, x - 1); xx <= std::min(w - 1, x + 1); ++xx) {
                const size_t j = size_t(yy) * w + xx;
                if (!m.region[j] && d.blurred[j] > t) m.region[j] = 1, stack.push_back(j);
            }
    }
    if (m.pixels < opt.min_pixels) {
        throw InputError(band.path + ": no galaxy found: the region above the sky around the brightest feature has only " +
                         std::to_string(m.pixels) + " pixels, " + std::to_string(opt.min_pixels) + " needed");
    }
}

// Zeroth and first moments, then central second moments (two passes, in double), over the region.
void regionMoments(const Band& band, const Image<float>& L, const MomentOptions& opt, Moments& m)
{
    const int w = band.width;
    const size_t n = band.pixelCount();
    const auto weight = [&](size_t i) {
        if (!m.region[i]) return 0.0;
        if (opt.isophote) return 1.0;
        const float v = L[i];
        return std::isfinite(v) && v > 0.0f ? double(v) : 0.0;
    };
    double s0 = 0.0, sx = 0.0, sy = 0.0;
    for (size_t i = 0; i < n; ++i) {
        const double wt = weight(i);
        s0 += wt;
        sx += wt * double(i % w);
        sy += wt * double(i / w);
    }
    if (!(s0 > 0.0)) throw InputError(band.path + ": no positive light in the galaxy region");
    m.flux = s0;
    m.cx = sx / s0;
    m.cy = sy / s0;
    double sxx = 0.0, syy = 0.0, sxy = 0.0;
    for (size_t i = 0; i < n; ++i) {
        const double wt = weight(i);
        if (wt == 0.0) continue;
        const double dx = double(i % w) - m.cx, dy = double(i / w) - m.cy;
        sxx += wt * dx * dx;
        syy += wt * dy * dy;
        sxy += wt * dx * dy;
    }
    m.mxx = sxx / s0;
    m.myy = syy / s0;
    m.mxy = sxy / s0;
}

// Eigen-decomposition of the 2x2 moment matrix; PA counter-clockwise from +x toward up (-y).
void principalAxes(Moments& m)
{
    const double mxyUp = -m.mxy;
    const double half = 0.5 * (m.mxx + m.myy);
    const double rad = std::sqrt(0.25 * (m.mxx - m.myy) * (m.mxx - m.myy) + m.mxy * m.mxy);
    const double l1 = half + rad, l2 = std::max(0.0, half - rad);
    m.major_px = std::sqrt(l1);
    m.minor_px = std::sqrt(l2);
    m.axis_ratio = l1 > 0.0 ? std::sqrt(l2 / l1) : 1.0;
    double pa = 0.5 * glm::degrees(std::atan2(2.0 * mxyUp, m.mxx - m.myy));
    if (pa < 0.0) pa += 180.0;
    m.pa_deg = pa >= 180.0 ? pa - 180.0 : pa;
}

} // namespace

Moments measureMoments(const Band& band, const MomentOptions& opt)
{
    checkHasSignal(band);
    const Image<float> L = luminance(band);
    Moments m;
    const Detection d = detectPeak(band, L, opt, m);
    growRegion(band, d, opt, m);
    regionMoments(band, L, opt, m);
    principalAxes(m);
    return m;
}

double inclinationFromAxisRatio(double q, double q0)
{
    if (q >= 1.0) return 0.0;
    if (q <= q0) return 90.0;
    const double c2 = (q * q - q0 * q0) / (1.0 - q0 * q0);
    return glm::degrees(std::acos(std::sqrt(std::clamp(c2, 0.0, 1.0))));
}

Geometry galaxyGeometry(const Moments& m, const DeprojectOptions& opt, const std::string& path)
{
    if (!(opt.q0 >= 0.0 && opt.q0 < 1.0)) throw InputError("intrinsic flattening q0 must be in [0, 1), got " + formatNumber(opt.q0));
    Geometry g;
    g.cx = opt.centre ? (*opt.centre)[0] : m.cx;
    g.cy = opt.centre ? (*opt.centre)[1] : m.cy;
    g.pa_deg = opt.pa_deg ? std::fmod(std::fmod(*opt.pa_deg, 180.0) + 180.0, 180.0) : m.pa_deg;
    g.axis_ratio = m.axis_ratio;
    g.inclination_deg = opt.inclination_deg ? *opt.inclination_deg : inclinationFromAxisRatio(m.axis_ratio, opt.q0);
    if (!(g.inclination_deg >= 0.0 && g.inclination_deg <= 90.0)) {
        throw InputError(path + ": inclination " + formatNumber(g.inclination_deg) + " deg is outside [0, 90]");
    }
    // De-projection stretches the minor axis by 1/cos i: ill-conditioned toward edge-on
    if (g.inclination_deg > opt.max_inclination_deg) {
        if (opt.inclination_deg)
            throw InputError(path + ": the given inclination " + formatNumber(g.inclination_deg) + " deg (" + opt.override_name +
                             ") exceeds the de-projection limit of " + formatNumber(opt.max_inclination_deg) + " deg (" + opt.limit_name +
                             "); raise the limit to de-project this close to edge-on");
        throw InputError(path + ": inclination " + formatNumber(g.inclination_deg) + " deg (axis ratio " + formatNumber(m.axis_ratio) +
                         ") is beyond the de-projection limit of " + formatNumber(opt.max_inclination_deg) +
                         " deg (too close to edge-on to de-project); raise the limit (" + opt.limit_name + ") "
                         "or override the inclination (" + opt.override_name + ") if you know better");
    }
    return g;
}

} // namespace galaxy
