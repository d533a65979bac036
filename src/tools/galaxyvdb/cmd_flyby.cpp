// galaxyvdb flyby: a camera path (preset or file, galaxy/path/camera_path.h) rendered frame by frame
// with the reference CPU ray-marcher into DIR/frame_00001.exr, ...; resumable, splittable by frame
// range, perspective or domemaster fisheye (MODEL.md §9).
//
//   galaxyvdb flyby g.vdb -o fly --path orbit --frames 240 --fps 24
//   galaxyvdb flyby g.vdb -o dome --path dome-tour --frames 960 --camera fisheye --width 2048 --height 2048 --overlay
//   galaxyvdb flyby g.vdb -o dome --path my_path.json --frames 960 --start 1 --end 480   # machine 1 of 2
#include "commands.h"

#include "galaxy/core/atomic_dir.h"
#include "galaxy/core/error.h"
#if GALAXYVDB_WITH_GPU
#include "galaxy/gpu/gpu_frame_renderer.h"
#endif
#include "galaxy/image/image_io.h"
#include "galaxy/path/camera_path.h"
#include "galaxy/path/flyby.h"
#include "galaxy/render/dome_overlay.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/vdb/volume_io.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

namespace galaxyvdb {

namespace {
double secondsSince(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The command line for the frames' galaxyvdb:command_line: the program's name without its folder, and
// without the options that do not change a frame (the output folder, the frame range, threads, quiet,
// force), so that a sequence resumed or split across machines is still byte-identical.
std::string frameCommandLine(const std::vector<std::string>& args)
{
    static const std::vector<std::string> withValue = {"-o", "--output", "--start", "--end", "--threads"};
    static const std::vector<std::string> flags = {"-q", "--quiet", "--force"};
    const auto in = [](const std::vector<std::string>& v, const std::string& a) {
        return std::find(v.begin(), v.end(), a) != v.end();
    };
    std::string line;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        const std::string name = a.substr(0, a.find('='));
        if (in(flags, a)) continue;
        if (in(withValue, name)) {
            if (name == a) ++i; // "--start 3"; "--start=3" is one word
            continue;
        }
        const std::string word = i == 0 ? std::filesystem::path(a).filename().string() : a;
        line += (line.empty() ? "" : " ") + word;
    }
    return line;
}
} // namespace

void addFlybyCommand(CLI::App& app, Runner& run)
{
    auto o = std::make_shared<FlybyJob>();
    CLI::App* c = app.add_subcommand("flyby", "Render a camera path (preset or JSON file) to an EXR sequence, resumably");
    c->add_option("input", o->in, "Input VDB file")->required();
    c->add_option("-o,--output", o->out, "Output folder (created if missing): frame_00001.exr, ..., path.json")->required();
    std::string presets;
    for (const auto& p : galaxy::presetNames()) presets += (presets.empty() ? "" : ", ") + p;
    c->add_option("--path", o->path, "A preset (" + presets + ") or a camera path JSON file")->required();
    c->add_option("--frames", o->frames, "Number of frames (default: the path's duration x fps); alone, spread evenly over the path")
        ->check(positiveNumber());
    c->add_option("--fps", o->fps, "Frames per second on the path's clock, written into the frames for grade (default: 24; "
                                   "--frames alone spreads the frames over the path and tags them 24)")
        ->check(positiveNumber());
    c->add_option("--camera", o->camera, "perspective | fisheye (fisheye = domemaster)")->capture_default_str();
    c->add_option("--width", o->width, "Frame width (default 1280 perspective, 1024 fisheye)");
    c->add_option("--height", o->height, "Frame height (default 720 perspective, 1024 fisheye)");
    c->add_option("--fov", o->fov, "Field of view in degrees: perspective vertical, replacing the path's (default: the path's, else 45); fisheye full (default 180, the path's is ignored)");
    c->add_option("--tilt", o->tilt, "Domemaster: dome tilt in degrees (0 = level dome, front on the bottom rim)")->capture_default_str();
    c->add_option("--subject-elevation", o->subjectElevation,
                  "Aim the path so that its look-at point (the subject) is DEG above the view direction: on a "
                  "domemaster above the front horizon, on a perspective frame above the centre (default: presets "
                  "on a domemaster 40, the dome's sweet spot; otherwise 0, the path as it is)");
    c->add_flag("--overlay", o->overlay, "Domemaster: also write DIR/overlay.png (circle, horizon, front, 10-degree rings)");
    c->add_option("--start", o->start, "First frame to render (1-based; for splitting across machines)")->capture_default_str();
    c->add_option("--end", o->end, "Last frame to render (default: the last)");
    c->add_option("--inclination", o->preset.inclination_deg, "orbit preset: inclination in degrees")->capture_default_str();
    c->add_option("--duration", o->preset.duration_s, "Presets: the path's duration in seconds (default: the preset's)");
    c->add_option("--step", o->march.step, "Step length in voxels (accuracy knob)")->capture_default_str();
    c->add_option("--tmin", o->march.t_min, "Stop a ray when its transmittance falls below this")->capture_default_str();
    c->add_flag("--preview", o->preview, "A quick look at the path before the final render: half the width and height, twice "
                                        "the step (a quarter of the pixels, about an eighth of the time; README, Fly-bys)");
    c->add_flag("--half", o->half, "Write half-float EXRs");
    c->add_flag("--no-skip", o->noSkip, "March the whole bounds (no empty-space skipping)");
    c->add_flag("--path-only", o->pathOnly, "Only write DIR/path.json (the resolved path, e.g. for Blender or the viewer)");
    c->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
    c->add_flag("--force", o->force, "Write into the output folder even if galaxyvdb did not write it (nothing in it is deleted)");
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->add_flag("--gpu", o->gpu, "Render with the GLSL ray-marcher headless (EGL) instead of the CPU reference");
    c->callback([&run, o] { run = [o] { return runFlyby(*o); }; });
}

namespace {
// The sequence to render, resolved and checked before anything is written.
struct FlybyPlan {
    galaxy::CameraSpec base; // type and size; the pose comes from the path at each frame
    bool fisheye = false;
    galaxy::CameraPath path;
    double clockFps = 0.0, playFps = galaxy::kDefaultFps;
    int frames = 0, first = 1, last = 1;
    double fov = -1.0;

    double time(int k) const { return galaxy::flybyFrameTime(path, k, frames, clockFps); }
    galaxy::CameraSpec specAt(int k) const
    {
        galaxy::CameraSpec s = galaxy::cameraSpecAt(path, time(k), base);
        if (fisheye) s.fov_deg = -1.0; // a path's fov is the perspective one; domes have a fixed fov
        if (fov > 0.0) s.fov_deg = fov;
        return s;
    }
};

galaxy::CameraSpec frameCamera(const FlybyJob& job)
{
    galaxy::CameraSpec base;
    base.type = galaxy::parseCameraType(job.camera);
    if (base.type == galaxy::CameraType::Ortho) throw galaxy::InputError("flyby cameras are perspective or fisheye, not ortho");
    const bool fisheye = base.type == galaxy::CameraType::Fisheye;
    base.width = job.width > 0 ? job.width : (fisheye ? 1024 : 1280);
    base.height = job.height > 0 ? job.height : (fisheye ? 1024 : 720);
    if (job.preview) base.width = std::max(8, base.width / 2), base.height = std::max(8, base.height / 2);
    if (fisheye && base.width != base.height)
        throw galaxy::InputError("a domemaster frame is square (1024, 2048, 4096...), got " + std::to_string(base.width) +
                                 "x" + std::to_string(base.height));
    base.dome = fisheye;
    base.dome_tilt_deg = job.tilt;
    if (job.overlay && !fisheye) throw galaxy::InputError("--overlay needs --camera fisheye (a domemaster)");
    return base;
}

galaxy::CameraPath loadPath(const FlybyJob& job, const galaxy::Bounds& bounds, bool fisheye)
{
    const bool preset = galaxy::isPresetName(job.path);
    if (!preset && !std::filesystem::exists(job.path)) {
        std::string names;
        for (const auto& p : galaxy::presetNames()) names += (names.empty() ? "" : ", ") + p;
        throw galaxy::InputError("--path " + job.path + ": neither a preset (" + names + ") nor an existing camera path file");
    }
    const double elevation = !std::isnan(job.subjectElevation) ? job.subjectElevation
                                                               : galaxy::defaultSubjectElevation(preset, fisheye);
    // Aimed once, in the keyframes: path.json holds the path as rendered (render it again with the default 0).
    return galaxy::aimSubject(preset ? galaxy::makePresetPath(job.path, bounds, job.preset) : galaxy::loadCameraPath(job.path),
                              elevation);
}

FlybyPlan planFlyby(const FlybyJob& job, const galaxy::CameraSpec& base, const galaxy::Bounds& bounds)
{
    FlybyPlan p;
    p.base = base;
    p.fisheye = base.type == galaxy::CameraType::Fisheye;
    p.fov = job.fov;
    p.path = loadPath(job, bounds, p.fisheye);
    // Check everything before writing anything.
    if (job.fps < 0.0 || !std::isfinite(job.fps)) throw galaxy::InputError("--fps must be positive");
    if (job.frames < 0) throw galaxy::InputError("--frames must be at least 1");
    // Frames on the path's clock at --fps (default 24), or --frames alone spread over the path.
    p.clockFps = job.frames > 0 && job.fps == 0.0 ? 0.0 : (job.fps > 0.0 ? job.fps : galaxy::kDefaultFps);
    p.playFps = p.clockFps > 0.0 ? p.clockFps : galaxy::kDefaultFps; // tagged in every frame, for grade
    p.frames = job.frames > 0 ? job.frames : galaxy::flybyFrameCount(p.path, p.clockFps);
    if (p.frames < 1 && !job.pathOnly)
        throw galaxy::InputError("the path is shorter than one frame at " + std::to_string(p.clockFps) + " fps; give --frames N");
    p.first = job.start;
    p.last = job.end < 0 ? p.frames : job.end;
    if (!job.pathOnly && (p.first < 1 || p.last > p.frames || p.first > p.last))
        throw galaxy::InputError("frame range " + std::to_string(p.first) + ".." + std::to_string(p.last) +
                                 " is not within 1.." + std::to_string(p.frames));
    if (!job.pathOnly) galaxy::Camera(p.specAt(p.first), bounds); // a bad camera spec throws here
    return p;
}

// The CPU reference, or with --gpu the GLSL ray-marcher; bad march settings, no OpenGL 4.3 or too large
// grids throw here, before anything is written.
std::unique_ptr<galaxy::FrameRenderer> makeRenderer(const FlybyJob& job, const galaxy::GalaxyVolume& vol)
{
    if (!job.gpu) return std::make_unique<galaxy::CpuFrameRenderer>(vol, job.march);
#if GALAXYVDB_WITH_GPU
    auto gpu = std::make_unique<galaxy::GpuFrameRenderer>(vol, job.march, job.gpu_limit_bytes);
    if (!job.quiet) std::cerr << "flyby: GLSL ray-marcher on " << gpu->gl() << "\n";
    return gpu;
#else
    throw galaxy::InputError(std::string("--gpu: ") + kNoGpu);
#endif
}

// The frames' attributes besides the signature: no timings, and the command line without -o, the range
// and threads, so that a resumed frame, or one rendered on another machine of a split, is bitwise the same file.
struct FrameHeader {
    std::string source, model, commandLine, renderer;
};

FrameHeader frameHeader(const FlybyJob& job, const galaxy::GalaxyVolume& vol, const galaxy::FrameRenderer& r)
{
    FrameHeader h;
    h.source = galaxy::flybySourceName(job.in);
    std::ostringstream model;
    model << "albedo " << vol.model.albedo << " r_v " << vol.model.r_v << " direct_emission " << vol.model.direct_emission
          << " p_table " << vol.model.p_table.P.size() << " entries";
    h.model = model.str();
    h.commandLine = frameCommandLine(commandArgs());
    h.renderer = r.description();
    return h;
}

// Renders the frames of the plan's range that are not complete on disk; prints progress unless quiet.
void renderFrames(const FlybyJob& job, const FlybyPlan& plan, const galaxy::Bounds& bounds, galaxy::FrameRenderer& renderer,
                  const FrameHeader& header)
{
    namespace fs = std::filesystem;
    const auto t0 = std::chrono::steady_clock::now();
    int rendered = 0, skipped = 0;
    double renderSeconds = 0.0; // this run's own frames: the ETA is theirs, not the checks of the frames already there
    const int todo = plan.last - plan.first + 1;
    const std::atomic<bool>& stop = cancelOnSignal();
    for (int k = plan.first; k <= plan.last; ++k) {
        if (stop.load()) // between frames: every frame on disk is complete
            throw galaxy::Cancelled("interrupted before frame " + std::to_string(k) + ": " + std::to_string(rendered) +
                                    " frame(s) rendered in this run, every frame written is complete and kept (" + job.out +
                                    "); run the same command again to render the rest");
        const double t = plan.time(k);
        const galaxy::Camera cam(plan.specAt(k), bounds);
        const std::string sig = galaxy::flybySignature(
            {.frame = k, .frames = plan.frames, .time_s = t, .camera = cam.describe(), .march = job.march, .half = job.half,
             .source = header.source, .renderer = renderer.name()});
        const std::string file = (fs::path(job.out) / galaxy::flybyFrameName(k)).string();
        if (galaxy::flybyFrameComplete(file, plan.base.width, plan.base.height, sig)) {
            ++skipped;
            continue;
        }
        const auto tf = std::chrono::steady_clock::now();
        const galaxy::ImageRGB img = renderer.render(cam);
        std::ostringstream ts;
        ts << t;
        galaxy::writeExr(file, img, job.half,
                         {{"flyby", sig},
                          {"camera", cam.describe()},
                          {"model", header.model},
                          {"source", header.source},
                          {"frame", std::to_string(k)},
                          {"renderer", header.renderer},
                          {"time_s", ts.str()},
                          {"step_voxels", std::to_string(job.march.step)},
                          {"t_min", std::to_string(job.march.t_min)},
                          {"units", "linear, scene-referred (lin_rec709)"},
                          {"command_line", header.commandLine}},
                         /*dateTime=*/false, plan.playFps);
        ++rendered;
        renderSeconds += secondsSince(tf);
        if (!job.quiet) {
            const double per = renderSeconds / rendered;
            const int left = todo - rendered - skipped;
            std::fprintf(stderr, "flyby: frame %d/%d (t = %.3f s) %.2f s; %d left, ETA %.1f s\n", k, plan.frames, t,
                         secondsSince(tf), left, per * left);
        }
    }
    if (!job.quiet)
        std::fprintf(stderr, "flyby: frames %d..%d of %d: %d rendered, %d already complete, %.1f s -> %s\n", plan.first,
                     plan.last, plan.frames, rendered, skipped, secondsSince(t0), job.out.c_str());
}
} // namespace

// Room on disk for the frames not yet there (requireFrameRoom), before the first is rendered.
void requireMissingFrameRoom(const FlybyJob& job, const FlybyPlan& plan)
{
    namespace fs = std::filesystem;
    std::uint64_t missing = 0;
    std::error_code ec;
    for (int k = plan.first; k <= plan.last; ++k) missing += !fs::exists(fs::path(job.out) / galaxy::flybyFrameName(k), ec);
    requireFrameRoom(job.out, missing, plan.base.width, plan.base.height, job.half ? 6.0 : 12.0);
}

int runFlyby(const FlybyJob& given)
{
    namespace fs = std::filesystem;
#if !GALAXYVDB_WITH_GPU
    if (given.gpu) throw galaxy::InputError(std::string("--gpu: ") + kNoGpu);
#endif
    FlybyJob job = given;
    job.march.skip_empty = !job.noSkip;
    if (job.preview) job.march.step *= 2.0; // the frames' signature holds it: the final render replaces them
    limitThreads(job.threads);
    const galaxy::CameraSpec base = frameCamera(job);
    galaxy::OutputDir outDir(job.out, "flyby", job.force); // a folder galaxyvdb did not write is refused here
    // One writer at a time (two fly-bys into one folder would interleave their frames): a second is refused,
    // naming the first's pid. Runs of parts of one sequence (--start/--end, as batch's Slurm tasks split it)
    // share the folder, and exclude a whole run. A failure before the first output leaves no folder behind.
    const bool part = job.start != 1 || job.end >= 0;
    galaxy::DirLock lock(job.out, "flyby", part);
    lock.removeOnRelease(true);

    const galaxy::GalaxyVolume vol = galaxy::readVolume(job.in);
    for (const auto& w : vol.warnings) std::cerr << "galaxyvdb flyby: " << job.in << ": warning: " << w << "\n";
    const galaxy::Bounds bounds = galaxy::activeWorldBounds(vol);
    const FlybyPlan plan = planFlyby(job, base, bounds);
    std::unique_ptr<galaxy::FrameRenderer> renderer;
    if (!job.pathOnly) {
        // Per frame: the image (12 bytes a pixel), the GPU's RGBA read-back, half's clamped copy,
        // writer slack; the overlay's RGBA floats and 8-bit copy.
        double bpp = (job.gpu ? 12.0 + 16.0 : 12.0) + (job.half ? 12.0 : 0.0) + 4.0;
        if (job.overlay) bpp = std::max(bpp, 20.0);
        requireImageMemory("a fly-by frame", base.width, base.height, bpp);
        requireMissingFrameRoom(job, plan);
        renderer = makeRenderer(job, vol);
    }
    outDir.create();
    galaxy::saveCameraPath((fs::path(job.out) / "path.json").string(), plan.path);
    lock.removeOnRelease(false);
    if (job.pathOnly) return 0;

    if (job.overlay)
        galaxy::writeQuantized((fs::path(job.out) / "overlay.png").string(), base.width, base.height, 4,
                               galaxy::domeOverlay(galaxy::Camera(plan.specAt(plan.first), bounds)), 8);
    const int stale = galaxy::removeStaleFrameTemps(job.out, plan.first, plan.last);
    if (stale > 0 && !job.quiet) std::cerr << "flyby: removed " << stale << " temporary file(s) of an interrupted run\n";
    renderFrames(job, plan, bounds, *renderer, frameHeader(job, vol, *renderer));
    return 0;
}

} // namespace galaxyvdb
