#pragma once
// Ranges of recon's options that the command line (stage_inputs.cpp validateOptions) and a batch catalogue
// (batch/catalog.cpp) both check, in one place so that the two cannot disagree.

namespace galaxy {

/// h_R / h_z of the stellar disk: edge-on spirals measure about 2 to 20 (Kregel et al. 2002), superthin ones a
/// little more. Below 1 the disk is taller than it is long and the automatic depth, with the voxel count, grows
/// without bound (1e-6 ran out of memory, 0.01 ran for minutes).
inline constexpr double kMinThicknessRatio = 1.0;
inline constexpr double kMaxThicknessRatio = 50.0;
/// Height over width of the maps' structure in 3D (ShapeOptions::cloud_aspect): 0 gives every texel the disk's whole
/// profile; beyond 4 a texel's structure is taller than the disk it sits in.
inline constexpr double kMaxCloudAspect = 4.0;
/// The faint disk's smoothing target (DenoiseOptions::snr, --smooth-snr), in noise sigmas: beyond 1000 every pixel of
/// a photograph would take the widest kernel, which is the same as smoothing all of it.
inline constexpr double kMaxSmoothSnr = 1000.0;
/// The most voxels the shape stage's grid may have along z (--depth, or the automatic depth).
inline constexpr int kMaxShapeDepth = 8192;

} // namespace galaxy
