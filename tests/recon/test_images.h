#pragma once
// Analytic test images for the pre-processing tests: elliptical profiles with known centre, position
// angle (degrees counter-clockwise from +x toward up, preprocess.h) and axis ratio, point sources.
#include "galaxy/image/image_input.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>

namespace galaxy::test {

enum class Profile { Gaussian, Exponential };

/// Elliptical radius of (x, y) about (cx, cy): major axis at pa_deg, minor/major ratio q.
inline double ellipticalRadius(double x, double y, double cx, double cy, double pa_deg, double q)
{
    const double pa = pa_deg * M_PI / 180.0;
    const double dx = x - cx, dyUp = cy - y;
    const double u = dx * std::cos(pa) + dyUp * std::sin(pa), v = -dx * std::sin(pa) + dyUp * std::cos(pa);
    return std::hypot(u, v / q);
}

/// peak * exp(-r^2 / 2 s^2) or peak * exp(-r / s) of the elliptical radius, at pixel centres.
inline double profileValue(Profile p, double r, double s, double peak)
{
    return p == Profile::Gaussian ? peak * std::exp(-0.5 * r * r / (s * s)) : peak * std::exp(-r / s);
}

inline Band ellipseImage(int w, int h, double cx, double cy, double pa_deg, double q, Profile p, double s, double peak = 1.0,
                         const std::string& path = "synthetic-ellipse")
{
    Band b(w, h, 1);
    b.path = path;
    b.colorspace = "linear";
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) b.at(x, y) = float(profileValue(p, ellipticalRadius(x, y, cx, cy, pa_deg, q), s, peak));
    return b;
}

/// Adds a round Gaussian point source (PSF sigma psf, peak amplitude) to every channel, times its colour there
/// (channel c takes colour[min(c, 2)]; white by default).
inline void addStar(Band& b, double x0, double y0, double amplitude, double psf, const std::array<double, 3>& colour = {1.0, 1.0, 1.0})
{
    const int r = int(std::ceil(5 * psf));
    for (int y = std::max(0, int(y0) - r); y <= std::min(b.height - 1, int(y0) + r); ++y)
        for (int x = std::max(0, int(x0) - r); x <= std::min(b.width - 1, int(x0) + r); ++x) {
            const double g = amplitude * std::exp(-0.5 * ((x - x0) * (x - x0) + (y - y0) * (y - y0)) / (psf * psf));
            for (int c = 0; c < b.channels; ++c) b.at(x, y, c) += float(g * colour[size_t(std::min(c, 2))]);
        }
}

/// Adds a constant sky and Gaussian noise (seeded).
inline void addSkyAndNoise(Band& b, double sky, double sigma, unsigned seed)
{
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, sigma);
    for (float& v : b.data) v += float(sky + (sigma > 0 ? n(rng) : 0.0));
}

/// Difference of two position angles in degrees, modulo 180 (an axis has no direction), in [0, 90].
inline double paDifference(double a, double b)
{
    double d = std::fmod(std::abs(a - b), 180.0);
    return std::min(d, 180.0 - d);
}


/// A spiral galaxy as a telescope sees it, for the segmentation and geometry tests: an exponential disk of scale
/// length h (px) with two logarithmic arms (pitch 20 deg, relative amplitude `arms`), seen at inclination i and
/// position angle pa as an oblate disk of intrinsic flattening q0 (apparent axis ratio sqrt(cos^2 i + q0^2 sin^2 i),
/// Hubble 1926, the relation recon inverts), plus a round bulge (peak `bulge`, scale h / 6). Linear, peak about 1.
struct SpiralSpec {
    int width = 400, height = 400;
    double cx = 200.3, cy = 199.6, pa_deg = 30.0, inclination_deg = 50.0, q0 = 0.2;
    double h = 25.0, arms = 0.3, bulge = 1.0;
    double apparentAxisRatio() const
    {
        const double c = std::cos(inclination_deg * M_PI / 180.0), s = std::sin(inclination_deg * M_PI / 180.0);
        return std::sqrt(c * c + q0 * q0 * s * s);
    }
};

inline Band spiralImage(const SpiralSpec& g, const std::string& path = "synthetic-spiral")
{
    Band b(g.width, g.height, 1);
    b.path = path;
    b.colorspace = "linear";
    const double pa = g.pa_deg * M_PI / 180.0, q = g.apparentAxisRatio(), cot = 1.0 / std::tan(20.0 * M_PI / 180.0);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const double dx = x - g.cx, dyUp = g.cy - y;
            const double u = dx * std::cos(pa) + dyUp * std::sin(pa), v = (-dx * std::sin(pa) + dyUp * std::cos(pa)) / q;
            const double R = std::hypot(u, v), th = std::atan2(v, u);
            const double arm = 1.0 + g.arms * std::cos(2.0 * th - 2.0 * cot * std::log(std::max(R, 1.0) / g.h));
            const double rb = std::hypot(dx, dyUp);
            b.at(x, y) = float(std::exp(-R / g.h) * arm + g.bulge * std::exp(-rb / (g.h / 6.0)));
        }
    return b;
}

/// Adds a companion galaxy: a round exponential blob of scale s and peak amplitude at (x0, y0).
inline void addCompanion(Band& b, double x0, double y0, double amplitude, double s)
{
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x)
            for (int c = 0; c < b.channels; ++c) b.at(x, y, c) += float(amplitude * std::exp(-std::hypot(x - x0, y - y0) / s));
}

/// Blanks (NaN) everything outside a rectangle inset by `inset` px and rotated by `deg` about the image centre: the
/// border of a rotated, mosaicked picture.
inline void blankOutsideRotatedFrame(Band& b, double deg, double inset)
{
    const double a = deg * M_PI / 180.0, cx = 0.5 * (b.width - 1), cy = 0.5 * (b.height - 1);
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x) {
            const double u = (x - cx) * std::cos(a) + (y - cy) * std::sin(a), v = -(x - cx) * std::sin(a) + (y - cy) * std::cos(a);
            if (std::abs(u) > 0.5 * b.width - inset || std::abs(v) > 0.5 * b.height - inset)
                for (int c = 0; c < b.channels; ++c) b.at(x, y, c) = std::numeric_limits<float>::quiet_NaN();
        }
}

} // namespace galaxy::test
