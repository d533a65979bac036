// The galaxy told apart from its picture (recon/preprocess.h, segmentGalaxy): companions and the picture's border
// masked, the map radius from the outer isophote, and the geometry from isophote ellipses, against synthetic spirals
// of known centre, position angle and inclination.
#include "galaxy/preprocess/preprocess.h"
#include "recon/test_images.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace galaxy;
using galaxy::test::paDifference;

namespace {

// A spiral with a companion, field stars and a rotated picture border, sky-subtracted by preprocess().
struct Scene {
    test::SpiralSpec spec;
    double comp_x = 0, comp_y = 0;
    Preprocessed pre;
};

Scene makeScene(double incl, double pa, bool companion = true, bool border = true, double arms = 0.15)
{
    Scene s;
    s.spec.inclination_deg = incl;
    s.spec.pa_deg = pa;
    s.spec.arms = arms;
    Band b = test::spiralImage(s.spec);
    if (companion) {
        // Beyond the disk's end along the major axis, as NGC 5195 sits at the end of M51's arm.
        const double a = pa * M_PI / 180.0, d = 5.2 * s.spec.h;
        s.comp_x = s.spec.cx + d * std::cos(a + 0.4);
        s.comp_y = s.spec.cy - d * std::sin(a + 0.4);
        test::addCompanion(b, s.comp_x, s.comp_y, 0.6, 6.0);
    }
    for (int k = 0; k < 12; ++k) test::addStar(b, 30 + 29.0 * k, 40 + (97 * k) % 320, 0.5 + 0.1 * k, 1.2);
    test::addSkyAndNoise(b, 0.05, 0.002, 7);
    if (border) test::blankOutsideRotatedFrame(b, 12.0, 18.0);
    s.pre = preprocess(b);
    return s;
}

} // namespace

TEST(Segment, GeometryForInclinations20To70)
{
    for (double incl : {20.0, 35.0, 50.0, 70.0})
        for (double pa : {30.0, 115.0}) {
            const Scene s = makeScene(incl, pa);
            const Geometry& g = s.pre.deprojection.geometry;
            std::printf("spiral at %.0f deg, PA %.0f: measured %.1f deg, PA %.1f\n", incl, pa, g.inclination_deg, g.pa_deg);
            // Within 2 deg from 35 deg on; 3 at 20 deg, where the arms hold the symmetry cue high: 1.8-2.0 deg here (on
            // these spirals without the companion 2.4-2.9 before the cue was debiased by its rings' scatter).
            EXPECT_NEAR(g.inclination_deg, incl, incl < 30.0 ? 3.0 : 2.0) << "i " << incl << " pa " << pa;
            // At 20 deg the disk is 6% elongated and its PA is defined by little: 9 deg there, 3.5 at 35 deg. The
            // symmetry cue follows the arms' residual m = 2: on these log spirals without the companion it is 4.7-6.2 deg
            // off at 20 deg and 2.7-3.0 at 30 deg (either way of handling masked samples: nothing is masked then). The
            // companion's light beyond its mask adds up to 2.7 deg. Before masked samples were filled from their
            // point-symmetric twins, the gap's leak of the ring's mean into m = 2 happened to cancel part of the arms'
            // bias in this layout (and pulled a plain disk with a masked wedge 9.4 deg off: GeometryCues tests).
            EXPECT_LT(paDifference(g.pa_deg, pa), incl < 30.0 ? 9.0 : 3.5) << "i " << incl << " pa " << pa << " got " << g.pa_deg;
            EXPECT_NEAR(g.cx, s.spec.cx, 1.5);
            EXPECT_NEAR(g.cy, s.spec.cy, 1.5);
            EXPECT_TRUE(s.pre.segment.ellipse_geometry);
            EXPECT_GE(s.pre.segment.ellipses.size(), 6u);
        }
}

TEST(Segment, StrongArmsStillGiveTheGeometryAtModerateInclination)
{
    // Arms of 30% amplitude distort every isophote along a direction that winds with radius; the mean ellipticity
    // over the outer disk cancels most of it.
    for (double incl : {50.0, 70.0}) {
        const Scene s = makeScene(incl, 150.0, true, true, 0.3);
        EXPECT_NEAR(s.pre.deprojection.geometry.inclination_deg, incl, 2.0);
        EXPECT_LT(paDifference(s.pre.deprojection.geometry.pa_deg, 150.0), 3.0);
    }
}

TEST(Segment, CompanionIsMaskedAndCarriesNoWeight)
{
    const Scene s = makeScene(40.0, 60.0);
    const GalaxySegment& g = s.pre.segment;
    EXPECT_GE(g.companions, 1);
    const size_t at = size_t(std::lround(s.comp_y)) * g.label.width + size_t(std::lround(s.comp_x));
    EXPECT_EQ(g.label[at], 2);
    EXPECT_EQ(g.weight[at], 0.0f);
    // The galaxy's centre belongs to the galaxy, with full weight.
    const size_t c = size_t(std::lround(s.spec.cy)) * g.label.width + size_t(std::lround(s.spec.cx));
    EXPECT_EQ(g.label[c], 1);
    EXPECT_NEAR(g.weight[c], 1.0f, 1e-6);
}

TEST(Segment, MomentsOfThePictureArePulledByTheCompanionEllipsesAreNot)
{
    const Scene s = makeScene(30.0, 100.0);
    // The raw intensity moments include the companion; the ellipses do not.
    const double truthQ = s.spec.apparentAxisRatio();
    EXPECT_LT(std::abs(s.pre.segment.axis_ratio - truthQ), 0.02);
    EXPECT_GT(std::abs(s.pre.raw_moments.axis_ratio - truthQ), std::abs(s.pre.segment.axis_ratio - truthQ));
}

TEST(Segment, MapRadiusHugsTheDiskNotThePicture)
{
    // The outer isophote is where the profile falls to max(1 sky sigma, 0.3% of its centre): the centre is 2 (disk and
    // bulge), the sky noise 0.002, so at h ln(1 / 0.006) = 128 px; a radius from the picture would be 200 px or more.
    const Scene s = makeScene(45.0, 20.0, false, false);
    const double edge = s.spec.h * std::log(1.0 / 0.006);
    EXPECT_GT(s.pre.segment.outer_radius_px, 0.8 * edge);
    EXPECT_LT(s.pre.segment.outer_radius_px, 1.1 * edge);
    EXPECT_NEAR(s.pre.segment.map_radius_px, 1.1 * s.pre.segment.outer_radius_px, 1e-9);
    EXPECT_NEAR(s.pre.deprojection.radius_px, s.pre.segment.map_radius_px, 1e-9);
}

TEST(Segment, WeightFadesSmoothlyToZeroAtTheMapRadiusAndTheBorder)
{
    const Scene s = makeScene(45.0, 20.0, false, true);
    const GalaxySegment& g = s.pre.segment;
    // No pixel outside the picture or beyond the map radius carries weight; steps between neighbours are small.
    float maxStep = 0.0f;
    for (int y = 0; y < g.label.height; ++y)
        for (int x = 0; x + 1 < g.label.width; ++x) {
            const size_t i = size_t(y) * g.label.width + x;
            if (g.label[i] == 3) {
                EXPECT_EQ(g.weight[i], 0.0f);
            }
            if (g.label[i] != 3 && g.label[i + 1] != 3) maxStep = std::max(maxStep, std::abs(g.weight[i + 1] - g.weight[i]));
        }
    EXPECT_LT(maxStep, 0.35f);
    // The face-on crop: every pixel beyond the map radius is dark, once past the resampling filter's reach (Lanczos-3:
    // 3 input pixels, stretched by 1 / cos i across the minor axis).
    const Band& f = s.pre.deprojection.face_on;
    const int N = f.width / 2;
    const double reach = 3.0 / std::cos(45.0 * M_PI / 180.0) + 1.0;
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x)
            if (std::hypot(x - N, y - N) > s.pre.segment.map_radius_px + reach && std::isfinite(f.at(x, y))) {
                EXPECT_LT(std::abs(f.at(x, y)), 2e-6f); // of a peak near 2: 1e-6 of it
            }
}

TEST(Segment, NearlyFaceOnGeometryIsFlaggedUncertain)
{
    const Scene s = makeScene(8.0, 30.0, false, false);
    ASSERT_FALSE(s.pre.segment.notes.empty());
    bool flagged = false;
    for (const auto& n : s.pre.segment.notes) flagged |= n.find("nearly face-on") != std::string::npos;
    EXPECT_TRUE(flagged) << s.pre.segment.notes[0];
    // 8 deg measured as 0: its tilt (0.01 in the ellipticity vector) is below what the arms' residual m = 2 fakes,
    // and the symmetry optimum debiased by the rings' scatter is face-on (before the debiasing: 16 deg, the arms read
    // as inclination). At most 18 either way.
    std::printf("8 deg spiral: measured %.1f deg\n", s.pre.deprojection.geometry.inclination_deg);
    EXPECT_LT(s.pre.deprojection.geometry.inclination_deg, 18.0);
}

TEST(Segment, AnArmSplitOffByADustLaneStaysTheGalaxysACompanionDoesNot)
{
    // A face-on exponential disk with an arm segment outside a dark lane (100 deg of arc at 3.6 scale lengths, its
    // brightest knot at one end), a round companion beyond the disk, and an edge-on companion lying across the
    // galaxy's radius (an arc about the galaxy, but centred on its own nucleus, as NGC 4302 beside NGC 4298).
    Band b(400, 400, 1);
    b.path = "disk-with-arm";
    b.colorspace = "linear";
    const double cx = 200.3, cy = 199.6, h = 25.0, ra = 90.0;
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x) {
            const double dx = x - cx, dy = y - cy, r = std::hypot(dx, dy), t = std::atan2(-dy, dx) * 180.0 / M_PI;
            double v = std::exp(-r / h);
            if (t > 10.0 && t < 110.0) v += 0.2 * std::exp(-0.5 * std::pow((r - ra) / 4.0, 2)); // the arm
            if (t > 10.0 && t < 110.0 && std::abs(r - ra + 9.0) < 3.0) v *= 0.2;                 // its dust lane
            b.at(x, y) = float(v);
        }
    const double kx = cx + ra * std::cos(100.0 * M_PI / 180.0), ky = cy - ra * std::sin(100.0 * M_PI / 180.0);
    test::addCompanion(b, kx, ky, 0.3, 2.0);                                   // the arm's knot
    test::addCompanion(b, cx - 150.0, cy + 40.0, 0.6, 5.0);                    // a round companion
    for (int y = 0; y < b.height; ++y)                                           // an edge-on one, across the radius
        for (int x = 0; x < b.width; ++x)
            b.at(x, y) += float(0.5 * std::exp(-std::hypot((x - (cx + 30.0)) / 14.0, (y - (cy + 150.0)) / 3.0)));
    test::addSkyAndNoise(b, 0.01, 0.001, 5);
    const GalaxySegment g = preprocess(b).segment;
    const auto label = [&](double x, double y) { return int(g.label[size_t(std::lround(y)) * g.label.width + size_t(std::lround(x))]); };
    const double mx = cx + ra * std::cos(60.0 * M_PI / 180.0), my = cy - ra * std::sin(60.0 * M_PI / 180.0);
    EXPECT_EQ(label(mx, my), 1) << "the arm's middle is not the galaxy's";
    EXPECT_EQ(label(kx, ky), 1) << "the arm's knot is not the galaxy's";
    EXPECT_EQ(label(cx - 150.0, cy + 40.0), 2) << "the round companion is not masked";
    EXPECT_EQ(label(cx + 30.0, cy + 150.0), 2) << "the edge-on companion is not masked";
}

TEST(Segment, ALopsidedDiskIsCentredOnItsNucleus)
{
    // Many real disks are lopsided (an m = 1 term growing outward, 10-30% in the outer disk: Rix & Zaritsky 1995), and
    // their outer isophotes are centred off the nucleus, toward the brighter side: NGC 300's by 9 px, NGC 2997's by
    // 6, NGC 1097's by 4. The centre is the nucleus, where the bulge sits: the de-projection and the bulge are built
    // about it. Here the disk is 25% brighter on one side at 3 scale lengths; its bulge is at the spiral's centre.
    for (double incl : {30.0, 55.0}) {
        test::SpiralSpec spec;
        spec.inclination_deg = incl;
        spec.pa_deg = 40.0;
        spec.arms = 0.15;
        spec.bulge = 0.5;
        Band b = test::spiralImage(spec);
        const double pa = spec.pa_deg * M_PI / 180.0, q = spec.apparentAxisRatio(), phi = 1.2;
        for (int y = 0; y < b.height; ++y)
            for (int x = 0; x < b.width; ++x) {
                const double dx = x - spec.cx, dyUp = spec.cy - y;
                const double u = dx * std::cos(pa) + dyUp * std::sin(pa), v = (-dx * std::sin(pa) + dyUp * std::cos(pa)) / q;
                const double R = std::hypot(u, v), disk = std::exp(-R / spec.h);
                b.at(x, y) += float(disk * 0.25 * std::min(R / (3.0 * spec.h), 1.5) * std::cos(std::atan2(v, u) - phi));
            }
        test::addSkyAndNoise(b, 0.05, 0.002, 11);
        const Preprocessed pre = preprocess(b);
        const Geometry& g = pre.deprojection.geometry;
        std::printf("lopsided spiral at %.0f deg: centre (%.2f, %.2f) against (%.2f, %.2f), %.1f deg, PA %.1f\n", incl, g.cx, g.cy,
                    spec.cx, spec.cy, g.inclination_deg, g.pa_deg);
        EXPECT_NEAR(g.cx, spec.cx, 0.5);
        EXPECT_NEAR(g.cy, spec.cy, 0.5);
        EXPECT_NEAR(g.inclination_deg, incl, 3.0);
    }
}
