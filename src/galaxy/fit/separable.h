#pragma once
// Block-coordinate minimisation for objectives that are sums of local terms, and the paper's dense
// Powell on the same problem to measure it against.
//
// In the reconstruction (paper §6) each dust-map texel changes only the rays through its footprint,
// so the SSD is a sum over pixels in which a texel appears only in its footprint's terms. A line
// search on one texel then needs only those pixels re-rendered (the caller's local objective does
// that), and texels whose footprints do not overlap (one colour of a colouring, e.g. a checkerboard
// of texels at least a footprint apart) can be line-searched at the same time. minimizeSeparable
// sweeps the colours in turn, each colour's groups in parallel (TBB), then optimises a few global
// parameters (e.g. the star colours, which touch every pixel) by a small dense Powell, and repeats
// until a sweep decreases the full objective by less than ftol (the rule of fit/powell.h).
//
//   galaxy::SeparableProblem pb;
//   pb.num_params = W * H + 3;                       // texels, then the RGB star colour
//   pb.colours = galaxy::gridColouring(W, H, 2 * rx + 1, 2 * ry + 1); // footprints rx, ry texels wide
//   pb.global_params = {W * H, W * H + 1, W * H + 2};
//   pb.objective = [&](const std::vector<double>& x) { return fullSsd(x) + penalties(x); };
//   pb.local_objective = [&](int g, const std::vector<double>& v, const std::vector<double>& x,
//                            galaxy::ThreadContext* ctx) { return footprintSsd(g, v[0], x, ctx); };
//   pb.commit = [&](const std::vector<int>& changed, const std::vector<double>& x) { rerender(changed, x); };
//   galaxy::SeparableResult r = galaxy::minimizeSeparable(pb, x0);
//
// Deterministic whatever the number of threads: every group of a colour is searched from the same
// x (the one at the start of the colour) and the new values are written back together afterwards,
// so no search sees another's result, and the counters are summed in group order.
#include "galaxy/fit/powell.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace galaxy {

/// Per-thread scratch a local objective may need (footprint pixel buffers, a ray-marcher's caches).
/// Derive from it and supply SeparableProblem::make_context. A context serves one search at a time
/// (pooled, so a local objective may itself run TBB loops) and is kept for the whole minimisation.
struct ThreadContext {
    virtual ~ThreadContext() = default;
};

/// For group g with its parameters set to `values` (in the order of groups[g]) and every other
/// parameter at x: the sum of the objective's terms that depend on group g. It may differ from the
/// full objective by a constant, not by anything that depends on the group's parameters.
using LocalObjective = std::function<double(int group, const std::vector<double>& values,
                                            const std::vector<double>& x, ThreadContext* ctx)>;

struct SeparableProblem {
    int num_params = 0;
    /// Parameter indices of each group. Empty: every parameter not in global_params is a group of
    /// its own (group g = parameter g; parameters in global_params then belong to no group).
    std::vector<std::vector<int>> groups;
    /// Lists of group indices; the groups of one colour must not interact (no term depends on two of
    /// them). Every group in exactly one colour. Empty: each group is a colour of its own (sequential).
    std::vector<std::vector<int>> colours;
    /// Parameters optimised together by dense Powell on the full objective after each sweep.
    std::vector<int> global_params;
    Objective objective;            ///< the full objective f(x), required
    /// Optional: f(x) where x differs from the last commit only in global_params (e.g. from sums over the groups
    /// kept since); the global step uses it instead of `objective`. It must equal `objective` there.
    Objective global_objective;
    LocalObjective local_objective; ///< required when there are groups
    std::function<std::unique_ptr<ThreadContext>()> make_context; ///< optional
    /// Optional: called (on the calling thread) after each colour and after the global step, with the
    /// parameters whose values changed and the new x, e.g. to update a cached rendition.
    std::function<void(const std::vector<int>& changed, const std::vector<double>& x)> commit;
};

struct SeparableSettings {
    double ftol = 1.0e-8;  ///< stop when a sweep's decrease is below this, relative (fit/powell.h)
    double tiny = 1.0e-25;
    int max_sweeps = 100;
    std::vector<double> steps; ///< trial step per parameter (of all num_params); empty: all 1
    BrentSettings line;        ///< line searches of one-parameter groups
    PowellSettings group;      ///< groups of several parameters (its steps are taken from `steps`)
    PowellSettings global;     ///< the global step (its steps are taken from `steps`)
    /// A sweep that raises f by more than this fraction of |f| throws Error: the colouring lets
    /// groups interact, or the local objective disagrees with the full one. Negative: no check.
    double monotone_slack = 1.0e-6;
    int threads = 0;           ///< worker threads; 0: TBB's default
    /// Extrapolate the global parameters along their valley (see minimizeSeparable): after two sweeps whose
    /// global moves point the same way with a steady ratio r, jump to the limit of that geometric series,
    /// at most max_jump times the last move. 0: never.
    double max_jump = 0.0;
};

struct SeparableResult : FitResult {
    std::int64_t local_evaluations = 0;     ///< local objective calls
    std::int64_t objective_evaluations = 0; ///< full objective calls (evaluations = the sum)
    int jumps_kept = 0, jumps_undone = 0;   ///< extrapolations of the globals (max_jump > 0)
};

/// A colouring of a width x height map (texel index iy * width + ix, one group per texel) in which
/// two texels of one colour are at least spacing_x apart in x or spacing_y apart in y:
/// spacing_x * spacing_y colours (a checkerboard generalised). Texels whose footprints reach r
/// texels from them need spacing 2 r + 1. Throws InputError for non-positive arguments.
std::vector<std::vector<int>> gridColouring(int width, int height, int spacing_x, int spacing_y);

/// Block-coordinate descent as described at the top; iterations counts sweeps and the callback is
/// called after each.
///
/// With max_jump > 0, the global parameters are extrapolated. Alternating between many groups and a few
/// globals that trade off against them (in the reconstruction: a brighter star colour against more dust in
/// every texel) crawls along the valley between them: each sweep moves the globals by about r times the
/// previous sweep's move, with r close to 1 (0.97 on M81), so f falls linearly and slowly. When the last two
/// moves point the same way (cosine above 0.95) with 0 < r < 1, the globals jump by r / (1 - r) times the
/// last move (the limit of the series, Aitken's delta-squared; at most max_jump times), and the next sweep
/// re-fits every group to them. A jump is kept when that sweep ends below where it started; otherwise the
/// parameters before it are restored, and that sweep neither counts as converged nor raises f.
///
/// Throws InputError for an inconsistent problem (indices out of range, a parameter in two groups, a group
/// in no colour), a start of the wrong size or not finite, or a non-finite objective value.
SeparableResult minimizeSeparable(const SeparableProblem& pb, const std::vector<double>& x0,
                                  const SeparableSettings& s = {}, const IterationCallback& callback = {});

/// The paper-faithful mode: one Powell direction set over every parameter of the groups and the
/// global ones, on the full objective (others held at x0). s.steps, if given, has num_params
/// entries. O(n^2) memory for the directions: meant for coarse maps.
FitResult minimizeDense(const SeparableProblem& pb, const std::vector<double>& x0, const PowellSettings& s = {},
                        const IterationCallback& callback = {});

} // namespace galaxy
