// The observed view: see observed.h.
#include "galaxy/recon/observed.h"
#include "galaxy/preprocess/disk_frame.h"

#include "galaxy/core/error.h"

#include <glm/trigonometric.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

namespace galaxy {

void observedRay(const Geometry& g, double kpc_per_px, const Bounds& bounds, double x, double y, glm::dvec3& origin,
                 glm::dvec3& dir)
{
    const double inc = glm::radians(g.inclination_deg);
    const double ci = std::cos(inc), si = std::sin(inc);
    // Undo the position angle: picture offsets (right, up) to sky coordinates along and across the major axis.
    const glm::dvec2 axes = DiskFrame(g.cx, g.cy, g.pa_deg).toAxes(x, y);
    const double u = axes.x * kpc_per_px, v = axes.y * kpc_per_px;
    // The sky point on the plane through the origin perpendicular to the view, then back along the view.
    const glm::dvec3 onSky(u, v * ci, v * si);
    dir = glm::dvec3(0.0, si, -ci);
    const double back = 2.0 * glm::length(bounds.size()) + 1.0;
    origin = onSky - back * dir;
}

ImageRGB renderObserved(const RayMarcher& rm, const Geometry& g, double kpc_per_px, int width, int height, const Bounds& bounds)
{
    if (!(kpc_per_px > 0.0) || !std::isfinite(kpc_per_px)) throw InputError("the observed view needs a positive pixel scale");
    if (width <= 0 || height <= 0) throw InputError("the observed view needs a positive picture size");
    ImageRGB img(width, height);
    tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < width; ++x) {
                glm::dvec3 o, d;
                observedRay(g, kpc_per_px, bounds, x, y, o, d);
                const glm::vec3 L = rm.trace(o, d);
                float* p = img.pixel(x, y);
                p[0] = L.x, p[1] = L.y, p[2] = L.z;
            }
    });
    return img;
}

} // namespace galaxy
