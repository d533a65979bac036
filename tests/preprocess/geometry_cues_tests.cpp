// The geometry cues (preprocess/geometry_cues.cpp) and the sky gradient (preprocess/sky_plane.cpp) against analytic
// images: a thin exponential disk with a bar in its plane, seen at a known inclination and PA, and a known plane.
#include "galaxy/preprocess/preprocess.h"
#include "galaxy/image/image_input.h"
#include "galaxy/recon/fit_json.h"
#include "test_fits.h"
#include "test_util.h"
#include "recon/test_images.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

using namespace galaxy;
using galaxy::test::paDifference;

namespace {

constexpr double kDeg = M_PI / 180.0;

// A thin disk seen at inclination incl and major-axis PA pa (image axes, preprocess.h): an exponential of scale h
// plus, in the disk's own plane, a Ferrers bar (n = 2: peak (1 - m^2)^2 for m < 1, the usual model of a bar, e.g.
// Athanassoula 1992; peak `bar`, semi-axes bar_len and bar_len / 4) whose axis is bar_angle degrees from the line of
// nodes. Every pixel is de-projected exactly, so the disk beyond the
// bar is axisymmetric at (pa, incl) and nowhere else.
Band barredDisk(double incl, double pa, double bar, double bar_angle, double h = 22.0, double bar_len = 50.0)
{
    Band b(400, 400, 1);
    b.path = "barred-disk";
    b.colorspace = "linear";
    const double cx = 200.4, cy = 199.7, q = std::cos(incl * kDeg), ca = std::cos(pa * kDeg), sa = std::sin(pa * kDeg);
    const double cb = std::cos(bar_angle * kDeg), sb = std::sin(bar_angle * kDeg);
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x) {
            const double dx = x - cx, dyUp = cy - y;
            const double u = dx * ca + dyUp * sa, v = (-dx * sa + dyUp * ca) / q; // in the disk's plane
            const double r = std::hypot(u, v);
            const double bu = u * cb + v * sb, bv = -u * sb + v * cb;
            const double m2 = (bu * bu + 16.0 * bv * bv) / (bar_len * bar_len);
            const double barLight = m2 < 1.0 ? bar * (1.0 - m2) * (1.0 - m2) : 0.0;
            b.at(x, y) = float(std::exp(-r / h) + barLight);
        }
    return b;
}

} // namespace

TEST(GeometryCues, SymmetryFindsTheDiskBeyondABar)
{
    // A strong bar 60 deg from the line of nodes: the inner isophotes follow it, the disk beyond it does not.
    Band b = barredDisk(40.0, 30.0, 1.5, 60.0);
    test::addSkyAndNoise(b, 0.01, 0.0005, 3);
    const Preprocessed p = preprocess(b);
    const GalaxySegment& g = p.segment;
    ASSERT_TRUE(g.ellipse_geometry);
    std::string cues;
    for (const auto& c : g.cues) cues += c.name + ": PA " + std::to_string(c.pa_deg) + " q " + std::to_string(c.axis_ratio) + " r " +
                                         std::to_string(c.r0_px) + "-" + std::to_string(c.r1_px) + "; ";
    cues += "bar end " + std::to_string(g.bar.end_px) + " at " + std::to_string(g.bar.radius_px) + ", outer " + std::to_string(g.outer_radius_px);
    SCOPED_TRACE(cues);
    EXPECT_TRUE(g.bar.found) << "the bar was not found";
    EXPECT_EQ(g.geometry_cue, "symmetry");
    EXPECT_EQ(g.cues.size(), 2u);
    EXPECT_LT(paDifference(g.pa_deg, 30.0), 2.0) << g.pa_deg;
    EXPECT_NEAR(inclinationFromAxisRatio(g.axis_ratio, 0.0), 40.0, 2.0) << g.axis_ratio;
    // The bar's ellipticity is well above the disk's (1 - cos 40 = 0.23).
    EXPECT_GT(g.bar.ellipticity, 0.35);
}

TEST(GeometryCues, AsymmetryVanishesAtTheTrueGeometry)
{
    const Band b = barredDisk(55.0, 120.0, 0.0, 0.0); // no bar: a pure inclined exponential disk
    const Mask ok(b.width, b.height, 1, 1);
    const double q = std::cos(55.0 * kDeg);
    const double atTruth = asymmetryM2(b, ok, 200.4, 199.7, 120.0, q, 20.0, 120.0, 20, 64);
    const double faceOn = asymmetryM2(b, ok, 200.4, 199.7, 120.0, 1.0, 20.0, 120.0, 20, 64);
    const double wrongPa = asymmetryM2(b, ok, 200.4, 199.7, 140.0, q, 20.0, 120.0, 20, 64);
    EXPECT_LT(atTruth, 1e-4);
    EXPECT_GT(faceOn, 100.0 * atTruth);
    EXPECT_GT(wrongPa, 100.0 * atTruth);
    const GeometryCue cue = symmetryCue(b, ok, 200.4, 199.7, 20.0, 120.0, {0.0, 0.0});
    ASSERT_TRUE(cue.ok);
    EXPECT_LT(paDifference(cue.pa_deg, 120.0), 1.0) << cue.pa_deg;
    EXPECT_NEAR(cue.axis_ratio, q, 0.01);
}

TEST(GeometryCues, TheSymmetrysUncertaintyCoversAWarp)
{
    // A warped disk: an exponential seen at (40 deg, PA 30) inside, at (55 deg, PA 50) outside, blended between 55
    // and 75 px. The cue over 20-120 px finds something between; its inner and outer halves each find their own
    // part, and the uncertainty covers their gap (per component: |a - b| / (2 sqrt 2), for two halves; here 0.087
    // of 0.123). The pure disk's halves agree, and its uncertainty stays the objective floor's width (0.035).
    auto disk = [](double incl, double pa, double x, double y, double cx, double cy) {
        const double ca = std::cos(pa * kDeg), sa = std::sin(pa * kDeg), q = std::cos(incl * kDeg);
        const double dx = x - cx, dyUp = cy - y, u = dx * ca + dyUp * sa, v = (-dx * sa + dyUp * ca) / q;
        return std::hypot(u, v);
    };
    const double cx = 200.4, cy = 199.7;
    Band warped(400, 400, 1);
    warped.colorspace = "linear";
    for (int y = 0; y < warped.height; ++y)
        for (int x = 0; x < warped.width; ++x) {
            const double ra = disk(40.0, 30.0, x, y, cx, cy), rb = disk(55.0, 50.0, x, y, cx, cy);
            const double t = std::clamp((ra - 55.0) / 20.0, 0.0, 1.0), w = t * t * (3.0 - 2.0 * t);
            warped.at(x, y) = float((1.0 - w) * std::exp(-ra / 30.0) + w * std::exp(-rb / 30.0));
        }
    const Mask ok(warped.width, warped.height, 1, 1);
    const GeometryCue cue = symmetryCue(warped, ok, cx, cy, 20.0, 120.0, {0.0, 0.0});
    ASSERT_TRUE(cue.ok);
    const glm::dvec2 gap = ellipticityVector(30.0, std::cos(40.0 * kDeg)) - ellipticityVector(50.0, std::cos(55.0 * kDeg));
    const double expected = std::hypot(gap.x, gap.y) / (2.0 * std::sqrt(2.0));
    EXPECT_GT(cue.sigma, 0.5 * expected) << cue.detail;
    EXPECT_LT(cue.sigma, 1.5 * expected) << cue.detail;

    const Band pure = barredDisk(55.0, 120.0, 0.0, 0.0);
    const GeometryCue clean = symmetryCue(pure, ok, cx, cy, 20.0, 120.0, {0.0, 0.0});
    ASSERT_TRUE(clean.ok);
    EXPECT_LE(clean.sigma, 0.04) << clean.detail;
    EXPECT_LT(clean.sigma, 0.5 * cue.sigma);
    std::printf("warp: sigma %.3f (gap / 2 sqrt 2 = %.3f); pure disk: %.3f\n", cue.sigma, expected, clean.sigma);
}

namespace {

// A thin exponential disk (scale 30 px) with two logarithmic arms (pitch 20 deg, contrast `arms`, phase `phase`),
// seen at (incl, pa) with noise.
Band spiralDisk(double incl, double pa, double arms, double phase, unsigned seed)
{
    Band b(400, 400, 1);
    b.colorspace = "linear";
    const double cx = 200.4, cy = 199.7, q = std::cos(incl * kDeg), ca = std::cos(pa * kDeg), sa = std::sin(pa * kDeg);
    const double winding = 1.0 / std::tan(20.0 * kDeg);
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x) {
            const double dx = x - cx, dyUp = cy - y, u = dx * ca + dyUp * sa, v = (-dx * sa + dyUp * ca) / q;
            const double r = std::max(1.0, std::hypot(u, v)), t = std::atan2(v, u);
            b.at(x, y) = float(std::exp(-r / 30.0) * (1.0 + arms * std::cos(2.0 * (t - winding * std::log(r / 20.0)) + phase)));
        }
    test::addSkyAndNoise(b, 0.0, 0.002, seed);
    return b;
}

} // namespace

TEST(GeometryCues, AFaceOnSpiralsArmsMakeNoTilt)
{
    // A face-on disk with strong winding arms: the rings' m = 2 terms only average out over the arms' turns, and the
    // optimum nulls what is left with a tilt (the Rice bias of a vector's length: here 20-21 deg, whatever the arms'
    // phase, as M74's 21.8). Debiased by the rings' scatter, the tilt goes (0 deg); a disk at 50 deg with the same arms
    // keeps its inclination (49.4 deg).
    const Mask ok(400, 400, 1, 1);
    const glm::dvec2 none(0.0, 0.0);
    double raw = 0.0, debiased = 0.0;
    for (int k = 0; k < 4; ++k) {
        const GeometryCue c = symmetryCue(spiralDisk(0.0, 0.0, 0.3, 1.3 * k, 10 + k), ok, 200.4, 199.7, 20.0, 120.0, none);
        ASSERT_TRUE(c.ok);
        double pa = 0.0, q = 1.0;
        fromEllipticityVector(c.raw_vector, pa, q); // the optimum before debiasing
        EXPECT_GT(c.arms_sigma, std::hypot(c.raw_vector.x, c.raw_vector.y)) << "the arms alone make the tilt";
        const double iRaw = inclinationFromAxisRatio(q, 0.0), iDebiased = inclinationFromAxisRatio(c.axis_ratio, 0.0);
        std::printf("face-on spiral, arm phase %.1f: raw %.1f deg, debiased %.1f deg (sigma %.3f)\n", 1.3 * k, iRaw, iDebiased, c.sigma);
        raw = std::max(raw, iRaw), debiased = std::max(debiased, iDebiased);
    }
    EXPECT_GT(raw, 8.0) << "the arms should tilt the raw optimum";
    EXPECT_LT(debiased, 5.0);
    const GeometryCue tilted = symmetryCue(spiralDisk(50.0, 30.0, 0.3, 0.4, 20), ok, 200.4, 199.7, 20.0, 120.0, none);
    ASSERT_TRUE(tilted.ok);
    EXPECT_NEAR(inclinationFromAxisRatio(tilted.axis_ratio, 0.0), 50.0, 2.0) << tilted.detail;
    EXPECT_LT(paDifference(tilted.pa_deg, 30.0), 5.0) << tilted.detail; // the arms pull the PA (4 deg), debiased or not
}

TEST(GeometryCues, TheArmsSigmaDoesNotHangOnAPixelOfTheCentre)
{
    // A disk at 25 deg with winding arms and 300 small knots (HII regions, a ring's clumps): the rings' mean m = 2 is
    // sampled on 64 points a ring, so it is rough on small scales, and its Jacobian at the optimum (what carries the
    // rings' scatter to the ellipticity vector) must not follow that roughness. Moved by up to a pixel, the centre
    // moves sigma by 5% at most: 0.078-0.081 from the least-squares plane on a 5 x 5 stencil, 0.079-0.088 (11%) from
    // the two-point difference 0.01 wide it replaced (on NGC 1433 that one gave 0.055 or 0.10, and 23.4 or 0 deg).
    Band b = spiralDisk(25.0, 110.0, 0.3, 0.7, 31);
    std::uint32_t state = 12345u;
    const auto uniform = [&state] { return (state = state * 1664525u + 1013904223u) / 4294967296.0; };
    for (int k = 0; k < 300; ++k) {
        const double r = 25.0 + 90.0 * uniform(), t = 2.0 * M_PI * uniform(), q = std::cos(25.0 * kDeg);
        const double u = r * std::cos(t), v = r * std::sin(t) * q, pa = 110.0 * kDeg;
        const double x = 200.4 + u * std::cos(pa) - v * std::sin(pa), y = 199.7 - (u * std::sin(pa) + v * std::cos(pa));
        const double amp = 0.4 * std::exp(-r / 30.0), w = 1.0 + 1.5 * uniform();
        for (int py = int(y) - 8; py <= int(y) + 8; ++py)
            for (int px = int(x) - 8; px <= int(x) + 8; ++px)
                b.at(px, py) += float(amp * std::exp(-0.5 * (std::pow(px - x, 2) + std::pow(py - y, 2)) / (w * w)));
    }
    const Mask ok(400, 400, 1, 1);
    double lo = 1e9, hi = 0.0;
    for (const glm::dvec2 d : {glm::dvec2(0.0, 0.0), glm::dvec2(0.5, 0.0), glm::dvec2(0.0, 0.5), glm::dvec2(1.0, 0.0), glm::dvec2(0.0, -1.0),
                               glm::dvec2(-0.7, 0.7)}) {
        const GeometryCue c = symmetryCue(b, ok, 200.4 + d.x, 199.7 + d.y, 30.0, 120.0, {0.0, 0.0});
        ASSERT_TRUE(c.ok);
        std::printf("centre moved (%.1f, %.1f): arms sigma %.4f, inclination %.1f deg\n", d.x, d.y, c.arms_sigma,
                    inclinationFromAxisRatio(c.axis_ratio, 0.0));
        lo = std::min(lo, c.arms_sigma), hi = std::max(hi, c.arms_sigma);
    }
    EXPECT_LT(hi / lo, 1.05);
}

namespace {

// Usable pixels of a disk at (incl, pa) centred at (cx, cy) without the wedge of its own azimuth from a0 to a1 deg
// past the major axis.
Mask withoutWedge(const Band& b, double cx, double cy, double incl, double pa, double a0, double a1)
{
    Mask ok(b.width, b.height, 1, 1);
    const double ca = std::cos(pa * kDeg), sa = std::sin(pa * kDeg), q = std::cos(incl * kDeg);
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x) {
            const double dx = x - cx, dyUp = cy - y;
            const double u = dx * ca + dyUp * sa, v = (-dx * sa + dyUp * ca) / q;
            const double az = std::atan2(v, u) / kDeg;
            if (az > a0 && az < a1) ok[size_t(y) * b.width + x] = 0;
        }
    return ok;
}

} // namespace

TEST(GeometryCues, MaskedPixelsDoNotPullTheSymmetry)
{
    // The same pure disk with a masked wedge on one side (a companion or a crowd of stars taken out): 60 deg of the
    // disk's own azimuth, from 20 to 80 deg past the major axis. Each ring keeps 5/6 of its samples, so every ring
    // is used; the gap must not show as m = 2 power (the plain Fourier sums over the remaining samples would leak
    // the ring's mean into m = 2 by about |sum over the gap of e^-2it| / N, 0.14 here: a power near 0.02).
    const double incl = 55.0, pa = 120.0, q = std::cos(incl * kDeg), cx = 200.4, cy = 199.7;
    const Band b = barredDisk(incl, pa, 0.0, 0.0);
    const Mask ok = withoutWedge(b, cx, cy, incl, pa, 20.0, 80.0);
    const double atTruth = asymmetryM2(b, ok, cx, cy, pa, q, 20.0, 120.0, 20, 64);
    const double faceOn = asymmetryM2(b, ok, cx, cy, pa, 1.0, 20.0, 120.0, 20, 64);
    EXPECT_LT(atTruth, 1e-4);
    EXPECT_GT(faceOn, 100.0 * atTruth);
    const GeometryCue cue = symmetryCue(b, ok, cx, cy, 20.0, 120.0, {0.0, 0.0});
    ASSERT_TRUE(cue.ok);
    EXPECT_LT(paDifference(cue.pa_deg, pa), 1.0) << cue.pa_deg;
    EXPECT_NEAR(cue.axis_ratio, q, 0.01);
}

TEST(GeometryCues, AWideMaskLeavesTheRingsTheirTwins)
{
    // A third of the disk masked (120 deg of its azimuth, as the arms of a galaxy that fills the picture can be):
    // no ring keeps 3/4 of its own samples at the true geometry, but every masked sample's point-symmetric twin is
    // there. Counted by their own samples, the rings at the truth would all be dropped and the search would prefer
    // whatever geometry slips its rings past the mask (M51 came out 65 deg instead of about 30 so).
    const double incl = 40.0, pa = 30.0, q = std::cos(incl * kDeg), cx = 200.4, cy = 199.7;
    const Band b = barredDisk(incl, pa, 0.0, 0.0);
    const Mask ok = withoutWedge(b, cx, cy, incl, pa, 10.0, 130.0);
    EXPECT_LT(asymmetryM2(b, ok, cx, cy, pa, q, 20.0, 120.0, 20, 64), 1e-4);
    const GeometryCue cue = symmetryCue(b, ok, cx, cy, 20.0, 120.0, {0.0, 0.0});
    ASSERT_TRUE(cue.ok);
    EXPECT_LT(paDifference(cue.pa_deg, pa), 1.0) << cue.pa_deg;
    EXPECT_NEAR(cue.axis_ratio, q, 0.01);
}

TEST(GeometryCues, OuterRunStopsAtTheBar)
{
    // Ellipses as a barred disk gives them: elongated at PA 100 inside 60 px, the disk (q 0.8, PA 30) outside.
    std::vector<IsophoteEllipse> el;
    for (int k = 0; k < 20; ++k) {
        IsophoteEllipse e;
        e.sma_px = 10.0 + 8.0 * k;
        const bool inBar = e.sma_px < 60.0;
        e.pa_deg = inBar ? 100.0 : 30.0 + (k % 2 ? 1.5 : -1.5);
        e.axis_ratio = inBar ? 0.45 : 0.8;
        el.push_back(e);
    }
    const DiskIsophotes d = outerDiskIsophotes(el, 170.0);
    ASSERT_TRUE(d.ok);
    EXPECT_NEAR(d.inner_px, 66.0, 1e-9); // the first disk ellipse
    double pa = 0.0, q = 1.0;
    fromEllipticityVector(d.mean, pa, q);
    EXPECT_LT(paDifference(pa, 30.0), 0.5);
    EXPECT_NEAR(q, 0.8, 0.01);
    EXPECT_TRUE(d.bar.found);
    EXPECT_NEAR(d.bar.pa_deg, 100.0, 1e-9);
}

TEST(GeometryCues, ADiskThatGrowsRounderOutwardHasNoBar)
{
    // Ellipses at one PA whose axis ratio rises steadily outward, 0.37 at 30 px to 0.56 at 150 px (NGC 3621's
    // photograph: a thick disk or the photograph's halo on the faint outskirts). The inner ellipses are 0.1 more
    // elongated than the outer run, but nothing ends there: no bar. And a disk of q 0.5 at that PA with a bar's
    // sharp end (q 0.25 out to 40 px, the disk's from 45 px) has one, at the same PA as the disk (a bar along the
    // line of nodes, as NGC 2903's).
    auto profile = [](bool bar) {
        std::vector<IsophoteEllipse> el;
        for (int k = 0; k < 25; ++k) {
            IsophoteEllipse e;
            e.sma_px = 30.0 + 5.0 * k;
            e.pa_deg = 72.0 + (k % 2 ? 0.7 : -0.7);
            e.axis_ratio = bar ? (e.sma_px <= 40.0 ? 0.25 : 0.5 + (k % 2 ? 0.01 : -0.01)) : 0.37 + 0.19 * (e.sma_px - 30.0) / 120.0;
            el.push_back(e);
        }
        return el;
    };
    const DiskIsophotes smooth = outerDiskIsophotes(profile(false), 160.0);
    ASSERT_TRUE(smooth.ok);
    EXPECT_FALSE(smooth.bar.found) << "a bar at " << smooth.bar.radius_px << " px ending at " << smooth.bar.end_px;
    const DiskIsophotes barred = outerDiskIsophotes(profile(true), 160.0);
    ASSERT_TRUE(barred.ok);
    EXPECT_TRUE(barred.bar.found);
    EXPECT_NEAR(barred.bar.radius_px, 30.0, 1e-9); // the first of its most elongated ellipses
    EXPECT_LE(barred.bar.end_px, 50.0);
}

TEST(GeometryCues, ABarAlongTheLineOfNodesIsFoundAndTheDiskBeyondIt)
{
    // The barred disk of SymmetryFindsTheDiskBeyondABar with its bar along the line of nodes: it elongates the inner
    // isophotes at the disk's own PA and ends sharply.
    Band b = barredDisk(50.0, 30.0, 1.5, 0.0);
    test::addSkyAndNoise(b, 0.01, 0.0005, 4);
    const GalaxySegment& g = preprocess(b).segment;
    ASSERT_TRUE(g.ellipse_geometry);
    EXPECT_TRUE(g.bar.found) << "the bar was not found";
    EXPECT_LT(paDifference(g.pa_deg, 30.0), 2.0) << g.pa_deg;
    EXPECT_NEAR(inclinationFromAxisRatio(g.axis_ratio, 0.0), 50.0, 2.0) << g.axis_ratio;
}

TEST(SkyPlane, RecoversAGradientAndLeavesAFlatSkyAlone)
{
    Band b = test::ellipseImage(300, 240, 150, 120, 20.0, 0.6, test::Profile::Exponential, 12.0, 1.0, "gradient.fits");
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x) b.at(x, y) += float(2e-4 * x - 1e-4 * y);
    test::addSkyAndNoise(b, 0.0, 0.002, 5);
    const SkyPlane p = fitSkyPlane(b);
    ASSERT_TRUE(p.applied) << p.significance;
    ASSERT_EQ(p.coeff.size(), 1u);
    EXPECT_NEAR(p.coeff[0][1], 2e-4, 0.1 * 2e-4);
    EXPECT_NEAR(p.coeff[0][2], -1e-4, 0.1 * 1e-4);

    Band flat = test::ellipseImage(300, 240, 150, 120, 20.0, 0.6, test::Profile::Exponential, 12.0, 1.0, "flat.fits");
    test::addSkyAndNoise(flat, 0.0, 0.002, 6);
    const SkyPlane f = fitSkyPlane(flat);
    EXPECT_FALSE(f.applied) << f.significance;
    EXPECT_TRUE(f.coeff.empty());
}

// orientationSigma against the numbers themselves: the ellipticity vector moved by sigma along its length and across
// it, the axis ratio's and the PA's half-spans (central differences), at face-on-ish, middling and inclined shapes.
TEST(GeometryCues, AnEllipticityVectorsSigmaIsTheAxisRatiosAndThePAs)
{
    for (const auto& [pa, q] : std::vector<std::pair<double, double>>{{20.0, 0.9}, {75.0, 0.6}, {140.0, 0.3}}) {
        const glm::dvec2 e = ellipticityVector(pa, q);
        const double sigma = 1e-4, chi = std::hypot(e.x, e.y);
        const glm::dvec2 along = e / chi, across(-along.y, along.x);
        double paA = 0, qA = 1, paB = 0, qB = 1, paC = 0, qC = 1, paD = 0, qD = 1;
        fromEllipticityVector(e + sigma * along, paA, qA);
        fromEllipticityVector(e - sigma * along, paB, qB);
        fromEllipticityVector(e + sigma * across, paC, qC);
        fromEllipticityVector(e - sigma * across, paD, qD);
        const OrientationSigma s = orientationSigma(e, sigma);
        EXPECT_NEAR(s.axis_ratio, 0.5 * std::abs(qA - qB), 1e-3 * s.axis_ratio) << pa << " " << q;
        EXPECT_NEAR(s.pa_deg, 0.5 * paDifference(paC, paD), 1e-3 * s.pa_deg) << pa << " " << q;
    }
}

// Where the geometry comes from the moments, the report gives their measured uncertainty (kMomentsEllipticitySigma,
// which Geometry.RealPhotographs holds against the 18 photographs), not 0; an override is given, 0.
TEST(GeometryCues, TheMomentsGeometryCarriesItsMeasuredUncertainty)
{
    Band b = barredDisk(50.0, 30.0, 0.0, 0.0);
    test::addSkyAndNoise(b, 0.01, 0.0005, 3);
    PreprocessOptions opt;
    opt.ellipse_geometry = false;
    opt.deproject.resample = false;
    const Preprocessed p = preprocess(b, opt);
    const ReconReport::Deprojection d = deprojectionReport(opt, p, 0);
    EXPECT_EQ(d.geometry_method, "intensity moments");
    const OrientationSigma s = orientationSigma(ellipticityVector(d.position_angle_deg, d.axis_ratio), kMomentsEllipticitySigma);
    EXPECT_DOUBLE_EQ(d.uncertainty.axis_ratio, s.axis_ratio);
    EXPECT_DOUBLE_EQ(d.uncertainty.position_angle_deg, s.pa_deg);
    // At q ~ 0.65 an ellipticity-vector sigma of 0.13 is several degrees of inclination and PA.
    EXPECT_GT(d.uncertainty.inclination_deg, 4.0);
    EXPECT_LT(d.uncertainty.inclination_deg, 15.0);
    EXPECT_GT(d.uncertainty.position_angle_deg, 4.0);
    // With the ellipses (the default) every figure is measured; given, each is 0.
    opt.ellipse_geometry = true;
    const ReconReport::Deprojection measured = deprojectionReport(opt, preprocess(b, opt), 0);
    EXPECT_EQ(measured.geometry_method, "isophote ellipses");
    EXPECT_GT(measured.uncertainty.inclination_deg, 0.0);
    EXPECT_GT(measured.uncertainty.position_angle_deg, 0.0);
    EXPECT_GT(measured.uncertainty.centre_px[0], 0.0);
    opt.deproject.inclination_deg = 50.0;
    opt.deproject.pa_deg = 30.0;
    opt.deproject.centre = std::array<double, 2>{200.4, 199.7};
    const ReconReport::Deprojection given = deprojectionReport(opt, preprocess(b, opt), 0);
    EXPECT_EQ(given.uncertainty.inclination_deg, 0.0);
    EXPECT_EQ(given.uncertainty.position_angle_deg, 0.0);
    EXPECT_EQ(given.uncertainty.centre_px[0], 0.0);
}

// A strip of a disk 24 px wide through its centre: the border is too near the centre for the map to stop there, and
// the report says that the geometry rests on the part inside the picture; the whole disk has no such note.
TEST(GeometryCues, AStripThroughTheGalaxySaysItsGeometryRestsOnAPart)
{
    const Band whole = barredDisk(50.0, 100.0, 0.0, 0.0);
    Band strip(24, whole.height, 1);
    strip.path = "strip";
    strip.colorspace = "linear";
    for (int y = 0; y < strip.height; ++y)
        for (int x = 0; x < strip.width; ++x) strip.at(x, y) = whole.at(x + 188, y);
    const auto cut = [](const Preprocessed& p) {
        for (const auto& n : p.segment.notes)
            if (n.find("the picture's border cuts the galaxy") != std::string::npos) return true;
        return false;
    };
    PreprocessOptions opt;
    opt.deproject.resample = false;
    Band noisy = strip, full = whole;
    test::addSkyAndNoise(noisy, 0.01, 0.0005, 3);
    test::addSkyAndNoise(full, 0.01, 0.0005, 3);
    EXPECT_TRUE(cut(preprocess(noisy, opt)));
    EXPECT_FALSE(cut(preprocess(full, opt)));
}

// A disk at 50 deg whose major axis lies along the picture's 60 deg, in a FITS file whose WCS has north turned 30 deg
// toward east (left) from up (CDELT1 = -s, CDELT2 = s, CROTA2 = 30): along (cos 60, sin 60) the sky's offsets are
// east = -s (cos 30 cos 60 + sin 30 sin 60) = -0.866 s and north = s (cos 30 sin 60 - sin 30 cos 60) = 0.5 s, so the
// axis points 60 deg west of north: PA 120 deg east of north (mod 180). Without the WCS there is no sky PA (null).
TEST(GeometryCues, TheSkyPositionAngleComesFromTheFilesWcs)
{
    const Band disk = barredDisk(50.0, 60.0, 0.0, 0.0);
    std::vector<float> raw(disk.pixelCount());
    for (int y = 0; y < disk.height; ++y) // FITS's first row is the bottom one
        for (int x = 0; x < disk.width; ++x) raw[size_t(disk.height - 1 - y) * size_t(disk.width) + size_t(x)] = disk.at(x, y) + 0.01f;
    const std::string dir = test::scratchDir("geometry_sky_pa");
    const auto write = [&](const std::string& path, bool wcs) {
        test::writeFits<float>(path, FLOAT_IMG, TFLOAT, disk.width, disk.height, raw, [wcs](fitsfile* f, int* st) {
            if (!wcs) return;
            const double s = 1e-4, rot = 30.0;
            fits_write_key(f, TSTRING, "CTYPE1", (void*)"RA---TAN", "", st);
            fits_write_key(f, TSTRING, "CTYPE2", (void*)"DEC--TAN", "", st);
            double c1 = -s, c2 = s, r = rot;
            fits_write_key(f, TDOUBLE, "CDELT1", &c1, "", st);
            fits_write_key(f, TDOUBLE, "CDELT2", &c2, "", st);
            fits_write_key(f, TDOUBLE, "CROTA2", &r, "", st);
        });
    };
    write(dir + "/wcs.fits", true);
    write(dir + "/plain.fits", false);
    PreprocessOptions opt;
    opt.deproject.resample = false;
    const ReconReport::Deprojection d = deprojectionReport(opt, preprocess(readBand(dir + "/wcs.fits"), opt), 0);
    EXPECT_LT(paDifference(d.position_angle_deg, 60.0), 1.0) << d.position_angle_deg;
    EXPECT_LT(paDifference(d.position_angle_east_of_north_deg, 120.0), 1.0) << d.position_angle_east_of_north_deg;
    const ReconReport::Deprojection plain = deprojectionReport(opt, preprocess(readBand(dir + "/plain.fits"), opt), 0);
    EXPECT_TRUE(std::isnan(plain.position_angle_east_of_north_deg));
}
