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
//   kappa_V[k] = D * w[k],  w[k] = g_d(z) n(q) D_s(x, y; z) / sum_k (...) / l          (sum_k kappa_V l = D)
//   L_ill[k]   = S_disk g_s(z) n_s(q) S_s(x, y; z) / sum_k (...) + B b[k] / sum_k b     (sum_k L_ill = S)
// g_d, g_s = exp(-|z| / h) with h_d and h_s the dust and star scale heights, each cut off smoothly between
// `cutoff` and `cutoff` + 1 scale heights (no column's dust or light far outside its disk); n, n_s = Perlin noise
// 1 + amplitude * fbm, clamped >= 0.05, so the noise changes oblique views and not the face-on column integrals.
// Scale-dependent thickness (clouds about as tall as they are wide): D_s(.; z) and S_s(.; z) are the face-on maps
// (D, or D_shape where given, and S_disk = S - B) blurred by a Gaussian of sigma = |z| / cloud_aspect. At height z
// only structure wider than about |z| / cloud_aspect is left, so a knot or a dust cloud w texels wide keeps its
// contrast up to about w texels from the mid-plane and no higher (no texel becomes a column: no curtains at
// grazing angles), while structure wider than the disk's scale height keeps the exponential profile. Every factor
// is >= 0, and each column is normalised to its own face-on value, so no voxel is negative and the column integrals
// (the face-on fit) are exact. cloud_aspect <= 0: no blur, the plain exponential profiles.
// The rim: within rim_taper_heights h_s (at least 8 texels) of the edge of the light (the map's circle, or a mosaic's
// border inside it) every height above shrinks smoothly to 0.15 of itself, so the disk ends in a soft tapered edge,
// not a vertical wall, from the side.
// The bulge B(x, y) is the excess of S's azimuthal profile over an exponential disk fitted further out; in 3D it is
// a spheroid of flattening q_b whose density on the spheroid m = sqrt(r^2 + (z / q_b)^2) follows the same excess
// profile (so it is round edge-on, iso-surfaces of axis ratio q_b), renormalised per column to B, S_disk = S - B.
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
    double noise_scale_voxels = 0; ///< > 0: instead, features this many voxels across (and half that), as tall as the
                                   ///< profile's scale height (1 voxel at least, as wide at most), tiled every 64 voxels;
                                   ///< the amplitudes are then the field's relative RMS
    std::uint64_t seed = 1;
    int depth = 0;                 ///< voxels along z (even); 0: enough for 5 h_s and the bulge
    bool bulge = true;             ///< take a bulge out of S
    double active_fraction = 1e-4; ///< voxels below this fraction of their grid's peak stay inactive
    double cutoff = 3.0;           ///< vertical profiles fade to 0 between cutoff and cutoff + 1 scale heights
    double cloud_aspect = 1.0;     ///< height over width of structure in the maps (0: every texel has the disk's profile)
    double rim_taper_heights = 4.0; ///< the disk thins to 0.15 of its height over this many h_s inside its edge (0: none)
};

/// Face-on maps on the n x n texel grid described above. NaN-free.
struct FaceOnMaps {
    int n = 0;
    std::vector<float> D;      ///< V-band optical depth of each column, >= 0
    std::vector<float> S;      ///< total face-on star light, >= 0
    std::vector<float> B;      ///< bulge part of S (filled by estimateBulge)
    std::vector<float> D_shape; ///< the dust map whose structure shapes the dust's vertical profiles (empty: D)
    double bulge_radius_kpc = 0; ///< r_b (0: no bulge)
    std::vector<double> bulge_profile; ///< the bulge's excess at radii (r + 0.5) bulge_step_kpc (empty: a uniform spheroid)
    double bulge_step_kpc = 0;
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

/// The per-column vertical profiles w (dust, times D gives kappa_V) and L (L_ill), nz = 2K each.
struct ShapeColumns {
    int n = 0, nz = 0;
    double voxel_kpc = 0;
    std::vector<float> w; ///< n * n * nz, column-major by texel (texel t = j * n + i, then k)
    std::vector<float> L; ///< n * n * nz
    const float* wColumn(size_t t) const { return w.data() + t * nz; }
    const float* LColumn(size_t t) const { return L.data() + t * nz; }
};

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
