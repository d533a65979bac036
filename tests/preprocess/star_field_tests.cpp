// Foreground stars against the galaxy's own compact sources off its bright disk (removeStars' outlines in a
// crowded field and its field-density rule). The truth is where each source was put: in a crowded field the
// stars must go although their outlines touch, and a group of star-coloured point sources along an outer
// arm (the galaxy's blue clusters) must stay while the scattered field stars around it go.
#include "galaxy/preprocess/preprocess.h"
#include "recon/test_images.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

using namespace galaxy;

namespace {

constexpr int kSize = 320;
constexpr double kCx = 160.0, kCy = 160.0;

struct Field {
    Band band{kSize, kSize, 3};
    std::vector<std::array<double, 2>> stars, clusters;
};

// A star's colour (R, G, B) on the stellar locus: G between R and B
std::array<double, 3> stellar(double blue) { return {1.0, std::sqrt(blue), blue}; }

// A small bright galaxy in the middle (its disk's smooth light under 5% of its peak beyond about 55 px) and
// `nStars` field stars scattered uniformly beyond 60 px, with noise; stars no closer than `minSep` to another.
Field field(int nStars, double minSep, unsigned seed)
{
    Field f;
    f.band.path = "field.png";
    f.band.colorspace = "linear";
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x)
            for (int c = 0; c < 3; ++c)
                f.band.at(x, y, c) = float(0.8 * std::exp(-std::hypot(x - kCx, y - kCy) / 18.0) * std::array{1.0, 0.95, 0.9}[size_t(c)]);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    while (int(f.stars.size()) < nStars) {
        const double x = 8 + (kSize - 16) * u(rng), y = 8 + (kSize - 16) * u(rng);
        if (std::hypot(x - kCx, y - kCy) < 60.0) continue;
        bool clear = true;
        for (const auto& s : f.stars) clear = clear && std::hypot(s[0] - x, s[1] - y) >= minSep;
        if (!clear) continue;
        const double amp = 0.05 + 0.4 * u(rng);
        test::addStar(f.band, x, y, amp, 1.1, stellar(0.6 + 0.6 * u(rng)));
        f.stars.push_back({x, y});
    }
    return f;
}

bool removed(const StarMask& m, const std::array<double, 2>& p)
{
    return m.mask[size_t(std::lround(p[1])) * kSize + size_t(std::lround(p[0]))] == StarMask::StarRemoved;
}

size_t removedOf(const StarMask& m, const std::vector<std::array<double, 2>>& ps)
{
    size_t n = 0;
    for (const auto& p : ps) n += removed(m, p);
    return n;
}

} // namespace

TEST(StarField, ACrowdedFieldsStarsGoThoughTheirOutlinesTouch)
{
    // 700 stars beyond the galaxy, 4 px apart or more (PSF sigma 1.1 px): a faint star's outline at 2 noise
    // sigmas runs into its neighbours' wings. Outlined downhill, each stops at the saddle to the next.
    Field f = field(700, 4.0, 5);
    test::addSkyAndNoise(f.band, 0.0, 0.002, 6);
    const StarMask m = removeStars(f.band);
    size_t gone = 0;
    for (const auto& s : f.stars) gone += removed(m, s);
    // 694 of 700 here; 662 outlined at 3% of their peaks (or 2 sigmas) and downhill, without the raised outlines;
    // 392 outlined at 3% alone
    EXPECT_GE(double(gone), 0.9 * double(f.stars.size())) << gone << " of " << f.stars.size() << " stars removed";
    // A uniform field is no group: the field's density is the stars' own (700 over the area beyond the disk)
    // and none is kept for its neighbours.
    const double area = kSize * kSize - M_PI * 55.0 * 55.0;
    EXPECT_NEAR(m.field_density, 700.0 / area, 0.25 * 700.0 / area);
    EXPECT_LE(m.grouped_kept, 10u);
    std::printf("field: %zu of %zu removed; density %.3g per px^2, %zu kept for their group\n", gone, f.stars.size(), m.field_density,
                m.grouped_kept);
}

TEST(StarField, TheGalaxysClustersAlongAnOuterArmStayTheFieldStarsGo)
{
    // A crowded field (240 stars: on average more than one within a compact source's 12 px), and 48 point
    // sources of the same colours and PSF scattered over an arm 92-108 px from the centre (an outer arm's blue
    // clusters, at least 4.5 px apart: their outlines touch, as the field stars' do), on a faint band of the
    // arm's own light. About ten times the field's density, so that a 73 px square about one holds more
    // than twice the sources the field would put there.
    Field f = field(240, 4.0, 7);
    std::mt19937 rng(8);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
            const double r = std::hypot(x - kCx, y - kCy), a = std::atan2(y - kCy, x - kCx);
            if (a > 0.2 && a < 1.6)
                for (int c = 0; c < 3; ++c) f.band.at(x, y, c) += float(0.01 * std::exp(-0.5 * std::pow((r - 100.0) / 5.0, 2)));
        }
    while (f.clusters.size() < 48) {
        const double a = 0.3 + 1.2 * u(rng), r = 92.0 + 16.0 * u(rng);
        const double x = kCx + r * std::cos(a), y = kCy + r * std::sin(a);
        bool clear = true;
        for (const auto& c : f.clusters) clear = clear && std::hypot(c[0] - x, c[1] - y) >= 4.5;
        if (!clear) continue;
        const double amp = 0.05 + 0.2 * u(rng);
        test::addStar(f.band, x, y, amp, 1.1, stellar(0.7 + 0.4 * u(rng)));
        f.clusters.push_back({x, y});
    }
    // The field stars must not sit in the arm's groups (they would be taken for its own, rightly)
    std::erase_if(f.stars, [&](const std::array<double, 2>& s) {
        for (const auto& c : f.clusters)
            if (std::hypot(s[0] - c[0], s[1] - c[1]) < 40.0) return true;
        return false;
    });
    test::addSkyAndNoise(f.band, 0.0, 0.002, 9);
    const StarMask m = removeStars(f.band);
    size_t kept = 0, gone = 0;
    for (const auto& c : f.clusters) kept += !removed(m, c);
    for (const auto& s : f.stars) gone += removed(m, s);
    // 36 of 48 here, all 36 for their group (without the density rule 5, those whose outline ran into the arm's
    // light; the arm's ends and its sparser patches hold too few to tell)
    EXPECT_GE(kept, 34u) << kept << " of " << f.clusters.size() << " of the arm's clusters kept";
    EXPECT_GE(double(gone), 0.95 * double(f.stars.size())) << gone << " of " << f.stars.size() << " field stars removed";
    EXPECT_GE(m.grouped_kept, 20u);
    // The field's density is the field stars', hardly raised by the arm's (its cells are clipped)
    const double area = kSize * kSize - M_PI * 55.0 * 55.0;
    EXPECT_TRUE(m.crowded);
    EXPECT_NEAR(m.field_density, 240.0 / area, 0.25 * 240.0 / area);
    std::printf("arm: %zu of %zu kept (%zu for their group); field: %zu of %zu removed; density %.3g per px^2\n", kept, f.clusters.size(),
                m.grouped_kept, gone, f.stars.size(), m.field_density);
}

TEST(StarField, AFaintStarBesideABrightOneGoesWithItAClumpStays)
{
    // A sparse field (20 stars 30 px apart or more), and beyond the disk six pairs: a bright star and, 6 px from
    // it, a faint one of 1/12 its peak (NGC 4298's orange star beside a white one, 3.5 px apart with its wider
    // PSF). The faint one's outline at 2 noise sigmas takes in the bright one's wings beyond the bright one's
    // outline and is no longer round; outlined downhill once the bright one is known to be a star, it stops at the
    // saddle. Before, 3 of the 6 stayed (on NGC 4298, a red smear the fit took for dust at its bound). And a clump of four sources 3.6 px apart in a row (a star-forming complex in a faint outer disk)
    // touches no star: it stays whole, not taken apart into four stars.
    Field f = field(20, 30.0, 11);
    std::vector<std::array<double, 2>> faint;
    for (int k = 0; k < 6; ++k) {
        const double a = 2.0 * M_PI * k / 6.0 + 0.3, x = kCx + 105.0 * std::cos(a), y = kCy + 105.0 * std::sin(a);
        test::addStar(f.band, x, y, 0.5, 1.1, stellar(0.9));
        test::addStar(f.band, x + 6.0 / std::sqrt(2.0), y - 6.0 / std::sqrt(2.0), 0.04, 1.1, stellar(0.7));
        faint.push_back({x + 6.0 / std::sqrt(2.0), y - 6.0 / std::sqrt(2.0)});
    }
    std::vector<std::array<double, 2>> clump;
    for (int k = 0; k < 4; ++k) {
        clump.push_back({kCx - 80.0 + 3.5 * k, kCy + 20.0 + 1.0 * k});
        test::addStar(f.band, clump.back()[0], clump.back()[1], 0.06 - 0.007 * k, 1.1, stellar(0.8));
    }
    test::addSkyAndNoise(f.band, 0.0, 0.002, 12);
    const StarMask m = removeStars(f.band);
    EXPECT_FALSE(m.crowded);
    const size_t gone = removedOf(m, faint), clumpGone = removedOf(m, clump);
    EXPECT_EQ(gone, faint.size()) << gone << " of " << faint.size() << " faint stars beside a bright one removed";
    EXPECT_EQ(clumpGone, 0u) << clumpGone << " of the clump's 4 sources removed";
    std::printf("pairs: %zu of %zu faint stars removed; clump: %zu of 4 removed\n", gone, faint.size(), clumpGone);
}

TEST(StarField, ACrowdedFieldsCloseDoublesGoElongatedKnotsStay)
{
    // A crowded field (400 stars), and 12 close doubles: two stars of the same PSF 2.2 px apart (the second at 0.6
    // of the first's peak) at 12 orientations, six beyond the disk and six on its light, each 8 px or more from the
    // field's stars. Such a pair is not round at any outline level; across its long axis it is as narrow as the
    // PSF: a blend of point sources, removed: 11 of 12 here. Before, 8 (IC 342's doubles stayed, short streaks in
    // its oblique views). And 12 elongated knots on the disk's light (3:1, twice the PSF's width across: a string of
    // the galaxy's clusters along an arm) stay.
    Field f = field(400, 4.0, 13);
    std::vector<std::array<double, 2>> doubles, knots;
    const auto clear = [&](double x, double y) {
        for (const auto& s : f.stars)
            if (std::hypot(s[0] - x, s[1] - y) < 8.0) return false;
        return true;
    };
    for (int k = 0; k < 12; ++k) {
        const double r = k % 2 ? 100.0 : 35.0, t = M_PI * k / 12.0; // t: the pair's orientation
        double a = 2.0 * M_PI * k / 12.0;
        while (!clear(kCx + r * std::cos(a), kCy + r * std::sin(a))) a += 0.01;
        const double x = kCx + r * std::cos(a), y = kCy + r * std::sin(a);
        test::addStar(f.band, x, y, 0.3, 1.1, stellar(0.8));
        test::addStar(f.band, x + 2.2 * std::cos(t), y + 2.2 * std::sin(t), 0.18, 1.1, stellar(0.8));
        doubles.push_back({x, y});
        const double ka = 2.0 * M_PI * k / 12.0 + M_PI / 12.0, kx = kCx + 45.0 * std::cos(ka), ky = kCy + 45.0 * std::sin(ka);
        for (int yy = int(ky) - 12; yy <= int(ky) + 12; ++yy)
            for (int xx = int(kx) - 12; xx <= int(kx) + 12; ++xx) {
                const double u = -(xx - kx) * std::sin(ka) + (yy - ky) * std::cos(ka); // along the arm (tangential)
                const double v = (xx - kx) * std::cos(ka) + (yy - ky) * std::sin(ka);  // across it
                const double g = 0.25 * std::exp(-0.5 * (u * u / (6.6 * 6.6) + v * v / (2.2 * 2.2)));
                for (int c = 0; c < 3; ++c) f.band.at(xx, yy, c) += float(g * stellar(0.8)[size_t(c)]);
            }
        knots.push_back({kx, ky});
    }
    test::addSkyAndNoise(f.band, 0.0, 0.002, 14);
    const StarMask m = removeStars(f.band);
    EXPECT_TRUE(m.crowded);
    const size_t gone = removedOf(m, doubles), knotsGone = removedOf(m, knots);
    EXPECT_GE(gone, 10u) << gone << " of " << doubles.size() << " close doubles removed";
    EXPECT_EQ(knotsGone, 0u) << knotsGone << " of " << knots.size() << " elongated knots removed";
    std::printf("doubles: %zu of %zu removed; elongated knots: %zu of %zu removed\n", gone, doubles.size(), knotsGone, knots.size());
}
