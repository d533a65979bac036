// Stage: the refinement in the observed view (recon_stages.h), with --refine. The face-on fit fixes every column's
// integrals; the vertical parameters (the star and dust scale heights, the thickness-per-scale factor, the bulge's
// flattening) it cannot see. Seen at its inclination, the photograph shows some of them (the near and far sides of
// the disk, the dust lane across the bulge), so those few global parameters are fitted to the observed view with
// Powell (the same fit/powell.h as the maps' fit), on a coarse copy of the problem, within bounds.
//
// Measured, it is biased thin, which is why it is off by default: the face-on maps are the photograph de-projected,
// so they already hold the real disk's thickness smeared along the minor axis, and every height the volume adds
// smears the observed view once more. On a synthetic disk of known heights (tests/recon/observed_view_tests.cpp), started
// at 0.7, 1, 1.5 and 2 times its star height, the fit ended at its lower bound each time, and the 80 degree view,
// which the photograph never saw, moved 1.6-4 dB away from the truth's, while the observed view gained 0.8-2.3 dB.
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/error.h"
#include "galaxy/core/format.h"
#include "galaxy/fit/powell.h"
#include "galaxy/image/metrics.h"
#include "galaxy/recon/observed.h"
#include "galaxy/render/raymarch.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>

namespace galaxy::recon_detail {

namespace {

// One refined parameter: a ShapeOptions field kept inside [lo, hi] by x -> lo + (hi - lo) (1 + tanh x) / 2 (in ln for
// the lengths), so that Powell searches all of R and every trial is within the bounds.
struct Knob {
    const char* name;
    double ShapeOptions::*field;
    double lo, hi;
    bool log;

    double value(double x) const
    {
        const double u = 0.5 * (1.0 + std::tanh(x));
        return log ? std::exp(std::log(lo) + u * (std::log(hi) - std::log(lo))) : lo + u * (hi - lo);
    }
    double start(double v) const
    {
        const double u = log ? (std::log(v) - std::log(lo)) / (std::log(hi) - std::log(lo)) : (v - lo) / (hi - lo);
        return std::atanh(2.0 * std::clamp(u, 0.02, 0.98) - 1.0);
    }
};

std::vector<Knob> knobs(const ShapeOptions& so, const FaceOnMaps& full)
{
    std::vector<Knob> k{{"star_height_kpc", &ShapeOptions::star_height_kpc, 0.5 * so.star_height_kpc, 2.0 * so.star_height_kpc, true},
                        {"dust_height_kpc", &ShapeOptions::dust_height_kpc, 0.5 * so.dust_height_kpc, 2.0 * so.dust_height_kpc, true}};
    if (so.cloud_aspect > 0.0)
        k.push_back({"cloud_aspect", &ShapeOptions::cloud_aspect, 0.5 * so.cloud_aspect, std::min(kMaxCloudAspect, 2.0 * so.cloud_aspect), true});
    // The bulge's face-on map is round (an azimuthal profile), so seen inclined a flatter spheroid matches the disk's
    // stretch more and more closely: left free, the view's residual drives every bulge flat (M81: to 0.3, a lens).
    // At 0.5 M81's bulge is already a lens edge-on. So the fit may make it rounder than the scaled shape's, not flatter.
    if (so.bulge && full.bulge_radius_kpc > 0.0)
        k.push_back({"bulge_flattening", &ShapeOptions::bulge_flattening, std::min(so.bulge_flattening, 0.95), 1.0, false});
    return k;
}

ShapeOptions apply(const std::vector<Knob>& k, const std::vector<double>& x, ShapeOptions so)
{
    for (size_t i = 0; i < k.size(); ++i) so.*(k[i].field) = k[i].value(x[i]);
    return so;
}

// The observed view on a grid s times coarser than the input's: the target box-averaged (a coarse pixel NaN unless
// half its input pixels are finite), the geometry and the pixel scale on that grid.
struct ObservedGrid {
    ImageRGB target;
    Geometry g;
    double kpc_per_px = 0;
};

ObservedGrid coarserGrid(const ImageRGB& target, const Geometry& g, double kpc_per_px, int s)
{
    ObservedGrid o;
    o.target = ImageRGB(target.width / s, target.height / s);
    for (int y = 0; y < o.target.height; ++y)
        for (int x = 0; x < o.target.width; ++x)
            for (int ch = 0; ch < 3; ++ch) {
                double sum = 0.0;
                int k = 0;
                for (int b = 0; b < s; ++b)
                    for (int a = 0; a < s; ++a) {
                        const float v = target.pixel(x * s + a, y * s + b)[ch];
                        if (std::isfinite(v)) sum += v, ++k;
                    }
                o.target.pixel(x, y)[ch] = 2 * k >= s * s ? float(sum / k) : std::numeric_limits<float>::quiet_NaN();
            }
    o.g = g;
    o.g.cx = (g.cx + 0.5) / s - 0.5, o.g.cy = (g.cy + 0.5) / s - 0.5;
    o.kpc_per_px = kpc_per_px * s;
    return o;
}

// The fitted maps box-averaged to n / s texels (non-finite values 0, B within S), the bulge's profile as it was.
FaceOnMaps coarserMaps(const FaceOnMaps& full, int s)
{
    FaceOnMaps m;
    m.n = full.n / s;
    const auto down = [&](const std::vector<float>& v) { return s == 1 || v.empty() ? v : resampleSquare(v, full.n, 1, m.n); };
    m.S = down(full.S), m.B = down(full.B), m.D = down(full.D), m.D_shape = down(full.D_shape);
    for (std::vector<float>* v : {&m.S, &m.B, &m.D, &m.D_shape})
        for (float& x : *v) x = std::isfinite(x) ? std::max(x, 0.0f) : 0.0f;
    for (size_t q = 0; q < m.B.size(); ++q) m.B[q] = std::min(m.B[q], m.S[q]);
    m.bulge_radius_kpc = full.bulge_radius_kpc, m.bulge_profile = full.bulge_profile, m.bulge_step_kpc = full.bulge_step_kpc;
    return m;
}

// The volume of maps with shape so, seen as the telescope saw it on grid o; the used channels' SSD against its target.
double observedSsd(const FaceOnMaps& maps, const ShapeColumns& cols, const ShapeOptions& so, const ModelParams& model, const ObservedGrid& o,
                   double t_min, bool mono, glm::dvec3* psnrDb = nullptr)
{
    const GalaxyVolume vol = buildVolume(maps, cols, so, model);
    MarchSettings ms;
    ms.t_min = t_min;
    const ImageRGB img = renderObserved(RayMarcher(vol, ms), o.g, o.kpc_per_px, o.target.width, o.target.height, activeWorldBounds(vol));
    const ImageScores sc = scores(img, o.target, mono);
    if (psnrDb) *psnrDb = sc.psnr_db;
    return mono ? sc.ssd.y : sc.ssd.x + sc.ssd.y + sc.ssd.z;
}

// The shape on the coarse copy (n / s texels): its depth scaled, and without the noise, which moves voxels along z at
// random (no global height can fit it) and would be most of an evaluation's cost.
ShapeOptions coarseShape(const ShapeOptions& shape, const ReconOptions& opt, int s)
{
    ShapeOptions sd = shape;
    sd.depth = opt.depth > 0 ? std::max(2, 2 * int(std::lround(0.5 * opt.depth / s))) : 0;
    sd.dust_noise = sd.star_noise = 0.0;
    return sd;
}

} // namespace

double observedResidual(const ReconOptions& opt, const Maps& M, const Fitted& fit, const ShapeOptions& so, const ModelParams& model,
                        const Preprocessed& vis, const Scale& sc)
{
    const int s = std::max(1, M.n / kRefineTexels);
    const FaceOnMaps coarse = coarserMaps(fit.full, s);
    const ObservedGrid co = coarserGrid(observedTarget(vis, M.visScale), vis.deprojection.geometry, sc.kpc_per_px, 2 * s);
    const ShapeOptions sd = coarseShape(so, opt, s);
    const double ssd = observedSsd(coarse, buildColumns(coarse, sd), sd, model, co, opt.t_min, M.mono);
    double energy = 0.0;
    for (size_t q = 0; q < co.target.data.size(); ++q) {
        const double v = co.target.data[q];
        if (std::isfinite(v) && (!M.mono || q % 3 == 1)) energy += v * v;
    }
    return energy > 0.0 ? std::sqrt(ssd / energy) : 0.0;
}

Refinement refineInObservedView(const ReconOptions& opt, const Maps& M, Fitted& fit, const ShapeOptions& so, const ModelParams& model,
                                const Preprocessed& vis, const Scale& sc, const std::function<void(double, const std::string&)>& step)
{
    const auto t0 = Clock::now();
    Refinement R;
    R.after = so;
    const std::vector<Knob> k = knobs(so, fit.full);
    if (!opt.refine || k.empty()) {
        R.note = opt.refine ? "nothing to refine" : "off: --refine runs it";
        return R;
    }
    R.ran = true;
    const ImageRGB target = observedTarget(vis, M.visScale);
    const Geometry& g = vis.deprojection.geometry;
    const int s = std::max(1, M.n / kRefineTexels);
    const FaceOnMaps coarse = coarserMaps(fit.full, s);
    // The coarse view's pixels twice the coarse voxels (the views' light varies over the scale heights, a few voxels).
    const ObservedGrid co = coarserGrid(target, g, sc.kpc_per_px, 2 * s);
    R.coarse_texels = coarse.n;
    const auto coarseSsd = [&](const ShapeOptions& shape) {
        const ShapeOptions sd = coarseShape(shape, opt, s);
        ++R.evaluations;
        return observedSsd(coarse, buildColumns(coarse, sd), sd, model, co, opt.t_min, M.mono);
    };
    const double ssd0 = coarseSsd(so);
    if (!(ssd0 > 0.0)) {
        R.note = "no pixel to compare";
        return R;
    }
    std::vector<double> x0;
    for (const Knob& kn : k) x0.push_back(kn.start(so.*(kn.field)));
    PowellSettings ps;
    ps.ftol = 1e-3;
    ps.max_iterations = 2;
    ps.max_evaluations = kRefineEvaluations;
    ps.steps.assign(k.size(), 1.0);
    ps.line = {.rel_tol = 0.1, .abs_tol = 0.1}; // a tenth of the bounds' middle: the heights to about 10%
    const FitResult fr = powellMinimize(
        [&](const std::vector<double>& x) {
            if (step) step(std::min(0.9, double(R.evaluations) / kRefineEvaluations), "evaluation " + std::to_string(R.evaluations));
            return coarseSsd(apply(k, x, so)) / ssd0;
        },
        x0, ps);
    R.coarse_ratio = fr.f;
    const ShapeOptions cand = apply(k, fr.x, so);
    for (const Knob& kn : k) R.parameters.push_back({kn.name, so.*(kn.field), cand.*(kn.field), kn.lo, kn.hi});

    // The guard, on the full maps (still without the texture, which stage_noise.cpp adds after), seen at half the
    // input's resolution: the refined shape is kept only where it brings the observed view closer.
    if (step) step(0.9, "the check on the full maps");
    ShapeOptions sf = cand;
    sf.depth = opt.depth;
    const ShapeColumns cols = buildColumns(fit.full, sf);
    const ObservedGrid half = coarserGrid(target, g, sc.kpc_per_px, 2);
    R.ssd_before = observedSsd(fit.full, fit.colsFull, so, model, half, opt.t_min, M.mono, &R.psnr_before);
    R.ssd_after = observedSsd(fit.full, cols, sf, model, half, opt.t_min, M.mono, &R.psnr_after);
    R.kept = R.ssd_after < R.ssd_before;
    if (R.kept) {
        R.after = cand;
        fit.colsFull = cols;
    }
    char pct[32];
    std::snprintf(pct, sizeof pct, "%.1f%%", 100.0 * (1.0 - R.ssd_after / R.ssd_before));
    R.note = R.kept ? std::string("kept: the observed view's SSD fell by ") + pct
                    : "not kept: the refined shape did not bring the full observed view closer";
    R.seconds = since(t0);
    return R;
}

ReconReport::Valley chooseAlongValley(const ReconOptions& opt, const Maps& M, Fitted& fit, const ShapeOptions& so, const ModelParams& model0,
                                      const Preprocessed& vis, const Scale& sc, const std::function<void(double, const std::string&)>& step)
{
    const auto t0 = Clock::now();
    ReconReport::Valley V;
    if (!opt.valley || opt.dense || M.mono) {
        V.note = !opt.valley ? "off: --valley runs it" : "not for a single band or the dense fit";
        return V;
    }
    V.ran = true;
    const ObservedGrid half = coarserGrid(observedTarget(vis, M.visScale), vis.deprojection.geometry, sc.kpc_per_px, 2);
    const auto observed = [&](const std::vector<float>& D, const ColourParams& c) {
        FaceOnMaps maps = fit.full;
        maps.D = D;
        ModelParams m = model0;
        m.star_color = c.star_colour;
        m.direct_emission = c.direct_emission;
        return observedSsd(maps, fit.colsFull, so, m, half, opt.t_min, M.mono);
    };
    const MapFitOutcome free = fit.total;
    V.free_direct_emission = V.chosen_direct_emission = free.colours.direct_emission;
    V.free_objective = free.objective;
    V.free_observed_ssd = observed(free.D, free.colours);
    MapFitSettings fs = fit.fs;
    fs.hold_direct_emission = true;
    const FitTarget target{M.n, M.obs, glm::vec3(1.0f)};
    double best = V.free_observed_ssd;
    MapFitOutcome chosen;
    // Out from the free fit in each direction, by factors of 2, while the steps stay admissible: along the valley the
    // face-on objective rises away from its floor, and on every photograph measured once a step was worse face-on the
    // next one out was too (README, Reconstruction, 5c).
    bool up = true, down = true;
    for (double f : kValleyFactors) {
        if (!(f > 1.0 ? up : down)) continue;
        if (step) step(double(V.candidates.size()) / std::size(kValleyFactors), "epsilon x " + formatNumber(f, 3));
        ColourParams c = free.colours;
        c.direct_emission = f * free.colours.direct_emission;
        c.star_colour = glm::clamp(c.star_colour / float(f), 0.0f, 1.0f); // the same product s epsilon, within s's bounds
        MapFitOutcome o = fitLevel(target, fit.colsFull, free.D, c, model0, fs, M.levels, 0.0);
        o.colours.star_colour = glm::max(o.colours.star_colour, glm::vec3(0.0f));
        const ReconReport::Valley::Candidate vc{c.direct_emission, o.objective, observed(o.D, o.colours), o.objective <= free.objective};
        V.candidates.push_back(vc);
        (f > 1.0 ? up : down) = vc.admissible;
        if (vc.admissible && vc.observed_ssd < best) best = vc.observed_ssd, chosen = std::move(o), V.chosen_direct_emission = vc.direct_emission;
    }
    V.moved = best < V.free_observed_ssd;
    if (V.moved) {
        chosen.objective_start = fit.total.objective_start;
        chosen.column_marches += fit.total.column_marches;
        chosen.objective_evaluations += fit.total.objective_evaluations;
        chosen.iterations += fit.total.iterations;
        chosen.convergence.insert(chosen.convergence.begin(), fit.total.convergence.begin(), fit.total.convergence.end());
        fit.total = std::move(chosen);
        fit.full.D = fit.total.D;
    }
    char pct[32];
    std::snprintf(pct, sizeof pct, "%.1f%%", 100.0 * (1.0 - best / V.free_observed_ssd));
    V.note = V.moved ? "epsilon " + formatNumber(V.free_direct_emission, 3) + " -> " + formatNumber(V.chosen_direct_emission, 3) +
                           ": the observed view's SSD fell by " + pct + " at a face-on objective no higher"
                     : "kept the free fit: no fit along the valley fits the face-on view as well and the observed view better";
    V.seconds = since(t0);
    return V;
}

} // namespace galaxy::recon_detail
