#pragma once
// `galaxyvdb batch`: a catalogue (batch/catalog.h) reconstructed and rendered galaxy by galaxy into one folder.
//
//   DIR/.galaxyvdb            the marker ("galaxyvdb batch")
//   DIR/NAME/                 as `galaxyvdb recon -o DIR/NAME` writes it, plus stills/ and flyby/ when asked for
//   DIR/status/NAME.json      the galaxy's state: status, the keys of what is done, seconds, error
//   DIR/logs/NAME.log         the output of its recon, render and flyby sub-processes
//   DIR/plan.json             this run: the catalogue, what each galaxy needs, when it started
//   DIR/summary.json          name, status (ok | failed | skipped), seconds, psnr_db, active_voxels, vdb_bytes, error
//   DIR/index.html            a thumbnail per galaxy linking to its report.html
//
// Resuming: a galaxy is skipped when its state is ok, its keys (a hash of its input files' contents and its recon
// options; of its render plan) are those of the catalogue now, and its outputs are all there. A reconstruction that
// is current is not redone when only the renders changed. Each step runs as a sub-process (core/process.h).
#include "galaxy/batch/catalog.h"

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace galaxy {

struct BatchOptions {
    std::string out;                   ///< DIR
    std::string exe;                   ///< the galaxyvdb binary the steps run
    int jobs = 0;                      ///< galaxies at once (0: as many as the thread budget allows)
    int threads = 0;                   ///< the thread budget (0: all cores)
    bool force = false;                ///< passed to recon and flyby (write over folders galaxyvdb did not write)
    const std::atomic<bool>* cancel = nullptr;
};

struct GalaxyOutcome {
    std::string name;
    std::string status = "failed";     ///< ok | failed | skipped
    double seconds = 0;                ///< wall time of this run's work on it
    double psnr_db = 0;                ///< mean over the fitted channels of fit.json's face-on PSNR (NaN: none)
    std::int64_t active_voxels = -1;   ///< the density grid's (-1: no volume)
    std::int64_t vdb_bytes = -1;
    std::string error;
};

/// What a galaxy still needs.
struct GalaxyNeeds {
    bool recon = false, stills = false;
    std::vector<std::pair<int, int>> frame_chunks; ///< fly-by frame ranges to render (1-based, inclusive)
    bool any() const { return recon || stills || !frame_chunks.empty(); }
};
/// Compares the galaxy's state and outputs with the catalogue. `chunk` frames per range (0: one range).
GalaxyNeeds galaxyNeeds(const Catalog& c, size_t index, const std::string& dir, int chunk = 0);

/// Throws IoError naming `dir` when its disk lacks a quarter of a rough size of what `needs` will write (each
/// recon's folder, stills and missing frames), or is not writable; nothing is written first.
void requireBatchRoom(const Catalog& c, const std::string& dir, const std::vector<GalaxyNeeds>& needs);

/// Recon and stills (when needed) of galaxy `index`; with `flyby`, also its fly-by and its final state.
/// Never throws for the galaxy's own failure (the outcome says failed); throws for a batch-level problem.
GalaxyOutcome runGalaxy(const Catalog& c, size_t index, const BatchOptions& o, int threads, bool flyby);
/// Frames first..last of the galaxy's fly-by (a Slurm task); the outcome of this range only.
GalaxyOutcome runFlybyChunk(const Catalog& c, size_t index, const BatchOptions& o, int threads, int first, int last);
/// After the fly-by tasks: the galaxy's final state (ok when every frame is there) and its outcome.
GalaxyOutcome finishGalaxy(const Catalog& c, size_t index, const std::string& dir);

/// Progress of a local run.
struct BatchProgress {
    int done = 0, running = 0, left = 0, failed = 0, skipped = 0;
    double eta_seconds = -1;           ///< < 0: not known yet
    const GalaxyOutcome* finished = nullptr; ///< the galaxy that just finished, if any
};

/// Runs the whole catalogue on this machine: galaxies in parallel, jobs x threads within the budget. Creates DIR
/// (refusing a foreign folder unless force), writes plan.json, the galaxies, summary.json and index.html.
/// Throws Error when `cancel` is set (the children are stopped; complete galaxies stay, a rerun resumes).
std::vector<GalaxyOutcome> runBatchLocal(const Catalog& c, const BatchOptions& o,
                                         const std::function<void(const BatchProgress&)>& progress = {});

/// The jobs x threads split of a thread budget over `galaxies` (jobs = 0: automatic).
std::pair<int, int> splitThreads(int budget, int jobs, int galaxies);

/// DIR/plan.json: the catalogue path, the mode, the start time and per galaxy what it needs (or "skip").
void writePlan(const Catalog& c, const std::string& dir, const std::string& mode, const std::vector<GalaxyNeeds>& needs);

/// Reads DIR/NAME/fit.json into the outcome's numbers (missing file: left as they are).
void readFitNumbers(const std::string& dir, GalaxyOutcome& g);

/// summary.json and index.html. Throws IoError.
void writeSummary(const std::string& dir, const std::vector<GalaxyOutcome>& outcomes);
/// The summary as a text table.
std::string summaryTable(const std::vector<GalaxyOutcome>& outcomes);

/// The fly-by's contact sheet in a galaxy's folder, what index.html shows of it (a browser cannot show EXR frames).
inline constexpr const char* kFlybyStrip = "flyby_strip.png";
/// Writes galaxyDir/flyby_strip.png: up to eight of the fly-by's `frames` frames, evenly spaced from the first to the
/// last, 240 px wide each, four to a row, through the default display transform (as the stills). Throws IoError for a
/// missing or bad frame.
void writeFlybyStrip(const std::string& galaxyDir, int frames);

/// Progress read from DIR alone (plan.json and the states): counts, frames, ETA, per galaxy a line.
std::string batchStatus(const std::string& dir);

} // namespace galaxy
