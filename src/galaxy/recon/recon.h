#pragma once
// The whole reconstruction (paper §5-6, Algorithm 1): images in, a sparse dust and star-light volume out.
//
//   galaxy::ReconOptions opt;
//   opt.visible = "m81.png";                       // required; opt.stars, opt.dust optional
//   galaxy::ReconResult r = galaxy::reconstruct(opt, [](const galaxy::ReconProgress& p) { ... });
//   galaxy::writeReconOutputs("out/m81", r);       // galaxy.vdb, EXR maps, fit.json, report.html
//
// Stages: read the bands (image/image_input.h); sky, stars, moments, geometry and face-on de-projection
// (recon/preprocess.h), the geometry measured on the visible image and applied to every band; the face-on
// maps on the fit's n x n grid (area-averaged); the star light S (the stars band, else the visible image's
// reddest channel) and the initial dust map (the dust bands, else the colour excess of the visible image,
// else a constant); the bulge taken out of S; the fit (recon/fit_maps.h), coarse to fine; the volume
// (recon/shape.h); the reference ray-marcher's face-on render of that volume, which gives the reported
// SSD and PSNR, and a 60 degree view.
//
// Units: the distance is unknown, so the map square's half-width is assumed to be radius_kpc (15 kpc by
// default) and the file says so. Input values are normalised by the 99.9th percentile of the visible
// image's luminance; SSD is reported in those units, PSNR against each channel's peak.
#include "galaxy/image/image_input.h"
#include "galaxy/image/image_io.h"
#include "galaxy/recon/fit_maps.h"
#include "galaxy/recon/preprocess.h"
#include "galaxy/recon/shape.h"
#include "galaxy/vdb/volume.h"

#include <nlohmann/json.hpp>

#include <atomic>
#include <functional>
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
    ShapeOptions shape;                  ///< seed, scale heights, noise
    double albedo = 0.6;
    PTableOptions table;
    bool dense = false;                  ///< the paper-faithful dense Powell, one level (meant for map_res <= 32)
    int threads = 0;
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
    std::vector<float> D, S;             ///< final dust map (V optical depth) and star map (n^2)
    Band visible_input;                  ///< the visible band as read (linear), for the report's geometry figure
    Preprocessed visible;                ///< pre-processing of the visible band (face-on image, geometry, stars)
    FitOutcome fit;                      ///< all levels (convergence concatenated)
    nlohmann::json report;               ///< the content of fit.json
};

/// Throws InputError / IoError naming the file for bad input (unreadable, no galaxy, bands of different
/// sizes, edge-on beyond the limit, ...). Deterministic for given inputs and options.
ReconResult reconstruct(const ReconOptions& opt, const std::function<void(const ReconProgress&)>& progress = {});

/// Writes dir/galaxy.vdb, the EXR maps (deprojected, render_initial, render_final, residual, dust_map,
/// star_map), fit.json and report.html with its PNG figures. Everything is written into a temporary
/// sibling folder that replaces `dir` only when complete; on failure `dir` is left as it was.
/// `cancel`, when set during the write, stops it (Cancelled) and removes the temporary folder.
void writeReconOutputs(const std::string& dir, const ReconResult& r, const DisplayOptions& display = {},
                       const std::atomic<bool>* cancel = nullptr);

/// PSNR (dB) of `a` against reference `ref` per channel over pixels finite in both: 10 log10(peak^2 / MSE),
/// peak = the reference channel's maximum. Infinity for identical images, NaN for a channel with no
/// finite pixel (the unused channels of a single-band fit).
glm::dvec3 psnr(const ImageRGB& a, const ImageRGB& ref);

} // namespace galaxy
