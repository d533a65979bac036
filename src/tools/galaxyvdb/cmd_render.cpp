// galaxyvdb render: the reference CPU ray-marcher (MODEL.md §5, §9) to a linear EXR (and a
// display-referred PNG through OpenColorIO).
#include "commands.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"
#include "galaxy/image/image_io.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/vdb/volume_io.h"

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

namespace galaxyvdb {

void addCameraOptions(CLI::App* c, CameraOptions& o)
{
    c->add_option("--camera", o.camera, "ortho | perspective | fisheye")->capture_default_str();
    c->add_option("--width", o.spec.width, "Image width")->capture_default_str();
    c->add_option("--height", o.spec.height, "Image height")->capture_default_str();
    c->add_option("--inclination", o.spec.inclination_deg, "Degrees; 0 = face-on")->capture_default_str();
    c->add_option("--azimuth", o.spec.azimuth_deg, "Degrees about the galaxy's axis")->capture_default_str();
    c->add_option("--roll", o.spec.roll_deg, "Degrees about the view axis")->capture_default_str();
    c->add_option("--distance", o.spec.distance, "Perspective/fisheye distance from the centre (world units; default 2.5 x radius)");
    c->add_option("--fov", o.spec.fov_deg, "Field of view in degrees (perspective vertical, default 45; fisheye, default 180)");
    c->add_option("--step", o.march.step, "Step length in voxels (accuracy knob)")->capture_default_str();
    c->add_option("--tmin", o.march.t_min, "Stop a ray when its transmittance falls below this")->capture_default_str();
}

void finishCameraOptions(CameraOptions& o) { o.spec.type = galaxy::parseCameraType(o.camera); }

void addRenderCommand(CLI::App& app, Runner& run)
{
    struct Opts {
        std::string in, out, png;
        CameraOptions cam;
        bool half = false, noSkip = false, quiet = false;
        double exposure = std::numeric_limits<double>::quiet_NaN();
        std::string display = "sRGB", view = "Standard", ocio;
        int threads = 0;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* c = app.add_subcommand("render", "Render a galaxy VDB with the reference CPU ray-marcher");
    c->add_option("input", o->in, "Input VDB file")->required();
    c->add_option("-o,--output", o->out, "Output scene-linear EXR (.exr; for a PNG use --png)")->required();
    addCameraOptions(c, o->cam);
    c->add_flag("--half", o->half, "Write a half-float EXR");
    c->add_flag("--no-skip", o->noSkip, "March the whole bounds (no empty-space skipping)");
    c->add_option("--png", o->png, "Also write a display-referred PNG through OpenColorIO");
    c->add_option("--exposure", o->exposure, "PNG exposure in stops (default: automatic)")->check(finiteNumber());
    c->add_option("--display", o->display, "OCIO display for the PNG")->capture_default_str();
    c->add_option("--view", o->view, "OCIO view for the PNG")->capture_default_str();
    c->add_option("--ocio", o->ocio, "OCIO config (default: $OCIO, else the project's config beside the binary, <bin>/../share/galaxyvdb/ocio/config.ocio)");
    c->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->callback([&run, o] { run = [o] {
        limitThreads(o->threads);
        finishCameraOptions(o->cam);
        o->cam.march.skip_empty = !o->noSkip;
        // Check everything before any work or output: nothing is written when one of them is wrong.
        checkExrOutput(o->out);
        galaxy::AtomicFile{o->out}; // its folder exists (creates nothing)
        galaxy::DisplayOptions d;
        if (!o->png.empty()) {
            galaxy::checkDisplayImagePath(o->png);
            d.config = o->ocio;
            d.display = o->display;
            d.view = o->view;
            galaxy::checkDisplayOptions(d);
            if (std::isinf(o->exposure)) throw galaxy::InputError("--exposure must be finite");
        }
        const galaxy::GalaxyVolume vol = galaxy::readVolume(o->in);
        for (const auto& w : vol.warnings) std::cerr << "galaxyvdb render: " << o->in << ": warning: " << w << "\n";
        const galaxy::Camera cam(o->cam.spec, galaxy::activeWorldBounds(vol));
        const galaxy::RayMarcher rm(vol, o->cam.march);
        // The image (12 bytes a pixel), a working copy for --half or --png, writer slack.
        requireImageMemory("a render", o->cam.spec.width, o->cam.spec.height, 12.0 + (o->half || !o->png.empty() ? 12.0 : 0.0) + 4.0);
        Progress p("render", o->quiet);
        const auto t0 = std::chrono::steady_clock::now();
        const galaxy::ImageRGB img = rm.render(cam, [&p](double f) { p(f); });
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        p.done();
        const galaxy::MarchStats st = rm.stats();
        std::ostringstream model;
        model << "albedo " << vol.model.albedo << " r_v " << vol.model.r_v << " direct_emission "
              << vol.model.direct_emission << " p_table " << vol.model.p_table.P.size() << " entries";
        galaxy::ImageAttributes attrs{{"camera", cam.describe()},
                                      {"model", model.str()},
                                      {"source", o->in},
                                      {"step_voxels", std::to_string(o->cam.march.step)},
                                      {"t_min", std::to_string(o->cam.march.t_min)},
                                      {"command_line", commandLine()},
                                      {"units", "linear, scene-referred (lin_rec709)"}};
        galaxy::writeExr(o->out, img, o->half, attrs);
        if (!o->png.empty()) {
            d.exposure_stops = std::isnan(o->exposure) ? galaxy::autoExposureStops(img) : o->exposure;
            galaxy::writeDisplayPng(o->png, img, d);
        }
        if (!o->quiet) {
            std::cerr << "render: " << img.width << "x" << img.height << ", " << st.samples << " samples, "
                      << (secs > 0 ? st.samples / secs / 1e6 : 0.0) << " M samples/s, " << secs << " s\n";
        }
        return 0;
    }; });
}

} // namespace galaxyvdb
