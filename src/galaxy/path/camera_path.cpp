#include "galaxy/path/camera_path.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace galaxy {

namespace {

using json = nlohmann::json;

const char* kFormat = "galaxyvdb-camera-path";

bool finite3(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// ---- Splines ----

// One segment P1 -> P2 of a Catmull-Rom spline with knot exponent alpha (0 uniform, 0.5 centripetal),
// u in [0, 1] (Barry-Goldman's pyramidal form). Coincident neighbours are replaced by reflected
// phantom points, so the knot intervals never vanish.
glm::dvec3 catmullRom(glm::dvec3 p0, const glm::dvec3& p1, const glm::dvec3& p2, glm::dvec3 p3, double u, double alpha)
{
    const double l12 = glm::length(p2 - p1);
    if (!(l12 > 0.0)) return p1;
    if (!(glm::length(p1 - p0) > 1e-12 * l12)) p0 = 2.0 * p1 - p2;
    if (!(glm::length(p3 - p2) > 1e-12 * l12)) p3 = 2.0 * p2 - p1;
    if (u <= 0.0) return p1;
    if (u >= 1.0) return p2;
    const double t0 = 0.0;
    const double t1 = t0 + std::pow(glm::length(p1 - p0), alpha);
    const double t2 = t1 + std::pow(l12, alpha);
    const double t3 = t2 + std::pow(glm::length(p3 - p2), alpha);
    const double t = t1 + u * (t2 - t1);
    const glm::dvec3 a1 = ((t1 - t) * p0 + (t - t0) * p1) / (t1 - t0);
    const glm::dvec3 a2 = ((t2 - t) * p1 + (t - t1) * p2) / (t2 - t1);
    const glm::dvec3 a3 = ((t3 - t) * p2 + (t - t2) * p3) / (t3 - t2);
    const glm::dvec3 b1 = ((t2 - t) * a1 + (t - t0) * a2) / (t2 - t0);
    const glm::dvec3 b2 = ((t3 - t) * a2 + (t - t1) * a3) / (t3 - t1);
    return ((t2 - t) * b1 + (t - t1) * b2) / (t2 - t1);
}

// Monotone cubic Hermite (Fritsch-Carlson) tangent at keyframe k of the fov curve.
double fovTangent(const std::vector<CameraKey>& k, size_t i)
{
    const size_t n = k.size();
    auto secant = [&](size_t a) { return (k[a + 1].fov_deg - k[a].fov_deg) / (k[a + 1].time - k[a].time); };
    if (i == 0) return secant(0);
    if (i == n - 1) return secant(n - 2);
    const double d0 = secant(i - 1), d1 = secant(i);
    if (d0 * d1 <= 0.0) return 0.0;
    // The mean of the neighbouring secants, clamped to three times either (Fritsch-Carlson's condition
    // alpha, beta <= 3), keeps each piece monotone between keyframes.
    const double m = 0.5 * (d0 + d1);
    return std::copysign(std::min({std::abs(m), 3.0 * std::abs(d0), 3.0 * std::abs(d1)}), m);
}

// ---- JSON ----

[[noreturn]] void bad(const std::string& source, const std::string& what) { throw InputError(source + ": " + what); }

glm::dvec3 vec3At(const json& j, const char* key, const std::string& where, const std::string& source)
{
    const json& v = j.at(key);
    if (!v.is_array() || v.size() != 3) bad(source, where + ": '" + key + "' must be an array of 3 numbers");
    glm::dvec3 r;
    for (int c = 0; c < 3; ++c) {
        if (!v[c].is_number()) bad(source, where + ": '" + key + "' must be an array of 3 numbers");
        r[c] = v[c].get<double>();
    }
    return r;
}

double numberAt(const json& j, const char* key, const std::string& where, const std::string& source)
{
    const json& v = j.at(key);
    // nlohmann parses NaN/Infinity literals as errors; null is what dump() writes for them.
    if (!v.is_number()) bad(source, where + ": '" + key + "' must be a number");
    return v.get<double>();
}

nlohmann::ordered_json vecJson(const glm::dvec3& v) { return nlohmann::ordered_json::array({v.x, v.y, v.z}); }

} // namespace

constexpr double kMaxPathCoordinate = 1e9;

void validateCameraPath(const CameraPath& path, const std::string& source)
{
    const auto& k = path.keys;
    if (k.size() < 2) bad(source, "a camera path needs at least 2 keyframes, got " + std::to_string(k.size()));
    int withFov = 0;
    for (size_t i = 0; i < k.size(); ++i) {
        const std::string where = "keyframe " + std::to_string(i);
        if (!std::isfinite(k[i].time)) bad(source, where + ": time is not finite");
        if (!finite3(k[i].position) || !finite3(k[i].look_at) || !finite3(k[i].up) || std::isnan(k[i].fov_deg))
            bad(source, where + ": position, look_at, up and fov must be finite");
        // A galaxy is tens of kpc; beyond 1e9 kpc (a million Mpc) the interpolation's and the camera's arithmetic
        // lose the galaxy entirely (a 1e308 keyframe rendered black frames and said nothing); a day is the longest time.
        for (const glm::dvec3* v : {&k[i].position, &k[i].look_at})
            if (std::max({std::abs(v->x), std::abs(v->y), std::abs(v->z)}) > kMaxPathCoordinate) {
                std::ostringstream os;
                os << where << ": " << (v == &k[i].position ? "position" : "look_at") << " (" << v->x << ", " << v->y << ", " << v->z
                   << ") is beyond " << kMaxPathCoordinate << " kpc from the origin";
                bad(source, os.str());
            }
        if (std::abs(k[i].time) > 86400.0) bad(source, where + ": time beyond a day (86400 s)");
        if (i > 0 && !(k[i].time > k[i - 1].time)) {
            std::ostringstream os;
            os << where << ": times must increase strictly (" << k[i - 1].time << " then " << k[i].time << ")";
            bad(source, os.str());
        }
        if (!(glm::length(k[i].up) > 0.0)) bad(source, where + ": up must not be zero");
        if (!(glm::length(k[i].position - k[i].look_at) > 0.0)) bad(source, where + ": position and look_at coincide");
        if (k[i].fov_deg >= 0.0) {
            ++withFov;
            if (!(k[i].fov_deg > 0.0 && k[i].fov_deg <= 360.0)) bad(source, where + ": fov must be in (0, 360] degrees");
        }
    }
    if (withFov != 0 && withFov != int(k.size())) bad(source, "give fov at every keyframe or at none");
    if (path.loop && (k.front().position != k.back().position || k.front().look_at != k.back().look_at ||
                      k.front().up != k.back().up)) {
        bad(source, "a loop's last keyframe must repeat the first (position, look_at, up)");
    }
}

CameraPath parseCameraPath(const std::string& text, const std::string& source)
{
    json j;
    try {
        j = json::parse(text);
    } catch (const json::exception& e) { // syntax errors, and numbers beyond double's range
        bad(source, std::string("bad JSON: ") + e.what());
    }
    if (!j.is_object()) bad(source, "a camera path must be a JSON object");
    if (j.contains("format") && j["format"] != kFormat) bad(source, std::string("format must be '") + kFormat + "'");
    if (j.contains("version") && !(j["version"].is_number_integer() && j["version"].get<int>() == 1))
        bad(source, "unsupported version (this reader knows version 1)");
    if (!j.contains("keyframes")) bad(source, "missing key 'keyframes'");
    if (!j["keyframes"].is_array()) bad(source, "'keyframes' must be an array");
    CameraPath path;
    if (j.contains("name")) {
        if (!j["name"].is_string()) bad(source, "'name' must be a string");
        path.name = j["name"].get<std::string>();
    }
    if (j.contains("loop")) {
        if (!j["loop"].is_boolean()) bad(source, "'loop' must be true or false");
        path.loop = j["loop"].get<bool>();
    }
    for (size_t i = 0; i < j["keyframes"].size(); ++i) {
        const json& kj = j["keyframes"][i];
        const std::string where = "keyframe " + std::to_string(i);
        if (!kj.is_object()) bad(source, where + ": must be an object");
        for (const char* key : {"time", "position", "look_at"})
            if (!kj.contains(key)) bad(source, where + ": missing key '" + key + "'");
        CameraKey k;
        k.time = numberAt(kj, "time", where, source);
        k.position = vec3At(kj, "position", where, source);
        k.look_at = vec3At(kj, "look_at", where, source);
        if (kj.contains("up")) k.up = vec3At(kj, "up", where, source);
        if (kj.contains("fov")) k.fov_deg = numberAt(kj, "fov", where, source);
        path.keys.push_back(k);
    }
    validateCameraPath(path, source);
    return path;
}

CameraPath loadCameraPath(const std::string& file)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) throw IoError(file, "cannot open camera path (missing or unreadable)");
    std::ostringstream os;
    os << in.rdbuf();
    if (in.bad()) throw IoError(file, "cannot read camera path");
    return parseCameraPath(os.str(), file);
}

std::string cameraPathJson(const CameraPath& path)
{
    // Key order as documented, one keyframe per line (ordered_json keeps insertion order).
    nlohmann::ordered_json head;
    head["format"] = kFormat;
    head["version"] = 1;
    head["name"] = path.name;
    head["loop"] = path.loop;
    head["units"] = "kpc, Z-up, seconds";
    head["interpolation"] = "centripetal Catmull-Rom (position, look_at), uniform Catmull-Rom (up), monotone cubic (fov)";
    std::string text = head.dump(2);
    text.erase(text.size() - 2); // drop "\n}"
    text += ",\n  \"keyframes\": [\n";
    for (size_t i = 0; i < path.keys.size(); ++i) {
        const CameraKey& k = path.keys[i];
        nlohmann::ordered_json kj;
        kj["time"] = k.time;
        kj["position"] = vecJson(k.position);
        kj["look_at"] = vecJson(k.look_at);
        kj["up"] = vecJson(k.up);
        kj["fov"] = k.fov_deg;
        text += "    " + kj.dump() + (i + 1 < path.keys.size() ? ",\n" : "\n");
    }
    return text + "  ]\n}\n";
}

void saveCameraPath(const std::string& file, const CameraPath& path)
{
    validateCameraPath(path, file);
    writeFileAtomically(file, cameraPathJson(path));
}

CameraKey evaluateCameraPath(const CameraPath& path, double t)
{
    const auto& k = path.keys;
    if (k.empty()) throw InputError("camera path has no keyframes");
    if (k.size() == 1) return k.front();
    const size_t n = k.size();
    if (path.loop && path.duration() > 0.0) {
        t = path.startTime() + std::fmod(t - path.startTime(), path.duration());
        if (t < path.startTime()) t += path.duration();
    }
    if (!(t > k.front().time)) return k.front();
    if (!(t < k.back().time)) return k.back();
    // Segment i: k[i].time <= t < k[i + 1].time
    const size_t i = size_t(std::upper_bound(k.begin(), k.end(), t, [](double v, const CameraKey& a) { return v < a.time; }) -
                            k.begin()) - 1;
    if (t == k[i].time) return k[i];
    const size_t i0 = i > 0 ? i - 1 : (path.loop ? n - 2 : i);
    const size_t i3 = i + 2 < n ? i + 2 : (path.loop ? 1 : i + 1);
    const CameraKey &a = k[i], &b = k[i + 1];
    const double dt = b.time - a.time;
    const double u = (t - a.time) / dt;
    // The end segments of an open path: i0 == i (or i3 == i + 1) makes catmullRom use the phantom point.
    CameraKey r;
    r.time = t;
    r.position = catmullRom(k[i0].position, a.position, b.position, k[i3].position, u, 0.5);
    r.look_at = catmullRom(k[i0].look_at, a.look_at, b.look_at, k[i3].look_at, u, 0.5);
    const glm::dvec3 up = catmullRom(k[i0].up, a.up, b.up, k[i3].up, u, 0.0);
    r.up = glm::length(up) > 1e-9 ? glm::normalize(up) : (u < 0.5 ? a.up : b.up);
    if (a.fov_deg < 0.0) {
        r.fov_deg = -1.0;
    } else {
        // Cubic Hermite with monotone tangents.
        const double m0 = fovTangent(k, i) * dt, m1 = fovTangent(k, i + 1) * dt;
        const double u2 = u * u, u3 = u2 * u;
        r.fov_deg = (2 * u3 - 3 * u2 + 1) * a.fov_deg + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * b.fov_deg +
                    (u3 - u2) * m1;
    }
    return r;
}

CameraSpec cameraSpecAt(const CameraPath& path, double t, const CameraSpec& base)
{
    const CameraKey k = evaluateCameraPath(path, t);
    CameraSpec s = base;
    s.explicit_pose = true;
    s.position = k.position;
    s.look_at = k.look_at;
    s.up_hint = k.up;
    if (k.fov_deg >= 0.0) s.fov_deg = k.fov_deg;
    return s;
}

CameraPath aimSubject(const CameraPath& path, double elevation_deg)
{
    if (!std::isfinite(elevation_deg) || std::abs(elevation_deg) >= 90.0)
        throw InputError("subject elevation must be within (-90, 90) degrees, got " + std::to_string(elevation_deg));
    if (elevation_deg == 0.0) return path;
    const double e = glm::radians(elevation_deg);
    CameraPath out = path;
    for (CameraKey& k : out.keys) {
        // The view direction and the up orthogonalised against it.
        const double dist = glm::length(k.look_at - k.position);
        const glm::dvec3 d = (k.look_at - k.position) / dist;
        glm::dvec3 p = k.up - glm::dot(k.up, d) * d;
        if (glm::length(p) < 1e-12) throw InputError("keyframe at t = " + std::to_string(k.time) + ": up is along the view");
        p = glm::normalize(p);
        const glm::dvec3 f = std::cos(e) * d - std::sin(e) * p;
        k.up = std::sin(e) * d + std::cos(e) * p;
        k.look_at = k.position + dist * f;
    }
    return out;
}

// ---- Presets ----

std::vector<std::string> presetNames() { return {"orbit", "approach", "flythrough", "dome-tour"}; }

bool isPresetName(const std::string& name)
{
    const auto names = presetNames();
    return std::find(names.begin(), names.end(), name) != names.end();
}

namespace {

// What every preset is built from: the bounds' centre, the disk radius and half the bounds' diagonal.
struct PresetFrame {
    glm::dvec3 c;
    double R, halfDiag;
};

const glm::dvec3 kZUp(0.0, 0.0, 1.0);
constexpr double kOrbitDistanceRadii = 2.45;

// The back axis of the render camera at (azimuth, inclination): Rz(az) Rx(inc) (0, 0, 1).
glm::dvec3 backAxis(double azDeg, double incDeg)
{
    const double a = glm::radians(azDeg), i = glm::radians(incDeg);
    return glm::dvec3(std::sin(a) * std::sin(i), -std::cos(a) * std::sin(i), std::cos(i));
}

// A full turn at 2.45 R from the centre, so that the disk's width fills about 60% of a 16:9 frame at the default 45
// degree vertical fov (and just fits a square one); up = the orbit camera's up, so the pole (inclination 0) works
// too. Closed: the last keyframe repeats the first.
void orbitKeys(const PresetFrame& f, double T, double inclination_deg, CameraPath& p)
{
    const int n = 16;
    const double d = kOrbitDistanceRadii * f.R, inc = glm::radians(inclination_deg);
    for (int k = 0; k <= n; ++k) {
        const double az = 360.0 * (k % n) / n, a = glm::radians(az);
        CameraKey key;
        key.time = T * k / n;
        key.position = f.c + d * backAxis(az, inclination_deg);
        key.look_at = f.c;
        key.up = glm::dvec3(-std::sin(a) * std::cos(inc), std::cos(a) * std::cos(inc), std::sin(inc));
        p.keys.push_back(key);
    }
    p.loop = true;
}

// From 12 R in to 0.76 R from the centre, geometric in distance at constant time steps (the speed falls with the
// distance), swinging from inclination 50 to 67: it ends 0.3 R above the disk over its inner half, outside the
// dust layer and the stars' (a few scale heights, well under 0.1 R), looking at the centre.
void approachKeys(const PresetFrame& f, double T, CameraPath& p)
{
    const int n = 9;
    for (int k = 0; k < n; ++k) {
        const double s = double(k) / (n - 1);
        const double dist = 12.0 * f.R * std::pow(0.76 / 12.0, s);
        CameraKey key;
        key.time = T * s;
        key.position = f.c + dist * backAxis(-40.0 + 40.0 * s, 50.0 + 17.0 * s);
        key.look_at = f.c;
        key.up = kZUp;
        p.keys.push_back(key);
    }
}

// A dive through the disk: along a track 20 degrees off the y axis that passes 0.35 R beside the centre, from 1 R
// above the plane 1.8 R out, down through the mid-plane 0.46 R from the centre, then levelling out 0.22 R under the
// disk's inner half (0.6 R from the centre). It looks where it is going, turned towards the centre (30% of the way
// above the plane, 50% at the end under it), so the lit disk stays in the frame all the way: ahead and below before
// the crossing, ahead and above after it.
void flythroughKeys(const PresetFrame& f, double T, CameraPath& p)
{
    const double h = glm::radians(20.0);
    const glm::dvec3 u(std::sin(h), std::cos(h), 0.0), side(std::cos(h), -std::sin(h), 0.0), q0 = f.c + 0.35 * f.R * side;
    const double X[] = {-1.8, -1.3, -0.8, -0.3, 0.1, 0.5}, Z[] = {1.0, 0.66, 0.33, 0.0, -0.14, -0.22};
    const double towardCentre[] = {0.3, 0.3, 0.3, 0.35, 0.45, 0.5};
    const int n = 6;
    std::vector<glm::dvec3> P(n);
    for (int k = 0; k < n; ++k) P[size_t(k)] = q0 + f.R * (X[k] * u + Z[k] * kZUp);
    for (int k = 0; k < n; ++k) {
        const glm::dvec3 ahead = glm::normalize(P[size_t(std::min(k + 1, n - 1))] - P[size_t(std::max(k - 1, 0))]);
        const double w = towardCentre[k];
        CameraKey key;
        key.time = T * (X[k] - X[0]) / (X[n - 1] - X[0]); // constant horizontal speed
        key.position = P[size_t(k)];
        key.look_at = (1.0 - w) * (key.position + f.R * ahead) + w * f.c;
        key.up = kZUp;
        p.keys.push_back(key);
    }
}

// Slow and level for a dome: half a circle at 1.4 R, descending from 0.6 R to 0.15 R above the mid-plane,
// up = +z (no roll), looking at the centre.
void domeTourKeys(const PresetFrame& f, double T, CameraPath& p)
{
    const int n = 9;
    for (int k = 0; k < n; ++k) {
        const double s = double(k) / (n - 1);
        const double a = glm::radians(-90.0 + 180.0 * s);
        const double height = f.R * (0.6 - 0.45 * s * s * (3.0 - 2.0 * s));
        CameraKey key;
        key.time = T * s;
        key.position = f.c + glm::dvec3(1.4 * f.R * std::cos(a), 1.4 * f.R * std::sin(a), height);
        key.look_at = f.c;
        key.up = kZUp;
        p.keys.push_back(key);
    }
}

} // namespace

CameraPath makePresetPath(const std::string& name, const Bounds& bounds, const PresetOptions& opt)
{
    if (!isPresetName(name)) {
        std::string list;
        for (const auto& p : presetNames()) list += (list.empty() ? "" : ", ") + p;
        throw InputError("unknown camera path preset '" + name + "' (presets: " + list + "; or give a path file)");
    }
    if (bounds.empty) throw InputError("the volume has no active voxels: no bounds to build a camera path from");
    if (!std::isfinite(opt.inclination_deg)) throw InputError("orbit inclination must be finite");
    if (std::isnan(opt.duration_s) || (opt.duration_s >= 0.0 && !(opt.duration_s > 0.0)) || std::isinf(opt.duration_s))
        throw InputError("path duration must be positive");
    const glm::dvec3 sz = bounds.size();
    const PresetFrame f{bounds.centre(), 0.5 * std::max({sz.x, sz.y, 1e-9}), 0.5 * glm::length(sz)};
    const auto duration = [&](double d) { return opt.duration_s > 0.0 ? opt.duration_s : d; };

    CameraPath p;
    p.name = name;
    if (name == "orbit") orbitKeys(f, duration(24.0), opt.inclination_deg, p);
    else if (name == "approach") approachKeys(f, duration(20.0), p);
    else if (name == "flythrough") flythroughKeys(f, duration(16.0), p);
    else domeTourKeys(f, duration(40.0), p);
    validateCameraPath(p, "preset '" + name + "'");
    return p;
}

} // namespace galaxy
