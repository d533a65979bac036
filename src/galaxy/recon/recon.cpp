// The reconstruction pipeline: see recon.h.
#include "galaxy/recon/recon.h"
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/error.h"
#include "galaxy/render/camera.h"
#include "galaxy/image/filters.h"
#include "galaxy/recon/observed.h"
#include "galaxy/render/raymarch.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdlib>
#include <limits>
#include <map>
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


} // namespace

namespace {

using namespace recon_detail;

// The run's progress as the fraction of its expected time, stage by stage, so that an ETA of elapsed x (1 - f) / f
// holds from the first stages on (a linear split of the stages made the early ETA 4x too long: 8%, ETA 89 s, done
// in 22 s). Costs in seconds on the machine they were measured on (M81, 512^2, at draft, standard and final, 2
// cores; only their ratios matter): reading, pre-processing, the face-on maps and the observed view grow with the
// input's pixels P (1.0, 3.0 and 4.3 s per 512^2); the fit with the levels' texels (2.7e-5 s per texel and sweep,
// about 3 sweeps a level); the volume with n^2 x depth (1e-7 s); the oblique checks, the perspective preview and
// the close-up with their pixels (1.6e-5 s).
class ProgressPlan {
public:
    ProgressPlan(double inputPixels, int n, int levels, int depth)
    {
        const double P = inputPixels / (512.0 * 512.0);
        double fit = 0.0;
        for (int L = 0; L < levels; ++L) fit += std::pow(double(n >> (levels - 1 - L)), 2.0);
        const double w = kCheckViewPx;
        mCost = {{"read", 0.03 * P},      {"preprocess", 1.0 * P},  {"maps_and_shape", 3.0 * P},
                 {"fit", 2.7e-5 * 3.0 * fit}, {"volume", 1e-7 * n * n * depth}, {"render", 4.3 * P + 1.6e-5 * (2.0 * w * w + double(kPreviewW) * (kPreviewH + kCloseUpH))}};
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
struct PlannedSize {
    int n, depth;
};
PlannedSize plannedSize(const ReconOptions& opt)
{
    const int n = opt.map_res > 0 ? opt.map_res : preset(opt.quality).map_res;
    return {n, opt.depth > 0 ? opt.depth : std::max(2, n / 6)};
}

ProgressPlan initialPlan(const ReconOptions& opt, double inputPixels)
{
    const auto [n, depth] = plannedSize(opt);
    int levels = 1;
    while (!opt.dense && (n >> levels) >= 32 && (n >> levels) % 2 == 0 && levels < 4) ++levels; // as faceOnMaps
    return ProgressPlan(inputPixels, n, levels, depth);
}

// ---- the report (fit.json, recon_report.h) ----

ReconReport::Channels channels(const glm::dvec3& v, bool mono)
{
    return mono ? ReconReport::Channels{ReconReport::none, v.y, ReconReport::none} : ReconReport::Channels{v.x, v.y, v.z};
}

ReconReport::Scale scaleReport(const ReconOptions& opt, const Scale& sc)
{
    ReconReport::Scale s;
    s.method = sc.method;
    s.kpc_per_px = sc.kpc_per_px;
    s.map_radius_kpc = sc.map_radius_kpc;
    s.disk_scale_length_px = sc.h_R_px;
    s.disk_scale_length_kpc = sc.h_R_kpc;
    s.disk_scale_length_measured = sc.h_R_measured;
    if (sc.pixel_scale_arcsec > 0) s.pixel_scale_arcsec = sc.pixel_scale_arcsec;
    s.pixel_scale_source = sc.pixel_scale_source;
    if (opt.distance_mpc) s.distance_mpc = *opt.distance_mpc;
    s.note = sc.note;
    return s;
}

// The scores of the face-on fit and of the observed view (PSNR, SSD) and the optimiser's record.
ReconReport::Fit fitReport(const ReconOptions& opt, const ReconResult& R, const Maps& M, const Fitted& fit)
{
    glm::dvec3 p, ssd, po, ssdo;
    scores(R.render_final, R.deprojected, M.mono, p, ssd);
    scores(R.observed, R.observed_target, M.mono, po, ssdo);
    const MapFitOutcome& total = fit.total;
    ReconReport::Fit f;
    f.mode = opt.dense ? "dense" : "separable";
    f.quality = toString(opt.quality);
    f.map_res = M.n;
    f.levels = M.levels;
    f.depth_voxels = fit.colsFull.nz;
    f.ssd = channels(ssd, M.mono);
    f.psnr_db = channels(p, M.mono);
    f.observed_psnr_db = channels(po, M.mono);
    f.observed_ssd = channels(ssdo, M.mono);
    f.objective_start = total.objective_start;
    f.objective = total.objective;
    f.iterations = total.iterations;
    f.objective_evaluations = total.objective_evaluations;
    f.column_marches = total.column_marches;
    f.status = total.status;
    f.ftol = fit.fs.ftol;
    f.max_sweeps_per_level = fit.fs.max_sweeps;
    f.convergence = total.convergence;
    return f;
}

ReconReport::Parameters parametersReport(const ReconOptions& opt, const Maps& M, const ShapeOptions& so, const Fitted& fit)
{
    const ColourParams& colours = fit.total.colours;
    ReconReport::Parameters q;
    q.star_colour = {colours.star_colour.x, colours.star_colour.y, colours.star_colour.z};
    q.direct_emission = colours.direct_emission;
    q.albedo = opt.albedo;
    q.voxel_kpc = fit.colsFull.voxel_kpc;
    q.dust_height_kpc = so.dust_height_kpc;
    q.star_height_kpc = so.star_height_kpc;
    q.thickness_ratio = opt.thickness_ratio;
    q.profile_cutoff_heights = so.cutoff;
    q.bulge_radius_kpc = fit.full.bulge_radius_kpc;
    q.bulge_flattening = so.bulge_flattening;
    q.cloud_aspect = so.cloud_aspect;
    double sb = 0, ss = 0;
    for (size_t k = 0; k < fit.full.S.size(); ++k) ss += fit.full.S[k], sb += fit.full.B.empty() ? 0.0 : fit.full.B[k];
    q.bulge_light_fraction = ss > 0 ? sb / ss : 0.0;
    q.dust_noise = so.dust_noise;
    q.star_noise = so.star_noise;
    q.noise_scale_kpc = so.noise_scale_kpc;
    q.seed = so.seed;
    q.t_min = opt.t_min;
    q.visible_scale = M.visScale;
    q.brightness_cos_i = M.brightness;
    q.dust_max = *std::max_element(fit.total.D.begin(), fit.total.D.end());
    return q;
}

// What the run measured: everything but the timings.
ReconReport makeReport(const ReconOptions& opt, const ReconResult& R, const Preprocessed& vis, const Maps& M, const Scale& sc,
                       const ShapeOptions& so, const Fitted& fit, const ColourMap& cmap)
{
    ReconReport rep;
    rep.date = isoDate();
    rep.inputs = {opt.visible, opt.stars, opt.dust, opt.dust_weights};
    rep.bands.star_light = M.starSource;
    rep.bands.initial_dust = M.dustSource;
    rep.bands.single_band_visible = M.mono;
    rep.deprojection = deprojectionReport(opt.preprocess, vis, M.F);
    rep.scale = scaleReport(opt, sc);
    rep.fit = fitReport(opt, R, M, fit);
    rep.parameters = parametersReport(opt, M, so, fit);
    rep.star_colour_map.written = !cmap.m.empty();
    rep.star_colour_map.max_deviation = cmap.max_deviation;
    if (!cmap.m.empty()) rep.star_colour_map.face_on_psnr_db_g_single_colour = cmap.psnr_g_single;
    rep.shape_check.light_weighted_z_rms_over_r_rms = lightThicknessRatio(R.volume);
    rep.shape_check.exponential_disk_expectation = 1.0 / (std::sqrt(3.0) * opt.thickness_ratio);
    rep.active_voxels.density = std::int64_t(R.volume.density->activeVoxelCount());
    rep.active_voxels.illumination = std::int64_t(R.volume.illumination->activeVoxelCount());
    rep.active_voxels.dense_equivalent = std::int64_t(M.n) * M.n * fit.colsFull.nz;
    rep.threads = opt.threads;
    return rep;
}

// Provenance in the file (MODEL.md §7): the report's geometry, scale and scores.
void setProvenance(GalaxyVolume& vol, const ReconReport& rep, const ReconOptions& opt, const ShapeOptions& so)
{
    const nlohmann::json j = toJson(rep);
    auto& pv = vol.provenance;
    pv["generator"] = "galaxyvdb recon";
    pv["date"] = rep.date;
    pv["input_visible"] = opt.visible;
    if (!opt.stars.empty()) pv["input_stars"] = opt.stars;
    if (!opt.dust.empty()) pv["input_dust"] = nlohmann::json(opt.dust).dump();
    pv["star_light_source"] = rep.bands.star_light;
    pv["initial_dust_source"] = rep.bands.initial_dust;
    nlohmann::json dpv = j["deprojection"];
    dpv.erase("ellipses");
    pv["deprojection"] = dpv.dump();
    pv["scale"] = j["scale"].dump();
    pv["fit_psnr_db"] = j["fit"]["psnr_db"].dump();
    pv["fit_observed_psnr_db"] = j["fit"]["observed_psnr_db"].dump();
    pv["fit_ssd"] = j["fit"]["ssd"].dump();
    pv["fit_mode"] = rep.fit.mode;
    pv["quality"] = toString(opt.quality);
    pv["seed"] = std::to_string(so.seed);
    pv["length_unit_note"] = rep.scale.note;
    pv["length_scale_method"] = rep.scale.method;
}

// The stages in the caller's arena (reconstruct picks it).
ReconResult runStages(const ReconOptions& opt, const std::function<void(const ReconProgress&)>& progress)
{
    const auto t0 = Clock::now();
    std::map<std::string, double> stages;
    const auto report = [&](const std::string& stage, double f, const std::string& detail = {}) {
        if (opt.cancel && opt.cancel->load()) throw Cancelled();
        if (progress) progress({stage, f, detail});
    };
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
    report("maps", plan.at("maps_and_shape")); // the face-on maps and the shape: without it the progress sat at
                                               // "preprocess 0%" through both stages (4 s on M81 at standard)
    ReconResult R;
    R.visible = pre[0];
    R.visible_input = in.bands[0];
    const ModelParams model0 = ModelParams::defaults(opt.albedo, opt.table);
    const Maps M = faceOnMaps(opt, in, pre, model0);
    R.n = M.n;
    const Scale sc = physicalScale(opt, in.bands[0], M);
    const ShapeOptions so = scaledShape(opt, sc);
    stages["maps_and_shape"] = since(ts);
    plan = ProgressPlan(double(in.bands[0].width) * in.bands[0].height, M.n, M.levels, so.depth > 0 ? so.depth : std::max(2, M.n / 6));

    ts = Clock::now();
    Fitted fit = fitCoarseToFine(opt, M, so, model0, [&](const std::string& stage, double f, const std::string& detail) {
        report(stage, plan.at("fit", f), detail);
    });
    stages["fit"] = since(ts);

    ts = Clock::now();
    report("volume", plan.at("volume"));
    ModelParams model = model0;
    model.star_color = fit.total.colours.star_colour;
    model.direct_emission = fit.total.colours.direct_emission;
    R.volume = buildVolume(fit.full, fit.colsFull, so, model);
    const ColourMap cmap = opt.colour_map ? estimateColourMap(M, fit, model0, opt.t_min) : ColourMap{};
    attachColourMap(R.volume, cmap, M.n);
    stages["volume"] = since(ts);

    ts = Clock::now();
    report("render", plan.at("render"));
    renderChecks(R, opt, M, fit, sc, model0, [&](double f, const std::string& what) { report("render", plan.at("render", f), what); });
    stages["render"] = since(ts);
    R.D = fit.total.D;
    R.S = fit.full.S;
    R.fit = fit.total;

    R.report = makeReport(opt, R, pre[0], M, sc, so, fit, cmap);
    R.report.stage_seconds = stages;
    R.report.total_seconds = since(t0);
    setProvenance(R.volume, R.report, opt, so);
    report("done", 1.0);
    return R;
}

} // namespace

std::uint64_t estimatedOutputBytes(const ReconOptions& opt, bool half_grids)
{
    const PlannedSize ps = plannedSize(opt);
    const double n = ps.n, depth = ps.depth;
    // Density and illumination as halves (or floats) and the star-colour map's three, about all active; the report's
    // EXR maps and PNG figures, a few float RGB images of n^2.
    const double grids = n * n * depth * ((half_grids ? 4.0 : 8.0) + (opt.colour_map ? (half_grids ? 6.0 : 12.0) : 0.0));
    return std::uint64_t(grids + 10.0 * n * n * 12.0);
}

ReconResult reconstruct(const ReconOptions& opt, const std::function<void(const ReconProgress&)>& progress)
{
    // A thread count of its own runs in an arena of that size, leaving the process's setting as it was.
    if (opt.threads <= 0) return runStages(opt, progress);
    tbb::task_arena arena(opt.threads);
    return arena.execute([&] { return runStages(opt, progress); });
}

} // namespace galaxy
