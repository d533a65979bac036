// Camera paths: interpolation through the keyframes, the JSON file format, and the presets built
// from the galaxy's bounds (galaxy/path/camera_path.h).
#include "galaxy/core/error.h"
#include "galaxy/path/camera_path.h"
#include "galaxy/path/flyby.h"

#include "test_util.h"

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

using namespace galaxy;

namespace {
using test::box;
// A disk-like box: 20 x 20 x 5 kpc, off the origin so that nothing relies on a centred galaxy.
Bounds disk() { return box(-9.0, -11.0, -1.5, 11.0, 9.0, 3.5); }
bool inside(const Bounds& b, const glm::dvec3& p)
{
    return p.x > b.min.x && p.x < b.max.x && p.y > b.min.y && p.y < b.max.y && p.z > b.min.z && p.z < b.max.z;
}

CameraPath zigzag()
{
    CameraPath p;
    p.name = "zigzag";
    const double t[] = {0.0, 0.7, 2.0, 2.5, 4.0};
    const glm::dvec3 pos[] = {{0, -10, 3}, {4, -7, 2}, {5, 1, 0.5}, {2, 4, -1}, {-3, 5, 2}};
    for (int k = 0; k < 5; ++k) {
        CameraKey key;
        key.time = t[k];
        key.position = pos[k];
        key.look_at = glm::dvec3(0.1 * k, 0.0, -0.2 * k);
        key.up = glm::normalize(glm::dvec3(0.1 * k, 0.0, 1.0));
        key.fov_deg = 30.0 + 10.0 * (k % 3);
        p.keys.push_back(key);
    }
    return p;
}
std::string writeText(const std::string& dir, const std::string& name, const std::string& text)
{
    const std::string f = dir + "/" + name;
    std::ofstream(f) << text;
    return f;
}
} // namespace

TEST(CameraPath, InterpolationPassesThroughTheKeyframes)
{
    const CameraPath p = zigzag();
    for (const CameraKey& k : p.keys) {
        const CameraKey e = evaluateCameraPath(p, k.time);
        EXPECT_EQ(e.position, k.position);
        EXPECT_EQ(e.look_at, k.look_at);
        EXPECT_NEAR(glm::length(e.up - glm::normalize(k.up)), 0.0, 1e-15);
        EXPECT_EQ(e.fov_deg, k.fov_deg);
        // ... and it is continuous there: just before and after are close.
        for (double dt : {-1e-7, 1e-7}) {
            const double t = std::clamp(k.time + dt, p.startTime(), p.endTime());
            EXPECT_NEAR(glm::length(evaluateCameraPath(p, t).position - k.position), 0.0, 1e-5);
        }
    }
}

TEST(CameraPath, EvenlySpacedCollinearKeysGiveTheStraightLine)
{
    // Catmull-Rom reproduces linear motion exactly: keys on a line at equal steps in space and time.
    CameraPath p;
    for (int k = 0; k < 4; ++k) {
        CameraKey key;
        key.time = 2.0 * k;
        key.position = glm::dvec3(1, 2, 3) + double(k) * glm::dvec3(3, -1, 0.5);
        key.look_at = key.position + glm::dvec3(0, 1, 0);
        p.keys.push_back(key);
    }
    for (double t = 0.0; t <= 6.0; t += 0.137) {
        const glm::dvec3 want = glm::dvec3(1, 2, 3) + (t / 2.0) * glm::dvec3(3, -1, 0.5);
        EXPECT_NEAR(glm::length(evaluateCameraPath(p, t).position - want), 0.0, 1e-12) << "t " << t;
    }
}

TEST(CameraPath, FovNeverOvershootsBetweenKeyframes)
{
    const CameraPath p = zigzag();
    for (size_t i = 0; i + 1 < p.keys.size(); ++i) {
        const double lo = std::min(p.keys[i].fov_deg, p.keys[i + 1].fov_deg);
        const double hi = std::max(p.keys[i].fov_deg, p.keys[i + 1].fov_deg);
        for (int s = 0; s <= 50; ++s) {
            const double t = p.keys[i].time + (p.keys[i + 1].time - p.keys[i].time) * s / 50.0;
            const double f = evaluateCameraPath(p, t).fov_deg;
            EXPECT_GE(f, lo - 1e-12);
            EXPECT_LE(f, hi + 1e-12);
        }
    }
}

TEST(CameraPath, HoldsTheEndPosesOutsideItsTimeRange)
{
    const CameraPath p = zigzag();
    EXPECT_EQ(evaluateCameraPath(p, -5.0).position, p.keys.front().position);
    EXPECT_EQ(evaluateCameraPath(p, 99.0).position, p.keys.back().position);
}

TEST(CameraPath, LoopWrapsAroundSmoothly)
{
    const CameraPath p = makePresetPath("orbit", disk());
    ASSERT_TRUE(p.loop);
    const double T = p.duration();
    EXPECT_NEAR(glm::length(evaluateCameraPath(p, 0.3 * T).position - evaluateCameraPath(p, 1.3 * T).position), 0.0, 1e-9);
    // The velocity is continuous across the seam: one-sided differences h apart agree to O(h) (a
    // kink would differ by O(1)); here |a| h / |v| is about 5e-4.
    const double h = 1e-4 * T;
    const glm::dvec3 vEnd = (evaluateCameraPath(p, T).position - evaluateCameraPath(p, T - h).position) / h;
    const glm::dvec3 vStart = (evaluateCameraPath(p, h).position - evaluateCameraPath(p, 0.0).position) / h;
    EXPECT_LT(glm::length(vEnd - vStart), 2e-3 * glm::length(vStart));
}

TEST(CameraPath, SpecAtTimeIsAnExplicitPose)
{
    const CameraPath p = zigzag();
    CameraSpec base;
    base.type = CameraType::Perspective;
    base.width = 64;
    const CameraSpec s = cameraSpecAt(p, 2.0, base);
    EXPECT_TRUE(s.explicit_pose);
    EXPECT_EQ(s.position, p.keys[2].position);
    EXPECT_EQ(s.look_at, p.keys[2].look_at);
    EXPECT_EQ(s.fov_deg, p.keys[2].fov_deg);
    EXPECT_EQ(s.width, 64);
    const Camera cam(s, disk());
    EXPECT_NEAR(glm::length(cam.forward() - glm::normalize(p.keys[2].look_at - p.keys[2].position)), 0.0, 1e-12);
}

TEST(CameraPathFile, RoundTripsExactly)
{
    const std::string dir = test::scratchDir("camera_path_roundtrip");
    for (const CameraPath& p : {zigzag(), makePresetPath("orbit", disk())}) {
        const std::string f = dir + "/" + p.name + ".json";
        saveCameraPath(f, p);
        const CameraPath q = loadCameraPath(f);
        EXPECT_EQ(q.name, p.name);
        EXPECT_EQ(q.loop, p.loop);
        ASSERT_EQ(q.keys.size(), p.keys.size());
        for (size_t i = 0; i < p.keys.size(); ++i) {
            EXPECT_EQ(q.keys[i].time, p.keys[i].time);
            EXPECT_EQ(q.keys[i].position, p.keys[i].position);
            EXPECT_EQ(q.keys[i].look_at, p.keys[i].look_at);
            EXPECT_EQ(q.keys[i].up, p.keys[i].up);
            EXPECT_EQ(q.keys[i].fov_deg, p.keys[i].fov_deg);
        }
        EXPECT_EQ(cameraPathJson(q), cameraPathJson(p));
    }
}

TEST(CameraPathFile, OptionalKeysTakeTheirDefaults)
{
    const CameraPath p = parseCameraPath(R"({"keyframes": [
        {"time": 0, "position": [0, -10, 0], "look_at": [0, 0, 0]},
        {"time": 1, "position": [0, -5, 0], "look_at": [0, 0, 0]}]})", "inline");
    EXPECT_EQ(p.keys[0].up, glm::dvec3(0, 0, 1));
    EXPECT_EQ(p.keys[1].fov_deg, -1.0);
    EXPECT_FALSE(p.loop);
}

TEST(CameraPathFile, RefusesBadFilesNamingThem)
{
    const std::string dir = test::scratchDir("camera_path_bad");
    const std::string two = R"({"time": 0, "position": [0, -10, 0], "look_at": [0, 0, 0]},
                               {"time": 1, "position": [0, -5, 0], "look_at": [0, 0, 0]})";
    const struct { const char* name; std::string text, want; } cases[] = {
        {"syntax.json", "{\"keyframes\": [", "bad JSON"},
        {"nan.json", R"({"keyframes": [{"time": NaN, "position": [0, 1, 0], "look_at": [0, 0, 0]}]})", "bad JSON"},
        {"null.json", R"({"keyframes": [{"time": null, "position": [0, 1, 0], "look_at": [0, 0, 0]}, {"time": 1, "position": [0, 1, 0], "look_at": [0, 0, 0]}]})",
         "'time' must be a number"},
        {"inf.json", R"({"keyframes": [{"time": 0, "position": [0, 1e999, 0], "look_at": [0, 0, 0]}, {"time": 1, "position": [0, 1, 0], "look_at": [0, 0, 0]}]})",
         "bad JSON"},
        {"nokeys.json", R"({"name": "x"})", "missing key 'keyframes'"},
        {"nopos.json", R"({"keyframes": [{"time": 0, "look_at": [0, 0, 0]}, {"time": 1, "position": [0, 1, 0], "look_at": [0, 0, 0]}]})",
         "keyframe 0: missing key 'position'"},
        {"one.json", R"({"keyframes": [{"time": 0, "position": [0, 1, 0], "look_at": [0, 0, 0]}]})", "at least 2 keyframes, got 1"},
        {"order.json", R"({"keyframes": [{"time": 1, "position": [0, 1, 0], "look_at": [0, 0, 0]}, {"time": 1, "position": [0, 2, 0], "look_at": [0, 0, 0]}]})",
         "keyframe 1: times must increase strictly"},
        {"vec.json", R"({"keyframes": [{"time": 0, "position": [0, 1], "look_at": [0, 0, 0]}, {"time": 1, "position": [0, 2, 0], "look_at": [0, 0, 0]}]})",
         "'position' must be an array of 3 numbers"},
        {"format.json", "{\"format\": \"other\", \"keyframes\": [" + two + "]}", "format must be"},
        {"loop.json", "{\"loop\": true, \"keyframes\": [" + two + "]}", "last keyframe must repeat the first"},
    };
    for (const auto& c : cases) {
        const std::string f = writeText(dir, c.name, c.text);
        try {
            loadCameraPath(f);
            ADD_FAILURE() << c.name << ": no error";
        } catch (const InputError& e) {
            const std::string msg = e.what();
            EXPECT_NE(msg.find(f), std::string::npos) << msg;
            EXPECT_NE(msg.find(c.want), std::string::npos) << c.name << ": " << msg;
        }
    }
    EXPECT_THROW(loadCameraPath(dir + "/missing.json"), IoError);
}

TEST(CameraPathPreset, OrbitStaysOutsideTheBoundsLookingAtTheCentre)
{
    const Bounds b = disk();
    PresetOptions opt;
    opt.inclination_deg = 75.0;
    const CameraPath p = makePresetPath("orbit", b, opt);
    const glm::dvec3 c = b.centre();
    const double R = 10.0, d = 2.45 * R;
    // Framed at a sensible size: the disk's width 2R subtends 2 atan(R / d), within a square 45 degree frame and
    // more than half of a 16:9 one (its horizontal fov is 2 atan(tan(22.5) 16 / 9) = 72.9 degrees).
    const double width = 2.0 * std::atan(R / d) * 180.0 / M_PI, wide = 2.0 * std::atan(std::tan(M_PI / 8.0) * 16.0 / 9.0) * 180.0 / M_PI;
    EXPECT_LT(width, 45.0);
    EXPECT_GT(width / wide, 0.6);
    for (int s = 0; s <= 1000; ++s) {
        const CameraKey k = evaluateCameraPath(p, p.duration() * s / 1000.0);
        EXPECT_FALSE(inside(b, k.position));
        EXPECT_NEAR(glm::length(k.position - c) / d, 1.0, 2e-3); // on the circle
        EXPECT_NEAR(std::acos((k.position - c).z / glm::length(k.position - c)) * 180.0 / M_PI, 75.0, 0.2);
        EXPECT_EQ(k.look_at, c);
    }
    // A full turn: the azimuth of the position sweeps 360 degrees.
    double turned = 0.0, prev = std::atan2(p.keys[0].position.y - c.y, p.keys[0].position.x - c.x);
    for (int s = 1; s <= 1000; ++s) {
        const glm::dvec3 q = evaluateCameraPath(p, p.duration() * s / 1000.0).position - c;
        const double a = std::atan2(q.y, q.x);
        turned += std::remainder(a - prev, 2.0 * M_PI);
        prev = a;
    }
    EXPECT_NEAR(std::abs(turned), 2.0 * M_PI, 1e-9);
}

TEST(CameraPathPreset, FlythroughDivesThroughTheDiskAndLevelsOutUnderIt)
{
    const Bounds b = disk();
    const CameraPath p = makePresetPath("flythrough", b);
    const glm::dvec3 c = b.centre();
    const double R = 10.0;
    EXPECT_FALSE(inside(b, p.keys.front().position));
    EXPECT_GT(p.keys.front().position.z - c.z, 0.9 * R); // from high above
    // It ends under the disk's inner half, not beyond its edge or far below it (where nothing is lit).
    const glm::dvec3 end = p.keys.back().position;
    EXPECT_LT(glm::length(glm::dvec2(end.x - c.x, end.y - c.y)), 0.7 * R);
    EXPECT_LT(end.z - c.z, -0.15 * R);
    EXPECT_GT(end.z - c.z, -0.3 * R);
    int crossings = 0;
    glm::dvec3 prev = evaluateCameraPath(p, 0.0).position;
    for (int s = 1; s <= 1999; ++s) { // an odd count: no sample falls exactly on the crossing
        const glm::dvec3 q = evaluateCameraPath(p, p.duration() * s / 1999.0).position;
        if ((prev.z - c.z) * (q.z - c.z) <= 0.0 && prev.z != q.z) {
            ++crossings;
            const glm::dvec3 x = prev + (q - prev) * ((c.z - prev.z) / (q.z - prev.z));
            EXPECT_TRUE(inside(b, x)) << x.x << " " << x.y;
            EXPECT_LT(glm::length(glm::dvec2(x.x - c.x, x.y - c.y)), 0.5 * R); // well inside the disk
        }
        prev = q;
    }
    EXPECT_EQ(crossings, 1);
}

TEST(CameraPathPreset, ApproachComesFromFarAwayToAboveTheDisk)
{
    // It ends over the disk's inner part, above the dust and the stars (outside the bounds' slab), looking at the
    // centre: before, it ended in the mid-plane inside the dust, on an all-brown frame.
    const Bounds b = disk();
    const CameraPath p = makePresetPath("approach", b);
    const glm::dvec3 c = b.centre();
    const double R = 10.0;
    EXPECT_GT(glm::length(p.keys.front().position - c), 10.0 * R); // 12 R
    const glm::dvec3 end = p.keys.back().position;
    EXPECT_LT(glm::length(glm::dvec2(end.x - c.x, end.y - c.y)), 0.8 * R);
    EXPECT_GT(end.z, b.max.z);
    EXPECT_EQ(p.keys.back().look_at, c);
    double prevDist = 1e300;
    for (int s = 0; s <= 500; ++s) {
        const double d = glm::length(evaluateCameraPath(p, p.duration() * s / 500.0).position - c);
        EXPECT_LT(d, prevDist + 1e-9); // always closing in
        prevDist = d;
    }
}

TEST(CameraPathPreset, DomeTourIsLevelAndKeepsTheGalaxyInFront)
{
    const Bounds b = disk();
    const CameraPath p = makePresetPath("dome-tour", b);
    const glm::dvec3 c = b.centre();
    for (int s = 0; s <= 500; ++s) {
        const CameraKey k = evaluateCameraPath(p, p.duration() * s / 500.0);
        EXPECT_NEAR(glm::length(k.up - glm::dvec3(0, 0, 1)), 0.0, 1e-12); // no roll
        EXPECT_EQ(k.look_at, c);
        EXPECT_GT(glm::length(glm::dvec2(k.position.x - c.x, k.position.y - c.y)), 1.3 * 10.0); // outside the disk
        EXPECT_GT(k.position.z, c.z);
    }
    EXPECT_GE(p.duration(), 30.0); // slow
}

TEST(CameraPathPreset, ScalesWithTheBounds)
{
    const Bounds a = box(-1, -1, -0.25, 1, 1, 0.25), b = box(-3, -3, -0.75, 3, 3, 0.75);
    for (const auto& name : presetNames()) {
        const CameraPath pa = makePresetPath(name, a), pb = makePresetPath(name, b);
        ASSERT_EQ(pa.keys.size(), pb.keys.size());
        for (size_t i = 0; i < pa.keys.size(); ++i) {
            EXPECT_NEAR(glm::length(3.0 * pa.keys[i].position - pb.keys[i].position), 0.0, 1e-9) << name;
            EXPECT_EQ(pa.keys[i].time, pb.keys[i].time);
        }
    }
}

TEST(CameraPathPreset, UnknownNameListsThePresets)
{
    try {
        makePresetPath("spiral", disk());
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("orbit, approach, flythrough, dome-tour"), std::string::npos) << e.what();
    }
    EXPECT_THROW(makePresetPath("orbit", Bounds{}), InputError);
}

TEST(FlybyFrames, TimesSpreadOverThePathAndLoopsDoNotRepeatTheEnd)
{
    CameraPath open = zigzag();
    EXPECT_EQ(flybyFrameTime(open, 1, 5, 0.0), 0.0);
    EXPECT_EQ(flybyFrameTime(open, 5, 5, 0.0), 4.0);
    EXPECT_EQ(flybyFrameTime(open, 3, 5, 0.0), 2.0);
    EXPECT_EQ(flybyFrameTime(open, 3, 5, 24.0), 2.0 / 24.0);
    EXPECT_EQ(flybyFrameCount(open, 2.0), 9);
    const CameraPath loop = makePresetPath("orbit", disk(), {60.0, 8.0});
    EXPECT_EQ(flybyFrameTime(loop, 5, 8, 0.0), 4.0);
    EXPECT_EQ(flybyFrameCount(loop, 3.0), 24);
    EXPECT_EQ(flybyFrameName(7), "frame_00007.exr");
    EXPECT_THROW(flybyFrameTime(open, 6, 5, 0.0), InputError);
}
