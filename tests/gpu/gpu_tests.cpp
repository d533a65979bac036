// The GLSL renderer against the CPU reference, on Mesa's llvmpipe through EGL (no GPU, no display).
#include "galaxy/core/error.h"
#include "galaxy/gpu/display_pass.h"
#include "galaxy/gpu/gl_context.h"
#include "galaxy/gpu/gpu_renderer.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"
#include "test_util.h"

#include <epoxy/gl.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

using namespace galaxy;

namespace {

struct Diff {
    double relRms = 0.0, relMax = 0.0;
};

Diff compare(const ImageRGB& a, const ImageRGB& b)
{
    double peak = 0.0, se = 0.0, sr = 0.0, mx = 0.0;
    for (float v : b.data) peak = std::max(peak, double(v));
    for (size_t i = 0; i < a.data.size(); ++i) {
        const double d = double(a.data[i]) - b.data[i];
        se += d * d;
        sr += double(b.data[i]) * b.data[i];
        mx = std::max(mx, std::abs(d));
    }
    return {std::sqrt(se / std::max(sr, 1e-300)), mx / std::max(peak, 1e-300)};
}

class Gpu : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        sGl = std::make_unique<HeadlessGl>();
        SynthOptions o;
        o.resolution = 64;
        PTableOptions t;
        t.entries = 41;
        t.photons = 20000;
        sGalaxy = std::make_unique<SynthResult>(synthesizeGalaxy(o, t));
    }
    static void TearDownTestSuite()
    {
        sGalaxy.reset();
        sGl.reset();
    }
    static std::unique_ptr<HeadlessGl> sGl;
    static std::unique_ptr<SynthResult> sGalaxy;

    static Diff parity(CameraSpec s, double step = 1.0)
    {
        const GalaxyVolume& v = sGalaxy->volume;
        s.width = s.height = 128;
        const Camera cam(s, activeWorldBounds(v));
        GpuRenderer gpu(v, {.step = step});
        const ImageRGB g = gpu.render(cam);
        const ImageRGB c = RayMarcher(v, {.step = step}).render(cam);
        // Two black images would agree perfectly: the reference must show the galaxy.
        EXPECT_GT(*std::max_element(c.data.begin(), c.data.end()), 1e-6f) << "the CPU reference is black";
        EXPECT_GT(*std::max_element(g.data.begin(), g.data.end()), 1e-6f) << "the GPU image is black";
        return compare(g, c);
    }
};
std::unique_ptr<HeadlessGl> Gpu::sGl;
std::unique_ptr<SynthResult> Gpu::sGalaxy;

} // namespace

TEST_F(Gpu, ContextIsOpenGl43OrNewer)
{
    GLint major = 0, minor = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    glGetIntegerv(GL_MINOR_VERSION, &minor);
    std::printf("%s (OpenGL %d.%d)\n", sGl->description().c_str(), major, minor);
    EXPECT_TRUE(major > 4 || (major == 4 && minor >= 3)) << "OpenGL " << major << "." << minor;
    EXPECT_NE(sGl->description().find("OpenGL"), std::string::npos);
}

TEST_F(Gpu, OrthoFaceOnMatchesTheCpuReference)
{
    const Diff d = parity(CameraSpec{});
    RecordProperty("rel_rms", std::to_string(d.relRms));
    EXPECT_LT(d.relRms, 0.01);
    EXPECT_LT(d.relMax, 0.03);
}

TEST_F(Gpu, PerspectiveAtSixtyDegreesMatchesTheCpuReference)
{
    CameraSpec s;
    s.type = CameraType::Perspective;
    s.inclination_deg = 60.0;
    s.azimuth_deg = 25.0;
    const Diff d = parity(s, 0.7);
    RecordProperty("rel_rms", std::to_string(d.relRms));
    EXPECT_LT(d.relRms, 0.01);
    EXPECT_LT(d.relMax, 0.03);
}

TEST_F(Gpu, FisheyeMatchesTheCpuReference)
{
    CameraSpec s;
    s.type = CameraType::Fisheye;
    s.inclination_deg = 40.0;
    s.distance = 12.0; // inside the bounds' sphere: the dome sees the disk around it
    const Diff d = parity(s);
    RecordProperty("rel_rms", std::to_string(d.relRms));
    EXPECT_LT(d.relRms, 0.01);
    EXPECT_LT(d.relMax, 0.03);
}

TEST_F(Gpu, StarColourMapMatchesTheCpuReference)
{
    // A two-colour galaxy (red centre, blue disk): the GLSL viewer reads the map's Vec3f grid as the CPU does, as a
    // plane (what recon writes) and as the 3D map of earlier files.
    const auto colour = [](double x, double y) {
        const float t = float(std::clamp((std::hypot(x, y) - 2.0) / 4.0, 0.0, 1.0));
        return openvdb::Vec3s(1.3f - 0.5f * t, 1.0f, 0.6f + 0.8f * t);
    };
    for (bool planar : {true, false}) {
        SCOPED_TRACE(planar ? "plane" : "3D map");
        GalaxyVolume v = sGalaxy->volume;
        if (planar) setStarColorPlane(v, colour);
        else setStarColorMap(v, [&](const openvdb::Vec3d& p) { return colour(p.x(), p.y()); });
        CameraSpec s;
        s.type = CameraType::Perspective;
        s.inclination_deg = 60.0;
        s.width = s.height = 128;
        const Camera cam(s, activeWorldBounds(v));
        const Diff d = compare(GpuRenderer(v, {}).render(cam), RayMarcher(v).render(cam));
        RecordProperty(planar ? "rel_rms_plane" : "rel_rms_map", std::to_string(d.relRms));
        EXPECT_LT(d.relRms, 0.01);
        EXPECT_LT(d.relMax, 0.03);
    }
}

TEST_F(Gpu, HomogeneousSlabGivesTheAnalyticRadiance)
{
    // An ortho ray straight through a 32-voxel cube: L = j/kappa (1 - exp(-kappa D)) per channel.
    ModelParams m = test::fastModel();
    m.direct_emission = 0.25;
    const GalaxyVolume v = test::homogeneousCube(32, 0.5, 0.2f, 1.5f, m);
    CameraSpec s;
    s.width = s.height = 4;
    const Camera cam(s, activeWorldBounds(v));
    const ImageRGB g = GpuRenderer(v, {.step = 1.0, .t_min = 0.0}).render(cam);
    // The march box is the leaf-node bounds of the dilated topology (8-voxel blocks), so each ray's
    // steps are anchored on a voxel face and their midpoints fall on voxel faces: the trilinear samples
    // are the cube's values inside (31 steps), half of them on the cube's two faces (one step each),
    // 0 outside; the pixel centres sit 4 voxels or more inside the x-y faces. MODEL.md's segment rule
    // then gives, per channel, in closed form:
    //   L = j_h l phi(k_h l) + e^{-k_h l} j / k (1 - e^{-31 k l}) + e^{-k_h l - 31 k l} j_h l phi(k_h l).
    const double kV = 0.2, L = 1.5, l = 0.5;
    const auto phi = [](double x) { return x > 0 ? -std::expm1(-x) / x : 1.0; };
    for (int c = 0; c < 3; ++c) {
        const auto source = [&](double kappaV, double light) {
            const double P = m.p_table.lookup(m.albedo * m.extinction_ratio[c] * kappaV * l);
            return m.star_color[c] * light * (P + m.direct_emission) / l;
        };
        const double k = m.extinction_ratio[c] * kV, kh = 0.5 * k;
        const double j = source(kV, L), jh = source(0.5 * kV, 0.5 * L);
        const double face = jh * l * phi(kh * l);
        const double want = face + std::exp(-kh * l) * j / k * (1.0 - std::exp(-31.0 * k * l)) +
                            std::exp(-kh * l - 31.0 * k * l) * face;
        ASSERT_GT(want, 0.1);
        for (int p = 0; p < 16; ++p) EXPECT_NEAR(g.data[3 * p + c], want, 2e-5 * want) << "pixel " << p << " channel " << c;
    }
}

TEST_F(Gpu, EmptyVolumeIsBlack)
{
    GalaxyVolume v = test::homogeneousCube(8, 1.0, 0.0f, 0.0f, test::fastModel());
    v.illumination->tree().setValue({0, 0, 0}, 0.0f); // one active zero voxel, so there are bounds
    CameraSpec s;
    s.width = s.height = 8;
    const ImageRGB g = GpuRenderer(v, {}).render(Camera(s, activeWorldBounds(v)));
    for (float x : g.data) EXPECT_EQ(x, 0.0f);
}

TEST_F(Gpu, OversizedGridsAreAClearError)
{
    try {
        GpuRenderer(sGalaxy->volume, {}, 4096);
        FAIL() << "no error";
    } catch (const GpuError& e) {
        EXPECT_NE(std::string(e.what()).find("more than the shader storage block limit of 4096 bytes"), std::string::npos)
            << e.what();
    }
}

TEST_F(Gpu, DisplayTransformMatchesOcioOnTheCpu)
{
    ImageRGB img(16, 4);
    for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = float(i) / float(img.data.size()) * 1.2f;
    img.data[0] = 0.18f;
    DisplayOptions d;
    d.config = GALAXYVDB_OCIO_CONFIG_FILE;
    DisplayPass pass(d);
    const ImageRGB gpu = pass.apply(img, 0.5);
    ImageRGB cpu = img;
    d.exposure_stops = 0.5;
    applyDisplayTransform(cpu, d);
    for (size_t i = 0; i < cpu.data.size(); ++i) EXPECT_NEAR(gpu.data[i], cpu.data[i], 2e-4) << i;
}
