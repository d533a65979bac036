#include "galaxy/render/camera.h"

#include "galaxy/core/error.h"

#include <glm/trigonometric.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace galaxy {

CameraType parseCameraType(const std::string& s)
{
    if (s == "ortho") return CameraType::Ortho;
    if (s == "perspective") return CameraType::Perspective;
    if (s == "fisheye") return CameraType::Fisheye;
    throw InputError("unknown camera '" + s + "' (expected ortho, perspective or fisheye)");
}

std::string cameraTypeName(CameraType t)
{
    switch (t) {
    case CameraType::Ortho: return "ortho";
    case CameraType::Perspective: return "perspective";
    case CameraType::Fisheye: return "fisheye";
    }
    return "?";
}

namespace {
glm::dmat3 rotX(double a) { return glm::dmat3(1, 0, 0, 0, std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a)); }
glm::dmat3 rotZ(double a) { return glm::dmat3(std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1); }
} // namespace

Camera::Camera(const CameraSpec& spec, const Bounds& bounds) : mSpec(spec)
{
    if (spec.width < 1 || spec.height < 1 || spec.width > 65536 || spec.height > 65536) {
        throw InputError("image size must be 1..65536 pixels, got " + std::to_string(spec.width) + "x" +
                         std::to_string(spec.height));
    }
    for (double a : {spec.inclination_deg, spec.azimuth_deg, spec.roll_deg})
        if (!std::isfinite(a)) throw InputError("camera angles must be finite");
    if (bounds.empty) throw InputError("the volume has no active voxels: nothing to frame");

    const glm::dmat3 R = rotZ(glm::radians(spec.azimuth_deg)) * rotX(glm::radians(spec.inclination_deg)) * rotZ(glm::radians(spec.roll_deg));
    mRight = R * glm::dvec3(1, 0, 0);
    mUp = R * glm::dvec3(0, 1, 0);
    mBack = R * glm::dvec3(0, 0, 1);
    const glm::dvec3 sz = bounds.size();
    mCentre = bounds.centre();
    const double radius = 0.5 * glm::length(sz);

    if (spec.type == CameraType::Ortho) {
        const bool faceOn = spec.inclination_deg == 0.0 && spec.azimuth_deg == 0.0 && spec.roll_deg == 0.0;
        if (faceOn) {
            mOrthoW = sz.x;
            mOrthoH = sz.y;
        } else {
            // Frame the projected bounds with square pixels.
            double hw = 0.0, hh = 0.0;
            for (int k = 0; k < 8; ++k) {
                const glm::dvec3 p((k & 1) ? bounds.max.x : bounds.min.x, (k & 2) ? bounds.max.y : bounds.min.y,
                                   (k & 4) ? bounds.max.z : bounds.min.z);
                hw = std::max(hw, std::abs(glm::dot(p - mCentre, mRight)));
                hh = std::max(hh, std::abs(glm::dot(p - mCentre, mUp)));
            }
            const double aspect = double(spec.width) / spec.height;
            if (2 * hw / (2 * hh) > aspect) { mOrthoW = 2 * hw; mOrthoH = 2 * hw / aspect; }
            else { mOrthoH = 2 * hh; mOrthoW = 2 * hh * aspect; }
        }
        mDepth = radius + 1.0 * std::max(sz.z, 1e-6); // start every ray outside the bounds
        mPosition = mCentre + mBack * mDepth;
        buildBlock();
        return;
    }
    if (spec.explicit_pose) {
        const glm::dvec3 back = spec.position - spec.look_at;
        if (!(glm::length(back) > 0.0)) throw InputError("camera position and look-at point coincide");
        const glm::dvec3 b = glm::normalize(back);
        glm::dvec3 r = glm::cross(spec.up_hint, b);
        if (!(glm::length(r) > 1e-9)) r = glm::cross(std::abs(b.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0), b);
        r = glm::normalize(r);
        const glm::dvec3 u = glm::cross(b, r);
        const double cr = std::cos(glm::radians(spec.roll_deg)), sr = std::sin(glm::radians(spec.roll_deg));
        mBack = b;
        mRight = cr * r + sr * u;
        mUp = -sr * r + cr * u;
        mPosition = spec.position;
    } else {
        const double dist = spec.distance < 0.0 ? 2.5 * radius : spec.distance;
        if (!(dist > 0.0) || !std::isfinite(dist)) throw InputError("camera distance must be positive");
        mPosition = mCentre + mBack * dist;
    }
    if (spec.type == CameraType::Perspective) {
        mFov = spec.fov_deg < 0.0 ? 45.0 : spec.fov_deg;
        if (!(mFov > 0.0 && mFov < 180.0)) throw InputError("perspective fov must be in (0, 180) degrees");
    } else {
        mFov = spec.fov_deg < 0.0 ? 180.0 : spec.fov_deg;
        if (!(mFov > 0.0 && mFov <= 360.0)) throw InputError("fisheye fov must be in (0, 360] degrees");
    }
    mFront = -mBack;
    mZenith = mUp;
    if (spec.type == CameraType::Fisheye && spec.dome) {
        if (!(spec.dome_tilt_deg >= 0.0 && spec.dome_tilt_deg <= 90.0))
            throw InputError("dome tilt must be in [0, 90] degrees");
        // Pitch the axis up from the front by 90 - tilt about the right vector: the front goes to
        // the bottom of the frame, the zenith towards its top (MODEL.md §9, the fulldome convention).
        const double ct = std::cos(glm::radians(spec.dome_tilt_deg)), st = std::sin(glm::radians(spec.dome_tilt_deg));
        const glm::dvec3 f = mFront, u = mZenith;
        const glm::dvec3 axis = ct * u + st * f;
        mUp = st * u - ct * f;
        mBack = -axis;
    }
    buildBlock();
}

CameraRay Camera::ray(double px, double py) const
{
    CameraRay r;
    r.valid = gxc::gx_camera_ray(gxc::vec2(px, py), mGx, r.origin, r.dir); // shaders/camera.glsl.h, as the GPU
    return r;
}

void Camera::buildBlock()
{
    const double type = mSpec.type == CameraType::Ortho ? 0.0 : (mSpec.type == CameraType::Perspective ? 1.0 : 2.0);
    mGx.position_type = glm::dvec4(mPosition, type);
    mGx.right_fov = glm::dvec4(mRight, glm::radians(mFov));
    mGx.up_width = glm::dvec4(mUp, mOrthoW);
    mGx.back_height = glm::dvec4(mBack, mOrthoH);
    mGx.size = glm::dvec4(mSpec.width, mSpec.height, 0.0, 0.0);
}

double Camera::fovRadians() const { return glm::radians(mFov); }

std::string Camera::describe() const
{
    std::ostringstream os;
    os << cameraTypeName(mSpec.type) << " " << mSpec.width << "x" << mSpec.height << " inclination "
       << mSpec.inclination_deg << " azimuth " << mSpec.azimuth_deg << " roll " << mSpec.roll_deg;
    if (mSpec.type == CameraType::Ortho) {
        os << " extent " << mOrthoW << "x" << mOrthoH;
        return os.str();
    }
    os << " fov " << mFov << " position (" << mPosition.x << ", " << mPosition.y << ", " << mPosition.z << ")";
    if (mSpec.explicit_pose) {
        os << " look_at (" << mSpec.look_at.x << ", " << mSpec.look_at.y << ", " << mSpec.look_at.z << ") up ("
           << mSpec.up_hint.x << ", " << mSpec.up_hint.y << ", " << mSpec.up_hint.z << ")";
    }
    if (mSpec.type == CameraType::Fisheye && mSpec.dome) os << " domemaster tilt " << mSpec.dome_tilt_deg;
    return os.str();
}

} // namespace galaxy
