// Face-on de-projection and crop (paper §5: "center, rotate and de-project the images").
//
// The rotate-and-stretch is ours, not OpenImageIO's ImageBufAlgo::warp: a blank (NaN) tap must be left out of the
// kernel and the rest renormalised (warp spreads it), and the pre-processing does not load the OpenImageIO module.
#include "galaxy/core/error.h"
#include "galaxy/image/filters.h"
#include "galaxy/preprocess/disk_frame.h"
#include "galaxy/core/stats.h"
#include "galaxy/preprocess/preprocess.h"

#include <glm/trigonometric.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace galaxy {

namespace {

double sinc(double x)
{
    if (std::abs(x) < 1e-8) return 1.0;
    const double px = M_PI * x;
    return std::sin(px) / px;
}

// Lanczos-3: sinc(x) sinc(x/3), |x| < 3
double lanczos3(double x) { return std::abs(x) < 3.0 ? sinc(x) * sinc(x / 3.0) : 0.0; }

// Catmull-Rom cubic (Keys, a = -0.5), |x| < 2
double catmullRom(double x)
{
    x = std::abs(x);
    if (x < 1.0) return 1.5 * x * x * x - 2.5 * x * x + 1.0;
    if (x < 2.0) return -0.5 * x * x * x + 2.5 * x * x - 4.0 * x + 2.0;
    return 0.0;
}

// Interpolates every channel of band at (x, y) with a separable kernel of half-support `support`;
// taps beyond the edge repeat the edge pixel, NaN taps are left out and the weights renormalised.
void sampleAt(const Band& band, double x, double y, ResampleFilter filter, float outside, float* out)
{
    const int w = band.width, h = band.height, nc = band.channels;
    if (!(x >= -0.5 && x <= w - 0.5 && y >= -0.5 && y <= h - 0.5)) {
        for (int c = 0; c < nc; ++c) out[c] = outside;
        return;
    }
    const int support = filter == ResampleFilter::Lanczos3 ? 3 : 2;
    double wx[6], wy[6];
    const int x0 = int(std::floor(x)) - support + 1, y0 = int(std::floor(y)) - support + 1;
    for (int k = 0; k < 2 * support; ++k) {
        wx[k] = filter == ResampleFilter::Lanczos3 ? lanczos3(x - (x0 + k)) : catmullRom(x - (x0 + k));
        wy[k] = filter == ResampleFilter::Lanczos3 ? lanczos3(y - (y0 + k)) : catmullRom(y - (y0 + k));
    }
    for (int c = 0; c < nc; ++c) {
        double acc = 0.0, wsum = 0.0;
        for (int j = 0; j < 2 * support; ++j) {
            const int yy = std::clamp(y0 + j, 0, h - 1);
            for (int i = 0; i < 2 * support; ++i) {
                const float v = band.at(std::clamp(x0 + i, 0, w - 1), yy, c);
                if (std::isnan(v)) continue;
                const double wt = wx[i] * wy[j];
                acc += wt * v;
                wsum += wt;
            }
        }
        out[c] = wsum > 0.25 ? float(acc / wsum) : std::numeric_limits<float>::quiet_NaN();
    }
}

} // namespace

Deprojection deproject(const Band& band, const Moments& m, const DeprojectOptions& opt)
{
    if (!m.region.sameSize(band)) {
        throw InputError(band.path + ": the moments were measured on a " + std::to_string(m.region.width) + "x" + std::to_string(m.region.height) +
                         " grid, the band is " + std::to_string(band.width) + "x" + std::to_string(band.height));
    }
    Deprojection d;
    d.geometry = galaxyGeometry(m, opt, band.path);
    const Geometry& g = d.geometry;
    const DiskFrame frame(g.cx, g.cy, g.pa_deg);
    const double cp = frame.c, sp = frame.s;
    const double cosi = std::cos(glm::radians(g.inclination_deg));

    // Crop radius: a quantile of the face-on radii of the galaxy region, with a margin
    if (opt.crop_radius_px) {
        d.radius_px = *opt.crop_radius_px;
    } else {
        std::vector<double> r;
        for (size_t i = 0; i < m.region.size(); ++i) {
            if (!m.region[i]) continue;
            r.push_back(frame.radius(double(i % m.region.width), double(i / m.region.width), cosi));
        }
        const double q = std::clamp(opt.crop_quantile, 0.0, 1.0);
        // The order statistic of rank floor(q n) (core/stats.h's quantile takes floor(q (n - 1))).
        const double rq = r.empty() ? 0.0 : orderStatistic(r, std::min(r.size() - 1, std::size_t(q * double(r.size()))));
        d.radius_px = std::max(2.0, rq * opt.crop_margin);
    }
    if (!(d.radius_px > 0.0) || d.radius_px > 1e5) throw InputError(band.path + ": crop radius " + std::to_string(d.radius_px) + " px is not usable");

    // The crop ellipse's bounding box in the input (semi-axes R along the PA and R cos i across)
    const double a = d.radius_px, b = d.radius_px * cosi;
    const double hx = std::sqrt(a * a * cp * cp + b * b * sp * sp), hy = std::sqrt(a * a * sp * sp + b * b * cp * cp);
    d.crop_x0 = std::clamp(int(std::floor(g.cx - hx)), 0, band.width - 1);
    d.crop_x1 = std::clamp(int(std::ceil(g.cx + hx)), 0, band.width - 1);
    d.crop_y0 = std::clamp(int(std::floor(g.cy - hy)), 0, band.height - 1);
    d.crop_y1 = std::clamp(int(std::ceil(g.cy + hy)), 0, band.height - 1);

    if (!opt.resample) return d;
    // Face-on pixel (u, v) (v up) sits at (u, v cos i) in the disk's own axes: rotate by the PA
    const int N = int(std::ceil(d.radius_px)), side = 2 * N + 1;
    d.face_on = Band(side, side, band.channels);
    d.face_on.path = band.path;
    d.face_on.colorspace = band.colorspace;
    tbb::parallel_for(tbb::blocked_range<int>(0, side), [&](const tbb::blocked_range<int>& rows) {
        for (int oy = rows.begin(); oy < rows.end(); ++oy)
            for (int ox = 0; ox < side; ++ox) {
                const glm::dvec2 p = frame.toPicture(ox - N, (N - oy) * cosi);
                sampleAt(band, p.x, p.y, opt.filter, opt.outside, &d.face_on.at(ox, oy, 0));
            }
    });
    return d;
}

namespace {

// Per channel, the median of the band in the elliptical ring just outside the map radius (the galaxy's pixels and the
// sky's, not a companion's or the picture's exterior): what is left there of sky and halo. Taken off before the
// weight, it makes the light fall to zero at the map radius instead of ending in a faint plateau with a rim.
// Where the picture ends before that ring, the ring just inside the map radius; 0 where neither has 50 pixels.
std::vector<double> edgeBackground(const Band& band, const GalaxySegment& seg)
{
    const DiskFrame frame(seg.cx, seg.cy, seg.pa_deg);
    const double q = std::max(0.05, seg.axis_ratio), R = seg.map_radius_px;
    const double width = std::max(3.0, 2.0 * seg.smooth_radius);
    std::vector<double> out(size_t(band.channels), 0.0);
    for (const auto& [lo, hi] : {std::pair{R, R + width}, std::pair{R - width, R}}) {
        std::vector<std::vector<float>> vals(size_t(band.channels));
        for (int y = 0; y < band.height; ++y)
            for (int x = 0; x < band.width; ++x) {
                const size_t i = size_t(y) * band.width + x;
                if (seg.label[i] >= 2) continue;
                const double r = frame.radius(x, y, q);
                if (r < lo || r >= hi) continue;
                for (int c = 0; c < band.channels; ++c)
                    if (std::isfinite(band.at(x, y, c))) vals[size_t(c)].push_back(band.at(x, y, c));
            }
        if (vals[0].size() < 50) continue;
        for (int c = 0; c < band.channels; ++c) out[size_t(c)] = median(vals[size_t(c)]);
        return out;
    }
    return out;
}

// Where another source sat in front of the disk (a companion, a masked crowd), its pixels carry no weight, and the
// volume would have a round hole there. They, and the galaxy's pixels its blurred mask dimmed, take the galaxy's own
// light at their elliptical radius instead: the median over the galaxy's pixels of that ring (width the smoothing
// length), blended in by the blurred mask, times the taper to the map radius. Outside the map radius nothing changes.
void fillCovered(Band& galaxy, const Band& band, const std::vector<double>& edge, const GalaxySegment& seg)
{
    const int w = band.width, h = band.height, r = seg.smooth_radius; // segmentWeight's blur of the other sources
    const size_t n = seg.label.size();
    Image<float> other(w, h);
    bool any = false;
    for (size_t i = 0; i < n; ++i) any |= (other[i] = seg.label[i] == 2 ? 1.0f : 0.0f) > 0.0f;
    if (!any) return;
    const Image<float> cover = boxBlur(other, r);
    const DiskFrame frame(seg.cx, seg.cy, seg.pa_deg);
    const double q = std::max(0.05, seg.axis_ratio), R0 = seg.outer_radius_px, R1 = seg.map_radius_px, dr = std::max(1.0, double(r));
    const int rings = int(R1 / dr) + 1;
    std::vector<std::vector<std::vector<float>>> vals(size_t(band.channels), std::vector<std::vector<float>>(size_t(rings)));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            const double re = frame.radius(x, y, q);
            if (seg.label[i] != 1 || cover[i] > 0.0f || re >= R1) continue;
            for (int c = 0; c < band.channels; ++c)
                if (std::isfinite(band.at(x, y, c))) vals[size_t(c)][size_t(re / dr)].push_back(float(band.at(x, y, c) - edge[size_t(c)]));
        }
    std::vector<std::vector<double>> med(size_t(band.channels), std::vector<double>(size_t(rings), std::nan("")));
    for (int c = 0; c < band.channels; ++c)
        for (int k = 0; k < rings; ++k)
            if (vals[size_t(c)][size_t(k)].size() >= 8) med[size_t(c)][size_t(k)] = medianInPlace(vals[size_t(c)][size_t(k)]);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            const double re = frame.radius(x, y, q), f = std::clamp(double(cover[i]), 0.0, 1.0);
            if (!(f > 0.0) || re >= R1 || seg.label[i] == 3) continue;
            const double taper = mapTaper(re, R0, R1);
            for (int c = 0; c < band.channels; ++c) {
                const double m = med[size_t(c)][size_t(re / dr)]; // NaN: a ring the galaxy hardly reaches, left as it is
                float& v = galaxy.data[i * galaxy.channels + c];
                if (std::isfinite(v) && std::isfinite(m)) v += float(f * taper * m);
            }
        }
}

} // namespace

Deprojection deprojectGalaxy(const Band& band, const Moments& m, const GalaxySegment& seg, const DeprojectOptions& opt)
{
    if (seg.weight.empty()) return deproject(band, m, opt);
    if (!seg.weight.sameSize(band)) throw InputError(band.path + ": the segment was measured on another grid");
    // Only the galaxy's light: the band less what is left at its edge, times the segment's weight (NaN stays NaN),
    // cropped at the map radius.
    const std::vector<double> edge = edgeBackground(band, seg);
    DeprojectOptions o = opt;
    if (!o.crop_radius_px) o.crop_radius_px = seg.map_radius_px;
    if (!opt.resample) {
        Deprojection d = deproject(band, m, o);
        d.edge_background = edge;
        return d;
    }
    Band galaxy = band;
    for (size_t i = 0; i < galaxy.pixelCount(); ++i)
        for (int c = 0; c < galaxy.channels; ++c) {
            float& v = galaxy.data[i * galaxy.channels + c];
            v = float((v - edge[size_t(c)]) * seg.weight[i]);
        }
    fillCovered(galaxy, band, edge, seg);
    Deprojection d = deproject(galaxy, m, o);
    d.edge_background = edge;
    return d;
}

} // namespace galaxy
