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

TEST(Stats, ARangesMedianIsTheMedianOfItsCopyAndLeavesTheRestAlone)
{
    std::vector<float> v{9, 1, 8, 2, 7, 3, 6, 4, 5, 100, -100};
    // [1, 9): 1 8 2 7 3 6 4 5 -> sorted 1..8, median 4.5; the ends stay where they are
    EXPECT_DOUBLE_EQ(galaxy::medianInPlace(v.data() + 1, v.data() + 9), 4.5);
    EXPECT_EQ(v[0], 9.0f);
    EXPECT_EQ(v[9], 100.0f);
    EXPECT_EQ(v[10], -100.0f);
    EXPECT_DOUBLE_EQ(galaxy::medianInPlace(v.data() + 2, v.data() + 3), double(v[2]));
    EXPECT_DOUBLE_EQ(galaxy::medianInPlace(v.data(), v.data()), 0.0);
    EXPECT_EQ(galaxy::orderStatistic(v.data(), v.data() + v.size(), 0), -100.0f);
}

TEST(Stats, AMedianOfFewIsTheSortedCopysMiddleAtEveryCount)
{
    // The second implementation: a sorted copy's middle value, or the mean of its two middle values. Every count
    // from 0 to 70 (the sorting networks' 5-8, 9-16 and 17-32, and nth_element on either side), on continuous
    // values, on ties (a few distinct integers), and with infinities (the networks pad with +inf).
    std::mt19937 rng(5);
    std::normal_distribution<float> g;
    std::uniform_int_distribution<int> few(-2, 2);
    long mismatched = 0, checked = 0;
    for (int kind = 0; kind < 3; ++kind)
        for (std::size_t n = 0; n <= 70; ++n)
            for (int trial = 0; trial < 40; ++trial) {
                std::vector<float> v(n);
                for (float& x : v) x = kind == 1 ? float(few(rng)) : g(rng);
                if (kind == 2 && n > 0) v[size_t(rng() % n)] = std::numeric_limits<float>::infinity();
                if (kind == 2 && n > 1) v[size_t(rng() % n)] = -std::numeric_limits<float>::infinity();
                std::vector<float> sorted = v;
                std::sort(sorted.begin(), sorted.end());
                const double want = n == 0 ? 0.0 : n % 2 ? double(sorted[n / 2]) : 0.5 * (double(sorted[n / 2 - 1]) + double(sorted[n / 2]));
                const double got = galaxy::medianOfFew(v.data(), v.data() + n);
                mismatched += !(got == want || (std::isnan(got) && std::isnan(want))); // inf - inf in a mean: NaN both ways
                ++checked;
            }
    EXPECT_EQ(mismatched, 0) << "of " << checked;
    std::vector<float> odd{3, 1, 2, 9, 7}; // n = 5: the network's
    EXPECT_EQ(galaxy::medianOfFew(odd.data(), odd.data() + odd.size()), 3.0);
    std::vector<float> even{4, 1, 8, 2, 6, 3, 7, 5, 10, 9}; // n = 10, padded to 16: (5 + 6) / 2
    EXPECT_EQ(galaxy::medianOfFew(even.data(), even.data() + even.size()), 5.5);
}
