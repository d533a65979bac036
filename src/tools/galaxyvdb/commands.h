#pragma once
// Subcommands of the galaxyvdb tool. Each registers its options on `app` and sets `run`, which main
// calls inside its one try/catch. Commands parse, call the library and report; no physics here.
#include "galaxy/render/camera.h"
#include "galaxy/path/camera_path.h"
#include "galaxy/render/raymarch.h"

#include <CLI/CLI.hpp>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace galaxyvdb {

using Runner = std::function<int()>;

/// What `view` and `flyby --gpu` say in a build configured with -DGALAXYVDB_WITH_GPU=OFF (exit 1).
inline constexpr const char* kNoGpu = "built without GPU support (GALAXYVDB_WITH_GPU=OFF)";

void addSynthCommand(CLI::App& app, Runner& run);
void addRenderCommand(CLI::App& app, Runner& run);
void addInfoCommand(CLI::App& app, Runner& run);
void addTableCommand(CLI::App& app, Runner& run);
void addViewCommand(CLI::App& app, Runner& run); ///< registers nothing when built without GPU support
void addReconCommand(CLI::App& app, Runner& run);
void addFlybyCommand(CLI::App& app, Runner& run);
void addGradeCommand(CLI::App& app, Runner& run);
void addBakeCommand(CLI::App& app, Runner& run);
void addBlenderCommand(CLI::App& app, Runner& run);
void addBatchCommand(CLI::App& app, Runner& run);
void addGeometryCommand(CLI::App& app, Runner& run); ///< pre-processing alone: centre, PA, inclination, cues

/// CLI11 checks for numbers that have no "default" value to fall back on: a given --fps or --frames must be positive
/// (0 is an error, not "the default"), a given --exposure finite (NaN and infinities are flag errors, exit 2).
inline CLI::Validator numberCheck(bool positive)
{
    return CLI::Validator(
        [positive](std::string& s) {
            try {
                const double v = std::stod(s);
                if (!std::isfinite(v)) return "must be a finite number, got " + s;
                return positive && !(v > 0.0) ? "must be positive (there is no 0 for \"the default\": leave it out), got " + s
                                              : std::string();
            } catch (const std::exception&) {
                return "must be a number, got " + s;
            }
        },
        positive ? "POSITIVE" : "FINITE");
}
inline CLI::Validator finiteNumber() { return numberCheck(false); }
inline CLI::Validator positiveNumber() { return numberCheck(true); }

/// The camera and march flags shared by `render` and `view` (same names, same meaning).
struct CameraOptions {
    std::string camera = "ortho";
    galaxy::CameraSpec spec;
    galaxy::MarchSettings march;
};
void addCameraOptions(CLI::App* c, CameraOptions& o);
/// Parses the camera type into spec (throws InputError).
void finishCameraOptions(CameraOptions& o);

/// A fly-by as `galaxyvdb flyby` runs it (and `galaxyvdb view --headless --path`, with gpu set).
struct FlybyJob {
    std::string in, out, path, camera = "perspective";
    int frames = 0, start = 1, end = -1, threads = 0, width = -1, height = -1;
    double fps = 0.0, fov = -1.0, tilt = 15.0;
    double subjectElevation = std::nan(""); ///< degrees; NaN: a preset on a dome 40 (the sweet spot), else 0
    galaxy::PresetOptions preset;
    galaxy::MarchSettings march;
    bool half = false, noSkip = false, quiet = false, overlay = false, pathOnly = false;
    bool force = false;               ///< write into an output folder galaxyvdb did not write
    bool preview = false;             ///< half the width and height, twice the step: a quick look at the path
    bool gpu = false;                 ///< the GLSL ray-marcher (EGL, headless) instead of the CPU reference
    std::size_t gpu_limit_bytes = 0;  ///< gpu: refuse grids larger than this (0: the device's limit)
};
/// Renders (or resumes) the sequence; throws galaxy errors.
int runFlyby(const FlybyJob& job);

/// Progress on stderr, with elapsed time and ETA = elapsed (1 - f) / f (none before 2%): one updating bar on a
/// terminal, plain lines otherwise.
class Progress {
public:
    Progress(std::string name, bool quiet);
    /// A single-stage job: plain lines every 10%.
    void operator()(double fraction);
    /// A job of named stages with details (recon): plain lines on every stage change and every detail.
    void operator()(double fraction, const std::string& stage, const std::string& detail);
    /// A single-stage job's closing line: "NAME: done in Xs".
    void done();
private:
    double elapsed() const;
    static double eta(double elapsed, double fraction);
    std::string mName, mLastStage;
    bool mQuiet, mTty;
    int mLastDecile = -1, mLastWidth = -1;
    double mStart;
};

/// Memory before allocation: refuses (InputError, naming the estimate and the available memory) an
/// image job whose buffers, `bytesPerPixel` for each of width x height pixels, would not fit.
void requireImageMemory(const std::string& what, int width, int height, double bytesPerPixel);

/// Disk before the first frame: refuses (IoError naming `dir`, with both figures) `frames` frames of width x
/// height into `dir` when its file system has less free than a quarter of their raw size, `rawBytesPerPixel`
/// each (zip's best on these mostly black frames), so that a full disk is said at once, not after hours.
void requireFrameRoom(const std::string& dir, std::uint64_t frames, int width, int height, double rawBytesPerPixel);

/// `-o` of render and view --headless writes a linear EXR: any other extension is an InputError that
/// points to --png for a display-referred picture.
void checkExrOutput(const std::string& path);
/// From now on SIGINT (Ctrl-C) and SIGTERM set the returned flag instead of killing the process: the command stops at
/// its next check, keeps what it finished, and throws galaxy::Cancelled saying so (main exits 130).
const std::atomic<bool>& cancelOnSignal();
/// Throws InputError unless `path` ends in .csv (any case): a table never lands on a .vdb or .exr.
void checkCsvOutput(const std::string& path);
/// Throws InputError unless a movie's `path` ends in .mp4, .mov, .m4v or .mkv (any case), before any frame is graded.
void checkMovieOutput(const std::string& path);

/// "a b c" from argv, for provenance; commandArgs() the words themselves.
std::string commandLine();
const std::vector<std::string>& commandArgs();
void setCommandLine(int argc, char** argv);

/// Limits TBB's threads for the rest of the process (0 = all cores).
void limitThreads(int n);

} // namespace galaxyvdb
