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
#include <limits>
#include <vector>

namespace galaxy {

/// The sigma of a Gaussian per median absolute deviation (robust sigma = kMadToSigma x MAD).
inline constexpr double kMadToSigma = 1.4826;

/// The k-th smallest value of [first, last) (k = 0: the smallest; k < last - first). Reorders the range
/// (std::nth_element).
template <class T>
T orderStatistic(T* first, T* last, std::size_t k)
{
    std::nth_element(first, first + std::ptrdiff_t(k), last);
    return first[k];
}

/// The k-th smallest value of v (k = 0: the smallest; k < v.size()). Reorders v.
template <class T>
T orderStatistic(std::vector<T>& v, std::size_t k)
{
    return orderStatistic(v.data(), v.data() + v.size(), k);
}

/// The median of [first, last): its middle value, or for an even size the mean of the two middle values; 0 for
/// an empty range. Reorders the range. It should hold no NaN (NaN has no rank).
template <class T>
double medianInPlace(T* first, T* last)
{
    if (first == last) return 0.0;
    const std::size_t n = std::size_t(last - first), k = n / 2;
    const double hi = double(orderStatistic(first, last, k));
    if (n % 2) return hi;
    return 0.5 * (double(*std::max_element(first, first + std::ptrdiff_t(k))) + hi);
}

namespace detail {
/// Batcher's odd-even merge sort of N floats (N a power of 2): its compare-exchanges, listed at compile time.
template <int N> struct SortingNetwork {
    /// f(lo, hi) for each compare-exchange, in order.
    template <class F> static constexpr void forEachPair(F f)
    {
        for (int p = 1; p < N; p <<= 1)
            for (int k = p; k >= 1; k >>= 1)
                for (int j = k % p; j + k < N; j += 2 * k)
                    for (int i = 0; i < std::min(k, N - j - k); ++i)
                        if ((i + j) / (2 * p) == (i + j + k) / (2 * p)) f(i + j, i + j + k);
    }
    static constexpr std::size_t count()
    {
        std::size_t c = 0;
        forEachPair([&c](int, int) { ++c; });
        return c;
    }
    struct Pair {
        unsigned char lo, hi;
    };
    static constexpr std::array<Pair, count()> pairs()
    {
        std::array<Pair, count()> out{};
        std::size_t c = 0;
        forEachPair([&](int lo, int hi) { out[c++] = {static_cast<unsigned char>(lo), static_cast<unsigned char>(hi)}; });
        return out;
    }
    static constexpr std::array<Pair, count()> kPairs = pairs();
    /// Sorts a: a fixed sequence of min and max, no branch on the data.
    static void sort(float* a)
    {
#pragma GCC unroll 256
        for (std::size_t c = 0; c < kPairs.size(); ++c) {
            const float x = a[kPairs[c].lo], y = a[kPairs[c].hi];
            a[kPairs[c].lo] = std::min(x, y), a[kPairs[c].hi] = std::max(x, y);
        }
    }
};
template <int N> double networkMedian(const float* v, std::size_t n)
{
    float a[N];
    std::copy(v, v + n, a);
    std::fill(a + n, a + N, std::numeric_limits<float>::infinity()); // sorted after the n values
    SortingNetwork<N>::sort(a);
    const std::size_t k = n / 2;
    return n % 2 ? double(a[k]) : 0.5 * (double(a[k - 1]) + double(a[k]));
}
} // namespace detail

/// medianInPlace of a few floats (a ring sector's pixels): the same value, for 5 to 32 of them from a sorting
/// network on a copy (the range left as it is), which is 1.5-3 times faster than nth_element there: selecting among
/// a few values mispredicts about every other branch (the halo fits' medians were half of NGC 2997's mispredicted
/// branches). Other counts: medianInPlace. It should hold no NaN.
inline double medianOfFew(float* first, float* last)
{
    const std::size_t n = std::size_t(last - first);
    if (n >= 5 && n <= 8) return detail::networkMedian<8>(first, n);
    if (n > 8 && n <= 16) return detail::networkMedian<16>(first, n);
    if (n > 16 && n <= 32) return detail::networkMedian<32>(first, n);
    return medianInPlace(first, last);
}

/// The median of v (medianInPlace of its range): reorders v.
template <class T>
double medianInPlace(std::vector<T>& v)
{
    return medianInPlace(v.data(), v.data() + v.size());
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
