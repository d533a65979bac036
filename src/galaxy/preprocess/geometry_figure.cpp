// The geometry figure: the photograph with what pre-processing found drawn over it (report.html, galaxyvdb geometry).
#include "galaxy/preprocess/disk_frame.h"
#include "galaxy/preprocess/preprocess.h"

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>

namespace galaxy {

// The photograph as read, display-referred, with what pre-processing found drawn over it: the disk's
// outline at the crop radius (ellipse of axis ratio cos i along the PA, yellow), its major axis and
// centre (cyan), the isophote ellipses (magenta), the bar (orange), over the removed foreground stars' pixels (tinted
// green; the saturated ones ringed at their masks' radius) and the masked companions (tinted red).
ImageRGB geometryFigure(const Band& b, const Preprocessed& p, const DisplayOptions& display)
{
    ImageRGB img(b.width, b.height);
    for (size_t q = 0; q < b.pixelCount(); ++q)
        for (int c = 0; c < 3; ++c) {
            const float v = b.data[q * b.channels + (b.channels == 1 ? 0 : c)];
            img.data[3 * q + c] = std::isfinite(v) ? std::max(0.0f, v - float(p.sky.level[b.channels == 1 ? 0 : c])) : 0.0f;
        }
    DisplayOptions d = display;
    d.exposure_stops = autoExposureStops(img) + display.exposure_stops;
    applyDisplayTransform(img, d);
    const auto dot = [&](double x, double y, const glm::vec3& col, int rad) {
        for (int dy = -rad; dy <= rad; ++dy)
            for (int dx = -rad; dx <= rad; ++dx) {
                const int px = int(std::lround(x)) + dx, py = int(std::lround(y)) + dy;
                if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
                float* out = img.pixel(px, py);
                out[0] = col.r; out[1] = col.g; out[2] = col.b;
            }
    };
    // Beneath the geometry: what was taken out. The removed stars' pixels tinted green (a crowded field's thousands of
    // rings hid the galaxy and its ellipses) and the saturated stars, whose halos were subtracted beyond their masks,
    // ringed at the masks' radius; the masked companions tinted red.
    const size_t n = size_t(img.width) * size_t(img.height);
    const auto& sm = p.stars.mask;
    for (size_t q = 0; q < sm.size() && q < n; ++q)
        if (sm[q] == StarMask::StarRemoved) {
            float* out = img.data.data() + 3 * q;
            out[0] *= 0.55f, out[1] = 0.55f * out[1] + 0.45f, out[2] *= 0.55f;
        }
    for (const auto& st : p.stars.stars) {
        if (!st.saturated) continue;
        const double r = std::max(4.0, st.radius);
        const int steps = std::max(24, int(2.0 * M_PI * r));
        for (int k = 0; k < steps; ++k) {
            const double t = 2.0 * M_PI * k / steps;
            dot(st.x + r * std::cos(t), st.y + r * std::sin(t), {0.2f, 1.0f, 0.3f}, 0);
        }
    }
    const auto& lab = p.segment.label;
    for (size_t q = 0; q < lab.size() && q < n; ++q)
        if (lab[q] == 2) img.data[3 * q] = std::min(1.0f, 0.5f + img.data[3 * q]);
    const Geometry& g = p.deprojection.geometry;
    const double a = p.deprojection.radius_px;
    const double bminor = a * std::cos(glm::radians(g.inclination_deg));
    const DiskFrame frame(g.cx, g.cy, g.pa_deg);
    const glm::dvec2 u = frame.major(), v = frame.minorDown(), c(g.cx, g.cy);
    const int thick = std::max(0, std::min(img.width, img.height) / 400);
    for (int k = 0; k < 4000; ++k) {
        const double t = 2.0 * M_PI * k / 4000.0;
        const glm::dvec2 p = c + a * std::cos(t) * u + bminor * std::sin(t) * v;
        dot(p.x, p.y, {1.0f, 0.85f, 0.1f}, thick);
    }
    for (int k = -1000; k <= 1000; ++k) {
        const glm::dvec2 p = c + (a * k / 1000.0) * u;
        dot(p.x, p.y, {0.2f, 0.9f, 1.0f}, thick);
    }
    dot(c.x, c.y, {0.2f, 0.9f, 1.0f}, 2 + thick);
    // The isophote ellipses the geometry came from (magenta), and the masked companions (tinted red).
    for (const auto& e : p.segment.ellipses) {
        const DiskFrame ef(e.cx, e.cy, e.pa_deg);
        const glm::dvec2 eu = ef.major(), ev = ef.minorDown(), ec(e.cx, e.cy);
        for (int k = 0; k < 1500; ++k) {
            const double t = 2.0 * M_PI * k / 1500.0;
            const glm::dvec2 p = ec + e.sma_px * std::cos(t) * eu + e.sma_px * e.axis_ratio * std::sin(t) * ev;
            dot(p.x, p.y, {1.0f, 0.3f, 0.9f}, 0);
        }
    }
    // The bar, where one was found (orange): its most elongated ellipse's major axis out to its end.
    if (p.segment.bar.found) {
        const glm::dvec2 bu = DiskFrame(g.cx, g.cy, p.segment.bar.pa_deg).major();
        for (int k = -500; k <= 500; ++k) {
            const glm::dvec2 q = c + (p.segment.bar.end_px * k / 500.0) * bu;
            dot(q.x, q.y, {1.0f, 0.45f, 0.0f}, thick);
        }
    }
    return img;
}

} // namespace galaxy
