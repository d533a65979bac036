#pragma once
// Reading and writing galaxy volumes as OpenVDB files (MODEL.md §2, §7).
//
//   galaxy::writeVolume("out.vdb", vol, {.half = true});   // temp file, renamed when complete
//   galaxy::GalaxyVolume v = galaxy::readVolume("out.vdb"); // validated; throws IoError
#include "galaxy/vdb/volume.h"

#include <nlohmann/json_fwd.hpp>

#include <string>

namespace galaxy {

struct WriteOptions {
    bool half = false; ///< store float grids as 16-bit half (values are read back as float)
};

/// Writes density, illumination (and emission where present) as fog volumes with the file-level
/// metadata of MODEL.md §7. The data goes to a temporary file beside `path`, renamed over `path` only
/// when complete; on failure nothing is left behind. Compression: Blosc where the OpenVDB build has
/// it, otherwise zip, plus the active mask.
void writeVolume(const std::string& path, const GalaxyVolume& vol, const WriteOptions& opt = {});

/// Reads and validates a galaxy volume. Throws IoError naming `path` and the problem for: a missing
/// or unreadable file, a file that is not a VDB, a truncated file, a missing `density` or
/// `illumination` grid, a grid of the wrong type, a non-uniform, non-invertible or mismatched
/// transform, a non-zero background, negative or non-finite values, and malformed metadata. Missing
/// metadata keys fall back to MODEL.md's defaults and are listed in `warnings`.
GalaxyVolume readVolume(const std::string& path);

/// What `galaxyvdb info` prints: grids, types, active voxels, bounds, voxel size, memory, file size,
/// metadata.
nlohmann::json describeVolumeFile(const std::string& path);

} // namespace galaxy
