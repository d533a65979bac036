// A pixel's ring and sector (galaxy/core/polar.h) against the formulas they stand for, lround(hypot(dx, dy)) and
// floor((atan2(dy, dx) + pi) / (pi / 4)): on the lattice about centres that put pixels exactly on sector edges and
// half-integer rings, and about random sub-pixel centres (a star's centroid), and at hand-picked offsets.
#include "galaxy/core/polar.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace {

int sectorFormula(double dx, double dy) { return std::clamp(int(std::floor((std::atan2(dy, dx) + M_PI) / (M_PI / 4.0))), 0, 7); }
long ringFormula(double dx, double dy) { return std::lround(std::hypot(dx, dy)); }

} // namespace

TEST(Polar, SectorsFollowAtan2FromMinusXTurningTowardMinusY)
{
    EXPECT_EQ(galaxy::sectorOf(-2.0, -1.0), 0);
    EXPECT_EQ(galaxy::sectorOf(-1.0, -2.0), 1);
    EXPECT_EQ(galaxy::sectorOf(1.0, -2.0), 2);
    EXPECT_EQ(galaxy::sectorOf(2.0, -1.0), 3);
    EXPECT_EQ(galaxy::sectorOf(2.0, 1.0), 4);
    EXPECT_EQ(galaxy::sectorOf(1.0, 2.0), 5);
    EXPECT_EQ(galaxy::sectorOf(-1.0, 2.0), 6);
    EXPECT_EQ(galaxy::sectorOf(-2.0, 1.0), 7);
    EXPECT_EQ(galaxy::sectorOf(-1.0, 0.0), 7); // atan2 = pi: 8, clamped
    EXPECT_EQ(galaxy::sectorOf(0.0, 0.0), 4);  // atan2(0, 0) = 0
    EXPECT_EQ(galaxy::ringOf(3.0, 4.0), 5);
    EXPECT_EQ(galaxy::ringOf(0.5, 0.0), 1); // lround rounds halves away from zero
    EXPECT_EQ(galaxy::ringOf(0.0, -2.5), 3);
}

TEST(Polar, RingAndSectorAreTheFormulasBitForBitOnEdgesAndAtRandomCentres)
{
    // Integer and half-integer centres put pixels on the diagonals, the axes and half-integer radii (3-4-5 and
    // 0.5 offsets); random centres are a centroid's. Every pixel of an 81 x 81 box about each.
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> frac(0.0, 1.0);
    std::vector<std::pair<double, double>> centres{{0.0, 0.0}, {0.5, 0.5}, {0.5, 0.0}, {0.25, 0.75}, {1e-12, -1e-12}};
    for (int k = 0; k < 200; ++k) centres.emplace_back(frac(rng), frac(rng));
    long checked = 0, mismatched = 0;
    for (const auto& [cx, cy] : centres)
        for (int y = -40; y <= 40; ++y)
            for (int x = -40; x <= 40; ++x) {
                const double dx = x - cx, dy = y - cy;
                mismatched += galaxy::sectorOf(dx, dy) != sectorFormula(dx, dy) || galaxy::ringOf(dx, dy) != ringFormula(dx, dy);
                ++checked;
            }
    EXPECT_EQ(mismatched, 0) << "of " << checked;
    // Offsets a hair either side of a sector's edge and of a ring's half-integer.
    for (double eps : {0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-8, -1e-8})
        for (double a : {1.0, 7.0, 33.3}) {
            EXPECT_EQ(galaxy::sectorOf(a, a + eps), sectorFormula(a, a + eps)) << a << " " << eps;
            EXPECT_EQ(galaxy::sectorOf(-a, a + eps), sectorFormula(-a, a + eps)) << a << " " << eps;
            EXPECT_EQ(galaxy::sectorOf(eps, -a), sectorFormula(eps, -a)) << a << " " << eps;
            EXPECT_EQ(galaxy::sectorOf(-a, eps), sectorFormula(-a, eps)) << a << " " << eps;
            EXPECT_EQ(galaxy::ringOf(a + 0.5 + eps, 0.0), ringFormula(a + 0.5 + eps, 0.0)) << a << " " << eps;
            EXPECT_EQ(galaxy::ringOf(0.0, a + 0.5 + eps), ringFormula(0.0, a + 0.5 + eps)) << a << " " << eps;
        }
}

TEST(Polar, RadiusComparesWithIntegersAndRoundsAsHypotDoes)
{
    // Integer centres put pixels at exact integer distances (3-4-5, 5-12-13, the axes), half-integer centres at
    // half-integers; random centres are a centroid's. Every pixel of an 81 x 81 box about each, against every
    // integer a halo compares with (its radius, its bright core).
    std::mt19937 rng(29);
    std::uniform_real_distribution<double> frac(0.0, 1.0);
    std::vector<std::pair<double, double>> centres{{0.0, 0.0}, {0.5, 0.5}, {0.5, 0.0}, {0.0, 0.5}, {1e-12, -1e-12}};
    for (int k = 0; k < 100; ++k) centres.emplace_back(frac(rng), frac(rng));
    long mismatched = 0, exactIntegers = 0;
    for (const auto& [cx, cy] : centres)
        for (int y = -40; y <= 40; ++y)
            for (int x = -40; x <= 40; ++x) {
                const double dx = x - cx, dy = y - cy, h = std::hypot(dx, dy), d = galaxy::radiusOf(dx, dy);
                exactIntegers += h == std::floor(h);
                mismatched += galaxy::roundRadius(d) != std::lround(h);
                for (int n = 0; n <= 60; ++n) mismatched += (d > n) != (h > n) || (d < n) != (h < n);
            }
    EXPECT_EQ(mismatched, 0);
    EXPECT_GT(exactIntegers, 100); // the lattice's own integer distances were among them
    // The classic trap of rounding by adding a half: the double just below 0.5 plus 0.5 rounds to 1.
    const double belowHalf = std::nextafter(0.5, 0.0);
    EXPECT_EQ(galaxy::roundRadius(belowHalf), 0);
    EXPECT_EQ(galaxy::roundRadius(0.5), 1);
    EXPECT_EQ(galaxy::roundRadius(std::nextafter(40.5, 0.0)), 40);
    EXPECT_EQ(galaxy::roundRadius(40.5), 41);
    EXPECT_EQ(galaxy::roundRadius(0.0), 0);
    for (double v : {0.25, 1.7, 2.4999, 3.5001, 39.49, 1e6 + 0.3})
        EXPECT_EQ(galaxy::roundRadius(v), std::lround(v)) << v;
}
