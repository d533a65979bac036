#pragma once
// Memory and disk before the work: what this process can still allocate, and checks that refuse a job
// (with the estimate and what is available) before it allocates its buffers or writes its first file.
//
//   galaxy::requireMemory(std::uint64_t(w) * h * 28, "a 65536x65536 render", "choose a smaller --width/--height");
//   galaxy::requireDiskRoom("out/fly", frames * w * h * 3, "576 frames of 1280x720", "render fewer frames");
#include <cstdint>
#include <string>
#include <vector>

namespace galaxy {

struct AvailableMemory {
    std::uint64_t bytes = 0; ///< 0: unknown (no /proc/meminfo and no limit)
    std::string source;      ///< where the figure comes from, for messages
};

/// MemAvailable from /proc/meminfo, lowered to the address space left under a limit (ulimit -v,
/// RLIMIT_AS) when that is smaller: the limit minus what the process has mapped already (VmSize).
AvailableMemory availableMemory();

/// "1.5 GiB", "640 MiB", "12 KiB".
std::string formatBytes(std::uint64_t bytes);

/// Throws InputError "<what> needs about X of memory, but only Y is available (<source>); <hint>"
/// when `bytes` exceeds the available memory. Does nothing when that is unknown.
void requireMemory(std::uint64_t bytes, const std::string& what, const std::string& hint = {});

/// Jobs done in order, each started while the one before it may still run (two at a time), split into runs done one
/// after another: a run ends between two neighbours whose peaks (bytes) do not fit in `available` together, so that
/// only jobs that fit together overlap (a job too large even alone is left to its own requireMemory). The index of
/// each run's first job: {0} for one run, {} for no jobs; `available` 0 (unknown) makes one run.
std::vector<size_t> pairedRuns(const std::vector<std::uint64_t>& peaks, std::uint64_t available);

/// Throws IoError naming `dir` when the folder (or, while it does not exist, its nearest existing parent) is not
/// writable, or when its file system has less than `bytes` free for this user: "<what> need(s) at least about X
/// of disk, but only Y is free there; <hint>". Does nothing when the free space cannot be read.
void requireDiskRoom(const std::string& dir, std::uint64_t bytes, const std::string& what, const std::string& hint = {});

} // namespace galaxy
