// galaxyvdb grade: linear EXR frames -> display-referred PNG/TIFF through OpenColorIO (display, view,
// look, exposure), 8 or 16 bits, and optionally an MP4 through ffmpeg.
//
//   galaxyvdb grade fly/frame_*.exr -o fly/png --view Filmic --look "High Contrast" --exposure 1.5
//   galaxyvdb grade dome/frame_*.exr -o dome/p3 --display "Display P3" --bits 16 --format tif
//   galaxyvdb grade fly/frame_*.exr -o fly/png --movie fly/fly.mp4 --fps 24
#include "commands.h"

#include "galaxy/core/atomic_dir.h"
#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"
#include "galaxy/image/image_io.h"
#include "galaxy/image/movie.h"
#include "galaxy/image/ocio_util.h"
#include "galaxy/path/flyby.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>

namespace galaxyvdb {

void addGradeCommand(CLI::App& app, Runner& run)
{
    struct Opts {
        std::vector<std::string> in;
        std::string out, movie, format = "png";
        galaxy::DisplayOptions display;
        int bits = 8;
        double fps = 0.0; // 0: the frames' own (galaxyvdb:fps / framesPerSecond), else galaxy::kDefaultFps
        bool autoExposure = false, quiet = false, force = false;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* c = app.add_subcommand("grade", "Linear EXRs -> display-referred PNG/TIFF (OpenColorIO), optionally an MP4");
    c->add_option("inputs", o->in, "Input scene-linear EXR files (in frame order; not PNGs)")->required();
    c->add_option("-o,--output", o->out, "Output folder (created if missing): <input name>.png|tif")->required();
    c->add_option("--display", o->display.display, "OCIO display")->capture_default_str();
    c->add_option("--view", o->display.view, "OCIO view")->capture_default_str();
    c->add_option("--look", o->display.look, "OCIO look (default: none)");
    c->add_option("--exposure", o->display.exposure_stops, "Exposure in stops, applied in scene-linear")->capture_default_str()->check(finiteNumber());
    c->add_flag("--auto-exposure", o->autoExposure,
                "One exposure for the whole sequence from the first frame (99.5th percentile -> 0.8), added to --exposure");
    c->add_option("--bits", o->bits, "8 or 16")->capture_default_str();
    c->add_option("--format", o->format, "png | tif")->capture_default_str();
    c->add_option("--ocio,--config", o->display.config, "OCIO config, as in render, recon and view (--config: the old name) (default: $OCIO, else the project's config beside the binary, <bin>/../share/galaxyvdb/ocio/config.ocio)");
    c->add_option("--movie", o->movie, "Also encode the graded frames into this MP4 with ffmpeg");
    c->add_option("--fps", o->fps, "Movie frame rate (default: the rate the first frame carries, as flyby writes it, else 24)")->check(positiveNumber());
    c->add_flag("--force", o->force, "Write into the output folder even if galaxyvdb did not write it (nothing in it is deleted)");
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->callback([&run, o] { run = [o] {
        namespace fs = std::filesystem;
        // Check everything before writing anything.
        if (o->bits != 8 && o->bits != 16) throw galaxy::InputError("--bits must be 8 or 16, got " + std::to_string(o->bits));
        if (o->format == "tiff") o->format = "tif";
        if (o->format != "png" && o->format != "tif") throw galaxy::InputError("--format must be png or tif, got '" + o->format + "'");
        if (!std::isfinite(o->display.exposure_stops)) throw galaxy::InputError("--exposure must be finite");
        galaxy::displayProcessor(o->display); // unknown display/view/look: the error lists the available ones
        if (!o->movie.empty()) {
            checkMovieOutput(o->movie);
            if (galaxy::ffmpegPath().empty())
                throw galaxy::InputError(o->movie + ": --movie needs ffmpeg, which is not on PATH (install the Debian "
                                         "package ffmpeg); nothing was written");
            if (o->fps < 0.0 || !std::isfinite(o->fps)) throw galaxy::InputError("--fps must be positive");
            // Its folder exists, or is the output folder (created below).
            const auto folder = [](fs::path p) {
                p = p.lexically_normal();
                return p.filename().empty() && p.has_parent_path() ? p.parent_path() : p;
            };
            if (folder(fs::path(o->movie).parent_path()) != folder(o->out)) galaxy::AtomicFile{o->movie};
        }
        std::set<std::string> names;
        std::vector<std::string> outputs;
        for (const auto& f : o->in) {
            if (!fs::is_regular_file(f)) throw galaxy::IoError(f, "no such file");
            galaxy::checkExrInput(f); // a PNG is display-referred already: grading it again would be wrong
            const std::string name = fs::path(f).stem().string() + "." + o->format;
            if (!names.insert(name).second) throw galaxy::InputError(f + ": two inputs would both be graded to " + name);
            outputs.push_back((fs::path(o->out) / name).string());
        }
        double fps = o->fps; // the movie's: --fps, else the frames' own, else the tools' default
        if (!o->movie.empty() && fps == 0.0) fps = galaxy::exrFramesPerSecond(o->in.front());
        if (!o->movie.empty() && fps == 0.0) fps = galaxy::kDefaultFps;
        galaxy::OutputDir outDir(o->out, "grade", o->force); // a folder galaxyvdb did not write is refused here
        galaxy::DirLock lock(o->out, "grade"); // one writer at a time: a second is refused with the first's pid
        outDir.create();

        galaxy::DisplayOptions d = o->display;
        for (size_t i = 0; i < o->in.size(); ++i) {
            const galaxy::ImageRGB img = galaxy::readExr(o->in[i]);
            if (i == 0 && o->autoExposure) d.exposure_stops += galaxy::autoExposureStops(img);
            galaxy::writeDisplayImage(outputs[i], img, d, o->bits);
            if (!o->quiet && (o->in.size() < 20 || (i + 1) % 10 == 0 || i + 1 == o->in.size()))
                std::fprintf(stderr, "grade: %zu/%zu %s\n", i + 1, o->in.size(), outputs[i].c_str());
        }
        if (!o->movie.empty()) {
            galaxy::encodeMovie(outputs, fps, o->movie);
            if (!o->quiet) std::fprintf(stderr, "grade: wrote %s (%zu frames at %g fps)\n", o->movie.c_str(), outputs.size(), fps);
        }
        return 0;
    }; });
}

} // namespace galaxyvdb
