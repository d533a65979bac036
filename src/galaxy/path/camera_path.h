#pragma once
// Camera paths: keyframed poses over time, one JSON format for every renderer of the project (the
// CPU fly-by `galaxyvdb flyby`, the GLSL viewer, the Blender add-on), plus named presets built from
// a galaxy's bounds.
//
// File format (world units = kpc, Z-up, the galaxy's frame; times in seconds):
//
//   {
//     "format": "galaxyvdb-camera-path", "version": 1,
//     "name": "orbit",                      optional
//     "loop": false,                        optional; true: the path is closed (the last keyframe
//                                           repeats the first) and interpolates smoothly across it
//     "keyframes": [
//       {"time": 0.0, "position": [0, -30, 17], "look_at": [0, 0, 0], "up": [0, 0, 1], "fov": 45},
//       {"time": 4.0, "position": [30, 0, 17],  "look_at": [0, 0, 0]},
//       ...
//     ]
//   }
//
// `time`, `position` and `look_at` are required; `up` defaults to [0, 0, 1] (it need not be unit or
// orthogonal to the view: it is orthogonalised against it), `fov` (degrees, the perspective vertical
// fov; a fly-by's domemaster keeps its own fixed fov) defaults to -1, "the camera's default". At least two keyframes,
// strictly increasing times, every number finite. Unknown keys are ignored (room for extensions).
//
// Interpolation: position and look_at follow centripetal Catmull-Rom splines (alpha = 0.5: no cusps
// or self-intersections within a segment, Yuksel et al. 2011) through the keyframes, parameterised by
// time within each segment, so evaluate(t_k) is exactly keyframe k; the end segments use reflected
// phantom points. up follows a uniform Catmull-Rom spline, normalised; fov a monotone cubic
// (Fritsch-Carlson), so it never overshoots between keyframes. Outside [t_first, t_last] the path
// holds its end poses (a loop wraps).
//
//   galaxy::CameraPath path = galaxy::loadCameraPath("fly.json");        // or makePresetPath(...)
//   galaxy::CameraSpec spec;  spec.type = galaxy::CameraType::Perspective;
//   galaxy::Camera cam(galaxy::cameraSpecAt(path, 2.5, spec), bounds);
#include "galaxy/render/camera.h"
#include "galaxy/core/bounds.h"

#include <glm/vec3.hpp>

#include <string>
#include <vector>

namespace galaxy {

struct CameraKey {
    double time = 0.0;
    glm::dvec3 position{0.0}, look_at{0.0}, up{0.0, 0.0, 1.0};
    double fov_deg = -1.0; ///< < 0: the camera's default
};

struct CameraPath {
    std::string name;
    bool loop = false;
    std::vector<CameraKey> keys;

    double startTime() const { return keys.empty() ? 0.0 : keys.front().time; }
    double endTime() const { return keys.empty() ? 0.0 : keys.back().time; }
    double duration() const { return endTime() - startTime(); }
};

/// Throws InputError (the message starts with `source`) unless the path has >= 2 keyframes, strictly
/// increasing finite times, finite vectors, a non-zero up and position != look_at at every keyframe,
/// and (loop) a last keyframe equal to the first in position, look_at and up.
void validateCameraPath(const CameraPath& path, const std::string& source = "camera path");

/// Reads a path file. Throws IoError for a missing or unreadable file and InputError, naming the
/// file, for bad JSON or a bad path (missing keys, wrong types, too few keyframes, non-increasing
/// times, NaN).
CameraPath loadCameraPath(const std::string& file);
/// Parses the JSON text of a path; `source` names it in errors.
CameraPath parseCameraPath(const std::string& text, const std::string& source);

/// The JSON text of a path (all keys written, round-trips exactly: numbers to 17 digits).
std::string cameraPathJson(const CameraPath& path);
/// Writes the path atomically (temp + rename). Throws IoError.
void saveCameraPath(const std::string& file, const CameraPath& path);

/// The interpolated pose at time t (see above).
CameraKey evaluateCameraPath(const CameraPath& path, double t);

/// `base` (camera type, size, dome settings, ...) with the explicit pose of the path at time t; a
/// keyframe fov >= 0 replaces base.fov_deg.
CameraSpec cameraSpecAt(const CameraPath& path, double t, const CameraSpec& base);

// ---- Presets ----

struct PresetOptions {
    double inclination_deg = 60.0; ///< orbit: the orbit's inclination (0 = above the pole)
    double duration_s = -1.0;      ///< < 0: the preset's own (orbit 24 s, approach 20 s, flythrough 16 s, dome-tour 40 s)
};

/// The elevation at which presets show their subject on a dome: the sweet spot of a tilted dome is about
/// 30-60 degrees above the front horizon, where the audience looks without craning.
inline constexpr double kDomeSubjectElevationDeg = 40.0;

/// The path re-aimed so that each keyframe's look_at (the subject) is seen `elevation_deg` above the
/// view direction, in the plane of the view and the keyframe's up: the new view direction F and up U
/// are the old direction D and its orthogonalised up P turned down by the elevation e (F = cos e D -
/// sin e P, U = sin e D + cos e P, so D = cos e F + sin e U), look_at = position + F |old look_at -
/// position|. On a domemaster the view direction is the front and up the zenith, so the subject sits
/// e above the front horizon; on a perspective frame e above the centre. 0 returns the path unchanged.
/// Throws InputError unless |elevation_deg| < 90.
CameraPath aimSubject(const CameraPath& path, double elevation_deg);

/// Names of the presets: orbit, approach, flythrough, dome-tour.
std::vector<std::string> presetNames();
bool isPresetName(const std::string& name);

/// A preset built from the galaxy's bounds (centre c; disk radius R = half the larger x-y extent;
/// everything scales with R, so the same preset frames any grid):
///  - orbit: a full turn at distance 2.5 x the bounds' half-diagonal (the render camera's default)
///    and `inclination_deg`, looking at c; a closed loop, always outside the bounds.
///  - approach: from 12 R away (inclination 50) in towards c, slowing down as it closes in
///    (geometric spacing), ending inside the disk at 0.4 R from c in the mid-plane, looking at c.
///  - flythrough: a straight pass from above the disk at one side to below it at the other, 30
///    degrees to the plane, crossing the mid-plane at 0.35 R from c, looking ahead along the track.
///  - dome-tour: a dome-friendly path: slow, level (up = +z, no roll), a half circle at 1.4 R from c,
///    descending from 0.6 R to 0.15 R above the plane, always looking at c (the galaxy stays at the
///    front of the dome).
/// Throws InputError for an unknown name (listing the presets) or empty bounds.
CameraPath makePresetPath(const std::string& name, const Bounds& bounds, const PresetOptions& opt = {});

} // namespace galaxy
