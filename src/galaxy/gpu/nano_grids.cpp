// OpenVDB -> NanoVDB conversion: the only file that includes NanoVDB's converter (slow to compile).
#include "galaxy/gpu/nano_grids.h"

#include "galaxy/core/error.h"
#include "galaxy/render/raymarch.h"

#include <nanovdb/util/OpenToNanoVDB.h>

#include <cstring>

namespace galaxy {

NanoBuffer buildNanoBuffer(const GalaxyVolume& vol)
{
    NanoBuffer out;
    const openvdb::BoolGrid::Ptr mask = buildMarchMask(vol);
    if (mask->activeVoxelCount() == 0) return out;
    out.empty = false;
    out.march_box = marchBounds(*mask);

    // Density widened to the mask: the added voxels hold 0 (the background).
    openvdb::FloatGrid::Ptr dens = vol.density->deepCopy();
    dens->tree().topologyUnion(mask->tree());
    auto dHandle = nanovdb::openToNanoVDB(*dens);
    auto iHandle = nanovdb::openToNanoVDB(*vol.illumination);
    nanovdb::GridHandle<nanovdb::HostBuffer> cHandle;
    if (vol.star_color_map) cHandle = nanovdb::openToNanoVDB(*vol.star_color_map);
    const auto aligned = [](size_t n) { return (n + 31) / 32 * 32; };
    const size_t dSize = aligned(dHandle.size()), iSize = aligned(iHandle.size()), cSize = aligned(cHandle.size());
    if (dSize + iSize + cSize > 0xffffffffull) throw InputError("the grids need more than 4 GiB on the GPU");
    out.words.assign((dSize + iSize + cSize) / 4, 0u);
    char* base = reinterpret_cast<char*>(out.words.data());
    std::memcpy(base, dHandle.data(), dHandle.size());
    std::memcpy(base + dSize, iHandle.data(), iHandle.size());
    if (cSize) std::memcpy(base + dSize + iSize, cHandle.data(), cHandle.size());
    out.density_offset = 0;
    out.illumination_offset = std::uint32_t(dSize);
    out.star_color_offset = std::uint32_t(dSize + iSize);
    out.has_star_color = cSize > 0;
    out.star_color_plane = out.has_star_color && vol.star_color_plane;
    return out;
}

} // namespace galaxy
