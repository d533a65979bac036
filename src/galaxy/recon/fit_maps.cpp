// The analysis-by-synthesis fit: see fit_maps.h.
#include "galaxy/recon/fit_maps.h"

#include "galaxy/core/error.h"
#include "galaxy/core/stats.h"
#include "galaxy/fit/penalty.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>

namespace galaxy {

ColumnLight columnRadiance(const float* w, const float* L, int nz, float D, const gx::GxModel& m,
                           const gx::GxPTable& table, float t_min)
{
    const float l = m.voxel.x;
    D = std::max(D, 0.0f);
    gx::vec3 T(1.0f), A(0.0f), B(0.0f);
    // Sample j sits halfway between voxel nz - j (above) and nz - 1 - j (below); outside the column the
    // grids are 0, as the reference ray-marcher's trilinear lookups see them.
    for (int j = 0; j <= nz; ++j) {
        const int up = nz - j, lo = nz - 1 - j;
        const float wm = 0.5f * ((up < nz ? w[up] : 0.0f) + (lo >= 0 ? w[lo] : 0.0f));
        const float Lm = 0.5f * ((up < nz ? L[up] : 0.0f) + (lo >= 0 ? L[lo] : 0.0f));
        const float kV = D * wm;
        // No dust and no light (a column's empty top and bottom, most of the depth of a thin disk): nothing changes,
        // and without light only the transmittance does; the same sums as the full step below, bit for bit.
        if (Lm == 0.0f) {
            if (kV == 0.0f) continue;
            T *= gx::exp(-gx::gx_kappa(kV, m) * l);
            if (gx::gx_max_transmittance(T) < t_min) break;
            continue;
        }
        // One voxel-long step of the shared model (gx_integrate_segment with j = L P / l and j = L / l,
        // ds = l), kept as the two parts the fit weighs by s and s epsilon.
        const gx::vec3 x = gx::gx_kappa(kV, m) * l;
        const gx::vec3 phi = gx::gx_phi3(x);
        const gx::vec3 P = gx::gx_voxel_p(table, kV, m);
        A += T * Lm * P * phi;
        B += T * Lm * phi;
        T *= gx::exp(-x);
        if (gx::gx_max_transmittance(T) < t_min) break;
    }
    return {A, B};
}

std::vector<float> renderColumns(const ShapeColumns& cols, const std::vector<float>& D, const ColourParams& c,
                                 const ModelParams& model, float t_min)
{
    const size_t nn = size_t(cols.n) * cols.n;
    if (D.size() != nn) throw InputError("dust map size differs from the shape's");
    const gx::GxModel m = model.gxModel(cols.voxel_kpc);
    const gx::GxPTable tab = model.gxTable();
    std::vector<float> out(3 * nn);
    tbb::parallel_for(size_t(0), nn, [&](size_t t) {
        const ColumnLight cl = columnRadiance(cols.wColumn(t), cols.LColumn(t), cols.nz, D[t], m, tab, t_min);
        for (int ch = 0; ch < 3; ++ch)
            out[3 * t + ch] = c.star_colour[ch] * (cl.A[ch] + float(c.direct_emission) * cl.B[ch]);
    });
    return out;
}

namespace {

using Clock = std::chrono::steady_clock;

struct Problem {
    const FitTarget& target;
    const ShapeColumns& cols;
    const MapFitSettings& s;
    gx::GxModel m;
    gx::GxPTable tab;
    size_t nn = 0;
    std::vector<float> wmax;
    double tauScale = 0; // a * max_c r_c * l: voxel scattering depth per unit kappa_V
    double tauMax = 10;
    double colourWeight = 0;
    double priorWeight = 0; // lambda of the prior on D (0: none)
    std::vector<float> Dc; // cached D per texel (NaN: not cached)
    std::vector<ColumnLight> ab;
    std::atomic<std::int64_t> marches{0};
    // With every texel's columns cached at its D, the SSD is a quadratic in the colours: per channel
    // sum w (s (A + eps B) - o)^2 = s^2 (AA + 2 eps AB + eps^2 BB) - 2 s (OA + eps OB) + OO. The sums, and the
    // D penalties (which do not depend on the colours), are kept for the global step's many evaluations.
    struct ColourSums {
        double aa[3] = {}, ab[3] = {}, bb[3] = {}, oa[3] = {}, ob[3] = {}, oo[3] = {};
        double penalties = 0.0;
    };
    std::optional<ColourSums> sums;

    Problem(const FitTarget& t, const ShapeColumns& c, const MapFitSettings& st, const ModelParams& model)
        : target(t), cols(c), s(st), m(model.gxModel(c.voxel_kpc)), tab(model.gxTable())
    {
        nn = size_t(c.n) * c.n;
        wmax.resize(nn);
        for (size_t q = 0; q < nn; ++q) {
            const float* w = c.wColumn(q);
            wmax[q] = *std::max_element(w, w + c.nz);
        }
        const double rmax = std::max({model.extinction_ratio.x, model.extinction_ratio.y, model.extinction_ratio.z});
        tauScale = model.albedo * rmax * c.voxel_kpc;
        tauMax = model.p_table.tau_max;
        size_t valid = 0;
        for (size_t q = 0; q < 3 * nn; ++q) valid += std::isfinite(t.rgb[q]) ? 1 : 0;
        colourWeight = s.penalty * std::max<size_t>(1, valid);
        if (!s.d_prior.empty()) {
            if (s.d_prior.size() != nn) throw InputError("the dust prior's size differs from the shape's");
            std::vector<float> lum;
            for (size_t q = 0; q < nn; ++q) {
                float v = 0.0f;
                for (int ch = 0; ch < 3; ++ch)
                    if (std::isfinite(t.rgb[3 * q + ch]) && t.channel_weight[ch] > 0) v = std::max(v, t.rgb[3 * q + ch]);
                if (v > 0.0f) lum.push_back(v);
            }
            const double ref = lum.empty() ? 0.0 : quantile(lum, 0.9);
            priorWeight = 0.25 * std::pow(s.prior_weight * ref, 2.0);
        }
        Dc.assign(nn, std::numeric_limits<float>::quiet_NaN());
        ab.resize(nn);
    }

    ColumnLight march(size_t q, double D)
    {
        ++marches;
        return columnRadiance(cols.wColumn(q), cols.LColumn(q), cols.nz, float(D), m, tab, float(s.t_min));
    }

    double dataCost(size_t q, const ColumnLight& cl, const std::vector<double>& x) const
    {
        const double eps = x[nn + 3];
        double f = 0.0;
        for (int ch = 0; ch < 3; ++ch) {
            const float o = target.rgb[3 * q + ch];
            if (!std::isfinite(o) || target.channel_weight[ch] == 0.0f) continue;
            const double r = x[nn + ch] * (cl.A[ch] + eps * cl.B[ch]) - o;
            f += target.channel_weight[ch] * r * r;
        }
        return f;
    }

    double dPenalty(size_t q, double D) const
    {
        return lowerPenalty(D, 0.0, s.penalty) + upperPenalty(tauScale * std::max(D, 0.0) * wmax[q], tauMax, 100.0 * s.penalty) +
               (s.d_max > 0.0 ? upperPenalty(D, s.d_max, 100.0 * s.penalty) : 0.0) +
               (priorWeight > 0.0 ? priorWeight * (D - s.d_prior[q]) * (D - s.d_prior[q]) : 0.0);
    }

    double colourPenalty(const std::vector<double>& x) const
    {
        double f = 0.0;
        for (int ch = 0; ch < 3; ++ch) f += boundPenalty(x[nn + ch], 0.0, 1.0, colourWeight);
        return f + lowerPenalty(x[nn + 3], 0.0, colourWeight);
    }

    // The sums over texels [q0, q1) at the cached columns.
    ColourSums sumsOver(size_t q0, size_t q1, const std::vector<double>& x) const
    {
        ColourSums c;
        for (size_t q = q0; q < q1; ++q) {
            const ColumnLight& cl = ab[q];
            for (int ch = 0; ch < 3; ++ch) {
                const double o = target.rgb[3 * q + ch], w = target.channel_weight[ch];
                if (!std::isfinite(o) || w == 0.0) continue;
                const double A = cl.A[ch], B = cl.B[ch];
                c.aa[ch] += w * A * A, c.ab[ch] += w * A * B, c.bb[ch] += w * B * B;
                c.oa[ch] += w * o * A, c.ob[ch] += w * o * B, c.oo[ch] += w * o * o;
            }
            c.penalties += dPenalty(q, x[q]);
        }
        return c;
    }

    // The objective for the global step, where only the colours change: from the sums, kept until a texel's D does.
    // The same value as objective(x, true) up to the order of the additions (fixed blocks, added in order:
    // deterministic whatever the threads).
    double colourObjective(const std::vector<double>& x)
    {
        if (!sums) {
            constexpr size_t kBlocks = 64;
            std::vector<ColourSums> part(kBlocks);
            tbb::parallel_for(size_t(0), kBlocks, [&](size_t b) {
                for (size_t q = b * nn / kBlocks; q < (b + 1) * nn / kBlocks; ++q)
                    if (float(x[q]) != Dc[q]) ab[q] = march(q, x[q]), Dc[q] = float(x[q]); // normally none
                part[b] = sumsOver(b * nn / kBlocks, (b + 1) * nn / kBlocks, x);
            });
            ColourSums all;
            for (const ColourSums& c : part) {
                for (int ch = 0; ch < 3; ++ch)
                    all.aa[ch] += c.aa[ch], all.ab[ch] += c.ab[ch], all.bb[ch] += c.bb[ch], all.oa[ch] += c.oa[ch], all.ob[ch] += c.ob[ch],
                        all.oo[ch] += c.oo[ch];
                all.penalties += c.penalties;
            }
            sums = all;
        }
        const double eps = x[nn + 3];
        double f = sums->penalties;
        for (int ch = 0; ch < 3; ++ch) {
            const double sc = x[nn + ch];
            f += sc * sc * (sums->aa[ch] + 2.0 * eps * sums->ab[ch] + eps * eps * sums->bb[ch]) - 2.0 * sc * (sums->oa[ch] + eps * sums->ob[ch]) +
                 sums->oo[ch];
        }
        return f + colourPenalty(x);
    }

    // Full objective; refreshes the cache where D changed (or everywhere when `useCache` is false).
    double objective(const std::vector<double>& x, bool useCache)
    {
        sums.reset();
        std::vector<double> per(nn);
        tbb::parallel_for(size_t(0), nn, [&](size_t q) {
            if (!useCache || float(x[q]) != Dc[q]) {
                ab[q] = march(q, x[q]);
                Dc[q] = float(x[q]);
            }
            per[q] = dataCost(q, ab[q], x) + dPenalty(q, x[q]);
        });
        double f = 0.0;
        for (double v : per) f += v; // a fixed order: deterministic whatever the threads
        return f + colourPenalty(x);
    }
};

// Only texels with star light behind them and data in front are fitted; the others keep D0 (the face-on image does not
// depend on their D, and a flat line search would wander).
std::vector<int> fittedTexels(const FitTarget& target, const ShapeColumns& cols)
{
    std::vector<int> texel;
    for (size_t q = 0; q < size_t(cols.n) * cols.n; ++q) {
        const float* L = cols.LColumn(q);
        bool light = false, data = false;
        for (int k = 0; k < cols.nz && !light; ++k) light = L[k] > 0.0f;
        for (int ch = 0; ch < 3; ++ch) data = data || (std::isfinite(target.rgb[3 * q + ch]) && target.channel_weight[ch] > 0);
        if (light && data) texel.push_back(int(q));
    }
    return texel;
}

// The map as fit/separable.h sees it: one group per fitted texel, the four colour parameters global. `pb` and
// `texel` are referenced by the problem's functions and must outlive it.
SeparableProblem separableProblem(Problem& pb, const std::vector<int>& texel, size_t nn, bool cache, bool holdEpsilon)
{
    SeparableProblem sp;
    sp.num_params = int(nn + 4);
    sp.global_params = {int(nn), int(nn + 1), int(nn + 2), int(nn + 3)};
    if (holdEpsilon) sp.global_params.pop_back();
    sp.groups.resize(texel.size());
    std::vector<int> colour(texel.size());
    for (size_t g = 0; g < texel.size(); ++g) {
        sp.groups[g] = {texel[g]};
        colour[g] = int(g);
    }
    sp.colours = {colour}; // footprints are single pixels: one colour, all line searches in parallel
    sp.objective = [&pb, cache](const std::vector<double>& v) { return pb.objective(v, cache); };
    sp.local_objective = [&pb, &texel](int g, const std::vector<double>& v, const std::vector<double>& xx, ThreadContext*) {
        const size_t q = size_t(texel[size_t(g)]);
        return pb.dataCost(q, pb.march(q, v[0]), xx) + pb.dPenalty(q, v[0]);
    };
    if (cache) sp.global_objective = [&pb](const std::vector<double>& v) { return pb.colourObjective(v); };
    sp.commit = [&pb, nn](const std::vector<int>& changed, const std::vector<double>& xx) {
        if (std::any_of(changed.begin(), changed.end(), [nn](int p) { return size_t(p) < nn; })) pb.sums.reset();
        tbb::parallel_for(size_t(0), changed.size(), [&](size_t k) {
            const size_t q = size_t(changed[k]);
            if (q >= nn) return;
            pb.ab[q] = pb.march(q, xx[q]);
            pb.Dc[q] = float(xx[q]);
        });
    };
    return sp;
}

// The colours first, with D held (cheap: cached columns), so that the first sweep starts sensible. Returns the
// objective evaluations spent.
std::int64_t fitColoursFirst(Problem& pb, std::vector<double>& x, size_t nn, bool holdEpsilon)
{
    PowellSettings gs;
    gs.ftol = 1e-6;
    gs.max_iterations = 30;
    gs.steps.assign(holdEpsilon ? 3 : 4, 0.05);
    std::vector<double> xc(x.begin() + nn, x.begin() + nn + gs.steps.size());
    const FitResult g = powellMinimize(
        [&](const std::vector<double>& c) {
            std::copy(c.begin(), c.end(), x.begin() + nn);
            return pb.colourObjective(x);
        },
        xc, gs);
    std::copy(g.x.begin(), g.x.end(), x.begin() + nn);
    return g.evaluations;
}

// `energy`: the target's sum of squares. The renders are floats, so an objective below a billionth of it is their
// rounding: a sweep's change there is neither a gain nor a rise (a perfect fit of a grey picture ends at 1e-10 of it).
SeparableSettings separableSettings(const MapFitSettings& s, const std::vector<double>& steps, double energy)
{
    SeparableSettings ss;
    ss.ftol = s.ftol;
    ss.tiny = std::max(ss.tiny, 1e-9 * energy);
    ss.max_sweeps = s.max_sweeps;
    ss.steps = steps;
    ss.line.rel_tol = s.d_tol;
    ss.line.abs_tol = s.d_tol;
    ss.global.ftol = 1e-6;
    ss.global.max_iterations = 20;
    ss.global.line.rel_tol = 1e-4;
    ss.threads = s.threads;
    // The star colours and the dust trade off (a brighter star, more dust in front of it): the sweeps crawl along
    // that valley, and extrapolating the colours cuts the sweeps to converge (README, Reconstruction, step 5).
    ss.max_jump = 50.0;
    return ss;
}

} // namespace

MapFitOutcome fitLevel(const FitTarget& target, const ShapeColumns& cols, const std::vector<float>& D0,
                       const ColourParams& c0, const ModelParams& model, const MapFitSettings& s, int level,
                       double t_offset, const std::function<void(const ConvergencePoint&)>& progress)
{
    const int n = cols.n;
    const size_t nn = size_t(n) * n;
    if (target.n != n || target.rgb.size() != 3 * nn) throw InputError("fit target and shape differ in size");
    if (D0.size() != nn) throw InputError("initial dust map size differs from the shape's");
    Problem pb(target, cols, s, model);
    const auto t0 = Clock::now();
    const auto seconds = [&] { return t_offset + std::chrono::duration<double>(Clock::now() - t0).count(); };

    std::vector<double> x(nn + 4);
    for (size_t q = 0; q < nn; ++q) x[q] = D0[q];
    for (int ch = 0; ch < 3; ++ch) x[nn + ch] = c0.star_colour[ch];
    x[nn + 3] = c0.direct_emission;

    MapFitOutcome out;
    std::vector<double> steps(nn + 4, 0.25);
    for (int ch = 0; ch < 4; ++ch) steps[nn + ch] = 0.05;
    const std::vector<int> texel = fittedTexels(target, cols);
    const SeparableProblem sp = separableProblem(pb, texel, nn, !s.dense || s.dense_cache, s.hold_direct_emission);

    const auto record = [&](int sweep, double f) {
        ConvergencePoint cp{level, n, sweep, f, pb.marches.load(), seconds()};
        out.convergence.push_back(cp);
        if (progress) progress(cp);
    };
    const IterationCallback onIteration = [&](const IterationReport& it) {
        record(it.iteration, it.f);
        return !(s.cancel && s.cancel->load());
    };
    const auto take = [&](const FitResult& r, std::int64_t evaluations) {
        x = r.x;
        out.objective = r.f;
        out.iterations = r.iterations;
        out.objective_evaluations += evaluations;
        out.status = toString(r.status);
    };

    out.objective_start = pb.objective(x, true);
    record(0, out.objective_start);
    if (!s.dense) {
        out.objective_evaluations += fitColoursFirst(pb, x, nn, s.hold_direct_emission);
        double energy = 0.0;
        for (size_t q = 0; q < target.rgb.size(); ++q)
            if (std::isfinite(target.rgb[q])) energy += double(target.channel_weight[int(q % 3)]) * target.rgb[q] * target.rgb[q];
        const SeparableResult r = minimizeSeparable(sp, x, separableSettings(s, steps, energy), onIteration);
        take(r, r.objective_evaluations);
    } else {
        PowellSettings ps;
        ps.ftol = s.ftol;
        ps.max_iterations = s.max_sweeps;
        ps.steps = steps;
        const FitResult r = minimizeDense(sp, x, ps, onIteration);
        take(r, r.evaluations);
    }
    if (s.cancel && s.cancel->load()) throw Cancelled();
    out.D.resize(nn);
    for (size_t q = 0; q < nn; ++q) out.D[q] = float(std::max(0.0, x[q]));
    out.colours.star_colour = glm::vec3(float(x[nn]), float(x[nn + 1]), float(x[nn + 2]));
    out.colours.direct_emission = x[nn + 3];
    out.column_marches = pb.marches.load();
    return out;
}

} // namespace galaxy
