// The separable (block-coordinate) mode of fit/separable.h against known minima, against the dense
// Powell mode, and for determinism across thread counts.
#include "galaxy/core/error.h"
#include "galaxy/fit/penalty.h"
#include "galaxy/fit/separable.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <vector>

using namespace galaxy;

namespace {

double rosen2(double a, double b) { return 100.0 * std::pow(b - a * a, 2) + std::pow(1.0 - a, 2); }

// Four 1-D terms (x_i - a_i - g)^2, two 2-D Rosenbrock pairs and a global g with (g - 0.5)^2:
// minimum x_i = a_i + 1/2, the pairs at (1, 1), g = 1/2, f = 0.
struct Mixed {
    const double a[4] = {0.3, -1.1, 2.0, 0.75};
    std::atomic<long long> localCalls{0}, fullCalls{0};

    static constexpr int kG = 8;
    std::vector<double> minimum() const { return {a[0] + 0.5, a[1] + 0.5, a[2] + 0.5, a[3] + 0.5, 1, 1, 1, 1, 0.5}; }

    SeparableProblem problem()
    {
        SeparableProblem pb;
        pb.num_params = 9;
        pb.groups = {{0}, {1}, {2}, {3}, {4, 5}, {6, 7}};
        pb.colours = {{0, 1, 2, 3}, {4, 5}};
        pb.global_params = {kG};
        pb.objective = [this](const std::vector<double>& x) {
            ++fullCalls;
            double f = std::pow(x[kG] - 0.5, 2);
            for (int i = 0; i < 4; ++i)
                f += std::pow(x[i] - a[i] - x[kG], 2);
            return f + rosen2(x[4], x[5]) + rosen2(x[6], x[7]);
        };
        pb.local_objective = [this](int g, const std::vector<double>& v, const std::vector<double>& x, ThreadContext*) {
            ++localCalls;
            if (g < 4)
                return std::pow(v[0] - a[g] - x[kG], 2);
            return rosen2(v[0], v[1]);
        };
        return pb;
    }
};

const std::vector<double> kMixedStart = {0, 0, 0, 0, -1.2, 1.0, -1.2, 1.0, 0.0};

// A 1-D "image": pixel j = sum_i K(j - i) D_i with K = (0.25, 1, 0.25), the SSD against the image
// of known texels D*, so each texel's footprint is three pixels and texels 3 apart do not interact:
// the reconstruction's structure in miniature. Minimum: D = D*, SSD = 0.
struct Blur {
    int n = 24;
    std::vector<double> truth, target;
    Blur() : truth(n), target(n)
    {
        for (int i = 0; i < n; ++i)
            truth[i] = 1.0 + 0.5 * std::sin(0.7 * i);
        target = render(truth);
    }
    double pixel(const std::vector<double>& D, int j) const
    {
        double p = D[j];
        if (j > 0) p += 0.25 * D[j - 1];
        if (j + 1 < n) p += 0.25 * D[j + 1];
        return p;
    }
    std::vector<double> render(const std::vector<double>& D) const
    {
        std::vector<double> img(n);
        for (int j = 0; j < n; ++j)
            img[j] = pixel(D, j);
        return img;
    }
    SeparableProblem problem() const
    {
        SeparableProblem pb;
        pb.num_params = n;
        pb.colours.resize(3);
        for (int i = 0; i < n; ++i)
            pb.colours[i % 3].push_back(i); // groups default to one per texel
        pb.objective = [this](const std::vector<double>& D) {
            double f = 0.0;
            for (int j = 0; j < n; ++j)
                f += std::pow(pixel(D, j) - target[j], 2);
            return f;
        };
        // Re-render only the footprint of texel i.
        pb.local_objective = [this](int i, const std::vector<double>& v, const std::vector<double>& D, ThreadContext*) {
            std::vector<double> d(D.begin(), D.end());
            d[i] = v[0];
            double f = 0.0;
            for (int j = std::max(0, i - 1); j <= std::min(n - 1, i + 1); ++j)
                f += std::pow(pixel(d, j) - target[j], 2);
            return f;
        };
        return pb;
    }
};

} // namespace

TEST(Separable, IndependentTermsReachTheirKnownMinima)
{
    Mixed m;
    SeparableSettings s;
    s.ftol = 1e-14;
    s.group.ftol = 1e-14;
    const SeparableResult r = minimizeSeparable(m.problem(), kMixedStart, s);
    EXPECT_EQ(r.status, FitStatus::Converged);
    const std::vector<double> xs = m.minimum();
    for (int i = 0; i < 9; ++i)
        EXPECT_NEAR(r.x[i], xs[i], 1e-5) << "parameter " << i;
    EXPECT_LT(r.f, 1e-10);
    std::printf("[ info ] separable, mixed 9 parameters: %d sweeps, %lld local + %lld full evaluations\n", r.iterations,
                (long long)r.local_evaluations, (long long)r.objective_evaluations);
}

TEST(Separable, AgreesWithDensePowell)
{
    Mixed m;
    SeparableSettings s;
    s.ftol = 1e-14;
    s.group.ftol = 1e-14;
    const SeparableResult sep = minimizeSeparable(m.problem(), kMixedStart, s);
    PowellSettings d;
    d.ftol = 1e-14;
    const FitResult dense = minimizeDense(m.problem(), kMixedStart, d);
    EXPECT_EQ(dense.status, FitStatus::Converged);
    for (int i = 0; i < 9; ++i)
        EXPECT_NEAR(sep.x[i], dense.x[i], 1e-5) << "parameter " << i;
    EXPECT_NEAR(sep.f, dense.f, 1e-9);
    std::printf("[ info ] dense Powell, mixed 9 parameters: %d iterations, %lld evaluations\n", dense.iterations,
                (long long)dense.evaluations);
}

TEST(Separable, EvaluationsCountEveryCall)
{
    Mixed m;
    const SeparableResult r = minimizeSeparable(m.problem(), kMixedStart);
    EXPECT_EQ(r.local_evaluations, m.localCalls.load());
    EXPECT_EQ(r.objective_evaluations, m.fullCalls.load());
    EXPECT_EQ(r.evaluations, r.local_evaluations + r.objective_evaluations);
}

TEST(Separable, SameResultWithOneAndTwoThreads)
{
    const Blur b;
    SeparableSettings s1, s2;
    s1.threads = 1;
    s2.threads = 2;
    const SeparableResult r1 = minimizeSeparable(b.problem(), std::vector<double>(b.n, 0.0), s1);
    const SeparableResult r2 = minimizeSeparable(b.problem(), std::vector<double>(b.n, 0.0), s2);
    EXPECT_EQ(r1.x, r2.x); // bitwise
    EXPECT_EQ(r1.f, r2.f);
    EXPECT_EQ(r1.iterations, r2.iterations);
    EXPECT_EQ(r1.evaluations, r2.evaluations);
    Mixed m1, m2;
    SeparableSettings t1, t2;
    t1.threads = 1;
    t2.threads = 2;
    const SeparableResult q1 = minimizeSeparable(m1.problem(), kMixedStart, t1);
    const SeparableResult q2 = minimizeSeparable(m2.problem(), kMixedStart, t2);
    EXPECT_EQ(q1.x, q2.x);
    EXPECT_EQ(q1.evaluations, q2.evaluations);
}

TEST(Separable, FootprintProblemRecoversTheTruthLikeDense)
{
    const Blur b;
    SeparableSettings s;
    s.ftol = 1e-14;
    const SeparableResult sep = minimizeSeparable(b.problem(), std::vector<double>(b.n, 0.0), s);
    PowellSettings d;
    d.ftol = 1e-14;
    const FitResult dense = minimizeDense(b.problem(), std::vector<double>(b.n, 0.0), d);
    EXPECT_EQ(sep.status, FitStatus::Converged);
    for (int i = 0; i < b.n; ++i) {
        EXPECT_NEAR(sep.x[i], b.truth[i], 1e-5) << "texel " << i;
        EXPECT_NEAR(dense.x[i], b.truth[i], 1e-5) << "texel " << i;
    }
    // A local evaluation re-renders 3 pixels, a full one all n: compare pixel work.
    const long long sepPixels = 3 * sep.local_evaluations + b.n * sep.objective_evaluations;
    const long long densePixels = b.n * dense.evaluations;
    std::printf("[ info ] 1-D blur, %d texels: separable %d sweeps, %lld local + %lld full evaluations (%lld pixels); "
                "dense %d iterations, %lld evaluations (%lld pixels)\n",
                b.n, sep.iterations, (long long)sep.local_evaluations, (long long)sep.objective_evaluations, sepPixels,
                dense.iterations, (long long)dense.evaluations, densePixels);
    EXPECT_LT(sepPixels, densePixels);
}

TEST(Separable, PenaltiesActiveGiveTheAnalyticMinimum)
{
    // Texels wanting a_i (some negative) with D >= 0 penalised, and a global RGB colour wanting
    // (1.3, 0.5, -0.2) with [0, 1] penalised: x = a / (1 + w) on the violated side of 0 and
    // bound + (target - bound) / (1 + w) for the colour.
    const double w = 1e3;
    const std::vector<double> a = {-1.0, 0.4, -0.3, 0.9, 0.0, -2.0};
    const double rgb[3] = {1.3, 0.5, -0.2};
    SeparableProblem pb;
    pb.num_params = 9;
    pb.colours = {{0, 1, 2, 3, 4, 5}};
    pb.global_params = {6, 7, 8};
    pb.objective = [&](const std::vector<double>& x) {
        double f = 0.0;
        for (int i = 0; i < 6; ++i)
            f += std::pow(x[i] - a[i], 2) + lowerPenalty(x[i], 0.0, w);
        for (int c = 0; c < 3; ++c)
            f += std::pow(x[6 + c] - rgb[c], 2) + boundPenalty(x[6 + c], 0.0, 1.0, w);
        return f;
    };
    pb.local_objective = [&](int i, const std::vector<double>& v, const std::vector<double>&, ThreadContext*) {
        return std::pow(v[0] - a[i], 2) + lowerPenalty(v[0], 0.0, w);
    };
    SeparableSettings s;
    s.ftol = 1e-14;
    const SeparableResult r = minimizeSeparable(pb, std::vector<double>(9, 0.5), s);
    for (int i = 0; i < 6; ++i)
        EXPECT_NEAR(r.x[i], a[i] < 0 ? a[i] / (1.0 + w) : a[i], 1e-8) << "texel " << i;
    EXPECT_NEAR(r.x[6], 1.0 + 0.3 / (1.0 + w), 1e-8);
    EXPECT_NEAR(r.x[7], 0.5, 1e-8);
    EXPECT_NEAR(r.x[8], -0.2 / (1.0 + w), 1e-8);
}

TEST(Separable, CommitSeesEveryChange)
{
    const Blur b;
    SeparableProblem pb = b.problem();
    std::vector<double> mirror(b.n, 0.0);
    int commits = 0;
    pb.commit = [&](const std::vector<int>& changed, const std::vector<double>& x) {
        ++commits;
        for (int p : changed)
            mirror[p] = x[p];
        EXPECT_EQ(mirror, x);
    };
    const SeparableResult r = minimizeSeparable(pb, mirror);
    EXPECT_EQ(mirror, r.x);
    EXPECT_GE(commits, 3); // at least the three colours of the first sweep
}

TEST(Separable, ContextsAreMadeOncePerConcurrentSearch)
{
    struct Scratch : ThreadContext {
        std::vector<double> pixels;
        int uses = 0;
    };
    const Blur b;
    SeparableProblem pb = b.problem();
    std::atomic<int> made{0};
    pb.make_context = [&] {
        ++made;
        return std::make_unique<Scratch>();
    };
    const LocalObjective plain = pb.local_objective;
    pb.local_objective = [&](int i, const std::vector<double>& v, const std::vector<double>& D, ThreadContext* ctx) {
        auto* sc = dynamic_cast<Scratch*>(ctx);
        EXPECT_NE(sc, nullptr);
        if (sc)
            ++sc->uses;
        return plain(i, v, D, nullptr);
    };
    SeparableSettings s;
    s.threads = 2;
    minimizeSeparable(pb, std::vector<double>(b.n, 0.0), s);
    EXPECT_GE(made.load(), 1);
    EXPECT_LE(made.load(), 2);
}

TEST(Separable, InteractingGroupsInOneColourAreDetected)
{
    // f = (x0 + x1 + x2 - 3)^2 with all three in one colour: from 0 each search alone goes to 3,
    // together to (3, 3, 3), f = 36 > 9.
    SeparableProblem pb;
    pb.num_params = 3;
    pb.colours = {{0, 1, 2}};
    pb.objective = [](const std::vector<double>& x) { return std::pow(x[0] + x[1] + x[2] - 3.0, 2); };
    pb.local_objective = [](int i, const std::vector<double>& v, const std::vector<double>& x, ThreadContext*) {
        std::vector<double> y = x;
        y[i] = v[0];
        return std::pow(y[0] + y[1] + y[2] - 3.0, 2);
    };
    EXPECT_THROW(minimizeSeparable(pb, {0.0, 0.0, 0.0}), Error);
    // One colour per group (the default) is plain coordinate descent and fine.
    pb.colours.clear();
    const SeparableResult r = minimizeSeparable(pb, {0.0, 0.0, 0.0});
    EXPECT_NEAR(r.x[0] + r.x[1] + r.x[2], 3.0, 1e-6);
}

TEST(Separable, GridColouringSeparatesTexelsOfOneColour)
{
    const int W = 11, H = 7, sx = 3, sy = 2;
    const std::vector<std::vector<int>> colours = gridColouring(W, H, sx, sy);
    EXPECT_EQ(colours.size(), std::size_t(sx * sy));
    std::vector<int> seen(W * H, 0);
    for (const auto& c : colours) {
        for (int t : c) {
            ++seen[t];
            for (int u : c) {
                if (u == t)
                    continue;
                const int dx = std::abs(t % W - u % W), dy = std::abs(t / W - u / W);
                EXPECT_TRUE(dx >= sx || dy >= sy) << "texels " << t << " and " << u;
            }
        }
    }
    for (int t = 0; t < W * H; ++t)
        EXPECT_EQ(seen[t], 1) << "texel " << t;
    EXPECT_EQ(gridColouring(2, 1, 3, 3).size(), 2u); // empty colours dropped
    EXPECT_THROW(gridColouring(4, 4, 0, 1), InputError);
}

TEST(Separable, BadProblemsThrowInputError)
{
    Mixed m;
    EXPECT_THROW(minimizeSeparable(m.problem(), {}), InputError);
    std::vector<double> bad = kMixedStart;
    bad[3] = std::nan("");
    EXPECT_THROW(minimizeSeparable(m.problem(), bad), InputError);
    EXPECT_THROW(minimizeDense(m.problem(), bad), InputError);

    SeparableProblem twice = m.problem();
    twice.groups[1] = {0};
    EXPECT_THROW(minimizeSeparable(twice, kMixedStart), InputError);
    SeparableProblem globalInGroup = m.problem();
    globalInGroup.global_params = {0};
    EXPECT_THROW(minimizeSeparable(globalInGroup, kMixedStart), InputError);
    SeparableProblem uncoloured = m.problem();
    uncoloured.colours = {{0, 1, 2, 3}};
    EXPECT_THROW(minimizeSeparable(uncoloured, kMixedStart), InputError);
    SeparableProblem outOfRange = m.problem();
    outOfRange.groups[0] = {9};
    EXPECT_THROW(minimizeSeparable(outOfRange, kMixedStart), InputError);
    SeparableProblem noObjective = m.problem();
    noObjective.objective = nullptr;
    EXPECT_THROW(minimizeSeparable(noObjective, kMixedStart), InputError);
    SeparableProblem noLocal = m.problem();
    noLocal.local_objective = nullptr;
    EXPECT_THROW(minimizeSeparable(noLocal, kMixedStart), InputError);
    SeparableSettings steps;
    steps.steps = {1.0};
    EXPECT_THROW(minimizeSeparable(m.problem(), kMixedStart, steps), InputError);
}

namespace {

// The valley of the reconstruction in miniature: N texels x_i and one global g with terms (x_i + g - b_i)^2 and
// eps g^2. Alternating exactly, each sweep takes g to N / (N + eps) times itself (x_i = b_i - g given g, then
// g = sum (b_i - x_i) / (N + eps)): linear convergence with r = 0.9615 for N = 100, eps = 4. Minimum: g = 0, x = b.
struct Valley {
    static constexpr int kN = 100;
    std::vector<double> b = std::vector<double>(kN);
    Valley()
    {
        for (int i = 0; i < kN; ++i) b[size_t(i)] = std::sin(0.37 * i);
    }
    SeparableProblem problem() const
    {
        SeparableProblem pb;
        pb.num_params = kN + 1;
        pb.global_params = {kN};
        pb.colours = {{}};
        for (int i = 0; i < kN; ++i) pb.colours[0].push_back(i);
        pb.objective = [this](const std::vector<double>& x) {
            double f = 4.0 * x[kN] * x[kN];
            for (int i = 0; i < kN; ++i) f += std::pow(x[size_t(i)] + x[kN] - b[size_t(i)], 2);
            return f;
        };
        pb.local_objective = [this](int g, const std::vector<double>& v, const std::vector<double>& x, ThreadContext*) {
            return std::pow(v[0] + x[kN] - b[size_t(g)], 2);
        };
        return pb;
    }
    std::vector<double> start() const
    {
        std::vector<double> x(kN + 1, 0.0);
        x[kN] = 1.0;
        return x;
    }
};

SeparableSettings valleySettings(double maxJump)
{
    SeparableSettings s;
    s.ftol = 1e-14;
    s.max_sweeps = 12;
    s.max_jump = maxJump;
    s.line.rel_tol = s.line.abs_tol = 1e-10;
    s.global.ftol = 1e-14;
    return s;
}

} // namespace

TEST(Separable, ExtrapolatedGlobalsCrossTheValleyInFewSweeps)
{
    const Valley v;
    // Plain sweeps: after 12, g is still about 0.9615^12 = 0.62 of the way from the minimum.
    const SeparableResult plain = minimizeSeparable(v.problem(), v.start(), valleySettings(0.0));
    EXPECT_GT(plain.x[Valley::kN], 0.5);
    // With the jump (r / (1 - r) = 25, within the cap of 50) the series' limit is reached: g = 0 and x = b, the
    // analytic minimum, and f never rose from one sweep to the next.
    std::vector<double> fs;
    const IterationCallback record = [&](const IterationReport& it) { fs.push_back(it.f); return true; };
    const SeparableResult jumped = minimizeSeparable(v.problem(), v.start(), valleySettings(50.0), record);
    EXPECT_NEAR(jumped.x[Valley::kN], 0.0, 1e-4);
    for (int i = 0; i < Valley::kN; ++i) EXPECT_NEAR(jumped.x[size_t(i)], v.b[size_t(i)], 1e-4) << i;
    EXPECT_GE(jumped.jumps_kept, 1);
    for (size_t k = 1; k < fs.size(); ++k) EXPECT_LE(fs[k], fs[k - 1] * (1 + 1e-12)) << "sweep " << k + 1;
    EXPECT_LT(jumped.f, 1e-6 * plain.f);
}

TEST(Separable, SweepsEndingRightAfterAJumpReturnTheStateBeforeIt)
{
    // Two sweeps: the second's move agrees with the first's, so the globals jump, and no sweep is left to re-fit the
    // texels to them. The result must be the parameters and f before the jump: those of two plain sweeps.
    const Valley v;
    SeparableSettings jump = valleySettings(50.0), plain = valleySettings(0.0);
    jump.max_sweeps = plain.max_sweeps = 2;
    const SeparableResult a = minimizeSeparable(v.problem(), v.start(), jump);
    const SeparableResult b = minimizeSeparable(v.problem(), v.start(), plain);
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.f, b.f);
    EXPECT_EQ(a.f, v.problem().objective(a.x)) << "the result's f is its x's";
    EXPECT_EQ(a.jumps_kept + a.jumps_undone, 0);
}
