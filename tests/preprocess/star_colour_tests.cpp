// Stars against HII knots, stars on a bright disk and a saturated star's halo (removeStars' PSF and colour
// rules). The truth is the picture built without the foreground stars: pink knots (an HII region's Halpha
// and Hbeta without green) must stay, stellar-coloured point sources must go, even where the disk under them
// is brighter than they are, and a saturated star's halo must go with it.
#include "galaxy/preprocess/preprocess.h"
#include "recon/test_images.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

using namespace galaxy;

namespace {

constexpr int kSize = 320;
constexpr double kCx = 160.3, kCy = 159.6, kScale = 30.0, kQ = 0.8, kDiskPeak = 0.5;

double disk(double x, double y)
{
    const double dx = x - kCx, dy = y - kCy;
    return kDiskPeak * std::exp(-std::hypot(dx, dy / kQ) / kScale);
}

struct Scene {
    Band truth, observed;                               // without and with the foreground stars
    std::vector<std::array<double, 2>> knots, disk_stars;
    double sat_x = 160.0, sat_y = 282.0; // below the disk, between the field stars' columns
};

// A white disk with eight pink knots at 35-60 px, 1.5 x the disk under them (above the contrast limit).
Band diskWithKnots(const char* path, std::vector<std::array<double, 2>>& knots)
{
    Band b(kSize, kSize, 3);
    b.path = path;
    b.colorspace = "linear";
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x)
            for (int c = 0; c < 3; ++c) b.at(x, y, c) = float(disk(x, y) * std::array{1.0, 0.95, 0.9}[size_t(c)]);
    for (int k = 0; k < 8; ++k) {
        const double a = k * 0.785 + 0.2, r = 35.0 + 3.5 * k, x = kCx + r * std::cos(a), y = kCy + kQ * r * std::sin(a);
        test::addStar(b, x, y, 1.5 * disk(x, y), 1.3, {1.0, 0.3, 0.75});
        knots.push_back({x, y});
    }
    return b;
}

// The disk with its knots (part of the truth); 30 field stars along the stellar locus; six stellar point
// sources on the disk at 0.6 of the disk's brightness; one saturated star with a wide halo.
Scene scene()
{
    Scene s;
    Band b = diskWithKnots("knots.png", s.knots);
    std::mt19937 rng(3);
    std::normal_distribution<float> noise(0.0f, 0.002f);
    s.truth = b;
    for (float& v : s.truth.data) v += noise(rng);
    Band o = b;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < 30; ++k) { // field stars in the corners: blackbody-like, G between R and B
        const double x = k % 2 ? 15 + 50 * u(rng) : kSize - 65 + 50 * u(rng), y = k % 3 ? 15 + 290 * u(rng) : kSize - 65 + 50 * u(rng);
        const double t = u(rng), red = 1.0, blue = 0.6 + 0.6 * t;
        test::addStar(o, x, y, 0.2 + 0.5 * u(rng), 1.3, {red, std::sqrt(red * blue), blue});
    }
    for (int k = 0; k < 6; ++k) { // foreground stars on the disk at 70 px, beyond the knots: 0.6 x the disk's light
        const double a = k * 1.047 + 0.6, x = kCx + 70.0 * std::cos(a), y = kCy + kQ * 70.0 * std::sin(a);
        test::addStar(o, x, y, 0.6 * disk(x, y), 1.3, {1.0, 0.9, 0.8});
        s.disk_stars.push_back({x, y});
    }
    test::addStar(o, s.sat_x, s.sat_y, 30.0, 1.3, {1.0, 0.95, 0.85}); // saturated core...
    test::addStar(o, s.sat_x, s.sat_y, 0.15, 9.0, {1.0, 0.9, 0.7});   // ...and its halo
    for (int k = 0; k < 4; ++k) // ...and four diffraction spikes at 30 deg (display convention: +x toward up)
        for (double t = 6.0; t <= 34.0; t += 0.5) {
            const double a = (30.0 + 90.0 * k) * M_PI / 180.0;
            test::addStar(o, s.sat_x + t * std::cos(a), s.sat_y - t * std::sin(a), 0.03 * std::exp(-t / 25.0), 0.7, {1.0, 0.95, 0.85});
        }
    std::mt19937 rng2(3);
    for (float& v : o.data) v = std::min(1.0f, v + noise(rng2)); // the same noise as the truth's; clipped
    s.observed = o;
    return s;
}

double meanAbsDiff(const Band& a, const Band& b, double x0, double y0, double r0, double r1)
{
    double sum = 0;
    int n = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            if (const double d = std::hypot(x - x0, y - y0); d >= r0 && d <= r1) {
                for (int c = 0; c < 3; ++c) sum += std::abs(a.at(x, y, c) - b.at(x, y, c));
                n += 3;
            }
    return sum / n;
}

} // namespace

TEST(StarColour, KnotsStayStarsOnTheDiskAndAHaloGo)
{
    const Scene s = scene();
    Band cleaned = s.observed;
    const StarMask m = removeStars(cleaned);
    // The field stars calibrated the PSF (sigma 1.3 px; the rms of a Gaussian truncated at 3% of its peak
    // is a little less) and the locus (ln G - (ln R + ln B)/2 = 0 for these stars).
    EXPECT_GE(m.calibration_stars, 20u);
    EXPECT_GT(m.psf_rms_px, 0.8);
    EXPECT_LT(m.psf_rms_px, 1.4);
    EXPECT_NEAR(m.locus, 0.0, 0.03);
    for (const auto& k : s.knots) {
        const size_t i = size_t(std::lround(k[1])) * kSize + size_t(std::lround(k[0]));
        EXPECT_EQ(m.mask[i], StarMask::Kept) << "a pink knot at " << k[0] << "," << k[1] << " was taken for a star";
        EXPECT_NEAR(cleaned.at(int(std::lround(k[0])), int(std::lround(k[1])), 0), s.truth.at(int(std::lround(k[0])), int(std::lround(k[1])), 0), 0.002);
    }
    EXPECT_GE(m.knots_kept, s.knots.size());
    for (const auto& st : s.disk_stars) {
        const int x = int(std::lround(st[0])), y = int(std::lround(st[1]));
        EXPECT_EQ(m.mask[size_t(y) * kSize + x], StarMask::StarRemoved) << "a star on the disk at " << st[0] << "," << st[1] << " stayed";
        // what is left is the disk: the star added 0.6 of the disk's light, under a tenth of the disk's is left
        EXPECT_NEAR(cleaned.at(x, y, 0), s.truth.at(x, y, 0), 0.1 * disk(x, y)) << st[0] << "," << st[1];
    }
    size_t low = 0;
    for (const StarMask::Star& st : m.stars) low += st.low_contrast;
    EXPECT_GE(low, s.disk_stars.size());
    // The saturated star: flagged, and its halo (0.15 x exp(-r^2 / 2 9^2): 0.05 at 14 px, 0.004 at 24) taken
    // beyond its core's mask, not only the core.
    bool found = false;
    for (const StarMask::Star& st : m.stars)
        if (std::hypot(st.x - s.sat_x, st.y - s.sat_y) < 5.0) { // anywhere on its clipped plateau
            found = true;
            EXPECT_TRUE(st.saturated);
        }
    EXPECT_TRUE(found);
    const double before = meanAbsDiff(s.observed, s.truth, s.sat_x, s.sat_y, 14.0, 28.0);
    const double after = meanAbsDiff(cleaned, s.truth, s.sat_x, s.sat_y, 14.0, 28.0);
    EXPECT_GT(before, 0.01);
    // Most of it goes, though the disk brightens toward one side of the star: the halo is fitted with the disk's
    // gradient and curvature under it (15% left, 0.0020 of 0.0128). Each sector's own outer rings as its
    // background left 27% (0.0035).
    EXPECT_LT(after, 0.2 * before) << "the halo beyond the core: " << before << " before, " << after << " after";
    // The spikes: their angle found, and along them (20-32 px out, beyond the halo's mask) little is left.
    EXPECT_NEAR(m.spike_angle_deg, 30.0, 2.0);
    EXPECT_GT(m.spike_pixels, 100u);
    double spikeBefore = 0, spikeAfter = 0;
    for (int k = 0; k < 4; ++k)
        for (double t = 20.0; t <= 32.0; t += 1.0) {
            const double a = (30.0 + 90.0 * k) * M_PI / 180.0;
            const int x = int(std::lround(s.sat_x + t * std::cos(a))), y = int(std::lround(s.sat_y - t * std::sin(a)));
            spikeBefore += s.observed.at(x, y, 1) - s.truth.at(x, y, 1);
            spikeAfter += std::abs(cleaned.at(x, y, 1) - s.truth.at(x, y, 1));
        }
    EXPECT_LT(spikeAfter, 0.3 * spikeBefore) << "along the spikes: " << spikeBefore << " before, " << spikeAfter << " after";
}

// A saturated star with no halo at all, near the picture's top edge above the disk and its outer ring (NGC 1433's,
// 24 px from its edge): its halo's fit sees the ring's light on one side and the picture end on the other.
// Taken as the ring medians' excess over a smooth background, that one-sided light came out as a halo of 2-4
// thousandths to 27 px and a disc of the outer disk went with it (its symmetry cue said face-on). The halo is what
// all but one of eight sectors share, and here it is none: the disk beside the star is left as it was.
TEST(StarColour, AHaloIsNotTakenFromTheDiskBesideAStarAtThePicturesEdge)
{
    Scene s = scene();
    constexpr double kX = 150.0, kY = 10.0;
    // The disk's outer ring (NGC 1433 has one there), 128 px above the centre: an arc 22 px below the star.
    const auto ring = [](double x, double y) { return 0.05 * std::exp(-0.5 * std::pow((std::hypot(x - kCx, (y - kCy) / kQ) - 160.0) / 5.0, 2)); };
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x)
            for (int c = 0; c < 3; ++c) {
                s.truth.at(x, y, c) += float(ring(x, y));
                s.observed.at(x, y, c) += float(ring(x, y));
            }
    test::addStar(s.observed, kX, kY, 30.0, 1.3, {1.0, 0.95, 0.85}); // a saturated core, nothing beyond
    for (float& v : s.observed.data) v = std::min(1.0f, v);
    Band cleaned = s.observed;
    const StarMask m = removeStars(cleaned);
    bool found = false;
    for (const StarMask::Star& st : m.stars) found |= st.saturated && std::hypot(st.x - kX, st.y - kY) < 3.0;
    ASSERT_TRUE(found);
    double diff = 0.0, light = 0.0;
    int n = 0;
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x)
            if (const double d = std::hypot(x - kX, y - kY); d >= 10.0 && d <= 36.0 && m.mask[size_t(y) * kSize + x] == StarMask::Kept) {
                diff += cleaned.at(x, y, 1) - s.truth.at(x, y, 1);
                light += disk(x, y) + ring(x, y);
                ++n;
            }
    ASSERT_GT(n, 1000);
    // The disk and its ring there: a mean of 0.0126. Nothing goes; the median of the eight sectors (any ring
    // median) takes 98% of it (-0.0123).
    EXPECT_GT(diff / n, -0.05 * light / n) << "mean change " << diff / n << " of the disk's " << light / n;
}

TEST(StarColour, OneChannelPicturesKeepTheContrastRule)
{
    // Without colour there is no locus: a source below the contrast limit stays, whatever its shape.
    Band b(kSize, kSize, 1);
    b.path = "grey.fits";
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) b.at(x, y) = float(disk(x, y));
    test::addSkyAndNoise(b, 0.0, 0.002, 4);
    const double x = kCx + 45.0, y = kCy;
    test::addStar(b, x, y, 0.5 * disk(x, y), 1.3);
    const StarMask m = removeStars(b);
    EXPECT_EQ(m.locus_tolerance, 0.0);
    EXPECT_EQ(m.mask[size_t(y) * kSize + size_t(x)], StarMask::Kept);
}

TEST(StarColour, AStarOnTheDisksTextureIsOutlinedByItsTop)
{
    // The disk with texture: 400 wide white clumps (sigma 3 px, 0.3 x the disk) that a star's 3% wing merges
    // with. A bright stellar point source on it at 3 x the disk must go; the clumps (wider than the PSF) stay.
    Scene s = scene();
    Band b = s.observed, truth = s.truth;
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < 400; ++k) {
        const double x = kCx + 60.0 * u(rng), y = kCy + 48.0 * u(rng), a = 0.3 * disk(x, y);
        test::addStar(b, x, y, a, 3.0, {1.0, 0.95, 0.9});
        test::addStar(truth, x, y, a, 3.0, {1.0, 0.95, 0.9});
    }
    const double sx = kCx + 22.0, sy = kCy - 9.0;
    test::addStar(b, sx, sy, 3.0 * disk(sx, sy), 1.3, {1.0, 0.9, 0.8});
    const StarMask m = removeStars(b);
    const int x = int(std::lround(sx)), y = int(std::lround(sy));
    EXPECT_EQ(m.mask[size_t(y) * kSize + x], StarMask::StarRemoved);
    // What fills it is the textured disk around it (harmonic inpainting has no texture): within a quarter of
    // the truth's mean over the star's own 5 px, where the star had added 3 x the disk.
    double mean = 0, filled = 0;
    int count = 0;
    for (int yy = y - 5; yy <= y + 5; ++yy)
        for (int xx = x - 5; xx <= x + 5; ++xx)
            if (std::hypot(xx - sx, yy - sy) <= 5.0) mean += truth.at(xx, yy, 0), filled += b.at(xx, yy, 0), ++count;
    EXPECT_NEAR(filled / count, mean / count, 0.25 * mean / count);
    // The clumps: at most a few of their pixels taken (a clump's top is three PSFs wide).
    size_t taken = 0, onDisk = 0;
    for (int yy = int(kCy) - 40; yy <= int(kCy) + 40; ++yy)
        for (int xx = int(kCx) - 50; xx <= int(kCx) + 50; ++xx) {
            if (std::hypot(xx - sx, yy - sy) < 8.0) continue;
            ++onDisk;
            taken += m.mask[size_t(yy) * kSize + xx] == StarMask::StarRemoved;
        }
    EXPECT_LT(double(taken), 0.02 * double(onDisk)) << taken << " of " << onDisk << " disk pixels taken for stars";
}

TEST(StarColour, ReddenedFieldStarsAreStarsPinkKnotsAreNot)
{
    // Behind the Milky Way's dust a crowded field's stars are redder and their green falls below the mean of red
    // and blue: here ln G - (ln R + ln B)/2 = -0.3 (ln R - ln B) (IC 342's field: -0.31). 200 stars of tint 0-0.4
    // and 40 reddened ones of tint 1.0-1.6, scattered over the sky around the white disk with its eight pink
    // knots (a crowded field: on average another star within 12 px). Against a flat locus (the stars' median)
    // the reddened ones were off it, and kept as knots.
    std::vector<std::array<double, 2>> knots, red, placed;
    Band b = diskWithKnots("reddened.png", knots);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < 240; ++k) {
        double x = 0, y = 0;
        bool clear = false;
        while (!clear) { // off the disk, 10 px from the others
            x = 12.0 + 296.0 * u(rng), y = 12.0 + 296.0 * u(rng);
            clear = std::hypot(x - kCx, (y - kCy) / kQ) >= 130.0;
            for (const auto& p : placed) clear = clear && std::hypot(x - p[0], y - p[1]) >= 10.0;
        }
        placed.push_back({x, y});
        const bool reddened = k >= 200;
        const double tint = reddened ? 1.0 + 0.6 * u(rng) : 0.4 * u(rng), blue = std::exp(-tint);
        test::addStar(b, x, y, 0.2 + 0.5 * u(rng), 1.3, {1.0, std::sqrt(blue) * std::exp(-0.3 * tint), blue});
        if (reddened) red.push_back({x, y});
    }
    test::addSkyAndNoise(b, 0.0, 0.002, 12);
    const StarMask m = removeStars(b);
    EXPECT_TRUE(m.crowded);
    EXPECT_NEAR(m.locus_slope, -0.3, 0.08);
    size_t gone = 0, kept = 0;
    for (const auto& s : red) gone += m.mask[size_t(std::lround(s[1])) * kSize + size_t(std::lround(s[0]))] == StarMask::StarRemoved;
    for (const auto& k : knots) kept += m.mask[size_t(std::lround(k[1])) * kSize + size_t(std::lround(k[0]))] == StarMask::Kept;
    // Here: the slope -0.295, all 40 reddened stars removed and the 8 knots kept; with a flat locus 1 of the 40 was
    std::printf("locus %.3f + %.3f (tint - %.3f), tolerance %.3f; %zu kept for their colour, %zu stars removed\n", m.locus, m.locus_slope,
                m.locus_tint, m.locus_tolerance, m.knots_kept, m.stars.size());
    EXPECT_EQ(gone, red.size()) << gone << " of " << red.size() << " reddened stars removed";
    EXPECT_EQ(kept, knots.size()) << kept << " of " << knots.size() << " pink knots kept";
}
