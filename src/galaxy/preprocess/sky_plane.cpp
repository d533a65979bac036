// The sky's gradient (preprocess.h, fitSkyPlane): a mesh of sigma-clipped box medians, as photutils' Background2D
// makes, with the boxes that hold the galaxy or other sources rejected, and a plane fitted to the rest by
// iteratively clipped least squares. A plane rather than an interpolated mesh: the galaxy covers the middle of the
// picture, and interpolating the mesh across that hole would invent structure where only the trend is known.
#include "galaxy/core/stats.h"
#include "galaxy/preprocess/preprocess.h"

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <cmath>

namespace galaxy {

namespace {

struct MeshBox {
    double x, y, value, sigma;
};

// The sigma-clipped median of one box of channel c (NaN when too few finite pixels), and the robust sigma of its
// pixels kept: the pixel noise, which a gradient across the picture does not inflate as it does the border's.
double boxMedian(const Band& band, int c, int x0, int y0, int size, std::vector<float>& vals, double& sigma)
{
    vals.clear();
    for (int y = y0; y < std::min(band.height, y0 + size); ++y)
        for (int x = x0; x < std::min(band.width, x0 + size); ++x) {
            const float v = band.at(x, y, c);
            if (std::isfinite(v)) vals.push_back(v);
        }
    if (vals.size() < size_t(size * size / 2)) return std::nan("");
    double level = 0.0;
    for (int it = 0; it < 5; ++it) {
        level = median(vals);
        std::vector<float> dev(vals.size());
        for (size_t i = 0; i < vals.size(); ++i) dev[i] = float(std::abs(vals[i] - level));
        sigma = kMadToSigma * medianInPlace(dev);
        const double lim = 3.0 * sigma;
        const size_t before = vals.size();
        std::erase_if(vals, [&](float v) { return std::abs(v - level) > lim; });
        if (vals.size() == before || vals.empty()) break;
    }
    return vals.empty() ? level : median(vals);
}

// Least-squares plane a + b x + c y through the boxes kept.
bool fitPlane(const std::vector<MeshBox>& boxes, const std::vector<bool>& keep, glm::dvec3& p)
{
    glm::dmat3 A(0.0);
    glm::dvec3 rhs(0.0);
    int n = 0;
    for (size_t k = 0; k < boxes.size(); ++k) {
        if (!keep[k]) continue;
        const glm::dvec3 row(1.0, boxes[k].x, boxes[k].y);
        A += glm::outerProduct(row, row);
        rhs += row * boxes[k].value;
        ++n;
    }
    if (n < 6 || !(std::abs(glm::determinant(A)) > 1e-12)) return false;
    p = glm::inverse(A) * rhs;
    return true;
}

} // namespace

SkyPlane fitSkyPlane(const Band& band, const SkyPlaneOptions& opt)
{
    SkyPlane out;
    const int w = band.width, h = band.height;
    const int size = std::max(opt.min_box_px, std::min(w, h) / std::max(1, opt.boxes_across));
    out.box_px = size;
    const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1), scale = 0.5 * std::max(w, h);
    std::vector<float> vals;
    for (int c = 0; c < band.channels; ++c) {
        std::vector<MeshBox> boxes;
        for (int y0 = 0; y0 + size / 2 < h; y0 += size)
            for (int x0 = 0; x0 + size / 2 < w; x0 += size) {
                double sig = 0.0;
                const double v = boxMedian(band, c, x0, y0, size, vals, sig);
                const double bx = x0 + 0.5 * (std::min(w, x0 + size) - x0) - 0.5, by = y0 + 0.5 * (std::min(h, y0 + size) - y0) - 0.5;
                if (std::isfinite(v)) boxes.push_back({(bx - cx) / scale, (by - cy) / scale, v, sig});
            }
        glm::dvec3 p(0.0);
        std::vector<bool> keep(boxes.size(), true);
        // Reject the boxes on sources (one-sided: sources are brighter) about the current plane, until stable.
        for (int it = 0; it < 10; ++it) {
            if (!fitPlane(boxes, keep, p)) { p = glm::dvec3(0.0); break; }
            std::vector<double> res;
            for (size_t k = 0; k < boxes.size(); ++k)
                if (keep[k]) res.push_back(boxes[k].value - (p.x + p.y * boxes[k].x + p.z * boxes[k].y));
            const double med = median(res);
            std::vector<double> dev;
            for (double r : res) dev.push_back(std::abs(r - med));
            const double sig = std::max(1e-12, kMadToSigma * median(dev));
            bool changed = false;
            for (size_t k = 0; k < boxes.size(); ++k) {
                const double r = boxes[k].value - (p.x + p.y * boxes[k].x + p.z * boxes[k].y) - med;
                const bool k2 = r < opt.clip_sigma * sig && r > -2.0 * opt.clip_sigma * sig;
                changed |= k2 != keep[k];
                keep[k] = k2;
            }
            if (!changed) break;
        }
        out.used = std::max(out.used, int(std::count(keep.begin(), keep.end(), true)));
        out.boxes = int(boxes.size());
        // Per pixel: a + b (x - cx) / scale + c (y - cy) / scale.
        // Only a detected gradient is subtracted: its rise from the centre to a corner is at least opt.min_sigma of the
        // pixel noise (the median of the sky boxes' own) (a plane fitted to a flat sky is noise, and where the galaxy fills the picture it is
        // partly the galaxy's own light).
        std::vector<double> noise;
        for (size_t k = 0; k < boxes.size(); ++k)
            if (keep[k]) noise.push_back(boxes[k].sigma);
        double top = 0.0;
        for (const auto& bx : boxes) top = std::max(top, std::abs(bx.value));
        const double rise = std::abs(p.y) + std::abs(p.z), sigma = std::max(median(noise), 1e-4 * top); // quantised skies
        out.significance = std::max(out.significance, sigma > 0.0 ? rise / sigma : 0.0);
        out.coeff.push_back({p.x - (p.y * cx + p.z * cy) / scale, p.y / scale, p.z / scale});
    }
    out.applied = out.significance >= opt.min_sigma;
    if (!out.applied) out.coeff.clear();
    return out;
}

void subtractSkyPlane(Band& band, const SkyPlane& plane)
{
    for (int y = 0; y < band.height; ++y)
        for (int x = 0; x < band.width; ++x)
            for (int c = 0; c < band.channels && size_t(c) < plane.coeff.size(); ++c) {
                const auto& k = plane.coeff[size_t(c)];
                band.at(x, y, c) -= float(k[0] + k[1] * x + k[2] * y);
            }
}

} // namespace galaxy
