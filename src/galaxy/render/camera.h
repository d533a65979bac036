#pragma once
// Cameras of MODEL.md §9: ortho (parallel rays, as a telescope sees a distant galaxy), perspective
// and fisheye (equidistant azimuthal, 180 degrees by default).
//
// Orientation (all cameras): the camera frame is R = Rz(azimuth) * Rx(inclination) * Rz(roll)
// applied to the face-on frame (right = +x, up = +y, looking down -z). Inclination 0 is face-on;
// inclination 90 looks along +y at the disk edge-on, with +z up. Perspective and fisheye cameras sit
// at `distance` from the bounds' centre along the camera's back axis, looking at the centre.
//
// Face-on ortho with no azimuth and roll maps the image exactly onto the x-y extent of the bounds
// (voxel faces): image x = world x, row 0 = largest world y (the fit's view). Any other ortho view
// frames the projected bounds with square pixels, centred.
//
// Domemaster (fisheye with `dome = true`, the fulldome convention, MODEL.md §9): the view direction
// (position -> look-at, or the orbit's) is the *front* of the dome and the up vector its zenith. The
// fisheye axis is pitched up from the front by 90 - dome_tilt_deg, so the front lies at the bottom of
// the square frame, (90 - tilt) degrees from the centre, and image right is the audience's right
// (the frame is seen from inside the dome, not mirrored). Tilt 0: the axis is the zenith and the
// front is on the bottom rim (a level dome); tilt 15 (the default): a dome tilted 15 degrees forward,
// whose audience horizon is level with the world's; tilt 90 is the plain fisheye aimed at the target.
//
//   galaxy::CameraSpec s;
//   s.type = galaxy::CameraType::Fisheye; s.width = s.height = 2048;
//   s.dome = true; s.dome_tilt_deg = 15.0;
//   s.explicit_pose = true; s.position = {0, -30, 5}; s.look_at = {0, 0, 0};
#include "galaxy/core/bounds.h"
#include "shaders/camera.glsl.h"

#include <glm/vec3.hpp>
#include <glm/mat3x3.hpp>

#include <string>

namespace galaxy {

enum class CameraType { Ortho, Perspective, Fisheye };

CameraType parseCameraType(const std::string& s); ///< "ortho" | "perspective" | "fisheye"; InputError
std::string cameraTypeName(CameraType t);

struct CameraSpec {
    CameraType type = CameraType::Ortho;
    int width = 512, height = 512;
    double inclination_deg = 0.0, azimuth_deg = 0.0, roll_deg = 0.0;
    double distance = -1.0; ///< world units; < 0: 2.5 x the bounds' radius
    double fov_deg = -1.0;  ///< perspective vertical fov (default 45) or fisheye fov (default 180)
    /// Perspective/fisheye only: an explicit pose (fly cameras, camera paths) replacing the
    /// inclination/azimuth/distance orbit; roll still applies about the view axis.
    bool explicit_pose = false;
    glm::dvec3 position{0.0}, look_at{0.0}, up_hint{0.0, 0.0, 1.0};
    /// Fisheye only: domemaster orientation (see above); tilt in [0, 90] degrees.
    bool dome = false;
    double dome_tilt_deg = 15.0;
};

struct CameraRay {
    glm::dvec3 origin{0.0}, dir{0.0, 0.0, -1.0}; ///< dir is unit length
    bool valid = false;                          ///< false outside a fisheye's circle
};

class Camera {
public:
    /// Throws InputError for a bad spec (sizes, fov, distance, empty bounds).
    Camera(const CameraSpec& spec, const Bounds& bounds);

    /// Ray through the continuous pixel position (px, py); pixel centres are at i + 0.5.
    CameraRay ray(double px, double py) const;

    const CameraSpec& spec() const { return mSpec; }
    glm::dvec3 position() const { return mPosition; }
    glm::dvec3 forward() const { return -mBack; } ///< the fisheye's axis (a domemaster's, tilted)
    glm::dvec3 right() const { return mRight; }
    glm::dvec3 up() const { return mUp; }
    /// Ortho only: world extent covered by the image along right and up.
    double orthoWidth() const { return mOrthoW; }
    double orthoHeight() const { return mOrthoH; }
    /// Perspective: vertical fov; fisheye: full fov; radians (0 for ortho).
    double fovRadians() const;
    /// The view direction before a domemaster's pitch (the front of the dome); forward() otherwise.
    glm::dvec3 front() const { return mFront; }
    /// The up vector before a domemaster's pitch (the zenith of the dome); up() otherwise.
    glm::dvec3 zenith() const { return mZenith; }
    /// A one-line description for image metadata.
    std::string describe() const;
    /// The camera block of shaders/camera.glsl.h that ray() evaluates (and the GPU receives).
    const gxc::GxCamera& gxCamera() const { return mGx; }

private:
    CameraSpec mSpec;
    glm::dvec3 mCentre{0.0}, mPosition{0.0}, mRight{1, 0, 0}, mUp{0, 1, 0}, mBack{0, 0, 1};
    glm::dvec3 mFront{0, 0, -1}, mZenith{0, 1, 0};
    double mOrthoW = 1.0, mOrthoH = 1.0, mFov = 0.0, mDepth = 0.0;
    gxc::GxCamera mGx{};
    void buildBlock();
};

} // namespace galaxy
