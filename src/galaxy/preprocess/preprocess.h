#pragma once
// Pre-processing of an observed galaxy image (paper §5): sky background,
// foreground stars, geometric moments up to second order, inclination, face-on de-projection and crop.
//
//   Band img = readBand("m81/m81-vasey.png");
//   Preprocessed p = preprocess(img, {});          // every step with its defaults
//   p.deprojection.face_on                         // square, major axis along +x, galaxy centre in the middle
//   p.deprojection.geometry.inclination_deg        // 0 face-on ... 90 edge-on
//
// Conventions
// - Coordinates: x is the column, y the row (row 0 at the top); the centre of pixel (x, y) is at (x, y).
// - Position angle (PA): the angle of the major axis in degrees, counter-clockwise *as displayed*,
//   from the image +x axis (to the right) toward up (decreasing row); in [0, 180). PA 0 is a major axis
//   along the rows, PA 90 one along the columns. In (x, y) the major-axis direction is
//   (cos PA, -sin PA). Astronomers measure PA east of north, but our images are not north-up, so the
//   PA is defined in image axes.
// - Axis ratio q = b/a (minor/major) from the eigenvalues of the second-moment matrix, q = sqrt(l2/l1):
//   exact for any profile that is a function of the elliptical radius.
// - Inclination i (0 face-on, 90 edge-on) of an oblate disk of intrinsic flattening q0 (Hubble 1926):
//   cos^2 i = (q^2 - q0^2) / (1 - q0^2); q0 = 0 is the thin disk, cos i = q. q <= q0 gives 90.
//
// Errors: InputError whose message starts with the band's file, for an image with no signal or no
// galaxy, and for an inclination beyond DeprojectOptions::max_inclination_deg. NaN blanks, a negative
// sky and saturated pixels are handled, not fatal.
#include "galaxy/image/image_input.h"
#include "galaxy/image/image_io.h"

#include <glm/vec2.hpp>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace galaxy {

/// Throws InputError (naming the file) unless the band has a finite pixel and is not constant.
void checkHasSignal(const Band& band);

// ---- Sky background ------------------------------------------------------------------------------

struct SkyOptions {
    double border_fraction = 0.1; ///< width of the border frame sampled, as a fraction of min(w, h) (>= 2 px)
    double clip_sigma = 3.0;      ///< sigma clipping about the median
    int max_iterations = 20;
};

/// Sky level and noise per channel: the sigma-clipped median of the border frame, and the robust sigma
/// (1.4826 x median absolute deviation) of the pixels kept.
struct SkyEstimate {
    std::vector<double> level, sigma; ///< one per channel
    int border = 0;                   ///< frame width used (px)
    size_t samples = 0;               ///< finite border pixels of channel 0 kept after clipping
};

/// Throws InputError (naming the file) when the border holds no finite pixel.
SkyEstimate estimateSky(const Band& band, const SkyOptions& opt = {});

/// band -= sky.level, per channel; NaN stays NaN.
void subtractSky(Band& band, const SkyEstimate& sky);

/// The sky's gradient, fitted after the border frame's level is subtracted (sky_plane.cpp).
struct SkyPlaneOptions {
    int boxes_across = 16;  ///< mesh boxes across the picture's shorter side...
    int min_box_px = 8;     ///< ...each at least this wide
    double clip_sigma = 2.5;///< boxes brighter than the plane by this many sigmas of the boxes' scatter hold a source
    double min_sigma = 3.0; ///< subtracted only when its rise from the centre to a corner is this many pixel sigmas
};

/// Per channel the plane a + b x + c y (x, y in pixels) of the sky's remaining trend.
struct SkyPlane {
    std::vector<std::array<double, 3>> coeff;
    int box_px = 0, boxes = 0, used = 0; ///< box width, boxes on the picture, boxes kept (the most of any channel)
    double significance = 0;             ///< the largest channel's rise centre-to-corner, in its pixel sigmas
    bool applied = false;                ///< false: no gradient detected (coeff empty)
};

/// On a band whose border level is subtracted.
SkyPlane fitSkyPlane(const Band& band, const SkyPlaneOptions& opt = {});
void subtractSkyPlane(Band& band, const SkyPlane& plane);

// ---- Foreground stars and blanks -----------------------------------------------------------------

struct StarOptions {
    int median_radius = 7;   ///< half-width of the median filter that gives the smooth light (px)
    double nsigma = 10.0;    ///< a star's peak exceeds the smooth light by this many noise sigmas...
    double contrast = 1.0;   ///< ...and by this fraction of the smooth light (galaxy knots rarely do)
    /// A source on the galaxy between this contrast and `contrast` is a star only when it has the picture's
    /// PSF (its core no wider than psf_width_factor x the field stars') and a star's colour (on the stellar
    /// locus the field stars define): a foreground star on a bright disk.
    double low_contrast = 0.2;
    double psf_width_factor = 1.35;
    /// A source's colour is off the stellar locus when ln G - (ln R + ln B)/2 of its excess differs from the
    /// field stars' at its tint (ln R - ln B) by more than the larger of this and 4 x their robust scatter (plus
    /// its own noise): an HII knot (pink: Halpha and Hbeta without the green) is kept, whatever its contrast.
    double locus_tolerance = 0.12;
    int max_radius = 12;     ///< a compact source fits in this radius (px); larger excesses are galaxy light
    int grow = 2;            ///< dilation of each star's mask (px), for its halo
    int halo_max_radius = 40;///< a star's mask grows while its ring profile stays above the noise, up to this (px)
    bool spikes = true;      ///< mask the diffraction spikes of bright stars
    double min_roundness = 0.7; ///< a star's excess has minor/major axis ratio at least this (arm knots are elongated)
    double nucleus_radius = 14; ///< peaks this close to the smooth light's maximum are the nucleus, kept (px)
    double sigma_floor = 1e-3;  ///< noise sigma at least this fraction of the smooth maximum (quantised black skies)
};

/// What removeStars replaced.
struct StarMask {
    struct Star {
        double x = 0, y = 0; ///< centre: the excess-weighted centroid of its component (px)
        double peak = 0;     ///< excess over the smooth light at the peak
        int pixels = 0;      ///< masked pixels
        double radius = 0;   ///< masked radius, the halo included (px)
        bool saturated = false; ///< a flat-topped core (its halo is subtracted beyond its mask)
        bool on_disk = false;   ///< on the galaxy's bright disk (smooth light >= 5% of its maximum)
        bool bright = false;    ///< saturated, or its excess half the picture's brightest: spikes masked, off the disk its halo subtracted
        int spikes = 0;      ///< diffraction spikes masked
        bool low_contrast = false; ///< taken by its PSF shape and colour, below the contrast limit
    };
    /// What removeStars did to a pixel (the values of `mask`).
    enum Pixel : uint8_t { Kept = 0, StarRemoved = 1, BlankInpainted = 2, BlankZeroed = 3 };
    Mask mask; ///< per pixel, a Pixel: kept, a star (inpainted), a NaN blank inpainted or set to 0
    std::vector<Star> stars;
    size_t star_pixels = 0, blanks_inpainted = 0, blanks_zeroed = 0;
    /// What the field stars told: their core radius (rms of the excess, px), the stellar locus (the green excess
    /// ln G - (ln R + ln B)/2 at their median tint ln R - ln B, its slope with the tint, and its tolerance) and how
    /// many stars measured them (0: too few, rules off).
    double psf_rms_px = 0, locus = 0, locus_tint = 0, locus_slope = 0, locus_tolerance = 0;
    double locusAt(double tint) const { return locus + locus_slope * (tint - locus_tint); }
    size_t calibration_stars = 0;
    size_t knots_kept = 0;      ///< compact sources kept for their colour (off the stellar locus)
    /// 1 on those knots (their components grown by StarOptions::grow), 0 elsewhere: their colour is emission
    /// (Halpha, Hbeta), not starlight through dust, and recon's dust fit takes the colour around them there.
    Mask knots;
    /// Off the bright disk: the field's density of compact peaks (per px^2, Poisson-clipped over a mesh); whether
    /// it is crowded (on average another one within max_radius: stars are then outlined downhill, stopping at
    /// the saddle to their neighbours, and above raised levels where that fails); and the sources so outlined
    /// that were kept because they sit in a group
    /// denser than the field makes likely (the galaxy's own, along its outer arms).
    double field_density = 0;
    bool crowded = false;
    size_t grouped_kept = 0;
    double spike_angle_deg = 0; ///< the spikes' orientation (mod 90, from +x toward up); 0 with no spikes
    size_t spike_pixels = 0;
};

/// On a sky-subtracted band: finds compact sources standing above a median-filtered copy (detected on the
/// luminance, compact and round, above the noise and the contrast limit, away from the nucleus). The field
/// stars calibrate the PSF's width and the stellar locus; a source off the locus (an HII knot) is kept, and
/// one below the contrast limit with the PSF's width and a star's colour is removed. Each star is masked out
/// to where its ring profile meets the noise (halos grow with brightness), saturated stars with their
/// diffraction spikes, and every channel is replaced by harmonic interpolation from the pixels around the
/// mask. NaN blanks are filled too: small holes inside the image by the same inpainting, larger blank
/// regions (or ones touching the edge) with 0, the subtracted sky. Modifies band in place.
StarMask removeStars(Band& band, const StarOptions& opt = {});

// ---- Geometric moments ---------------------------------------------------------------------------

struct MomentOptions {
    int smooth_radius = 2;          ///< box-blur half-width used to find the galaxy region (px)
    double threshold_sigma = 3.0;   ///< the region: pixels of the blurred image above this many of its noise sigmas,
    double threshold_fraction = 0.0;///< and above this fraction of its peak, connected to the peak
    double min_peak_sigma = 10.0;   ///< a blurred peak less significant than this is no galaxy (InputError)
    size_t min_pixels = 25;         ///< nor is a region smaller than this
    double sigma_floor = 1e-4;      ///< noise sigma at least this fraction of the blurred peak
    bool isophote = false;          ///< weight 1 in the region (shape of the outer isophote) instead of the intensity
};

/// Moments up to second order of a sky-subtracted, star-cleaned band's luminance over the galaxy region.
struct Moments {
    double flux = 0;                  ///< zeroth moment (sum of weights)
    double cx = 0, cy = 0;            ///< first moments: the centre (px)
    double mxx = 0, myy = 0, mxy = 0; ///< central second moments (px^2), y in rows
    double pa_deg = 0;                ///< major-axis position angle (convention above)
    double axis_ratio = 1;            ///< q = b/a in (0, 1]
    double major_px = 0, minor_px = 0;///< square roots of the second-moment eigenvalues
    double peak_sigma = 0;            ///< significance of the blurred peak
    size_t pixels = 0;                ///< region size
    Mask region;                      ///< 1 inside the galaxy region
};

/// Throws InputError (naming the file) for an image without signal (no finite pixel, or constant)
/// and for one without a galaxy (blurred peak below min_peak_sigma, or a too-small region).
Moments measureMoments(const Band& band, const MomentOptions& opt = {});

// ---- The galaxy itself: segmentation, outer isophote, isophote ellipses ------------------------------

/// How the geometry cues (geometry_cues.cpp) choose the disk's orientation.
struct GeometryCueOptions {
    double disk_inner = 0.35;         ///< the outer-disk run of ellipses starts no further in than this fraction of the outer radius
    double plateau_tolerance = 0.08;  ///< an ellipse joins the run when its ellipticity vector is this close to the run's mean
    double bar_excess = 0.1;          ///< an inner ellipse this much more elongated (1 - q) than the disk is a bar
    double bar_margin = 1.2;          ///< the symmetry cue starts this factor beyond the bar's end
    double max_chi = 0.87;            ///< ellipticity-vector length searched (q = 0.26, i ~ 77 deg at q0 = 0.2)
    double disagreement = 0.12;       ///< cues further apart than this (ellipticity-vector length) are reported
    int symmetry_rings = 24, symmetry_samples = 64;
    bool symmetry = true;             ///< false: the outer isophotes alone
};

struct SegmentOptions {
    int smooth_radius = 0;          ///< box-blur half-width for the noise and the isophotes (px); 0: min(w, h) / 100, >= 2
    int deblend_radius = 0;         ///< box-blur half-width for peaks and saddles (px); 0: smooth_radius
    double threshold_sigma = 3.0;   ///< the galaxy and other sources: blurred pixels above this many blurred-noise sigmas
    double deblend_contrast = 0.5;  ///< a second peak whose prominence (peak - saddle) is at least this fraction of its
                                    ///< height above the threshold, and...
    double min_source_fraction = 0.002; ///< ...whose area at the saddle is at least this fraction of the image, and...
    double deblend_min_contrast = 0.005;///< ...whose light above the saddle is this fraction of all light above the threshold
                                        ///< (SExtractor's DEBLEND_MINCONT), is its own source, whatever its shape
    double edge_sigma = 1.0;        ///< the outer isophote: where the azimuthal median reaches this many sky sigmas...
    double edge_fraction = 0.003;   ///< ...or this fraction of the profile's centre, whichever is higher
    double margin = 1.1;            ///< map radius = outer isophote's semi-major axis x margin; the weight fades to 0 there
    double inner = 0.1, outer = 0.95; ///< isophote ellipses are fitted between these fractions of the outer radius...
    int isophotes = 24;             ///< ...this many, evenly spaced in radius (the geometry cues pick the disk's among them)
    int rays = 90;                  ///< directions sampled per isophote
    /// ...and only isophotes at least this many sky sigmas (of one pixel) bright: fainter ones follow the noise, the
    /// residue of removed stars and the photograph's halo more than the disk.
    double isophote_sigma = 10.0;
    /// The centre: the nucleus (the light-weighted centroid of the top 10% of the peak) found within this many
    /// smoothing radii of the ellipses' median centre; 0: that median. Not nearly edge-on (the cues' max_chi).
    double nucleus_radius = 3.0;
    GeometryCueOptions cues;
};

/// One isophote ellipse (least-squares conic through the isophote's outermost crossing on each ray).
struct IsophoteEllipse {
    double level = 0;                 ///< blurred luminance of the isophote
    double sma_px = 0;                ///< semi-major axis
    double cx = 0, cy = 0, pa_deg = 0, axis_ratio = 1;
    int points = 0;                   ///< rays that crossed the isophote inside the galaxy
};

// ---- Geometry cues (geometry_cues.cpp) -----------------------------------------------------------------


/// A bar found in the isophote profile: inner ellipses more elongated than the disk at one PA.
struct BarEstimate {
    bool found = false;
    double radius_px = 0;      ///< semi-major axis of its most elongated ellipse
    double ellipticity = 0;    ///< 1 - q there
    double pa_deg = 0;
    double end_px = 0;         ///< its reach: the first ellipse beyond it that agrees with the disk again
};

/// One estimate of the disk's orientation.
struct GeometryCue {
    std::string name;          ///< "outer isophotes" or "symmetry"
    bool ok = false;
    double pa_deg = 0, axis_ratio = 1;
    glm::dvec2 vector{0.0, 0.0}; ///< ellipticity vector (1 - q^2) / (1 + q^2) (cos 2 PA, sin 2 PA)
    double sigma = 0;          ///< its uncertainty per component
    glm::dvec2 raw_vector{0.0, 0.0}; ///< symmetry: the optimum before its length was debiased (else `vector`)
    double arms_sigma = 0;     ///< symmetry: the optimum's error from the arms, per component (0: not measured)
    double r0_px = 0, r1_px = 0; ///< radial range used (semi-major axis px)
    double objective = 0;      ///< symmetry: the m = 2 power at the optimum
    std::string detail;
};

/// The outer disk's run of isophote ellipses (the ellipses sorted by size; [first, end) agree).
struct DiskIsophotes {
    bool ok = false;
    size_t first = 0;
    int count = 0;
    double inner_px = 0;       ///< semi-major axis of the run's innermost ellipse
    glm::dvec2 mean{0.0, 0.0};
    double sigma = 0;
    BarEstimate bar;
};

glm::dvec2 ellipticityVector(double pa_deg, double q);
void fromEllipticityVector(const glm::dvec2& e, double& pa_deg, double& q);

/// Cue (a): from the outermost three ellipses inward, the run that agrees (the disk plateau), and a bar inside it.
DiskIsophotes outerDiskIsophotes(std::vector<IsophoteEllipse> ellipses, double outer_radius_px, const GeometryCueOptions& opt = {});

/// |mean over rings r0..r1 of A2 / (2 A0)|^2 of img's light, de-projected at PA, q (semi-major px; ok = usable pixel):
/// each ring's harmonics m = 0, 1, 2 fitted to its samples, a masked sample filled from its point-symmetric twin.
double asymmetryM2(const Image<float>& img, const Mask& ok, double cx, double cy, double pa_deg, double q, double r0, double r1,
                   int rings, int samples);

/// Cue (b): the orientation that makes the de-projected light most axisymmetric between r0 and r1.
GeometryCue symmetryCue(const Image<float>& img, const Mask& ok, double cx, double cy, double r0, double r1, const glm::dvec2& start,
                        const GeometryCueOptions& opt = {});

/// An ellipticity vector's uncertainty `sigma` (per component) as the axis ratio's and the PA's (degrees, at most 90).
struct OrientationSigma {
    double axis_ratio = 0, pa_deg = 0;
};
OrientationSigma orientationSigma(const glm::dvec2& e, double sigma);

/// The moments' geometry's uncertainty per component of the ellipticity vector, measured: on the real-photograph set
/// (tests/data/real) the intensity moments' ellipticity vector is off the literature's by 0.127 per component, root
/// mean square over the 18 (they take in the bulge, a bar and the arms; Geometry.RealPhotographs holds it).
inline constexpr double kMomentsEllipticitySigma = 0.13;

struct GalaxySegment;
/// Sets g's PA and axis ratio (and their uncertainties) from its cues; notes a disagreement.
void reconcileCues(GalaxySegment& g, const GeometryCueOptions& opt = {});

/// The main galaxy, told apart from the sky, the picture's border and other galaxies.
struct GalaxySegment {
    /// Per pixel: 0 sky, 1 the galaxy, 2 another extended source (a companion: masked), 3 outside the picture (NaN).
    Mask label;
    /// Per pixel in [0, 1]: how much of the pixel's light belongs to the reconstructed galaxy. 1 inside, fading to 0
    /// at the galaxy region's edge, at the map radius and toward the picture's border; 0 on other sources.
    Image<float> weight;
    /// The weight without the other sources' mask, where the de-projection fills in the disk's light: what the
    /// de-projected light is faded by (denoise.cpp smooths within it).
    Image<float> fade;
    int smooth_radius = 0;
    int companions = 0;               ///< other extended sources found (and masked)
    double outer_radius_px = 0;       ///< semi-major axis of the outer isophote (where the profile meets the sky)
    double map_radius_px = 0;         ///< outer_radius_px x margin: the face-on map's half-width
    std::vector<IsophoteEllipse> ellipses;
    /// The geometry from the ellipses: the nucleus near their median centre, and the axis ratio and PA of their mean ellipticity vector
    /// (1 - q^2) / (1 + q^2) (cos 2 PA, sin 2 PA); uncertainties: the scatter of one fit (1.4826 MAD for the centre;
    /// the ellipticity vectors' standard deviation, propagated, for q and the PA).
    bool ellipse_geometry = false;    ///< false: too few fits; the moments' geometry stands
    double cx = 0, cy = 0, pa_deg = 0, axis_ratio = 1;
    double cx_sigma = 0, cy_sigma = 0, pa_sigma_deg = 0, axis_ratio_sigma = 0;
    double isophote_cx = 0, isophote_cy = 0; ///< the ellipses' median centre: the outer disk's, about which its edge is found
    double nucleus_shift_px = 0;      ///< how far the nucleus (the centre) is from it
    std::vector<std::string> notes;   ///< warnings for the report (nearly face-on, disturbed, few fits)
    std::vector<GeometryCue> cues;    ///< each cue's estimate (outer isophotes, symmetry)
    std::string geometry_cue;         ///< which decided: "outer isophotes", "outer isophotes + symmetry", "moments"
    BarEstimate bar;
    double disk_inner_px = 0;         ///< the outer-disk ellipses start here
};

/// Segments the sky-subtracted, star-cleaned band `band` around the brightest extended source; `m` supplies the
/// starting centre and shape. Deblending: persistence of the blurred image's peaks (a source whose prominence and area
/// pass the options' limits is not part of the galaxy). Never throws for a valid band.
GalaxySegment segmentGalaxy(const Band& band, const Moments& m, const SegmentOptions& opt = {});

/// The segment's taper at elliptical radius re: 1 inside the outer isophote, 0 from the map radius on, smoothstep
/// between (the weight's and the filled companions' one definition).
inline double mapTaper(double re, double outer_px, double map_px)
{
    const double t = std::clamp((re - outer_px) / std::max(1e-9, map_px - outer_px), 0.0, 1.0);
    return 1.0 - t * t * (3.0 - 2.0 * t);
}

// ---- Inclination and de-projection ---------------------------------------------------------------

enum class ResampleFilter { Lanczos3, Bicubic };

struct DeprojectOptions {
    std::optional<double> inclination_deg;      ///< override the measured inclination
    std::optional<double> pa_deg;               ///< override the measured position angle
    std::optional<std::array<double, 2>> centre;///< override the measured centre (x, y) px
    double q0 = 0.2;                            ///< intrinsic flattening; 0 is the thin disk
    double max_inclination_deg = 75.0;          ///< beyond this, de-projection is refused (ill-conditioned; the geometry cues lose the disk)
    std::string limit_name = "DeprojectOptions::max_inclination_deg"; ///< how the error names the limit (a CLI flag)
    std::string override_name = "DeprojectOptions::inclination_deg";  ///< and the override
    std::optional<double> crop_radius_px;       ///< override the face-on crop radius
    double crop_quantile = 0.99;                ///< crop radius: this quantile of the region's face-on radii...
    double crop_margin = 1.15;                  ///< ...times this
    ResampleFilter filter = ResampleFilter::Lanczos3;
    float outside = std::numeric_limits<float>::quiet_NaN(); ///< value of face-on pixels outside the input
    bool resample = true; ///< false: the geometry and the crop alone, no face-on pixels (galaxyvdb geometry)
};

/// Centre, orientation and inclination of the disk.
struct Geometry {
    double cx = 0, cy = 0, pa_deg = 0, axis_ratio = 1, inclination_deg = 0;
};

/// cos^2 i = (q^2 - q0^2) / (1 - q0^2), in degrees; 90 for q <= q0, 0 for q >= 1.
double inclinationFromAxisRatio(double q, double q0);

/// The measured geometry with the options' overrides. Throws InputError naming the file, the
/// inclination, the limit and the override when the inclination exceeds max_inclination_deg.
Geometry galaxyGeometry(const Moments& m, const DeprojectOptions& opt, const std::string& path);

struct Deprojection {
    Band face_on;     ///< square, side 2*ceil(radius_px)+1: major axis along +x, minor along y, stretched by 1/cos i
    Geometry geometry;
    double radius_px = 0;                ///< crop radius in face-on pixels (= input pixels along the major axis)
    int crop_x0 = 0, crop_y0 = 0, crop_x1 = 0, crop_y1 = 0; ///< input-pixel box holding the crop ellipse (inclusive)
    std::vector<double> edge_background; ///< deprojectGalaxy: per channel, what was left at the map radius (taken off)
};

/// Resamples band to face-on (rotate the major axis onto x, stretch the minor axis by 1/cos i) and crops
/// a square around the galaxy; the centre lands on the middle pixel. Uses geometry and the region of m
/// for the crop radius (unless overridden).
Deprojection deproject(const Band& band, const Moments& m, const DeprojectOptions& opt = {});

/// deproject() of the band times the segment's weight, cropped at the segment's map radius (unless
/// opt.crop_radius_px overrides it); plain deproject() when the segment is empty.
Deprojection deprojectGalaxy(const Band& band, const Moments& m, const GalaxySegment& seg, const DeprojectOptions& opt);

// ---- The faint disk smoothed to a signal-to-noise ratio (denoise.cpp) ----------------------------

/// Adaptive smoothing of the face-on map, as ASMOOTH does for X-ray images (Ebeling, White & Rangarajan 2006, MNRAS
/// 368, 65): each pixel takes the narrowest Gaussian of a ladder (sigma 0, 1, 1.4, 2, ... max_scale_px) at which its
/// light reaches `snr` sky sigmas, so the faint outer disk is smooth while the arms, knots and nucleus stay as taken.
struct DenoiseOptions {
    double snr = 20.0;         ///< the light's (the channels' sum) S/N each pixel is smoothed to; 0: off
    double colour_snr = 80.0;  ///< and its colour's (each channel's share of the sum: the dust is fitted from it)
    double max_scale_px = 8.0; ///< the widest Gaussian's sigma (face-on px); fainter light keeps its S/N
};

struct Denoising {
    std::vector<double> sigma;      ///< per channel, the pixel noise used: the sky's, else the faint disk's (empty when off)
    std::string sigma_from;         ///< "sky" or "the faint disk's pixel differences" (a channel whose sky has none)
    std::vector<double> scales_px;  ///< the ladder (0: the pixel itself)
    std::vector<double> unit_noise; ///< per scale: the face-on RMS of a unit white noise on the input, de-projected and smoothed
    Image<float> noise_gain;        ///< per face-on pixel: that RMS at the pixel's own scale times the segment's fade
                                    ///< there (channel c's noise is sigma[c] times it); empty when off
    size_t smoothed = 0;            ///< face-on pixels of the galaxy (weight > 0) that took a kernel
    double median_scale_px = 0;     ///< their median sigma
};

// ---- The whole chain -----------------------------------------------------------------------------

struct PreprocessOptions {
    SkyOptions sky;
    bool sky_gradient = true;    ///< also fit and subtract the sky's gradient (a plane over a mesh of box medians)
    SkyPlaneOptions sky_plane;
    bool remove_stars = true;
    StarOptions stars;
    MomentOptions moments;
    SegmentOptions segment;
    bool segment_galaxy = true;  ///< segment the galaxy (mask companions, map radius from the outer isophote, fade)
    bool ellipse_geometry = true;///< geometry from isophote ellipses (false: from the moments)
    DeprojectOptions deproject;
    DenoiseOptions denoise;
};

struct Preprocessed {
    Band cleaned; ///< sky-subtracted, star-removed input (input orientation)
    SkyEstimate sky;
    SkyPlane sky_plane;       ///< the gradient subtracted after sky.level (empty coeff: none)
    StarMask stars;
    Moments moments;          ///< as measured; with ellipse geometry its centre, PA and axis ratio are the ellipses'
    Moments raw_moments;      ///< the moments before the ellipse geometry replaced them
    GalaxySegment segment;    ///< empty when segment_galaxy is false
    Deprojection deprojection;///< of the cleaned band times the segment's weight
    Image<float> knots_face_on; ///< stars.knots de-projected as the band is (one channel, 0..1); empty without knots
    Denoising denoise;          ///< what smoothed deprojection.face_on's faint light
};

/// `b` (any channels, on p's input grid) de-projected onto p.deprojection's face-on grid: p's geometry and crop.
Band deprojectOnGrid(const Band& b, const Preprocessed& p, const DeprojectOptions& opt);

/// Smooths p.deprojection.face_on's faint light to opt.snr (DenoiseOptions) with p.sky's noise; `dopt` is the
/// de-projection's options (the grid). Nothing when opt.snr <= 0 or no noise is measured (neither the sky's nor the disk's).
void denoiseFaceOn(Preprocessed& p, const DenoiseOptions& opt, const DeprojectOptions& dopt);

/// Sky, stars, moments, geometry, de-projection of one band.
Preprocessed preprocess(const Band& band, const PreprocessOptions& opt = {});

/// The most memory preprocess() holds at once for the geometry alone (DeprojectOptions::resample off), the picture
/// as read included, for a `shape` picture: (70 + 10 x channels) bytes a pixel and 64 MiB (OpenImageIO's buffer for
/// converting the rows it reads). Measured peaks less the libraries' (pipeline/bench_geometry_memory.sh): 89 bytes a
/// pixel RGB(A) and 70 grey at 2048^2 and 3072^2, rising slowly with the size; the estimate is 12-14% above them
/// there, more for smaller pictures. For a job to say before it reads a picture whether it can finish, and for
/// `galaxyvdb geometry` to measure two at a time only where both fit.
std::uint64_t geometryPeakBytes(const ImageShape& shape);

/// The picture at `path`'s shape, from its header, once its geometry's peak is known to fit in the memory available:
/// else InputError "<path>: <job> a W x H picture needs about X of memory, but only Y is available ...; bin or crop it".
ImageShape requireGeometryMemory(const std::string& path, const std::string& job);

/// Several bands of one galaxy on one grid (checkSameGrid): each band gets its own sky and star
/// removal; the geometry and crop measured on bands[reference] are applied to all.
std::vector<Preprocessed> preprocessBands(const std::vector<Band>& bands, size_t reference, const PreprocessOptions& opt = {});

/// The photograph (display-referred through `display`) with what pre-processing found: the disk's outline at the
/// crop radius (yellow), centre and major axis (cyan), the isophote ellipses (magenta), a bar (orange), masked
/// companions (red tint) and removed stars (green circles).
ImageRGB geometryFigure(const Band& input, const Preprocessed& p, const DisplayOptions& display);

} // namespace galaxy
