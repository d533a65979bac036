// A Cycles render job's frames, job file and frame writer: see blender_job.h.
#include "galaxy/path/blender_job.h"

#include "galaxy/core/error.h"
#include "galaxy/path/flyby.h"

#include <glm/trigonometric.hpp>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace galaxy {

namespace fs = std::filesystem;

std::string checkBlenderSettings(BlenderJob& o)
{
    if (o.material != "match" && o.material != "physical")
        throw InputError("--material must be match or physical, got '" + o.material + "'");
    if (o.samples < 1) throw InputError("--samples must be >= 1");
    if (o.bounces < 0) o.bounces = o.material == "match" ? 0 : 8;
    o.march.validate(); // --step (and --tmin), as the other renderers check them
    if (!(o.star_emission >= 0.0)) throw InputError("--star-emission must be >= 0");
    return o.material == "match" && o.bounces != 0 ? "the match material reproduces galaxyvdb's model only with --bounces 0" : "";
}

// ---- Planning ------------------------------------------------------------------------------------------

BlenderFramePlan planBlenderFrames(BlenderJob& o, const Bounds& bounds, int& total)
{
    BlenderFramePlan frames;
    CameraSpec base = o.spec;
    base.type = parseCameraType(o.camera);
    const bool fisheye = base.type == CameraType::Fisheye;
    if (o.path.empty()) {
        if (o.frames > 0 || o.fps > 0.0) throw InputError("--frames and --fps need --path");
        if (fisheye && base.width != base.height) throw InputError("Cycles' fisheye frame is square: give --width equal to --height");
        total = 1;
        frames.push_back({1, Camera(base, bounds), 0.0});
        return frames;
    }
    if (base.type == CameraType::Ortho) throw InputError("a --path camera is perspective or fisheye, not ortho");
    if (fisheye && base.width != base.height)
        throw InputError("a domemaster frame is square, got " + std::to_string(base.width) + "x" + std::to_string(base.height));
    base.dome = fisheye;
    base.dome_tilt_deg = o.tilt;
    if (!isPresetName(o.path) && !fs::exists(o.path)) throw InputError("--path " + o.path + ": neither a preset nor an existing camera path file");
    o.preset.inclination_deg = o.spec.inclination_deg != 0.0 ? o.spec.inclination_deg : o.preset.inclination_deg;
    // The path, frame count and clock exactly as `galaxyvdb flyby` makes them (aim, fps default 24).
    const bool preset = isPresetName(o.path);
    const double elevation = !std::isnan(o.subject_elevation) ? o.subject_elevation : defaultSubjectElevation(preset, fisheye);
    const CameraPath path = aimSubject(preset ? makePresetPath(o.path, bounds, o.preset) : loadCameraPath(o.path), elevation);
    if (o.fps < 0.0 || !std::isfinite(o.fps)) throw InputError("--fps must be positive");
    if (o.frames < 0) throw InputError("--frames must be at least 1");
    const double clockFps = o.frames > 0 && o.fps == 0.0 ? 0.0 : (o.fps > 0.0 ? o.fps : kDefaultFps);
    o.fps = clockFps;
    total = o.frames > 0 ? o.frames : flybyFrameCount(path, clockFps);
    if (total < 1) throw InputError("the path is shorter than one frame at " + std::to_string(clockFps) + " fps; give --frames N");
    const int last = o.end < 0 ? total : o.end;
    if (o.start < 1 || last > total || o.start > last)
        throw InputError("frame range " + std::to_string(o.start) + ".." + std::to_string(last) + " is not within 1.." + std::to_string(total));
    for (int k = o.start; k <= last; ++k) {
        const double t = flybyFrameTime(path, k, total, o.fps);
        CameraSpec s = cameraSpecAt(path, t, base);
        if (fisheye) s.fov_deg = -1.0;
        if (o.spec.fov_deg > 0.0) s.fov_deg = o.spec.fov_deg;
        frames.push_back({k, Camera(s, bounds), t});
    }
    return frames;
}

std::string blenderFrameSignature(const BlenderJob& o, const BlenderFrame& f, int total)
{
    std::ostringstream cycles;
    cycles << "cycles " << o.material << " samples " << o.samples << " bounces " << o.bounces << " seed " << o.seed << " star_emission "
           << o.star_emission;
    return flybySignature({.frame = f.k, .frames = total, .time_s = f.time_s, .camera = f.cam.describe(), .march = o.march,
                           .half = o.half, .source = flybySourceName(o.in), .renderer = cycles.str()});
}

BlenderFramePlan blenderFramesToRender(const BlenderJob& o, const BlenderFramePlan& frames, int total)
{
    BlenderFramePlan todo;
    for (const BlenderFrame& f : frames) {
        const std::string file = (fs::path(o.out) / flybyFrameName(f.k)).string();
        if (!flybyFrameComplete(file, f.cam.spec().width, f.cam.spec().height, blenderFrameSignature(o, f, total))) todo.push_back(f);
    }
    return todo;
}

// ---- The job file --------------------------------------------------------------------------------------

namespace {

nlohmann::json vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

} // namespace

nlohmann::json blenderCameraRecord(const Camera& c)
{
    const CameraSpec& s = c.spec();
    return {{"type", cameraTypeName(s.type)}, {"width", s.width}, {"height", s.height},
            {"position", vec(c.position())}, {"right", vec(c.right())}, {"up", vec(c.up())}, {"back", vec(-c.forward())},
            {"ortho_width", c.orthoWidth()}, {"ortho_height", c.orthoHeight()},
            {"fov_deg", glm::degrees(c.fovRadians())}};
}

nlohmann::json blenderJobJson(const BlenderJob& o, const BlenderFramePlan& frames, const std::string& volumePath, const fs::path& frameDir)
{
    nlohmann::json job = {{"volume", volumePath}, {"material", o.material}, {"samples", o.samples},
                          {"bounces", o.bounces}, {"step", o.march.step}, {"star_emission", o.star_emission},
                          {"threads", o.threads}, {"seed", o.seed}, {"quiet", o.quiet}, {"frames", nlohmann::json::array()}};
    for (const BlenderFrame& f : frames)
        job["frames"].push_back({{"frame", f.k}, {"file", (frameDir / flybyFrameName(f.k)).string()}, {"camera", blenderCameraRecord(f.cam)}});
    return job;
}

// ---- Frames written ------------------------------------------------------------------------------------

namespace {

/// OUT/frame_NNNNN.png: the frame through the display transform of job.ocio (empty: $OCIO, else the project's).
fs::path framePng(const BlenderJob& o, int k) { return fs::path(o.out) / fs::path(flybyFrameName(k)).replace_extension(".png"); }

void writeFramePng(const BlenderJob& o, int k, const ImageRGB& img)
{
    DisplayOptions d;
    d.config = o.ocio;
    writeDisplayPng(framePng(o, k).string(), img, d);
}

} // namespace

void writeMissingBlenderPngs(const BlenderJob& o, const BlenderFramePlan& frames)
{
    if (!o.png) return;
    for (const BlenderFrame& f : frames) {
        const fs::path exr = fs::path(o.out) / flybyFrameName(f.k), png = framePng(o, f.k);
        std::error_code ec;
        if (!fs::exists(exr, ec)) continue;
        if (fs::exists(png, ec) && fs::last_write_time(png, ec) >= fs::last_write_time(exr, ec)) continue;
        writeFramePng(o, f.k, readExr(exr.string()));
    }
}

BlenderStaging::BlenderStaging(const fs::path& out) : dir(out / (".blender_staging-" + std::to_string(::getpid())))
{
    std::error_code ec;
    const std::string prefix = ".blender_staging-";
    for (const auto& e : fs::directory_iterator(out, ec)) {
        const std::string n = e.path().filename().string();
        if (n.rfind(prefix, 0) != 0 || n.size() == prefix.size() || n.find_first_not_of("0123456789", prefix.size()) != std::string::npos)
            continue;
        const long pid = std::strtol(n.c_str() + prefix.size(), nullptr, 10);
        if (pid > 0 && pid != ::getpid() && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH) fs::remove_all(e.path(), ec);
    }
    fs::remove_all(dir, ec);
    fs::create_directories(dir);
}

BlenderStaging::~BlenderStaging()
{
    std::error_code ec;
    fs::remove_all(dir, ec);
}

BlenderFrameWriter::BlenderFrameWriter(const BlenderJob& o, const BlenderFramePlan& frames, fs::path staging, int total,
                                       std::string commandLine, std::function<void(const std::string&)> progress)
    : mJob(o), mFrames(frames), mStaging(std::move(staging)), mTotal(total), mCommandLine(std::move(commandLine)),
      mProgress(std::move(progress)), mDone(frames.size(), false), mStart(std::chrono::steady_clock::now())
{
    std::ostringstream r;
    r << "Cycles (Blender, galaxyvdb add-on), material " << o.material << ", " << o.samples << " samples, " << o.bounces << " bounces";
    mRenderer = r.str();
}

int BlenderFrameWriter::collect()
{
    for (size_t i = 0; i < mFrames.size(); ++i) {
        if (mDone[i]) continue;
        const BlenderFrame& f = mFrames[i];
        const fs::path staged = mStaging / flybyFrameName(f.k);
        if (!fs::exists(staged)) continue;
        write(f, staged);
        fs::remove(staged);
        mDone[i] = true;
        ++mWritten;
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
        if (mWritten == 1) mFirst = el; // Blender's start-up and the volume's import are in the first frame
        if (mProgress) {
            const int left = int(mFrames.size()) - mWritten;
            char line[160];
            std::snprintf(line, sizeof line, "frame %d/%d written; %d left, %.1f s", f.k, mTotal, left, el);
            std::string msg = line;
            if (mWritten > 1 && left > 0) {
                std::snprintf(line, sizeof line, ", ETA %.1f s", (el - mFirst) / (mWritten - 1) * left);
                msg += line;
            }
            mProgress(msg);
        }
    }
    return mWritten;
}

void BlenderFrameWriter::write(const BlenderFrame& f, const fs::path& staged) const
{
    const ImageRGB img = readExr(staged.string());
    if (img.width != f.cam.spec().width || img.height != f.cam.spec().height)
        throw Error("Blender wrote a " + std::to_string(img.width) + "x" + std::to_string(img.height) + " frame " + std::to_string(f.k) +
                    ", not the requested size");
    writeExr((fs::path(mJob.out) / flybyFrameName(f.k)).string(), img, mJob.half,
             {{"flyby", blenderFrameSignature(mJob, f, mTotal)}, {"camera", f.cam.describe()}, {"renderer", mRenderer},
              {"source", mJob.in}, {"frame", std::to_string(f.k)}, {"frames", std::to_string(mTotal)},
              {"command_line", mCommandLine}, {"units", "linear, scene-referred (lin_rec709)"}},
             /*dateTime=*/true, mJob.path.empty() ? 0.0 : (mJob.fps > 0.0 ? mJob.fps : kDefaultFps));
    if (mJob.png) writeFramePng(mJob, f.k, img);
}

} // namespace galaxy
