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
#include "galaxy/gpu/gl_context.h"
#include "galaxy/gpu/gpu_renderer.h"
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
    c->add_option("--frames", o->frames, "Number of frames (default: the path's duration x fps); alone, spread evenly over the path");
    c->add_option("--fps", o->fps, "Frames per second on the path's clock, written into the frames for grade (default: 24; "
                                   "--frames alone spreads the frames over the path and tags them 24)");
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
    c->add_flag("--half", o->half, "Write half-float EXRs");
    c->add_flag("--no-skip", o->noSkip, "March the whole bounds (no empty-space skipping)");
    c->add_flag("--path-only", o->pathOnly, "Only write DIR/path.json (the resolved path, e.g. for Blender or the viewer)");
    c->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
    c->add_flag("--force", o->force, "Write into the output folder even if galaxyvdb did not write it (nothing in it is deleted)");
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->add_flag("--gpu", o->gpu, "Render with the GLSL ray-marcher headless (EGL) instead of the CPU reference");
    c->callback([&run, o] { run = [o] { return runFlyby(*o); }; });
}

int runFlyby(const FlybyJob& job)
{
    {
        FlybyJob copy = job;
        FlybyJob* o = &copy;
        namespace fs = std::filesystem;
        limitThreads(o->threads);
        o->march.skip_empty = !o->noSkip;

        // Camera.
        galaxy::CameraSpec base;
        base.type = galaxy::parseCameraType(o->camera);
        if (base.type == galaxy::CameraType::Ortho) throw galaxy::InputError("flyby cameras are perspective or fisheye, not ortho");
        const bool fisheye = base.type == galaxy::CameraType::Fisheye;
        base.width = o->width > 0 ? o->width : (fisheye ? 1024 : 1280);
        base.height = o->height > 0 ? o->height : (fisheye ? 1024 : 720);
        if (fisheye && base.width != base.height)
            throw galaxy::InputError("a domemaster frame is square (1024, 2048, 4096...), got " + std::to_string(base.width) +
                                     "x" + std::to_string(base.height));
        base.dome = fisheye;
        base.dome_tilt_deg = o->tilt;
        if (o->overlay && !fisheye) throw galaxy::InputError("--overlay needs --camera fisheye (a domemaster)");
        galaxy::OutputDir outDir(o->out, "flyby", o->force); // a folder galaxyvdb did not write is refused here

        // Volume and path.
        const galaxy::GalaxyVolume vol = galaxy::readVolume(o->in);
        for (const auto& w : vol.warnings) std::cerr << "galaxyvdb flyby: " << o->in << ": warning: " << w << "\n";
        const galaxy::Bounds bounds = galaxy::activeWorldBounds(vol);
        if (!galaxy::isPresetName(o->path) && !fs::exists(o->path)) {
            std::string names;
            for (const auto& p : galaxy::presetNames()) names += (names.empty() ? "" : ", ") + p;
            throw galaxy::InputError("--path " + o->path + ": neither a preset (" + names + ") nor an existing camera path file");
        }
        const bool preset = galaxy::isPresetName(o->path);
        const double elevation = !std::isnan(o->subjectElevation) ? o->subjectElevation
                                                                  : galaxy::defaultSubjectElevation(preset, fisheye);
        // Aimed once, in the keyframes: path.json holds the path as rendered (render it again with the default 0).
        const galaxy::CameraPath path = galaxy::aimSubject(
            preset ? galaxy::makePresetPath(o->path, bounds, o->preset) : galaxy::loadCameraPath(o->path), elevation);
        // Check everything before writing anything.
        if (o->fps < 0.0 || !std::isfinite(o->fps)) throw galaxy::InputError("--fps must be positive");
        if (o->frames < 0) throw galaxy::InputError("--frames must be at least 1");
        // Frames on the path's clock at --fps (default 24), or --frames alone spread over the path.
        const double clockFps = o->frames > 0 && o->fps == 0.0 ? 0.0 : (o->fps > 0.0 ? o->fps : galaxy::kDefaultFps);
        const double playFps = clockFps > 0.0 ? clockFps : galaxy::kDefaultFps; // tagged in every frame, for grade
        const int frames = o->frames > 0 ? o->frames : galaxy::flybyFrameCount(path, clockFps);
        if (frames < 1 && !o->pathOnly) throw galaxy::InputError("the path is shorter than one frame at " + std::to_string(clockFps) + " fps; give --frames N");
        const int first = o->start, last = o->end < 0 ? frames : o->end;
        if (!o->pathOnly && (first < 1 || last > frames || first > last))
            throw galaxy::InputError("frame range " + std::to_string(first) + ".." + std::to_string(last) +
                                     " is not within 1.." + std::to_string(frames));
        auto specAt = [&](int k) {
            galaxy::CameraSpec s = galaxy::cameraSpecAt(path, galaxy::flybyFrameTime(path, k, frames, clockFps), base);
            if (fisheye) s.fov_deg = -1.0; // a path's fov is the perspective one; domes have a fixed fov
            if (o->fov > 0.0) s.fov_deg = o->fov;
            return s;
        };
        if (!o->pathOnly) galaxy::Camera(specAt(first), bounds); // a bad camera spec throws here
        if (!o->pathOnly) {
            // Per frame: the image (12 bytes a pixel), the GPU's RGBA read-back, half's clamped copy,
            // writer slack; the overlay's RGBA floats and 8-bit copy.
            double bpp = (o->gpu ? 12.0 + 16.0 : 12.0) + (o->half ? 12.0 : 0.0) + 4.0;
            if (o->overlay) bpp = std::max(bpp, 20.0);
            requireImageMemory("a fly-by frame", base.width, base.height, bpp);
        }
        std::unique_ptr<galaxy::RayMarcher> marcher;            // ... and bad march settings here
        std::unique_ptr<galaxy::HeadlessGl> gl;                 // ... or no OpenGL 4.3 / a too large grid
        std::unique_ptr<galaxy::GpuRenderer> gpu;
        if (!o->pathOnly && !o->gpu) marcher = std::make_unique<galaxy::RayMarcher>(vol, o->march);
        if (!o->pathOnly && o->gpu) {
            gl = std::make_unique<galaxy::HeadlessGl>();
            gpu = std::make_unique<galaxy::GpuRenderer>(vol, o->march, o->gpu_limit_bytes);
            if (!o->quiet) std::cerr << "flyby: GLSL ray-marcher on " << gl->description() << "\n";
        }
        const auto renderFrame = [&](const galaxy::Camera& cam) { return gpu ? gpu->render(cam) : marcher->render(cam); };
        const std::string renderer = o->gpu ? "glsl" : "cpu";
        const std::string commandLine = frameCommandLine(commandArgs());
        outDir.create();
        galaxy::saveCameraPath((fs::path(o->out) / "path.json").string(), path);
        if (o->pathOnly) return 0;

        if (o->overlay) {
            const galaxy::Camera cam(specAt(first), bounds);
            galaxy::writeQuantized((fs::path(o->out) / "overlay.png").string(), base.width, base.height, 4,
                                   galaxy::domeOverlay(cam), 8);
        }
        const int stale = galaxy::removeStaleFrameTemps(o->out, first, last);
        if (stale > 0 && !o->quiet) std::cerr << "flyby: removed " << stale << " temporary file(s) of an interrupted run\n";

        // The source's name and size, not its path: machines sharing a sequence may mount it elsewhere.
        const std::string source = fs::path(o->in).filename().string() + " (" + std::to_string(fs::file_size(o->in)) + " bytes)";
        std::ostringstream model;
        model << "albedo " << vol.model.albedo << " r_v " << vol.model.r_v << " direct_emission " << vol.model.direct_emission
              << " p_table " << vol.model.p_table.P.size() << " entries";
        const auto t0 = std::chrono::steady_clock::now();
        int rendered = 0, skipped = 0;
        const int todo = last - first + 1;
        for (int k = first; k <= last; ++k) {
            const double t = galaxy::flybyFrameTime(path, k, frames, clockFps);
            const galaxy::Camera cam(specAt(k), bounds);
            std::ostringstream sig;
            sig << "frame " << k << "/" << frames << " t " << t << "; " << cam.describe() << "; step "
                << o->march.step << " t_min " << o->march.t_min << " skip " << o->march.skip_empty << " half " << o->half
                << "; " << source << "; renderer " << renderer;
            const std::string file = (fs::path(o->out) / galaxy::flybyFrameName(k)).string();
            if (galaxy::flybyFrameComplete(file, base.width, base.height, sig.str())) {
                ++skipped;
                continue;
            }
            const auto tf = std::chrono::steady_clock::now();
            const galaxy::ImageRGB img = renderFrame(cam);
            std::ostringstream ts;
            ts << t;
            // No timings in the header, and the command line without -o, the range and threads: a resumed
            // frame, or one rendered on another machine of a split, is bitwise the same file.
            galaxy::writeExr(file, img, o->half,
                             {{"flyby", sig.str()},
                              {"camera", cam.describe()},
                              {"model", model.str()},
                              {"source", source},
                              {"frame", std::to_string(k)},
                              {"renderer", o->gpu ? "galaxyvdb GLSL ray-marcher (" + gl->description() + ")" : "galaxyvdb CPU reference ray-marcher"},
                              {"time_s", ts.str()},
                              {"step_voxels", std::to_string(o->march.step)},
                              {"t_min", std::to_string(o->march.t_min)},
                              {"units", "linear, scene-referred (lin_rec709)"},
                              {"command_line", commandLine}},
                             /*dateTime=*/false, playFps);
            ++rendered;
            if (!o->quiet) {
                const double el = secondsSince(t0), per = el / rendered;
                const int left = todo - rendered - skipped;
                std::fprintf(stderr, "flyby: frame %d/%d (t = %.3f s) %.2f s; %d left, ETA %.1f s\n", k, frames, t,
                             secondsSince(tf), left, per * left);
            }
        }
        if (!o->quiet) {
            std::fprintf(stderr, "flyby: frames %d..%d of %d: %d rendered, %d already complete, %.1f s -> %s\n", first, last,
                         frames, rendered, skipped, secondsSince(t0), o->out.c_str());
        }
        return 0;
    }
}

} // namespace galaxyvdb
