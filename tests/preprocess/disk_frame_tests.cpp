// DiskFrame: the picture <-> disk-axes convention of preprocess.h, against hand-worked points.
#include "galaxy/preprocess/disk_frame.h"

#include <gtest/gtest.h>

using namespace galaxy;

TEST(DiskFrame, AxesFollowThePositionAngleCounterClockwiseFromRight)
{
    // PA 0: the major axis is the picture's +x; v is up (rows decrease).
    const DiskFrame f0(100.0, 50.0, 0.0);
    EXPECT_NEAR(f0.toAxes(110.0, 50.0).x, 10.0, 1e-12);
    EXPECT_NEAR(f0.toAxes(110.0, 50.0).y, 0.0, 1e-12);
    EXPECT_NEAR(f0.toAxes(100.0, 40.0).y, 10.0, 1e-12);
    // PA 90: the major axis points up the picture, the point to the right is at v = -10.
    const DiskFrame f90(100.0, 50.0, 90.0);
    EXPECT_NEAR(f90.toAxes(100.0, 40.0).x, 10.0, 1e-12);
    EXPECT_NEAR(f90.toAxes(110.0, 50.0).y, -10.0, 1e-12);
    EXPECT_NEAR(f90.major().x, 0.0, 1e-15);
    EXPECT_NEAR(f90.major().y, -1.0, 1e-15);
    // PA 30: one step along major() is u = 1, v = 0.
    const DiskFrame f30(0.0, 0.0, 30.0);
    const glm::dvec2 a = f30.toAxes(f30.major().x, f30.major().y), b = f30.toAxes(f30.minorDown().x, f30.minorDown().y);
    EXPECT_NEAR(a.x, 1.0, 1e-12);
    EXPECT_NEAR(a.y, 0.0, 1e-12);
    EXPECT_NEAR(b.x, 0.0, 1e-12);
    EXPECT_NEAR(b.y, -1.0, 1e-12);
}

TEST(DiskFrame, PictureAndAxesAreInverse)
{
    const DiskFrame f(12.5, -3.0, 137.0);
    for (double u = -20.0; u <= 20.0; u += 7.3)
        for (double v = -9.0; v <= 9.0; v += 4.1) {
            const glm::dvec2 p = f.toPicture(u, v), back = f.toAxes(p.x, p.y);
            EXPECT_NEAR(back.x, u, 1e-12);
            EXPECT_NEAR(back.y, v, 1e-12);
        }
}

TEST(DiskFrame, RadiusIsTheSemiMajorAxisOfTheEllipseThroughThePoint)
{
    // The ellipse of semi-axes a and q a drawn as the geometry figure draws it: every point has radius a.
    const DiskFrame f(40.0, 60.0, 65.0);
    const double a = 17.0, q = 0.4;
    for (int k = 0; k < 36; ++k) {
        const double t = 2.0 * M_PI * k / 36.0;
        const glm::dvec2 p = glm::dvec2(f.cx, f.cy) + a * std::cos(t) * f.major() + q * a * std::sin(t) * f.minorDown();
        EXPECT_NEAR(f.radius(p.x, p.y, q), a, 1e-9) << "t " << t;
    }
}
