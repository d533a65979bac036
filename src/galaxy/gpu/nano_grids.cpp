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
    const size_t dSize = (dHandle.size() + 31) / 32 * 32, iSize = (iHandle.size() + 31) / 32 * 32;
    if (dSize + iSize > 0xffffffffull) throw InputError("the grids need more than 4 GiB on the GPU");
    out.words.assign((dSize + iSize) / 4, 0u);
    std::memcpy(out.words.data(), dHandle.data(), dHandle.size());
    std::memcpy(reinterpret_cast<char*>(out.words.data()) + dSize, iHandle.data(), iHandle.size());
    out.density_offset = 0;
    out.illumination_offset = std::uint32_t(dSize);
    return out;
}

} // namespace galaxy
