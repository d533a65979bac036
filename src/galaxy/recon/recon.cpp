// The reconstruction pipeline: see recon.h.
#include "galaxy/recon/recon.h"
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/error.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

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

// The run's progress as the fraction of its expected time, stage by stage, so that an ETA of elapsed x (1 - f) / f
// holds from the first stages on (a linear split of the stages made the early ETA 4x too long: 8%, ETA 89 s, done
// in 22 s). Costs in seconds on the machine they were measured on (M81, 512^2, at draft, standard and final, 2
// cores; only their ratios matter): reading, pre-processing, the face-on maps and the observed view grow with the
// input's pixels P (1.0, 3.0 and 4.3 s per 512^2); the fit with the levels' texels (2.7e-5 s per texel and sweep,
// about 3 sweeps a level); the refinement (--refine) with its coarse volumes' voxels (2e-7 s per voxel and evaluation) and P
// (0.9 s, its full-resolution check); the volume with n^2 x depth (1e-7 s); the oblique checks, the perspective preview and
// the close-up with their pixels (1.6e-5 s).
class ProgressPlan {
public:
    ProgressPlan(double inputPixels, int n, int levels, int depth, bool refined)
    {
        const double P = inputPixels / (512.0 * 512.0);
        double fit = 0.0;
        for (int L = 0; L < levels; ++L) fit += std::pow(double(levelSize(n, levels, L)), 2.0);
        const double nr = std::min(n, kRefineTexels);
        const double refine = !refined ? 0.0 : 2e-7 * kRefineEvaluations * nr * nr * depth * nr / n + 0.9 * P; // the coarse volumes, the full check
        const double w = kCheckViewPx;
        mCost = {{"read", 0.03 * P},      {"preprocess", 1.0 * P},  {"maps_and_shape", 3.0 * P},
                 {"fit", 2.7e-5 * 3.0 * fit}, {"refine", refine}, {"volume", 1e-7 * n * n * depth}, {"render", 4.3 * P + 1.6e-5 * (2.0 * w * w + double(kPreviewW) * (kPreviewH + kCloseUpH))}};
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

// The depth planned for an n-texel map before the fit: --depth, else about n / 6 (the stages' own automatic depth,
// shapeDepth, needs the bulge the fit measures).
int plannedDepth(const ReconOptions& opt, int n) { return opt.depth > 0 ? opt.depth : std::max(2, n / 6); }

// The map resolution and depth a run will have, before its maps are made (the face-on image can cap them).
struct PlannedSize {
    int n, depth;
};
PlannedSize plannedSize(const ReconOptions& opt)
{
    const int n = requestedMapRes(opt);
    return {n, plannedDepth(opt, n)};
}

ProgressPlan initialPlan(const ReconOptions& opt, double inputPixels)
{
    const auto [n, depth] = plannedSize(opt);
    return ProgressPlan(inputPixels, n, fitLevels(n, opt.dense), depth, opt.refine);
}

// The stages in the caller's arena (reconstruct picks it), in one place so that their sequence reads in order.
// long: the stages in their order, each a call with its progress and its wall time.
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
    Inputs in = readInputs(opt);
    stages["read"] = since(ts);
    ProgressPlan plan = initialPlan(opt, double(in.bands[0].width) * in.bands[0].height);

    ts = Clock::now();
    report("preprocess", plan.at("preprocess"));
    std::vector<Preprocessed> pre = preprocessBands(in.bands, 0, opt.preprocess);
    stages["preprocess"] = since(ts);

    ts = Clock::now();
    report("maps", plan.at("maps_and_shape")); // the face-on maps and the shape: without it the progress sat at
                                               // "preprocess 0%" through both stages (4 s on M81 at standard)
    ReconResult R;
    const ModelParams model0 = ModelParams::defaults(opt.albedo, opt.table);
    const Maps M = faceOnMaps(opt, in, pre, model0);
    R.n = M.n;
    const Scale sc = physicalScale(opt, in.bands[0], M);
    const ShapeOptions so = scaledShape(opt, sc);
    stages["maps_and_shape"] = since(ts);
    plan = ProgressPlan(double(in.bands[0].width) * in.bands[0].height, M.n, M.levels, plannedDepth(opt, M.n), opt.refine);
    // The result keeps the visible band and its pre-processing (the report's figures, the observed view); the other
    // bands are done with here.
    R.visible = std::move(pre[0]);
    R.visible_input = std::move(in.bands[0]);

    ts = Clock::now();
    ShapeOptions soFit = so; // the fit without the texture (stage_noise.cpp sets it from the fit's result)
    soFit.dust_noise = soFit.star_noise = 0.0;
    Fitted fit = fitCoarseToFine(opt, M, soFit, model0, [&](const std::string& stage, double f, const std::string& detail) {
        report(stage, plan.at("fit", f), detail);
    });
    stages["fit"] = since(ts);

    ts = Clock::now();
    const ReconReport::Valley valley = chooseAlongValley(opt, M, fit, soFit, model0, R.visible, sc, [&](double, const std::string& what) {
        report("fit", plan.at("fit", 0.99), "along the valley: " + what);
    });
    if (valley.ran) stages["valley"] = since(ts);

    ModelParams model = model0;
    model.star_color = fit.total.colours.star_colour;
    model.direct_emission = fit.total.colours.direct_emission;
    ts = Clock::now();
    report("refine", plan.at("refine"));
    const Refinement ref = refineInObservedView(opt, M, fit, soFit, model, R.visible, sc, [&](double f, const std::string& what) {
        report("refine", plan.at("refine", f), what);
    });
    stages["refine"] = since(ts);

    ts = Clock::now();
    report("volume", plan.at("volume"));
    ShapeOptions shape = ref.after;
    const Texture texture = textureNoise(opt, M, fit, shape, model, R.visible, sc);
    R.volume = buildVolume(fit.full, fit.colsFull, shape, model);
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

    R.report = makeReport(opt, R, R.visible, M, sc, shape, fit, cmap);
    R.report.refinement = refinementReport(ref, M.mono);
    R.report.valley = valley;
    R.report.parameters.noise_observed_residual = texture.residual;
    R.report.stage_seconds = stages;
    R.report.total_seconds = since(t0);
    setProvenance(R.volume, R.report, opt, shape);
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
