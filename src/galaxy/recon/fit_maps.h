#pragma once
// The analysis-by-synthesis fit (paper §6, Algorithm 1) of the face-on dust map D and the global colour
// parameters (star colour s, direct-emission weight epsilon) to a de-projected visible image.
//
// The face-on view. With the geometry of recon/shape.h a face-on ortho camera puts each pixel centre on
// one voxel column's centre, so trilinear sampling never mixes columns: a pixel's radiance depends on its
// own column only. columnRadiance() marches one column exactly as the reference RayMarcher does (steps of
// one voxel anchored at voxel faces, so every midpoint falls halfway between two voxel centres; the same
// per-sample maths of shaders/model.glsl.h; the same t_min stop); tests check it against RayMarcher on the
// built volume. The radiance is linear in s and epsilon: L_c = s_c (A_c + epsilon B_c), with A the
// scattered and B the direct light reaching the camera, both functions of D alone.
//
// The objective: SSD between s (A + epsilon B) and the image over valid pixels (NaN = outside the input),
// plus the paper's penalties (fit/penalty.h): D < 0, a voxel's scattering depth a r_B kappa_V l beyond the
// P table's tau_max, D beyond d_max (when set), star colours outside [0, 1], epsilon < 0.
//
// Two optimisers on that objective:
// - separable (the default): each texel's D changes only its own pixel, so all texels are line-searched
//   at once in parallel (fit/separable.h), each re-marching one column per evaluation; after each sweep
//   a dense Powell on (s, epsilon) uses cached A, B (no marching at all). Coarse-to-fine: the map is
//   fitted at n / 2^(levels-1) first and each level starts from the bilinear upsampling of the last.
// - dense (paper-faithful, to measure against): one Powell direction set over every texel and the colour
//   parameters (fit/powell.h via minimizeDense), each evaluation rendering every pixel of the image.
#include "galaxy/fit/separable.h"
#include "galaxy/model/model_params.h"
#include "galaxy/recon/shape.h"

#include <glm/vec3.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace galaxy {

/// A, B of one column (see above) for a face-on march at step 1 voxel.
struct ColumnLight {
    glm::vec3 A{0.0f}, B{0.0f};
};

/// Marches one column (nz voxels, k = 0 at the bottom; the ray enters at the top) with kappa_V = D w[k],
/// L_ill = L[k]. `m` supplies r_c, albedo, l and the table size; its star colour and epsilon are ignored.
ColumnLight columnRadiance(const float* w, const float* L, int nz, float D, const gx::GxModel& m,
                           const gx::GxPTable& table, float t_min);

struct ColourParams {
    glm::vec3 star_colour{0.9f};
    double direct_emission = 0.4;
};

/// The image to match, on the map's n x n grid: linear RGB, NaN where there is no data.
struct FitTarget {
    int n = 0;
    std::vector<float> rgb;          ///< 3 n^2
    glm::vec3 channel_weight{1.0f};  ///< (0, 1, 0) for a single-band (V) image
};

struct MapFitSettings {
    bool dense = false;        ///< the paper-faithful dense Powell (one level)
    double ftol = 1e-4;        ///< relative decrease per sweep (iteration) below which a level stops
    int max_sweeps = 15;       ///< per level (dense: Powell iterations)
    double d_tol = 1e-3;       ///< line-search tolerance on D (relative, plus this absolute)
    double t_min = 1e-4;
    double penalty = 10.0;     ///< penalty weight per texel (colour penalties are scaled by the texel count)
    double d_max = 0.0;        ///< > 0: D above this (face-on V optical depth) is penalised too (a texel's dust bounded)
    /// A weak prior on each texel's D (n^2, empty: none): prior_weight^2 / 4 (I_ref)^2 (D - d_prior)^2, with I_ref the
    /// 90% quantile of the target's pixels. Where a texel's own light is bright it changes nothing (the data's
    /// curvature there is about I^2 / 4); where the light is fainter than prior_weight I_ref (the rim, the sky between
    /// arms) the image cannot say how much dust there is and the prior keeps D from running to its bound.
    std::vector<float> d_prior;
    double prior_weight = 0.1;
    bool dense_cache = false;  ///< dense mode: re-march only texels whose D changed (false: every pixel, as the paper)
    bool hold_direct_emission = false; ///< epsilon stays at the start's value (the star colours and D are fitted)
    int threads = 0;
    const std::atomic<bool>* cancel = nullptr; ///< set (e.g. from a signal handler) to stop; fitLevel throws Cancelled
};

struct ConvergencePoint {
    int level = 0, n = 0, sweep = 0;
    double objective = 0;           ///< normalised SSD + penalties
    std::int64_t evaluations = 0;   ///< cumulative column marches of the level
    double seconds = 0;             ///< since the fit started
};

struct MapFitOutcome {
    std::vector<float> D;           ///< fitted map (n^2)
    ColourParams colours;
    double objective_start = 0, objective = 0;
    std::int64_t column_marches = 0;  ///< pixels rendered, all levels
    std::int64_t objective_evaluations = 0;
    int iterations = 0;             ///< sweeps (dense: Powell iterations), all levels
    std::vector<ConvergencePoint> convergence;
    std::string status;
};

/// Face-on radiance of every texel for map D and colours (row-major, RGB).
std::vector<float> renderColumns(const ShapeColumns& cols, const std::vector<float>& D, const ColourParams& c,
                                 const ModelParams& model, float t_min);

/// Fits D (starting from D0) and the colours on one level. `progress` gets each sweep.
MapFitOutcome fitLevel(const FitTarget& target, const ShapeColumns& cols, const std::vector<float>& D0,
                    const ColourParams& c0, const ModelParams& model, const MapFitSettings& s, int level,
                    double t_offset, const std::function<void(const ConvergencePoint&)>& progress = {});

} // namespace galaxy
