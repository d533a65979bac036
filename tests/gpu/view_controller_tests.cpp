// The viewer's controls (galaxy/gpu/view_controller.h) driven without a window: what each drag, scroll
// and key does to the camera, checked against the camera conventions (orbit about the centre of the
// bounds at 2.5 x their radius by default; fly from where the orbit camera is).
#include "galaxy/gpu/view_controller.h"

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <cmath>

using namespace galaxy;

namespace {

// A 2 x 2 x 2 box about the origin: radius sqrt(3), default orbit distance 2.5 sqrt(3).
Bounds box()
{
    Bounds b;
    b.min = glm::dvec3(-1.0);
    b.max = glm::dvec3(1.0);
    b.empty = false;
    return b;
}

CameraSpec start()
{
    CameraSpec s;
    s.type = CameraType::Perspective;
    s.inclination_deg = 50.0;
    s.azimuth_deg = 10.0;
    return s;
}

double distanceFromCentre(const CameraSpec& s) { return glm::length(Camera(s, box()).position()); }

} // namespace

TEST(ViewController, OrbitDragTurnsAzimuthAndInclination)
{
    ViewController v(start(), box(), 1.0, 0.0);
    EXPECT_FALSE(v.takeChanged()); // nothing happened yet
    v.drag(10.0, -20.0);           // 0.3 degree a pixel; right turns the azimuth down, up raises the inclination
    EXPECT_TRUE(v.takeChanged());
    EXPECT_FALSE(v.takeChanged());
    EXPECT_DOUBLE_EQ(v.camera().azimuth_deg, 10.0 - 3.0);
    EXPECT_DOUBLE_EQ(v.camera().inclination_deg, 50.0 + 6.0);
    v.drag(0.0, -10000.0);
    EXPECT_DOUBLE_EQ(v.camera().inclination_deg, 180.0); // clamped
    EXPECT_TRUE(v.takeChanged());
    v.drag(0.0, 0.0);
    EXPECT_FALSE(v.takeChanged()); // no movement, no new frame
}

TEST(ViewController, ScrollZoomsTowardsTheCentre)
{
    ViewController v(start(), box(), 1.0, 0.0);
    const double d0 = 2.5 * std::sqrt(3.0);
    EXPECT_NEAR(distanceFromCentre(v.camera()), d0, 1e-9);
    v.scroll(1.0);
    EXPECT_NEAR(distanceFromCentre(v.camera()), 0.9 * d0, 1e-9);
    v.scroll(-2.0);
    EXPECT_NEAR(distanceFromCentre(v.camera()), d0 / 0.9, 1e-9);
    EXPECT_TRUE(v.takeChanged());
}

TEST(ViewController, FTogglesFlyFromWhereTheOrbitCameraIs)
{
    ViewController v(start(), box(), 1.0, 0.0);
    const Camera orbit(v.camera(), box());
    v.key(ViewKey::ToggleFly);
    EXPECT_TRUE(v.flying());
    const Camera fly(v.camera(), box());
    EXPECT_TRUE(v.camera().explicit_pose);
    EXPECT_NEAR(glm::length(fly.position() - orbit.position()), 0.0, 1e-9);
    EXPECT_NEAR(glm::dot(fly.forward(), orbit.forward()), 1.0, 1e-9);
    EXPECT_NEAR(v.flySpeed(), 0.01 * 2.0 * std::sqrt(3.0), 1e-12); // 1% of the box's diagonal a frame
    // W moves one speed along the view; scroll speeds up by 1.25 a notch without moving.
    v.fly({.forward = true});
    EXPECT_NEAR(glm::length(Camera(v.camera(), box()).position() - (orbit.position() + v.flySpeed() * orbit.forward())), 0.0, 1e-9);
    v.scroll(1.0);
    EXPECT_NEAR(v.flySpeed(), 1.25 * 0.02 * std::sqrt(3.0), 1e-12);
    v.key(ViewKey::ToggleFly);
    EXPECT_FALSE(v.flying());
    EXPECT_FALSE(v.camera().explicit_pose); // back to the orbit, as it was
    EXPECT_NEAR(glm::length(Camera(v.camera(), box()).position() - orbit.position()), 0.0, 1e-9);
}

TEST(ViewController, BracketsHalveAndDoubleTheStepWithinLimits)
{
    ViewController v(start(), box(), 1.0, 0.0);
    v.key(ViewKey::StepDown);
    EXPECT_DOUBLE_EQ(v.step(), 0.5);
    EXPECT_TRUE(v.takeChanged());
    v.key(ViewKey::StepUp);
    v.key(ViewKey::StepUp);
    EXPECT_DOUBLE_EQ(v.step(), 2.0);
    for (int i = 0; i < 10; ++i) v.key(ViewKey::StepUp);
    EXPECT_DOUBLE_EQ(v.step(), 16.0);
    for (int i = 0; i < 20; ++i) v.key(ViewKey::StepDown);
    EXPECT_DOUBLE_EQ(v.step(), 0.0625);
}

TEST(ViewController, ExposureKeysNeedNoNewFrame)
{
    ViewController v(start(), box(), 1.0, 0.5);
    v.key(ViewKey::ExposureUp);
    v.key(ViewKey::ExposureUp);
    v.key(ViewKey::ExposureDown);
    EXPECT_DOUBLE_EQ(v.exposure(), 1.5);
    EXPECT_FALSE(v.takeChanged());
}

TEST(ViewController, CCyclesTheCameraAndOrthoLeavesFly)
{
    ViewController v(start(), box(), 1.0, 0.0);
    v.key(ViewKey::ToggleFly);
    v.key(ViewKey::CycleCamera);
    EXPECT_EQ(v.camera().type, CameraType::Fisheye);
    EXPECT_TRUE(v.flying());
    v.key(ViewKey::CycleCamera);
    EXPECT_EQ(v.camera().type, CameraType::Ortho);
    EXPECT_FALSE(v.flying());
    v.key(ViewKey::CycleCamera);
    EXPECT_EQ(v.camera().type, CameraType::Perspective);
}

TEST(ViewController, RResetsTheViewTheStepAndTheExposure)
{
    ViewController v(start(), box(), 1.0, 0.0);
    v.drag(30.0, 40.0);
    v.scroll(3.0);
    v.key(ViewKey::StepUp);
    v.key(ViewKey::ExposureUp);
    v.key(ViewKey::ToggleFly);
    v.takeChanged();
    v.key(ViewKey::Reset);
    EXPECT_TRUE(v.takeChanged());
    EXPECT_FALSE(v.flying());
    EXPECT_DOUBLE_EQ(v.step(), 1.0);
    EXPECT_DOUBLE_EQ(v.exposure(), 0.0);
    EXPECT_DOUBLE_EQ(v.camera().azimuth_deg, 10.0);
    EXPECT_DOUBLE_EQ(v.camera().inclination_deg, 50.0);
    EXPECT_NEAR(distanceFromCentre(v.camera()), 2.5 * std::sqrt(3.0), 1e-9);
}

TEST(ViewController, EscapeQuitsAndPTakesAScreenshot)
{
    ViewController v(start(), box(), 1.0, 0.0);
    EXPECT_EQ(v.key(ViewKey::Quit), ViewController::Action::Quit);
    EXPECT_EQ(v.key(ViewKey::Screenshot), ViewController::Action::Screenshot);
    EXPECT_EQ(v.key(ViewKey::StepUp), ViewController::Action::None);
}
