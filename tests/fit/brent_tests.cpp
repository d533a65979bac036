// Bracketing and Brent's method (fit/brent.h) on functions with known minima.
#include "galaxy/core/error.h"
#include "galaxy/fit/brent.h"
#include "galaxy/fit/penalty.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace galaxy;

TEST(Brent, ParabolaMinimumFound)
{
    const LineMinimum m = lineMinimize([](double x) { return (x - 2.0) * (x - 2.0) + 1.0; }, 0.0, 1.0);
    EXPECT_TRUE(m.converged);
    EXPECT_NEAR(m.x, 2.0, 1e-7);
    EXPECT_NEAR(m.f, 1.0, 1e-14);
}

TEST(Brent, CosineMinimumAtPi)
{
    const LineMinimum m = lineMinimize([](double x) { return std::cos(x); }, 3.0, 0.5);
    EXPECT_TRUE(m.converged);
    EXPECT_NEAR(m.x, std::numbers::pi, 1e-7);
    EXPECT_NEAR(m.f, -1.0, 1e-14);
}

TEST(Brent, QuarticMinimumWithinItsFlatness)
{
    // (x - 1)^4 is flat to eps at |x - 1| ~ eps^(1/4): no search can locate it better than that.
    const LineMinimum m = lineMinimize([](double x) { return std::pow(x - 1.0, 4); }, -2.0, 0.5);
    EXPECT_TRUE(m.converged);
    EXPECT_NEAR(m.x, 1.0, 2e-3);
    EXPECT_LT(m.f, 1e-11);
}

TEST(Brent, QuarticWithInflectionFindsTrueMinimum)
{
    // f = x^4 - 3x^3 + 2: f' = x^2 (4x - 9), a flat inflection at 0 and the minimum at 9/4.
    const LineMinimum m = lineMinimize([](double x) { return x * x * x * x - 3.0 * x * x * x + 2.0; }, 1.0, 0.5);
    EXPECT_NEAR(m.x, 2.25, 1e-7);
    EXPECT_NEAR(m.f, std::pow(2.25, 4) - 3.0 * std::pow(2.25, 3) + 2.0, 1e-12);
}

TEST(Brent, BracketHoldsAMinimum)
{
    int calls = 0;
    auto f = [&](double x) { ++calls; return std::cos(x); };
    const Bracket br = bracketMinimum(f, 0.5, 1.0);
    ASSERT_TRUE(br.found);
    EXPECT_LE(br.fb, br.fa);
    EXPECT_LE(br.fb, br.fc);
    EXPECT_GT((br.b - br.a) * (br.c - br.b), 0.0); // b strictly between a and c
    EXPECT_LT(std::min(br.a, br.c), std::numbers::pi);
    EXPECT_GT(std::max(br.a, br.c), std::numbers::pi);
    EXPECT_EQ(br.evaluations, calls);
}

TEST(Brent, EvaluationsCountedAndKnownStartValueReused)
{
    int calls = 0;
    auto f = [&](double x) { ++calls; return std::exp(x) - 2.0 * x; }; // minimum at ln 2
    const LineMinimum m = lineMinimize(f, 0.0, 0.1);
    EXPECT_EQ(m.evaluations, calls);
    EXPECT_NEAR(m.x, std::log(2.0), 1e-7);
    calls = 0;
    const LineMinimum m2 = lineMinimize(f, 0.0, 0.1, {}, 1.0); // f(0) = 1 given
    EXPECT_EQ(m2.evaluations, calls);
    EXPECT_EQ(m2.evaluations, m.evaluations - 1);
    EXPECT_EQ(m2.x, m.x);
}

TEST(Brent, LooserToleranceCostsFewerEvaluations)
{
    auto f = [](double x) { return std::cosh(x - 0.3) + 0.1 * std::pow(x - 0.3, 4); };
    BrentSettings loose;
    loose.rel_tol = 1e-3;
    loose.abs_tol = 1e-3;
    const LineMinimum tight = lineMinimize(f, 2.0, 1.0);
    const LineMinimum coarse = lineMinimize(f, 2.0, 1.0, loose);
    EXPECT_NEAR(tight.x, 0.3, 1e-7);
    EXPECT_NEAR(coarse.x, 0.3, 4e-3); // within a few tolerances 1e-3 * |x| + 1e-3
    EXPECT_LT(coarse.evaluations, tight.evaluations);
}

TEST(Brent, PenaltyActiveMinimumAtPredictedOffset)
{
    // f = (x - a)^2 + w min(x, 0)^2, a < 0: minimum at a / (1 + w) (fit/penalty.h).
    const double a = -0.8, w = 1000.0;
    const LineMinimum m = lineMinimize([&](double x) { return (x - a) * (x - a) + lowerPenalty(x, 0.0, w); }, 1.0, 0.5);
    EXPECT_NEAR(m.x, a / (1.0 + w), 1e-9);
    EXPECT_NEAR(m.f, a * a * w / (1.0 + w), 1e-12);
}

TEST(Brent, UnboundedFunctionReportsNoBracket)
{
    BrentSettings s;
    s.max_bracket_evaluations = 20;
    int calls = 0;
    const LineMinimum m = lineMinimize([&](double x) { ++calls; return -x; }, 0.0, 1.0, s);
    EXPECT_FALSE(m.converged);
    EXPECT_LE(calls, 21); // the last expansion step may add one
    EXPECT_EQ(m.evaluations, calls);
    EXPECT_GT(m.x, 100.0);
    EXPECT_EQ(m.f, -m.x);
}

TEST(Brent, NonFiniteValuesAndBadInputsThrow)
{
    EXPECT_THROW(lineMinimize([](double x) { return x > 0.5 ? std::nan("") : x * x; }, 0.0, 1.0), InputError);
    EXPECT_THROW(lineMinimize([](double x) { return x > 0.5 ? HUGE_VAL : x * x; }, 0.0, 1.0), InputError);
    EXPECT_THROW(lineMinimize([](double x) { return x * x; }, 0.0, 0.0), InputError);
    EXPECT_THROW(lineMinimize([](double x) { return x * x; }, std::nan(""), 1.0), InputError);
    BrentSettings bad;
    bad.rel_tol = 0.0;
    EXPECT_THROW(lineMinimize([](double x) { return x * x; }, 0.0, 1.0, bad), InputError);
    EXPECT_THROW(brentMinimize([](double x) { return x * x; }, Bracket{}), InputError);
}
