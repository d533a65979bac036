// LeafTrilinear against OpenVDB's BoxSampler, the sampler it replaces: the same value, bit for bit, everywhere a
// ray-march sample can fall (inside one leaf, across leaf faces, edges and corners, in tiles, in the background,
// at negative coordinates), for float and Vec3s grids.
#include "galaxy/render/leaf_sampler.h"

#include <gtest/gtest.h>

#include <openvdb/tools/Interpolation.h>

#include <random>

using namespace galaxy;

namespace {

// Random values in a few leaves around the origin (negative coordinates included), an active tile of one value
// (an internal node's child slot that holds no leaf) and the background elsewhere.
template <typename GridT, typename MakeValue>
typename GridT::Ptr testGrid(MakeValue make)
{
    auto grid = GridT::create(make(-1));
    auto acc = grid->getAccessor();
    for (int x = -12; x < 12; ++x)
        for (int y = -12; y < 12; ++y)
            for (int z = -12; z < 4; ++z)
                if ((x + 2 * y + 3 * z) % 5) acc.setValue(openvdb::Coord(x, y, z), make((x * 131 + y * 71 + z * 29) & 255));
    grid->tree().addTile(/*level=*/2, openvdb::Coord(128, 0, 0), make(300), /*active=*/true); // 128^3 voxels
    return grid;
}

template <typename GridT>
void expectSameAsBoxSampler(const GridT& grid)
{
    LeafTrilinear<GridT> mine(grid);
    auto acc = grid.getConstAccessor();
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> near(-20.0, 20.0), tile(120.0, 150.0);
    int checked = 0;
    for (int k = 0; k < 20000; ++k) {
        openvdb::Vec3d p(near(rng), near(rng), near(rng));
        if (k % 4 == 1) p = openvdb::Vec3d(tile(rng), near(rng) + 20.0, near(rng) + 20.0); // the tile and its border
        if (k % 4 == 2) p = openvdb::Vec3d(std::round(p.x()) - 0.5, p.y(), std::round(p.z())); // leaf faces and lattice points
        const auto expected = openvdb::tools::BoxSampler::sample(acc, p);
        const auto got = mine(p);
        ASSERT_EQ(got, expected) << "at " << p;
        ++checked;
    }
    EXPECT_EQ(checked, 20000);
}

} // namespace

TEST(LeafTrilinear, FloatGridMatchesBoxSamplerBitForBit)
{
    const auto grid = testGrid<openvdb::FloatGrid>([](int v) { return 0.01f * float(v) + 0.125f; });
    expectSameAsBoxSampler(*grid);
}

TEST(LeafTrilinear, Vec3GridMatchesBoxSamplerBitForBit)
{
    const auto grid = testGrid<openvdb::Vec3SGrid>([](int v) { return openvdb::Vec3s(0.01f * v, 1.0f - 0.003f * v, 0.5f + 0.007f * v); });
    expectSameAsBoxSampler(*grid);
}

TEST(LeafTrilinear, SamplesOfAnEmptyGridAreItsBackground)
{
    const auto grid = openvdb::FloatGrid::create(0.25f);
    LeafTrilinear<openvdb::FloatGrid> s(*grid);
    EXPECT_EQ(s(openvdb::Vec3d(0.3, -7.9, 1e4)), 0.25f);
    EXPECT_EQ(s(openvdb::Vec3d(-1e6, 3.5, 0.0)), 0.25f);
}
