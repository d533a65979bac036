#pragma once
// A pixel's ring and 45-degree sector about a point, for ring-and-sector profiles (a star's halo, how far its
// light reaches). They run over every pixel of an 81 x 81 box for each of hundreds of stars in a crowded field, so
// they avoid atan2 and hypot, yet give exactly what the formulas give:
//
//   const int s = galaxy::sectorOf(x - cx, y - cy); // floor((atan2(dy, dx) + pi) / (pi / 4)), clamped to 0..7
//   const long r = galaxy::ringOf(x - cx, y - cy);  // lround(hypot(dx, dy))
//   const double d = galaxy::radiusOf(x - cx, y - cy); // hypot(dx, dy) for d <= R, d < n, roundRadius(d)
//
// Away from a sector's edge (or a ring's half-integer) by more than 1e-9 relative, the signs and a comparison
// (or sqrt) decide: no rounding of the formula's can reach that far. Nearer, the formula itself is evaluated.
#include <algorithm>
#include <cmath>

namespace galaxy {

/// The sector of the offset (dx, dy): floor((atan2(dy, dx) + pi) / (pi / 4)) clamped to 0..7 (0 from -x turning
/// toward -y, as atan2 runs from -pi), bit for bit the formula's.
inline int sectorOf(double dx, double dy)
{
    const double ax = std::abs(dx), ay = std::abs(dy);
    if (std::min({ax, ay, std::abs(ax - ay)}) <= 1e-9 * std::max(ax, ay))
        return std::clamp(int(std::floor((std::atan2(dy, dx) + M_PI) / (M_PI / 4.0))), 0, 7);
    if (dy < 0) return dx < 0 ? (ax > ay ? 0 : 1) : (ay > ax ? 2 : 3);
    return dx > 0 ? (ax > ay ? 4 : 5) : (ay > ax ? 6 : 7);
}

namespace detail {
/// x (0 <= x < 2^62, a distance or a distance plus a half) within 1e-9 (relative, at least absolute) of an integer;
/// the truncation is x's floor there, and cheaper than std::floor without SSE4.1.
inline bool nearInteger(double x)
{
    const double f = x - double(static_cast<long long>(x));
    return std::min(f, 1.0 - f) <= 1e-9 * std::max(1.0, x);
}
} // namespace detail

/// The distance hypot(dx, dy) as far as comparing it with an integer and rounding it to the nearest go: sqrt of the
/// sum of squares; hypot itself within 1e-9 (relative) of an integer or a half-integer, where the two could fall on
/// either side (they differ by a few units in the last place).
inline double radiusOf(double dx, double dy)
{
    const double d = std::sqrt(dx * dx + dy * dy);
    return detail::nearInteger(2.0 * d) ? std::hypot(dx, dy) : d;
}

/// lround(d) of a distance d >= 0, without the library call away from half-integers (where d + 0.5 cannot round
/// across an integer).
inline long roundRadius(double d)
{
    const double up = d + 0.5;
    return detail::nearInteger(up) ? std::lround(d) : long(up);
}

/// The ring of the offset (dx, dy): lround(hypot(dx, dy)), bit for bit.
inline long ringOf(double dx, double dy) { return roundRadius(radiusOf(dx, dy)); }

} // namespace galaxy
