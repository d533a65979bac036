// Sky, star removal, bad input and de-projection (paper §5 pre-processing; preprocess.h).
#include "galaxy/core/error.h"
#include "galaxy/preprocess/preprocess.h"
#include "recon/test_images.h"

#include <gtest/gtest.h>

using namespace galaxy;
using galaxy::test::Profile;
using galaxy::test::paDifference;

namespace {

bool mentions(const Error& e, const std::string& s) { return std::string(e.what()).find(s) != std::string::npos; }

// A smooth galaxy with noise on a flat sky (the star-free truth comes from the same call without stars)
Band noisyGalaxy(double sky = 0.0, unsigned seed = 7, const std::string& path = "synthetic-galaxy")
{
    Band b = test::ellipseImage(256, 256, 128.4, 127.6, 35.0, 0.6, Profile::Gaussian, 22.0, 1.0, path);
    test::addSkyAndNoise(b, sky, 0.002, seed);
    return b;
}

struct InjectedStar {
    double x, y, amplitude;
};

// Stars on the sky, on the disk's outskirts and on its bright inner part
const std::vector<InjectedStar> kStars = {
    {30, 30, 0.5},   {220, 40, 0.3},  {60, 200, 0.8},  {200, 210, 0.2},  {150, 100, 0.6}, {100, 150, 0.9},
    {160, 160, 0.4}, {90, 95, 0.5},   {175, 120, 0.7}, {110, 175, 0.25}, {140, 60, 0.35}, {70, 130, 0.45},
    {128, 200, 0.5}, {190, 80, 0.15}, {45, 100, 0.6},  {105, 120, 0.8},
};

} // namespace

TEST(Sky, SigmaClippedMedianOfTheBorderIgnoresTheGalaxy)
{
    // A bright galaxy cut by the top edge puts many pixels far above the sky into the border frame
    Band b = test::ellipseImage(200, 200, 100, 25, 0.0, 0.8, Profile::Gaussian, 15.0, 20.0);
    test::addSkyAndNoise(b, 5.0, 0.1, 3);
    const SkyEstimate s = estimateSky(b);
    double mean = 0.0;
    size_t n = 0;
    for (int y = 0; y < 200; ++y)
        for (int x = 0; x < 200; ++x)
            if (x < s.border || y < s.border || x >= 200 - s.border || y >= 200 - s.border) mean += b.at(x, y), ++n;
    mean /= double(n);
    EXPECT_GT(mean - 5.0, 0.3) << mean; // the border's plain mean is biased by the galaxy...
    // ...its clipped median only by the galaxy's wings below the clip level (< 0.1 sigma)
    EXPECT_NEAR(s.level[0], 5.0, 0.01);
    EXPECT_NEAR(s.sigma[0], 0.1, 0.01);
}

TEST(Sky, NegativeSkyIsSubtractedNotFatal)
{
    const Band truth = noisyGalaxy(0.0);
    const Band b = noisyGalaxy(-3.0);
    const Preprocessed p = preprocess(b);
    EXPECT_NEAR(p.sky.level[0], -3.0, 1e-3);
    const Moments m0 = measureMoments(truth);
    EXPECT_NEAR(p.raw_moments.cx, m0.cx, 0.02);
    EXPECT_NEAR(p.raw_moments.axis_ratio, 0.6, 2e-3);
    EXPECT_NEAR(p.moments.axis_ratio, 0.6, 5e-3); // the isophote ellipses' geometry
}

TEST(Stars, RemovalRecoversTheStarFreeMoments)
{
    const Band clean = noisyGalaxy();
    Band starry = clean;
    for (const InjectedStar& s : kStars) test::addStar(starry, s.x, s.y, s.amplitude, 1.5);
    const Moments truth = measureMoments(clean);
    const Moments biased = measureMoments(starry);
    StarMask mask = removeStars(starry);
    const Moments m = measureMoments(starry);
    EXPECT_GE(mask.stars.size(), kStars.size());
    // The stars do move the moments...
    EXPECT_GT(std::abs(biased.axis_ratio - truth.axis_ratio) + std::abs(biased.cx - truth.cx), 5e-3);
    // ...and after removal they are back to the star-free values
    EXPECT_NEAR(m.cx, truth.cx, 0.02);
    EXPECT_NEAR(m.cy, truth.cy, 0.02);
    EXPECT_LT(paDifference(m.pa_deg, truth.pa_deg), 0.1);
    EXPECT_NEAR(m.axis_ratio, truth.axis_ratio, 1e-3);
}

TEST(Stars, StarPixelsAreReplacedNearTheSmoothLight)
{
    const Band clean = noisyGalaxy();
    Band starry = clean;
    for (const InjectedStar& s : kStars) test::addStar(starry, s.x, s.y, s.amplitude, 1.5);
    const StarMask mask = removeStars(starry);
    for (const InjectedStar& s : kStars) {
        const int x = int(std::lround(s.x)), y = int(std::lround(s.y));
        EXPECT_EQ(mask.mask[size_t(y) * starry.width + x], StarMask::StarRemoved) << s.x << "," << s.y;
        // The star's peak was amplitude above the galaxy; what is left is the galaxy (+ noise, 0.002)
        const double smooth = test::profileValue(Profile::Gaussian, test::ellipticalRadius(x, y, 128.4, 127.6, 35.0, 0.6), 22.0, 1.0);
        EXPECT_NEAR(starry.at(x, y), smooth, 0.01 + 0.02 * smooth) << s.x << "," << s.y;
    }
}

TEST(Stars, SmoothGalaxyAndItsNucleusAreLeftAlone)
{
    Band b = test::ellipseImage(200, 200, 100.2, 99.7, 10.0, 0.7, Profile::Exponential, 9.0); // cusped centre
    test::addSkyAndNoise(b, 0.0, 0.001, 11);
    const Band before = b;
    const StarMask mask = removeStars(b);
    EXPECT_EQ(mask.stars.size(), 0u);
    EXPECT_EQ(b.data, before.data);
}

TEST(Stars, NaNBlanksAreFilledNotFatal)
{
    Band b = noisyGalaxy();
    const Band truth = b;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int y = 120; y < 124; ++y)
        for (int x = 140; x < 143; ++x) b.at(x, y) = nan; // a small hole in the disk
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 12; ++x) b.at(x, y) = nan; // an unobserved strip along the edge
    const Preprocessed p = preprocess(b);
    for (float v : p.cleaned.data) ASSERT_FALSE(std::isnan(v));
    EXPECT_NEAR(p.cleaned.at(141, 121), truth.at(141, 121), 0.01);
    EXPECT_EQ(p.cleaned.at(3, 100), 0.0f);
    EXPECT_EQ(p.stars.blanks_inpainted, 12u);
    EXPECT_EQ(p.stars.blanks_zeroed, 12u * 256u);
    EXPECT_NEAR(p.moments.axis_ratio, 0.6, 2e-3);
}

TEST(Stars, SaturatedCoreIsNotFatal)
{
    Band b = noisyGalaxy();
    for (float& v : b.data) v = std::min(v, 0.6f); // a clipped (saturated) core
    const Preprocessed p = preprocess(b);
    EXPECT_NEAR(p.moments.cx, 128.4, 0.05);
    EXPECT_LT(paDifference(p.moments.pa_deg, 35.0), 0.5);
}

TEST(BadInput, AllZeroImageIsRefusedNamingTheFile)
{
    Band b(64, 64, 1);
    b.path = "zeros.fits";
    try {
        preprocess(b);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_TRUE(mentions(e, "zeros.fits")) << e.what();
        EXPECT_TRUE(mentions(e, "constant")) << e.what();
    }
}

TEST(BadInput, PureNoiseHasNoGalaxy)
{
    Band b(200, 200, 1);
    b.path = "noise.png";
    test::addSkyAndNoise(b, 0.1, 0.01, 5);
    try {
        preprocess(b);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_TRUE(mentions(e, "noise.png")) << e.what();
        EXPECT_TRUE(mentions(e, "no galaxy")) << e.what();
    }
}

TEST(BadInput, AllBlankImageIsRefused)
{
    Band b(16, 16, 1);
    b.path = "blank.fits";
    std::fill(b.data.begin(), b.data.end(), std::numeric_limits<float>::quiet_NaN());
    try {
        preprocess(b);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_TRUE(mentions(e, "blank.fits")) << e.what();
    }
}

TEST(BadInput, EdgeOnGalaxyIsRefusedByPreprocess)
{
    Band b = test::ellipseImage(200, 200, 100, 100, 120.0, 0.12, Profile::Gaussian, 20.0, 1.0, "ngc891.png");
    try {
        preprocess(b);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_TRUE(mentions(e, "ngc891.png")) << e.what();
        EXPECT_TRUE(mentions(e, "75 deg")) << e.what();
    }
}

TEST(Deproject, InclinedDiskBecomesTheFaceOnDisk)
{
    // A thin exponential disk, scale 12 px, at i = 55 deg and PA 30: q = cos i
    const double i = 55.0, pa = 30.0, s = 12.0;
    const Band b = test::ellipseImage(240, 240, 119.3, 121.6, pa, std::cos(i * M_PI / 180.0), Profile::Exponential, s);
    DeprojectOptions o;
    o.q0 = 0.0;
    const Moments m = measureMoments(b);
    const Deprojection d = deproject(b, m, o);
    EXPECT_NEAR(d.geometry.inclination_deg, i, 0.3);
    const int N = d.face_on.width / 2;
    ASSERT_EQ(d.face_on.width, d.face_on.height);
    // Face-on truth: exp(-r / s) about the middle pixel
    double worst = 0.0;
    for (int y = 0; y < d.face_on.height; ++y)
        for (int x = 0; x < d.face_on.width; ++x) {
            const double r = std::hypot(x - N, y - N);
            const double truth = std::exp(-r / s);
            if (truth < 0.02 || r < 3.0) continue; // the cusp is not band-limited
            worst = std::max(worst, std::abs(d.face_on.at(x, y) - truth) / truth);
        }
    EXPECT_LT(worst, 0.03);
    const Moments f = measureMoments(d.face_on);
    EXPECT_NEAR(f.axis_ratio, 1.0, 0.01);
    EXPECT_NEAR(f.cx, N, 0.05);
    EXPECT_NEAR(f.cy, N, 0.05);
}

TEST(Deproject, MajorAxisLandsOnXAndMinorAxisIsStretched)
{
    // Two marks on a faint disk: one on the major axis (PA 120, 30 px out), one on the minor axis
    // (20 px out in the image, so 20 / cos i face-on), on the side the PA + 90 direction points to
    const double pa = 120.0, i = 60.0, cx = 100, cy = 100;
    Band b = test::ellipseImage(200, 200, cx, cy, pa, 0.5, Profile::Gaussian, 30.0, 1.0);
    const double p = pa * M_PI / 180.0;
    test::addStar(b, cx + 30 * std::cos(p), cy - 30 * std::sin(p), 1.0, 2.0);
    test::addStar(b, cx + 20 * std::cos(p + M_PI / 2), cy - 20 * std::sin(p + M_PI / 2), 1.0, 2.0);
    Moments m = measureMoments(b);
    DeprojectOptions o;
    o.inclination_deg = i;
    o.pa_deg = pa;
    o.centre = std::array<double, 2>{cx, cy};
    o.crop_radius_px = 60.0;
    const Deprojection d = deproject(b, m, o);
    const int N = 60;
    ASSERT_EQ(d.face_on.width, 2 * N + 1);
    auto brightest = [&](int x0, int x1, int y0, int y1) {
        std::array<int, 2> best{x0, y0};
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x)
                if (d.face_on.at(x, y) > d.face_on.at(best[0], best[1])) best = {x, y};
        return best;
    };
    const auto major = brightest(N + 15, N + 45, N - 8, N + 8);
    EXPECT_EQ(major[0], N + 30);
    EXPECT_EQ(major[1], N);
    const auto minor = brightest(N - 8, N + 8, N - 55, N - 20); // up: face-on v = 40
    EXPECT_EQ(minor[0], N);
    EXPECT_EQ(minor[1], N - 40);
}

TEST(Deproject, BandsShareTheReferenceGeometry)
{
    Band v = noisyGalaxy(0.0, 1, "v.fits"), ir = noisyGalaxy(0.5, 2, "ir.fits");
    for (float& x : ir.data) x *= 2.0f;
    const std::vector<Preprocessed> out = preprocessBands({v, ir}, 0);
    ASSERT_EQ(out.size(), 2u);
    EXPECT_EQ(out[1].deprojection.geometry.pa_deg, out[0].deprojection.geometry.pa_deg);
    EXPECT_EQ(out[1].deprojection.face_on.width, out[0].deprojection.face_on.width);
    Band small(10, 10, 1);
    small.path = "small.fits";
    EXPECT_THROW(preprocessBands({v, small}, 0), InputError);
}

TEST(Deproject, ACompanionInFrontOfTheDiskLeavesNoHole)
{
    // A companion on the disk's major axis at 2.5 scale lengths: masked (label 2, no weight), and in the face-on map
    // its place takes the disk's own light at that radius. Compared with the point-symmetric place on the other side
    // of the centre (the disk alone): within 20%, where without the fill the companion's place is a hole (0).
    test::SpiralSpec spec;
    spec.inclination_deg = 40.0, spec.pa_deg = 30.0, spec.arms = 0.0;
    Band b = test::spiralImage(spec);
    const double d = 2.5 * spec.h, a = spec.pa_deg * M_PI / 180.0;
    test::addCompanion(b, spec.cx + d * std::cos(a), spec.cy - d * std::sin(a), 0.8, 8.0);
    test::addSkyAndNoise(b, 0.02, 0.001, 9);
    const Preprocessed p = preprocess(b);
    const size_t at = size_t(std::lround(spec.cy - d * std::sin(a))) * b.width + size_t(std::lround(spec.cx + d * std::cos(a)));
    ASSERT_EQ(p.segment.label[at], 2) << "the companion is not masked: label " << int(p.segment.label[at]) << ", " << p.segment.companions << " masked, " << p.stars.stars.size() << " stars";
    const Band& f = p.deprojection.face_on;
    const int N = f.width / 2, k = int(std::lround(d));
    const double plus = f.at(N + k, N), minus = f.at(N - k, N);
    EXPECT_GT(std::min(plus, minus), 0.8 * std::max(plus, minus)) << "face-on at +" << k << ": " << plus << ", at -" << k << ": " << minus;
    EXPECT_GT(std::min(plus, minus), 0.0);
}

TEST(Deproject, TheGeometryAloneIsTheSameGeometryWithoutTheFaceOnPixels)
{
    // `galaxyvdb geometry` skips the resampling (DeprojectOptions::resample = false): the same geometry, crop and
    // edge background as the whole chain, and no face-on pixels, knots or smoothing.
    test::SpiralSpec spec;
    spec.inclination_deg = 50.0, spec.pa_deg = 120.0;
    Band b = test::spiralImage(spec);
    test::addSkyAndNoise(b, 0.02, 0.001, 4);
    PreprocessOptions alone;
    alone.deproject.resample = false;
    const Preprocessed full = preprocess(b), geo = preprocess(b, alone);
    ASSERT_GT(full.deprojection.face_on.width, 0);
    EXPECT_EQ(geo.deprojection.face_on.width, 0);
    EXPECT_EQ(geo.knots_face_on.width, 0);
    const Geometry &g = geo.deprojection.geometry, &f = full.deprojection.geometry;
    EXPECT_EQ(g.inclination_deg, f.inclination_deg);
    EXPECT_EQ(g.pa_deg, f.pa_deg);
    EXPECT_EQ(g.cx, f.cx);
    EXPECT_EQ(g.cy, f.cy);
    EXPECT_EQ(geo.deprojection.radius_px, full.deprojection.radius_px);
    EXPECT_EQ(geo.deprojection.crop_x0, full.deprojection.crop_x0);
    EXPECT_EQ(geo.deprojection.crop_y1, full.deprojection.crop_y1);
    EXPECT_EQ(geo.deprojection.edge_background, full.deprojection.edge_background);
    // And against the truth the synthetic spiral was made with
    EXPECT_NEAR(g.inclination_deg, spec.inclination_deg, 3.0);
    EXPECT_LT(paDifference(g.pa_deg, spec.pa_deg), 4.0);
}
