// The small least-squares solver (galaxy/core/least_squares.h) against exact solutions: a plane and a ring's
// harmonics with known coefficients, a degenerate basis, and the normal matrix shared by fits with the same rows.
#include "galaxy/core/least_squares.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

using galaxy::LeastSquares;

TEST(LeastSquares, RecoversAPlaneExactlyAndIgnoresWhatIsOrthogonalToIt)
{
    LeastSquares<3> exact, noisy;
    // v = 2 - 0.5 x + 3 y on a 5 x 4 grid; the noisy one adds a saddle 0.1 (x - 2)(y - 1.5), which on the grid is
    // orthogonal to 1, x - 2 and y - 1.5 (its sums against each vanish by the grid's symmetry): the least-squares
    // plane is the same plane.
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 5; ++x) {
            const double v = 2.0 - 0.5 * x + 3.0 * y;
            exact.add({1.0, double(x), double(y)}, v);
            noisy.add({1.0, double(x) - 2.0, double(y) - 1.5}, v + 0.1 * (x - 2.0) * (y - 1.5));
        }
    std::array<double, 3> c{}, d{};
    ASSERT_TRUE(exact.solve(c));
    EXPECT_NEAR(c[0], 2.0, 1e-12);
    EXPECT_NEAR(c[1], -0.5, 1e-12);
    EXPECT_NEAR(c[2], 3.0, 1e-12);
    EXPECT_EQ(exact.rows(), 20u);
    ASSERT_TRUE(noisy.solve(d));
    // About the grid's centre (x - 2, y - 1.5) the intercept is the plane's value there, 2 - 1 + 4.5 = 5.5.
    EXPECT_NEAR(d[0], 5.5, 1e-12);
    EXPECT_NEAR(d[1], -0.5, 1e-12);
    EXPECT_NEAR(d[2], 3.0, 1e-12);
}

TEST(LeastSquares, ADegenerateBasisIsRefused)
{
    LeastSquares<2> fit; // x and 2x: collinear columns
    for (int k = 0; k < 10; ++k) fit.add({double(k), 2.0 * k}, double(k));
    std::array<double, 2> x{7.0, 7.0};
    EXPECT_FALSE(fit.solve(x));
    EXPECT_EQ(x[0], 7.0); // untouched
    LeastSquares<1> empty;
    std::array<double, 1> y{};
    EXPECT_FALSE(empty.solve(y));
}

TEST(LeastSquares, SharedRowsGiveTheSameFitToTheBitAndTheRingsHarmonics)
{
    // A ring of 64 samples of v(t) = 1.5 + 0.2 cos t - 0.1 sin t + 0.3 cos 2t + 0.05 sin 2t: the fit returns the
    // harmonics exactly; the rows' normal matrix computed once, copied and fed the values (addRow / addValue, as the
    // symmetry cue does for every ring with all its samples) gives add()'s result to the last bit.
    constexpr int n = 64;
    std::vector<std::array<double, 5>> basis(n);
    LeastSquares<5> rows;
    for (int s = 0; s < n; ++s) {
        const double t = 2.0 * M_PI * (s + 0.5) / n;
        basis[size_t(s)] = {1.0, std::cos(t), std::sin(t), std::cos(2.0 * t), std::sin(2.0 * t)};
        rows.addRow(basis[size_t(s)]);
    }
    const std::array<double, 5> truth{1.5, 0.2, -0.1, 0.3, 0.05};
    for (double scale : {1.0, 1e-3, 37.0}) {
        LeastSquares<5> whole, shared = rows;
        for (int s = 0; s < n; ++s) {
            double v = 0.0;
            for (size_t k = 0; k < 5; ++k) v += scale * truth[k] * basis[size_t(s)][k];
            v += scale * 0.01 * std::cos(5.0 * 2.0 * M_PI * (s + 0.5) / n); // an m = 5 term: orthogonal, fits to 0
            whole.add(basis[size_t(s)], v);
            shared.addValue(basis[size_t(s)], v);
        }
        std::array<double, 5> a{}, b{};
        ASSERT_TRUE(whole.solve(a));
        ASSERT_TRUE(shared.solve(b));
        for (size_t k = 0; k < 5; ++k) {
            EXPECT_NEAR(a[k], scale * truth[k], 1e-12 * scale) << k;
            EXPECT_EQ(a[k], b[k]) << "scale " << scale << ", coefficient " << k;
        }
        EXPECT_EQ(shared.rows(), size_t(n));
    }
}
