// The reconstruction pipeline: see recon.h.
#include "galaxy/recon/recon.h"
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/error.h"
#include "galaxy/render/camera.h"
#include "galaxy/recon/filters.h"
#include "galaxy/recon/observed.h"
#include "galaxy/render/raymarch.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdlib>
#include <limits>
#include <memory>

namespace galaxy {

Quality parseQuality(const std::string& s)
{
    if (s == "draft") return Quality::Draft;
    if (s == "standard") return Quality::Standard;
    if (s == "final") return Quality::Final;
    throw InputError("unknown quality '" + s + "' (draft, standard or final)");
}

const char* toString(Quality q)
{
    switch (q) {
    case Quality::Draft: return "draft";
    case Quality::Standard: return "standard";
    case Quality::Final: return "final";
    }
    return "?";
}

glm::dvec3 psnr(const ImageRGB& a, const ImageRGB& ref)
{
    if (a.width != ref.width || a.height != ref.height) throw InputError("PSNR of images of different sizes");
    glm::dvec3 out(0.0);
    for (int ch = 0; ch < 3; ++ch) {
        double peak = 0, se = 0;
        size_t cnt = 0;
        for (size_t q = 0; q < size_t(a.width) * a.height; ++q) {
            const float x = a.rgb[3 * q + ch], r = ref.rgb[3 * q + ch];
            if (!std::isfinite(x) || !std::isfinite(r)) continue;
            peak = std::max(peak, double(r));
            se += double(x - r) * (x - r);
            ++cnt;
        }
        if (cnt == 0) { out[ch] = std::numeric_limits<double>::quiet_NaN(); continue; }
        const double mse = se / cnt;
        out[ch] = mse > 0 ? 10.0 * std::log10(peak * peak / mse) : std::numeric_limits<double>::infinity();
    }
    return out;
}

double lightThicknessRatio(const GalaxyVolume& vol)
{
    double s = 0, z2 = 0, r2 = 0;
    const openvdb::math::Transform& xf = vol.illumination->transform();
    for (auto it = vol.illumination->cbeginValueOn(); it; ++it) {
        const openvdb::Vec3d p = xf.indexToWorld(it.getCoord());
        const double w = *it;
        s += w, z2 += w * p.z() * p.z(), r2 += w * (p.x() * p.x() + p.y() * p.y());
    }
    return s > 0 && r2 > 0 ? std::sqrt(z2 / r2) : 0.0;
}


namespace {

using namespace recon_detail;

std::string isoDate()
{
    // SOURCE_DATE_EPOCH (reproducible builds) fixes the date, so that reruns write identical files.
    std::time_t t = std::time(nullptr);
    if (const char* e = std::getenv("SOURCE_DATE_EPOCH")) t = std::time_t(std::strtoll(e, nullptr, 10));
    char buf[32];
    std::tm tm{};
    gmtime_r(&t, &tm);
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}


nlohmann::json channels(const glm::dvec3& v, bool mono)
{
    return mono ? nlohmann::json{nullptr, v.y, nullptr} : nlohmann::json{v.x, v.y, v.z};
}


} // namespace

namespace {

// The run's progress as the fraction of its expected time, stage by stage, so that an ETA of elapsed x (1 - f) / f
// holds from the first stages on (a linear split of the stages made the early ETA 4x too long: 8%, ETA 89 s, done
// in 22 s). Costs in seconds on the machine they were measured on (M81, 512^2, at draft, standard and final, 2
// cores; only their ratios matter): reading, pre-processing, the face-on maps and the observed view grow with the
// input's pixels P (1.0, 3.0 and 4.3 s per 512^2); the fit with the levels' texels (2.7e-5 s per texel and sweep,
// about 3 sweeps a level); the volume with n^2 x depth (1e-7 s); the oblique checks with their pixels (1.6e-5 s).
class ProgressPlan {
public:
    ProgressPlan(double inputPixels, int n, int levels, int depth)
    {
        const double P = inputPixels / (512.0 * 512.0);
        double fit = 0.0;
        for (int L = 0; L < levels; ++L) fit += std::pow(double(n >> (levels - 1 - L)), 2.0);
        const double w = std::min(512, std::max(256, n));
        mCost = {{"read", 0.03 * P},      {"preprocess", 1.0 * P},  {"maps_and_shape", 3.0 * P},
                 {"fit", 2.7e-5 * 3.0 * fit}, {"volume", 1e-7 * n * n * depth}, {"render", 4.3 * P + 1.6e-5 * 2.0 * w * w}};
    }
    /// The fraction of the run done `within` (0..1) of the way through `stage`.
    double at(const std::string& stage, double within = 0.0) const
    {
        double before = 0.0, total = 0.0, self = 0.0;
        bool seen = false;
        for (const auto& [name, cost] : mCost) {
            if (name == stage) seen = true, self = cost;
            else if (!seen) before += cost;
            total += cost;
        }
        return std::clamp((before + std::clamp(within, 0.0, 1.0) * self) / total, 0.0, 1.0);
    }
private:
    std::vector<std::pair<std::string, double>> mCost;
};

// The map resolution and depth a run will have, before its maps are made (the face-on image can cap them).
ProgressPlan initialPlan(const ReconOptions& opt, double inputPixels)
{
    const int n = opt.map_res > 0 ? opt.map_res : (opt.quality == Quality::Draft ? 128 : opt.quality == Quality::Standard ? 256 : 512);
    int levels = 1;
    while (!opt.dense && (n >> levels) >= 32 && (n >> levels) % 2 == 0 && levels < 4) ++levels; // as faceOnMaps
    return ProgressPlan(inputPixels, n, levels, opt.depth > 0 ? opt.depth : std::max(2, n / 6));
}

} // namespace

ReconResult reconstruct(const ReconOptions& opt, const std::function<void(const ReconProgress&)>& progress)
{
    const auto t0 = Clock::now();
    nlohmann::json stages = nlohmann::json::object();
    const auto report = [&](const std::string& stage, double f, const std::string& detail = {}) {
        if (opt.cancel && opt.cancel->load()) throw Cancelled();
        if (progress) progress({stage, f, detail});
    };
    std::unique_ptr<tbb::global_control> limit;
    if (opt.threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
    validateOptions(opt);

    auto ts = Clock::now();
    report("read", 0.0);
    const Inputs in = readInputs(opt);
    stages["read"] = since(ts);
    ProgressPlan plan = initialPlan(opt, double(in.bands[0].width) * in.bands[0].height);

    ts = Clock::now();
    report("preprocess", plan.at("preprocess"));
    const std::vector<Preprocessed> pre = preprocessBands(in.bands, 0, opt.preprocess);
    stages["preprocess"] = since(ts);

    ts = Clock::now();
    ReconResult R;
    R.visible = pre[0];
    R.visible_input = in.bands[0];
    const ModelParams model0 = ModelParams::defaults(opt.albedo, opt.table);
    const Maps M = faceOnMaps(opt, in, pre, model0);
    const int n = M.n;
    R.n = n;
    const Scale sc = physicalScale(opt, in.bands[0], M);
    const ShapeOptions so = scaledShape(opt, sc);
    stages["maps_and_shape"] = since(ts);
    plan = ProgressPlan(double(in.bands[0].width) * in.bands[0].height, n, M.levels, so.depth > 0 ? so.depth : std::max(2, n / 6));

    ts = Clock::now();
    Fitted fit = fitCoarseToFine(opt, M, so, model0, [&](const std::string& stage, double f, const std::string& detail) {
        report(stage, plan.at("fit", f), detail);
    });
    const FitOutcome& total = fit.total;
    const ColourParams& colours = total.colours;
    stages["fit"] = since(ts);

    ts = Clock::now();
    report("volume", plan.at("volume"));
    ModelParams model = model0;
    model.star_color = colours.star_color;
    model.direct_emission = colours.direct_emission;
    R.volume = buildVolume(fit.full, fit.colsFull, so, model);
    const ColourMap cmap = opt.colour_map ? estimateColourMap(M, fit, model0, opt.t_min) : ColourMap{};
    attachColourMap(R.volume, cmap, n);
    stages["volume"] = since(ts);

    ts = Clock::now();
    report("render", plan.at("render"));
    renderChecks(R, opt, M, fit, sc);
    stages["render"] = since(ts);
    R.D = total.D;
    R.S = fit.full.S;
    R.fit = total;
    const ShapeColumns& cols = fit.colsFull;

    // ---- numbers ----
    glm::dvec3 p, ssd, po, ssdo;
    scores(R.render_final, R.deprojected, M.mono, p, ssd);
    scores(R.observed, R.observed_target, M.mono, po, ssdo);
    const Preprocessed& vis = pre[0];
    const Geometry& g = vis.deprojection.geometry;
    const GalaxySegment& seg = vis.segment;
    const double q0 = opt.preprocess.deproject.q0;
    const auto inclOf = [&](double q) { return inclinationFromAxisRatio(std::clamp(q, 0.0, 1.0), q0); };
    const double inclSigma = seg.ellipse_geometry && !opt.preprocess.deproject.inclination_deg
                                 ? 0.5 * std::abs(inclOf(g.axis_ratio - seg.axis_ratio_sigma) - inclOf(g.axis_ratio + seg.axis_ratio_sigma))
                                 : 0.0;
    nlohmann::json conv = nlohmann::json::array();
    for (const auto& c : total.convergence)
        conv.push_back({{"level", c.level}, {"n", c.n}, {"sweep", c.sweep}, {"objective", c.objective},
                        {"column_marches", c.evaluations}, {"seconds", c.seconds}});
    nlohmann::json ellipses = nlohmann::json::array();
    for (const auto& e : seg.ellipses)
        ellipses.push_back({{"sma_px", e.sma_px}, {"level", e.level}, {"center_px", {e.cx, e.cy}}, {"position_angle_deg", e.pa_deg},
                            {"axis_ratio", e.axis_ratio}, {"points", e.points}});
    const bool ellipseMethod = opt.preprocess.segment_galaxy && opt.preprocess.ellipse_geometry && seg.ellipse_geometry;
    nlohmann::json j;
    j["galaxyvdb"] = "recon";
    j["date"] = isoDate();
    j["inputs"] = {{"visible", opt.visible}, {"stars", opt.stars}, {"dust", opt.dust}, {"dust_weights", opt.dust_weights}};
    j["bands"] = {{"star_light", M.starSource}, {"initial_dust", M.dustSource}, {"single_band_visible", M.mono}};
    j["deprojection"] = {{"center_px", {g.cx, g.cy}},
                         {"center_convention", "input pixels: x = column, y = row (row 0 at the top), pixel centres at integers"},
                         {"position_angle_deg", g.pa_deg},
                         {"position_angle_convention", "major axis, counter-clockwise as displayed from the image +x axis (right) toward up; in [0, 180)"},
                         {"axis_ratio", g.axis_ratio},
                         {"inclination_deg", g.inclination_deg},
                         {"geometry_method", ellipseMethod ? "isophote ellipses" : (opt.preprocess.moments.isophote ? "isophote moments" : "intensity moments")},
                         {"uncertainty", {{"center_px", {seg.cx_sigma, seg.cy_sigma}}, {"position_angle_deg", seg.pa_sigma_deg},
                                          {"axis_ratio", seg.axis_ratio_sigma}, {"inclination_deg", inclSigma},
                                          {"meaning", "scatter (1.4826 MAD) of the isophote-ellipse fits; 0 where not measured"}}},
                         {"moments", {{"center_px", {vis.raw_moments.cx, vis.raw_moments.cy}}, {"position_angle_deg", vis.raw_moments.pa_deg},
                                      {"axis_ratio", vis.raw_moments.axis_ratio}}},
                         {"ellipses", ellipses},
                         {"notes", seg.notes},
                         {"q0", q0},
                         {"face_on_px", M.F},
                         {"crop_radius_px", vis.deprojection.radius_px},
                         {"outer_isophote_px", seg.outer_radius_px},
                         {"companions_masked", seg.companions},
                         {"stars_removed", vis.stars.stars.size()},
                         {"sky_level", vis.sky.level}};
    j["scale"] = {{"method", sc.method},
                  {"kpc_per_px", sc.kpc_per_px},
                  {"map_radius_kpc", sc.map_radius_kpc},
                  {"disk_scale_length_px", sc.h_R_px},
                  {"disk_scale_length_kpc", sc.h_R_kpc},
                  {"disk_scale_length_measured", sc.h_R_measured},
                  {"pixel_scale_arcsec", sc.pixel_scale_arcsec > 0 ? nlohmann::json(sc.pixel_scale_arcsec) : nlohmann::json(nullptr)},
                  {"pixel_scale_source", sc.pixel_scale_source},
                  {"distance_mpc", opt.distance_mpc ? nlohmann::json(*opt.distance_mpc) : nlohmann::json(nullptr)},
                  {"note", sc.note}};
    j["fit"] = {{"mode", opt.dense ? "dense" : "separable"},
                {"quality", toString(opt.quality)},
                {"map_res", n},
                {"levels", M.levels},
                {"depth_voxels", cols.nz},
                {"ssd", channels(ssd, M.mono)},
                {"psnr_db", channels(p, M.mono)},
                {"observed_psnr_db", channels(po, M.mono)},
                {"observed_ssd", channels(ssdo, M.mono)},
                {"observed_note", "the volume rendered at the measured geometry onto the visible input's pixel grid, against the "
                                  "input with sky and stars removed (masked companions left out), in the input's normalised units"},
                {"ssd_units", "face-on radiance: the visible image normalised by its 99.9th luminance percentile, times cos i"},
                {"objective_start", total.objective_start},
                {"objective", total.objective},
                {"iterations", total.iterations},
                {"objective_evaluations", total.objective_evaluations},
                {"column_marches", total.column_marches},
                {"status", total.status},
                {"ftol", fit.fs.ftol},
                {"max_sweeps_per_level", fit.fs.max_sweeps},
                {"convergence", conv}};
    j["parameters"] = {{"star_color", {colours.star_color.x, colours.star_color.y, colours.star_color.z}},
                       {"direct_emission", colours.direct_emission},
                       {"albedo", opt.albedo},
                       {"voxel_kpc", cols.voxel_kpc},
                       {"dust_height_kpc", so.dust_height_kpc},
                       {"star_height_kpc", so.star_height_kpc},
                       {"thickness_ratio", opt.thickness_ratio},
                       {"profile_cutoff_heights", so.cutoff},
                       {"bulge_radius_kpc", fit.full.bulge_radius_kpc},
                       {"bulge_flattening", so.bulge_flattening},
                       {"small_scale_light_fraction", [&] {
                            double c = 0, t = 0;
                            for (size_t q = 0; q < fit.full.S.size(); ++q) t += fit.full.S[q], c += fit.full.C.empty() ? 0.0 : std::abs(fit.full.C[q]);
                            return t > 0 ? c / t : 0.0;
                        }()},
                       {"dust_noise", so.dust_noise},
                       {"star_noise", so.star_noise},
                       {"noise_scale_kpc", so.noise_scale_kpc},
                       {"seed", so.seed},
                       {"t_min", opt.t_min},
                       {"visible_scale", M.visScale},
                       {"brightness_cos_i", M.brightness},
                       {"dust_max", *std::max_element(total.D.begin(), total.D.end())}};
    j["star_color_map"] = {{"written", !cmap.m.empty()},
                           {"max_deviation", cmap.max_deviation},
                           {"face_on_psnr_db_g_single_colour", cmap.m.empty() ? nlohmann::json(nullptr) : nlohmann::json(cmap.psnr_g_single)},
                           {"meaning", "per-texel multiplier of star_color (luminance-neutral), grid 'star_color_map'"}};
    j["shape_check"] = {{"light_weighted_z_rms_over_r_rms", lightThicknessRatio(R.volume)},
                        {"exponential_disk_expectation", 1.0 / (std::sqrt(3.0) * opt.thickness_ratio)}};
    j["active_voxels"] = {{"density", R.volume.density->activeVoxelCount()},
                          {"illumination", R.volume.illumination->activeVoxelCount()},
                          {"dense_equivalent", std::int64_t(n) * n * cols.nz}};
    j["wall_seconds"] = stages;
    j["wall_seconds"]["total"] = since(t0);
    j["threads"] = opt.threads;

    // Provenance in the file (MODEL.md §7).
    auto& pv = R.volume.provenance;
    pv["generator"] = "galaxyvdb recon";
    pv["date"] = j["date"].get<std::string>();
    pv["input_visible"] = opt.visible;
    if (!opt.stars.empty()) pv["input_stars"] = opt.stars;
    if (!opt.dust.empty()) pv["input_dust"] = nlohmann::json(opt.dust).dump();
    pv["star_light_source"] = M.starSource;
    pv["initial_dust_source"] = M.dustSource;
    nlohmann::json dpv = j["deprojection"];
    dpv.erase("ellipses");
    pv["deprojection"] = dpv.dump();
    pv["scale"] = j["scale"].dump();
    pv["fit_psnr_db"] = j["fit"]["psnr_db"].dump();
    pv["fit_observed_psnr_db"] = j["fit"]["observed_psnr_db"].dump();
    pv["fit_ssd"] = j["fit"]["ssd"].dump();
    pv["fit_mode"] = j["fit"]["mode"];
    pv["quality"] = toString(opt.quality);
    pv["seed"] = std::to_string(so.seed);
    pv["length_unit_note"] = sc.note;
    pv["length_scale_method"] = sc.method;
    R.report = j;
    report("done", 1.0);
    return R;
}

} // namespace galaxy
