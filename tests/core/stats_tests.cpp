// The library's median and quantile (galaxy/core/stats.h) against values counted by hand.
#include "galaxy/core/stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

using galaxy::median;
using galaxy::orderStatistic;
using galaxy::medianInPlace;
using galaxy::quantile;

TEST(Stats, MedianIsTheMiddleOrTheMeanOfTheTwoMiddleValues)
{
    EXPECT_DOUBLE_EQ(median(std::vector<double>{3.0, 1.0, 2.0}), 2.0);
    EXPECT_DOUBLE_EQ(median(std::vector<float>{4.0f, 1.0f, 3.0f, 2.0f}), 2.5);
    EXPECT_DOUBLE_EQ(median(std::vector<int>{7}), 7.0);
    EXPECT_DOUBLE_EQ(median(std::vector<double>{}), 0.0);
    std::vector<double> v{5.0, 9.0, 1.0, 7.0, 3.0, 8.0};
    const std::vector<double> kept = v;
    EXPECT_DOUBLE_EQ(median(v), 6.0); // (5 + 7) / 2
    EXPECT_EQ(v, kept);               // median takes a copy
    EXPECT_DOUBLE_EQ(medianInPlace(v), 6.0);
}

TEST(Stats, QuantileIsTheLowerOrderStatisticOfTheFiniteValues)
{
    std::vector<float> v;
    for (int i = 100; i >= 0; --i) v.push_back(float(i)); // 0 .. 100, 101 values
    EXPECT_DOUBLE_EQ(quantile(v, 0.0), 0.0);
    EXPECT_DOUBLE_EQ(quantile(v, 1.0), 100.0);
    EXPECT_DOUBLE_EQ(quantile(v, 0.99), 99.0);
    EXPECT_DOUBLE_EQ(quantile(v, 0.255), 25.0); // rank floor(25.5): no interpolation
    EXPECT_DOUBLE_EQ(quantile(v, 2.0), 100.0);  // p clamped
    v.push_back(std::numeric_limits<float>::quiet_NaN());
    v.push_back(std::numeric_limits<float>::infinity());
    EXPECT_DOUBLE_EQ(quantile(v, 1.0), 100.0); // NaN and infinity left out
    EXPECT_DOUBLE_EQ(quantile(v, 0.5), 50.0);
    EXPECT_DOUBLE_EQ(quantile(std::vector<double>{std::nan("")}, 0.5), 0.0);
}

TEST(Stats, OrderStatisticIsTheKthSmallest)
{
    std::vector<int> v{9, 2, 7, 4, 5};
    EXPECT_EQ(orderStatistic(v, 0), 2);
    EXPECT_EQ(orderStatistic(v, 2), 5);
    EXPECT_EQ(orderStatistic(v, 4), 9);
}

namespace {
// The median as defined: the middle value of the sorted copy, or the mean of the two middle ones.
double sortedMedian(std::vector<float> v)
{
    std::sort(v.begin(), v.end());
    const size_t k = v.size() / 2;
    return v.size() % 2 ? double(v[k]) : 0.5 * (double(v[k - 1]) + double(v[k]));
}
} // namespace

TEST(Stats, ManyFloatsHaveTheSortedMedianToTheBit)
{
    // medianInPlace selects 128 or more floats by radix (their bit patterns, a byte at a time) instead of
    // nth_element: the same value, for odd and even sizes, ties, both signs, subnormals, infinities and the
    // residual-like data of the halo fits (|noise|, many values a byte apart).
    std::mt19937 rng(11);
    std::normal_distribution<float> gauss(0.0f, 1.0f);
    std::uniform_int_distribution<int> few(0, 6);
    for (size_t n : {128u, 129u, 255u, 256u, 841u, 1000u, 4999u, 5000u}) {
        std::vector<std::vector<float>> cases(6, std::vector<float>(n));
        for (size_t i = 0; i < n; ++i) {
            cases[0][i] = std::abs(gauss(rng)) * 1e-3f;                 // |residuals|
            cases[1][i] = gauss(rng);                                    // both signs
            cases[2][i] = float(few(rng)) - 3.0f;                        // ties (seven values)
            cases[3][i] = gauss(rng) * 1e-39f;                           // subnormals of both signs
            cases[4][i] = i % 7 == 0 ? (i % 2 ? INFINITY : -INFINITY) : gauss(rng); // infinities
            cases[5][i] = 1.0f + float(i % 3) * std::numeric_limits<float>::epsilon(); // a bit apart
        }
        for (size_t c = 0; c < cases.size(); ++c) {
            std::vector<float> v = cases[c];
            const double truth = sortedMedian(v);
            EXPECT_EQ(medianInPlace(v), truth) << "n " << n << ", case " << c;
        }
    }
    // A negative zero among them: nth_element decides (its tie with +0), still the median's value
    std::vector<float> z(200, 0.0f);
    z[7] = -0.0f;
    z[150] = 1.0f;
    EXPECT_EQ(medianInPlace(z), 0.0);
}
