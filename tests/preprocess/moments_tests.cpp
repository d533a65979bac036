// Geometric moments, inclination and the edge-on limit (paper §5; preprocess.h), against analytic ellipses.
#include "galaxy/core/error.h"
#include "galaxy/preprocess/preprocess.h"
#include "recon/test_images.h"

#include <gtest/gtest.h>

using namespace galaxy;
using galaxy::test::Profile;
using galaxy::test::paDifference;

namespace {

struct EllipseCase {
    Profile profile;
    double cx, cy, pa, q, s;
};

} // namespace

TEST(Moments, GaussianEllipseGivesExactCentrePaAndAxisRatio)
{
    for (const EllipseCase& e : {EllipseCase{Profile::Gaussian, 100.3, 90.7, 30.0, 0.5, 12.0},
                                 EllipseCase{Profile::Gaussian, 95.0, 101.25, 127.0, 0.8, 10.0},
                                 EllipseCase{Profile::Gaussian, 99.6, 100.1, 90.0, 0.3, 14.0}}) {
        const Band b = test::ellipseImage(200, 200, e.cx, e.cy, e.pa, e.q, e.profile, e.s);
        const Moments m = measureMoments(b);
        EXPECT_NEAR(m.cx, e.cx, 1e-3);
        EXPECT_NEAR(m.cy, e.cy, 1e-3);
        EXPECT_LT(paDifference(m.pa_deg, e.pa), 0.01) << m.pa_deg;
        EXPECT_NEAR(m.axis_ratio, e.q, 1e-3);
        EXPECT_NEAR(m.major_px, e.s, 0.01 * e.s); // a Gaussian's second moment is s^2 along the major axis
    }
}

TEST(Moments, ExponentialEllipseGivesExactCentrePaAndAxisRatio)
{
    for (const EllipseCase& e : {EllipseCase{Profile::Exponential, 120.4, 110.8, 60.0, 0.6, 8.0},
                                 EllipseCase{Profile::Exponential, 119.5, 121.5, 160.0, 0.4, 7.0}}) {
        const Band b = test::ellipseImage(240, 240, e.cx, e.cy, e.pa, e.q, e.profile, e.s);
        const Moments m = measureMoments(b);
        EXPECT_NEAR(m.cx, e.cx, 0.01);
        EXPECT_NEAR(m.cy, e.cy, 0.01);
        EXPECT_LT(paDifference(m.pa_deg, e.pa), 0.05) << m.pa_deg;
        EXPECT_NEAR(m.axis_ratio, e.q, 3e-3);
    }
}

TEST(Moments, PositionAngleIsCounterClockwiseFromXTowardUp)
{
    // A major axis from bottom-left to top-right on screen (row decreasing as x grows) is PA 45
    Band b(101, 101, 1);
    b.path = "diagonal";
    for (int i = 20; i <= 80; ++i) b.at(i, 100 - i) = 1.0f;
    for (int i = 45; i <= 55; ++i) b.at(i, i) += 0.01f; // a little width, so the region is connected
    const Moments m = measureMoments(b);
    EXPECT_NEAR(m.pa_deg, 45.0, 0.5);
}

TEST(Moments, IsophoteWeightingAlsoRecoversTheShape)
{
    const Band b = test::ellipseImage(200, 200, 100, 100, 70.0, 0.55, Profile::Gaussian, 12.0);
    MomentOptions o;
    o.isophote = true;
    o.threshold_fraction = 0.05;
    const Moments m = measureMoments(b, o);
    EXPECT_LT(paDifference(m.pa_deg, 70.0), 0.5);
    EXPECT_NEAR(m.axis_ratio, 0.55, 0.02); // the jagged pixel boundary of one isophote
}

TEST(Inclination, ThinDiskIsArccosOfTheAxisRatio)
{
    EXPECT_NEAR(inclinationFromAxisRatio(0.5, 0.0), 60.0, 1e-9);
    EXPECT_NEAR(inclinationFromAxisRatio(1.0, 0.0), 0.0, 1e-9);
    EXPECT_NEAR(inclinationFromAxisRatio(0.0, 0.0), 90.0, 1e-9);
}

TEST(Inclination, FlattenedDiskFollowsHubble)
{
    // q of an oblate spheroid of flattening q0 seen at i: q^2 = cos^2 i + q0^2 sin^2 i
    for (double i : {10.0, 35.0, 59.0, 75.0}) {
        const double c = std::cos(i * M_PI / 180.0), s = std::sin(i * M_PI / 180.0);
        const double q = std::sqrt(c * c + 0.04 * s * s);
        EXPECT_NEAR(inclinationFromAxisRatio(q, 0.2), i, 1e-9);
    }
    EXPECT_EQ(inclinationFromAxisRatio(0.15, 0.2), 90.0);
}

TEST(Geometry, EdgeOnBeyondTheLimitIsRefusedNamingLimitAndOverride)
{
    // q = 0.25 with q0 = 0.2: i = 81.2 deg
    const Band b = test::ellipseImage(200, 200, 100, 100, 20.0, 0.25, Profile::Gaussian, 15.0, 1.0, "edge-on.fits");
    const Moments m = measureMoments(b);
    try {
        galaxyGeometry(m, {}, b.path);
        FAIL() << "edge-on galaxy accepted";
    } catch (const InputError& e) {
        const std::string w = e.what();
        EXPECT_NE(w.find("edge-on.fits"), std::string::npos) << w;
        EXPECT_NE(w.find("limit of 75 deg"), std::string::npos) << w;
        EXPECT_NE(w.find("max_inclination_deg"), std::string::npos) << w;
    }
    DeprojectOptions o;
    o.max_inclination_deg = 89.0;
    EXPECT_GT(galaxyGeometry(m, o, b.path).inclination_deg, 80.0);
}

TEST(Geometry, OverridesReplaceTheMeasurement)
{
    const Band b = test::ellipseImage(120, 120, 60, 60, 20.0, 0.7, Profile::Gaussian, 10.0);
    const Moments m = measureMoments(b);
    DeprojectOptions o;
    o.inclination_deg = 33.0;
    o.pa_deg = -10.0; // normalised into [0, 180)
    o.centre = std::array<double, 2>{50.0, 61.0};
    const Geometry g = galaxyGeometry(m, o, b.path);
    EXPECT_EQ(g.inclination_deg, 33.0);
    EXPECT_EQ(g.pa_deg, 170.0);
    EXPECT_EQ(g.cx, 50.0);
    EXPECT_EQ(g.cy, 61.0);
}
