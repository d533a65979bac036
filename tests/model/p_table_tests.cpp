// The Monte-Carlo scattering table against the known answers of MODEL.md §6.
#include "galaxy/core/error.h"
#include "galaxy/model/p_table.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace galaxy;

namespace {
PTableResult run(double albedo, double tauMax, int entries, std::int64_t photons, std::uint64_t seed = 1)
{
    PTableOptions o;
    o.albedo = albedo;
    o.tau_max = tauMax;
    o.entries = entries;
    o.photons = photons;
    o.seed = seed;
    return computePTable(o);
}
} // namespace

TEST(PTable, DirectTransmissionMatchesClosedForm)
{
    const auto r = run(0.6, 10.0, 11, 200000);
    for (int i = 0; i < 11; ++i) {
        const double x = r.table.tauAt(i) / 0.6;
        const double T = sphereDirectTransmission(x);
        const double sigma = std::sqrt(std::max(T * (1 - T), 1e-12) / 200000.0);
        EXPECT_NEAR(r.t_dir[i], T, 4.0 * sigma + 1e-12) << "tau " << r.table.tauAt(i);
    }
}

TEST(PTable, ClosedFormLimits)
{
    EXPECT_DOUBLE_EQ(sphereDirectTransmission(0.0), 1.0);
    EXPECT_NEAR(sphereDirectTransmission(1e-5), 1.0 - 2e-5 / 3.0 + 1e-10 / 4.0, 1e-14);
    EXPECT_NEAR(sphereDirectTransmission(100.0), 2.0 / 1e4, 1e-12);
    // Both sides of the series switch against the closed form in long double.
    for (long double x : {0.00999L, 0.01001L, 0.005L, 0.02L}) {
        const long double exact = 2.0L / (x * x) * (1.0L - (1.0L + x) * std::exp(-x));
        EXPECT_NEAR(sphereDirectTransmission(double(x)), double(exact), 1e-11) << double(x);
    }
}

TEST(PTable, ScatteredPlusDirectIsOneAtUnitAlbedo)
{
    const std::int64_t N = 100000;
    const auto r = run(1.0, 10.0, 11, N);
    for (int i = 1; i < 11; ++i) {
        const double T = sphereDirectTransmission(r.table.tauAt(i));
        const double sigma = std::sqrt(T * (1 - T) / N);
        EXPECT_NEAR(r.table.P[i] + T, 1.0, 4.0 * sigma) << "tau " << r.table.tauAt(i);
    }
}

TEST(PTable, SlopeIsTwoThirdsAsTauVanishes)
{
    // Cauchy: mean chord 2l/3, so P(tau) -> (2/3) tau for any albedo.
    for (double a : {0.3, 0.6, 1.0}) {
        const auto r = run(a, 0.005, 2, 2000000, 7);
        EXPECT_NEAR(r.table.P[1] / 0.005, 2.0 / 3.0, 0.04 * 2.0 / 3.0) << "albedo " << a;
    }
}

TEST(PTable, StaysWithinItsBounds)
{
    const std::int64_t N = 50000;
    for (double a : {1e-3, 0.6, 1.0}) {
        const auto r = run(a, 10.0, 21, N);
        EXPECT_EQ(r.table.P[0], 0.0f);
        for (int i = 0; i < 21; ++i) {
            const double upper = a * (1.0 - sphereDirectTransmission(r.table.tauAt(i) / a));
            EXPECT_GE(r.table.P[i], 0.0f);
            EXPECT_LE(r.table.P[i], upper + 4.0 * r.p_sigma[i]) << "albedo " << a << " tau " << r.table.tauAt(i);
        }
    }
}

TEST(PTable, ErrorFallsAsInverseSqrtOfPhotons)
{
    const int E = 11;
    const auto ref = run(0.6, 10.0, E, 1000000, 99);
    auto rms = [&](std::int64_t n) {
        double s = 0.0;
        int count = 0;
        for (std::uint64_t seed = 1; seed <= 4; ++seed) {
            const auto r = run(0.6, 10.0, E, n, seed);
            for (int i = 1; i < E; ++i, ++count) s += std::pow(r.table.P[i] - ref.table.P[i], 2);
        }
        return std::sqrt(s / count);
    };
    const double coarse = rms(2000), fine = rms(32000);
    const double ratio = coarse / fine; // 1/sqrt(N): expect sqrt(16) = 4
    RecordProperty("error_ratio_16x_photons", std::to_string(ratio));
    EXPECT_GT(ratio, 2.8);
    EXPECT_LT(ratio, 5.7);
}

TEST(PTable, IsDeterministicForASeed)
{
    const auto a = run(0.6, 10.0, 9, 5000, 3), b = run(0.6, 10.0, 9, 5000, 3), c = run(0.6, 10.0, 9, 5000, 4);
    EXPECT_EQ(a.table.P, b.table.P);
    EXPECT_NE(a.table.P, c.table.P);
}

TEST(PTable, LookupInterpolatesLinearlyAndClamps)
{
    PTable t;
    t.tau_max = 2.0;
    t.P = {0.0f, 0.4f, 0.6f};
    EXPECT_DOUBLE_EQ(t.lookup(0.5), 0.2f);
    EXPECT_NEAR(t.lookup(1.5), 0.5, 1e-7);
    EXPECT_NEAR(t.lookup(7.0), 0.6, 1e-7);
    EXPECT_DOUBLE_EQ(t.lookup(-1.0), 0.0);
}

TEST(PTable, RefusesInvalidOptions)
{
    EXPECT_THROW(run(0.0, 10.0, 11, 10), InputError);
    EXPECT_THROW(run(-0.5, 10.0, 11, 10), InputError);
    EXPECT_THROW(run(1.01, 10.0, 11, 10), InputError);
    EXPECT_THROW(run(0.6, 10.0, 1, 10), InputError);
    EXPECT_THROW(run(0.6, 10.0, 11, 0), InputError);
    EXPECT_THROW(run(0.6, -1.0, 11, 10), InputError);
}

// The stored default table is the experiment's: rerun it and compare every count; on a difference, print the list
// that src/galaxy/model/p_table_default.inc must hold.
TEST(PTable, DefaultTableIsTheExperiments)
{
    const PTableResult mc = computePTableMonteCarlo(PTableOptions{});
    const PTableResult stored = computePTable(PTableOptions{});
    std::string list;
    for (const PhotonCounts& c : mc.counts) list += "{" + std::to_string(c.scattered) + ", " + std::to_string(c.direct) + "},\n";
    ASSERT_EQ(stored.counts, mc.counts) << "p_table_default.inc should be:\n" << list;
    for (size_t e = 0; e < mc.table.P.size(); ++e) {
        EXPECT_EQ(stored.table.P[e], mc.table.P[e]);
        EXPECT_EQ(stored.t_dir[e], mc.t_dir[e]);
        EXPECT_EQ(stored.p_sigma[e], mc.p_sigma[e]);
    }
}
