// fit.json, all of it: ReconReport <-> JSON (see fit_json.h), the report built from the stages' results, and the
// volume's provenance taken from it. Each struct's keys are listed once, in its visit(), which both the writer and
// the reader walk.
#include "galaxy/recon/fit_json.h"

#include "galaxy/image/metrics.h"
#include "galaxy/recon/recon_stages.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <ctime>
#include <type_traits>

namespace galaxy {
namespace {

using json = nlohmann::json;

// Writes each field into a JSON object (NaN becomes null when dumped).
struct Writer {
    json& j;
    template <class T> void value(const char* k, const T& v) { j[k] = v; }
    void pair(const char* k, double a, double b) { j[k] = {a, b}; }
    template <class S> void object(const char* k, const S& s);
    template <class S> void list(const char* k, const std::vector<S>& v);
};

// Reads each field that the object has; null reads as NaN.
struct Reader {
    const json& j;
    static void get(const json& v, double& out) { out = v.is_null() ? ReconReport::none : v.get<double>(); }
    template <class T> static void get(const json& v, T& out) { out = v.get<T>(); }
    template <size_t N> static void get(const json& v, std::array<double, N>& out)
    {
        for (size_t c = 0; c < N && c < v.size(); ++c) get(v[c], out[c]);
    }
    template <class T> void value(const char* k, T& v)
    {
        if (j.contains(k)) get(j[k], v);
    }
    void pair(const char* k, double& a, double& b)
    {
        if (j.contains(k) && j[k].size() == 2) get(j[k][0], a), get(j[k][1], b);
    }
    template <class S> void object(const char* k, S& s);
    template <class S> void list(const char* k, std::vector<S>& v);
};

// Each section of the file is one template, walked by the writer (S const) and by the reader.
template <class S, class T> using If = std::enable_if_t<std::is_same_v<std::remove_const_t<S>, T>, int>;

template <class Io, class E, If<E, IsophoteEllipse> = 0> void visit(Io& io, E& e)
{
    io.value("sma_px", e.sma_px);
    io.value("level", e.level);
    io.pair("center_px", e.cx, e.cy);
    io.value("position_angle_deg", e.pa_deg);
    io.value("axis_ratio", e.axis_ratio);
    io.value("points", e.points);
}

template <class Io, class C, If<C, GeometryCue> = 0> void visit(Io& io, C& c)
{
    io.value("name", c.name);
    io.value("ok", c.ok);
    io.value("position_angle_deg", c.pa_deg);
    io.value("axis_ratio", c.axis_ratio);
    io.pair("ellipticity_vector", c.vector.x, c.vector.y);
    io.value("sigma", c.sigma);
    io.pair("raw_ellipticity_vector", c.raw_vector.x, c.raw_vector.y);
    io.value("arms_sigma", c.arms_sigma);
    io.pair("radii_px", c.r0_px, c.r1_px);
    io.value("detail", c.detail);
}

template <class Io, class B, If<B, BarEstimate> = 0> void visit(Io& io, B& b)
{
    io.value("found", b.found);
    io.value("sma_px", b.radius_px);
    io.value("ellipticity", b.ellipticity);
    io.value("position_angle_deg", b.pa_deg);
    io.value("end_px", b.end_px);
}

template <class Io, class P, If<P, ConvergencePoint> = 0> void visit(Io& io, P& c)
{
    io.value("level", c.level);
    io.value("n", c.n);
    io.value("sweep", c.sweep);
    io.value("objective", c.objective);
    io.value("column_marches", c.evaluations);
    io.value("seconds", c.seconds);
}

template <class Io, class S, If<S, ReconReport::Inputs> = 0> void visit(Io& io, S& s)
{
    io.value("visible", s.visible);
    io.value("stars", s.stars);
    io.value("dust", s.dust);
    io.value("dust_weights", s.dust_weights);
}

template <class Io, class S, If<S, ReconReport::Bands::Smoothing> = 0> void visit(Io& io, S& s)
{
    io.value("snr", s.snr);
    io.value("colour_snr", s.colour_snr);
    io.value("noise_sigma", s.noise_sigma);
    io.value("noise_from", s.noise_from);
    io.value("smoothed_pixels", s.smoothed_pixels);
    io.value("median_sigma_px", s.median_sigma_px);
}

template <class Io, class S, If<S, ReconReport::Bands> = 0> void visit(Io& io, S& s)
{
    io.value("star_light", s.star_light);
    io.value("initial_dust", s.initial_dust);
    io.value("single_band_visible", s.single_band_visible);
    io.value("knot_texels", s.knot_texels);
    io.object("smoothing", s.smoothing);
}

template <class Io, class S, If<S, ReconReport::Deprojection::Uncertainty> = 0> void visit(Io& io, S& s)
{
    io.value("center_px", s.centre_px);
    io.value("position_angle_deg", s.position_angle_deg);
    io.value("axis_ratio", s.axis_ratio);
    io.value("inclination_deg", s.inclination_deg);
    io.value("meaning", s.meaning);
}
template <class Io, class S, If<S, ReconReport::Deprojection::Moments> = 0> void visit(Io& io, S& s)
{
    io.value("center_px", s.centre_px);
    io.value("position_angle_deg", s.position_angle_deg);
    io.value("axis_ratio", s.axis_ratio);
    io.value("ellipticity_sigma", s.ellipticity_sigma);
}

template <class Io, class S, If<S, ReconReport::Deprojection> = 0> void visit(Io& io, S& s)
{
    io.value("center_px", s.centre_px);
    io.value("center_convention", s.centre_convention);
    io.value("nucleus_shift_px", s.nucleus_shift_px);
    io.value("position_angle_deg", s.position_angle_deg);
    io.value("position_angle_convention", s.position_angle_convention);
    io.value("position_angle_east_of_north_deg", s.position_angle_east_of_north_deg);
    io.value("axis_ratio", s.axis_ratio);
    io.value("inclination_deg", s.inclination_deg);
    io.value("geometry_method", s.geometry_method);
    io.object("uncertainty", s.uncertainty);
    io.object("moments", s.moments);
    io.list("ellipses", s.ellipses);
    io.value("geometry_cue", s.geometry_cue);
    io.list("cues", s.cues);
    io.object("bar", s.bar);
    io.value("disk_inner_px", s.disk_inner_px);
    io.value("notes", s.notes);
    io.value("q0", s.q0);
    io.value("face_on_px", s.face_on_px);
    io.value("crop_radius_px", s.crop_radius_px);
    io.value("outer_isophote_px", s.outer_isophote_px);
    io.value("companions_masked", s.companions_masked);
    io.value("stars_removed", s.stars_removed);
    io.value("crowded_field", s.crowded_field);
    io.value("stars_kept_in_groups", s.stars_kept_in_groups);
    io.value("sources_kept_for_colour", s.sources_kept_for_colour);
    io.value("stellar_locus_slope", s.stellar_locus_slope);
    io.value("sky_level", s.sky_level);
    io.value("sky_gradient_per_px", s.sky_gradient_per_px);
    io.value("edge_background", s.edge_background);
}

template <class Io, class S, If<S, ReconReport::Scale> = 0> void visit(Io& io, S& s)
{
    io.value("method", s.method);
    io.value("kpc_per_px", s.kpc_per_px);
    io.value("map_radius_kpc", s.map_radius_kpc);
    io.value("disk_scale_length_px", s.disk_scale_length_px);
    io.value("disk_scale_length_kpc", s.disk_scale_length_kpc);
    io.value("disk_scale_length_measured", s.disk_scale_length_measured);
    io.value("pixel_scale_arcsec", s.pixel_scale_arcsec);
    io.value("pixel_scale_source", s.pixel_scale_source);
    io.value("distance_mpc", s.distance_mpc);
    io.value("note", s.note);
}

template <class Io, class S, If<S, ReconReport::Fit> = 0> void visit(Io& io, S& s)
{
    io.value("mode", s.mode);
    io.value("quality", s.quality);
    io.value("map_res", s.map_res);
    io.value("levels", s.levels);
    io.value("depth_voxels", s.depth_voxels);
    io.value("ssd", s.ssd);
    io.value("psnr_db", s.psnr_db);
    io.value("observed_psnr_db", s.observed_psnr_db);
    io.value("observed_ssd", s.observed_ssd);
    io.value("observed_note", s.observed_note);
    io.value("ssd_units", s.ssd_units);
    io.value("objective_start", s.objective_start);
    io.value("objective", s.objective);
    io.value("iterations", s.iterations);
    io.value("objective_evaluations", s.objective_evaluations);
    io.value("column_marches", s.column_marches);
    io.value("status", s.status);
    io.value("ftol", s.ftol);
    io.value("max_sweeps_per_level", s.max_sweeps_per_level);
    io.list("convergence", s.convergence);
}

template <class Io, class S, If<S, ReconReport::Parameters> = 0> void visit(Io& io, S& s)
{
    io.value("star_color", s.star_colour);
    io.value("direct_emission", s.direct_emission);
    io.value("albedo", s.albedo);
    io.value("voxel_kpc", s.voxel_kpc);
    io.value("dust_height_kpc", s.dust_height_kpc);
    io.value("star_height_kpc", s.star_height_kpc);
    io.value("thickness_ratio", s.thickness_ratio);
    io.value("profile_cutoff_heights", s.profile_cutoff_heights);
    io.value("bulge_radius_kpc", s.bulge_radius_kpc);
    io.value("bulge_flattening", s.bulge_flattening);
    io.value("cloud_aspect", s.cloud_aspect);
    io.value("bulge_light_fraction", s.bulge_light_fraction);
    io.value("dust_noise", s.dust_noise);
    io.value("star_noise", s.star_noise);
    io.value("noise_scale_kpc", s.noise_scale_kpc);
    io.value("noise_observed_residual", s.noise_observed_residual);
    io.value("seed", s.seed);
    io.value("t_min", s.t_min);
    io.value("visible_scale", s.visible_scale);
    io.value("brightness_cos_i", s.brightness_cos_i);
    io.value("dust_max", s.dust_max);
}

template <class Io, class S, If<S, ReconReport::StarColourMap> = 0> void visit(Io& io, S& s)
{
    io.value("written", s.written);
    io.value("max_deviation", s.max_deviation);
    io.value("face_on_psnr_db_g_single_colour", s.face_on_psnr_db_g_single_colour);
    io.value("meaning", s.meaning);
}

template <class Io, class S, If<S, ReconReport::ShapeCheck> = 0> void visit(Io& io, S& s)
{
    io.value("light_weighted_z_rms_over_r_rms", s.light_weighted_z_rms_over_r_rms);
    io.value("exponential_disk_expectation", s.exponential_disk_expectation);
}

template <class Io, class S, If<S, ReconReport::Refinement::Parameter> = 0> void visit(Io& io, S& s)
{
    io.value("name", s.name);
    io.value("before", s.before);
    io.value("after", s.after);
    io.pair("bounds", s.lo, s.hi);
}

template <class Io, class S, If<S, ReconReport::Refinement> = 0> void visit(Io& io, S& s)
{
    io.value("ran", s.ran);
    io.value("kept", s.kept);
    io.value("note", s.note);
    io.list("parameters", s.parameters);
    io.value("observed_psnr_db_before", s.observed_psnr_db_before);
    io.value("observed_psnr_db_after", s.observed_psnr_db_after);
    io.value("coarse_objective_ratio", s.coarse_objective_ratio);
    io.value("coarse_texels", s.coarse_texels);
    io.value("evaluations", s.evaluations);
    io.value("seconds", s.seconds);
    io.value("meaning", s.meaning);
}

template <class Io, class S, If<S, ReconReport::Valley::Candidate> = 0> void visit(Io& io, S& s)
{
    io.value("direct_emission", s.direct_emission);
    io.value("objective", s.objective);
    io.value("observed_ssd", s.observed_ssd);
    io.value("admissible", s.admissible);
}

template <class Io, class S, If<S, ReconReport::Valley> = 0> void visit(Io& io, S& s)
{
    io.value("ran", s.ran);
    io.value("moved", s.moved);
    io.value("note", s.note);
    io.value("free_direct_emission", s.free_direct_emission);
    io.value("chosen_direct_emission", s.chosen_direct_emission);
    io.value("free_objective", s.free_objective);
    io.value("free_observed_ssd", s.free_observed_ssd);
    io.list("candidates", s.candidates);
    io.value("seconds", s.seconds);
    io.value("meaning", s.meaning);
}

template <class Io, class S, If<S, ReconReport::ActiveVoxels> = 0> void visit(Io& io, S& s)
{
    io.value("density", s.density);
    io.value("illumination", s.illumination);
    io.value("dense_equivalent", s.dense_equivalent);
}

template <class S> void Writer::object(const char* k, const S& s)
{
    Writer w{j[k] = json::object()};
    visit(w, s);
}

template <class S> void Writer::list(const char* k, const std::vector<S>& v)
{
    json a = json::array();
    for (const S& e : v) {
        json o = json::object();
        Writer w{o};
        visit(w, e);
        a.push_back(std::move(o));
    }
    j[k] = std::move(a);
}

template <class S> void Reader::object(const char* k, S& s)
{
    if (!j.contains(k) || !j[k].is_object()) return;
    Reader r{j[k]};
    visit(r, s);
}

template <class S> void Reader::list(const char* k, std::vector<S>& v)
{
    if (!j.contains(k) || !j[k].is_array()) return;
    v.assign(j[k].size(), S{});
    for (size_t q = 0; q < v.size(); ++q) {
        Reader r{j[k][q]};
        visit(r, v[q]);
    }
}

template <class Io, class R> void visitReport(Io& io, R& r)
{
    io.value("galaxyvdb", r.generator);
    io.value("date", r.date);
    io.object("inputs", r.inputs);
    io.object("bands", r.bands);
    io.object("deprojection", r.deprojection);
    io.object("scale", r.scale);
    io.object("fit", r.fit);
    io.object("parameters", r.parameters);
    io.object("star_color_map", r.star_colour_map);
    io.object("shape_check", r.shape_check);
    io.object("refinement", r.refinement);
    io.object("valley", r.valley);
    io.object("active_voxels", r.active_voxels);
    io.value("threads", r.threads);
}

} // namespace

ReconReport::Deprojection deprojectionReport(const PreprocessOptions& opt, const Preprocessed& vis, int face_on_px)
{
    const Geometry& g = vis.deprojection.geometry;
    const GalaxySegment& seg = vis.segment;
    const double q0 = opt.deproject.q0;
    const auto inclOf = [&](double q) { return inclinationFromAxisRatio(std::clamp(q, 0.0, 1.0), q0); };
    const bool ellipseMethod = opt.segment_galaxy && opt.ellipse_geometry && seg.ellipse_geometry;
    ReconReport::Deprojection d;
    d.centre_px = {g.cx, g.cy};
    d.nucleus_shift_px = ellipseMethod && !opt.deproject.centre ? seg.nucleus_shift_px : 0.0;
    d.position_angle_deg = g.pa_deg;
    d.position_angle_east_of_north_deg = positionAngleEastOfNorth(vis.cleaned.sky_cd, g.pa_deg);
    d.axis_ratio = g.axis_ratio;
    d.inclination_deg = g.inclination_deg;
    d.geometry_method = ellipseMethod ? "isophote ellipses" : (opt.moments.isophote ? "isophote moments" : "intensity moments");
    d.uncertainty.centre_px = {seg.cx_sigma, seg.cy_sigma};
    d.uncertainty.position_angle_deg = seg.pa_sigma_deg;
    d.uncertainty.axis_ratio = seg.axis_ratio_sigma;
    if (!ellipseMethod) { // the moments' orientation: their error measured on the real photographs
        const OrientationSigma s = orientationSigma(ellipticityVector(g.pa_deg, g.axis_ratio), kMomentsEllipticitySigma);
        d.uncertainty.position_angle_deg = s.pa_deg;
        d.uncertainty.axis_ratio = s.axis_ratio;
        d.uncertainty.centre_px = {0.0, 0.0};
    }
    if (opt.deproject.pa_deg) d.uncertainty.position_angle_deg = 0.0; // given
    if (opt.deproject.inclination_deg) d.uncertainty.axis_ratio = 0.0;
    if (opt.deproject.centre) d.uncertainty.centre_px = {0.0, 0.0};
    d.uncertainty.inclination_deg = 0.5 * std::abs(inclOf(g.axis_ratio - d.uncertainty.axis_ratio) - inclOf(g.axis_ratio + d.uncertainty.axis_ratio));
    d.uncertainty.meaning = "from the geometry cues: the scatter of the outer-disk ellipses and the spread between the cues; from the moments, "
                            "their error on the real photographs (moments.ellipticity_sigma); 0 where given or not measured";
    d.moments.centre_px = {vis.raw_moments.cx, vis.raw_moments.cy};
    d.moments.position_angle_deg = vis.raw_moments.pa_deg;
    d.moments.axis_ratio = vis.raw_moments.axis_ratio;
    d.ellipses = seg.ellipses;
    if (ellipseMethod) {
        d.cues = seg.cues;
        d.geometry_cue = seg.geometry_cue;
        d.bar = seg.bar;
        d.disk_inner_px = seg.disk_inner_px;
    }
    d.notes = seg.notes;
    d.q0 = q0;
    d.face_on_px = face_on_px;
    d.crop_radius_px = vis.deprojection.radius_px;
    d.outer_isophote_px = seg.outer_radius_px;
    d.companions_masked = seg.companions;
    d.stars_removed = vis.stars.stars.size();
    d.crowded_field = vis.stars.crowded;
    d.stars_kept_in_groups = vis.stars.grouped_kept;
    d.sources_kept_for_colour = vis.stars.knots_kept;
    d.stellar_locus_slope = vis.stars.locus_slope;
    d.sky_level = vis.sky.level;
    for (const auto& k : vis.sky_plane.coeff) d.sky_gradient_per_px.insert(d.sky_gradient_per_px.end(), {k[1], k[2]});
    d.edge_background = vis.deprojection.edge_background;
    return d;
}

json toJson(const ReconReport::Deprojection& d)
{
    json j = json::object();
    Writer w{j};
    visit(w, d);
    return j;
}

json toJson(const ReconReport& r)
{
    json j = json::object();
    Writer w{j};
    visitReport(w, r);
    json& ws = j["wall_seconds"] = json(r.stage_seconds);
    ws["total"] = r.total_seconds;
    if (r.vdb_file_bytes >= 0) j["vdb_file_bytes"] = r.vdb_file_bytes;
    return j;
}

ReconReport reconReportFromJson(const json& j)
{
    ReconReport r;
    if (!j.is_object()) return r;
    Reader rd{j};
    visitReport(rd, r);
    if (j.contains("wall_seconds") && j["wall_seconds"].is_object())
        for (const auto& [k, v] : j["wall_seconds"].items()) {
            if (k == "total") Reader::get(v, r.total_seconds);
            else Reader::get(v, r.stage_seconds[k]);
        }
    if (j.contains("vdb_file_bytes")) Reader::get(j["vdb_file_bytes"], r.vdb_file_bytes);
    return r;
}

// ---- the report from the stages' results (recon_stages.h) ----

namespace recon_detail {
namespace {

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
    const ImageScores faceOn = scores(R.render_final, R.deprojected, M.mono);
    const ImageScores observed = scores(R.observed, R.observed_target, M.mono);
    const MapFitOutcome& total = fit.total;
    ReconReport::Fit f;
    f.mode = opt.dense ? "dense" : "separable";
    f.quality = toString(opt.quality);
    f.map_res = M.n;
    f.levels = M.levels;
    f.depth_voxels = fit.colsFull.nz;
    f.ssd = channels(faceOn.ssd, M.mono);
    f.psnr_db = channels(faceOn.psnr_db, M.mono);
    f.observed_psnr_db = channels(observed.psnr_db, M.mono);
    f.observed_ssd = channels(observed.ssd, M.mono);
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

} // namespace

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
    rep.bands.knot_texels = size_t(std::count(M.knots.data.begin(), M.knots.data.end(), uint8_t(1)));
    rep.bands.smoothing = {opt.preprocess.denoise.snr, std::max(opt.preprocess.denoise.snr, opt.preprocess.denoise.colour_snr),
                           vis.denoise.sigma, vis.denoise.sigma_from, vis.denoise.smoothed, vis.denoise.median_scale_px};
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

ReconReport::Refinement refinementReport(const Refinement& ref, bool mono)
{
    ReconReport::Refinement r;
    r.ran = ref.ran, r.kept = ref.kept, r.note = ref.note;
    r.parameters = ref.parameters;
    if (ref.ran) {
        r.observed_psnr_db_before = channels(ref.psnr_before, mono);
        r.observed_psnr_db_after = channels(ref.psnr_after, mono);
        r.coarse_objective_ratio = ref.coarse_ratio;
    }
    r.coarse_texels = ref.coarse_texels, r.evaluations = ref.evaluations, r.seconds = ref.seconds;
    return r;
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

} // namespace recon_detail

} // namespace galaxy
