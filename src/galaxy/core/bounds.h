#pragma once
// World-space axis-aligned bounds, in glm like every consumer (cameras, paths, the viewer, recon's
// observed view), so that framing a volume needs no OpenVDB type. vdb/volume.h makes them from a
// volume (activeWorldBounds); shape.h from a column model (shapeBounds).
#include <glm/vec3.hpp>

namespace galaxy {

/// MODEL.md §9 frames the faces of the active voxels.
struct Bounds {
    glm::dvec3 min{0.0}, max{0.0};
    bool empty = true;
    glm::dvec3 centre() const { return 0.5 * (min + max); }
    glm::dvec3 size() const { return max - min; }
};

} // namespace galaxy
