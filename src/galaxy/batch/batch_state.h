#pragma once
// The files that record a batch's progress in its folder (batch.h): per galaxy DIR/status/NAME.json, per fly-by
// frame range DIR/status/NAME.frames_FIRST-LAST.json, and DIR/plan.json. Every write is temp + rename.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace galaxy {

/// What a finished output was: its size and the FNV-1a 64 hash of its bytes (hex). A rerun redoes an output whose
/// file no longer matches (truncated, overwritten, garbage), not only a missing one.
struct FileSignature {
    std::int64_t bytes = -1;
    std::string fnv1a64;
    bool operator==(const FileSignature&) const = default;
};
/// The file's signature (bytes -1 when it cannot be read).
FileSignature fileSignature(const std::string& path);

struct GalaxyState {
    std::string status;     ///< "" (never run) | running | rendering (fly-by frames pending) | ok | failed
    std::string recon_key;  ///< reconKey() of the reconstruction in DIR/NAME (set when it completed)
    std::string stills_key; ///< rendersKey() of the stills (set when they completed and the fly-by folder was cleared)
    std::string run;        ///< the plan's run id of the last work on it
    double seconds = 0;     ///< of that work (recon and stills; locally the fly-by too)
    std::string error;
    int pid = 0;            ///< the process that last worked on it, on `host` (alive while "running")
    std::string host;
    std::map<std::string, FileSignature> files; ///< finished outputs (paths relative to DIR/NAME) and their signatures
    /// Records `rel`'s signature now (after the step that wrote it).
    void sign(const std::string& dir, const std::string& rel) { files[rel] = fileSignature(dir + "/" + rel); }
    /// Whether `rel` is there and is what was recorded (true for a state from before signatures, when it exists).
    bool intact(const std::string& dir, const std::string& rel) const;
};
/// Whether a state says "running" but its process, on this host, is gone (a killed batch);
/// false where that cannot be known (another host, or no pid recorded).
bool stateIsStale(const GalaxyState& s);
GalaxyState readState(const std::string& dir, const std::string& name); ///< empty when missing or unreadable
void writeState(const std::string& dir, const std::string& name, const GalaxyState& s);

struct ChunkState {
    std::string run, status, error;
    int first = 0, last = 0;
    double seconds = 0;
};
void writeChunkState(const std::string& dir, const std::string& name, const ChunkState& s);
std::vector<ChunkState> readChunkStates(const std::string& dir, const std::string& name);

/// The run id in DIR/plan.json ("" without one).
std::string readPlanRun(const std::string& dir);
/// DIR/plan.json, checked: the galaxies' names (non-empty strings without '/'), actions, frames (integers 0 to
/// 1000000) and frame chunks ([first, last] within them), the strings and the start time. Throws IoError naming
/// the file and what is wrong for a damaged or tampered plan (a "frames" of 2e9 made --status loop for ever; a
/// string made it an internal json error); InputError-free, so a reader can tell "not a batch folder" (no file).
nlohmann::json readCheckedPlan(const std::string& dir);
/// Whether DIR/plan.json lists work for the galaxy (true without a plan).
bool planNeedsWork(const std::string& dir, const std::string& name);

/// Creates DIR (marked "batch"; a foreign non-empty folder is refused unless force) with status/ and logs/.
void prepareBatchDir(const std::string& dir, bool force);

/// "still_060" for inclination 60 (fractions: "still_012p5").
std::string stillName(double inclination);

} // namespace galaxy
