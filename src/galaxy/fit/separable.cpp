// Block-coordinate sweeps over coloured groups (TBB-parallel within a colour) and the dense
// reference mode, both over the Powell/Brent of fit/powell.h and fit/brent.h.
#include "galaxy/fit/separable.h"

#include "galaxy/core/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <mutex>
#include <string>

namespace galaxy {

namespace {

// The problem with its defaults filled in and checked.
struct Layout {
    std::vector<std::vector<int>> groups;
    std::vector<std::vector<int>> colours;
};

Layout checkProblem(const SeparableProblem& pb, const std::vector<double>& x0)
{
    const int n = pb.num_params;
    if (n < 1)
        throw InputError("separable problem: num_params must be >= 1");
    if (x0.size() != std::size_t(n))
        throw InputError("separable problem: start has " + std::to_string(x0.size()) + " values for " +
                         std::to_string(n) + " parameters");
    for (int i = 0; i < n; ++i)
        if (!std::isfinite(x0[i]))
            throw InputError("separable problem: start value " + std::to_string(i) + " is not finite");
    if (!pb.objective)
        throw InputError("separable problem: no objective");

    // Each parameter in at most one group or the global set.
    std::vector<int> owner(n, -1); // -2: global
    for (int p : pb.global_params) {
        if (p < 0 || p >= n)
            throw InputError("separable problem: global parameter " + std::to_string(p) + " out of range");
        if (owner[p] != -1)
            throw InputError("separable problem: global parameter " + std::to_string(p) + " listed twice");
        owner[p] = -2;
    }
    Layout L;
    if (pb.groups.empty()) {
        for (int p = 0; p < n; ++p)
            L.groups.push_back(owner[p] == -2 ? std::vector<int>{} : std::vector<int>{p});
    } else {
        L.groups = pb.groups;
    }
    for (std::size_t g = 0; g < L.groups.size(); ++g) {
        if (L.groups[g].empty() && !pb.groups.empty())
            throw InputError("separable problem: group " + std::to_string(g) + " is empty");
        for (int p : L.groups[g]) {
            if (p < 0 || p >= n)
                throw InputError("separable problem: group " + std::to_string(g) + " has parameter " +
                                 std::to_string(p) + " out of range");
            if (owner[p] != -1)
                throw InputError("separable problem: parameter " + std::to_string(p) +
                                 " is in two groups or in a group and the global set");
            owner[p] = int(g);
        }
    }

    // Each (non-empty) group in exactly one colour.
    std::vector<int> colourOf(L.groups.size(), -1);
    if (pb.colours.empty()) {
        for (std::size_t g = 0; g < L.groups.size(); ++g)
            if (!L.groups[g].empty())
                L.colours.push_back({int(g)});
    } else {
        for (const auto& c : pb.colours) {
            std::vector<int> kept;
            for (int g : c) {
                if (g < 0 || std::size_t(g) >= L.groups.size())
                    throw InputError("separable problem: colour lists group " + std::to_string(g) + " out of range");
                if (colourOf[g] != -1)
                    throw InputError("separable problem: group " + std::to_string(g) + " is in two colours");
                colourOf[g] = 0;
                if (!L.groups[g].empty())
                    kept.push_back(g);
            }
            if (!kept.empty())
                L.colours.push_back(std::move(kept));
        }
        for (std::size_t g = 0; g < L.groups.size(); ++g)
            if (colourOf[g] == -1 && !L.groups[g].empty())
                throw InputError("separable problem: group " + std::to_string(g) + " is in no colour");
    }
    if (L.colours.empty() && pb.global_params.empty())
        throw InputError("separable problem: nothing to optimise (no groups, no global parameters)");
    if (!L.colours.empty() && !pb.local_objective)
        throw InputError("separable problem: groups but no local objective");
    return L;
}

// Scratch contexts handed to one search at a time. A pool rather than thread-local storage: a thread
// waiting inside a local objective's own parallel loop may pick up another search meanwhile.
class ContextPool {
public:
    explicit ContextPool(const std::function<std::unique_ptr<ThreadContext>()>& make) : mMake(make) {}
    std::unique_ptr<ThreadContext> acquire()
    {
        {
            std::lock_guard<std::mutex> lock(mMutex);
            if (!mFree.empty()) {
                std::unique_ptr<ThreadContext> c = std::move(mFree.back());
                mFree.pop_back();
                return c;
            }
        }
        return mMake ? mMake() : nullptr;
    }
    void release(std::unique_ptr<ThreadContext> c)
    {
        if (!c)
            return;
        std::lock_guard<std::mutex> lock(mMutex);
        mFree.push_back(std::move(c));
    }
private:
    const std::function<std::unique_ptr<ThreadContext>()>& mMake;
    std::mutex mMutex;
    std::vector<std::unique_ptr<ThreadContext>> mFree;
};

// Returns a pooled context on scope exit (also when the search throws).
struct PooledContext {
    ContextPool& pool;
    std::unique_ptr<ThreadContext> ctx;
    explicit PooledContext(ContextPool& p) : pool(p), ctx(p.acquire()) {}
    ~PooledContext() { pool.release(std::move(ctx)); }
    PooledContext(const PooledContext&) = delete;
    PooledContext& operator=(const PooledContext&) = delete;
};

double stepOf(const std::vector<double>& steps, int p)
{
    return steps.empty() ? 1.0 : steps[p];
}

void checkSteps(const std::vector<double>& steps, int n)
{
    if (!steps.empty() && steps.size() != std::size_t(n))
        throw InputError("separable settings: " + std::to_string(steps.size()) + " steps for " + std::to_string(n) +
                         " parameters");
    for (double st : steps)
        if (!std::isfinite(st) || st == 0.0)
            throw InputError("separable settings: steps must be finite and non-zero");
}

// Dense Powell over the parameters `idx` of x (the others fixed), writing the result into x.
FitResult powellOver(const Objective& objective, const std::vector<int>& idx, std::vector<double>& x,
                     PowellSettings ps, const std::vector<double>& steps, const IterationCallback& callback)
{
    std::vector<double> sub(idx.size());
    ps.steps.assign(idx.size(), 1.0);
    for (std::size_t k = 0; k < idx.size(); ++k) {
        sub[k] = x[idx[k]];
        ps.steps[k] = stepOf(steps, idx[k]);
    }
    std::vector<double> full = x;
    auto restricted = [&](const std::vector<double>& v) {
        for (std::size_t k = 0; k < idx.size(); ++k)
            full[idx[k]] = v[k];
        return objective(full);
    };
    // The callback sees the whole parameter vector.
    std::vector<double> reported = x;
    IterationCallback wrapped;
    if (callback)
        wrapped = [&](const IterationReport& it) {
            for (std::size_t k = 0; k < idx.size(); ++k)
                reported[idx[k]] = (*it.x)[k];
            IterationReport rep = it;
            rep.x = &reported;
            return callback(rep);
        };
    FitResult r = powellMinimize(restricted, sub, ps, wrapped);
    for (std::size_t k = 0; k < idx.size(); ++k)
        x[idx[k]] = r.x[k];
    return r;
}

} // namespace

std::vector<std::vector<int>> gridColouring(int width, int height, int spacing_x, int spacing_y)
{
    if (width < 1 || height < 1 || spacing_x < 1 || spacing_y < 1)
        throw InputError("gridColouring: width, height and spacings must be >= 1");
    std::vector<std::vector<int>> colours(std::size_t(spacing_x) * spacing_y);
    for (int iy = 0; iy < height; ++iy)
        for (int ix = 0; ix < width; ++ix)
            colours[(iy % spacing_y) * spacing_x + ix % spacing_x].push_back(iy * width + ix);
    // Drop the colours a small map leaves empty.
    std::erase_if(colours, [](const std::vector<int>& c) { return c.empty(); });
    return colours;
}

namespace {

// One run of minimizeSeparable: the colour sweeps' scratch and counters, step by step.
class Sweeper {
public:
    Sweeper(const SeparableProblem& pb, const Layout& L, const SeparableSettings& s, const std::vector<double>& x0)
        : mPb(pb), mL(L), mS(s), mX(x0), mArena(s.threads > 0 ? s.threads : tbb::task_arena::automatic),
          mContexts(pb.make_context), mNewValues(L.groups.size()), mGroupEvals(L.groups.size(), 0)
    {
    }
    SeparableResult run(const IterationCallback& callback);

private:
    double fullObjective();
    void searchGroup(int g);
    void sweepColour(const std::vector<int>& colour);
    double globalStep();
    std::vector<double> globals() const;
    double jumpFactor(const std::vector<double>& move, const std::vector<double>& previous) const;
    void jumpGlobals(const std::vector<double>& move, double alpha);
    void restore(const std::vector<double>& x);
    void commit(const std::vector<int>& changed)
    {
        if (mPb.commit && !changed.empty()) mPb.commit(changed, mX);
    }

    const SeparableProblem& mPb;
    const Layout& mL;
    const SeparableSettings& mS;
    SeparableResult mR;
    std::vector<double> mX;
    tbb::task_arena mArena;
    ContextPool mContexts;
    std::vector<std::vector<double>> mNewValues; // per group: its search's result, written back after the colour
    std::vector<std::int64_t> mGroupEvals;
};

double Sweeper::fullObjective()
{
    ++mR.objective_evaluations;
    const double y = mPb.objective(mX);
    if (!std::isfinite(y)) throw InputError("objective returned " + std::to_string(y));
    return y;
}

// Minimises group g's local objective from x (read only), into mNewValues[g] and mGroupEvals[g]:
// one parameter by bracket + Brent from its current value, several by a dense Powell on the group.
void Sweeper::searchGroup(int g)
{
    PooledContext pooled(mContexts);
    ThreadContext* ctx = pooled.ctx.get();
    const std::vector<int>& idx = mL.groups[g];
    std::vector<double> values(idx.size());
    for (std::size_t k = 0; k < idx.size(); ++k) values[k] = mX[idx[k]];
    if (idx.size() == 1) {
        int calls = 0;
        auto local = [&](double v) {
            ++calls;
            values[0] = v;
            return mPb.local_objective(g, values, mX, ctx);
        };
        const double v0 = values[0];
        const LineMinimum m = lineMinimize(local, v0, stepOf(mS.steps, idx[0]), mS.line);
        mNewValues[g] = {m.x};
        mGroupEvals[g] = calls;
        return;
    }
    PowellSettings ps = mS.group;
    ps.steps.resize(idx.size());
    for (std::size_t k = 0; k < idx.size(); ++k) ps.steps[k] = stepOf(mS.steps, idx[k]);
    auto local = [&](const std::vector<double>& v) { return mPb.local_objective(g, v, mX, ctx); };
    const FitResult fr = powellMinimize(local, values, ps);
    mNewValues[g] = fr.x;
    mGroupEvals[g] = fr.evaluations;
}

// One colour's groups in parallel from the same x, then written back in group order.
void Sweeper::sweepColour(const std::vector<int>& colour)
{
    mArena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, colour.size()), [&](const tbb::blocked_range<std::size_t>& range) {
            for (std::size_t i = range.begin(); i != range.end(); ++i) searchGroup(colour[i]);
        });
    });
    std::vector<int> changed;
    for (int g : colour) {
        mR.local_evaluations += mGroupEvals[g];
        const std::vector<int>& idx = mL.groups[g];
        for (std::size_t k = 0; k < idx.size(); ++k) {
            if (mNewValues[g][k] != mX[idx[k]]) {
                mX[idx[k]] = mNewValues[g][k];
                changed.push_back(idx[k]);
            }
        }
    }
    commit(changed);
}

// The global parameters by dense Powell on the full objective (or, without any, f(x) itself); returns f(x).
double Sweeper::globalStep()
{
    if (mPb.global_params.empty()) return fullObjective();
    const std::vector<double> before = mX;
    const FitResult gr = powellOver(mPb.global_objective ? mPb.global_objective : mPb.objective, mPb.global_params, mX, mS.global, mS.steps, {});
    mR.objective_evaluations += gr.evaluations;
    std::vector<int> changed;
    for (int p : mPb.global_params)
        if (mX[p] != before[p]) changed.push_back(p);
    commit(changed);
    return gr.f;
}

std::vector<double> Sweeper::globals() const
{
    std::vector<double> g;
    for (int p : mPb.global_params) g.push_back(mX[p]);
    return g;
}

// How many of the last move the globals jump (see minimizeSeparable): r / (1 - r), at most max_jump, when the last two
// moves agree; 0 when they do not.
double Sweeper::jumpFactor(const std::vector<double>& move, const std::vector<double>& previous) const
{
    double mp = 0.0, pp = 0.0, mm = 0.0;
    for (std::size_t k = 0; k < move.size(); ++k) mp += move[k] * previous[k], pp += previous[k] * previous[k], mm += move[k] * move[k];
    if (!(pp > 0.0) || !(mm > 0.0) || mp < 0.95 * std::sqrt(mm * pp)) return 0.0;
    const double r = mp / pp;
    return r > 0.0 && r < 1.0 ? std::min(r / (1.0 - r), mS.max_jump) : 0.0;
}

void Sweeper::jumpGlobals(const std::vector<double>& move, double alpha)
{
    for (std::size_t k = 0; k < move.size(); ++k) mX[mPb.global_params[k]] += alpha * move[k];
    commit(mPb.global_params);
}

// Back to x (a jump that did not pay), every parameter that differs committed.
void Sweeper::restore(const std::vector<double>& x)
{
    std::vector<int> changed;
    for (std::size_t p = 0; p < x.size(); ++p)
        if (mX[p] != x[p]) changed.push_back(int(p));
    mX = x;
    commit(changed);
}

SeparableResult Sweeper::run(const IterationCallback& callback)
{
    double f = fullObjective();
    mR.f_start = f;
    mR.f_previous = f;
    mR.status = FitStatus::MaxIterations;
    std::vector<double> lastMove;   // the globals' move over the last plain sweep (empty: none usable)
    std::vector<double> beforeJump; // x before a jump, until the sweep after it shows whether it paid
    for (mR.iterations = 0; mR.iterations < mS.max_sweeps;) {
        const double fp = f;
        const std::vector<double> g0 = globals();
        for (const std::vector<int>& colour : mL.colours) sweepColour(colour);
        f = globalStep();
        ++mR.iterations;
        mR.f_previous = fp;
        bool undone = false;
        if (!beforeJump.empty()) { // the sweep after a jump: keep it only if it paid
            if (!(f < fp)) {
                restore(beforeJump);
                f = fp;
                undone = true;
                ++mR.jumps_undone;
            } else {
                ++mR.jumps_kept;
            }
            beforeJump.clear();
            lastMove.clear(); // the moves after a jump (or an undone one) start a new series
        }
        if (mS.monotone_slack >= 0.0 && f > fp + mS.monotone_slack * std::fabs(fp) + mS.tiny)
            throw Error("minimizeSeparable: sweep " + std::to_string(mR.iterations) + " raised the objective from " +
                        std::to_string(fp) + " to " + std::to_string(f) +
                        ": groups of one colour interact, or the local objective disagrees with the full one");
        mR.evaluations = mR.local_evaluations + mR.objective_evaluations;
        const bool converged = !undone && relativeDecreaseBelow(fp, f, mS.ftol, mS.tiny);
        if (mS.max_jump > 0.0 && !undone && !converged && !mPb.global_params.empty()) {
            std::vector<double> move = globals();
            for (std::size_t k = 0; k < move.size(); ++k) move[k] -= g0[k];
            const double alpha = lastMove.empty() ? 0.0 : jumpFactor(move, lastMove);
            if (alpha > 0.0) {
                beforeJump = mX;
                jumpGlobals(move, alpha);
            } else {
                lastMove = move;
            }
        }
        if (callback && !callback(IterationReport{mR.iterations, f, fp, mR.evaluations, &mX})) {
            mR.status = converged ? FitStatus::Converged : FitStatus::Stopped;
            break;
        }
        if (converged) {
            mR.status = FitStatus::Converged;
            break;
        }
    }
    if (!beforeJump.empty()) restore(beforeJump); // stopped right after a jump: f is the value before it
    mR.x = std::move(mX);
    mR.f = f;
    mR.evaluations = mR.local_evaluations + mR.objective_evaluations;
    return std::move(mR);
}

} // namespace

SeparableResult minimizeSeparable(const SeparableProblem& pb, const std::vector<double>& x0,
                                  const SeparableSettings& s, const IterationCallback& callback)
{
    const Layout L = checkProblem(pb, x0);
    checkSteps(s.steps, pb.num_params);
    if (!(s.ftol > 0.0) || !(s.tiny >= 0.0) || s.max_sweeps < 1 || s.threads < 0)
        throw InputError("separable settings: need ftol > 0, tiny >= 0, max_sweeps >= 1, threads >= 0");
    return Sweeper(pb, L, s, x0).run(callback);
}

FitResult minimizeDense(const SeparableProblem& pb, const std::vector<double>& x0, const PowellSettings& s,
                        const IterationCallback& callback)
{
    const Layout L = checkProblem(pb, x0);
    checkSteps(s.steps, pb.num_params);
    // Every optimised parameter in one direction set: groups in order, then the global ones.
    std::vector<int> idx;
    for (const auto& g : L.groups)
        idx.insert(idx.end(), g.begin(), g.end());
    idx.insert(idx.end(), pb.global_params.begin(), pb.global_params.end());
    std::vector<double> x = x0;
    FitResult r = powellOver(pb.objective, idx, x, s, s.steps, callback);
    r.x = std::move(x);
    return r;
}

} // namespace galaxy
