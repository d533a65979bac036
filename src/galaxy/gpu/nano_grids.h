#pragma once
// The galaxy's grids as one NanoVDB buffer for the GPU (PNanoVDB in GLSL reads it from a shader
// storage buffer). Only the sparse trees go to the GPU: no dense 3D textures of the domain.
#include "galaxy/vdb/volume.h"

#include <cstdint>
#include <vector>

namespace galaxy {

struct NanoBuffer {
    std::vector<std::uint32_t> words; ///< the grids, each 32-byte aligned
    std::uint32_t density_offset = 0; ///< byte offsets of the grids in `words`
    std::uint32_t illumination_offset = 0;
    std::uint32_t star_color_offset = 0; ///< the star-colour map (Vec3f), when has_star_color
    bool has_star_color = false;
    bool star_color_plane = false;    ///< the map is a plane (GalaxyVolume::star_color_plane): sampled at index z = 0
    openvdb::CoordBBox march_box;     ///< marchBounds() of the march mask
    bool empty = true;                ///< nothing active: every ray is black
};

/// Converts density (with its topology widened to the march mask, so that the tree itself tells the
/// shader where samples are zero), illumination and the star-colour map (if any) to NanoVDB.
NanoBuffer buildNanoBuffer(const GalaxyVolume& vol);

} // namespace galaxy
