#pragma once
// Linear least squares with a few unknowns: the normal equations accumulated row by row and solved by Gaussian
// elimination with partial pivoting. For the pre-processing's small fits (a ring's harmonics, a star's background
// under its halo), a handful of unknowns over some thousands of samples, where the normal equations are well
// conditioned; the project's libraries offer no dense solver beyond glm's 4 x 4 inverse.
//
//   galaxy::LeastSquares<3> fit;                       // v = a + b x + c y
//   for (...) fit.add({1.0, x, y}, v);                  // one row per sample (optionally weighted)
//   std::array<double, 3> abc;
//   if (!fit.solve(abc)) { /* degenerate: too few samples or collinear */ }
#include <array>
#include <cmath>
#include <cstddef>
#include <utility>

namespace galaxy {

template <std::size_t K> class LeastSquares {
public:
    /// One sample: its basis values (the design matrix's row), its value and its weight.
    void add(const std::array<double, K>& row, double value, double weight = 1.0)
    {
        addRow(row, weight);
        addValue(row, value, weight);
    }

    /// add() in two halves, for fits that share their rows and differ in their values (a ring's harmonics at
    /// every sample angle): the normal matrix of the rows once, copied, then each row's value, in the same order
    /// (the same sums as add(), to the bit).
    void addRow(const std::array<double, K>& row, double weight = 1.0)
    {
        // The normal matrix is symmetric: its upper triangle accumulated, mirrored when solved. Unrolled: a
        // halo fit adds each of thousands of pixels four times, and a loop's rolled inner bound (j from i) kept
        // the sums in memory.
#pragma GCC unroll 8
        for (std::size_t i = 0; i < K; ++i)
#pragma GCC unroll 8
            for (std::size_t j = i; j < K; ++j) a_[i][j] += weight * row[i] * row[j];
        ++rows_;
    }
    void addValue(const std::array<double, K>& row, double value, double weight = 1.0)
    {
#pragma GCC unroll 8
        for (std::size_t i = 0; i < K; ++i) b_[i] += weight * row[i] * value;
    }

    std::size_t rows() const { return rows_; }

    /// The coefficients; false (x untouched) when a pivot falls below `tolerance` times the samples' count (the
    /// basis is degenerate over the samples).
    bool solve(std::array<double, K>& x, double tolerance = 1e-12) const
    {
        std::array<std::array<double, K + 1>, K> m{};
        for (std::size_t i = 0; i < K; ++i) {
            for (std::size_t j = 0; j < K; ++j) m[i][j] = j >= i ? a_[i][j] : a_[j][i];
            m[i][K] = b_[i];
        }
        for (std::size_t c = 0; c < K; ++c) {
            std::size_t piv = c;
            for (std::size_t r = c + 1; r < K; ++r)
                if (std::abs(m[r][c]) > std::abs(m[piv][c])) piv = r;
            if (!(std::abs(m[piv][c]) > tolerance * double(rows_))) return false;
            std::swap(m[c], m[piv]);
            for (std::size_t r = 0; r < K; ++r) {
                if (r == c) continue;
                const double f = m[r][c] / m[c][c];
                for (std::size_t j = c; j <= K; ++j) m[r][j] -= f * m[c][j];
            }
        }
        for (std::size_t i = 0; i < K; ++i) x[i] = m[i][K] / m[i][i];
        return true;
    }

private:
    std::array<std::array<double, K>, K> a_{};
    std::array<double, K> b_{};
    std::size_t rows_ = 0;
};

} // namespace galaxy
