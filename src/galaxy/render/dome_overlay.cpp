#include "galaxy/render/dome_overlay.h"

#include "galaxy/core/error.h"

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cmath>

namespace galaxy {

std::vector<float> domeOverlay(const Camera& cam)
{
    if (cam.spec().type != CameraType::Fisheye) throw InputError("the dome overlay needs a fisheye camera");
    const int W = cam.spec().width, H = cam.spec().height;
    const double s = std::min(W, H);
    const double halfFov = 0.5 * cam.fovRadians();
    const double pxPerRad = 0.5 * s / halfFov;     // equidistant: radius in pixels per radian
    const double lw = std::max(1.0, s / 512.0);    // line half-width in pixels
    const double deg = glm::pi<double>() / 180.0;
    std::vector<float> out(size_t(W) * H * 4, 0.0f);

    for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            float* p = &out[(size_t(y) * W + x) * 4];
            auto paint = [p](float r, float g, float b, float a) { p[0] = r; p[1] = g; p[2] = b; p[3] = a; };
            const double px = x + 0.5, py = y + 0.5;
            const double u = (2.0 * px - W) / s, v = (H - 2.0 * py) / s;
            const double r = std::sqrt(u * u + v * v);       // 1 at the rim
            const double rPix = r * 0.5 * s;
            // Outside the circle: a veil, and the rim itself.
            if (std::abs(rPix - 0.5 * s) <= lw) { paint(1, 1, 1, 1); continue; }
            if (r > 1.0) { paint(0.2f, 0.2f, 0.2f, 0.6f); continue; }
            // Front marker: a tick at the bottom rim.
            if (std::abs(px - 0.5 * W) <= 2 * lw && v < 0.0 && r > 0.94) { paint(1, 0, 0, 1); continue; }
            const CameraRay ray = cam.ray(px, py);
            if (!ray.valid) continue;
            // The front of the dome: a red disc of 2 degrees radius.
            const double toFront = std::acos(std::clamp(glm::dot(ray.dir, cam.front()), -1.0, 1.0));
            if (toFront * pxPerRad <= std::max(2.0 * deg * pxPerRad, 3.0 * lw)) { paint(1, 0, 0, 1); continue; }
            // The audience's horizon (elevation 0 above the zenith).
            const double el = std::asin(std::clamp(glm::dot(ray.dir, cam.zenith()), -1.0, 1.0));
            if (std::abs(el) * pxPerRad <= lw) { paint(0, 1, 1, 1); continue; }
            // Rings every 10 degrees from the axis, and the axis cross.
            const double thetaDeg = r * halfFov / deg;
            const double ringPix = std::abs(thetaDeg - 10.0 * std::round(thetaDeg / 10.0)) * deg * pxPerRad;
            if (thetaDeg > 5.0 && ringPix <= 0.5 * lw + 0.25) { paint(0.6f, 0.6f, 0.6f, 0.8f); continue; }
            const double dx = std::abs(px - 0.5 * W), dy = std::abs(py - 0.5 * H);
            if ((dx <= lw && dy <= 8 * lw) || (dy <= lw && dx <= 8 * lw)) { paint(1, 1, 0, 1); continue; }
        }
    }
    return out;
}

} // namespace galaxy
