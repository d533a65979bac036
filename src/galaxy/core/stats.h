#pragma once
// Order statistics: the library's one median and one quantile (std::nth_element, O(n)).
//
//   const double m = galaxy::median(values);          // takes a copy
//   const double w = galaxy::medianInPlace(window);   // reorders `window` (no copy: filters' inner loops)
//   const double p99 = galaxy::quantile(values, 0.99); // takes a copy, leaves out NaN and infinities
//   const double r = galaxy::orderStatistic(values, k); // the k-th smallest (the others build on it)
#include <algorithm>
#include <cmath>
#include <cstddef>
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
