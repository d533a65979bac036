// Foreground-star removal and blank filling (paper §5 pre-processing).
#include "galaxy/core/error.h"
#include "galaxy/core/least_squares.h"
#include "galaxy/core/polar.h"
#include "galaxy/core/stats.h"
#include "galaxy/image/filters.h"
#include "galaxy/preprocess/preprocess.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

namespace galaxy {

namespace {

// Local robust sigma, 1.4826 x the median of |r| over a (2 rad + 1)^2 window, evaluated on a coarse
// grid (every rad/4 pixels) and taken from the nearest grid node; at least `floor`
Image<float> localSigma(const Image<float>& r, int rad, float floor)
{
    const int w = r.width, h = r.height;
    const int step = std::max(1, rad / 4);
    const int gw = (w + step - 1) / step, gh = (h + step - 1) / step;
    std::vector<int> xs(static_cast<size_t>(gw)), ys(static_cast<size_t>(gh));
    for (int gx = 0; gx < gw; ++gx) xs[size_t(gx)] = std::min(w - 1, gx * step + step / 2);
    for (int gy = 0; gy < gh; ++gy) ys[size_t(gy)] = std::min(h - 1, gy * step + step / 2);
    Image<float> dev(w, h);
    for (size_t i = 0; i < dev.size(); ++i) dev[i] = std::abs(r[i]);
    const std::vector<double> mad = windowMedians(dev, rad, xs, ys);
    std::vector<float> grid(mad.size(), floor);
    for (size_t g = 0; g < mad.size(); ++g)
        if (std::isfinite(mad[g])) grid[g] = std::max(floor, float(kMadToSigma * mad[g]));
    Image<float> out(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) out[size_t(y) * w + x] = grid[size_t(y / step) * gw + x / step];
    return out;
}

const int kDx8[8] = {-1, 1, 0, 0, -1, 1, -1, 1}, kDy8[8] = {0, 0, -1, 1, -1, -1, 1, 1};

// Blanks (NaN in any channel): small holes inside the image are marked for inpainting, large or
// edge-touching blank regions are set to 0 (the subtracted sky).
void classifyBlanks(Band& band, size_t maxArea, StarMask& sm)
{
    const int w = band.width, h = band.height, nc = band.channels;
    const size_t n = band.pixelCount();
    Mask blank(w, h);
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < nc; ++c)
            if (!std::isfinite(band.data[i * nc + c])) blank[i] = 1;
    for (const std::vector<size_t>& comp : connectedParts(blank)) {
        const bool edge = std::any_of(comp.begin(), comp.end(), [&](size_t i) {
            const int x = int(i % w), y = int(i / w);
            return x == 0 || y == 0 || x == w - 1 || y == h - 1;
        });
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
    Image<float> R, S, sigma;
    size_t nucleus = 0;
    float smax = 0.0f;

    /// On the galaxy's bright disk, where its texture is: the smooth light at least 5% of its maximum.
    bool onDisk(size_t i) const { return S[i] >= 0.05f * smax; }
};

Excess luminanceExcess(const Band& band, const StarMask& sm, const StarOptions& opt)
{
    const int w = band.width, h = band.height;
    const size_t n = band.pixelCount();
    Excess e;
    Image<float> L = luminance(band);
    for (size_t i = 0; i < n; ++i)
        if (sm.mask[i] == StarMask::BlankInpainted) L[i] = std::numeric_limits<float>::quiet_NaN();
    e.S = medianFilter(L, std::max(1, opt.median_radius));
    float smax = -std::numeric_limits<float>::infinity();
    for (size_t i = 0; i < n; ++i)
        if (e.S[i] > smax) smax = e.S[i], e.nucleus = i;
    e.smax = smax > 0.0f ? smax : 0.0f;
    e.R = Image<float>(w, h);
    for (size_t i = 0; i < n; ++i) e.R[i] = std::isnan(L[i]) || std::isnan(e.S[i]) ? 0.0f : L[i] - e.S[i];
    // Noise: the local robust sigma of the excess (the galaxy's own texture counts as noise, so arm
    // knots are not taken for stars), floored for quantised black skies
    e.sigma = localSigma(e.R, 2 * std::max(1, opt.median_radius), float(opt.sigma_floor * e.smax));
    return e;
}

// Seeds: local maxima of the excess above the noise and the lower contrast limit, away from the nucleus,
// brightest first.
std::vector<size_t> starSeeds(const Excess& e, const StarOptions& opt)
{
    const int w = e.R.width, h = e.R.height;
    const double nx = double(e.nucleus % w), ny = double(e.nucleus / w);
    std::vector<size_t> seeds;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            const double r = e.R[i];
            if (!(r > opt.nsigma * e.sigma[i] && r > std::min(opt.low_contrast, opt.contrast) * std::max(0.0f, e.S[i]))) continue;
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

// The connected excess above the star's wing level (wingFraction of its peak excess, at least 2 sigmas)
// within maxR of its peak s; empty when it is not a star: it fills most of that disk (extended galaxy
// light) or is elongated (knots along an arm; a star is round, a point source through a round PSF).
// Downhill, the outline only descends from the peak: a step up by more than 2 noise sigmas is a neighbour's
// slope, where the outline stops (SExtractor's deblending at the saddle). In a crowded field a star's 3%
// outline otherwise runs into its neighbours' and fails the size or roundness test.
// `touched` is set when the outline reaches a pixel of `stars` (a star's outline, if any): it ran into its wings.
// With `elongated`, a component of any roundness is returned (a blend's outline: outlineSource).
std::vector<size_t> starComponent(size_t s, const Excess& e, const StarMask& sm, int maxR, size_t maxArea, const StarOptions& opt, Mask& visit,
                                  const Mask* stars, double wingFraction, bool downhill, bool& touched, bool elongated = false)
{
    const int w = e.R.width, h = e.R.height;
    const int sx = int(s % w), sy = int(s / w);
    const double lo = std::max(2.0 * double(e.sigma[s]), wingFraction * e.R[s]);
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
            if (stars && (*stars)[j] && e.R[j] > lo) touched = true;
            if (visit[j] || sm.mask[j] == StarMask::BlankZeroed || !(e.R[j] > lo)) continue;
            if (downhill && e.R[j] > e.R[i] + 2.0f * e.sigma[j]) continue;
            visit[j] = 1;
            stack.push_back(j);
        }
    }
    for (size_t i : comp) visit[i] = 0;
    if (comp.size() > size_t(0.6 * double(maxArea))) return {};
    if (comp.size() >= 5 && !elongated) {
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

// The wing levels, as fractions of a source's peak excess, at which its outline is sought in turn.
constexpr std::array<double, 3> kWingLevels{0.03, 0.1, 0.3};
// A source's width is compared with the PSF's at the top of its profile, least touched by what lies around it.
constexpr double kTopLevel = 0.3;

// A compact source and what decides whether it is a star: its contrast over the smooth light, the width
// of its core, its colour relative to the stellar locus and whether its core is flat-topped (saturated).
struct Candidate {
    size_t seed = 0;
    std::vector<size_t> comp;
    double contrast = 0;   // excess / smooth light at the peak
    double rms = 0;        // rms radius of the excess over comp (px)
    double radius = 0;     // farthest comp pixel from the peak (px)
    double cx = 0, cy = 0; // the excess-weighted centroid (a clipped plateau's peak pixel is anywhere on it)
    double colour = std::numeric_limits<double>::quiet_NaN(); // ln G - (ln R + ln B)/2 of the excess
    double tint = std::numeric_limits<double>::quiet_NaN();   // ln R - ln B of the excess: how red (cool or reddened)
    double colour_noise = 0;
    bool saturated = false;
    bool bright = false;   // saturated, or its excess reaches half the picture's brightest level: halo and spikes
    bool on_disk = false;  // the smooth light under it is at least 5% of its maximum: the disk's texture
    size_t level = 0;      // its outline's wing level, kWingLevels[level] of its peak (> 0: on the disk's texture)
    double rms_top = 0;    // rms radius of its top, the excess above kTopLevel of its peak: the PSF's width test
    bool blend = false;    // not round, but as narrow as the PSF across (outlineSource): a blend of point sources
    double skirt = 0;      // its excess 4 PSF rms out (median of eight sectors) / its peak: a star's is near 0,
                           // a compact companion's extended light is not
};

// Per channel, the excess of comp over the median of a ring just outside it, summed; from those the
// source's colour coordinate and its noise. NaN when a channel's excess is not positive (or one channel).
void measureColour(const Band& band, Candidate& c)
{
    if (band.channels < 3) return;
    const int w = band.width, h = band.height, nc = band.channels;
    const int sx = int(c.seed % w), sy = int(c.seed / w);
    const double r0 = c.radius + 2.0, r1 = c.radius + 4.5;
    std::array<std::vector<float>, 3> ring;
    for (int y = std::max(0, int(sy - r1)); y <= std::min(h - 1, int(sy + r1)); ++y)
        for (int x = std::max(0, int(sx - r1)); x <= std::min(w - 1, int(sx + r1)); ++x) {
            const double d = std::hypot(x - sx, y - sy);
            if (d < r0 || d > r1) continue;
            for (int k = 0; k < 3; ++k)
                if (const float v = band.at(x, y, k); std::isfinite(v)) ring[k].push_back(v);
        }
    if (ring[0].size() < 8) return;
    std::array<double, 3> bg{}, sig{}, ex{};
    for (int k = 0; k < 3; ++k) {
        bg[k] = medianInPlace(ring[k]);
        for (float& v : ring[k]) v = float(std::abs(v - bg[k]));
        sig[k] = kMadToSigma * medianInPlace(ring[k]);
    }
    for (size_t i : c.comp)
        for (int k = 0; k < 3; ++k) ex[k] += band.data[i * nc + k] - bg[k];
    if (!(ex[0] > 0 && ex[1] > 0 && ex[2] > 0)) return;
    c.colour = std::log(ex[1]) - 0.5 * (std::log(ex[0]) + std::log(ex[2]));
    c.tint = std::log(ex[0]) - std::log(ex[2]);
    const double sn = std::sqrt(double(c.comp.size()));
    c.colour_noise = std::hypot(sig[1] * sn / ex[1], 0.5 * sig[0] * sn / ex[0], 0.5 * sig[2] * sn / ex[2]);
}

float brightestChannel(const Band& band, size_t i)
{
    float m = band.data[i * band.channels];
    for (int c = 1; c < band.channels; ++c) m = std::max(m, band.data[i * band.channels + c]);
    return m;
}

// The candidate's shape: rms radius, extent and a flat top (>= 5 pixels within 2% of its brightest, in its
// brightest channel: an orange star clips in red first) near the picture's brightest level.
void measureShape(const Excess& e, const Band& band, int w, float top_level, Candidate& c)
{
    const int sx = int(c.seed % w), sy = int(c.seed / w);
    double s0 = 0, s2 = 0, s1x = 0, s1y = 0;
    float lmax = -std::numeric_limits<float>::infinity();
    for (size_t i : c.comp) {
        const double dx = double(i % w) - sx, dy = double(i / w) - sy, wt = std::max(0.0f, e.R[i]);
        s0 += wt, s2 += wt * (dx * dx + dy * dy), s1x += wt * dx, s1y += wt * dy;
        c.radius = std::max(c.radius, std::hypot(dx, dy));
        lmax = std::max(lmax, brightestChannel(band, i));
    }
    c.rms = s0 > 0 ? std::sqrt(0.5 * s2 / s0) : 0.0;
    c.cx = sx + (s0 > 0 ? s1x / s0 : 0.0);
    c.cy = sy + (s0 > 0 ? s1y / s0 : 0.0);
    c.contrast = double(e.R[c.seed]) / std::max(double(e.S[c.seed]), 1e-30);
    int top = 0;
    for (size_t i : c.comp) top += brightestChannel(band, i) >= lmax - 0.02f * std::abs(lmax);
    c.saturated = top >= 5 && lmax >= 0.95f * top_level; // not a plateau of quantised faint light
    c.bright = c.saturated || e.R[c.seed] >= 0.5f * top_level; // its own light, not the disk's under it
}

// The rms radius of a candidate's excess above `level` of its peak (its outline's pixels only).
double rmsAbove(const Candidate& c, const Excess& e, int w, double level)
{
    double s0 = 0, s2 = 0;
    for (size_t i : c.comp) {
        const double wt = e.R[i], dx = double(i % w) - c.cx, dy = double(i / w) - c.cy;
        if (!(wt >= level * e.R[c.seed])) continue;
        s0 += wt, s2 += wt * (dx * dx + dy * dy);
    }
    return s0 > 0 ? std::sqrt(0.5 * s2 / s0) : 0.0;
}

// The rms width across its long axis of the excess in comp above `level` of its peak at seed (the square root of
// the smaller eigenvalue of its second moments): a blend of point sources, such as a close double star, is as
// narrow as the PSF that way however long it is; an arm's knot or a cluster of the galaxy's is wider.
double minorRmsAbove(const std::vector<size_t>& comp, const Excess& e, size_t seed, int w, double level)
{
    double s0 = 0, s1x = 0, s1y = 0, sxx = 0, syy = 0, sxy = 0;
    for (size_t i : comp) {
        const double wt = e.R[i], x = double(i % w), y = double(i / w);
        if (!(wt >= level * e.R[seed])) continue;
        s0 += wt, s1x += wt * x, s1y += wt * y, sxx += wt * x * x, syy += wt * y * y, sxy += wt * x * y;
    }
    if (!(s0 > 0.0)) return 0.0;
    const double mx = s1x / s0, my = s1y / s0;
    const double a = sxx / s0 - mx * mx, c = syy / s0 - my * my, b = sxy / s0 - mx * my;
    return std::sqrt(std::max(0.0, 0.5 * (a + c) - std::sqrt(0.25 * (a - c) * (a - c) + b * b)));
}

// The field stars: bright (20 sigma), unsaturated sources far above the smooth light (contrast 4 x the
// limit: off the galaxy), each with its peak and the rms radius of its top. They give the PSF's
// width (a stretched photograph's bright stars look wider, so a source is compared with the field stars of
// about its brightness) and the stellar locus. Needs 8 of them, otherwise the rules stay off.
struct FieldStars {
    std::vector<double> peak, rms_top;

    /// The PSF's rms_top for a source of this peak: the 80th percentile over the field stars within a factor 2
    /// of it (all of them when fewer than 5 are; their widths spread by 2 in a stretched photograph); 0 when
    /// there are too few field stars.
    double psf(double p) const
    {
        if (peak.size() < 8) return 0.0;
        std::vector<double> near;
        for (size_t i = 0; i < peak.size(); ++i)
            if (peak[i] >= 0.5 * p && peak[i] <= 2.0 * p) near.push_back(rms_top[i]);
        if (near.size() < 5) near = rms_top;
        return quantile(near, 0.8);
    }
};

// The stellar locus: the field stars' green excess against their tint, colour = locus + slope (tint - tint0), by
// Theil and Sen's estimator (the median of the pairs' slopes, robust to a few galaxies' knots among them). A star's
// green excess is not one number: a crowded Milky-Way field's reddened stars have less, and a flat locus took them
// for pink knots (IC 342's orange stars stayed in the volume, a bead each). Only pairs whose tints differ by 0.1 or
// more count, and the slope only when 20 pairs do and the trend is significant; the flat locus (the median) stands
// otherwise, and in a sparse field, whose few calibration stars may include the galaxy's own sources (M74's and
// M81's slopes, +0.10 and +0.05, removed 3 and 2 more sources, and M81's observed view lost 0.02 dB).
void fitLocus(const std::vector<double>& tint, const std::vector<double>& col, StarMask& sm)
{
    std::vector<double> slopes;
    const size_t stride = (col.size() + 399) / 400; // pairs of at most 400 of them (a crowded field has thousands)
    double concordance = 0.0, n = 0.0;                // Kendall's S over the same stars
    for (size_t i = 0; sm.crowded && i < col.size(); i += stride, n += 1.0) // a sparse field's locus is flat
        for (size_t j = i + stride; j < col.size(); j += stride) {
            const double dt = tint[j] - tint[i], dc = col[j] - col[i];
            concordance += double((dt > 0) - (dt < 0)) * double((dc > 0) - (dc < 0));
            if (std::abs(dt) >= 0.1) slopes.push_back(dc / dt);
        }
    // The slope only where the colours do follow the tint: Kendall's tau 3 sigmas from 0 (its variance under no
    // trend n(n-1)(2n+5)/18).
    const bool trend = n >= 2.0 && std::abs(concordance) >= 3.0 * std::sqrt(n * (n - 1.0) * (2.0 * n + 5.0) / 18.0);
    std::vector<double> t = tint, r(col.size());
    sm.locus_tint = medianInPlace(t);
    sm.locus_slope = trend && slopes.size() >= 20 ? medianInPlace(slopes) : 0.0;
    for (size_t i = 0; i < col.size(); ++i) r[i] = col[i] - sm.locus_slope * (tint[i] - sm.locus_tint);
    sm.locus = medianInPlace(r);
}

FieldStars calibrate(const std::vector<Candidate>& cands, const Excess& e, const StarOptions& opt, StarMask& sm)
{
    FieldStars f;
    std::vector<double> col, tint, rms;
    for (const Candidate& c : cands) {
        if (c.level > 0 || c.saturated || c.contrast < 4.0 * opt.contrast || e.R[c.seed] < 20.0 * e.sigma[c.seed]) continue;
        f.peak.push_back(e.R[c.seed]);
        f.rms_top.push_back(c.rms_top);
        rms.push_back(c.rms);
        if (std::isfinite(c.colour) && std::isfinite(c.tint)) col.push_back(c.colour), tint.push_back(c.tint);
    }
    sm.calibration_stars = f.peak.size();
    if (f.peak.size() >= 8) sm.psf_rms_px = medianInPlace(rms);
    if (col.size() >= 8) {
        fitLocus(tint, col, sm);
        // The tolerance is the stars' spread about their median colour, whatever their tints: a knot stands off by
        // more than the field's whole spread; the line only moves the locus to the source's tint
        std::vector<double> c = col;
        const double centre = medianInPlace(c);
        for (double& v : c) v = std::abs(v - centre);
        sm.locus_tolerance = std::max(opt.locus_tolerance, 4.0 * kMadToSigma * medianInPlace(c));
    }
    return f;
}

// Star, knot or galaxy light. A source outlined only above a raised level must have the PSF's width there and
// almost no light four PSF rms out (a compact companion's core has the first, not the second); on the disk's
// texture also a star's colour in a picture with a tight stellar locus. Otherwise: off the stellar locus a knot; above the
// contrast limit a star; between the limits a star only with the PSF's width and a star's colour.
enum class Verdict { Star, LowContrastStar, Knot, Galaxy };
Verdict classify(const Candidate& c, const Excess& e, const FieldStars& field, const StarMask& sm, const StarOptions& opt)
{
    const bool locus = sm.locus_tolerance > 0 && std::isfinite(c.colour) && std::isfinite(c.tint);
    const double psf = field.psf(e.R[c.seed]);
    const bool psfWide = psf > 0 && c.rms_top <= opt.psf_width_factor * psf;
    // On the disk's texture only colour tells a star from a cluster or a knot: where the field stars' colours
    // scatter too much (a processed photograph's), such a source is kept.
    constexpr double kRaisedMaxTolerance = 0.25;
    if (c.level > 0 && c.on_disk && (!psfWide || !(c.skirt <= 0.1) || !locus || sm.locus_tolerance > kRaisedMaxTolerance)) return Verdict::Galaxy;
    if (c.level > 0 && !c.on_disk && (!psfWide || !(c.skirt <= 0.1))) return Verdict::Galaxy;
    if (locus && !c.saturated && std::abs(c.colour - sm.locusAt(c.tint)) > std::hypot(sm.locus_tolerance, 3.0 * c.colour_noise)) return Verdict::Knot;
    if (c.contrast >= opt.contrast) return Verdict::Star;
    if (locus && psfWide && c.contrast >= opt.low_contrast) return Verdict::LowContrastStar;
    return Verdict::Galaxy;
}

// Ring medians of L about (cx, cy) in eight 45-degree sectors, radius 0..rmax, each taken when first asked for. A
// star's light mostly ends a few rings out, so the rings up to kNear come from the box of radius kNear alone (a ring
// r <= kNear lies inside it whole: its pixels are nearer than r + 1/2), the rest from the whole box; in either, the
// box's pixels are sorted into their (sector, ring) groups once, a counting sort into one array, and a group's
// median is taken from its pixels in the box's order: the same groups and medians from either box. NaN for a group
// without a pixel.
class SectorRings {
public:
    SectorRings(const Image<float>& L, double cx, double cy, int rmax) : L_(L), cx_(cx), cy_(cy), rmax_(rmax) {}
    /// Sector s's median on ring r (0 <= r <= rmax).
    double at(int s, int r)
    {
        Groups& g = r <= kNear && rmax_ > kNear ? near_ : whole_;
        if (g.start.empty()) g.build(L_, cx_, cy_, &g == &near_ ? kNear : rmax_);
        return g.at(s, r);
    }

private:
    static constexpr int kNear = 12;
    struct Groups {
        int rings = 0;
        std::vector<size_t> start;
        std::vector<float> values;
        std::vector<double> median;
        std::vector<char> done;
        void build(const Image<float>& L, double cx, double cy, int rmax)
        {
            const int w = L.width, h = L.height;
            const int x0 = int(std::floor(cx)), y0 = int(std::floor(cy));
            const int xa = std::max(0, x0 - rmax), xb = std::min(w - 1, x0 + rmax + 1), ya = std::max(0, y0 - rmax), yb = std::min(h - 1, y0 + rmax + 1);
            rings = rmax + 1;
            std::vector<int> group; // per box pixel, sector * rings + ring, or -1
            group.reserve(size_t(std::max(0, xb - xa + 1)) * size_t(std::max(0, yb - ya + 1)));
            start.assign(size_t(8 * rings) + 1, 0);
            for (int y = ya; y <= yb; ++y)
                for (int x = xa; x <= xb; ++x) {
                    const long r = ringOf(x - cx, y - cy);
                    const bool in = r <= rmax && std::isfinite(L[size_t(y) * w + x]);
                    group.push_back(in ? sectorOf(x - cx, y - cy) * rings + int(r) : -1);
                    if (in) ++start[size_t(group.back()) + 1];
                }
            for (size_t g = 1; g < start.size(); ++g) start[g] += start[g - 1];
            values.resize(start.back());
            std::vector<size_t> next(start.begin(), start.end() - 1);
            size_t k = 0;
            for (int y = ya; y <= yb; ++y)
                for (int x = xa; x <= xb; ++x, ++k)
                    if (group[k] >= 0) values[next[size_t(group[k])]++] = L[size_t(y) * w + x];
            median.assign(size_t(8 * rings), 0.0);
            done.assign(median.size(), 0);
        }
        double at(int s, int r)
        {
            const size_t g = size_t(s) * size_t(rings) + size_t(r);
            if (!done[g]) {
                median[g] = start[g + 1] > start[g] ? medianOfFew(values.data() + start[g], values.data() + start[g + 1])
                                                    : std::numeric_limits<double>::quiet_NaN();
                done[g] = 1;
            }
            return median[g];
        }
    };
    const Image<float>& L_;
    double cx_, cy_;
    int rmax_;
    Groups near_, whole_;
};

// The candidate's excess at radius r, the median of eight sectors' ring medians, relative to its peak.
double skirt(const Candidate& c, const Excess& e, double r)
{
    const int ri = int(std::ceil(r));
    SectorRings p(e.R, c.cx, c.cy, ri);
    std::vector<double> at;
    for (int s = 0; s < 8; ++s)
        if (const double m = p.at(s, ri); std::isfinite(m)) at.push_back(m);
    return at.empty() ? std::numeric_limits<double>::infinity() : medianInPlace(at) / std::max(double(e.R[c.seed]), 1e-30);
}

// How far the star's light reaches: from its core outward while its light still falls, by more than half
// a noise sigma over 4 px, in every one of eight sectors. A halo falls in all directions; the galaxy's own
// gradient rises in some, so the mask stops where the halo sinks below the galaxy (or the noise). 0 when
// the light does not reach beyond the component grown by `grow` (the component's own outline is the mask).
double haloRadius(const Image<float>& L, const Candidate& c, double sigma, const StarOptions& opt)
{
    constexpr int kStep = 4;
    const int rmax = std::clamp(int(std::ceil(c.bright ? double(opt.halo_max_radius) : 4.0 * c.radius)), 8, opt.halo_max_radius);
    SectorRings p(L, c.cx, c.cy, rmax + kStep);
    const int start = std::max(1, int(std::ceil(c.radius)));
    int r = start;
    for (; r < rmax; ++r) {
        double drop = std::numeric_limits<double>::infinity();
        for (int s = 0; s < 8; ++s) {
            const double a = p.at(s, r + 1), b = p.at(s, r + 1 + kStep);
            if (std::isfinite(a) && std::isfinite(b)) drop = std::min(drop, a - b);
        }
        if (!(drop > 0.5 * sigma) || !std::isfinite(drop)) break;
    }
    return r > start + opt.grow ? double(r) : 0.0; // 0: no halo beyond the component and its growth
}

// Calls f(x, y) for every pixel of comp grown by a disc of radius `grow` (a pixel may come more than once).
template <class F> void forGrown(const std::vector<size_t>& comp, int grow, int w, int h, const F& f)
{
    const int g = std::max(0, grow);
    for (size_t i : comp) {
        const int x = int(i % w), y = int(i / w);
        for (int yy = std::max(0, y - g); yy <= std::min(h - 1, y + g); ++yy)
            for (int xx = std::max(0, x - g); xx <= std::min(w - 1, x + g); ++xx)
                if ((xx - x) * (xx - x) + (yy - y) * (yy - y) <= g * g) f(xx, yy);
    }
}

// Marks comp grown by `grow` and the disk of radius `radius` about the peak as StarMask::StarRemoved.
void markStar(const Candidate& c, const Excess& e, int grow, double radius, StarMask& sm, bool low)
{
    const int w = e.R.width, h = e.R.height;
    StarMask::Star star;
    star.x = c.cx;
    star.y = c.cy;
    star.peak = e.R[c.seed];
    star.saturated = c.saturated;
    star.bright = c.bright;
    star.on_disk = c.on_disk;
    star.low_contrast = low;
    const int g = std::max(0, grow);
    auto mark = [&](int xx, int yy) {
        uint8_t& m = sm.mask[size_t(yy) * w + xx];
        if (m == StarMask::Kept) {
            m = StarMask::StarRemoved;
            ++star.pixels;
        }
    };
    forGrown(c.comp, g, w, h, mark);
    const int sx = int(std::lround(star.x)), sy = int(std::lround(star.y)), R = int(std::ceil(radius));
    for (int yy = std::max(0, sy - R); yy <= std::min(h - 1, sy + R); ++yy)
        for (int xx = std::max(0, sx - R); xx <= std::min(w - 1, sx + R); ++xx)
            if (std::hypot(xx - sx, yy - sy) <= radius) mark(xx, yy);
    star.radius = std::max(radius, c.radius + g);
    sm.star_pixels += star.pixels;
    sm.stars.push_back(star);
}

// A ray from (x, y) along angle a (display convention: from +x toward up) through L: the pixel at t along
// it and u across it, and how far the ray's pixel stands above those 3-4 px beside it (NaN off the picture).
struct Ray {
    const Image<float>& L;
    int w, h;
    double x, y, dx, dy;
    Ray(const Image<float>& img, double x0, double y0, double a) : L(img), w(img.width), h(img.height), x(x0), y(y0), dx(std::cos(a)), dy(-std::sin(a)) {}
    std::pair<long, long> pixel(double t, double u) const { return {std::lround(x + t * dx - u * dy), std::lround(y + t * dy + u * dx)}; }
    float at(double t, double u) const
    {
        const auto [px, py] = pixel(t, u);
        return px < 0 || py < 0 || px >= w || py >= h ? std::numeric_limits<float>::quiet_NaN() : L[size_t(py) * w + px];
    }
    double excess(double t) const
    {
        std::vector<float> side{at(t, 3), at(t, -3), at(t, 4), at(t, -4)};
        std::erase_if(side, [](float v) { return !std::isfinite(v); });
        const float v = at(t, 0);
        return side.size() >= 2 && std::isfinite(v) ? v - medianInPlace(side) : std::numeric_limits<double>::quiet_NaN();
    }
};

// The ray's mean excess for t in [t0, t1].
double lineExcess(const Ray& ray, double t0, double t1)
{
    double sum = 0;
    int n = 0;
    for (double t = t0; t <= t1; t += 1.0)
        if (const double v = ray.excess(t); std::isfinite(v)) sum += v, ++n;
    return n > 0 ? sum / n : 0.0;
}

// The spikes' orientation (mod 90 deg, display convention: from +x toward up): the angle whose four rays,
// from each saturated star's edge out to 3 radii, stand highest above the pixels beside them, summed over the
// saturated stars (each relative to its peak). Empty unless the best angle beats the median angle by 5 times
// the scores' robust scatter (no spikes: all angles alike).
std::optional<double> spikeAngle(const Image<float>& L, const StarMask& sm)
{
    std::vector<double> score(90, 0.0);
    for (const StarMask::Star& s : sm.stars) {
        if (!s.saturated || !(s.peak > 0)) continue;
        for (int deg = 0; deg < 90; ++deg)
            for (int k = 0; k < 4; ++k)
                score[size_t(deg)] += lineExcess(Ray(L, s.x, s.y, (deg + 90.0 * k) * M_PI / 180.0), s.radius, 3.0 * s.radius + 10.0) / s.peak;
    }
    const size_t best = size_t(std::max_element(score.begin(), score.end()) - score.begin());
    std::vector<double> tmp = score;
    const double mid = medianInPlace(tmp);
    for (double& v : tmp) v = std::abs(v - mid);
    const double spread = kMadToSigma * medianInPlace(tmp);
    if (!(score[best] - mid > 5.0 * spread) || !(score[best] > 0)) return std::nullopt;
    return double(best);
}

// Masks a bright star's spikes: along each of the four directions, from its halo outward while the
// line stands 2 noise sigmas above the pixels 3-4 px beside it (gaps of up to 4 px bridged), 3 px wide.
int maskSpikes(const Image<float>& L, const Excess& e, StarMask::Star& s, double angleDeg, StarMask& sm)
{
    const int w = L.width, h = L.height;
    int found = 0;
    const int tmax = int(std::min(8.0 * s.radius + 30.0, 0.5 * std::max(w, h)));
    for (int k = 0; k < 4; ++k) {
        const Ray ray(L, s.x, s.y, (angleDeg + 90.0 * k) * M_PI / 180.0);
        double last = s.radius;
        for (double t = s.radius; t <= tmax && t - last <= 4.0; t += 1.0) {
            const double v = ray.excess(t);
            if (!std::isfinite(v)) break;
            const auto [px, py] = ray.pixel(t, 0);
            if (v > 2.0 * e.sigma[size_t(py) * w + px]) last = t;
        }
        if (last < s.radius + 3.0) continue;
        ++found;
        for (double t = s.radius; t <= last + 2.0; t += 0.5)
            for (double u = -1.5; u <= 1.5; u += 0.5) {
                const auto [x, y] = ray.pixel(t, u);
                if (x < 0 || y < 0 || x >= w || y >= h) continue;
                uint8_t& m = sm.mask[size_t(y) * w + x];
                if (m == StarMask::Kept) m = StarMask::StarRemoved, ++s.pixels, ++sm.star_pixels, ++sm.spike_pixels;
            }
    }
    return found;
}

// A saturated star's halo (or a bright one's off the disk's texture, where ring medians see its wings and
// not the texture) around its mask, subtracted per channel from the pixels kept (haloProfile); where it stands
// above 3 sigmas it is masked and filled instead (subtractHalo). A halo is too wide and faint to mask and fill
// whole without a blot; the galaxy's texture under it stays.
//
// The channel within halo_max_radius R of the star is a radial profile h(r), the halo, on a smooth background
// b0 + b1 x + b2 y + b3 (x^2 - y^2) + b4 x y: the galaxy's gradient across the star and its curvature, with no
// radial part (that would trade with the halo; an exponential disk's radial curvature goes into h as a deficit,
// never an excess). h is 0 on the outermost 5 rings, where the halo has faded. The two are fitted in turn: h from
// the eight sectors' ring medians of the channel less the background, the background a least-squares fit to the
// channel less the halo, leaving out the pixels beyond 3 robust sigmas (other stars, knots, an arm crossing).
// Each sector's own outer rings as its background, as before, left 27% of a halo beside a disk's gradient in
// place (StarColour test) and a disc of halo light a few radii wide around NGC 7793's saturated star at the disk's
// edge: the sectors toward the galaxy, whose outer rings reach into its brighter light, held the halo near 0.
// h is not made to fall monotonically: a photograph's reflection ring around a bright star (NGC 300's, at
// 12-15 px) is the star's light too.
struct Halo {
    std::vector<double> profile; // h(r), r = 0..R
    double sigma = 0.0;          // the robust scatter about the fitted background and halo
};
// A kept pixel within R of the star: where it is, its ring and sector, and the background's basis there.
struct HaloPixel {
    size_t i;
    int r, sector;
    std::array<double, 5> basis;
};
std::vector<HaloPixel> haloPixels(int w, int h, const StarMask::Star& s, const StarMask& sm, int R)
{
    const int sx = int(std::lround(s.x)), sy = int(std::lround(s.y));
    std::vector<HaloPixel> out;
    const int rows = std::max(0, std::min(h, sy + R + 1) - std::max(0, sy - R)), cols = std::max(0, std::min(w, sx + R + 1) - std::max(0, sx - R));
    out.reserve(size_t(rows) * size_t(cols)); // the box, at most
    for (int y = std::max(0, sy - R); y <= std::min(h - 1, sy + R); ++y)
        for (int x = std::max(0, sx - R); x <= std::min(w - 1, sx + R); ++x) {
            const size_t i = size_t(y) * w + x;
            if (sm.mask[i] != StarMask::Kept) continue;
            const double d = radiusOf(x - s.x, y - s.y); // hypot's, for d > R and its ring
            if (d > R) continue;
            const double dx = (x - s.x) / R, dy = (y - s.y) / R;
            out.push_back({i, int(roundRadius(d)), sectorOf(x - s.x, y - s.y), {1.0, dx, dy, dx * dx - dy * dy, dx * dy}});
        }
    return out;
}
// Channel c's halo about the star (its kept pixels `geo` within R). The pixels stay in the box's order for the
// background's sums; their values less the background go, each pass, into one array sorted by (ring, sector) once
// (a counting sort), where each group's median is taken (medianOfFew: a sorting network for a few pixels).
Halo haloProfile(const Band& band, int c, const std::vector<HaloPixel>& geo, int R)
{
    struct Px {
        float v;
        int r, group;
        const std::array<double, 5>& basis;
    };
    const size_t rings = size_t(R) + 1;
    std::vector<Px> px;
    px.reserve(geo.size());
    std::vector<size_t> start(8 * rings + 1, 0); // the (ring, sector) groups' starts in `sorted`
    for (const HaloPixel& g : geo)
        if (const float v = band.data[g.i * size_t(band.channels) + size_t(c)]; std::isfinite(v)) {
            px.push_back({v, g.r, g.r * 8 + g.sector, g.basis});
            ++start[size_t(px.back().group) + 1];
        }
    for (size_t g = 1; g < start.size(); ++g) start[g] += start[g - 1];
    std::vector<size_t> slot(px.size());
    {
        std::vector<size_t> next(start.begin(), start.end() - 1);
        for (size_t k = 0; k < px.size(); ++k) slot[k] = next[size_t(px[k].group)]++;
    }
    std::vector<double> halo(rings, 0.0);
    std::array<double, 5> bg{};
    double sigma = 0.0;
    std::vector<char> use(px.size(), 1), lastUse;
    std::vector<double> lastHalo;
    std::vector<float> sorted(px.size()), res(px.size()), dev(px.size());
    std::vector<double> med;
    med.reserve(8);
    const auto background = [&](const Px& p) {
        double b = 0.0;
        for (size_t t = 0; t < 5; ++t) b += bg[t] * p.basis[t];
        return b;
    };
    for (int pass = 0; pass < 4; ++pass) {
        LeastSquares<5> fit;
        for (size_t k = 0; k < px.size(); ++k)
            if (use[k] && (pass > 0 || px[k].r > R - 5)) fit.add(px[k].basis, px[k].v - halo[size_t(px[k].r)]);
        if (!fit.solve(bg)) return {std::vector<double>(halo.size(), 0.0), 0.0};
        for (size_t k = 0; k < px.size(); ++k) {
            const double d = px[k].v - background(px[k]);
            sorted[slot[k]] = float(d);
            res[k] = float(d - halo[size_t(px[k].r)]);
            dev[k] = std::abs(res[k]);
        }
        sigma = kMadToSigma * medianInPlace(dev);
        for (size_t k = 0; k < px.size(); ++k) use[k] = std::abs(res[k]) <= 3.0 * sigma;
        // Each ring's halo: the second lowest of its eight sectors' medians above the background. A halo is round;
        // what the background's five terms do not follow lies to one side (the galaxy's light beside a star at the
        // picture's edge, NGC 1433's: one ring median said 2-4 thousandths out to 27 px, a disc of its outer disk
        // subtracted, its symmetry cue face-on). Rings seen by fewer than six sectors take the ring inside them
        // (the picture's edge), the masked core the first ring seen.
        int first = -1;
        for (int r = 0; r <= R; ++r) {
            med.clear();
            for (size_t g = size_t(r) * 8; g < size_t(r) * 8 + 8 && r <= R - 5; ++g) // the outermost 5 rings hold 0
                if (start[g + 1] - start[g] >= 2) med.push_back(medianOfFew(sorted.data() + start[g], sorted.data() + start[g + 1]));
            if (r > R - 5) halo[size_t(r)] = 0.0;
            else if (med.size() >= 6) halo[size_t(r)] = std::max(0.0, orderStatistic(med, 1)), first = first < 0 ? r : first;
            else halo[size_t(r)] = first < 0 ? 0.0 : halo[size_t(r) - 1];
        }
        for (int r = 0; r < first; ++r) halo[size_t(r)] = halo[size_t(first)];
        // The halo ends where it first reaches 0: beyond, the background's misfit (NGC 7793's star at the disk's
        // edge: 2-3.6 thousandths 29-35 px out, 0 from 13 px), which subtracted would leave a dark arc.
        std::fill(std::find(halo.begin(), halo.end(), 0.0), halo.end(), 0.0);
        // A pass reads only the previous one's halo and pixels used: where both came out as they went in, every
        // later pass repeats this one to the bit, and its result is already the fit's.
        if (pass > 0 && halo == lastHalo && use == lastUse) break;
        lastHalo = halo, lastUse = use;
    }
    return {halo, sigma};
}

// Returns the pixels it masked (counted into sm.star_pixels by the caller: halos run in parallel, removeHalos).
size_t subtractHalo(Band& band, StarMask::Star& s, StarMask& sm, const StarOptions& opt)
{
    const int w = band.width, h = band.height, nc = band.channels, sx = int(std::lround(s.x)), sy = int(std::lround(s.y)), R = opt.halo_max_radius;
    const std::vector<HaloPixel> geo = haloPixels(w, h, s, sm, R);
    size_t masked = 0;
    std::vector<std::vector<double>> halos(static_cast<size_t>(nc));
    std::vector<int> brightOf(static_cast<size_t>(nc), 0);
    tbb::parallel_for(0, nc, [&](int c) { // the channels' fits are independent
        Halo halo = haloProfile(band, c, geo, R);
        int r = 0;
        while (r < R && halo.profile[size_t(r)] > 3.0 * halo.sigma) ++r;
        brightOf[size_t(c)] = r;
        halos[size_t(c)] = std::move(halo.profile);
    });
    // the rings out to which some channel's halo stands above 3 sigmas: masked and filled
    const int bright = *std::max_element(brightOf.begin(), brightOf.end());
    // Where the halo is bright, what it leaves behind is bright too (a reflection ring off its centre, the halo's
    // departures from round): masked and filled from beyond, where the halo is taken off (NGC 300's star kept
    // the ring of its reflection, 12-16 px out, as a white blot in the fill).
    for (int y = std::max(0, sy - R); y <= std::min(h - 1, sy + R); ++y)
        for (int x = std::max(0, sx - R); x <= std::min(w - 1, sx + R); ++x) {
            uint8_t& m = sm.mask[size_t(y) * w + x];
            if (m != StarMask::Kept) continue;
            const double d = radiusOf(x - s.x, y - s.y); // hypot's, for d > R, d < bright and its ring
            if (d > R) continue;
            if (d < bright) {
                m = StarMask::StarRemoved, ++s.pixels, ++masked;
                continue;
            }
            for (int c = 0; c < nc; ++c) band.data[(size_t(y) * w + x) * nc + c] -= float(halos[size_t(c)][size_t(roundRadius(d))]);
        }
    s.radius = std::max(s.radius, double(bright));
    return masked;
}

// The saturated stars' halos, and the bright ones' off the disk, in the stars' order. A star's fit reads and its
// subtraction writes only the box of halo_max_radius about it, so consecutive stars whose boxes do not touch run at
// once: each still sees what every star before it left (those whose boxes touch its own ran in an earlier batch).
void removeHalos(Band& band, StarMask& sm, const StarOptions& opt)
{
    std::vector<StarMask::Star*> todo;
    for (StarMask::Star& s : sm.stars)
        if (s.saturated || (s.bright && !s.on_disk)) todo.push_back(&s);
    const long reach = 2L * opt.halo_max_radius;
    const auto apart = [reach](const StarMask::Star* a, const StarMask::Star* b) {
        return std::abs(std::lround(a->x) - std::lround(b->x)) > reach || std::abs(std::lround(a->y) - std::lround(b->y)) > reach;
    };
    std::vector<StarMask::Star*> batch;
    std::vector<size_t> masked;
    for (size_t k = 0; k < todo.size();) {
        batch.assign(1, todo[k++]);
        while (k < todo.size() && std::all_of(batch.begin(), batch.end(), [&](const StarMask::Star* b) { return apart(todo[k], b); }))
            batch.push_back(todo[k++]);
        masked.assign(batch.size(), 0);
        tbb::parallel_for(size_t(0), batch.size(), [&](size_t b) { masked[b] = subtractHalo(band, *batch[b], sm, opt); });
        for (const size_t m : masked) sm.star_pixels += m;
    }
}

// The density of points over cells of given areas, (area, count) each: the pooled count over the pooled area,
// leaving out, in turn, the cells holding more than a Poisson count of that density makes likely (3 sigmas and
// one more), as sigma clipping leaves out a sky mesh's boxes on sources. A median over the cells would not do:
// in a sparse field most cells hold none.
double poissonClippedDensity(std::vector<std::pair<double, double>> cells)
{
    double rho = 0.0;
    for (int pass = 0; pass < 10 && !cells.empty(); ++pass) {
        double a = 0.0, n = 0.0;
        for (const auto& [ca, cn] : cells) a += ca, n += cn;
        rho = n / a;
        const size_t before = cells.size();
        std::erase_if(cells, [&](const std::pair<double, double>& c) { return c.second > rho * c.first + 3.0 * std::sqrt(rho * c.first) + 1.0; });
        if (cells.size() == before) break;
    }
    return rho;
}

// Off the bright disk a foreground star and one of the galaxy's own compact sources (an outer arm's blue
// cluster, an HII knot on the stellar locus) look alike one by one; what tells them apart is their numbers.
// Foreground stars are scattered uniformly over the picture, the galaxy's sources gather along its arms.
// The census counts the seeds (every compact peak) off the bright disk in summed-area tables; the field's
// density is measured over a mesh of 8 x 8 cells, those the galaxy's groups fill clipped
// (poissonClippedDensity).
class SourceCensus {
public:
    SourceCensus(const std::vector<size_t>& seeds, const Excess& e, const StarMask& sm) : w_(e.R.width), h_(e.R.height)
    {
        area_.assign(size_t(w_ + 1) * (h_ + 1), 0.0);
        count_.assign(area_.size(), 0.0);
        std::vector<int> here(size_t(w_) * h_, 0);
        for (size_t s : seeds)
            if (!e.onDisk(s)) ++here[s];
        for (int y = 0; y < h_; ++y)
            for (int x = 0; x < w_; ++x) {
                const size_t i = size_t(y) * w_ + x;
                const bool off = !e.onDisk(i) && sm.mask[i] != StarMask::BlankZeroed;
                at(area_, x + 1, y + 1) = (off ? 1.0 : 0.0) + at(area_, x, y + 1) + at(area_, x + 1, y) - at(area_, x, y);
                at(count_, x + 1, y + 1) = here[i] + at(count_, x, y + 1) + at(count_, x + 1, y) - at(count_, x, y);
            }
        constexpr int kCells = 8;
        std::vector<std::pair<double, double>> cells; // (off-disk area, seeds)
        for (int gy = 0; gy < kCells; ++gy)
            for (int gx = 0; gx < kCells; ++gx) {
                const int x0 = gx * w_ / kCells, x1 = (gx + 1) * w_ / kCells, y0 = gy * h_ / kCells, y1 = (gy + 1) * h_ / kCells;
                const double a = area(x0, y0, x1, y1);
                if (a >= 0.5 * double(x1 - x0) * (y1 - y0)) cells.emplace_back(a, count(x0, y0, x1, y1));
            }
        if (cells.size() >= 4) density_ = poissonClippedDensity(cells); // otherwise no field to measure: 0
    }

    /// Seeds off the disk per px^2 of the field.
    double density() const { return density_; }
    /// Whether the field is crowded: on average another field source within a compact source's largest
    /// radius, where a star's outline at its wing level runs into its neighbours'.
    bool crowded(const StarOptions& opt) const { return density_ * M_PI * opt.max_radius * opt.max_radius >= 1.0; }
    /// Whether the source at (x, y) sits in a group of the galaxy's: around it (a square of 6 max_radius + 1
    /// on a side, about an arm's width) the density of the other seeds, rho_local, is such that the chance
    /// that it is a field star, rho_field / rho_local, is below one half.
    bool inGroup(double x, double y, const StarOptions& opt) const
    {
        const int r = 3 * std::max(1, opt.max_radius), xi = int(x), yi = int(y);
        const double expected = density_ * area(xi - r, yi - r, xi + r + 1, yi + r + 1);
        return density_ > 0 && count(xi - r, yi - r, xi + r + 1, yi + r + 1) - 1.0 > 2.0 * expected;
    }

private:
    double& at(std::vector<double>& t, int x, int y) { return t[size_t(y) * (w_ + 1) + x]; }
    double box(const std::vector<double>& t, int x0, int y0, int x1, int y1) const // [x0, x1) x [y0, y1), clamped
    {
        x0 = std::clamp(x0, 0, w_), x1 = std::clamp(x1, 0, w_), y0 = std::clamp(y0, 0, h_), y1 = std::clamp(y1, 0, h_);
        auto v = [&](int x, int y) { return t[size_t(y) * (w_ + 1) + x]; };
        return v(x1, y1) - v(x0, y1) - v(x1, y0) + v(x0, y0);
    }
    double area(int x0, int y0, int x1, int y1) const { return box(area_, x0, y0, x1, y1); }
    double count(int x0, int y0, int x1, int y1) const { return box(count_, x0, y0, x1, y1); }

    int w_, h_;
    std::vector<double> area_, count_;
    double density_ = 0.0;
};

// What findCandidates knows on its second pass: the first pass's stars and the field's PSF.
struct SecondPass {
    const std::vector<Candidate>& first; // the first pass's candidates: kept, their pixels taken
    const Mask& stars;
    const FieldStars& field;
};

// c's outline (c.comp, c.level; empty: not a compact source). SExtractor-like: at the wing level (3% of the peak)
// a star on a bright disk's texture merges with it; its top alone (above 10%, then 30%) is compact and round. Such
// a star must have the PSF's width. On the bright disk (smooth light at least 5% of its maximum), where the
// texture is, and off it in a crowded field, where a bright star's wings run into its neighbours' even downhill.
void outlineSource(Candidate& c, const Excess& e, const StarMask& sm, const StarOptions& opt, Mask& visit, const SecondPass* second)
{
    const int maxR = std::max(1, opt.max_radius);
    const size_t maxArea = size_t(std::ceil(M_PI * maxR * maxR));
    const size_t s = c.seed;
    const Mask* stars = second ? &second->stars : nullptr;
    const size_t levels = c.on_disk || sm.crowded ? kWingLevels.size() : 1;
    for (c.level = 0; c.level < levels; ++c.level) {
        bool touched = false;
        c.comp = starComponent(s, e, sm, maxR, maxArea, opt, visit, stars, kWingLevels[c.level], false, touched);
        // Off the disk, a star whose outline ran into its neighbours' is outlined downhill: in a crowded field
        // wherever it ran, else only into a brighter source's wings (NGC 4298's orange star, 3.5 px from a white
        // one, stayed as a red smear the fit took for dust at its bound: a black oval edge-on). Not into
        // anything else in a sparse field: a clump in NGC 7793's faint disk came apart into 4 "stars" that way.
        if (c.comp.empty() && !c.on_disk && (sm.crowded || touched))
            c.comp = starComponent(s, e, sm, maxR, maxArea, opt, visit, stars, kWingLevels[c.level], true, touched);
        if (!c.comp.empty()) return;
    }
    // Not round at any level, but as narrow as the PSF across: a blend of point sources (IC 342's close double
    // stars, 2 px apart, stayed in its volume as short streaks). Only once the PSF is known.
    const double psf = second && sm.crowded ? second->field.psf(e.R[s]) : 0.0;
    if (!(psf > 0.0)) return;
    for (c.level = 0; c.level < levels; ++c.level) {
        bool touched = false;
        std::vector<size_t> comp = starComponent(s, e, sm, maxR, maxArea, opt, visit, stars, kWingLevels[c.level], sm.crowded && !c.on_disk, touched, true);
        const double minor = comp.empty() ? 0.0 : minorRmsAbove(comp, e, s, e.R.width, kTopLevel);
        if (!comp.empty() && minor <= opt.psf_width_factor * psf / std::sqrt(2.0)) {
            c.comp = std::move(comp);
            c.blend = true;
            c.rms_top = std::sqrt(2.0) * minor; // its top's width: that of a round source as narrow as it is across
            return;
        }
    }
    c.comp.clear();
}

// Every seed's compact, round component (seeds inside an earlier one's are skipped), measured. On the second pass
// only the seeds the first left (outside every first-pass candidate) are outlined again.
std::vector<Candidate> findCandidates(const Band& band, const Excess& e, const std::vector<size_t>& seeds, const StarMask& sm, const StarOptions& opt,
                                      const SecondPass* second)
{
    const int w = band.width, h = band.height;
    Mask visit(w, h), claimed(w, h);
    if (second)
        for (const Candidate& c : second->first)
            for (size_t i : c.comp) claimed[i] = visit[i] = 1;
    float top_level = -std::numeric_limits<float>::infinity();
    for (size_t i = 0; i < band.pixelCount(); ++i)
        if (const float v = brightestChannel(band, i); std::isfinite(v)) top_level = std::max(top_level, v);
    std::vector<Candidate> cands;
    for (size_t s : seeds) {
        if (sm.mask[s] != StarMask::Kept || claimed[s]) continue;
        Candidate c;
        c.seed = s;
        c.on_disk = e.onDisk(s);
        outlineSource(c, e, sm, opt, visit, second);
        if (c.comp.empty()) continue;
        for (size_t i : c.comp) claimed[i] = visit[i] = 1; // later sources stop at this one's edge
        measureShape(e, band, w, top_level, c);
        if (!c.blend) c.rms_top = rmsAbove(c, e, w, kTopLevel); // a blend's was set by its outline
        measureColour(band, c);
        cands.push_back(std::move(c));
    }
    return cands;
}

// The candidates and their verdicts. The seeds left without an outline are outlined again once it is known which
// sources are stars and what the field's PSF is (outlineSource: a source whose outline ran into a star's wings, and
// blends of point sources), and judged with the field as first calibrated; the first pass's sources stay as they were.
std::pair<std::vector<Candidate>, std::vector<Verdict>> classifiedCandidates(const Band& band, const Excess& e, const std::vector<size_t>& seeds,
                                                                             StarMask& sm, const StarOptions& opt)
{
    std::vector<Candidate> cands = findCandidates(band, e, seeds, sm, opt, nullptr);
    const FieldStars field = calibrate(cands, e, opt, sm);
    const auto judge = [&](Candidate& c) {
        if (c.level > 0) c.skirt = skirt(c, e, std::max(3.0, 4.0 * sm.psf_rms_px));
        return classify(c, e, field, sm, opt);
    };
    std::vector<Verdict> verdicts;
    for (Candidate& c : cands) verdicts.push_back(judge(c));
    Mask starPixels(band.width, band.height);
    for (size_t k = 0; k < cands.size(); ++k)
        if (verdicts[k] == Verdict::Star || verdicts[k] == Verdict::LowContrastStar)
            for (size_t i : cands[k].comp) starPixels[i] = 1;
    const SecondPass second{cands, starPixels, field};
    for (Candidate& c : findCandidates(band, e, seeds, sm, opt, &second)) {
        verdicts.push_back(judge(c));
        cands.push_back(std::move(c));
    }
    return {std::move(cands), std::move(verdicts)};
}

} // namespace

StarMask removeStars(Band& band, const StarOptions& opt)
{
    const int w = band.width, h = band.height;
    const size_t n = band.pixelCount();
    StarMask sm;
    sm.mask = Mask(w, h, 1, StarMask::Kept);
    sm.knots = Mask(w, h);
    classifyBlanks(band, size_t(std::ceil(M_PI * std::max(1, opt.max_radius) * std::max(1, opt.max_radius))), sm);
    const Excess e = luminanceExcess(band, sm, opt);
    const Image<float> L = luminance(band);
    const std::vector<size_t> seeds = starSeeds(e, opt);
    const SourceCensus census(seeds, e, sm);
    sm.field_density = census.density();
    sm.crowded = census.crowded(opt);
    const auto [cands, verdicts] = classifiedCandidates(band, e, seeds, sm, opt);
    // The stars to remove. In a crowded field, a source off the disk in a group denser than the field is the
    // galaxy's (a sparse field's few stars fall close together by chance too often to tell); a bright or saturated
    // source is a star wherever it is
    std::vector<char> remove(cands.size(), 0);
    for (size_t k = 0; k < cands.size(); ++k) {
        const Candidate& c = cands[k];
        const Verdict v = verdicts[k];
        if (v == Verdict::Knot) {
            ++sm.knots_kept;
            forGrown(c.comp, opt.grow, w, h, [&](int x, int y) { sm.knots[size_t(y) * w + x] = 1; });
        }
        if (v != Verdict::Star && v != Verdict::LowContrastStar) continue;
        if (sm.crowded && !c.on_disk && !c.bright && census.inGroup(c.cx, c.cy, opt)) ++sm.grouped_kept;
        else remove[k] = 1;
    }
    // A halo beyond the component only for a point source (or a saturated one): a compact companion's core is wider
    // than the PSF, and its light is the companion's own (no PSF measured: no halo). haloRadius reads L and the
    // candidate alone: all measured at once, then marked in order.
    std::vector<double> haloR(cands.size(), 0.0);
    tbb::parallel_for(size_t(0), cands.size(), [&](size_t k) {
        const Candidate& c = cands[k];
        const bool point = c.saturated || (sm.psf_rms_px > 0 && c.rms <= 2.0 * opt.psf_width_factor * sm.psf_rms_px);
        if (remove[k] && point) haloR[k] = haloRadius(L, c, e.sigma[c.seed], opt);
    });
    for (size_t k = 0; k < cands.size(); ++k)
        if (remove[k]) markStar(cands[k], e, opt.grow, haloR[k], sm, verdicts[k] == Verdict::LowContrastStar);
    if (opt.spikes)
        if (const std::optional<double> angle = spikeAngle(L, sm)) {
            for (StarMask::Star& s : sm.stars)
                if (s.bright) s.spikes = maskSpikes(L, e, s, *angle, sm); // the lines are checked star by star
            if (sm.spike_pixels > 0) sm.spike_angle_deg = *angle;
        }
    removeHalos(band, sm, opt);

    // Replace stars and small blanks from their surroundings
    std::vector<size_t> holes;
    for (size_t i = 0; i < n; ++i)
        if (sm.mask[i] == StarMask::StarRemoved || sm.mask[i] == StarMask::BlankInpainted) holes.push_back(i);
    inpaintHarmonic(band, holes);
    return sm;
}

} // namespace galaxy
