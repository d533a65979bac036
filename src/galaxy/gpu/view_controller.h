#pragma once
// The viewer's camera and settings as input changes them, without a window (tests drive it directly;
// gpu/viewer.cpp feeds it GLFW's events).
//
// Orbit mode: inclination/azimuth/distance about the centre of the bounds; drag turns, scroll zooms.
// Fly mode (F): a free position with yaw and pitch; drag looks around, W A S D Q E move, scroll sets
// the speed. [ ] halve/double the march step (1/16 .. 16 voxels), - = exposure -1/+1 stop, C cycles
// perspective, fisheye, ortho, R resets everything to the starting view.
//
//   galaxy::ViewController view(start, bounds, march.step, exposure);
//   view.drag(dx, dy);
//   if (view.takeChanged()) redraw(view.camera(), view.step());
#include "galaxy/render/camera.h"
#include "galaxy/core/bounds.h"

#include <glm/vec3.hpp>

namespace galaxy {

/// The keys the viewer knows (the window maps its key codes to these).
enum class ViewKey { Quit, StepDown, StepUp, ExposureDown, ExposureUp, ToggleFly, CycleCamera, Reset, Screenshot };

/// The fly-mode movement keys held during one frame.
struct FlyKeys {
    bool forward = false, back = false, right = false, left = false, up = false, down = false;
};

class ViewController {
public:
    /// What the window must do after a key besides redrawing.
    enum class Action { None, Quit, Screenshot };

    ViewController(const CameraSpec& start, const Bounds& bounds, double step, double exposureStops);

    Action key(ViewKey k);
    /// Scroll by dy notches: orbit zooms in by 0.9 a notch (out for dy < 0); fly: speed x 1.25 a notch.
    void scroll(double dy);
    /// A left-button drag by (dx, dy) pixels: orbit 0.3 degree a pixel (inclination clamped to +-180);
    /// fly: 0.005 radian a pixel (pitch clamped to +-1.55).
    void drag(double dx, double dy);
    /// Fly mode: moves by speed along the held keys (forward, right, world up); nothing in orbit mode.
    void fly(const FlyKeys& keys);

    /// The camera to render (the window sets width and height).
    CameraSpec camera() const;
    double step() const { return mStep; }
    double exposure() const { return mState.exposure; }
    bool flying() const { return mState.fly; }
    double flySpeed() const { return mState.speed; }
    /// True once after any change of the camera or the step (exposure alone needs no new frame).
    bool takeChanged();

private:
    struct State {
        CameraSpec spec;
        bool fly = false;
        glm::dvec3 pos{0.0};
        double yaw = 0.0, pitch = 0.0, speed = 1.0;
        double exposure = 0.0;
    };
    glm::dvec3 flyForward() const;
    void toggleFly();
    void cycleCamera();

    Bounds mBounds;
    State mState, mInitial;
    double mStep, mInitialStep;
    bool mChanged = false;
};

} // namespace galaxy
