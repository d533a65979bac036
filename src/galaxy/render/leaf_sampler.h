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
        if (mCache[mLast].origin == o) return mCache[mLast]; // consecutive samples of a ray mostly stay in one leaf
        const size_t slot = size_t(((ox >> 3) * 73856093) ^ ((oy >> 3) * 19349663) ^ ((oz >> 3) * 83492791)) & (kCache - 1);
        Block& b = mCache[slot];
        if (b.origin != o) {
            b.origin = o;
            const LeafT* leaf = mAcc.probeConstLeaf(o);
            b.data = leaf ? leaf->buffer().data() : nullptr;
            if (!leaf) b.value = mAcc.getValue(o);
        }
        mLast = slot;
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
    size_t mLast = 0; ///< the slot of the last block asked for
};

} // namespace galaxy

namespace galaxy {

/// The star-colour plane (GalaxyVolume::star_color_plane) copied into a dense array over its active (x, y) box, read
/// with the trilinear weights of a sample at index z = 0: bit for bit BoxSampler's value there (its z lerp has
/// weight 0, then y, then x, in the same arithmetic), without the tree. Why: through LeafTrilinear the plane's
/// lookup was 0.6 of 3.7 s of an M81 domemaster frame; the array is 12 bytes per column (M81: 0.8 MB).
class PlaneBilinear {
public:
    explicit PlaneBilinear(const openvdb::Vec3SGrid& plane) : mBackground(plane.background())
    {
        const openvdb::CoordBBox b = plane.evalActiveVoxelBoundingBox();
        if (plane.empty()) return;
        mI0 = b.min().x(), mJ0 = b.min().y(), mW = b.dim().x(), mH = b.dim().y();
        mValues.resize(size_t(mW) * size_t(mH));
        auto acc = plane.getConstAccessor();
        for (int i = 0; i < mW; ++i)
            for (int j = 0; j < mH; ++j) mValues[size_t(i) * mH + j] = acc.getValue(openvdb::Coord(mI0 + i, mJ0 + j, 0));
    }

    /// The value at index (cell.x + uvw.x, cell.y + uvw.y, 0).
    openvdb::Vec3s operator()(const openvdb::Vec3i& cell, const openvdb::Vec3d& uvw) const
    {
        const int i = cell.x() - mI0, j = cell.y() - mJ0;
        openvdb::Vec3s d00, d01, d10, d11; // [x][y]
        if (i >= 0 && j >= 0 && i + 1 < mW && j + 1 < mH) {
            const openvdb::Vec3s* p = &mValues[size_t(i) * mH + j];
            d00 = p[0], d01 = p[1], d10 = p[mH], d11 = p[mH + 1];
        } else {
            d00 = at(i, j), d01 = at(i, j + 1), d10 = at(i + 1, j), d11 = at(i + 1, j + 1);
        }
        return lerp(lerp(d00, d01, uvw.y()), lerp(d10, d11, uvw.y()), uvw.x());
    }

private:
    openvdb::Vec3s at(int i, int j) const
    {
        return i >= 0 && j >= 0 && i < mW && j < mH ? mValues[size_t(i) * mH + j] : mBackground;
    }
    // BoxSampler's _interpolate for Vec3s: a + Vec3s((b - a) * double weight).
    static openvdb::Vec3s lerp(const openvdb::Vec3s& a, const openvdb::Vec3s& b, double w)
    {
        return a + openvdb::Vec3s((b - a) * w);
    }

    openvdb::Vec3s mBackground;
    int mI0 = 0, mJ0 = 0, mW = 0, mH = 0;
    std::vector<openvdb::Vec3s> mValues; ///< x slowest, y fastest
};

} // namespace galaxy
