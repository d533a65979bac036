// The synthetic galaxy: deterministic, sparse, and exact in its face-on column integrals (MODEL.md §8).
#include "galaxy/core/error.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"

#include <gtest/gtest.h>

#include <algorithm>

using namespace galaxy;

namespace {
const PTableOptions& smallTable()
{
    static PTableOptions t = [] {
        PTableOptions o;
        o.entries = 21;
        o.photons = 5000;
        return o;
    }();
    return t;
}
SynthResult make(std::uint64_t seed, int res = 64)
{
    SynthOptions o;
    o.seed = seed;
    o.resolution = res;
    return synthesizeGalaxy(o, smallTable());
}
} // namespace

TEST(Synth, SameSeedGivesIdenticalGrids)
{
    const SynthResult a = make(5), b = make(5);
    ASSERT_EQ(a.volume.density->activeVoxelCount(), b.volume.density->activeVoxelCount());
    for (auto it = a.volume.density->cbeginValueOn(); it; ++it)
        ASSERT_EQ(*it, b.volume.density->tree().getValue(it.getCoord()));
    for (auto it = a.volume.illumination->cbeginValueOn(); it; ++it)
        ASSERT_EQ(*it, b.volume.illumination->tree().getValue(it.getCoord()));
}

TEST(Synth, DifferentSeedsGiveDifferentNoise)
{
    const SynthResult a = make(5), b = make(6);
    int differ = 0;
    for (auto it = a.volume.density->cbeginValueOn(); it; ++it)
        differ += *it != b.volume.density->tree().getValue(it.getCoord());
    EXPECT_GT(differ, 1000);
}

TEST(Synth, ColumnOpticalDepthEqualsTheFaceOnMap)
{
    const SynthResult g = make(3);
    const int N = g.nx, NZ = N / 4;
    const double l = g.volume.voxelSize();
    auto acc = g.volume.density->getConstAccessor();
    const float Dmax = *std::max_element(g.D.begin(), g.D.end());
    int checked = 0;
    for (int iy = 0; iy < N; iy += 2)
        for (int ix = 0; ix < N; ix += 2) {
            const double D = g.D[size_t(iy) * N + ix];
            if (D < 0.25 * Dmax) continue; // the 1e-4 sparsity cut trims faint columns' wings
            double sum = 0.0;
            for (int iz = -NZ / 2; iz < NZ / 2; ++iz) sum += acc.getValue({ix - N / 2, iy - N / 2, iz});
            EXPECT_NEAR(sum * l, D, 1e-3 * D) << ix << "," << iy;
            ++checked;
        }
    EXPECT_GT(checked, 20);
}

TEST(Synth, IsSparse)
{
    const SynthResult g = make(1, 128);
    const double box = 128.0 * 128.0 * 32.0;
    EXPECT_LT(g.volume.density->activeVoxelCount(), 0.5 * box);
    EXPECT_LT(g.volume.illumination->activeVoxelCount(), 0.8 * box);
    EXPECT_GT(g.volume.density->activeVoxelCount(), 0.02 * box);
}

TEST(Synth, FaceOnRenderIsBrightestAtTheBulge)
{
    const SynthResult g = make(2);
    CameraSpec s;
    s.width = s.height = 32;
    const ImageRGB img = RayMarcher(g.volume).render(Camera(s, activeWorldBounds(g.volume)));
    const float centre = img.pixel(16, 16)[1], edge = img.pixel(1, 16)[1];
    EXPECT_GT(centre, 10.0f * edge);
    for (float v : img.data) EXPECT_TRUE(std::isfinite(v) && v >= 0.0f);
}

TEST(Synth, RefusesBadOptions)
{
    SynthOptions o;
    o.resolution = 10;
    EXPECT_THROW(synthesizeGalaxy(o, smallTable()), InputError);
    o.resolution = 64;
    o.albedo = 0.0;
    EXPECT_THROW(synthesizeGalaxy(o, smallTable()), InputError);
}
