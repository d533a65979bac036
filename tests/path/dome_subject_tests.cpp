// Where a fly-by shows its subject: presets on a domemaster put what they look at in
// the dome's sweet spot, 30-60 degrees above the front horizon, and keep the galaxy inside the circle;
// aimSubject() puts a path's subject at any elevation. Checked geometrically (the subject projected into
// the domemaster frame, the projection checked against Camera::ray) and on rendered frames (the
// brightness centroid of small domemasters of the synthetic galaxy).
#include "galaxy/core/error.h"
#include "galaxy/path/camera_path.h"
#include "galaxy/path/flyby.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"

#include "test_util.h"

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>
#include <gtest/gtest.h>

#include <cmath>

using namespace galaxy;

namespace {
constexpr double kDeg = 180.0 / glm::pi<double>();
Bounds disk() { return test::box(-9.0, -11.0, -1.5, 11.0, 9.0, 3.5); }

CameraSpec domeSpec(int size = 512, double tilt = 15.0)
{
    CameraSpec s;
    s.type = CameraType::Fisheye;
    s.width = s.height = size;
    s.dome = true;
    s.dome_tilt_deg = tilt;
    return s;
}

// Degrees above the dome's front horizon (the plane of the front and the audience's right).
double elevationDeg(const Camera& cam, const glm::dvec3& p)
{
    return std::asin(std::clamp(glm::dot(glm::normalize(p - cam.position()), cam.zenith()), -1.0, 1.0)) * kDeg;
}

// The equidistant fisheye projection of p: pixel position and radius in units of the circle's radius.
glm::dvec3 project(const Camera& cam, const glm::dvec3& p)
{
    const glm::dvec3 d = glm::normalize(p - cam.position());
    const double theta = std::acos(std::clamp(glm::dot(d, cam.forward()), -1.0, 1.0));
    const double phi = std::atan2(glm::dot(d, cam.up()), glm::dot(d, cam.right()));
    const double r = theta / (0.5 * cam.fovRadians());
    const double half = 0.5 * cam.spec().width;
    return {half + r * half * std::cos(phi), half - r * half * std::sin(phi), r};
}
} // namespace

TEST(DomeSubject, ProjectionAgreesWithTheCameraRays)
{
    const Bounds b = disk();
    CameraSpec s = domeSpec();
    s.explicit_pose = true;
    s.position = {3, -30, 8};
    s.look_at = {0, 0, 0};
    const Camera cam(s, b);
    for (const glm::dvec3 p : {glm::dvec3(0, 0, 0), glm::dvec3(10, 0, 5), glm::dvec3(-7, 3, 20), glm::dvec3(2, -29, 8.5)}) {
        const glm::dvec3 px = project(cam, p);
        const CameraRay ray = cam.ray(px.x, px.y);
        ASSERT_TRUE(ray.valid);
        EXPECT_NEAR(glm::dot(ray.dir, glm::normalize(p - cam.position())), 1.0, 1e-9);
    }
}

TEST(DomeSubject, AimSubjectPutsTheLookAtPointAtTheElevation)
{
    const Bounds b = disk();
    for (const double e : {-20.0, 0.0, 30.0, 45.0, 60.0}) {
        for (const auto& name : presetNames()) {
            const CameraPath raw = makePresetPath(name, b), aimed = aimSubject(raw, e);
            for (const size_t k : {size_t(0), raw.keys.size() / 2, raw.keys.size() - 1}) {
                CameraSpec s = domeSpec();
                const Camera cam(cameraSpecAt(aimed, raw.keys[k].time, s), b);
                EXPECT_NEAR(elevationDeg(cam, raw.keys[k].look_at), e, 1e-6) << name << " key " << k;
                // Straight ahead: in the vertical plane of the front, not to a side.
                EXPECT_NEAR(glm::dot(glm::normalize(raw.keys[k].look_at - cam.position()), cam.right()), 0.0, 1e-9);
            }
        }
    }
    EXPECT_THROW(aimSubject(makePresetPath("orbit", b), 90.0), InputError);
    EXPECT_THROW(aimSubject(makePresetPath("orbit", b), std::nan("")), InputError);
}

TEST(DomeSubject, EveryPresetShowsItsSubjectInTheSweetSpotOfATiltedDome)
{
    const Bounds b = disk();
    const double e = defaultSubjectElevation(/*preset=*/true, /*domemaster=*/true);
    EXPECT_EQ(defaultSubjectElevation(true, false), 0.0);  // perspective: centred
    EXPECT_EQ(defaultSubjectElevation(false, true), 0.0);  // a path file: as written (path.json is saved aimed)
    for (const double tilt : {0.0, 15.0, 30.0}) {
        for (const auto& name : presetNames()) {
            const CameraPath raw = makePresetPath(name, b), aimed = aimSubject(raw, e);
            for (int i = 0; i <= 40; ++i) {
                const double t = raw.startTime() + raw.duration() * i / 40.0;
                const Camera cam(cameraSpecAt(aimed, t, domeSpec(512, tilt)), b);
                const glm::dvec3 subject = evaluateCameraPath(raw, t).look_at;
                const double el = elevationDeg(cam, subject);
                EXPECT_GE(el, 30.0) << name << " tilt " << tilt << " t " << t;
                EXPECT_LE(el, 60.0) << name << " tilt " << tilt << " t " << t;
                EXPECT_LT(project(cam, subject).z, 0.95) << name << " t " << t; // well inside the circle
            }
        }
    }
}

TEST(DomeSubject, OrbitAndDomeTourKeepTheWholeGalaxyInsideTheCircleAboveTheHorizon)
{
    const Bounds b = disk();
    const double e = defaultSubjectElevation(true, true);
    for (const std::string name : {"orbit", "dome-tour"}) {
        const CameraPath aimed = aimSubject(makePresetPath(name, b), e);
        for (int i = 0; i <= 40; ++i) {
            const double t = aimed.duration() * i / 40.0;
            const Camera cam(cameraSpecAt(aimed, t, domeSpec()), b);
            // The disk's rim (radius 10 about the centre, in the mid-plane) and the centre.
            for (int a = 0; a < 36; ++a) {
                const double phi = a * 10.0 / kDeg;
                const glm::dvec3 p = b.centre() + glm::dvec3(10.0 * std::cos(phi), 10.0 * std::sin(phi), 0.0);
                EXPECT_LT(project(cam, p).z, 1.0) << name << " t " << t << " rim " << a * 10;
                EXPECT_GT(elevationDeg(cam, p), 0.0) << name << " t " << t << " rim " << a * 10;
            }
        }
    }
}

TEST(DomeSubject, RenderedDomeTourFramesHaveTheirLightInTheSweetSpot)
{
    SynthOptions o;
    o.seed = 1;
    o.resolution = 48;
    const GalaxyVolume vol = synthesizeGalaxy(o, {.entries = 41, .photons = 20000}).volume;
    const Bounds b = activeWorldBounds(vol);
    const CameraPath aimed = aimSubject(makePresetPath("dome-tour", b), defaultSubjectElevation(true, true));
    const RayMarcher marcher(vol, MarchSettings{});
    for (const double f : {0.0, 0.5, 1.0}) {
        const Camera cam(cameraSpecAt(aimed, aimed.duration() * f, domeSpec(96)), b);
        const ImageRGB img = marcher.render(cam);
        // The light's centroid, as a direction: the mean of the pixels' ray directions weighted by luminance.
        glm::dvec3 sum(0.0);
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                const CameraRay r = cam.ray(x + 0.5, y + 0.5);
                const float* p = img.pixel(x, y);
                if (r.valid) sum += double(0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2]) * r.dir;
            }
        ASSERT_GT(glm::length(sum), 0.0);
        const double el = elevationDeg(cam, cam.position() + glm::normalize(sum));
        EXPECT_GE(el, 25.0) << "t fraction " << f;
        EXPECT_LE(el, 60.0) << "t fraction " << f;
    }
}
