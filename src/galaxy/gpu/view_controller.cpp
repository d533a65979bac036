#include "galaxy/gpu/view_controller.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>

namespace galaxy {

ViewController::ViewController(const CameraSpec& start, const Bounds& bounds, double step, double exposureStops)
    : mBounds(bounds), mStep(step), mInitialStep(step)
{
    mState.spec = start;
    mState.exposure = exposureStops;
    mInitial = mState;
}

glm::dvec3 ViewController::flyForward() const
{
    const State& s = mState;
    return {std::cos(s.pitch) * std::cos(s.yaw), std::cos(s.pitch) * std::sin(s.yaw), std::sin(s.pitch)};
}

CameraSpec ViewController::camera() const
{
    CameraSpec s = mState.spec;
    if (mState.fly && s.type != CameraType::Ortho) {
        s.explicit_pose = true;
        s.position = mState.pos;
        s.look_at = mState.pos + flyForward();
        s.up_hint = {0, 0, 1};
    }
    return s;
}

bool ViewController::takeChanged()
{
    const bool c = mChanged;
    mChanged = false;
    return c;
}

// Entering fly mode starts where the orbit camera is, looking where it looks.
void ViewController::toggleFly()
{
    if (!mState.fly) {
        const Camera c(camera(), mBounds);
        mState.pos = c.position();
        const glm::dvec3 f = c.forward();
        mState.yaw = std::atan2(f.y, f.x);
        mState.pitch = std::asin(std::clamp(f.z, -1.0, 1.0));
        mState.speed = 0.01 * glm::length(mBounds.size());
    }
    mState.fly = !mState.fly;
    if (mState.fly && mState.spec.type == CameraType::Ortho) mState.spec.type = CameraType::Perspective;
}

void ViewController::cycleCamera()
{
    CameraType& t = mState.spec.type;
    t = t == CameraType::Perspective ? CameraType::Fisheye : t == CameraType::Fisheye ? CameraType::Ortho : CameraType::Perspective;
    if (t == CameraType::Ortho) mState.fly = false;
}

ViewController::Action ViewController::key(ViewKey k)
{
    switch (k) {
    case ViewKey::Quit: return Action::Quit;
    case ViewKey::Screenshot: return Action::Screenshot;
    case ViewKey::ExposureDown: mState.exposure -= 1.0; return Action::None;
    case ViewKey::ExposureUp: mState.exposure += 1.0; return Action::None;
    case ViewKey::StepDown: mStep = std::max(0.0625, mStep / 2); break;
    case ViewKey::StepUp: mStep = std::min(16.0, mStep * 2); break;
    case ViewKey::ToggleFly: toggleFly(); break;
    case ViewKey::CycleCamera: cycleCamera(); break;
    case ViewKey::Reset:
        mState = mInitial;
        mStep = mInitialStep;
        break;
    }
    mChanged = true;
    return Action::None;
}

void ViewController::scroll(double dy)
{
    if (mState.fly) {
        mState.speed *= std::pow(1.25, dy);
        return;
    }
    if (mState.spec.distance < 0.0) { // the camera's default distance, made explicit
        const Camera c(camera(), mBounds);
        mState.spec.distance = glm::length(c.position() - mBounds.centre());
    }
    mState.spec.distance *= std::pow(0.9, dy);
    mChanged = true;
}

void ViewController::drag(double dx, double dy)
{
    if (dx == 0.0 && dy == 0.0) return;
    if (mState.fly) {
        mState.yaw -= 0.005 * dx;
        mState.pitch = std::clamp(mState.pitch - 0.005 * dy, -1.55, 1.55);
    } else {
        mState.spec.azimuth_deg -= 0.3 * dx;
        mState.spec.inclination_deg = std::clamp(mState.spec.inclination_deg - 0.3 * dy, -180.0, 180.0);
    }
    mChanged = true;
}

void ViewController::fly(const FlyKeys& keys)
{
    if (!mState.fly) return;
    const glm::dvec3 f = flyForward(), r = glm::normalize(glm::cross(f, glm::dvec3(0, 0, 1))), up(0, 0, 1);
    const glm::dvec3 move = (keys.forward ? f : glm::dvec3(0.0)) - (keys.back ? f : glm::dvec3(0.0)) +
                            (keys.right ? r : glm::dvec3(0.0)) - (keys.left ? r : glm::dvec3(0.0)) +
                            (keys.up ? up : glm::dvec3(0.0)) - (keys.down ? up : glm::dvec3(0.0));
    if (glm::length(move) > 0.0) {
        mState.pos += move * mState.speed;
        mChanged = true;
    }
}

} // namespace galaxy
