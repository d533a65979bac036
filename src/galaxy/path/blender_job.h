#pragma once
// A Cycles render by the Blender add-on (blender/galaxyvdb_render.py), the part that is not running Blender: which
// frames, each frame's camera (galaxy::Camera: both renderers share one definition of every camera convention), the
// job file Blender reads, and the frames it finished written as galaxyvdb's EXRs. `galaxyvdb blender render` finds
// Blender, runs it (core/process.h) and calls BlenderFrameWriter::collect while it renders.
//
//   galaxy::BlenderJob job;  job.in = "g.vdb";  job.out = "shot";  job.path = "orbit";  job.camera = "perspective";
//   int total = 0;
//   const galaxy::BlenderFramePlan frames = galaxy::planBlenderFrames(job, galaxy::activeWorldBounds(vol), total);
//   const galaxy::BlenderFramePlan todo = galaxy::blenderFramesToRender(job, frames, total); // an interrupted run resumes
//   galaxy::writeFileAtomically(staging + "/job.json", galaxy::blenderJobJson(job, todo, volume, staging).dump(1));
//   galaxy::BlenderFrameWriter writer(job, todo, staging, total, commandLine, progress);
//   ... while Blender runs: writer.collect();
//
// A frame carries a galaxyvdb:flyby signature (camera, settings, source, Cycles' settings), so a rerun renders only
// the frames that are missing or were rendered otherwise, as flyby does (path/flyby.h).
#include "galaxy/image/image_io.h"
#include "galaxy/path/camera_path.h"
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"

#include <nlohmann/json_fwd.hpp>

#include <chrono>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace galaxy {

/// What a Cycles render is: the shot (as `galaxyvdb render` or `flyby` would take it) and Cycles' settings.
struct BlenderJob {
    std::string in, out;               ///< the volume file; the output folder (frame_00001.exr, ...)
    std::string material = "match";    ///< "match" (galaxyvdb's model, bounces 0) or "physical"
    std::string path;                  ///< a preset name or a camera path file; empty: one still
    std::string ocio;                  ///< OCIO config for the PNGs (empty: $OCIO, else the project's)
    std::string camera = "ortho";      ///< camera type name (parseCameraType)
    CameraSpec spec;                   ///< the still's camera, and the path's size, fov and inclination
    MarchSettings march;
    int frames = 0, start = 1, end = -1, samples = 64, bounces = -1, threads = 0, seed = 0;
    double fps = 0.0, tilt = 15.0, star_emission = 1.0;
    double subject_elevation = std::numeric_limits<double>::quiet_NaN(); ///< NaN: flyby's default
    PresetOptions preset;
    bool half = false, quiet = false;
    bool png = false; ///< also DIR/frame_NNNNN.png through OpenColorIO, as render --png
};

/// Checks the material, samples, bounces (a negative count becomes the material's default: 0 match, 8 physical),
/// the march settings and the star emission; throws InputError naming the flag. Returns a warning ("" if none).
std::string checkBlenderSettings(BlenderJob& job);

/// One frame of the job: its number, camera and time on the path (0 for a still).
struct BlenderFrame {
    int k;
    Camera cam;
    double time_s;
};
using BlenderFramePlan = std::vector<BlenderFrame>;

/// The frames to render: one still from job.spec, or job.start..job.end of a sequence along job.path exactly as
/// `galaxyvdb flyby` makes it (aim, frame count, clock; job.fps becomes the clock's rate). `total` is the
/// sequence's frame count. Throws InputError for a bad path, range, rate or size (a domemaster frame is square).
BlenderFramePlan planBlenderFrames(BlenderJob& job, const Bounds& bounds, int& total);

/// The frame's galaxyvdb:flyby signature: what changes its pixels (camera, step, half, source, and Cycles'
/// material, samples, bounces, seed and star emission), nothing that does not (folder, range, threads).
std::string blenderFrameSignature(const BlenderJob& job, const BlenderFrame& f, int total);

/// The planned frames not yet complete in job.out with the same signature.
BlenderFramePlan blenderFramesToRender(const BlenderJob& job, const BlenderFramePlan& frames, int total);

/// The camera record of blender/galaxyvdb/cameras.py: position and the right/up/back frame, sizes, fov.
nlohmann::json blenderCameraRecord(const Camera& c);

/// The job galaxyvdb_render.py reads: the volume, the settings and every frame's camera record, each frame
/// rendered to frameDir/frame_NNNNN.exr.
nlohmann::json blenderJobJson(const BlenderJob& job, const BlenderFramePlan& frames, const std::string& volumePath,
                              const std::filesystem::path& frameDir);

/// With job.png, the PNG of every planned frame whose EXR is complete but whose PNG is missing or older (a resumed
/// run, or one that rendered nothing): made from the EXR, as the frames just rendered were.
void writeMissingBlenderPngs(const BlenderJob& job, const BlenderFramePlan& frames);

/// This run's staging folder, OUT/.blender_staging-PID (its own name: a Blender job of another run never replaces
/// this one's), removed however the run ends. One a killed run left (its pid gone) is removed first; call it under
/// the output folder's lock.
struct BlenderStaging {
    std::filesystem::path dir;
    explicit BlenderStaging(const std::filesystem::path& out);
    ~BlenderStaging();
    BlenderStaging(const BlenderStaging&) = delete;
    BlenderStaging& operator=(const BlenderStaging&) = delete;
};

/// Writes the frames Blender finished: each one, as it appears in the staging folder (Blender's script renames it
/// there when complete), checked (its size) and written as OUT/frame_NNNNN.exr with galaxyvdb's attributes and its
/// signature, temp and rename, then removed from the staging folder. A wrong or unreadable frame throws before it
/// is written, and every frame written is complete. `progress` (may be empty) gets a line per frame written.
class BlenderFrameWriter {
public:
    BlenderFrameWriter(const BlenderJob& job, const BlenderFramePlan& frames, std::filesystem::path staging, int total,
                       std::string commandLine, std::function<void(const std::string&)> progress = {});

    /// Writes every staged frame not written yet; returns how many are written in all.
    int collect();
    int written() const { return mWritten; }

private:
    void write(const BlenderFrame& f, const std::filesystem::path& staged) const;

    const BlenderJob& mJob;
    const BlenderFramePlan& mFrames;
    std::filesystem::path mStaging;
    int mTotal;
    std::string mCommandLine, mRenderer;
    std::function<void(const std::string&)> mProgress;
    std::vector<bool> mDone;
    int mWritten = 0;
    double mFirst = 0.0; ///< seconds to the first frame written
    std::chrono::steady_clock::time_point mStart;
};

} // namespace galaxy
