#pragma once
// Trilinear samples of an OpenVDB grid, bit for bit openvdb::tools::BoxSampler::sample's, that read the eight values
// straight from one leaf's buffer when the 2 x 2 x 2 stencil lies inside it (7 of 8 positions along each axis, so
// about two samples in three) and go through the accessor otherwise. Why our own: BoxSampler asks the tree's
// accessor for each of the eight values, and on the reference ray-marcher's profile (M81, 1024^2 perspective) those
// lookups were 40% of the render; NanoVDB's ReadAccessor and sampler cost the same per value (measured: 37%) and need
// a second copy of the grids. The interpolation is BoxSampler's own (trilinearInterpolation), so images are unchanged.
//
//   galaxy::LeafTrilinear<openvdb::FloatGrid> density(*grid);  // one per thread (it holds an accessor)
//   float k = density(indexPoint);
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>

namespace galaxy {

template <typename GridT>
class LeafTrilinear {
public:
    using ValueT = typename GridT::ValueType;
    using LeafT = typename GridT::TreeType::LeafNodeType;
    static_assert(LeafT::LOG2DIM == 3, "the offsets below are those of 8^3 leaves");

    explicit LeafTrilinear(const GridT& grid) : mAcc(grid.getConstAccessor()) {}

    /// The trilinear value at index-space point p.
    ValueT operator()(const openvdb::Vec3d& p)
    {
        const openvdb::Vec3i i = openvdb::tools::local_util::floorVec3(p);
        return (*this)(i, p - i);
    }

    /// The same, given p's cell i = floor(p) and its weights uvw = p - i (grids that share a transform share them).
    ValueT operator()(const openvdb::Vec3i& i, const openvdb::Vec3d& uvw)
    {
        const int x = i.x() & 7, y = i.y() & 7, z = i.z() & 7;
        ValueT d[2][2][2];
        if (x < 7 && y < 7 && z < 7) { // the stencil in one leaf
            const Block& b = block(i.x() & ~7, i.y() & ~7, i.z() & ~7);
            if (!b.data) return b.value; // a tile or the background: eight equal values interpolate to it exactly
            const ValueT* v = b.data;
            const int n = (x << 6) | (y << 3) | z; // LeafNode::coordToOffset; +1 along z, +8 along y, +64 along x
            d[0][0][0] = v[n], d[0][0][1] = v[n + 1], d[0][1][0] = v[n + 8], d[0][1][1] = v[n + 9];
            d[1][0][0] = v[n + 64], d[1][0][1] = v[n + 65], d[1][1][0] = v[n + 72], d[1][1][1] = v[n + 73];
        } else { // across leaves: each value from its own block
            for (int a = 0; a < 2; ++a)
                for (int b = 0; b < 2; ++b)
                    for (int c = 0; c < 2; ++c) d[a][b][c] = value(i.x() + a, i.y() + b, i.z() + c);
        }
        return openvdb::tools::BoxSampler::trilinearInterpolation(d, uvw);
    }

private:
    // An 8^3 block of index space: its leaf's values, or (no leaf) the one value the tree has there.
    struct Block {
        openvdb::Coord origin = openvdb::Coord::max();
        const ValueT* data = nullptr; ///< the leaf's values (null: no leaf)
        ValueT value = openvdb::zeroVal<ValueT>();
    };

    // The block at a leaf origin, from a small direct-mapped cache (a ray crosses a few blocks at a time).
    const Block& block(int ox, int oy, int oz)
    {
        const openvdb::Coord o(ox, oy, oz);
        Block& b = mCache[size_t(((ox >> 3) * 73856093) ^ ((oy >> 3) * 19349663) ^ ((oz >> 3) * 83492791)) & (kCache - 1)];
        if (b.origin != o) {
            b.origin = o;
            const LeafT* leaf = mAcc.probeConstLeaf(o);
            b.data = leaf ? leaf->buffer().data() : nullptr;
            if (!leaf) b.value = mAcc.getValue(o);
        }
        return b;
    }

    ValueT value(int x, int y, int z)
    {
        const Block& b = block(x & ~7, y & ~7, z & ~7);
        return b.data ? b.data[((x & 7) << 6) | ((y & 7) << 3) | (z & 7)] : b.value;
    }

    static constexpr size_t kCache = 16;
    typename GridT::ConstAccessor mAcc;
    Block mCache[kCache];
};

} // namespace galaxy
