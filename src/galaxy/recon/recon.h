#pragma once
// The whole reconstruction (paper §5-6, Algorithm 1): images in, a sparse dust and star-light volume out.
//
//   galaxy::ReconOptions opt;
//   opt.visible = "m81.png";                       // required; opt.stars, opt.dust optional
//   galaxy::ReconResult r = galaxy::reconstruct(opt, [](const galaxy::ReconProgress& p) { ... });
//   galaxy::writeReconOutputs("out/m81", r);       // output_folder.h: galaxy.vdb, EXR maps, fit.json, report.html
//
// Stages (run in order by recon.cpp; recon's own each in a stage_*.cpp, declared in recon_stages.h): read the bands (image/image_input.h); pre-process (preprocess/preprocess.h:
// sky, stars, the galaxy segmented from its companions and the picture's border, the geometry from isophote
// ellipses, the face-on de-projection of the galaxy's light), measured on the visible image and applied to every
// band; the face-on maps on the fit's n x n grid (area-averaged): the star light S (the stars band, else the
// visible image's reddest channel) and the initial dust map (the dust bands, else the colour excess of the visible
// image, else a constant); the physical scale; the shape scaled to the galaxy (recon/shape.h: scale heights from
// the measured disk scale length, the bulge and the compact sources out of S); the fit (recon/fit_maps.h), coarse
// to fine; the volume; the checks with the reference ray-marcher: the face-on render (SSD, PSNR), oblique views at
// 60, 80 and 90 degrees, and the observed view on the input's own pixel grid (observed PSNR, recon/observed.h).
//
// Units. Lengths are kpc: real kpc when the distance is known (ReconOptions::distance_mpc with the file's WCS pixel
// scale or pixel_scale_arcsec); otherwise the measured disk scale length h_R is taken to be scale_length_kpc (3 kpc
// by default), or the map's half-width radius_kpc when that is given; the file says which. Input values are
// normalised by the 99.9th percentile of the visible image's luminance and multiplied by cos i, the face-on
// radiance of an optically thin disk seen at inclination i (its path through the disk is 1/cos i longer), so that
// the volume seen at the observed geometry reproduces the input in the input's normalised units. SSD is reported in
// those face-on units, PSNR against each channel's peak.
#include "galaxy/image/image_input.h"
#include "galaxy/image/image_io.h"
#include "galaxy/recon/fit_maps.h"
#include "galaxy/preprocess/preprocess.h"
#include "galaxy/recon/fit_json.h"
#include "galaxy/recon/recon_limits.h"
#include "galaxy/recon/shape.h"
#include "galaxy/vdb/volume.h"

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace galaxy {

enum class Quality { Draft, Standard, Final };
Quality parseQuality(const std::string& s); ///< "draft" | "standard" | "final"; InputError otherwise
const char* toString(Quality q);

struct ReconOptions {
    std::string visible;                 ///< required
    std::string stars;                   ///< optional near-IR star light (e.g. 3.6 um)
    std::vector<std::string> dust;       ///< optional mid/far-IR dust images, summed
    std::vector<double> dust_weights;    ///< one per dust image (empty: all 1)
    InputOptions input;                  ///< colour space override, OCIO config
    PreprocessOptions preprocess;        ///< overrides of inclination, PA, centre live in .deproject
    Quality quality = Quality::Standard;
    int map_res = 0;                     ///< texels across the map (0: by quality); capped at the face-on image
    int depth = 0;                       ///< voxels along z at the final level (even; 0: automatic)
    ShapeOptions shape;                  ///< seed, noise, bulge; its lengths are set from the scale below
    std::optional<double> distance_mpc;  ///< the galaxy's distance: lengths in real kpc (needs a pixel scale)
    std::optional<double> pixel_scale_arcsec; ///< overrides the visible file's WCS pixel scale
    double radius_kpc = 0;               ///< > 0 (and no distance): the map's half-width is this (an assumption)
    double scale_length_kpc = 3.0;       ///< otherwise: the measured disk scale length h_R is this (an assumption)
    double thickness_ratio = 7.3;        ///< h_R / h_z of the stellar disk (mean of edge-on spirals, Kregel et al. 2002),
                                         ///< in [kMinThicknessRatio, kMaxThicknessRatio]
    double dust_to_star_height = 0.5;    ///< the dust's scale height over the stars' (MODEL.md §8)
    double d_max = 5.0;                  ///< bound of a texel's face-on V optical depth in the fit (0: none)
    bool colour_map = true;              ///< fit a star-colour map (grid star_color_plane) instead of one star colour
    double albedo = 0.6;
    PTableOptions table;
    bool noise = true;                   ///< texture the volume with noise scaled by the observed residual (stage_noise.cpp)
    bool valley = false;                 ///< tie the star colour / direct emission valley by the observed view (recon_stages.h)
    bool refine = false;                 ///< fit the vertical parameters to the observed view (recon_stages.h; biased thin)
    bool dense = false;                  ///< the paper-faithful dense Powell, one level (meant for map_res <= 32)
    int threads = 0;                     ///< > 0: run in a TBB arena of this many threads (0: the caller's setting)
    double t_min = 1e-4;
    const std::atomic<bool>* cancel = nullptr; ///< set to stop (reconstruct throws Cancelled)
};

struct ReconProgress {
    std::string stage;
    double fraction = 0; ///< of the whole run, estimated
    std::string detail;
};

struct ReconResult {
    GalaxyVolume volume;
    int n = 0;                           ///< map texels across
    ImageRGB deprojected;                ///< the fit's target (normalised units, NaN outside the input)
    ImageRGB render_initial, render_final, residual, render_60;
    ImageRGB render_80, render_edge_on;  ///< oblique checks (ortho, 80 and 90 degrees)
    ImageRGB perspective, closeup;       ///< the report's perspective preview and grazing close-up
    ImageRGB observed;                   ///< the volume at the measured geometry on the input's pixel grid
    ImageRGB observed_target;            ///< the input it is compared with (cleaned, normalised; NaN where not compared)
    double kpc_per_px = 0;               ///< face-on pixel (input pixel along the major axis) in kpc
    std::vector<float> D, S;             ///< final dust map (V optical depth) and star map (n^2)
    Band visible_input;                  ///< the visible band as read (linear), for the report's geometry figure
    Preprocessed visible;                ///< pre-processing of the visible band (face-on image, geometry, stars)
    MapFitOutcome fit;                      ///< all levels (convergence concatenated)
    ReconReport report;                  ///< what fit.json says (fit_json.h; vdb_file_bytes unset)
    /// galaxy.vdb stores its float grids as 16-bit halves (read back as float): 36% smaller for M81, the
    /// render changed by 5e-5 relative RMS (README, Smaller files); false keeps 32-bit floats.
    bool half_grids = true;
};

/// Throws InputError / IoError naming the file for bad input (unreadable, no galaxy, bands of different
/// sizes, edge-on beyond the limit, ...). Deterministic for given inputs and options.
ReconResult reconstruct(const ReconOptions& opt, const std::function<void(const ReconProgress&)>& progress = {});

/// A rough size of writeReconOutputs' folder (output_folder.h) before the run, from the map resolution the options
/// give (the face-on image may cap it lower): galaxy.vdb's grids over n x n x depth voxels, all taken as active, and
/// the report's maps.
/// M81 at standard: 36 MB estimated, 18.8 MB written. cmd_recon asks the disk for a quarter of it, as for frames.
std::uint64_t estimatedOutputBytes(const ReconOptions& opt, bool half_grids = true);

/// Light-weighted thickness of a volume's star light: z_rms / r_rms over the illumination grid's active voxels about
/// the origin (an exponential disk of scale length h_R and height h_z gives sqrt(2) h_z / (sqrt(6) h_R) =
/// h_z / (sqrt(3) h_R): 0.079 for h_R / h_z = 7.3).
double lightThicknessRatio(const GalaxyVolume& vol);

} // namespace galaxy
