// Powell's direction-set method (fit/powell.h) on functions with known minima.
#include "galaxy/core/error.h"
#include "galaxy/fit/penalty.h"
#include "galaxy/fit/powell.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using namespace galaxy;

namespace {

// Chained Rosenbrock, minimum 0 at all ones. The relative stopping rule only bites once f is near
// its minimum value, so the tolerance tests add 1 to make that minimum non-zero.
double rosenbrock(const std::vector<double>& x)
{
    double f = 0.0;
    for (std::size_t i = 0; i + 1 < x.size(); ++i)
        f += 100.0 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1.0 - x[i], 2);
    return f;
}

double rosenbrockPlusOne(const std::vector<double>& x) { return rosenbrock(x) + 1.0; }

// f = 1/2 x^T A x - b^T x with A = M^T M + n I (SPD, non-diagonal), M and b seeded random.
struct Quadratic {
    int n;
    std::vector<std::vector<double>> A;
    std::vector<double> b;

    explicit Quadratic(int n_) : n(n_), A(n_, std::vector<double>(n_, 0.0)), b(n_)
    {
        std::mt19937 rng(42);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        std::vector<std::vector<double>> M(n, std::vector<double>(n));
        for (auto& row : M)
            for (double& v : row)
                v = u(rng);
        for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j)
                for (int k = 0; k < n; ++k)
                    A[i][j] += M[k][i] * M[k][j];
            A[i][i] += n;
            b[i] = 3.0 * u(rng);
        }
    }
    double operator()(const std::vector<double>& x) const
    {
        double f = 0.0;
        for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j)
                f += 0.5 * x[i] * A[i][j] * x[j];
            f -= b[i] * x[i];
        }
        return f;
    }
    // A x = b by Gaussian elimination with partial pivoting.
    std::vector<double> solve() const
    {
        std::vector<std::vector<double>> m = A;
        std::vector<double> r = b;
        for (int c = 0; c < n; ++c) {
            int piv = c;
            for (int i = c + 1; i < n; ++i)
                if (std::fabs(m[i][c]) > std::fabs(m[piv][c]))
                    piv = i;
            std::swap(m[c], m[piv]);
            std::swap(r[c], r[piv]);
            for (int i = c + 1; i < n; ++i) {
                const double k = m[i][c] / m[c][c];
                for (int j = c; j < n; ++j)
                    m[i][j] -= k * m[c][j];
                r[i] -= k * r[c];
            }
        }
        std::vector<double> x(n);
        for (int i = n - 1; i >= 0; --i) {
            double s = r[i];
            for (int j = i + 1; j < n; ++j)
                s -= m[i][j] * x[j];
            x[i] = s / m[i][i];
        }
        return x;
    }
};

} // namespace

TEST(Powell, NonDiagonalQuadraticMinimumSolvesTheLinearSystem)
{
    const Quadratic q(6);
    const std::vector<double> xs = q.solve();
    PowellSettings s;
    s.ftol = 1e-12;
    const FitResult r = powellMinimize(std::cref(q), std::vector<double>(6, 0.0), s);
    EXPECT_EQ(r.status, FitStatus::Converged);
    for (int i = 0; i < 6; ++i)
        EXPECT_NEAR(r.x[i], xs[i], 1e-6) << "parameter " << i;
    EXPECT_NEAR(r.f, q(xs), 1e-12 * std::fabs(q(xs)));
    std::printf("[ info ] 6-D quadratic: %d iterations, %lld evaluations\n", r.iterations, (long long)r.evaluations);
}

TEST(Powell, Rosenbrock2DReachesAllOnes)
{
    PowellSettings s;
    s.ftol = 1e-14;
    const FitResult r = powellMinimize(rosenbrock, {-1.2, 1.0}, s);
    EXPECT_EQ(r.status, FitStatus::Converged);
    EXPECT_NEAR(r.x[0], 1.0, 1e-5);
    EXPECT_NEAR(r.x[1], 1.0, 1e-5);
    EXPECT_LT(r.f, 1e-10);
    std::printf("[ info ] Rosenbrock 2-D from (-1.2, 1): %d iterations, %lld evaluations, f = %.3g\n", r.iterations,
                (long long)r.evaluations, r.f);
}

TEST(Powell, Rosenbrock4DReachesAllOnes)
{
    PowellSettings s;
    s.ftol = 1e-14;
    const FitResult r = powellMinimize(rosenbrock, {-1.2, 1.0, -1.2, 1.0}, s);
    EXPECT_EQ(r.status, FitStatus::Converged);
    for (int i = 0; i < 4; ++i)
        EXPECT_NEAR(r.x[i], 1.0, 1e-4) << "parameter " << i;
    EXPECT_LT(r.f, 1e-9);
    std::printf("[ info ] Rosenbrock 4-D from (-1.2, 1, -1.2, 1): %d iterations, %lld evaluations, f = %.3g\n",
                r.iterations, (long long)r.evaluations, r.f);
}

TEST(Powell, EvaluationsCountEveryObjectiveCall)
{
    long long calls = 0;
    auto f = [&](const std::vector<double>& x) { ++calls; return rosenbrock(x); };
    const FitResult r = powellMinimize(f, {-1.2, 1.0});
    EXPECT_EQ(r.evaluations, calls);
    EXPECT_EQ(r.f, rosenbrock(r.x));
    EXPECT_EQ(r.f_start, rosenbrock({-1.2, 1.0}));
}

TEST(Powell, StopsAtTheFirstIterationBelowTheRelativeTolerance)
{
    for (double ftol : {1e-2, 1e-5, 1e-10}) {
        PowellSettings s;
        s.ftol = ftol;
        std::vector<std::pair<double, double>> its; // (f before, f after) per iteration
        const FitResult r = powellMinimize(rosenbrockPlusOne, {-1.2, 1.0}, s, [&](const IterationReport& it) {
            its.emplace_back(it.f_previous, it.f);
            return true;
        });
        ASSERT_EQ(r.status, FitStatus::Converged);
        ASSERT_EQ(its.size(), std::size_t(r.iterations));
        // The last iteration passes the test on the n line searches' decrease ...
        EXPECT_TRUE(2.0 * std::fabs(r.f_previous - r.f) <= ftol * (std::fabs(r.f_previous) + std::fabs(r.f)) + s.tiny);
        EXPECT_EQ(its.back().second, r.f);
        // ... and no earlier iteration's whole decrease did (it includes the extrapolation step).
        for (std::size_t i = 0; i + 1 < its.size(); ++i)
            EXPECT_FALSE(relativeDecreaseBelow(its[i].first, its[i].second, ftol, s.tiny)) << "iteration " << i + 1;
    }
}

TEST(Powell, LooserToleranceStopsEarlier)
{
    PowellSettings loose, tight;
    loose.ftol = 1e-3;
    tight.ftol = 1e-12;
    const FitResult a = powellMinimize(rosenbrockPlusOne, {-1.2, 1.0}, loose);
    const FitResult b = powellMinimize(rosenbrockPlusOne, {-1.2, 1.0}, tight);
    EXPECT_LT(a.evaluations, b.evaluations);
    EXPECT_GE(a.f, b.f);
    EXPECT_NEAR(b.x[0], 1.0, 1e-5);
    std::printf("[ info ] Rosenbrock + 1: ftol 1e-3: %lld evaluations, f - 1 = %.2g; ftol 1e-12: %lld, f - 1 = %.2g\n",
                (long long)a.evaluations, a.f - 1.0, (long long)b.evaluations, b.f - 1.0);
}

TEST(Powell, MaxIterationsAndCallbackStop)
{
    PowellSettings s;
    s.max_iterations = 2;
    const FitResult r = powellMinimize(rosenbrock, {-1.2, 1.0}, s);
    EXPECT_EQ(r.status, FitStatus::MaxIterations);
    EXPECT_EQ(r.iterations, 2);
    EXPECT_LT(r.f, r.f_start);

    int calls = 0;
    const FitResult st = powellMinimize(rosenbrock, {-1.2, 1.0}, {}, [&](const IterationReport& it) {
        ++calls;
        EXPECT_EQ(it.iteration, calls);
        EXPECT_EQ(it.x->size(), 2u);
        return false;
    });
    EXPECT_EQ(st.status, FitStatus::Stopped);
    EXPECT_EQ(st.iterations, 1);
    EXPECT_EQ(calls, 1);

    PowellSettings me;
    me.max_evaluations = 30;
    const FitResult e = powellMinimize(rosenbrock, {-1.2, 1.0}, me);
    EXPECT_EQ(e.status, FitStatus::MaxEvaluations);
    EXPECT_GE(e.evaluations, 30);
    EXPECT_LT(e.evaluations, 30 + 60); // at most one more line search
}

TEST(Powell, NonNegativityPenaltyMinimumAtPredictedOffset)
{
    // f = sum (x_i - a_i)^2 + w min(x_i, 0)^2: x_i = a_i / (1 + w) where a_i < 0, a_i otherwise.
    // With f ~ 1 at the minimum, x is only determined to ~sqrt(eps f / f'') ~ 1e-8 where f'' = 2,
    // a hundred times better on the penalised side (f'' = 2 (1 + w)).
    const std::vector<double> a = {-1.0, 0.7, -0.25, 2.0};
    const double w = 1e4;
    auto f = [&](const std::vector<double>& x) {
        double s = 0.0;
        for (std::size_t i = 0; i < x.size(); ++i)
            s += (x[i] - a[i]) * (x[i] - a[i]) + lowerPenalty(x[i], 0.0, w);
        return s;
    };
    PowellSettings s;
    s.ftol = 1e-14;
    const FitResult r = powellMinimize(f, {0.5, 0.5, 0.5, 0.5}, s);
    for (std::size_t i = 0; i < a.size(); ++i)
        EXPECT_NEAR(r.x[i], a[i] < 0 ? a[i] / (1.0 + w) : a[i], a[i] < 0 ? 1e-9 : 1e-7) << "parameter " << i;
}

TEST(Powell, PaperPenaltiesActiveTogether)
{
    // The three penalties of §6 at once, weight w: a dust value wanting -0.5 (D >= 0), a scattering
    // depth wanting 12 (tau <= tau_max = 10) and an RGB colour wanting (1.3, 0.5, -0.2) (in [0, 1]).
    // Each minimum is at target + (bound - target) w / (1 + w) on the violated side.
    const double w = 100.0, tauMax = 10.0;
    auto f = [&](const std::vector<double>& x) {
        double s = std::pow(x[0] + 0.5, 2) + lowerPenalty(x[0], 0.0, w);
        s += std::pow(x[1] - 12.0, 2) + upperPenalty(x[1], tauMax, w);
        const double rgb[3] = {1.3, 0.5, -0.2};
        for (int c = 0; c < 3; ++c)
            s += std::pow(x[2 + c] - rgb[c], 2) + boundPenalty(x[2 + c], 0.0, 1.0, w);
        // A coupling that vanishes at the solution keeps the directions non-trivial.
        s += 0.1 * std::pow((x[0] + 0.5 / (1 + w)) - (x[3] - 0.5), 2);
        return s;
    };
    PowellSettings s;
    s.ftol = 1e-14;
    const FitResult r = powellMinimize(f, {1.0, 1.0, 0.5, 0.2, 0.5}, s);
    EXPECT_NEAR(r.x[0], -0.5 / (1.0 + w), 1e-7);
    EXPECT_NEAR(r.x[1], (12.0 + w * tauMax) / (1.0 + w), 1e-7);
    EXPECT_NEAR(r.x[2], (1.3 + w * 1.0) / (1.0 + w), 1e-7);
    EXPECT_NEAR(r.x[3], 0.5, 1e-7);
    EXPECT_NEAR(r.x[4], -0.2 / (1.0 + w), 1e-7);
}

TEST(Powell, BadInputsThrowInputError)
{
    EXPECT_THROW(powellMinimize(rosenbrock, {}), InputError);
    EXPECT_THROW(powellMinimize(rosenbrock, {1.0, std::nan("")}), InputError);
    EXPECT_THROW(powellMinimize(rosenbrock, {HUGE_VAL, 1.0}), InputError);
    EXPECT_THROW(powellMinimize([](const std::vector<double>&) { return std::nan(""); }, {1.0}), InputError);
    PowellSettings s;
    s.ftol = 0.0;
    EXPECT_THROW(powellMinimize(rosenbrock, {1.0, 1.0}, s), InputError);
    PowellSettings st;
    st.steps = {1.0};
    EXPECT_THROW(powellMinimize(rosenbrock, {1.0, 1.0}, st), InputError);
    EXPECT_THROW(lowerPenalty(0.0, 0.0, -1.0), InputError);
    EXPECT_THROW(boundPenalty(0.0, 1.0, 0.0, 1.0), InputError);
}
