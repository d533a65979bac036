// The reference ray-marcher against analytic solutions (MODEL.md §5) and against itself without
// empty-space skipping.
#include "galaxy/core/error.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace galaxy;

namespace {

// Independent source term in double precision: j_c = s_c L (P(a r_c kappa l) + eps) / l.
glm::dvec3 sourceTerm(const ModelParams& m, double kappaV, double L, double l)
{
    glm::dvec3 j;
    for (int c = 0; c < 3; ++c) {
        const double P = m.p_table.lookup(m.albedo * m.extinction_ratio[c] * kappaV * l);
        j[c] = m.star_color[c] * L * (P + m.direct_emission) / l;
    }
    return j;
}

// Slab: a segment of length D inside a 64^3 homogeneous cube (far from the trilinear fade).
glm::vec3 slab(double kappaV, double L, double D, double step, const ModelParams& m, double l = 0.5)
{
    const GalaxyVolume v = test::homogeneousCube(64, l, float(kappaV), float(L), m);
    const RayMarcher rm(v, {.step = step});
    return rm.integrateSegment({-0.4 * D, 0.3, 0.2}, {1.0, 0.02, -0.01}, 0.0, D);
}

ModelParams modelWith(double eps)
{
    ModelParams m = test::fastModel();
    m.direct_emission = eps;
    m.star_color = {1.0f, 0.8f, 0.6f};
    return m;
}

} // namespace

TEST(Slab, MatchesTheAnalyticSolutionForAnyStep)
{
    const ModelParams m = modelWith(0.2);
    const double kappaV = 0.3, L = 2.0, D = 8.0, l = 0.5;
    const glm::dvec3 j = sourceTerm(m, kappaV, L, l);
    for (double step : {0.25, 1.0, 4.0}) {
        const glm::vec3 got = slab(kappaV, L, D, step, m, l);
        for (int c = 0; c < 3; ++c) {
            const double kappa = m.extinction_ratio[c] * kappaV;
            const double want = j[c] / kappa * (1.0 - std::exp(-kappa * D));
            EXPECT_NEAR(got[c], want, 1e-5 * want) << "step " << step << " channel " << c;
        }
    }
}

TEST(Slab, AtTheVoxelSizeLimitsMatchesTheAnalyticSolution)
{
    // The smallest and largest voxels a file may have (volume.h): the same optical depth per voxel, so the same
    // picture; 1e9 kpc voxels, outside the range, never finished.
    const ModelParams m = modelWith(0.2);
    for (double l : {kMinVoxelKpc, kMaxVoxelKpc}) {
        const double kappaV = 0.6 * 0.5 / l, L = 2.0, D = 16.0 * l;
        const glm::dvec3 j = sourceTerm(m, kappaV, L, l);
        const GalaxyVolume v = test::homogeneousCube(64, l, float(kappaV), float(L), m);
        const RayMarcher rm(v, {.step = 1.0});
        const glm::vec3 got = rm.integrateSegment(glm::dvec3(-0.4 * D, 0.6 * l, 0.4 * l), {1.0, 0.02, -0.01}, 0.0, D);
        for (int c = 0; c < 3; ++c) {
            const double kappa = m.extinction_ratio[c] * kappaV;
            const double want = j[c] / kappa * (1.0 - std::exp(-kappa * D));
            EXPECT_NEAR(got[c], want, 1e-4 * want) << "voxel " << l << " kpc, channel " << c;
        }
    }
}

TEST(Slab, WithoutDustIsEmissionTimesLength)
{
    const ModelParams m = modelWith(0.5);
    const double D = 8.0, l = 0.5;
    const glm::dvec3 j = sourceTerm(m, 0.0, 3.0, l);
    for (double step : {0.25, 1.0, 4.0}) {
        const glm::vec3 got = slab(0.0, 3.0, D, step, m, l);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], j[c] * D, 1e-5 * j[c] * D) << "step " << step;
    }
}

TEST(Slab, ExtremeOpticalDepthsHaveTheRightLimits)
{
    const ModelParams m = modelWith(0.3);
    const double D = 8.0, l = 0.5;
    // kappa D = 1e-8: L = j D (1 - kappa D / 2)
    {
        const double kappaV = 1e-8 / D;
        const glm::dvec3 j = sourceTerm(m, kappaV, 1.0, l);
        const glm::vec3 got = slab(kappaV, 1.0, D, 1.0, m, l);
        for (int c = 0; c < 3; ++c) {
            ASSERT_TRUE(std::isfinite(got[c]));
            EXPECT_NEAR(got[c], j[c] * D, 1e-5 * j[c] * D);
        }
    }
    // kappa D = 1e4: L = j / kappa (the slab is opaque), P clamped at tau_max.
    {
        const double kappaV = 1e4 / D;
        const glm::dvec3 j = sourceTerm(m, kappaV, 1.0, l);
        for (double step : {0.25, 1.0, 4.0}) {
            const glm::vec3 got = slab(kappaV, 1.0, D, step, m, l);
            for (int c = 0; c < 3; ++c) {
                ASSERT_TRUE(std::isfinite(got[c]));
                const double want = j[c] / (m.extinction_ratio[c] * kappaV);
                EXPECT_NEAR(got[c], want, 1e-5 * want) << "step " << step;
            }
        }
    }
}

TEST(Slab, AlbedoExtremesRenderFiniteAndOrdered)
{
    PTableOptions t;
    t.entries = 21;
    t.photons = 20000;
    for (double a : {1e-3, 1.0}) {
        ModelParams m = ModelParams::defaults(a, t);
        m.direct_emission = 0.0; // scattered light only
        const glm::vec3 got = slab(0.5, 1.0, 8.0, 1.0, m);
        for (int c = 0; c < 3; ++c) {
            EXPECT_TRUE(std::isfinite(got[c]));
            EXPECT_GT(got[c], 0.0f);
        }
        if (a == 1.0) {
            EXPECT_GT(got.z, got.x); // blue scatters more
        }
    }
}

TEST(Convergence, ErrorFallsWithTheStepAtSecondOrder)
{
    // A smooth Gaussian blob, marched along an oblique ray; reference at step 1/64.
    GalaxyVolume v = test::homogeneousCube(48, 0.25, 0.0f, 0.0f, modelWith(0.3));
    auto da = v.density->getAccessor();
    auto ia = v.illumination->getAccessor();
    for (int i = -24; i < 24; ++i)
        for (int j = -24; j < 24; ++j)
            for (int k = -24; k < 24; ++k) {
                const double r2 = (i * i + j * j + k * k) / 64.0;
                da.setValue({i, j, k}, float(2.0 * std::exp(-r2)));
                ia.setValue({i, j, k}, float(1.0 + std::exp(-r2 / 2.0)));
            }
    const glm::dvec3 o(-5.0, -0.37, 0.21), d(1.0, 0.13, 0.05);
    auto run = [&](double step) { return RayMarcher(v, {.step = step}).integrateSegment(o, d, 0.0, 10.0); };
    const glm::vec3 ref = run(1.0 / 64.0);
    std::vector<double> errs;
    for (double step : {2.0, 1.0, 0.5, 0.25}) {
        const glm::vec3 g = run(step);
        errs.push_back(std::abs(g.z - ref.z) / ref.z);
    }
    for (size_t i = 1; i < errs.size(); ++i) EXPECT_LT(errs[i], errs[i - 1]);
    const double order = std::log2(errs[0] / errs[3]) / 3.0;
    RecordProperty("observed_order", std::to_string(order));
    std::printf("convergence: relative errors %.3g %.3g %.3g %.3g for steps 2 1 0.5 0.25, order %.2f\n", errs[0],
                errs[1], errs[2], errs[3], order);
    EXPECT_GT(order, 1.5);
}

class SkipTest : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        SynthOptions o;
        o.resolution = 64;
        PTableOptions t;
        t.entries = 41;
        t.photons = 20000;
        sGalaxy = new SynthResult(synthesizeGalaxy(o, t));
    }
    static void TearDownTestSuite() { delete sGalaxy; }
    static SynthResult* sGalaxy;
};
SynthResult* SkipTest::sGalaxy = nullptr;

TEST_F(SkipTest, EmptySpaceSkippingGivesTheSameImage)
{
    const GalaxyVolume& v = sGalaxy->volume;
    for (CameraType type : {CameraType::Ortho, CameraType::Perspective, CameraType::Fisheye}) {
        CameraSpec s;
        s.type = type;
        s.width = s.height = 48;
        s.inclination_deg = 60.0;
        s.azimuth_deg = 20.0;
        const Camera cam(s, activeWorldBounds(v));
        const RayMarcher skip(v, {.step = 0.7, .skip_empty = true}), all(v, {.step = 0.7, .skip_empty = false});
        const ImageRGB a = skip.render(cam), b = all.render(cam);
        float peak = 0.0f, diff = 0.0f;
        for (size_t i = 0; i < a.data.size(); ++i) {
            peak = std::max(peak, b.data[i]);
            diff = std::max(diff, std::abs(a.data[i] - b.data[i]) / std::max(b.data[i], 1e-30f));
        }
        EXPECT_GT(peak, 0.0f);
        EXPECT_LT(diff, 1e-6f) << cameraTypeName(type);
        EXPECT_LT(skip.stats().samples, all.stats().samples) << cameraTypeName(type);
    }
}

TEST_F(SkipTest, EarlyTerminationStopsOpaqueRays)
{
    GalaxyVolume v = test::homogeneousCube(32, 0.5, 5.0f, 1.0f, modelWith(0.2));
    CameraSpec s;
    s.width = s.height = 8;
    const Camera cam(s, activeWorldBounds(v));
    const RayMarcher early(v, {.t_min = 1e-4}), full(v, {.t_min = 0.0});
    const ImageRGB a = early.render(cam), b = full.render(cam);
    EXPECT_LT(early.stats().samples, full.stats().samples / 2);
    EXPECT_EQ(early.stats().terminated_early, 64u);
    for (size_t i = 0; i < a.data.size(); ++i) EXPECT_NEAR(a.data[i], b.data[i], 2e-4 * b.data[i]);
}

TEST(RayMarcher, MissesAndEmptyVolumesAreBlack)
{
    const GalaxyVolume v = test::homogeneousCube(8, 1.0, 1.0f, 1.0f, modelWith(0.2));
    const RayMarcher rm(v);
    EXPECT_EQ(rm.trace({100, 0, 0}, {0, 0, -1}), glm::vec3(0.0f));
    const GalaxyVolume e = test::homogeneousCube(8, 1.0, 0.0f, 0.0f, modelWith(0.2));
    EXPECT_EQ(RayMarcher(e).trace({0, 0, 10}, {0, 0, -1}), glm::vec3(0.0f));
}

TEST(RayMarcher, RefusesBadSettings)
{
    const GalaxyVolume v = test::homogeneousCube(8, 1.0, 1.0f, 1.0f, modelWith(0.2));
    EXPECT_THROW(RayMarcher(v, {.step = 0.0}), InputError);
    EXPECT_THROW(RayMarcher(v, {.step = -1.0}), InputError);
    EXPECT_THROW(RayMarcher(v, {.t_min = 1.5}), InputError);
}

TEST(BakeEmission, EqualsTheSourceTermAtVoxelCentres)
{
    const ModelParams m = modelWith(0.3);
    const GalaxyVolume v = test::homogeneousCube(8, 0.5, 0.4f, 2.0f, m);
    const auto e = bakeEmission(v);
    const glm::dvec3 j = sourceTerm(m, 0.4, 2.0, 0.5);
    EXPECT_EQ(e->activeVoxelCount(), 512u);
    const openvdb::Vec3s got = e->tree().getValue({1, -2, 3});
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], j[c], 1e-5 * j[c]);
}
