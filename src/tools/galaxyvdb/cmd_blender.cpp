// galaxyvdb blender render: the same shot as `galaxyvdb render` (a still) or `galaxyvdb flyby` (a
// sequence), rendered by Blender's Cycles headless with the add-on in blender/ (the "match" or the
// "physical" material), into DIR/frame_00001.exr, ... as flyby names them.
//
//   galaxyvdb blender render g.vdb -o shot --camera perspective --inclination 60 --width 1280 --height 720
//   galaxyvdb blender render g.vdb -o dome --camera fisheye --path dome-tour --frames 240 --start 1 --end 120
//
// Every camera is computed here, by galaxy::Camera, and handed to Blender as a record (position and
// the right/up/back frame), so both renderers share one definition of every camera convention. Blender
// writes each frame into a staging folder of its own inside DIR (temp and rename there too); each frame it finished
// is written while it renders the next, as a linear EXR with galaxyvdb's attributes, temp-and-rename.
// A frame carries a galaxyvdb:flyby signature (camera, settings, source, Cycles' settings), so a rerun
// renders only the frames that are missing or were rendered otherwise, as flyby does. A missing Blender
// or a bad file leaves no frame; a Blender error keeps the frames it finished before it. One run at a time writes
// into a DIR (galaxy::DirLock): a second is refused at once, naming the first one's pid.
#include "commands.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/atomic_dir.h"
#include "galaxy/core/data_dir.h"
#include "galaxy/core/error.h"
#include "galaxy/core/process.h"
#include "galaxy/image/image_io.h"
#include "galaxy/path/camera_path.h"
#include "galaxy/path/flyby.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/vdb/volume_io.h"

#include <glm/trigonometric.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <functional>
#include <cstdio>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>


namespace galaxyvdb {
namespace {
namespace fs = std::filesystem;

struct BlenderJob {
    std::string in, out, material = "match", path, ocio, blender;
    CameraOptions cam;
    int frames = 0, start = 1, end = -1, samples = 64, bounces = -1, threads = 0, seed = 0;
    double fps = 0.0, tilt = 15.0, starEmission = 1.0;
    double subjectElevation = std::numeric_limits<double>::quiet_NaN(); ///< NaN: flyby's default
    galaxy::PresetOptions preset;
    bool half = false, quiet = false, force = false, jobOnly = false;
    bool png = false; ///< also DIR/frame_NNNNN.png through OpenColorIO, as render --png
};

bool executable(const fs::path& p)
{
    std::error_code ec;
    return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

/// `$GALAXYVDB_BLENDER`, else `blender` on PATH; InputError saying how to get one.
std::string findBlender(const std::string& given)
{
    const char* env = std::getenv("GALAXYVDB_BLENDER");
    const std::string want = !given.empty() ? given : (env && *env ? env : "");
    if (!want.empty()) {
        if (!executable(want)) throw galaxy::InputError("Blender '" + want + "' (--blender or $GALAXYVDB_BLENDER) is not an executable file");
        return want;
    }
    if (const char* path = std::getenv("PATH")) {
        std::stringstream ss(path);
        for (std::string dir; std::getline(ss, dir, ':');)
            if (!dir.empty() && executable(fs::path(dir) / "blender")) return (fs::path(dir) / "blender").string();
    }
    throw galaxy::InputError("Blender not found: install it (Debian: apt-get install blender python3-openvdb) or set "
                             "$GALAXYVDB_BLENDER to its executable");
}

/// The add-on folder: $GALAXYVDB_ADDON_DIR, else <bin>/../share/galaxyvdb/blender (galaxy/core/data_dir.h:
/// an install, or the build tree's copy).
std::string findAddon()
{
    const char* env = std::getenv("GALAXYVDB_ADDON_DIR");
    const fs::path dir = env && *env ? fs::path(env) : fs::path(galaxy::dataDir()) / "blender";
    std::error_code ec;
    if (fs::is_regular_file(dir / "galaxyvdb_render.py", ec) && fs::is_directory(dir / "galaxyvdb", ec)) return dir.string();
    throw galaxy::InputError("the galaxyvdb Blender add-on (galaxyvdb_render.py and galaxyvdb/) is not in " + dir.string() +
                             "; reinstall (cmake --install) or set $GALAXYVDB_ADDON_DIR to the project's blender/ folder");
}

nlohmann::json vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

/// The camera record of blender/galaxyvdb/cameras.py, from galaxyvdb's own camera.
nlohmann::json cameraRecord(const galaxy::Camera& c)
{
    const galaxy::CameraSpec& s = c.spec();
    return {{"type", galaxy::cameraTypeName(s.type)}, {"width", s.width}, {"height", s.height},
            {"position", vec(c.position())}, {"right", vec(c.right())}, {"up", vec(c.up())}, {"back", vec(-c.forward())},
            {"ortho_width", c.orthoWidth()}, {"ortho_height", c.orthoHeight()},
            {"fov_deg", glm::degrees(c.fovRadians())}};
}

/// This run's staging folder, DIR/.blender_staging-PID (its own name: a Blender job of another run never replaces
/// this one's), removed however the command ends. Under the folder's lock, one a killed run left (its pid gone) is
/// removed first.
struct Staging {
    fs::path dir;
    explicit Staging(const fs::path& out) : dir(out / (".blender_staging-" + std::to_string(::getpid())))
    {
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(out, ec)) {
            const std::string n = e.path().filename().string();
            const std::string prefix = ".blender_staging-";
            if (n.rfind(prefix, 0) != 0 || n.size() == prefix.size() ||
                n.find_first_not_of("0123456789", prefix.size()) != std::string::npos)
                continue;
            const long pid = std::strtol(n.c_str() + prefix.size(), nullptr, 10);
            if (pid > 0 && pid != ::getpid() && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH) fs::remove_all(e.path(), ec);
        }
        fs::remove_all(dir, ec);
        fs::create_directories(dir);
    }
    ~Staging()
    {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
};

/// One frame of the job: its number, camera and time on the path (0 for a still).
struct PlannedFrame {
    int k;
    galaxy::Camera cam;
    double time_s;
};
using FramePlan = std::vector<PlannedFrame>;

/// The frames to render: one still from the camera flags, or a sequence along --path as flyby.
FramePlan planFrames(BlenderJob& o, const galaxy::Bounds& bounds, int& total)
{
    FramePlan frames;
    galaxy::CameraSpec base = o.cam.spec;
    base.type = galaxy::parseCameraType(o.cam.camera);
    const bool fisheye = base.type == galaxy::CameraType::Fisheye;
    if (o.path.empty()) {
        if (o.frames > 0 || o.fps > 0.0) throw galaxy::InputError("--frames and --fps need --path");
        if (fisheye && base.width != base.height)
            throw galaxy::InputError("Cycles' fisheye frame is square: give --width equal to --height");
        total = 1;
        frames.push_back({1, galaxy::Camera(base, bounds), 0.0});
        return frames;
    }
    if (base.type == galaxy::CameraType::Ortho) throw galaxy::InputError("a --path camera is perspective or fisheye, not ortho");
    if (fisheye && base.width != base.height)
        throw galaxy::InputError("a domemaster frame is square, got " + std::to_string(base.width) + "x" + std::to_string(base.height));
    base.dome = fisheye;
    base.dome_tilt_deg = o.tilt;
    if (!galaxy::isPresetName(o.path) && !fs::exists(o.path))
        throw galaxy::InputError("--path " + o.path + ": neither a preset nor an existing camera path file");
    o.preset.inclination_deg = o.cam.spec.inclination_deg != 0.0 ? o.cam.spec.inclination_deg : o.preset.inclination_deg;
    // The path, frame count and clock exactly as `galaxyvdb flyby` makes them (aim, fps default 24).
    const bool preset = galaxy::isPresetName(o.path);
    const double elevation = !std::isnan(o.subjectElevation) ? o.subjectElevation : galaxy::defaultSubjectElevation(preset, fisheye);
    const galaxy::CameraPath path = galaxy::aimSubject(
        preset ? galaxy::makePresetPath(o.path, bounds, o.preset) : galaxy::loadCameraPath(o.path), elevation);
    if (o.fps < 0.0 || !std::isfinite(o.fps)) throw galaxy::InputError("--fps must be positive");
    if (o.frames < 0) throw galaxy::InputError("--frames must be at least 1");
    const double clockFps = o.frames > 0 && o.fps == 0.0 ? 0.0 : (o.fps > 0.0 ? o.fps : galaxy::kDefaultFps);
    o.fps = clockFps;
    total = o.frames > 0 ? o.frames : galaxy::flybyFrameCount(path, clockFps);
    if (total < 1) throw galaxy::InputError("the path is shorter than one frame at " + std::to_string(clockFps) + " fps; give --frames N");
    const int last = o.end < 0 ? total : o.end;
    if (o.start < 1 || last > total || o.start > last)
        throw galaxy::InputError("frame range " + std::to_string(o.start) + ".." + std::to_string(last) + " is not within 1.." +
                                 std::to_string(total));
    for (int k = o.start; k <= last; ++k) {
        const double t = galaxy::flybyFrameTime(path, k, total, o.fps);
        galaxy::CameraSpec s = galaxy::cameraSpecAt(path, t, base);
        if (fisheye) s.fov_deg = -1.0;
        if (o.cam.spec.fov_deg > 0.0) s.fov_deg = o.cam.spec.fov_deg;
        frames.push_back({k, galaxy::Camera(s, bounds), t});
    }
    return frames;
}

/// DIR/frame_NNNNN.png: the frame through the display transform of o.ocio (empty: $OCIO, else the project's).
fs::path framePng(const BlenderJob& o, int k) { return fs::path(o.out) / fs::path(galaxy::flybyFrameName(k)).replace_extension(".png"); }

void writeFramePng(const BlenderJob& o, int k, const galaxy::ImageRGB& img)
{
    galaxy::DisplayOptions d;
    d.config = o.ocio;
    galaxy::writeDisplayPng(framePng(o, k).string(), img, d);
}

/// With --png, the PNG of every planned frame whose EXR is complete but whose PNG is missing or older (a resumed
/// run, or one that rendered nothing): made from the EXR, as the frames just rendered were.
void writeMissingPngs(const BlenderJob& o, const FramePlan& frames)
{
    if (!o.png) return;
    for (const PlannedFrame& f : frames) {
        const fs::path exr = fs::path(o.out) / galaxy::flybyFrameName(f.k), png = framePng(o, f.k);
        std::error_code ec;
        if (!fs::exists(exr, ec)) continue;
        if (fs::exists(png, ec) && fs::last_write_time(png, ec) >= fs::last_write_time(exr, ec)) continue;
        writeFramePng(o, f.k, galaxy::readExr(exr.string()));
    }
}

/// Writes the frames Blender finished: each one, as it appears in the staging folder (Blender's script renames
/// it there when complete), checked (its size) and written as DIR/frame_NNNNN.exr with galaxyvdb's attributes and
/// its signature, temp and rename, then removed from the staging folder. A wrong or unreadable frame throws
/// before it is written, and every frame written is complete.
class FrameWriter {
public:
    FrameWriter(const BlenderJob& o, const FramePlan& frames, fs::path staging, int total)
        : mJob(o), mFrames(frames), mStaging(std::move(staging)), mTotal(total), mDone(frames.size(), false), mStart(std::chrono::steady_clock::now())
    {
        std::ostringstream r;
        r << "Cycles (Blender, galaxyvdb add-on), material " << o.material << ", " << o.samples << " samples, " << o.bounces
          << " bounces";
        mRenderer = r.str();
    }

    /// The frame's galaxyvdb:flyby signature: what changes its pixels (camera, step, half, source, and Cycles'
    /// material, samples, bounces, seed and star emission), nothing that does not (folder, range, threads).
    static std::string signature(const BlenderJob& o, const PlannedFrame& f, int total)
    {
        std::ostringstream cycles;
        cycles << "cycles " << o.material << " samples " << o.samples << " bounces " << o.bounces << " seed " << o.seed
               << " star_emission " << o.starEmission;
        return galaxy::flybySignature({.frame = f.k, .frames = total, .time_s = f.time_s, .camera = f.cam.describe(),
                                       .march = o.cam.march, .half = o.half, .source = galaxy::flybySourceName(o.in),
                                       .renderer = cycles.str()});
    }

    /// Writes every staged frame not written yet; returns how many are written in all.
    int collect()
    {
        for (size_t i = 0; i < mFrames.size(); ++i) {
            if (mDone[i]) continue;
            const PlannedFrame& f = mFrames[i];
            const fs::path staged = mStaging / galaxy::flybyFrameName(f.k);
            if (!fs::exists(staged)) continue;
            write(f, staged);
            fs::remove(staged);
            mDone[i] = true;
            ++mWritten;
            const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
            if (mWritten == 1) mFirst = el; // Blender's start-up and the volume's import are in the first frame
            if (!mJob.quiet) {
                const int left = int(mFrames.size()) - mWritten;
                char eta[48] = "";
                if (mWritten > 1 && left > 0) std::snprintf(eta, sizeof eta, ", ETA %.1f s", (el - mFirst) / (mWritten - 1) * left);
                std::fprintf(stderr, "blender: frame %d/%d written; %d left, %.1f s%s\n", f.k, mTotal, left, el, eta);
            }
        }
        return mWritten;
    }

    int written() const { return mWritten; }

private:
    void write(const PlannedFrame& f, const fs::path& staged) const
    {
        const galaxy::ImageRGB img = galaxy::readExr(staged.string());
        if (img.width != f.cam.spec().width || img.height != f.cam.spec().height)
            throw galaxy::Error("Blender wrote a " + std::to_string(img.width) + "x" + std::to_string(img.height) + " frame " +
                                std::to_string(f.k) + ", not the requested size");
        galaxy::writeExr((fs::path(mJob.out) / galaxy::flybyFrameName(f.k)).string(), img, mJob.half,
                         {{"flyby", signature(mJob, f, mTotal)}, {"camera", f.cam.describe()}, {"renderer", mRenderer},
                          {"source", mJob.in}, {"frame", std::to_string(f.k)}, {"frames", std::to_string(mTotal)},
                          {"command_line", commandLine()}, {"units", "linear, scene-referred (lin_rec709)"}},
                         /*dateTime=*/true, mJob.path.empty() ? 0.0 : (mJob.fps > 0.0 ? mJob.fps : galaxy::kDefaultFps));
        if (mJob.png) writeFramePng(mJob, f.k, img);
    }

    const BlenderJob& mJob;
    const FramePlan& mFrames;
    fs::path mStaging;
    int mTotal;
    std::string mRenderer;
    std::vector<bool> mDone;
    int mWritten = 0;
    double mFirst = 0.0; ///< seconds to the first frame written
    std::chrono::steady_clock::time_point mStart;
};

/// The planned frames not yet complete in DIR with the same signature (an interrupted or changed job resumes).
FramePlan framesToRender(const BlenderJob& o, const FramePlan& frames, int total)
{
    FramePlan todo;
    for (const PlannedFrame& f : frames) {
        const std::string file = (fs::path(o.out) / galaxy::flybyFrameName(f.k)).string();
        if (!galaxy::flybyFrameComplete(file, f.cam.spec().width, f.cam.spec().height, FrameWriter::signature(o, f, total)))
            todo.push_back(f);
    }
    return todo;
}

/// The job galaxyvdb_render.py reads: the volume, the settings and every frame's camera record, each
/// frame rendered to frameDir/frame_NNNNN.exr.
nlohmann::json jobJson(const BlenderJob& o, const FramePlan& frames,
                       const std::string& volumePath, const fs::path& frameDir)
{
    nlohmann::json job = {{"volume", volumePath}, {"material", o.material}, {"samples", o.samples},
                          {"bounces", o.bounces}, {"step", o.cam.march.step}, {"star_emission", o.starEmission},
                          {"threads", o.threads}, {"seed", o.seed}, {"quiet", o.quiet}, {"frames", nlohmann::json::array()}};
    for (const PlannedFrame& f : frames)
        job["frames"].push_back({{"frame", f.k}, {"file", (frameDir / galaxy::flybyFrameName(f.k)).string()},
                                 {"camera", cameraRecord(f.cam)}});
    return job;
}

void checkJobSettings(BlenderJob& o)
{
    if (o.material != "match" && o.material != "physical")
        throw galaxy::InputError("--material must be match or physical, got '" + o.material + "'");
    if (o.samples < 1) throw galaxy::InputError("--samples must be >= 1");
    if (o.bounces < 0) o.bounces = o.material == "match" ? 0 : 8;
    if (o.material == "match" && o.bounces != 0)
        std::cerr << "galaxyvdb blender render: warning: the match material reproduces galaxyvdb's model only with --bounces 0\n";
    o.cam.march.validate(); // --step (and --tmin), as the other renderers check them
    if (!(o.starEmission >= 0.0)) throw galaxy::InputError("--star-emission must be >= 0");
}

struct BlenderTools {
    std::string blender, addon, ocio;
};

/// Blender's run over the frames to render: the baked copy when the match material needs one, the job file, the
/// process; each frame written as soon as Blender finished it. A Blender error keeps the frames written before it.
void renderWithBlender(const BlenderJob& o, galaxy::GalaxyVolume& vol, const FramePlan& todo, int total, bool bake,
                       const BlenderTools& tools, galaxy::DirLock& lock)
{
    Staging staging(o.out);
    std::string volumePath = fs::absolute(o.in).string();
    if (bake) {
        vol.emission = galaxy::bakeEmission(vol);
        volumePath = fs::absolute(staging.dir / "baked.vdb").string();
        galaxy::writeVolume(volumePath, vol);
    }
    const std::string jobFile = (staging.dir / "job.json").string();
    galaxy::writeFileAtomically(jobFile, jobJson(o, todo, volumePath, fs::absolute(staging.dir)).dump(1) + "\n");

    const auto t0 = std::chrono::steady_clock::now();
    if (!o.quiet) std::cerr << "blender: Cycles, " << o.material << " material, " << todo.size() << " of " << total
                            << " frame(s) to render, " << o.samples << " samples, " << o.bounces << " bounces (" << tools.blender << ")\n";
    FrameWriter writer(o, todo, staging.dir, total);
    const std::string log = (staging.dir / "blender.log").string();
    const std::atomic<bool>& stop = cancelOnSignal();
    galaxy::ProcessOptions po;
    po.log = log;
    po.append = false;
    po.stderr_to_log = false; // Blender's own messages stay on the terminal
    po.env = {"OCIO=" + fs::absolute(tools.ocio).string()};
    po.poll = [&] {
        if (writer.collect() > 0) lock.removeOnRelease(false); // frames are written, each complete
        if (stop.load()) // Blender is stopped (SIGTERM), the staging folder removed on the way out
            throw galaxy::Cancelled("interrupted: " + std::to_string(writer.written()) + " of " + std::to_string(todo.size()) +
                                    " frame(s) written, each complete, and kept in " + o.out + "; run the same command again to render the rest");
    };
    const galaxy::ProcessResult pr = galaxy::runProcess(
        {tools.blender, "-b", "--factory-startup", "--python-exit-code", "1", "-P", (fs::path(tools.addon) / "galaxyvdb_render.py").string(), "--", jobFile}, po);
    const int rc = pr.signal ? 128 + pr.signal : pr.exit_code;
    if (rc != 0) {
        const std::string kept = writer.written() == 0 ? "no frame written"
                                                       : std::to_string(writer.written()) + " of " + std::to_string(todo.size()) +
                                                             " frame(s) written, each complete (a rerun renders the rest)";
        throw galaxy::Error("Blender failed (exit status " + std::to_string(rc) + "); " + kept + ". The end of its log:" + galaxy::logTail(log, 12));
    }
    if (writer.written() != int(todo.size()))
        throw galaxy::Error("Blender exited without writing " + std::to_string(todo.size() - writer.written()) + " frame(s)");
    if (!o.quiet) {
        std::fprintf(stderr, "blender: %zu frame(s) in %.1f s -> %s\n", todo.size(),
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), o.out.c_str());
    }
}

int runBlenderRender(BlenderJob o)
{
    // Blender reads a path starting with "//" as relative to the .blend file (its cwd here), POSIX as "/": absolute
    // and normal before anything is written or handed to Blender (-o //x wrote into Blender's cwd).
    o.out = fs::absolute(o.out).lexically_normal().string();
    o.in = fs::absolute(o.in).lexically_normal().string();
    limitThreads(o.threads);
    checkJobSettings(o);
    BlenderTools tools;
    tools.blender = o.jobOnly ? std::string() : findBlender(o.blender);
    tools.addon = findAddon();
    tools.ocio = !o.ocio.empty() ? o.ocio : galaxy::defaultOcioConfigPath();
    if (!fs::is_regular_file(tools.ocio)) // Blender aborts (SIGABRT) on a missing $OCIO file: check it first
        throw galaxy::InputError("OCIO config " + tools.ocio + " not found (--ocio or $OCIO)");
    galaxy::OutputDir outDir(o.out, "blender render", o.force);
    // One writer per folder for the whole run: a second run is refused here, naming this one's pid. A folder this
    // run created is removed again when it fails before its first frame (a failure leaves no output at all).
    galaxy::DirLock lock(o.out, "blender render");
    lock.removeOnRelease(true);

    galaxy::GalaxyVolume vol = galaxy::readVolume(o.in);
    for (const auto& w : vol.warnings) std::cerr << "galaxyvdb blender render: " << o.in << ": warning: " << w << "\n";
    const galaxy::Bounds bounds = galaxy::activeWorldBounds(vol);
    int total = 0;
    const FramePlan frames = planFrames(o, bounds, total);
    const galaxy::CameraSpec& s0 = frames.front().cam.spec();
    requireImageMemory("a Cycles frame", s0.width, s0.height, 16.0 * 3 + 12.0 + 4.0); // Blender's RGBA passes, ours

    outDir.create();
    const FramePlan todo = framesToRender(o, frames, total);
    const bool bake = o.material == "match" && !vol.emission; // the match material reads the baked j_c
    if (o.jobOnly) { // what Blender would get, nothing baked or staged: frame files as they will be named
        nlohmann::json job = jobJson(o, todo, fs::absolute(o.in).string(), fs::absolute(o.out));
        job["bake_emission"] = bake;
        galaxy::writeFileAtomically((fs::path(o.out) / "job.json").string(), job.dump(1) + "\n");
        lock.removeOnRelease(false);
        return 0;
    }
    requireFrameRoom(o.out, todo.size(), s0.width, s0.height, 12.0); // before Blender starts: its frames are float RGB
    if (todo.empty()) {
        if (!o.quiet) std::fprintf(stderr, "blender: all %zu frame(s) already complete in %s (same settings); nothing to render\n",
                                   frames.size(), o.out.c_str());
        writeMissingPngs(o, frames);
        lock.removeOnRelease(false);
        return 0;
    }
    renderWithBlender(o, vol, todo, total, bake, tools, lock);
    writeMissingPngs(o, frames);
    return 0;
}

} // namespace

void addBlenderCommand(CLI::App& app, Runner& run)
{
    auto o = std::make_shared<BlenderJob>();
    CLI::App* b = app.add_subcommand("blender", "Blender/Cycles: headless renders with the galaxyvdb add-on (blender/)");
    b->require_subcommand(1);
    CLI::App* c = b->add_subcommand("render", "Render a still or a camera path with Cycles, as galaxyvdb render/flyby would");
    c->add_option("input", o->in, "Input VDB file")->required();
    c->add_option("-o,--output", o->out, "Output folder: frame_00001.exr, ... (linear EXR, as flyby names them)")->required();
    addCameraOptions(c, o->cam);
    c->add_option("--material", o->material, "match (galaxyvdb's model, bounces 0) | physical (path-traced scattering)")->capture_default_str();
    c->add_option("--path", o->path, "A camera path: a preset (orbit, approach, flythrough, dome-tour) or a JSON file");
    c->add_option("--frames", o->frames, "Frames along --path (default: the path's duration x fps); alone, spread evenly over the path");
    c->add_option("--fps", o->fps, "Frames per second on the path's clock (default 24), as flyby");
    c->add_option("--start", o->start, "First frame to render (1-based)")->capture_default_str();
    c->add_option("--end", o->end, "Last frame to render (default: the last)");
    c->add_option("--tilt", o->tilt, "Domemaster tilt in degrees (fisheye with --path)")->capture_default_str();
    c->add_option("--subject-elevation", o->subjectElevation,
                  "Aim the path's look-at point DEG above the view direction, as flyby (default: presets on a domemaster 40, else 0)");
    c->add_option("--duration", o->preset.duration_s, "Presets: the path's duration in seconds");
    c->add_option("--samples", o->samples, "Cycles samples per pixel")->capture_default_str();
    c->add_option("--bounces", o->bounces, "Cycles volume bounces (default: 0 for match, 8 for physical)");
    c->add_option("--star-emission", o->starEmission, "physical: the stars' emission, in L_ill per voxel length")->capture_default_str();
    c->add_option("--seed", o->seed, "Cycles seed")->capture_default_str();
    c->add_option("--ocio", o->ocio, "OCIO config passed to Blender as $OCIO (default: $OCIO, else the project's)");
    c->add_option("--blender", o->blender, "Blender executable (default: $GALAXYVDB_BLENDER, else blender on PATH)");
    c->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
    c->add_flag("--half", o->half, "Write half-float EXRs");
    c->add_flag("--png", o->png, "Also write DIR/frame_NNNNN.png beside each EXR, display-referred through OpenColorIO (as render --png)");
    c->add_flag("--job-only", o->jobOnly, "Only write DIR/job.json (the cameras and settings Blender would get)");
    c->add_flag("--force", o->force, "Write into an output folder galaxyvdb did not write (nothing in it is deleted)");
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->callback([&run, o] { run = [o] { return runBlenderRender(*o); }; });
}

} // namespace galaxyvdb
