// The generic shape (MODEL.md §8): see shape.h for the geometry and the profiles.
#include "galaxy/recon/shape.h"

#include "galaxy/core/error.h"
#include "galaxy/core/format.h"
#include "galaxy/core/memory.h"
#include "galaxy/model/noise.h"
#include "galaxy/image/filters.h"
#include "galaxy/recon/recon_limits.h"

#include <openvdb/tools/Dense.h>
#include <tbb/parallel_for.h>

#include <glm/gtc/noise.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

namespace galaxy {
namespace {


// Texel centre in kpc (x right, y up), the map centre at the origin.
glm::dvec2 texelCentre(int i, int j, int n, double l)
{
    return {(i + 0.5 - 0.5 * n) * l, (0.5 * n - j - 0.5) * l};
}

double zCentre(int k, int nz, double l) { return (k - nz / 2 + 0.5) * l; }

// 1 below `cutoff` scale heights, 0 beyond cutoff + 1, smoothstep between (u = |z| / h).
double cutoffTaper(double u, double cutoff)
{
    const double t = std::clamp(u - cutoff, 0.0, 1.0);
    return 1.0 - t * t * (3.0 - 2.0 * t);
}

void checkMaps(const FaceOnMaps& m)
{
    const size_t nn = size_t(m.n) * m.n;
    if (m.n < 2) throw InputError("face-on maps need at least 2 x 2 texels");
    if (m.D.size() != nn || m.S.size() != nn) throw InputError("face-on maps D and S must hold n x n texels");
    if (!m.B.empty() && m.B.size() != nn) throw InputError("the bulge map must hold n x n texels");
    if (!m.C.empty() && m.C.size() != nn) throw InputError("the compact-source map must hold n x n texels");
    if (!m.F.empty() && m.F.size() != nn) throw InputError("the thin-dust fraction map must hold n x n texels");
    for (size_t t = 0; t < nn; ++t) {
        if (!(m.D[t] >= 0.0f) || !std::isfinite(m.D[t])) throw InputError("dust map values must be finite and >= 0");
        if (!(m.S[t] >= 0.0f) || !std::isfinite(m.S[t])) throw InputError("star map values must be finite and >= 0");
    }
}

void checkOptions(const ShapeOptions& o)
{
    for (double v : {o.radius_kpc, o.dust_height_kpc, o.star_height_kpc, o.bulge_flattening, o.noise_scale_kpc})
        if (!(v > 0.0) || !std::isfinite(v)) throw InputError("shape lengths and the bulge flattening must be positive");
    if (!(o.dust_noise >= 0.0 && o.dust_noise < 1.0) || !(o.star_noise >= 0.0 && o.star_noise < 1.0))
        throw InputError("noise amplitudes must be in [0, 1)");
    if (o.depth < 0 || o.depth % 2 != 0 || o.depth > kMaxShapeDepth)
        throw InputError("depth must be an even number of voxels, at most " + std::to_string(kMaxShapeDepth) + " (0: automatic)");
    if (!(o.active_fraction >= 0.0 && o.active_fraction < 1.0)) throw InputError("active fraction must be in [0, 1)");
    if (!(o.cutoff > 0.0) || !std::isfinite(o.cutoff)) throw InputError("the profiles' cutoff must be a positive number of scale heights");
    if (!(o.thin_height_voxels > 0.0) || !std::isfinite(o.thin_height_voxels)) throw InputError("the small-scale layer's height must be positive");
}

} // namespace

DiskProfile fitDiskProfile(const std::vector<float>& S, int n, double inner, double outer)
{
    DiskProfile d;
    const int rings = n / 2;
    std::vector<std::vector<float>> ring(static_cast<size_t>(rings));
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const int r = int(glm::length(texelCentre(i, j, n, 1.0)));
            if (r < rings) ring[size_t(r)].push_back(S[size_t(j) * n + i]);
        }
    d.ring.assign(size_t(rings), 0.0);
    for (int r = 0; r < rings; ++r)
        if (!ring[size_t(r)].empty()) d.ring[size_t(r)] = medianInPlace(ring[size_t(r)]);
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int cnt = 0;
    for (int r = int(inner * rings); r <= int(outer * rings) && r < rings; ++r) {
        if (!(d.ring[size_t(r)] > 0.0)) continue;
        const double x = r + 0.5, y = std::log(d.ring[size_t(r)]);
        sx += x; sy += y; sxx += x * x; sxy += x * y;
        ++cnt;
    }
    if (cnt < 3) return d;
    const double det = cnt * sxx - sx * sx;
    if (!(std::abs(det) > 0.0)) return d;
    const double slope = (cnt * sxy - sx * sy) / det;
    if (!(slope < 0.0)) return d; // not a declining disk
    d.ok = true;
    d.scale_texels = -1.0 / slope;
    d.intercept = (sy - slope * sx) / cnt;
    return d;
}

void estimateBulge(FaceOnMaps& maps, const ShapeOptions& opt)
{
    const int n = maps.n;
    maps.B.assign(size_t(n) * n, 0.0f);
    maps.bulge_radius_kpc = 0.0;
    if (!opt.bulge) return;
    const double l = shapeVoxelSize(n, opt), R = opt.radius_kpc;
    const int rings = n / 2;
    const DiskProfile dp = fitDiskProfile(maps.S, n);
    if (!dp.ok) return;
    const std::vector<double>& prof = dp.ring;
    const auto disk = [&](double r_kpc) { return dp.at(r_kpc / l); };
    std::vector<double> excess(rings, 0.0);
    for (int r = 0; r < rings; ++r) excess[r] = prof[r] - disk((r + 0.5) * l);
    // A bulge only where the centre stands clearly above the disk; it ends where the excess fades.
    if (!(excess[0] > 0.2 * prof[0])) return;
    int rb = 0;
    const int rmax = std::max(1, int(0.3 * R / l));
    while (rb + 1 < std::min(rings, rmax) && excess[rb + 1] > 0.05 * excess[0]) ++rb;
    maps.bulge_radius_kpc = (rb + 1.0) * l;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const double rr = glm::length(texelCentre(i, j, n, l)) / l - 0.5;
            if (rr >= rb + 1) continue;
            // Linear interpolation of the excess between ring centres, tapered to 0 at r_b.
            const double u = std::clamp(rr, 0.0, double(rb));
            const int r0 = std::min(int(u), rb), r1 = std::min(r0 + 1, rb);
            double e = excess[r0] + (excess[r1] - excess[r0]) * (u - r0);
            e *= std::clamp((rb + 1 - rr), 0.0, 1.0);
            const size_t t = size_t(j) * n + i;
            maps.B[t] = float(std::clamp(e, 0.0, double(maps.S[t])));
        }
}

void estimateCompact(FaceOnMaps& maps, const ShapeOptions& opt)
{
    maps.C.clear();
    if (opt.compact_radius <= 0) return;
    const int n = maps.n;
    std::vector<float> disk(size_t(n) * n);
    for (size_t t = 0; t < disk.size(); ++t) disk[t] = std::max(0.0f, maps.S[t] - (maps.B.empty() ? 0.0f : maps.B[t]));
    const std::vector<float> med = medianFilter(disk, n, n, opt.compact_radius);
    maps.C.assign(disk.size(), 0.0f);
    for (size_t t = 0; t < disk.size(); ++t)
        if (std::isfinite(med[t])) maps.C[t] = disk[t] - std::max(0.0f, med[t]); // signed: knots > 0, gaps < 0
}

void splitDust(FaceOnMaps& maps, const ShapeOptions& opt)
{
    const int n = maps.n, r = std::max(1, opt.dust_smooth_radius);
    const std::vector<float> smooth = boxBlur(boxBlur(maps.D, n, n, r), n, n, r);
    maps.F.assign(maps.D.size(), 0.0f);
    for (size_t t = 0; t < maps.D.size(); ++t)
        if (maps.D[t] > 0.0f && std::isfinite(smooth[t])) maps.F[t] = float(std::clamp(1.0 - double(smooth[t]) / maps.D[t], -1.0, 1.0));
}

int shapeDepth(int n, const FaceOnMaps& maps, const ShapeOptions& opt)
{
    if (opt.depth > 0) return opt.depth;
    const double l = shapeVoxelSize(n, opt);
    const double reach = opt.cutoff + 1.0; // the profiles are 0 beyond this many scale heights
    const double half = std::max({std::min(5.0, reach) * opt.star_height_kpc, std::min(5.0, reach) * opt.dust_height_kpc,
                                  opt.bulge_flattening * maps.bulge_radius_kpc + opt.star_height_kpc});
    // In double: a huge height would overflow int to a thin grid; refused before anything is allocated.
    const double K = std::max(2.0, std::ceil(half / l));
    if (!(K <= kMaxShapeDepth / 2))
        throw InputError("the disk's automatic depth would be " + formatNumber(2 * K) + " voxels (its profiles reach " +
                         formatNumber(half) + " kpc from the mid-plane, on voxels of " + formatNumber(l) + " kpc), more than " +
                         std::to_string(kMaxShapeDepth) + "; give a larger --thickness-ratio or a --depth");
    return 2 * int(K);
}

namespace {

// A multiplicative noise field 1 + amp fbm(q / noise_scale + offset), at least 0.05. The noise is smooth on the
// voxel scale, so where the voxels are finer than noise_scale / 8 (finer than the highest octave's features by 2)
// it is evaluated once on a lattice of that spacing and interpolated trilinearly; directly elsewhere.
class NoiseField {
public:
    NoiseField(const ShapeOptions& opt, const glm::vec3& offset, double amp, double halfXY_voxels, double halfZ_voxels, double l)
        : mScale(opt.noise_scale_kpc), mOffset(offset), mAmp(amp), mSp(opt.noise_scale_kpc / 8.0)
    {
        if (!(l < mSp)) return;
        mHalfXY = halfXY_voxels * l + mSp;
        mHalfZ = halfZ_voxels * l + mSp;
        mLx = int(std::ceil(2 * mHalfXY / mSp)) + 2;
        mLz = int(std::ceil(2 * mHalfZ / mSp)) + 2;
        mLattice.resize(size_t(mLx) * mLx * mLz);
        tbb::parallel_for(0, mLx, [&](int a) {
            for (int b = 0; b < mLx; ++b)
                for (int c = 0; c < mLz; ++c) {
                    const glm::vec3 q(float(-mHalfXY + a * mSp), float(-mHalfXY + b * mSp), float(-mHalfZ + c * mSp));
                    mLattice[(size_t(a) * mLx + b) * mLz + c] = float(direct(q));
                }
        });
    }

    double at(const glm::dvec3& q) const { return mLattice.empty() ? direct(glm::vec3(q)) : interpolated(q); }

private:
    double direct(const glm::vec3& q) const { return std::max(0.05, 1.0 + mAmp * fbm(q / float(mScale) + mOffset, 3)); }

    double interpolated(const glm::dvec3& q) const
    {
        const double u = (q.x + mHalfXY) / mSp, v = (q.y + mHalfXY) / mSp, w = (q.z + mHalfZ) / mSp;
        const int a = std::clamp(int(u), 0, mLx - 2), b = std::clamp(int(v), 0, mLx - 2), c = std::clamp(int(w), 0, mLz - 2);
        const double fu = u - a, fv = v - b, fw = w - c;
        const auto at = [&](int da, int db, int dc) { return double(mLattice[(size_t(a + da) * mLx + (b + db)) * mLz + (c + dc)]); };
        const auto lerp = [](double x, double y, double f) { return x + (y - x) * f; };
        return lerp(lerp(lerp(at(0, 0, 0), at(0, 0, 1), fw), lerp(at(0, 1, 0), at(0, 1, 1), fw), fv),
                    lerp(lerp(at(1, 0, 0), at(1, 0, 1), fw), lerp(at(1, 1, 0), at(1, 1, 1), fw), fv), fu);
    }

    double mScale;
    glm::vec3 mOffset;
    double mAmp, mSp;
    double mHalfXY = 0.0, mHalfZ = 0.0;
    int mLx = 0, mLz = 0;
    std::vector<float> mLattice;
};

// The vertical profiles of one column (unnormalised, with their sums): the dust disk (d), the star disk (s), the
// bulge spheroid (b) and the small-scale layer (t) that C and F share.
struct ColumnProfiles {
    std::vector<double> d, s, b, t;
    double sd = 0, ss = 0, sb = 0, st = 0;
};

void columnProfiles(const glm::dvec2& p, int nz, double l, double bulgeRadius, const ShapeOptions& opt, const NoiseField& dustNoise,
                    const NoiseField& starNoise, ColumnProfiles& g)
{
    g.d.assign(nz, 0.0), g.s.assign(nz, 0.0), g.b.assign(nz, 0.0), g.t.assign(nz, 0.0);
    g.sd = g.ss = g.sb = g.st = 0.0;
    const double r = glm::length(p);
    const double H = opt.bulge_flattening * std::sqrt(std::max(0.0, bulgeRadius * bulgeRadius - r * r));
    // The small-scale layer: as thick as its features are wide, about a texel.
    const double ht = std::min(opt.thin_height_voxels * l, opt.dust_height_kpc);
    for (int k = 0; k < nz; ++k) {
        const double z = zCentre(k, nz, l);
        const glm::dvec3 q(p.x, p.y, z);
        g.d[k] = std::exp(-std::abs(z) / opt.dust_height_kpc) * cutoffTaper(std::abs(z) / opt.dust_height_kpc, opt.cutoff) * dustNoise.at(q);
        g.s[k] = std::exp(-std::abs(z) / opt.star_height_kpc) * cutoffTaper(std::abs(z) / opt.star_height_kpc, opt.cutoff) * starNoise.at(q);
        g.b[k] = H > 0.0 ? std::sqrt(std::max(0.0, 1.0 - (z / H) * (z / H))) : 0.0;
        g.t[k] = std::exp(-std::abs(z) / ht) * cutoffTaper(std::abs(z) / ht, opt.cutoff);
        g.sd += g.d[k], g.ss += g.s[k], g.sb += g.b[k], g.st += g.t[k];
    }
    // A profile thinner than a voxel (a spheroid, or a layer cut off within half a voxel): its content in the two
    // mid-plane voxels.
    for (auto [v, sum] : {std::pair{&g.b, &g.sb}, {&g.d, &g.sd}, {&g.s, &g.ss}, {&g.t, &g.st}})
        if (!(*sum > 0.0)) {
            v->assign(nz, 0.0);
            (*v)[nz / 2 - 1] = (*v)[nz / 2] = 0.5;
            *sum = 1.0;
        }
}

// One column's w (per kpc, integrating to 1) and L_ill: the smooth part of the dust and stars in the thick profiles,
// the small-scale part (either sign) in the thin one; where a deficit would make a voxel negative it is cut at 0
// and the column renormalised, so the column integrals stay exact.
void fillColumn(const FaceOnMaps& maps, size_t t, const ColumnProfiles& g, double l, float* w, float* L)
{
    const int nz = int(g.d.size());
    const bool haveB = !maps.B.empty();
    const double Sd = haveB ? std::max(0.0, double(maps.S[t]) - maps.B[t]) : maps.S[t];
    const double Bt = haveB ? maps.B[t] : 0.0;
    const double Ct = maps.C.empty() ? 0.0 : std::clamp(double(maps.C[t]), -Sd, Sd);
    const double Ft = maps.F.empty() ? 0.0 : std::clamp(double(maps.F[t]), -1.0, 1.0);
    std::vector<double> wd(nz), ld(nz);
    double swd = 0, sld = 0;
    for (int k = 0; k < nz; ++k) {
        wd[k] = std::max(0.0, (1.0 - Ft) * g.d[k] / g.sd + Ft * g.t[k] / g.st);
        ld[k] = std::max(0.0, (Sd - Ct) * g.s[k] / g.ss + Ct * g.t[k] / g.st);
        swd += wd[k], sld += ld[k];
    }
    for (int k = 0; k < nz; ++k) {
        w[k] = float((swd > 0.0 ? wd[k] / swd : g.d[k] / g.sd) / l);
        L[k] = float((sld > 0.0 ? ld[k] * Sd / sld : Sd * g.s[k] / g.ss) + Bt * g.b[k] / g.sb);
    }
}

} // namespace

ShapeColumns buildColumns(const FaceOnMaps& maps, const ShapeOptions& opt)
{
    checkOptions(opt);
    checkMaps(maps);
    const int n = maps.n;
    ShapeColumns c;
    c.n = n;
    c.nz = shapeDepth(n, maps, opt);
    c.voxel_kpc = shapeVoxelSize(n, opt);
    const int nz = c.nz;
    const double l = c.voxel_kpc;
    // The columns' two floats a voxel, and the dense grids and the volume made from them, before any is allocated.
    requireMemory(std::uint64_t(n) * n * nz * 24, "the shape stage's " + std::to_string(n) + " x " + std::to_string(n) + " x " +
                  std::to_string(nz) + " voxel grid", "give a smaller --map-res or --depth");
    c.w.assign(size_t(n) * n * nz, 0.0f);
    c.L.assign(size_t(n) * n * nz, 0.0f);

    // Seeded noise: glm::perlin is a fixed function, so the seed picks offsets into it.
    std::mt19937_64 rng(opt.seed);
    std::uniform_real_distribution<double> off(-1000.0, 1000.0);
    const glm::vec3 offD(off(rng), off(rng), off(rng)), offS(off(rng), off(rng), off(rng));
    const NoiseField dustNoise(opt, offD, opt.dust_noise, 0.5 * n, 0.5 * nz, l);
    const NoiseField starNoise(opt, offS, opt.star_noise, 0.5 * n, 0.5 * nz, l);

    tbb::parallel_for(0, n, [&](int j) {
        ColumnProfiles g;
        for (int i = 0; i < n; ++i) {
            const size_t t = size_t(j) * n + i;
            columnProfiles(texelCentre(i, j, n, l), nz, l, maps.bulge_radius_kpc, opt, dustNoise, starNoise, g);
            fillColumn(maps, t, g, l, c.w.data() + t * nz, c.L.data() + t * nz);
        }
    });
    return c;
}

Bounds shapeBounds(const ShapeColumns& cols)
{
    Bounds b;
    const double h = 0.5 * cols.n * cols.voxel_kpc, hz = 0.5 * cols.nz * cols.voxel_kpc;
    b.min = glm::dvec3(-h, -h, -hz);
    b.max = glm::dvec3(h, h, hz);
    b.empty = false;
    return b;
}

GalaxyVolume buildVolume(const FaceOnMaps& maps, const ShapeColumns& cols, const ShapeOptions& opt,
                         const ModelParams& model)
{
    checkOptions(opt);
    checkMaps(maps);
    if (cols.n != maps.n) throw InputError("shape columns and maps differ in size");
    initVdb();
    const int n = cols.n, nz = cols.nz;
    const double l = cols.voxel_kpc;
    // Index box: x, y in [-n/2, n/2), z in [-nz/2, nz/2).
    const openvdb::CoordBBox box(openvdb::Coord(-n / 2, -n / 2, -nz / 2), openvdb::Coord(n - n / 2 - 1, n - n / 2 - 1, nz - nz / 2 - 1));
    DenseGrid kappa(box, 0.0f), light(box, 0.0f);
    // LayoutZYX: z varies fastest, so a voxel column is contiguous in the dense buffers.
    float* kd = kappa.data();
    float* ld = light.data();
    const size_t xs = kappa.xStride(), ys = kappa.yStride();
    tbb::parallel_for(0, n, [&](int j) {
        for (int i = 0; i < n; ++i) {
            const size_t t = size_t(j) * n + i;
            const float* w = cols.wColumn(t);
            const float* L = cols.LColumn(t);
            const size_t off = size_t(i) * xs + size_t(n - 1 - j) * ys; // index x = i - n/2, y = n/2 - 1 - j
            for (int k = 0; k < nz; ++k) {
                kd[off + k] = maps.D[t] * w[k];
                ld[off + k] = L[k];
            }
        }
    });
    GalaxyVolume vol = volumeFromDense(kappa, light, l, opt.active_fraction);
    vol.model = model;
    return vol;
}

} // namespace galaxy
