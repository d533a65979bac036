#pragma once
// Analytic test images for the pre-processing tests: elliptical profiles with known centre, position
// angle (degrees counter-clockwise from +x toward up, preprocess.h) and axis ratio, point sources.
#include "galaxy/image/image_input.h"

#include <cmath>
#include <random>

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

/// Adds a round Gaussian point source (PSF sigma psf, peak amplitude) to every channel.
inline void addStar(Band& b, double x0, double y0, double amplitude, double psf)
{
    const int r = int(std::ceil(5 * psf));
    for (int y = std::max(0, int(y0) - r); y <= std::min(b.height - 1, int(y0) + r); ++y)
        for (int x = std::max(0, int(x0) - r); x <= std::min(b.width - 1, int(x0) + r); ++x)
            for (int c = 0; c < b.channels; ++c)
                b.at(x, y, c) += float(amplitude * std::exp(-0.5 * ((x - x0) * (x - x0) + (y - y0) * (y - y0)) / (psf * psf)));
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

} // namespace galaxy::test
