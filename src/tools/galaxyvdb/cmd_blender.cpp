// galaxyvdb blender render: the same shot as `galaxyvdb render` (a still) or `galaxyvdb flyby` (a
// sequence), rendered by Blender's Cycles headless with the add-on in blender/ (the "match" or the
// "physical" material), into DIR/frame_00001.exr, ... as flyby names them.
//
//   galaxyvdb blender render g.vdb -o shot --camera perspective --inclination 60 --width 1280 --height 720
//   galaxyvdb blender render g.vdb -o dome --camera fisheye --path dome-tour --frames 240 --start 1 --end 120
//
// Every camera is computed by galaxy::Camera (the frames, the job file and the frame writer are the library's,
// galaxy/path/blender_job.h), and handed to Blender as a record (position and
// the right/up/back frame), so both renderers share one definition of every camera convention. Blender
// writes each frame into a staging folder of its own inside DIR (temp and rename there too); each frame it finished
// is written while it renders the next, as a linear EXR with galaxyvdb's attributes, temp-and-rename.
// A frame carries a galaxyvdb:flyby signature (camera, settings, source, Cycles' settings), so a rerun
// renders only the frames that are missing or were rendered otherwise, as flyby does. A missing Blender
// or a bad file leaves no frame; a Blender error keeps the frames it finished before it. One run at a time writes
// into a DIR (galaxy::DirLock): a second is refused at once, naming the first one's pid.
#include "commands.h"

#include "galaxy/core/atomic_dir.h"
#include "galaxy/core/atomic_file.h"
#include "galaxy/core/data_dir.h"
#include "galaxy/core/error.h"
#include "galaxy/core/process.h"
#include "galaxy/path/blender_job.h"
#include "galaxy/vdb/volume_io.h"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

namespace galaxyvdb {
namespace {
namespace fs = std::filesystem;

/// The command's flags: the job, and what only the command uses.
struct BlenderArgs {
    galaxy::BlenderJob job;
    CameraOptions cam;
    std::string blender;
    bool force = false, jobOnly = false;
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

struct BlenderTools {
    std::string blender, addon, ocio;
};

/// Blender's run over the frames to render: the baked copy when the match material needs one, the job file, the
/// process; each frame written as soon as Blender finished it. A Blender error keeps the frames written before it.
void renderWithBlender(const galaxy::BlenderJob& o, galaxy::GalaxyVolume& vol, const galaxy::BlenderFramePlan& todo, int total, bool bake,
                       const BlenderTools& tools, galaxy::DirLock& lock)
{
    galaxy::BlenderStaging staging(o.out);
    std::string volumePath = fs::absolute(o.in).string();
    if (bake) {
        vol.emission = galaxy::bakeEmission(vol);
        volumePath = fs::absolute(staging.dir / "baked.vdb").string();
        galaxy::writeVolume(volumePath, vol);
    }
    const std::string jobFile = (staging.dir / "job.json").string();
    galaxy::writeFileAtomically(jobFile, galaxy::blenderJobJson(o, todo, volumePath, fs::absolute(staging.dir)).dump(1) + "\n");

    const auto t0 = std::chrono::steady_clock::now();
    if (!o.quiet) std::cerr << "blender: Cycles, " << o.material << " material, " << todo.size() << " of " << total
                            << " frame(s) to render, " << o.samples << " samples, " << o.bounces << " bounces (" << tools.blender << ")\n";
    const auto progress = [&o](const std::string& line) { if (!o.quiet) std::cerr << "blender: " << line << "\n"; };
    galaxy::BlenderFrameWriter writer(o, todo, staging.dir, total, commandLine(), progress);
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

int runBlenderRender(BlenderArgs a)
{
    galaxy::BlenderJob& o = a.job;
    o.camera = a.cam.camera;
    o.spec = a.cam.spec;
    o.march = a.cam.march;
    // Blender reads a path starting with "//" as relative to the .blend file (its cwd here), POSIX as "/": absolute
    // and normal before anything is written or handed to Blender (-o //x wrote into Blender's cwd).
    o.out = fs::absolute(o.out).lexically_normal().string();
    o.in = fs::absolute(o.in).lexically_normal().string();
    limitThreads(o.threads);
    if (const std::string warning = galaxy::checkBlenderSettings(o); !warning.empty()) std::cerr << "galaxyvdb blender render: warning: " << warning << "\n";
    BlenderTools tools;
    tools.blender = a.jobOnly ? std::string() : findBlender(a.blender);
    tools.addon = findAddon();
    tools.ocio = !o.ocio.empty() ? o.ocio : galaxy::defaultOcioConfigPath();
    if (!fs::is_regular_file(tools.ocio)) // Blender aborts (SIGABRT) on a missing $OCIO file: check it first
        throw galaxy::InputError("OCIO config " + tools.ocio + " not found (--ocio or $OCIO)");
    galaxy::OutputDir outDir(o.out, "blender render", a.force);
    // One writer per folder for the whole run: a second run is refused here, naming this one's pid. A folder this
    // run created is removed again when it fails before its first frame (a failure leaves no output at all).
    galaxy::DirLock lock(o.out, "blender render");
    lock.removeOnRelease(true);

    galaxy::GalaxyVolume vol = galaxy::readVolume(o.in);
    for (const auto& w : vol.warnings) std::cerr << "galaxyvdb blender render: " << o.in << ": warning: " << w << "\n";
    const galaxy::Bounds bounds = galaxy::activeWorldBounds(vol);
    int total = 0;
    const galaxy::BlenderFramePlan frames = galaxy::planBlenderFrames(o, bounds, total);
    const galaxy::CameraSpec& s0 = frames.front().cam.spec();
    requireImageMemory("a Cycles frame", s0.width, s0.height, 16.0 * 3 + 12.0 + 4.0); // Blender's RGBA passes, ours

    outDir.create();
    const galaxy::BlenderFramePlan todo = galaxy::blenderFramesToRender(o, frames, total);
    const bool bake = o.material == "match" && !vol.emission; // the match material reads the baked j_c
    if (a.jobOnly) { // what Blender would get, nothing baked or staged: frame files as they will be named
        nlohmann::json job = galaxy::blenderJobJson(o, todo, fs::absolute(o.in).string(), fs::absolute(o.out));
        job["bake_emission"] = bake;
        galaxy::writeFileAtomically((fs::path(o.out) / "job.json").string(), job.dump(1) + "\n");
        lock.removeOnRelease(false);
        return 0;
    }
    requireFrameRoom(o.out, todo.size(), s0.width, s0.height, 12.0); // before Blender starts: its frames are float RGB
    if (todo.empty()) {
        if (!o.quiet) std::fprintf(stderr, "blender: all %zu frame(s) already complete in %s (same settings); nothing to render\n",
                                   frames.size(), o.out.c_str());
        galaxy::writeMissingBlenderPngs(o, frames);
        lock.removeOnRelease(false);
        return 0;
    }
    renderWithBlender(o, vol, todo, total, bake, tools, lock);
    galaxy::writeMissingBlenderPngs(o, frames);
    return 0;
}

} // namespace

void addBlenderCommand(CLI::App& app, Runner& run)
{
    auto a = std::make_shared<BlenderArgs>();
    galaxy::BlenderJob* o = &a->job;
    CLI::App* b = app.add_subcommand("blender", "Blender/Cycles: headless renders with the galaxyvdb add-on (blender/)");
    b->require_subcommand(1);
    CLI::App* c = b->add_subcommand("render", "Render a still or a camera path with Cycles, as galaxyvdb render/flyby would");
    c->add_option("input", o->in, "Input VDB file")->required();
    c->add_option("-o,--output", o->out, "Output folder: frame_00001.exr, ... (linear EXR, as flyby names them)")->required();
    addCameraOptions(c, a->cam);
    c->add_option("--material", o->material, "match (galaxyvdb's model, bounces 0) | physical (path-traced scattering)")->capture_default_str();
    c->add_option("--path", o->path, "A camera path: a preset (orbit, approach, flythrough, dome-tour) or a JSON file");
    c->add_option("--frames", o->frames, "Frames along --path (default: the path's duration x fps); alone, spread evenly over the path");
    c->add_option("--fps", o->fps, "Frames per second on the path's clock (default 24), as flyby");
    c->add_option("--start", o->start, "First frame to render (1-based)")->capture_default_str();
    c->add_option("--end", o->end, "Last frame to render (default: the last)");
    c->add_option("--tilt", o->tilt, "Domemaster tilt in degrees (fisheye with --path)")->capture_default_str();
    c->add_option("--subject-elevation", o->subject_elevation,
                  "Aim the path's look-at point DEG above the view direction, as flyby (default: presets on a domemaster 40, else 0)");
    c->add_option("--duration", o->preset.duration_s, "Presets: the path's duration in seconds");
    c->add_option("--samples", o->samples, "Cycles samples per pixel")->capture_default_str();
    c->add_option("--bounces", o->bounces, "Cycles volume bounces (default: 0 for match, 8 for physical)");
    c->add_option("--star-emission", o->star_emission, "physical: the stars' emission, in L_ill per voxel length")->capture_default_str();
    c->add_option("--seed", o->seed, "Cycles seed")->capture_default_str();
    c->add_option("--ocio", o->ocio, "OCIO config passed to Blender as $OCIO (default: $OCIO, else the project's)");
    c->add_option("--blender", a->blender, "Blender executable (default: $GALAXYVDB_BLENDER, else blender on PATH)");
    c->add_option("--threads", o->threads, "Threads (0 = all cores)")->capture_default_str();
    c->add_flag("--half", o->half, "Write half-float EXRs");
    c->add_flag("--png", o->png, "Also write DIR/frame_NNNNN.png beside each EXR, display-referred through OpenColorIO (as render --png)");
    c->add_flag("--job-only", a->jobOnly, "Only write DIR/job.json (the cameras and settings Blender would get)");
    c->add_flag("--force", a->force, "Write into an output folder galaxyvdb did not write (nothing in it is deleted)");
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->callback([&run, a] { run = [a] { return runBlenderRender(*a); }; });
}

} // namespace galaxyvdb
