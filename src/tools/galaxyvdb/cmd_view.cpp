// galaxyvdb view: the GLSL viewer, interactive (GLFW window) or headless (EGL, no display).
#include "commands.h"

#include "galaxy/gpu/display_pass.h"
#include "galaxy/gpu/gl_context.h"
#include "galaxy/gpu/gpu_renderer.h"
#include "galaxy/gpu/viewer.h"
#include "galaxy/vdb/volume_io.h"

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

namespace galaxyvdb {

void addViewCommand(CLI::App& app, Runner& run)
{
    struct Opts {
        std::string in, out, png, screenshot = "galaxyvdb_screenshot.exr";
        CameraOptions cam;
        bool headless = false, half = false, quiet = false;
        double exposure = std::numeric_limits<double>::quiet_NaN();
        galaxy::DisplayOptions display;
        int exitAfter = 0;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* c = app.add_subcommand("view", "GLSL viewer: interactive window, or --headless -o OUT.exr");
    c->add_option("input", o->in, "Input VDB file")->required();
    c->add_flag("--headless", o->headless, "Render one frame without a display (EGL) to -o");
    c->add_option("-o,--output", o->out, "Headless: output linear EXR");
    addCameraOptions(c, o->cam);
    c->add_flag("--half", o->half, "Headless: write a half-float EXR");
    c->add_option("--png", o->png, "Headless: also write a PNG through OpenColorIO's GPU path");
    c->add_option("--exposure", o->exposure, "Exposure in stops (default: automatic)");
    c->add_option("--display", o->display.display, "OCIO display")->capture_default_str();
    c->add_option("--view", o->display.view, "OCIO view")->capture_default_str();
    c->add_option("--ocio", o->display.config, "OCIO config (default: $OCIO, else the project's)");
    c->add_option("--screenshot", o->screenshot, "Interactive: where P saves a linear EXR")->capture_default_str();
    c->add_option("--exit-after-frames", o->exitAfter, "Interactive: quit after N full frames, saving a screenshot");
    c->add_flag("-q,--quiet", o->quiet, "Less output");
    c->callback([&run, o] { run = [o] {
        finishCameraOptions(o->cam);
        if (o->headless && o->out.empty()) throw galaxy::InputError("--headless needs -o OUT.exr");
        const galaxy::GalaxyVolume vol = galaxy::readVolume(o->in);
        for (const auto& w : vol.warnings) std::cerr << "galaxyvdb view: " << o->in << ": warning: " << w << "\n";
        if (!o->headless) {
            galaxy::ViewerOptions v;
            v.camera = o->cam.spec;
            if (v.camera.type == galaxy::CameraType::Ortho && v.camera.inclination_deg == 0.0) {
                v.camera.type = galaxy::CameraType::Perspective; // orbiting starts from a perspective view
                v.camera.inclination_deg = 50.0;
            }
            v.march = o->cam.march;
            v.display = o->display;
            v.display.exposure_stops = std::isnan(o->exposure) ? 0.0 : o->exposure;
            v.screenshot = o->screenshot;
            v.exit_after_frames = o->exitAfter;
            galaxy::runViewer(vol, v);
            return 0;
        }
        galaxy::HeadlessGl gl;
        if (!o->quiet) std::cerr << "galaxyvdb view: " << gl.description() << "\n";
        const galaxy::Camera cam(o->cam.spec, galaxy::activeWorldBounds(vol));
        galaxy::GpuRenderer gpu(vol, o->cam.march);
        const auto t0 = std::chrono::steady_clock::now();
        const galaxy::ImageRGB img = gpu.render(cam);
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        galaxy::writeExr(o->out, img, o->half,
                         {{"camera", cam.describe()}, {"renderer", "galaxyvdb view --headless (GLSL)"}, {"gl", gl.description()},
                          {"source", o->in}, {"step_voxels", std::to_string(o->cam.march.step)}, {"command_line", commandLine()}});
        if (!o->png.empty()) {
            galaxy::DisplayPass pass(o->display);
            const double ev = std::isnan(o->exposure) ? galaxy::autoExposureStops(img) : o->exposure;
            galaxy::ImageRGB d = pass.apply(img, ev);
            galaxy::DisplayOptions raw = o->display;
            raw.view = "Raw"; // already display-referred: quantise only
            galaxy::writeDisplayPng(o->png, d, {.config = raw.config, .display = raw.display, .view = "Raw"});
        }
        if (!o->quiet) {
            std::cerr << "view: " << img.width << "x" << img.height << " in " << secs * 1000.0 << " ms, "
                      << gpu.gpuBytes() << " bytes of grids on the GPU\n";
        }
        return 0;
    }; });
}

} // namespace galaxyvdb
