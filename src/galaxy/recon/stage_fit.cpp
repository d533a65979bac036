// Stage: the fit of the maps, coarse to fine (recon_stages.h; the fit of one level is fit_maps.h's).
#include "galaxy/recon/recon_stages.h"

#include "galaxy/core/error.h"

#include <glm/common.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>

namespace galaxy::recon_detail {

namespace {

using ProgressFn = std::function<void(const std::string&, double, const std::string&)>;

// Bilinear upsampling of an m x m map to n x n (texel centres aligned on the same square).
std::vector<float> upsample(const std::vector<float>& src, int m, int n)
{
    std::vector<float> dst(size_t(n) * n);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const double u = std::clamp((i + 0.5) * m / n - 0.5, 0.0, m - 1.0);
            const double v = std::clamp((j + 0.5) * m / n - 0.5, 0.0, m - 1.0);
            const int i0 = std::min(int(u), m - 2 < 0 ? 0 : m - 2), j0 = std::min(int(v), m - 2 < 0 ? 0 : m - 2);
            const int i1 = std::min(i0 + 1, m - 1), j1 = std::min(j0 + 1, m - 1);
            const double fu = u - i0, fv = v - j0;
            const auto at = [&](int a, int b) { return double(src[size_t(b) * m + a]); };
            dst[size_t(j) * n + i] = float((1 - fv) * ((1 - fu) * at(i0, j0) + fu * at(i1, j0)) +
                                           fv * ((1 - fu) * at(i0, j1) + fu * at(i1, j1)));
        }
    return dst;
}

// Gauge: the star colour and S's scale are one degree of freedom; scales S, B and the columns' L_ill (linear in
// them) so that a grey s = 0.9 with epsilon = 0.4 fits the image brightness best (least squares) for the initial dust.
void applyBrightnessGauge(const ReconOptions& opt, const Maps& M, const FitTarget& target, const ModelParams& model0, Fitted& R)
{
    const std::vector<float> img = renderColumns(R.colsFull, M.D0, {glm::vec3(1.0f), 0.4}, model0, float(opt.t_min));
    double num = 0, den = 0;
    for (size_t q = 0; q < img.size(); ++q) {
        if (!std::isfinite(M.obs[q]) || target.channel_weight[int(q % 3)] == 0) continue;
        num += double(M.obs[q]) * img[q];
        den += double(img[q]) * img[q];
    }
    const double k = den > 0 ? num / den / 0.9 : 1.0;
    if (!(k > 0) || !std::isfinite(k)) throw InputError(opt.visible + ": the model cannot match this image (no light in the disk)");
    for (std::vector<float>* v : {&R.full.S, &R.full.B, &R.colsFull.L})
        for (float& x : *v) x = float(x * k);
}

MapFitSettings levelFitSettings(const ReconOptions& opt)
{
    const Preset ps = preset(opt.quality);
    MapFitSettings fs;
    fs.dense = opt.dense;
    fs.ftol = ps.ftol;
    fs.max_sweeps = opt.dense ? std::max(ps.sweeps, 3) : ps.sweeps;
    fs.d_tol = ps.d_tol;
    fs.t_min = opt.t_min;
    fs.threads = opt.threads;
    fs.cancel = opt.cancel;
    fs.d_max = opt.d_max;
    return fs;
}

// The maps of a level of nl^2 texels: S and B box-averaged from the full resolution (non-finite values 0; B within S), and the dust D to start from (the previous level's, upsampled).
FaceOnMaps levelMaps(const FaceOnMaps& full, const std::vector<float>& D0, const std::vector<float>& Dprev, int n, int levels, int L)
{
    const int nl = levelSize(n, levels, L);
    FaceOnMaps maps;
    maps.n = nl;
    const auto down = [&](const std::vector<float>& v) { return nl == n ? v : resampleSquare(v, n, 1, nl); };
    maps.S = down(full.S);
    maps.B = down(full.B);
    maps.bulge_radius_kpc = full.bulge_radius_kpc;
    maps.bulge_profile = full.bulge_profile;
    maps.bulge_step_kpc = full.bulge_step_kpc;
    for (float& v : maps.S) v = std::isfinite(v) ? v : 0.0f;
    for (size_t q = 0; q < maps.B.size(); ++q) maps.B[q] = std::isfinite(maps.B[q]) ? std::min(maps.B[q], maps.S[q]) : 0.0f;
    maps.D = L == 0 ? down(D0) : upsample(Dprev, levelSize(n, levels, L - 1), nl);
    for (float& v : maps.D) v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
    return maps;
}

void addLevelOutcome(const MapFitOutcome& o, bool first, MapFitOutcome& total)
{
    if (first) total.objective_start = o.objective_start;
    total.objective = o.objective;
    total.column_marches += o.column_marches;
    total.objective_evaluations += o.objective_evaluations;
    total.iterations += o.iterations;
    total.status = o.status;
    total.convergence.insert(total.convergence.end(), o.convergence.begin(), o.convergence.end());
}

} // namespace

double levelProgress(int n, int levels, int L, int sweep, int maxSweeps)
{
    double done = 0.0, all = 0.0;
    for (int l = 0; l < levels; ++l) (l < L ? done : all) += std::pow(double(levelSize(n, levels, l)), 2.0);
    all += done;
    const double nl = double(levelSize(n, levels, L));
    // A level runs until its sweeps stop gaining, which no count predicts (M81's last level: 2 to 11): the share done
    // grows as 1 - exp(-sweep / 3), so the progress moves with every sweep and never runs ahead of a long level.
    const double expectedSweeps = std::min(3, std::max(1, maxSweeps));
    return (done + nl * nl * (1.0 - std::exp(-sweep / expectedSweeps))) / all;
}

namespace {

// One pass of the levels, coarse to fine, from the colours `start`, on a copy of R (its maps, columns and settings,
// which the last level changes: the dust it starts from shapes the vertical profiles). `label` names the pass in the
// progress, which runs from p0 to p1.
Fitted coarseToFinePass(const ReconOptions& opt, const Maps& M, const ShapeOptions& so, const ModelParams& model0, const FitTarget& targetFull,
                        Fitted R, const ColourParams& start, const ProgressFn& report, double p0, double p1, const std::string& label)
{
    const int n = M.n;
    FaceOnMaps& full = R.full;
    MapFitOutcome& total = R.total;
    std::vector<float> D = M.D0;
    ColourParams colours = start;
    const auto ts = Clock::now();
    const int levels = M.levels;
    for (int L = 0; L < levels; ++L) {
        const int nl = levelSize(n, levels, L);
        FaceOnMaps maps = levelMaps(full, M.D0, D, n, levels, L);
        // The dust the final level starts from shapes its vertical profiles (shape.h); the shape stays fixed while D
        // is fitted, so the fitted columns are the volume's.
        if (nl == n) full.D_shape = maps.D_shape = maps.D;
        ShapeOptions sl = so;
        sl.depth = opt.depth > 0 ? std::max(2, 2 * int(std::lround(0.5 * opt.depth * nl / n))) : 0;
        if (nl == n) R.colsFull = buildColumns(maps, sl); // S and B carry the gauge already
        const ShapeColumns cols = nl == n ? R.colsFull : buildColumns(maps, sl);
        FitTarget tl{nl, nl == n ? M.obs : resampleSquare(M.obs, n, 3, nl), targetFull.channel_weight};
        R.fs.d_prior = nl == n ? M.D0 : resampleSquare(M.D0, n, 1, nl); // the starting dust, where the light cannot say
        for (float& v : R.fs.d_prior) v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
        const MapFitOutcome o = fitLevel(tl, cols, maps.D, colours, model0, R.fs, L, since(ts), [&](const ConvergencePoint& cp) {
            report("fit", p0 + (p1 - p0) * levelProgress(n, levels, L, cp.sweep, R.fs.max_sweeps),
                   label + "level " + std::to_string(L + 1) + "/" + std::to_string(levels) + " (" + std::to_string(nl) +
                       "^2), sweep " + std::to_string(cp.sweep) + ", objective " + std::to_string(cp.objective));
        });
        addLevelOutcome(o, L == 0, total);
        D = o.D;
        colours = o.colours;
        colours.star_colour = glm::max(colours.star_colour, glm::vec3(0.0f));
        if (M.mono) colours.star_colour = glm::vec3(colours.star_colour.y); // a single band says nothing of colour: grey
        colours.direct_emission = std::max(0.0, colours.direct_emission);
    }
    total.D = D;
    total.colours = colours;
    full.D = D;
    return R;
}

} // namespace

Fitted fitCoarseToFine(const ReconOptions& opt, const Maps& M, const ShapeOptions& so, const ModelParams& model0, const ProgressFn& report)
{
    const int n = M.n;
    Fitted R;
    FaceOnMaps& full = R.full;
    full.n = n;
    full.D = M.D0;
    full.S = M.S;
    // The bulge out of S at full resolution (its shape is carried down to the coarse levels).
    report("fit", 0.0, "the bulge, the columns and the brightness gauge"); // a second on M81 at standard, before any sweep
    estimateBulge(full, so);

    R.c0.star_colour = glm::vec3(0.9f);
    R.c0.direct_emission = 0.4;
    const FitTarget targetFull{n, M.obs, M.mono ? glm::vec3(0, 1, 0) : glm::vec3(1)};
    ShapeOptions sFull = so;
    sFull.depth = opt.depth;
    R.colsFull = buildColumns(full, sFull);
    applyBrightnessGauge(opt, M, targetFull, model0, R);
    R.fs = levelFitSettings(opt);
    if (opt.dense) return coarseToFinePass(opt, M, so, model0, targetFull, R, R.c0, report, 0.0, 1.0, "");

    // Two passes, from the direct emission of 0.4 and of 4 times that, and the one whose face-on objective is lower
    // kept. Along the valley of star colour and direct emission (which the face-on view hardly tells apart: it fixes
    // their product) the fit ends where its path leads, and a hair of the state where it leaves the star colour's
    // bound decides: on M81 the start of 0.4 ended at epsilon 0.445 (objective 6.879, observed view 34.32 dB in R),
    // 1.6 at 0.70 (6.826, 34.63), and 0.1 like 1.6. On 15 photographs the lower objective was the nearer observed
    // view wherever the two ends differed by more than 0.1% (M81 and M95 from 1.6, NGC 1097 from 0.4).
    ColourParams other = R.c0;
    other.direct_emission = 4.0 * R.c0.direct_emission;
    Fitted a = coarseToFinePass(opt, M, so, model0, targetFull, R, R.c0, report, 0.0, 0.5, "");
    Fitted b = coarseToFinePass(opt, M, so, model0, targetFull, R, other, report, 0.5, 1.0, "second start, ");
    const std::int64_t marches = a.total.column_marches + b.total.column_marches;
    const std::int64_t evals = a.total.objective_evaluations + b.total.objective_evaluations;
    const int sweeps = a.total.iterations + b.total.iterations;
    Fitted& best = b.total.objective < a.total.objective ? b : a;
    best.total.column_marches = marches, best.total.objective_evaluations = evals, best.total.iterations = sweeps;
    return std::move(best);
}

} // namespace galaxy::recon_detail
