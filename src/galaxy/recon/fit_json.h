#pragma once
// fit.json: what a reconstruction measured, as a struct (ReconReport) and its JSON. reconstruct() fills it,
// writeReconOutputs() (output_folder.h) writes it as fit.json and report.html (report_html.h) reads its fields, the
// CLI prints from it, galaxy/batch reads fit.json back into it.
//
//   galaxy::ReconResult r = galaxy::reconstruct(opt);
//   double g = r.report.fit.psnr_db[1];                       // face-on PSNR in G
//   nlohmann::json j = galaxy::toJson(r.report);              // the content of fit.json
//   galaxy::ReconReport back = galaxy::reconReportFromJson(j); // keys missing from j keep their defaults
//
// All of fit.json is built in fit_json.cpp: the JSON keys are spelled once there, and the report is filled there
// from the stages' results. A number that is not there is NaN here and null in the file: the R and B channels of a
// single-band fit, an unknown pixel scale or distance, PSNR of identical images.
#include "galaxy/recon/fit_maps.h"
#include "galaxy/preprocess/preprocess.h"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace galaxy {

struct ReconReport {
    static constexpr double none = std::numeric_limits<double>::quiet_NaN();
    using Channels = std::array<double, 3>; ///< R, G, B (NaN: not fitted)

    std::string generator = "recon";        ///< key "galaxyvdb": what wrote the file (galaxy/core/atomic_dir.h checks it)
    std::string date;                       ///< ISO 8601 UTC (SOURCE_DATE_EPOCH when set)

    struct Inputs {
        std::string visible, stars;
        std::vector<std::string> dust;
        std::vector<double> dust_weights;
    } inputs;

    struct Bands {
        std::string star_light, initial_dust; ///< where S and the initial dust map came from
        bool single_band_visible = false;
        size_t knot_texels = 0; ///< fit-grid texels on HII knots, whose colour the dust fit took from around them
        struct Smoothing {      ///< the visible band's faint disk smoothed to a S/N (preprocess.h, DenoiseOptions)
            double snr = 0, colour_snr = 0;  ///< the targets (0: off)
            std::vector<double> noise_sigma; ///< per channel, the pixel noise (linear; empty: none measured, nothing smoothed)
            std::string noise_from;          ///< "sky" or "the faint disk's pixel differences"
            size_t smoothed_pixels = 0;      ///< face-on pixels of the galaxy that took a kernel...
            double median_sigma_px = 0;      ///< ...and their median Gaussian sigma (face-on px)
        } smoothing;
    } bands;

    struct Deprojection {
        std::array<double, 2> centre_px{0.0, 0.0};
        std::string centre_convention = "input pixels: x = column, y = row (row 0 at the top), pixel centres at integers";
        /// The centre is the nucleus: how far it lies from the isophote ellipses' median centre (a lopsided disk's
        /// outer isophotes are centred off it); 0 nearly edge-on, from the moments or with --center
        double nucleus_shift_px = 0;
        double position_angle_deg = 0;
        std::string position_angle_convention =
            "major axis, counter-clockwise as displayed from the image +x axis (right) toward up; in [0, 180)";
        double axis_ratio = 1, inclination_deg = 0;
        /// The major axis on the sky, east of north in [0, 180), through the FITS file's WCS (null without one; its
        /// uncertainty is the PA's)
        double position_angle_east_of_north_deg = none;
        std::string geometry_method;        ///< "isophote ellipses", "isophote moments" or "intensity moments"
        struct Uncertainty {
            std::array<double, 2> centre_px{0.0, 0.0};
            double position_angle_deg = 0, axis_ratio = 0, inclination_deg = 0;
            std::string meaning = "scatter (1.4826 MAD) of the isophote-ellipse fits; 0 where not measured";
        } uncertainty;
        struct Moments {                     ///< the moments' geometry, before the ellipses replaced it
            std::array<double, 2> centre_px{0.0, 0.0};
            double position_angle_deg = 0, axis_ratio = 1;
            double ellipticity_sigma = kMomentsEllipticitySigma; ///< their uncertainty per ellipticity-vector component (measured)
        } moments;
        std::vector<IsophoteEllipse> ellipses;
        /// Each geometry cue's estimate (geometry_cues.cpp) and which decided ("outer isophotes + symmetry", ...).
        std::vector<GeometryCue> cues;
        std::string geometry_cue;
        BarEstimate bar;
        double disk_inner_px = 0;           ///< the outer-disk ellipses start here
        std::vector<std::string> notes;     ///< warnings (nearly face-on, disturbed, few fits)
        double q0 = 0;
        int face_on_px = 0;
        double crop_radius_px = 0, outer_isophote_px = 0;
        int companions_masked = 0;
        std::size_t stars_removed = 0;
        /// A crowded star field (stars outlined downhill) and the compact sources kept there as the galaxy's
        /// own, for the group they sit in (StarMask::crowded, grouped_kept)
        bool crowded_field = false;
        std::size_t stars_kept_in_groups = 0;
        /// Compact sources kept for their colour (off the stellar locus: HII knots), and the locus' slope with the
        /// tint ln R - ln B (0: a flat locus; StarMask::knots_kept, locus_slope)
        std::size_t sources_kept_for_colour = 0;
        double stellar_locus_slope = 0;
        std::vector<double> sky_level;      ///< per channel
        std::vector<double> sky_gradient_per_px; ///< per channel (d/dx, d/dy) of the subtracted sky plane; empty: none detected
        std::vector<double> edge_background;///< per channel, what was left at the map radius and taken off
    } deprojection;

    struct Scale {
        std::string method;                 ///< "distance", "map radius" or "scale length"
        double kpc_per_px = 0, map_radius_kpc = 0;
        double disk_scale_length_px = 0, disk_scale_length_kpc = 0;
        bool disk_scale_length_measured = false;
        double pixel_scale_arcsec = none;   ///< NaN: unknown
        std::string pixel_scale_source;
        double distance_mpc = none;         ///< NaN: not given
        std::string note;
    } scale;

    struct Fit {
        std::string mode, quality;          ///< "dense" | "separable"; "draft" | "standard" | "final"
        int map_res = 0, levels = 0, depth_voxels = 0;
        Channels ssd{none, none, none}, psnr_db{none, none, none};
        Channels observed_psnr_db{none, none, none}, observed_ssd{none, none, none};
        std::string observed_note = "the volume rendered at the measured geometry onto the visible input's pixel grid, against the "
                                    "input with sky and stars removed (masked companions left out), in the input's normalised units";
        std::string ssd_units = "face-on radiance: the visible image normalised by its 99.9th luminance percentile, times cos i";
        double objective_start = 0, objective = 0;
        int iterations = 0;
        std::int64_t objective_evaluations = 0, column_marches = 0;
        std::string status;
        double ftol = 0;
        int max_sweeps_per_level = 0;
        std::vector<ConvergencePoint> convergence;
    } fit;

    struct Parameters {
        std::array<double, 3> star_colour{0.0, 0.0, 0.0};
        double direct_emission = 0, albedo = 0, voxel_kpc = 0, dust_height_kpc = 0, star_height_kpc = 0;
        double thickness_ratio = 0, profile_cutoff_heights = 0, bulge_radius_kpc = 0, bulge_flattening = 0;
        double cloud_aspect = 0, bulge_light_fraction = 0, dust_noise = 0, star_noise = 0, noise_scale_kpc = 0;
        double noise_observed_residual = none; ///< the residual the noise's amplitudes come from (NaN: --no-noise)
        std::uint64_t seed = 0;
        double t_min = 0, visible_scale = 0, brightness_cos_i = 0, dust_max = 0;
    } parameters;

    struct StarColourMap {
        bool written = false;
        double max_deviation = 0;
        double face_on_psnr_db_g_single_colour = none; ///< NaN: no map written
        std::string meaning = "per-texel multiplier of star_color (luminance-neutral), grid 'star_color_plane'";
    } star_colour_map;

    struct ShapeCheck {
        double light_weighted_z_rms_over_r_rms = 0, exponential_disk_expectation = 0;
    } shape_check;

    struct Refinement {                      ///< the vertical parameters fitted to the observed view (stage_refine.cpp)
        bool ran = false, kept = false;
        std::string note;
        struct Parameter {
            std::string name;
            double before = 0, after = 0, lo = 0, hi = 0;
        };
        std::vector<Parameter> parameters;   ///< after: the volume's value when kept (the report's parameters hold it)
        Channels observed_psnr_db_before{none, none, none}, observed_psnr_db_after{none, none, none};
        double coarse_objective_ratio = none; ///< the coarse fit's observed-view SSD at its end over its start
        int coarse_texels = 0, evaluations = 0;
        double seconds = 0;
        std::string meaning = "Powell on the observed view's SSD at coarse_texels across; kept only if the full maps' observed "
                              "view (at half the input's resolution, one star colour) comes closer: its PSNR before and after";
    } refinement;

    struct Valley {                          ///< the star colour / direct emission valley tied by the observed view (--valley)
        bool ran = false, moved = false;
        std::string note;
        double free_direct_emission = none, chosen_direct_emission = none, free_objective = none, free_observed_ssd = none;
        struct Candidate {
            double direct_emission = 0, objective = 0, observed_ssd = 0;
            bool admissible = false;
        };
        std::vector<Candidate> candidates;
        double seconds = 0;
        std::string meaning = "the last level fitted again with the direct emission held at each candidate's; admissible: its "
                              "face-on objective no higher than the free fit's; of those, the one with the smallest observed-view SSD "
                              "(the full maps without the texture, half the input's resolution) is kept if below the free fit's";
    } valley;

    struct ActiveVoxels {                    ///< < 0: not counted
        std::int64_t density = -1, illumination = -1, dense_equivalent = -1;
    } active_voxels;

    std::map<std::string, double> stage_seconds; ///< wall time of each stage (read, preprocess, ..., render)
    double total_seconds = 0;
    int threads = 0;
    std::int64_t vdb_file_bytes = -1;        ///< galaxy.vdb's size, set by writeReconOutputs (< 0: not written, left out)
};

/// fit.json's "deprojection" object from pre-processing's result (also `galaxyvdb geometry --json`); face_on_px: the
/// face-on map's size (0 where no map was made).
ReconReport::Deprojection deprojectionReport(const PreprocessOptions& opt, const Preprocessed& vis, int face_on_px);

/// The "deprojection" object alone, as fit.json writes it.
nlohmann::json toJson(const ReconReport::Deprojection& d);

/// fit.json's content.
nlohmann::json toJson(const ReconReport& r);

/// The inverse of toJson; keys that are missing (an older or partial file) keep the struct's defaults, null reads as
/// NaN. Throws nlohmann::json::exception for a key of the wrong type.
ReconReport reconReportFromJson(const nlohmann::json& j);

} // namespace galaxy
