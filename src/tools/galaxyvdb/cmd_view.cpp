// galaxyvdb view: the GLSL viewer, interactive (GLFW window) or headless (EGL, no display).
#include "commands.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"
#include "galaxy/core/stats.h"
#if GALAXYVDB_WITH_GPU
#include "galaxy/gpu/display_pass.h"
#include "galaxy/gpu/gl_context.h"
#include "galaxy/gpu/gpu_renderer.h"
#include "galaxy/gpu/viewer.h"
#endif
#include "galaxy/image/image_io.h"
#include "galaxy/vdb/volume_io.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <vector>

namespace galaxyvdb {

#if !GALAXYVDB_WITH_GPU
void addViewCommand(CLI::App&, Runner&) {} // main answers `view` with kNoGpu
#else
namespace {

// The options of `galaxyvdb view`.
struct Opts {
    std::string in, out, png, screenshot = "galaxyvdb_screenshot.exr";
    CameraOptions cam;
    bool headless = false, half = false, quiet = false, force = false;
    double exposure = std::numeric_limits<double>::quiet_NaN();
    galaxy::DisplayOptions display;
    int exitAfter = 0, bench = 0;
    std::string path;
    int frames = 0, start = 1, end = -1;
    double fps = 0.0, tilt = 15.0, duration = -1.0;
    double gpuLimitMb = 0.0;
};

// --headless --path: the frames of a camera path as `flyby --gpu` renders them.
int runViewPath(const Opts& o, std::size_t gpuLimit)
{
    if (!o.headless) throw galaxy::InputError("--path renders frames headless: add --headless -o DIR");
    if (o.bench > 0 || !o.png.empty()) throw galaxy::InputError("--path writes EXR frames only (grade them for PNG)");
    FlybyJob job;
    job.in = o.in;
    job.out = o.out;
    job.path = o.path;
    job.camera = o.cam.spec.type == galaxy::CameraType::Fisheye ? "fisheye" : "perspective";
    job.frames = o.frames;
    job.fps = o.fps;
    job.start = o.start;
    job.end = o.end;
    job.width = o.cam.spec.width;
    job.height = o.cam.spec.height;
    job.fov = o.cam.spec.fov_deg;
    job.tilt = o.tilt;
    if (o.cam.spec.inclination_deg != 0.0) job.preset.inclination_deg = o.cam.spec.inclination_deg;
    job.preset.duration_s = o.duration;
    job.march = o.cam.march;
    job.noSkip = !o.cam.march.skip_empty;
    job.half = o.half;
    job.quiet = o.quiet;
    job.gpu = true;
    job.gpu_limit_bytes = gpuLimit;
    job.force = o.force;
    return runFlyby(job);
}

// The interactive window (galaxy/gpu/viewer.h).
void runViewWindow(const Opts& o, const galaxy::GalaxyVolume& vol, std::size_t gpuLimit)
{
    galaxy::ViewerOptions v;
    v.camera = o.cam.spec;
    if (v.camera.type == galaxy::CameraType::Ortho && v.camera.inclination_deg == 0.0) {
        v.camera.type = galaxy::CameraType::Perspective; // orbiting starts from a perspective view
        v.camera.inclination_deg = 50.0;
    }
    v.march = o.cam.march;
    v.display = o.display;
    v.display.exposure_stops = std::isnan(o.exposure) ? 0.0 : o.exposure;
    v.screenshot = o.screenshot;
    v.exit_after_frames = o.exitAfter;
    v.max_gpu_bytes = gpuLimit;
    galaxy::runViewer(vol, v);
}

// --bench N: N frames timed after a warm-up one, to stdout.
void printBench(galaxy::GpuRenderer& gpu, const galaxy::HeadlessGl& gl, const galaxy::Camera& cam, int frames, double setupMs)
{
    const std::vector<double> warm = gpu.timeFrames(cam, 1);
    std::vector<double> ms = gpu.timeFrames(cam, frames);
    std::cout << "gl: " << gl.description() << "\n"
              << "camera: " << cam.describe() << "\n"
              << "size: " << cam.spec().width << "x" << cam.spec().height << "\n"
              << "gpu_bytes: " << gpu.gpuBytes() << "\n"
              << "setup_ms: " << setupMs << "\n"
              << "first_frame_ms: " << warm[0] << "\n"
              << "frame_ms:";
    for (double m : ms) std::cout << " " << m;
    std::cout << "\nmedian_ms: " << galaxy::median(ms) << "\n";
}

// One frame headless (EGL) to -o, and its --png through OpenColorIO's GPU path; or --bench.
int runViewHeadless(const Opts& o, const galaxy::GalaxyVolume& vol, std::size_t gpuLimit)
{
    galaxy::HeadlessGl gl;
    if (!o.quiet) std::cerr << "galaxyvdb view: " << gl.description() << "\n";
    const galaxy::Camera cam(o.cam.spec, galaxy::activeWorldBounds(vol));
    const auto tSetup = std::chrono::steady_clock::now();
    galaxy::GpuRenderer gpu(vol, o.cam.march, gpuLimit);
    const double setupMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tSetup).count();
    // The display transform is built (and the OCIO display/view checked) before anything is written.
    std::unique_ptr<galaxy::DisplayPass> pass;
    if (!o.png.empty()) pass = std::make_unique<galaxy::DisplayPass>(o.display);
    if (o.bench > 0) {
        printBench(gpu, gl, cam, o.bench, setupMs);
        if (o.out.empty()) return 0;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const galaxy::ImageRGB img = gpu.render(cam);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    galaxy::writeExr(o.out, img, o.half,
                     {{"camera", cam.describe()}, {"renderer", "galaxyvdb view --headless (GLSL)"}, {"gl", gl.description()},
                      {"source", o.in}, {"step_voxels", std::to_string(o.cam.march.step)}, {"command_line", commandLine()}});
    if (!o.png.empty()) {
        const double ev = std::isnan(o.exposure) ? galaxy::autoExposureStops(img) : o.exposure;
        galaxy::ImageRGB d = pass->apply(img, ev);
        galaxy::DisplayOptions raw = o.display;
        raw.view = "Raw"; // already display-referred: quantise only
        galaxy::writeDisplayPng(o.png, d, {.config = raw.config, .display = raw.display, .view = "Raw"});
    }
    if (!o.quiet) {
        std::cerr << "view: " << img.width << "x" << img.height << " in " << secs * 1000.0 << " ms, "
                  << gpu.gpuBytes() << " bytes of grids on the GPU\n";
    }
    return 0;
}

int runView(Opts& o)
{
    finishCameraOptions(o.cam);
    if (o.headless && o.out.empty() && o.bench == 0) throw galaxy::InputError("--headless needs -o OUT.exr");
    if (!o.headless && !o.out.empty()) throw galaxy::InputError("-o is for --headless (interactive: --screenshot)");
    if (!o.headless && (o.bench > 0 || !o.png.empty())) throw galaxy::InputError("--bench and --png need --headless");
    const std::size_t gpuLimit = std::size_t(o.gpuLimitMb * 1024.0 * 1024.0);
    if (!o.path.empty()) return runViewPath(o, gpuLimit);
    if (o.force) throw galaxy::InputError("--force is for --path (a folder of frames)");
    // Check everything before any work or output: nothing is written when one of them is wrong.
    if (!o.out.empty()) {
        checkExrOutput(o.out);
        galaxy::AtomicFile{o.out}; // its folder exists (creates nothing)
    }
    if (!o.png.empty()) {
        galaxy::checkDisplayImagePath(o.png);
        galaxy::checkDisplayOptions(o.display);
    }
    if (o.headless) {
        // The GPU's RGBA read-back and the image (16 + 12 bytes a pixel), half's clamped copy, the
        // PNG's display pass (RGBA up and back, its result, 8 bits), slack.
        const double bpp = 16.0 + 12.0 + (o.half ? 12.0 : 0.0) + (o.png.empty() ? 0.0 : 16.0 + 16.0 + 12.0 + 3.0) + 4.0;
        requireImageMemory("a headless frame", o.cam.spec.width, o.cam.spec.height, bpp);
    }
    const galaxy::GalaxyVolume vol = galaxy::readVolume(o.in);
    for (const auto& w : vol.warnings) std::cerr << "galaxyvdb view: " << o.in << ": warning: " << w << "\n";
    if (!o.headless) {
        runViewWindow(o, vol, gpuLimit);
        return 0;
    }
    return runViewHeadless(o, vol, gpuLimit);
}

} // namespace

void addViewCommand(CLI::App& app, Runner& run)
{
    auto o = std::make_shared<Opts>();
    CLI::App* c = app.add_subcommand(
        "view",
        "GLSL viewer (OpenGL 4.3+): an interactive window, or one frame without a display with --headless -o OUT.exr.\n"
        "The camera flags mean what they mean for render; the window opens at --width x --height, and the\n"
        "default ortho face-on camera starts the window as perspective at inclination 50 (orbiting needs a\n"
        "perspective view). Keys: left drag orbit (fly: look), scroll zoom (fly: speed), F orbit/fly,\n"
        "W A S D Q E fly, [ ] step /2 x2, - = exposure -1/+1 stop, C cycle camera, R reset, P screenshot,\n"
        "Esc quit. The title bar shows the frame time. No display or no OpenGL 4.3 is an error (exit 1).");
    c->add_option("input", o->in, "Input VDB file")->required();
    c->add_flag("--headless", o->headless, "Render one frame without a display (EGL) to -o");
    c->add_option("-o,--output", o->out, "Headless: output linear EXR (required unless --bench)");
    addCameraOptions(c, o->cam);
    c->add_flag("--half", o->half, "Headless: write a half-float EXR");
    c->add_option("--png", o->png, "Headless: also write a PNG through OpenColorIO's GPU path");
    c->add_option("--exposure", o->exposure, "Exposure in stops (headless PNG default: automatic; window default: 0)")->check(finiteNumber());
    c->add_option("--display", o->display.display, "OCIO display")->capture_default_str();
    c->add_option("--view", o->display.view, "OCIO view")->capture_default_str();
    c->add_option("--ocio", o->display.config, "OCIO config (default: $OCIO, else the project's)");
    c->add_option("--screenshot", o->screenshot, "Interactive: where P saves a linear EXR")->capture_default_str();
    c->add_option("--exit-after-frames", o->exitAfter, "Interactive: quit after N full frames, saving a screenshot")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--gpu-memory-limit", o->gpuLimitMb,
                  "Refuse grids needing more than this many MiB of GPU storage (default: the device's "
                  "shader storage block limit)")
        ->check(CLI::PositiveNumber);
    c->add_option("--bench", o->bench,
                  "Headless: time N frames after one warm-up frame (draw + glFinish, no read-back) and print "
                  "them to stdout, with the set-up time (NanoVDB conversion, shader compile, upload) apart")
        ->check(CLI::PositiveNumber);
    c->add_option("--path", o->path,
                  "Headless: render a camera path (a preset of flyby, or a JSON file) as a frame sequence into the "
                  "folder -o, resumably, as `galaxyvdb flyby --gpu` (perspective, or fisheye = domemaster)");
    c->add_option("--frames", o->frames, "--path: number of frames")->check(positiveNumber());
    c->add_option("--fps", o->fps, "--path: frames per second on the path's clock (default 24, as flyby)")->check(positiveNumber());
    c->add_option("--start", o->start, "--path: first frame to render")->capture_default_str();
    c->add_option("--end", o->end, "--path: last frame to render (default: the last)");
    c->add_option("--tilt", o->tilt, "--path with --camera fisheye: dome tilt in degrees")->capture_default_str();
    c->add_option("--duration", o->duration, "--path with a preset: its duration in seconds");
    c->add_flag("--force", o->force, "--path: write into the folder -o even if galaxyvdb did not write it (nothing in it is deleted)");
    c->add_flag("-q,--quiet", o->quiet, "Less output");
    c->callback([&run, o] { run = [o] { return runView(*o); }; });
}
#endif

} // namespace galaxyvdb
