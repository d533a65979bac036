#pragma once
// The generic shape of a reconstructed galaxy (MODEL.md §8, paper §5): face-on maps D (V-band optical
// depth) and S (star light) back-projected into the two grids, with their own vertical profiles and
// Perlin noise renormalised per column, plus a stellar bulge taken out of S.
//
//   galaxy::ShapeOptions so;                       // scale heights, noise, domain depth
//   galaxy::FaceOnMaps maps = ...;                 // n x n, row 0 at the largest y
//   galaxy::ShapeColumns cols = galaxy::buildColumns(maps, so);     // per-column profiles (the fit's view)
//   galaxy::GalaxyVolume vol = galaxy::buildVolume(maps, cols, so, model);
//
// Geometry. The maps cover the square [-R, R]^2 (R = radius_kpc) with n x n texels of size l = 2R/n, which
// is also the voxel size: texel (i, j) (column i, row j, row 0 at the top) is the voxel column of index
// x = i - n/2, y = n/2 - 1 - j, and z = -K .. K-1 (the transform puts voxel centres at (index + 0.5) l,
// so the mid-plane z = 0 is a voxel face). A face-on ortho camera framing shapeBounds() therefore puts
// pixel centres exactly on voxel-column centres, and each pixel sees one column only.
//
// Vertical profiles (per column; index k = 0 is the bottom voxel, 2K-1 the top):
//   kappa_V[k] = D * w[k],  w[k] = [(1 - F) g_d n / sum_k g_d n + F g_t / sum_k g_t]+ / l   (sum_k kappa_V l = D)
//   L_ill[k]   = [(S_disk - C) u[k] + C c[k]]+ + B b[k]          (u = g_s n_s, c = g_t, each normalised to sum 1)
// g_d, g_s = exp(-|z| / h) with h_d and h_s the dust and star scale heights, each cut off smoothly between
// `cutoff` and `cutoff` + 1 scale heights (no column's dust or light far outside its disk); n, n_s = Perlin noise
// 1 + amplitude * fbm, clamped >= 0.05 and renormalised per column, so the noise changes oblique views and
// not the face-on column integrals. The bulge B(x, y) is the excess of S's azimuthal profile over an
// exponential disk fitted further out; it is spread over a spheroid of flattening q_b (half-height
// q_b sqrt(r_b^2 - r^2) at radius r < r_b), S_disk = S - B.
// Small scales in a thin layer (so that a texel never shows as a vertical column from the side): C, the small-scale
// part of S_disk (S_disk minus its median over (2 compact_radius + 1)^2 texels, estimateCompact: knots and
// unremoved stars > 0, gaps < 0), and F, the small-scale fraction of D (1 - D_smooth / D, splitDust: lanes and
// per-texel noise), lie in a mid-plane layer c = g_t about as thick as a texel is wide (scale height
// min(thin_height_voxels l, h_d)): a knot one texel wide is a knot, not a column, from any side.
// Only the medians and smooth maps keep the thick profiles. [x]+: where a deficit (C < 0, F < 0) would make a
// voxel negative it is cut at 0 and the column renormalised, so the column integrals stay exact.
#include "galaxy/model/model_params.h"
#include "galaxy/vdb/volume.h"

#include <cstdint>
#include <vector>

namespace galaxy {

struct ShapeOptions {
    double radius_kpc = 15.0;      ///< assumed half-width R of the map square (the distance is unknown)
    double dust_height_kpc = 0.2;  ///< dust exponential scale height h_d
    double star_height_kpc = 0.4;  ///< stellar disk scale height h_s (about twice the dust's, MODEL.md §8)
    double bulge_flattening = 0.6; ///< axis ratio of the bulge spheroid
    double dust_noise = 0.5;       ///< Perlin amplitude of the dust (0 = smooth)
    double star_noise = 0.2;       ///< Perlin amplitude of the stellar disk
    double noise_scale_kpc = 1.5;  ///< noise feature size
    std::uint64_t seed = 1;
    int depth = 0;                 ///< voxels along z (even); 0: enough for 5 h_s and the bulge
    bool bulge = true;             ///< take a bulge out of S
    double active_fraction = 1e-4; ///< voxels below this fraction of their grid's peak stay inactive
    double cutoff = 3.0;           ///< vertical profiles fade to 0 between cutoff and cutoff + 1 scale heights
    int compact_radius = 3;        ///< half-width of estimateCompact's median (texels; 0: no small-scale layer)
    double thin_height_voxels = 0.5; ///< scale height of the small-scale layer (voxels; at most h_d)
    int dust_smooth_radius = 3;    ///< splitDust's smoothing half-width (texels)
};

/// Face-on maps on the n x n texel grid described above. NaN-free.
struct FaceOnMaps {
    int n = 0;
    std::vector<float> D;      ///< V-band optical depth of each column, >= 0
    std::vector<float> S;      ///< total face-on star light, >= 0
    std::vector<float> B;      ///< bulge part of S (filled by estimateBulge)
    std::vector<float> C;      ///< small-scale part of S - B (either sign), in a thin layer (estimateCompact; empty: none)
    std::vector<float> F;      ///< fraction of each column's dust in the thin layer (splitDust; empty: none)
    double bulge_radius_kpc = 0; ///< r_b (0: no bulge)
};

/// The azimuthal median profile of an n x n map in rings one texel wide about the centre, and the exponential
/// disk fitted to it (least squares on ln S) between `inner` and `outer` fractions of the half-width.
struct DiskProfile {
    std::vector<double> ring;  ///< median per ring (ring r: radii [r, r + 1) texels)
    bool ok = false;           ///< false: too few positive rings in the fit range
    double scale_texels = 0;   ///< h_R, the exponential's scale length (texels)
    double intercept = 0;      ///< ln S at r = 0 of the fitted exponential
    double at(double r_texels) const { return std::exp(intercept - r_texels / scale_texels); }
};
DiskProfile fitDiskProfile(const std::vector<float>& S, int n, double inner = 0.25, double outer = 0.6);

/// Fills maps.B and maps.bulge_radius_kpc from maps.S (ShapeOptions::bulge false: B = 0).
void estimateBulge(FaceOnMaps& maps, const ShapeOptions& opt);

/// Fills maps.C from maps.S and maps.B: S - B minus its median over (2 compact_radius + 1)^2 texels, signed
/// (compact_radius <= 0: C stays empty).
void estimateCompact(FaceOnMaps& maps, const ShapeOptions& opt);

/// The per-column vertical profiles w (dust, times D gives kappa_V) and L (L_ill), nz = 2K each.
struct ShapeColumns {
    int n = 0, nz = 0;
    double voxel_kpc = 0;
    std::vector<float> w; ///< n * n * nz, column-major by texel (texel t = j * n + i, then k)
    std::vector<float> L; ///< n * n * nz
    const float* wColumn(size_t t) const { return w.data() + t * nz; }
    const float* LColumn(size_t t) const { return L.data() + t * nz; }
};

/// Fills maps.F from the dust map D: F = 1 - D_smooth / D in [-1, 1], with D_smooth D's tent-filtered average over
/// dust_smooth_radius texels: what departs from the smooth dust goes into the thin layer.
void splitDust(FaceOnMaps& maps, const ShapeOptions& opt);

/// Voxel size of an n-texel map of half-width R.
inline double shapeVoxelSize(int n, const ShapeOptions& opt) { return 2.0 * opt.radius_kpc / n; }
/// Voxels along z for an n-texel map (opt.depth, or the automatic choice).
int shapeDepth(int n, const FaceOnMaps& maps, const ShapeOptions& opt);

/// Throws InputError for bad options or maps (sizes, negative or non-finite values).
ShapeColumns buildColumns(const FaceOnMaps& maps, const ShapeOptions& opt);

/// The two sparse grids (MODEL.md §2): kappa_V = D w, L_ill = L, thresholded at active_fraction of each
/// grid's peak. `model` is copied into the volume.
GalaxyVolume buildVolume(const FaceOnMaps& maps, const ShapeColumns& cols, const ShapeOptions& opt,
                         const ModelParams& model);

/// World bounds of the whole map square and depth (voxel faces): what the fit's face-on camera frames.
Bounds shapeBounds(const ShapeColumns& cols);

} // namespace galaxy
