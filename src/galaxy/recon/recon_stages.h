#pragma once
// The reconstruction's stages (recon.cpp runs them in order; see recon.h), one file each: stage_inputs.cpp,
// stage_maps.cpp, stage_scale.cpp, stage_fit.cpp, stage_refine.cpp (--refine, and the observed residual),
// stage_noise.cpp (the texture), stage_colour.cpp and stage_checks.cpp, with what several share in stage_util.cpp;
// and the report made from their results (fit_json.cpp). Internal to src/galaxy/recon/, not part of
// the library's interface. Each stage takes what the one before produced and returns a plain struct.
//
//   const Maps M = faceOnMaps(opt, in, pre, model0);       // recon.cpp, after readInputs and pre-processing
//   const Scale sc = physicalScale(opt, in.bands[0], M);   // ... then the fit, the volume, the checks
#include "galaxy/recon/recon.h"

#include <glm/vec3.hpp>

#include <limits>

#include <chrono>
#include <functional>
#include <string>
#include <vector>

namespace galaxy::recon_detail {

// ---- Shared by the stages (stage_util.cpp) -----------------------------------------------------------------

using Clock = std::chrono::steady_clock;
inline double since(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

// Quality presets: map resolution, levels floor, stopping tolerance, sweeps per level.
struct Preset {
    int map_res;
    double ftol;
    int sweeps;
    double d_tol;
};

Preset preset(Quality q);

// Texels across the map the options ask for (--map-res, else the quality's preset), before the face-on image caps it.
int requestedMapRes(const ReconOptions& opt);

// The coarse-to-fine levels of an n-texel map: halving while the coarser map is at least 32 texels and even, at most
// 4 levels; 1 for the dense fit.
int fitLevels(int n, bool dense);

// Texels across level L (0-based, coarsest first) of `levels` for an n-texel map.
inline int levelSize(int n, int levels, int L) { return n >> (levels - 1 - L); }

// Area-weighted resampling of an F x F image (c channels) onto an n x n grid covering the same square.
// NaN pixels are left out; a texel with less than half its area covered by finite pixels is NaN (why it is not
// OpenImageIO's resize, whose filters spread a NaN over every texel it touches). On the fit's flat maps.
std::vector<float> resampleSquare(const std::vector<float>& src, int F, int c, int n);

ImageRGB toImage(const std::vector<float>& rgb, int n);

// ---- Stage: inputs (stage_inputs.cpp) ----------------------------------------------------------------------

struct Inputs {
    std::vector<Band> bands; ///< visible, then stars (if any), then dust
    int iStars = -1, iDust = 1;
};

void validateOptions(const ReconOptions& opt);

Inputs readInputs(const ReconOptions& opt);

// ---- Stage: face-on maps on the fit grid (stage_maps.cpp) --------------------------------------------------

struct Maps {
    int n = 0, F = 0, levels = 1;
    bool mono = false;
    double visScale = 1;       ///< the visible image's 99.9th luminance percentile
    double brightness = 1;     ///< cos i: observed surface brightness to face-on radiance
    std::vector<float> observed; ///< 3 n^2: the visible image, normalised face-on radiance, NaN outside the input
    std::vector<float> obs;    ///< 3 n^2: the fit's target: `observed`, its HII knots in the colour around them
    Mask knots;                ///< n x n: 1 on the texels of obs whose colour was so replaced (empty: none)
    std::vector<float> S;      ///< n^2 star light, normalised
    std::vector<float> D0;     ///< n^2 initial dust
    std::string starSource, dustSource;
};

Maps faceOnMaps(const ReconOptions& opt, const Inputs& in, const std::vector<Preprocessed>& pre, const ModelParams& model0);

// ---- Stage: physical scale and the shape scaled to the galaxy (stage_scale.cpp) ----------------------------

struct Scale {
    double kpc_per_px = 0;          ///< one face-on pixel (input pixel along the major axis)
    double map_radius_kpc = 0;      ///< the map's half-width
    double h_R_px = 0, h_R_kpc = 0; ///< measured disk scale length
    bool h_R_measured = false;
    double pixel_scale_arcsec = 0;  ///< 0: unknown
    std::string pixel_scale_source; ///< "WCS of FILE", "--pixel-scale-arcsec" or ""
    std::string method;             ///< "distance", "map radius" or "scale length"
    std::string note;               ///< one line for the file's metadata
};

Scale physicalScale(const ReconOptions& opt, const Band& visible, const Maps& M);

// Scale heights from the disk's own scale length: h_s = h_R / thickness_ratio, the dust's a
// fraction of that (the noise is set after the fit, stage_noise.cpp).
ShapeOptions scaledShape(const ReconOptions& opt, const Scale& sc);

// ---- Stage: the fit, coarse to fine (stage_fit.cpp) --------------------------------------------------------

struct Fitted {
    MapFitOutcome total;
    MapFitSettings fs;
    ColourParams c0;
    FaceOnMaps full;       ///< S, B, C at the final resolution (S scaled by the gauge), D = the fitted map
    ShapeColumns colsFull;
};

// The fit's share done (0..1) at sweep `sweep` of level L (0-based) of `levels` for an n-texel map: a level weighs as
// its texels, and within it the share grows with every sweep (1 - exp(-sweep / 3)) without reaching the level's end.
double levelProgress(int n, int levels, int L, int sweep, int maxSweeps);

// `report(stage, f, detail)` gets the fit's own progress f in [0, 1) (the levels weighted by their texels).
Fitted fitCoarseToFine(const ReconOptions& opt, const Maps& M, const ShapeOptions& so, const ModelParams& model0,
                       const std::function<void(const std::string&, double, const std::string&)>& report);

// ---- Stage: the refinement in the observed view (stage_refine.cpp) ---------------------------------------

// The coarse copy the refinement fits on (texels across; a finer map is box-averaged to it, the observed view by the
// same factor) and its budget of objective evaluations (each builds and renders a coarse volume).
inline constexpr int kRefineTexels = 128, kRefineEvaluations = 30;

struct Refinement {
    bool ran = false;          ///< false: no --refine, or nothing to refine
    bool kept = false;         ///< the refined shape brought the full maps' observed view closer: after is used
    ShapeOptions after;        ///< the volume's shape (the scaled one unless kept)
    std::vector<ReconReport::Refinement::Parameter> parameters; ///< each refined value before and after, its bounds
    glm::dvec3 psnr_before{0.0}, psnr_after{0.0}; ///< the full maps' observed view at half resolution (one star colour), dB
    double ssd_before = 0, ssd_after = 0;          ///< the same, summed over the used channels
    double coarse_ratio = 1;   ///< the coarse objective's end over its start
    int coarse_texels = 0, evaluations = 0;
    double seconds = 0;
    std::string note;
};

// Fits the star and dust scale heights, the cloud aspect and the bulge's flattening (each within a factor of 2 of the
// scaled shape; the flattening between the scaled shape's and 1) to the observed view with Powell, on the coarse
// copy; keeps them (and puts their columns in fit.colsFull) only where the full maps' observed view (at half
// resolution) comes closer to the input.
Refinement refineInObservedView(const ReconOptions& opt, const Maps& M, Fitted& fit, const ShapeOptions& so, const ModelParams& model,
                                const Preprocessed& vis, const Scale& sc, const std::function<void(double, const std::string&)>& step = {});

// ---- Stage: along the valley of star colour against direct emission (stage_refine.cpp), with --valley -----------

// The face-on view fixes the product of the star colour s and the direct emission epsilon far better than either
// (README, Known limits): the fit ends along that valley where its path leads it. With --valley, the last level is
// fitted again with epsilon held at kValleyFactors times the fitted one (s and D free; out from the free fit in each
// direction while the steps are admissible), and of the fits whose face-on objective is no higher than the free
// fit's, the one whose observed view (the full maps without the texture, at half the input's resolution) is closest
// to the photograph is kept, in fit.total and fit.full.D. Returns fit.json's "valley" object.
inline constexpr double kValleyFactors[] = {2.0, 4.0, 0.5, 0.25};
ReconReport::Valley chooseAlongValley(const ReconOptions& opt, const Maps& M, Fitted& fit, const ShapeOptions& so, const ModelParams& model0,
                         const Preprocessed& vis, const Scale& sc, const std::function<void(double, const std::string&)>& step = {});

// The observed view's relative residual, sqrt(SSD / sum of the target's squares) over the used channels and the
// compared pixels, of the fitted maps with shape so (noise left out), on the refinement's coarse copy.
double observedResidual(const ReconOptions& opt, const Maps& M, const Fitted& fit, const ShapeOptions& so, const ModelParams& model,
                        const Preprocessed& vis, const Scale& sc);

// ---- Stage: the volume's texture (stage_noise.cpp) ----------------------------------------------------------

// The noise's feature size in voxels, and the cap of its relative RMS (shape.h needs it below 1; near 1 many voxels
// would be clamped at 0.05 of their column's profile).
inline constexpr double kNoiseVoxels = 8.0, kMaxNoise = 0.5;

struct Texture {
    double residual = std::numeric_limits<double>::quiet_NaN(); ///< the observed view's relative RMS residual (NaN: not measured)
    std::string note;
};

// Sets so's noise (scale kNoiseVoxels voxels; both amplitudes the observed residual r of the fitted, noise-free volume,
// capped at kMaxNoise; 0 with --no-noise) and rebuilds fit.colsFull with it.
Texture textureNoise(const ReconOptions& opt, const Maps& M, Fitted& fit, ShapeOptions& so, const ModelParams& model, const Preprocessed& vis,
                     const Scale& sc);

// ---- Stage: the star-colour map (stage_colour.cpp) ---------------------------------------------------------

// Colour where it is. Face-on, each pixel sees one column and the radiance is linear in the star
// colour, so a per-texel colour multiplier m_c scales that texel's render exactly. m is the weighted least-squares
// multiplier of the render toward the image, smoothed at the scale of the arms (a tent of half-width smooth), pulled
// toward 1 where the signal is low (regularisation lambda relative to the disk's typical weight), and made
// luminance-neutral (Rec.709 weights), so that it carries colour only and leaves brightness to S and D.
struct ColourMap {
    std::vector<float> m;      ///< 3 n^2, empty when not worth writing
    double max_deviation = 0;  ///< max_c,t |m - 1|
    double psnr_g_single = 0;  ///< face-on PSNR (G) with one star colour, for comparison
};

ColourMap estimateColourMap(const Maps& M, const Fitted& fit, const ModelParams& model0, double t_min);

// The map on the volume's voxels: each voxel takes its column's (texel (i, j) is index x = i - n/2, y = n/2 - 1 - j).
void attachColourMap(GalaxyVolume& vol, const ColourMap& cm, int n);

// ---- Stage: checks with the reference ray-marcher (stage_checks.cpp) ---------------------------------------

// The visible input as the observed view is compared with it: sky-subtracted, stars removed, normalised; NaN
// outside the picture and on masked companions.
ImageRGB observedTarget(const Preprocessed& vis, double visScale);

// The report's check views (it shows them 250 px wide): the oblique ones kCheckViewPx wide (final's 512 px views cost
// 4x as much and showed no more there), the perspective preview kPreviewW x kPreviewH, the close-up kPreviewW x
// kCloseUpH. The progress plan (recon.cpp) weighs the render stage by these pixels.
inline constexpr int kCheckViewPx = 256, kPreviewW = 384, kPreviewH = 256, kCloseUpH = 216;

void renderChecks(ReconResult& R, const ReconOptions& opt, const Maps& M, const Fitted& fit, const Scale& sc, const ModelParams& model0,
                  const std::function<void(double, const std::string&)>& step = {});

// ---- fit.json (fit_json.cpp) ----

// What the run measured, from the stages' results: everything but the timings (stage_seconds, total_seconds) and
// vdb_file_bytes (writeReconOutputs sets it).
ReconReport makeReport(const ReconOptions& opt, const ReconResult& R, const Preprocessed& vis, const Maps& M, const Scale& sc,
                       const ShapeOptions& so, const Fitted& fit, const ColourMap& cmap);

// fit.json's "refinement" object.
ReconReport::Refinement refinementReport(const Refinement& ref, bool mono);

// Provenance in the volume's file (MODEL.md §7): the report's geometry, scale and scores, as fit.json writes them.
void setProvenance(GalaxyVolume& vol, const ReconReport& rep, const ReconOptions& opt, const ShapeOptions& so);

} // namespace galaxy::recon_detail
