#pragma once
// Order statistics: the library's one median and one quantile (std::nth_element, O(n)).
//
//   const double m = galaxy::median(values);          // takes a copy
//   const double w = galaxy::medianInPlace(window);   // reorders `window` (no copy: filters' inner loops)
//   const double p99 = galaxy::quantile(values, 0.99); // takes a copy, leaves out NaN and infinities
//   const double r = galaxy::orderStatistic(values, k); // the k-th smallest (the others build on it)
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <type_traits>
#include <vector>

namespace galaxy {

namespace detail {

// The median of many floats by radix selection: their bit patterns made order-preserving (the sign flipped, a
// negative's other bits inverted), then a byte at a time from the top, keeping the candidates in the byte that holds
// rank k. Exact (the same value as std::nth_element) in four passes over shrinking sets, where nth_element's
// comparisons mispredict on noise-like data: the pre-processing takes medians of some thousands of residuals per
// star in the halo fits and of 841 pixels per node in the local noise (README, Benchmarks, "The geometry stage").
// Empty where a NaN or a negative zero is among them (no rank, or one tied with +0 that nth_element may place first):
// the caller selects as before.
inline std::optional<double> radixMedian(const std::vector<float>& v)
{
    thread_local std::vector<uint32_t> keys;
    const size_t n = v.size(), k = n / 2;
    keys.resize(n);
    for (size_t i = 0; i < n; ++i) {
        uint32_t b;
        std::memcpy(&b, &v[i], sizeof b);
        if ((b & 0x7fffffffu) > 0x7f800000u || b == 0x80000000u) return std::nullopt;
        keys[i] = b ^ ((b >> 31) ? 0xffffffffu : 0x80000000u);
    }
    const auto select = [&](size_t rank) { // rank-th smallest key; reorders and shrinks `keys`
        size_t m = n;
        for (int shift = 24; shift >= 0 && m > 1; shift -= 8) {
            std::array<size_t, 256> count{};
            for (size_t i = 0; i < m; ++i) ++count[(keys[i] >> shift) & 0xffu];
            uint32_t b = 0;
            while (rank >= count[b]) rank -= count[b++];
            size_t j = 0;
            for (size_t i = 0; i < m; ++i) { // kept without a branch: which ones stay is as random as the data
                const uint32_t key = keys[i];
                keys[j] = key;
                j += ((key >> shift) & 0xffu) == b;
            }
            m = j;
        }
        return keys[rank]; // the candidates left share all 32 bits
    };
    const auto value = [](uint32_t key) {
        const uint32_t b = key ^ ((key >> 31) ? 0x80000000u : 0xffffffffu);
        float f;
        std::memcpy(&f, &b, sizeof f);
        return double(f);
    };
    if (n % 2) return value(select(k));
    // Even: the two middle values, rank k - 1 and k; the latter is the former again if more than k are <= it,
    // else the least above it.
    const uint32_t lo = select(k - 1);
    size_t atMost = 0;
    uint32_t above = 0xffffffffu;
    for (size_t i = 0; i < n; ++i) {
        uint32_t b;
        std::memcpy(&b, &v[i], sizeof b);
        const uint32_t key = b ^ ((b >> 31) ? 0xffffffffu : 0x80000000u);
        atMost += key <= lo;
        above = std::min(above, key <= lo ? 0xffffffffu : key);
    }
    const uint32_t hi = atMost > k ? lo : above;
    return 0.5 * (value(lo) + value(hi));
}

} // namespace detail

/// The sigma of a Gaussian per median absolute deviation (robust sigma = kMadToSigma x MAD).
inline constexpr double kMadToSigma = 1.4826;

/// The k-th smallest value of v (k = 0: the smallest; k < v.size()). Reorders v (std::nth_element).
template <class T>
T orderStatistic(std::vector<T>& v, std::size_t k)
{
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
    return v[k];
}

/// The median of v: its middle value, or for an even size the mean of the two middle values; 0 for an
/// empty v. May reorder v. v should hold no NaN (NaN has no rank).
template <class T>
double medianInPlace(std::vector<T>& v)
{
    if (v.empty()) return 0.0;
    if constexpr (std::is_same_v<T, float>)
        if (v.size() >= 128)
            if (const std::optional<double> m = detail::radixMedian(v)) return *m; // the same value, faster (v kept)
    const std::size_t k = v.size() / 2;
    const double hi = double(orderStatistic(v, k));
    if (v.size() % 2) return hi;
    return 0.5 * (double(*std::max_element(v.begin(), v.begin() + std::ptrdiff_t(k))) + hi);
}

/// medianInPlace of a copy of v.
template <class T>
double median(std::vector<T> v)
{
    return medianInPlace(v);
}

/// The p-quantile (p in [0, 1], clamped) of the finite values of v: the order statistic of rank
/// floor(p (n - 1)) among the n finite values, a value of v (no interpolation; numpy's "lower"); 0 when
/// none is finite.
template <class T>
double quantile(std::vector<T> v, double p)
{
    v.erase(std::remove_if(v.begin(), v.end(), [](T x) { return !std::isfinite(double(x)); }), v.end());
    if (v.empty()) return 0.0;
    return double(orderStatistic(v, std::size_t(std::clamp(p, 0.0, 1.0) * double(v.size() - 1))));
}

} // namespace galaxy
