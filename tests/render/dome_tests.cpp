// The domemaster fisheye (MODEL.md §9, the fulldome convention): exact pixel-to-direction mapping,
// the tilt, black outside the circle, and the alignment overlay.
#include "galaxy/core/error.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/dome_overlay.h"
#include "galaxy/render/raymarch.h"

#include "test_util.h"

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <cmath>

using namespace galaxy;

namespace {
using test::box;
const double kPi = 3.14159265358979323846;
double rad(double d) { return d * kPi / 180.0; }

// A domemaster at the origin facing +y (the front) with +z up: the audience's right is +x.
CameraSpec dome(int size, double tilt)
{
    CameraSpec s;
    s.type = CameraType::Fisheye;
    s.width = s.height = size;
    s.dome = true;
    s.dome_tilt_deg = tilt;
    s.explicit_pose = true;
    s.position = {0, 0, 0};
    s.look_at = {0, 5, 0};
    s.up_hint = {0, 0, 1};
    return s;
}
void expectDir(const CameraRay& r, const glm::dvec3& want, double tol = 1e-12)
{
    ASSERT_TRUE(r.valid);
    EXPECT_NEAR(glm::length(r.dir - glm::normalize(want)), 0.0, tol)
        << "got (" << r.dir.x << ", " << r.dir.y << ", " << r.dir.z << ")";
}
} // namespace

TEST(Domemaster, LevelDomeHasTheZenithAtTheCentreAndTheFrontAtTheBottom)
{
    const Camera c(dome(100, 0.0), box(-1, -1, -1, 1, 1, 1));
    expectDir(c.ray(50, 50), {0, 0, 1});   // centre: the zenith
    expectDir(c.ray(50, 100), {0, 1, 0});  // bottom rim: the front, on the horizon
    expectDir(c.ray(50, 0), {0, -1, 0});   // top rim: behind the audience
    expectDir(c.ray(100, 50), {1, 0, 0});  // right rim: the audience's right
    expectDir(c.ray(0, 50), {-1, 0, 0});
}

TEST(Domemaster, PixelToDirectionIsEquidistantAzimuthal)
{
    // Independent truth: for tilt tau the axis is cos(tau) z + sin(tau) y; a pixel at normalised
    // (u, v) (v up) looks theta = r * 90 degrees off the axis towards u * right + v * frameUp, with
    // right = +x and frameUp = sin(tau) z - cos(tau) y.
    for (double tilt : {0.0, 15.0, 30.0}) {
        const Camera c(dome(256, tilt), box(-1, -1, -1, 1, 1, 1));
        const double t = rad(tilt);
        const glm::dvec3 axis(0, std::sin(t), std::cos(t)), right(1, 0, 0), up(0, -std::cos(t), std::sin(t));
        for (double px : {3.5, 64.0, 128.0, 200.25, 255.0}) {
            for (double py : {10.0, 90.5, 128.0, 250.0}) {
                const double u = (2 * px - 256) / 256, v = (256 - 2 * py) / 256, r = std::hypot(u, v);
                if (r > 1.0) continue;
                const double theta = r * kPi / 2;
                const glm::dvec3 side = r > 0 ? (u * right + v * up) / r : glm::dvec3(0);
                expectDir(c.ray(px, py), std::cos(theta) * axis + std::sin(theta) * side, 1e-12);
            }
        }
    }
}

TEST(Domemaster, TiltLiftsTheFrontAboveTheBottomRim)
{
    // Tilt 15: the front (the horizon straight ahead) is 75 degrees from the centre, at the bottom.
    const Camera c(dome(180, 15.0), box(-1, -1, -1, 1, 1, 1));
    expectDir(c.ray(90, 90 + 90.0 * 75.0 / 90.0), {0, 1, 0}, 1e-12);
    // The bottom rim looks 15 degrees below the horizon; the top rim 15 degrees above it, behind.
    expectDir(c.ray(90, 180), {0, std::cos(rad(15)), -std::sin(rad(15))});
    expectDir(c.ray(90, 0), {0, -std::cos(rad(15)), std::sin(rad(15))});
    EXPECT_NEAR(glm::length(c.front() - glm::dvec3(0, 1, 0)), 0.0, 1e-15);
    EXPECT_NEAR(glm::length(c.zenith() - glm::dvec3(0, 0, 1)), 0.0, 1e-15);
}

TEST(Domemaster, TiltNinetyIsThePlainFisheye)
{
    CameraSpec plain = dome(64, 90.0);
    plain.dome = false;
    const Camera a(dome(64, 90.0), box(-1, -1, -1, 1, 1, 1)), b(plain, box(-1, -1, -1, 1, 1, 1));
    for (double p : {5.5, 20.0, 32.0, 50.5})
        EXPECT_NEAR(glm::length(a.ray(p, 64 - p).dir - b.ray(p, 64 - p).dir), 0.0, 1e-12);
}

TEST(Domemaster, RefusesATiltOutsideZeroToNinety)
{
    EXPECT_THROW(Camera(dome(16, -1.0), box(-1, -1, -1, 1, 1, 1)), InputError);
    EXPECT_THROW(Camera(dome(16, 91.0), box(-1, -1, -1, 1, 1, 1)), InputError);
}

TEST(Domemaster, CornersOutsideTheCircleRenderBlack)
{
    // Inside a glowing cube every valid ray sees light; the corners lie outside the circle.
    const GalaxyVolume vol = test::homogeneousCube(16, 1.0, 0.1f, 1.0f, test::fastModel());
    CameraSpec s = dome(32, 15.0);
    s.look_at = {0, 1, 0};
    const Camera cam(s, activeWorldBounds(vol));
    const ImageRGB img = RayMarcher(vol).render(cam);
    for (int y = 0; y < 32; ++y) {
        for (int x = 0; x < 32; ++x) {
            const double u = (x + 0.5 - 16) / 16, v = (16 - y - 0.5) / 16;
            const float* p = img.pixel(x, y);
            if (u * u + v * v > 1.0) {
                EXPECT_EQ(p[0], 0.0f);
                EXPECT_EQ(p[1], 0.0f);
                EXPECT_EQ(p[2], 0.0f);
            } else {
                EXPECT_GT(p[1], 0.0f) << x << " " << y;
            }
        }
    }
}

TEST(DomeOverlay, MarksTheFrontTheHorizonAndVeilsTheCorners)
{
    const Camera cam(dome(200, 15.0), box(-1, -1, -1, 1, 1, 1));
    const std::vector<float> o = domeOverlay(cam);
    auto px = [&](int x, int y) { return &o[(size_t(y) * 200 + x) * 4]; };
    // Corner: veiled, not opaque.
    EXPECT_GT(px(0, 0)[3], 0.0f);
    EXPECT_LT(px(0, 0)[3], 1.0f);
    // The front (75 degrees below the centre) is red.
    const float* f = px(100, int(100 + 100 * 75.0 / 90.0));
    EXPECT_EQ(f[0], 1.0f);
    EXPECT_EQ(f[1], 0.0f);
    EXPECT_EQ(f[3], 1.0f);
    // Where the overlay is cyan, the ray is on the horizon (elevation ~ 0).
    int horizon = 0;
    for (int y = 0; y < 200; ++y) {
        for (int x = 0; x < 200; ++x) {
            const float* p = px(x, y);
            if (p[0] == 0.0f && p[1] == 1.0f && p[2] == 1.0f) {
                ++horizon;
                EXPECT_LT(std::abs(cam.ray(x + 0.5, y + 0.5).dir.z), std::sin(rad(2.0)));
            }
        }
    }
    EXPECT_GT(horizon, 100);
    // The centre is clear of the horizon and the rings but carries the axis cross.
    EXPECT_EQ(px(100, 100)[3], 1.0f);
    EXPECT_THROW(domeOverlay(Camera(CameraSpec{}, box(-1, -1, -1, 1, 1, 1))), InputError);
}
