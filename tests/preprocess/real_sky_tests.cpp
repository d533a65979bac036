// A synthetic "real sky": the test spiral observed as an astrophotograph is (foreground stars with a PSF, some
// saturated, a companion joined by a bright bridge, a sky gradient, noise, 8-bit sRGB with a saturated core), against
// the same spiral observed cleanly. The truth is the spiral's own geometry (test_images.h); pre-processing must find
// it from the hostile picture nearly as well as from the clean one, mask the companion and remove the stars.
#include "galaxy/preprocess/preprocess.h"
#include "recon/test_images.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace galaxy;
using galaxy::test::paDifference;

namespace {

// Linear -> 8-bit sRGB code -> linear, with the photographer's stretch `gain` (the core saturates at code 255).
float eightBitSrgb(float v, double gain)
{
    const double x = std::clamp(double(v) * gain, 0.0, 1.0);
    const double e = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
    const double code = std::round(e * 255.0) / 255.0;
    return float(code <= 0.04045 ? code / 12.92 : std::pow((code + 0.055) / 1.055, 2.4));
}

struct Observation {
    test::SpiralSpec spec;
    double comp_x = 0, comp_y = 0;
    Band clean, hostile;
};

Observation observe(double incl, double pa)
{
    Observation o;
    o.spec.inclination_deg = incl;
    o.spec.pa_deg = pa;
    o.spec.arms = 0.25;
    o.clean = test::spiralImage(o.spec, "clean.png");
    test::addSkyAndNoise(o.clean, 0.0, 0.002, 11);
    Band b = test::spiralImage(o.spec, "hostile.png");
    // A companion beyond the disk's end, joined by a bridge brighter than 30% of its peak.
    const double a = (pa + 25.0) * M_PI / 180.0, d = 6.0 * o.spec.h;
    o.comp_x = o.spec.cx + d * std::cos(a), o.comp_y = o.spec.cy - d * std::sin(a);
    test::addCompanion(b, o.comp_x, o.comp_y, 0.5, 5.0);
    for (int k = 1; k < 40; ++k) { // the bridge: a chain of soft blobs from the disk's edge to the companion
        const double t = 0.55 + 0.45 * k / 40.0;
        test::addStar(b, o.spec.cx + t * d * std::cos(a), o.spec.cy - t * d * std::sin(a), 0.05, 3.0);
    }
    // Foreground stars: 60 faint to bright with a Moffat-like core + halo PSF, five of them saturating.
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> ux(5.0, b.width - 5.0), uy(5.0, b.height - 5.0), ua(0.0, 1.0);
    for (int k = 0; k < 60; ++k) {
        const double x = ux(rng), y = uy(rng), amp = k < 5 ? 8.0 : 0.05 + 0.6 * ua(rng);
        test::addStar(b, x, y, amp, 1.3);
        test::addStar(b, x, y, 0.05 * amp, 4.0); // the halo
    }
    // A sky gradient across the picture, and noise.
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x) b.at(x, y) += float(0.01 + 5e-5 * x + 2.5e-5 * y);
    test::addSkyAndNoise(b, 0.0, 0.002, 12);
    // 8-bit sRGB, stretched so that the core saturates (its peak is about 2 before the stretch).
    for (float& v : b.data) v = eightBitSrgb(v, 0.8);
    o.hostile = b;
    return o;
}

} // namespace

TEST(RealSky, GeometryFromAHostilePhotographMatchesTheCleanOne)
{
    for (double incl : {35.0, 60.0}) {
        const Observation o = observe(incl, 40.0);
        const Preprocessed clean = preprocess(o.clean), hostile = preprocess(o.hostile);
        const Geometry& gc = clean.deprojection.geometry;
        const Geometry& gh = hostile.deprojection.geometry;
        SCOPED_TRACE("i " + std::to_string(incl) + ": clean " + std::to_string(gc.inclination_deg) + "/" + std::to_string(gc.pa_deg) +
                     ", hostile " + std::to_string(gh.inclination_deg) + "/" + std::to_string(gh.pa_deg));
        EXPECT_NEAR(gc.inclination_deg, incl, 2.0);
        EXPECT_NEAR(gh.inclination_deg, incl, 3.0);
        // The PA as the clean observation gives it (the hostile one's stars, companion, gradient and stretch move it by
        // less than 1.5 deg), and near the truth: the arms' residual m = 2 holds the clean one 3.4 deg off at 35 deg.
        EXPECT_LT(paDifference(gh.pa_deg, gc.pa_deg), 1.5);
        EXPECT_LT(paDifference(gc.pa_deg, 40.0), 4.0);
        EXPECT_LT(paDifference(gh.pa_deg, 40.0), 4.0);
        EXPECT_NEAR(gh.cx, o.spec.cx, 2.0);
        EXPECT_NEAR(gh.cy, o.spec.cy, 2.0);
        // The companion is masked and carries no weight; stars were removed.
        const GalaxySegment& s = hostile.segment;
        const size_t ci = size_t(std::lround(o.comp_y)) * s.label.width + size_t(std::lround(o.comp_x));
        EXPECT_EQ(s.label[ci], 2) << "the companion is not masked: " << s.companions << " sources masked, label " << int(s.label[ci]);
        EXPECT_EQ(s.weight[ci], 0.0f);
        EXPECT_GE(hostile.stars.stars.size(), 30u);
        // The sky gradient was found (it rises 5e-5 / px across x before the stretch).
        EXPECT_TRUE(hostile.sky_plane.applied) << hostile.sky_plane.significance;
    }
}
