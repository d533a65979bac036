#pragma once
// A galaxy volume in memory: the sparse grids of MODEL.md §2 plus the model parameters and
// provenance that travel in the file's metadata (§7). The grids are OpenVDB grids, so OpenVDB types
// reach every module that builds or reads a volume (vdb, render, synth, recon, path/flyby, gpu), but not the
// cameras and paths, which frame core/bounds.h; files are read and written only here (volume_io.h).
#include "galaxy/core/bounds.h"
#include "galaxy/model/model_params.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace galaxy {

/// Call before any OpenVDB use; idempotent and thread-safe.
void initVdb();

/// The voxel sizes galaxyvdb builds and reads, in kpc. A galaxy's voxels are about 0.01 to 1 kpc. Below about 1e-5
/// OpenVDB cannot build the transform (a file can still hold one); above about 1e9 the march's float positions stop
/// advancing and a render never ends (1e20 rendered black). The range leaves two decades either side of any galaxy.
inline constexpr double kMinVoxelKpc = 1e-4, kMaxVoxelKpc = 1e4;
inline bool voxelSizeInRange(double l) { return l >= kMinVoxelKpc && l <= kMaxVoxelKpc; }

struct GalaxyVolume {
    openvdb::FloatGrid::Ptr density;      ///< kappa_V per world unit (kpc^-1), >= 0
    openvdb::FloatGrid::Ptr illumination; ///< L_ill, linear, >= 0
    openvdb::Vec3SGrid::Ptr emission;     ///< optional: j_c baked per channel
    /// optional: the star-colour map c(x), a per-voxel multiplier of star_color (MODEL.md §2); background (1, 1, 1),
    /// so that it is neutral wherever it is not stored. Null: one star colour for the whole galaxy. A plane
    /// (star_color_plane, grid 'star_color_plane', what recon writes) holds one voxel layer at index z = 0 and gives
    /// every height the colour of its (x, y); otherwise a 3D grid 'star_color_map' (files written before the plane).
    openvdb::Vec3SGrid::Ptr star_color_map;
    bool star_color_plane = false;
    ModelParams model;
    std::string length_unit = "kpc";
    std::map<std::string, std::string> provenance; ///< written as string metadata under the bare key (e.g. "generator")
    std::vector<std::string> warnings;             ///< e.g. metadata keys that fell back to defaults

    double voxelSize() const { return density->transform().voxelSize()[0]; }
    /// The name star_color_map is written and read under.
    const char* starColorGridName() const { return star_color_plane ? "star_color_plane" : "star_color_map"; }
};

/// Sets every inactive voxel and tile to 0 (the background): renderers sample through the tree and
/// must see exactly 0 where nothing is active.
void zeroInactiveValues(GalaxyVolume& vol);

/// Dense voxel blocks (z fastest, so a voxel column is contiguous) from which builders make the grids.
using DenseGrid = openvdb::tools::Dense<float, openvdb::tools::LayoutZYX>;

/// The density and illumination grids of a volume from dense blocks of the same index box, with voxel
/// size l and voxel centres at (index + 0.5) l: values below `active_fraction` of each block's peak become
/// inactive (MODEL.md §2, only voxels that can contribute are stored; the blocks are modified), the
/// trees are pruned and inactive values are 0. The model is left at its defaults.
GalaxyVolume volumeFromDense(DenseGrid& kappa, DenseGrid& light, double voxel_size, double active_fraction);

/// The star-colour plane (MODEL.md §2): one voxel layer at index z = 0 over the (x, y) footprint of vol.illumination
/// dilated by one voxel (the bilinear support), c(x, y) = colour(world x, world y), background (1, 1, 1).
/// `colour` must return finite components >= 0. Replaces vol.star_color_map.
void setStarColorPlane(GalaxyVolume& vol, const std::function<openvdb::Vec3s(double x, double y)>& colour);

/// A 3D star-colour map, the layout of files written before the plane: the topology of vol.illumination dilated by
/// one voxel (the trilinear support), c(x) = colour(world x). Kept so that tests can write such files; recon writes
/// the plane. Replaces vol.star_color_map.
void setStarColorMap(GalaxyVolume& vol, const std::function<openvdb::Vec3s(const openvdb::Vec3d&)>& colour);

/// World bounds of the faces of the active voxels (and active tiles) of all grids of `vol`.
Bounds activeWorldBounds(const GalaxyVolume& vol);

} // namespace galaxy
