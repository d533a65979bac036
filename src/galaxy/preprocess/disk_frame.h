#pragma once
// The disk's frame on the picture: the one place that owns the orientation convention of preprocess.h. The centre
// (cx, cy) is in input pixels (x = column, y = row, row 0 at the top, pixel centres at integers); the position angle
// of the major axis is counter-clockwise from +x toward up, as displayed. Axis coordinates (u, v) are in pixels:
// u along the major axis, v along the minor axis at PA + 90 degrees (toward up for PA 0).
//
//   const galaxy::DiskFrame f(g.cx, g.cy, g.pa_deg);
//   glm::dvec2 uv = f.toAxes(x, y);          // picture -> axes
//   glm::dvec2 xy = f.toPicture(uv.x, uv.y); // axes -> picture
//   double r = f.radius(x, y, q);            // elliptical radius: the semi-major axis of the ellipse through (x, y)
#include <glm/trigonometric.hpp>
#include <glm/vec2.hpp>

#include <cmath>

namespace galaxy {

struct DiskFrame {
    double cx = 0, cy = 0;
    double c = 1, s = 0; ///< cos and sin of the position angle

    DiskFrame(double centre_x, double centre_y, double pa_deg)
        : cx(centre_x), cy(centre_y), c(std::cos(glm::radians(pa_deg))), s(std::sin(glm::radians(pa_deg))) {}

    glm::dvec2 toAxes(double x, double y) const
    {
        const double dx = x - cx, dyUp = cy - y;
        return {dx * c + dyUp * s, -dx * s + dyUp * c};
    }

    glm::dvec2 toPicture(double u, double v) const { return {cx + u * c - v * s, cy - (u * s + v * c)}; }

    /// sqrt(u^2 + (v / q)^2) of (x, y).
    double radius(double x, double y, double q) const
    {
        const glm::dvec2 a = toAxes(x, y);
        return std::hypot(a.x, a.y / q);
    }

    /// The major axis as a picture direction (rows down), and the minor axis' opposite (-v), the direction the
    /// figures and the symmetry rings step along (an ellipse is the same either way).
    glm::dvec2 major() const { return {c, -s}; }
    glm::dvec2 minorDown() const { return {s, c}; }
};

} // namespace galaxy
