// Sky background and foreground-star removal (paper §5 pre-processing).
#include "galaxy/core/error.h"
#include "galaxy/image/filters.h"
#include "galaxy/preprocess/preprocess.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace galaxy {

namespace {

constexpr double kMadToSigma = 1.4826; // sigma of a Gaussian per median absolute deviation

// Local robust sigma, 1.4826 x the median of |r| over a (2 rad + 1)^2 window, evaluated on a coarse
// grid (every rad/4 pixels) and taken from the nearest grid node; at least `floor`
std::vector<float> localSigma(const std::vector<float>& r, int w, int h, int rad, float floor)
{
    const int step = std::max(1, rad / 4);
    const int gw = (w + step - 1) / step, gh = (h + step - 1) / step;
    std::vector<float> grid(size_t(gw) * gh, floor);
    tbb::parallel_for(tbb::blocked_range<int>(0, gh), [&](const tbb::blocked_range<int>& rows) {
        std::vector<float> win;
        for (int gy = rows.begin(); gy < rows.end(); ++gy)
            for (int gx = 0; gx < gw; ++gx) {
                const int x = std::min(w - 1, gx * step + step / 2), y = std::min(h - 1, gy * step + step / 2);
                win.clear();
                for (int yy = std::max(0, y - rad); yy <= std::min(h - 1, y + rad); ++yy)
                    for (int xx = std::max(0, x - rad); xx <= std::min(w - 1, x + rad); ++xx) win.push_back(std::abs(r[size_t(yy) * w + xx]));
                if (!win.empty()) grid[size_t(gy) * gw + gx] = std::max(floor, float(kMadToSigma * medianInPlace(win)));
            }
    });
    std::vector<float> out(r.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) out[size_t(y) * w + x] = grid[size_t(y / step) * gw + x / step];
    return out;
}

// Harmonic inpainting of the pixels listed in `holes`, every channel: an onion-peel
// first guess from known neighbours, then successive over-relaxation of Laplace's equation with the
// surrounding pixels fixed (image edges are reflecting).
void inpaint(Band& band, const std::vector<size_t>& holes)
{
    if (holes.empty()) return;
    const int w = band.width, h = band.height, nc = band.channels;
    const int dx8[8] = {-1, 1, 0, 0, -1, 1, -1, 1}, dy8[8] = {0, 0, -1, 1, -1, -1, 1, 1};

    // First guess: peel the holes from their rims inward, each pixel the mean of its known 8-neighbours
    std::vector<uint8_t> known(band.pixelCount(), 1);
    for (size_t i : holes) known[i] = 0;
    std::vector<size_t> todo = holes, next, ready;
    std::vector<double> sum(nc);
    while (!todo.empty()) {
        next.clear();
        ready.clear();
        for (size_t i : todo) {
            const int x = int(i % w), y = int(i / w);
            int n = 0;
            std::fill(sum.begin(), sum.end(), 0.0);
            for (int k = 0; k < 8; ++k) {
                const int xx = x + dx8[k], yy = y + dy8[k];
                if (xx < 0 || yy < 0 || xx >= w || yy >= h || !known[size_t(yy) * w + xx]) continue;
                for (int c = 0; c < nc; ++c) sum[c] += band.at(xx, yy, c);
                ++n;
            }
            if (n == 0) {
                next.push_back(i);
                continue;
            }
            for (int c = 0; c < nc; ++c) band.data[i * nc + c] = float(sum[c] / n);
            ready.push_back(i);
        }
        if (ready.empty()) { // no known pixel anywhere: nothing to interpolate from
            for (size_t i : next)
                for (int c = 0; c < nc; ++c) band.data[i * nc + c] = 0.0f;
            break;
        }
        for (size_t i : ready) known[i] = 1; // a ring at a time, so the guess does not depend on order
        todo.swap(next);
    }

    // Laplace's equation on the holes, boundary values fixed: Gauss-Seidel with over-relaxation
    constexpr double kOmega = 1.85;
    constexpr int kMaxSweeps = 2000;
    for (int c = 0; c < nc; ++c) {
        double scale = 0.0;
        for (size_t i : holes) scale = std::max(scale, std::abs(double(band.data[i * nc + c])));
        const double tol = 1e-7 * std::max(scale, 1e-30);
        for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
            double change = 0.0;
            for (size_t i : holes) {
                const int x = int(i % w), y = int(i / w);
                double s = 0.0;
                int n = 0;
                for (int k = 0; k < 4; ++k) {
                    const int xx = x + dx8[k], yy = y + dy8[k];
                    if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                    s += band.at(xx, yy, c);
                    ++n;
                }
                float& v = band.data[i * nc + c];
                const double d = kOmega * (s / n - v);
                v = float(v + d);
                change = std::max(change, std::abs(d));
            }
            if (change < tol) break;
        }
    }
}

} // namespace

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

namespace {

const int kDx8[8] = {-1, 1, 0, 0, -1, 1, -1, 1}, kDy8[8] = {0, 0, -1, 1, -1, -1, 1, 1};

// Blanks (NaN in any channel): small holes inside the image are marked for inpainting, large or
// edge-touching blank regions are set to 0 (the subtracted sky).
void classifyBlanks(Band& band, size_t maxArea, StarMask& sm)
{
    const int w = band.width, h = band.height, nc = band.channels;
    const size_t n = band.pixelCount();
    enum : uint8_t { kFinite = 0, kBlank = 1, kVisited = 2 }; // flood-fill state, apart from the mask's codes
    std::vector<uint8_t> blank(n, kFinite);
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < nc; ++c)
            if (!std::isfinite(band.data[i * nc + c])) blank[i] = kBlank;
    std::vector<size_t> stack, comp;
    for (size_t s = 0; s < n; ++s) {
        if (blank[s] != kBlank) continue;
        comp.clear();
        stack.assign(1, s);
        blank[s] = kVisited;
        bool edge = false;
        while (!stack.empty()) {
            const size_t i = stack.back();
            stack.pop_back();
            comp.push_back(i);
            const int x = int(i % w), y = int(i / w);
            edge = edge || x == 0 || y == 0 || x == w - 1 || y == h - 1;
            for (int k = 0; k < 4; ++k) {
                const int xx = x + kDx8[k], yy = y + kDy8[k];
                if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                const size_t j = size_t(yy) * w + xx;
                if (blank[j] == kBlank) {
                    blank[j] = kVisited;
                    stack.push_back(j);
                }
            }
        }
        const StarMask::Pixel what = (!edge && comp.size() <= maxArea) ? StarMask::BlankInpainted : StarMask::BlankZeroed;
        for (size_t i : comp) {
            sm.mask[i] = what;
            if (what == StarMask::BlankZeroed)
                for (int c = 0; c < nc; ++c) band.data[i * nc + c] = 0.0f;
        }
        (what == StarMask::BlankInpainted ? sm.blanks_inpainted : sm.blanks_zeroed) += comp.size();
    }
}

// The luminance's excess R over its median-filtered (smooth) light S, the local noise of R, and the
// brightest smooth pixel (the nucleus).
struct Excess {
    std::vector<float> R, S, sigma;
    size_t nucleus = 0;
    float smax = 0.0f;
};

Excess luminanceExcess(const Band& band, const StarMask& sm, const StarOptions& opt)
{
    const int w = band.width, h = band.height;
    const size_t n = band.pixelCount();
    Excess e;
    std::vector<float> L = luminance(band).data;
    for (size_t i = 0; i < n; ++i)
        if (sm.mask[i] == StarMask::BlankInpainted) L[i] = std::numeric_limits<float>::quiet_NaN();
    e.S = medianFilter(L, w, h, std::max(1, opt.median_radius));
    float smax = -std::numeric_limits<float>::infinity();
    for (size_t i = 0; i < n; ++i)
        if (e.S[i] > smax) smax = e.S[i], e.nucleus = i;
    e.smax = smax > 0.0f ? smax : 0.0f;
    e.R.assign(n, 0.0f);
    for (size_t i = 0; i < n; ++i) e.R[i] = std::isnan(L[i]) || std::isnan(e.S[i]) ? 0.0f : L[i] - e.S[i];
    // Noise: the local robust sigma of the excess (the galaxy's own texture counts as noise, so arm
    // knots are not taken for stars), floored for quantised black skies
    e.sigma = localSigma(e.R, w, h, 2 * std::max(1, opt.median_radius), float(opt.sigma_floor * e.smax));
    return e;
}

// Seeds: local maxima of the excess above the noise and contrast limits, away from the nucleus,
// brightest first.
std::vector<size_t> starSeeds(const Excess& e, int w, int h, const StarOptions& opt)
{
    const double nx = double(e.nucleus % w), ny = double(e.nucleus / w);
    std::vector<size_t> seeds;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            const double r = e.R[i];
            if (!(r > opt.nsigma * e.sigma[i] && r > opt.contrast * std::max(0.0f, e.S[i]))) continue;
            if (std::hypot(x - nx, y - ny) < opt.nucleus_radius) continue;
            bool isMax = true;
            for (int k = 0; k < 8 && isMax; ++k) {
                const int xx = x + kDx8[k], yy = y + kDy8[k];
                if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                const float o = e.R[size_t(yy) * w + xx];
                isMax = o < r || (o == r && size_t(yy) * w + xx > i); // one seed on a plateau
            }
            if (isMax) seeds.push_back(i);
        }
    std::sort(seeds.begin(), seeds.end(), [&](size_t a, size_t b) { return e.R[a] > e.R[b]; });
    return seeds;
}

// The connected excess above the star's wing level within maxR of its peak s; empty when it is not a
// star: it fills most of that disk (extended galaxy light) or is elongated (knots along an arm; a star
// is round, a point source through a round PSF).
std::vector<size_t> starComponent(size_t s, const Excess& e, const StarMask& sm, int w, int h, int maxR, size_t maxArea,
                                  const StarOptions& opt, std::vector<uint8_t>& visit)
{
    constexpr double kWingFraction = 0.03; // of the peak excess
    const int sx = int(s % w), sy = int(s / w);
    const double lo = std::max(2.0 * double(e.sigma[s]), kWingFraction * e.R[s]);
    std::vector<size_t> comp, stack(1, s);
    visit[s] = 1;
    while (!stack.empty()) {
        const size_t i = stack.back();
        stack.pop_back();
        comp.push_back(i);
        const int x = int(i % w), y = int(i / w);
        for (int k = 0; k < 8; ++k) {
            const int xx = x + kDx8[k], yy = y + kDy8[k];
            if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
            if ((xx - sx) * (xx - sx) + (yy - sy) * (yy - sy) > maxR * maxR) continue;
            const size_t j = size_t(yy) * w + xx;
            if (visit[j] || sm.mask[j] == StarMask::BlankZeroed || !(e.R[j] > lo)) continue;
            visit[j] = 1;
            stack.push_back(j);
        }
    }
    for (size_t i : comp) visit[i] = 0;
    if (comp.size() > size_t(0.6 * double(maxArea))) return {};
    if (comp.size() >= 5) {
        double s0 = 0, s1x = 0, s1y = 0, sxx = 0, syy = 0, sxy = 0;
        for (size_t i : comp) {
            const double wt = e.R[i], x = double(i % w) - sx, y = double(i / w) - sy;
            s0 += wt, s1x += wt * x, s1y += wt * y, sxx += wt * x * x, syy += wt * y * y, sxy += wt * x * y;
        }
        const double mx = s1x / s0, my = s1y / s0;
        const double a = sxx / s0 - mx * mx, c = syy / s0 - my * my, b = sxy / s0 - mx * my;
        const double rad = std::sqrt(0.25 * (a - c) * (a - c) + b * b), l1 = 0.5 * (a + c) + rad, l2 = 0.5 * (a + c) - rad;
        if (!(l1 > 0.0) || std::sqrt(std::max(0.0, l2) / l1) < opt.min_roundness) return {};
    }
    return comp;
}

// Marks the star's pixels, grown by `grow` pixels for the halo, as StarMask::StarRemoved.
void markStar(size_t s, const std::vector<size_t>& comp, const Excess& e, int w, int h, int grow, StarMask& sm)
{
    StarMask::Star star;
    star.x = double(s % w);
    star.y = double(s / w);
    star.peak = e.R[s];
    const int g = std::max(0, grow);
    for (size_t i : comp) {
        const int x = int(i % w), y = int(i / w);
        for (int yy = std::max(0, y - g); yy <= std::min(h - 1, y + g); ++yy)
            for (int xx = std::max(0, x - g); xx <= std::min(w - 1, x + g); ++xx) {
                if ((xx - x) * (xx - x) + (yy - y) * (yy - y) > g * g) continue;
                uint8_t& m = sm.mask[size_t(yy) * w + xx];
                if (m == StarMask::Kept) {
                    m = StarMask::StarRemoved;
                    ++star.pixels;
                }
            }
    }
    sm.star_pixels += star.pixels;
    sm.stars.push_back(star);
}

} // namespace

StarMask removeStars(Band& band, const StarOptions& opt)
{
    const int w = band.width, h = band.height;
    const size_t n = band.pixelCount();
    StarMask sm;
    sm.width = w;
    sm.height = h;
    sm.mask.assign(n, StarMask::Kept);
    const int maxR = std::max(1, opt.max_radius);
    const size_t maxArea = size_t(std::ceil(M_PI * maxR * maxR));

    classifyBlanks(band, maxArea, sm);
    const Excess e = luminanceExcess(band, sm, opt);
    std::vector<uint8_t> visit(n, 0);
    for (size_t s : starSeeds(e, w, h, opt)) {
        if (sm.mask[s] != StarMask::Kept) continue;
        const std::vector<size_t> comp = starComponent(s, e, sm, w, h, maxR, maxArea, opt, visit);
        if (!comp.empty()) markStar(s, comp, e, w, h, opt.grow, sm);
    }

    // Replace stars and small blanks from their surroundings
    std::vector<size_t> holes;
    for (size_t i = 0; i < n; ++i)
        if (sm.mask[i] == StarMask::StarRemoved || sm.mask[i] == StarMask::BlankInpainted) holes.push_back(i);
    inpaint(band, holes);
    return sm;
}

} // namespace galaxy
