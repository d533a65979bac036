// Exact pixel-to-ray mappings of the cameras (MODEL.md §9).
#include "galaxy/core/error.h"
#include "galaxy/render/camera.h"

#include <glm/geometric.hpp>
#include "test_util.h"

#include <gtest/gtest.h>

#include <openvdb/math/Ray.h>
#include <openvdb/math/Coord.h>

#include <cmath>
#include <limits>
#include <random>

using namespace galaxy;

namespace {
using test::box;
double angleDeg(const glm::dvec3& a, const glm::dvec3& b)
{
    return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0)) * 180.0 / M_PI;
}
} // namespace

TEST(OrthoCamera, FaceOnMapsPixelsOntoTheXYExtent)
{
    CameraSpec s;
    s.width = 100;
    s.height = 50;
    const Camera c(s, box(-4, -1, -0.5, 6, 3, 0.5));
    // Pixel centre (i + 0.5, j + 0.5): x = xmin + (i + 0.5) * 10/100, y = ymax - (j + 0.5) * 4/50.
    for (auto [i, j] : {std::pair{0, 0}, {99, 49}, {37, 11}}) {
        const CameraRay r = c.ray(i + 0.5, j + 0.5);
        EXPECT_TRUE(r.valid);
        EXPECT_NEAR(r.origin.x, -4.0 + (i + 0.5) * 0.1, 1e-12);
        EXPECT_NEAR(r.origin.y, 3.0 - (j + 0.5) * 0.08, 1e-12);
        EXPECT_GT(r.origin.z, 0.5);
        EXPECT_EQ(r.dir, glm::dvec3(0, 0, -1));
    }
    // The image edges are the voxel faces.
    EXPECT_NEAR(c.ray(0, 0).origin.x, -4.0, 1e-12);
    EXPECT_NEAR(c.ray(100, 50).origin.y, -1.0, 1e-12);
}

TEST(OrthoCamera, InclinationTiltsTowardMinusY)
{
    CameraSpec s;
    s.inclination_deg = 60.0;
    const Camera c(s, box(-1, -1, -1, 1, 1, 1));
    EXPECT_NEAR(glm::length(c.forward() - glm::dvec3(0, std::sin(M_PI / 3), -std::cos(M_PI / 3))), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(c.right() - glm::dvec3(1, 0, 0)), 0.0, 1e-12);
    s.inclination_deg = 90.0;
    const Camera e(s, box(-1, -1, -1, 1, 1, 1));
    EXPECT_NEAR(glm::length(e.forward() - glm::dvec3(0, 1, 0)), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(e.up() - glm::dvec3(0, 0, 1)), 0.0, 1e-12);
}

TEST(OrthoCamera, InclinedFramesTheProjectedBoundsWithSquarePixels)
{
    CameraSpec s;
    s.width = 200;
    s.height = 100;
    s.inclination_deg = 90.0; // edge-on: sees x across and z up
    const Camera c(s, box(-10, -10, -1, 10, 10, 1));
    EXPECT_NEAR(c.orthoWidth(), 20.0, 1e-9);
    EXPECT_NEAR(c.orthoHeight(), 10.0, 1e-9);
}

TEST(OrthoCamera, AzimuthAndRollRotateTheFrame)
{
    CameraSpec s;
    s.azimuth_deg = 90.0;
    s.inclination_deg = 90.0;
    const Camera c(s, box(-1, -1, -1, 1, 1, 1));
    EXPECT_NEAR(glm::length(c.forward() - glm::dvec3(-1, 0, 0)), 0.0, 1e-12);
    s.azimuth_deg = 0.0;
    s.inclination_deg = 0.0;
    s.roll_deg = 90.0;
    const Camera r(s, box(-1, -1, -1, 1, 1, 1));
    EXPECT_NEAR(glm::length(r.right() - glm::dvec3(0, 1, 0)), 0.0, 1e-12);
}

TEST(PerspectiveCamera, SitsAtDistanceAndSpansTheFieldOfView)
{
    CameraSpec s;
    s.type = CameraType::Perspective;
    s.width = 64;
    s.height = 32;
    s.inclination_deg = 60.0;
    s.distance = 10.0;
    s.fov_deg = 40.0;
    const Camera c(s, box(-1, -1, -1, 3, 1, 1));
    const glm::dvec3 centre(1, 0, 0);
    EXPECT_NEAR(glm::length(c.position() - centre), 10.0, 1e-12);
    EXPECT_NEAR(glm::length(c.ray(32, 16).dir - glm::normalize(centre - c.position())), 0.0, 1e-12);
    EXPECT_NEAR(angleDeg(c.ray(32, 0).dir, c.forward()), 20.0, 1e-9);  // top edge: half the vertical fov
    EXPECT_NEAR(angleDeg(c.ray(32, 32).dir, c.forward()), 20.0, 1e-9);
    EXPECT_NEAR(std::tan(angleDeg(c.ray(64, 16).dir, c.forward()) * M_PI / 180.0), 2.0 * std::tan(20.0 * M_PI / 180.0), 1e-9);
}

TEST(FisheyeCamera, CentreLooksAlongTheAxisAndTheRimIsAtNinetyDegrees)
{
    CameraSpec s;
    s.type = CameraType::Fisheye;
    s.width = s.height = 101;
    s.inclination_deg = 30.0;
    const Camera c(s, box(-1, -1, -1, 1, 1, 1));
    EXPECT_NEAR(glm::length(c.ray(50.5, 50.5).dir - c.forward()), 0.0, 1e-12);
    EXPECT_NEAR(angleDeg(c.ray(101, 50.5).dir, c.forward()), 90.0, 1e-9);
    EXPECT_NEAR(angleDeg(c.ray(50.5, 0).dir, c.forward()), 90.0, 1e-9);
    EXPECT_NEAR(angleDeg(c.ray(50.5, 0).dir, c.up()), 0.0, 1e-9); // top of frame = up
    // Equidistant: angle proportional to radius.
    EXPECT_NEAR(angleDeg(c.ray(50.5 + 50.5 * 0.3, 50.5).dir, c.forward()), 27.0, 1e-9);
    EXPECT_FALSE(c.ray(0.5, 0.5).valid); // corners lie outside the circle
}

TEST(FisheyeCamera, FieldOfViewScalesTheRim)
{
    CameraSpec s;
    s.type = CameraType::Fisheye;
    s.width = s.height = 64;
    s.fov_deg = 220.0;
    const Camera c(s, box(-1, -1, -1, 1, 1, 1));
    EXPECT_NEAR(angleDeg(c.ray(64, 32).dir, c.forward()), 110.0, 1e-9);
}

TEST(Camera, RefusesBadSpecs)
{
    CameraSpec s;
    s.width = 0;
    EXPECT_THROW(Camera(s, box(0, 0, 0, 1, 1, 1)), InputError);
    s.width = 8;
    EXPECT_THROW(Camera(s, Bounds{}), InputError);
    s.type = CameraType::Perspective;
    s.fov_deg = 180.0;
    EXPECT_THROW(Camera(s, box(0, 0, 0, 1, 1, 1)), InputError);
    EXPECT_THROW(parseCameraType("pinhole"), InputError);
}

// The march interval both renderers take from camera.glsl.h, against OpenVDB's own slab clip (the function the CPU
// used before, an independent implementation): random rays through, past and along the faces of a box, and rays
// parallel to an axis inside and outside its slab.
TEST(MarchClip, AgreesWithOpenVdbRayClip)
{
    using IndexRay = openvdb::math::Ray<double>;
    const openvdb::CoordBBox box(openvdb::Coord(-8, -5, -3), openvdb::Coord(12, 9, 4));
    const glm::dvec3 bmin(-8, -5, -3), bmax(12, 9, 4);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(-30.0, 30.0);
    int hits = 0, misses = 0;
    for (int k = 0; k < 4000; ++k) {
        glm::dvec3 o(U(rng), U(rng), U(rng)), d(U(rng), U(rng), U(rng));
        if (k % 4 == 1) d[k % 3] = 0.0;          // parallel to a face
        if (k % 8 == 3) o = 0.5 * (bmin + bmax); // starts inside
        d = glm::normalize(d);
        IndexRay ray(openvdb::Vec3d(o.x, o.y, o.z), openvdb::Vec3d(d.x, d.y, d.z), 0.0, std::numeric_limits<double>::max());
        const bool vdbHit = ray.clip(box);
        double t0 = -1.0, t1 = -1.0;
        const bool hit = gxc::gx_clip(o, d, bmin, bmax, t0, t1);
        ASSERT_EQ(hit, vdbHit) << "ray " << k;
        if (!hit) { ++misses; continue; }
        ++hits;
        EXPECT_NEAR(t0, ray.t0(), 1e-12 * (1.0 + ray.t0())) << "ray " << k;
        EXPECT_NEAR(t1, ray.t1(), 1e-12 * (1.0 + ray.t1())) << "ray " << k;
    }
    EXPECT_GT(hits, 400);
    EXPECT_GT(misses, 400);
    // Midpoints: step k of length h from the entry.
    EXPECT_DOUBLE_EQ(gxc::gx_step_midpoint(2.0, 3.0, 0.5), 3.75);
}
