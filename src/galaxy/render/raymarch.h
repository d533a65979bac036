#pragma once
// The reference CPU ray-marcher (MODEL.md §5): marches each camera ray through the active region of
// the grids in steps of `step` voxels, samples kappa_V and L_ill trilinearly at each step's midpoint,
// and integrates every step exactly with the per-sample maths of shaders/model.glsl.h (shared with
// the GLSL viewer). Empty space (inactive tiles and leaves) is skipped with OpenVDB's
// VolumeRayIntersector; the step positions are anchored at the ray's entry into the bounds, so
// skipping changes which steps are taken, never where they fall.
//
//   galaxy::RayMarcher rm(volume, {.step = 1.0});
//   galaxy::ImageRGB img = rm.render(galaxy::Camera(spec, galaxy::activeWorldBounds(volume)));
#include "galaxy/image/image_io.h"
#include "galaxy/render/camera.h"
#include "galaxy/vdb/volume.h"

#include <glm/vec3.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>

namespace galaxy {

struct MarchSettings {
    double step = 1.0;     ///< step length in voxels (1 = the paper's "voxel length intervals")
    double t_min = 1e-4;   ///< stop when max_c T_c falls below this
    bool skip_empty = true; ///< false marches the whole bounds (for tests and benchmarks)
    int tile = 16;          ///< tile edge in pixels for the parallel loop
    /// Throws InputError unless step is positive and finite and t_min in [0, 1): every renderer calls it.
    void validate() const;
};

struct MarchStats {
    std::uint64_t rays = 0, samples = 0, terminated_early = 0;
};

class RayMarcher {
public:
    /// Throws InputError for invalid settings or model parameters.
    RayMarcher(const GalaxyVolume& vol, const MarchSettings& settings = {});
    ~RayMarcher();
    RayMarcher(const RayMarcher&) = delete;
    RayMarcher& operator=(const RayMarcher&) = delete;

    /// Renders every pixel (TBB-parallel over tiles). `progress` (optional) gets the fraction done.
    ImageRGB render(const Camera& cam, const std::function<void(double)>& progress = {}) const;

    /// Radiance along one world-space ray (dir need not be unit length).
    glm::vec3 trace(const glm::dvec3& origin, const glm::dvec3& dir) const;

    /// Radiance of the world-space segment origin + t * unit(dir), t in [t0, t1], marched from t0 in
    /// whole steps (the last one shortened) with no skipping and no early termination.
    glm::vec3 integrateSegment(const glm::dvec3& origin, const glm::dvec3& dir, double t0, double t1) const;

    /// Counters accumulated over all calls since construction.
    MarchStats stats() const;

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

/// The region every renderer marches (shared with the GLSL viewer so both take the same steps): the
/// union of the grids' active voxels and tiles, dilated by one voxel in all 26 directions to cover the
/// trilinear kernel's support. Empty when nothing is active.
openvdb::BoolGrid::Ptr buildMarchMask(const GalaxyVolume& vol);

/// Index-space box that rays are clipped to and whose entry anchors the steps: the leaf-level bounds
/// of the mask, as [min, max + 1] (OpenVDB's VolumeRayIntersector convention).
openvdb::CoordBBox marchBounds(const openvdb::BoolGrid& mask);

/// Bakes j_c (MODEL.md §4) at the voxel centres of the union of the active voxels into a vec3
/// `emission` grid, for renderers that only do emission + absorption.
openvdb::Vec3SGrid::Ptr bakeEmission(const GalaxyVolume& vol);

} // namespace galaxy
