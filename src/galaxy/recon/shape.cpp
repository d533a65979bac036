// The generic shape (MODEL.md §8): see shape.h for the geometry and the profiles.
#include "galaxy/recon/shape.h"

#include "galaxy/core/error.h"
#include "galaxy/core/format.h"
#include "galaxy/core/memory.h"
#include "galaxy/core/stats.h"
#include "galaxy/fit/powell.h"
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

// The bulge fades smoothly over the outer 40% of r_b (x = r / r_b), so that no spheroid has a hard surface.
double bulgeTaper(double x)
{
    const double t = std::clamp((x - 0.6) / 0.4, 0.0, 1.0);
    return 1.0 - t * t * (3.0 - 2.0 * t);
}

void checkMaps(const FaceOnMaps& m)
{
    const size_t nn = size_t(m.n) * m.n;
    if (m.n < 2) throw InputError("face-on maps need at least 2 x 2 texels");
    if (m.D.size() != nn || m.S.size() != nn) throw InputError("face-on maps D and S must hold n x n texels");
    if (!m.B.empty() && m.B.size() != nn) throw InputError("the bulge map must hold n x n texels");
    if (!m.D_shape.empty() && m.D_shape.size() != nn) throw InputError("the dust shape map must hold n x n texels");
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
    if (!(o.cloud_aspect >= 0.0) || !std::isfinite(o.cloud_aspect)) throw InputError("the clouds' height over width must be >= 0");
    if (!(o.rim_taper_heights >= 0.0) || !std::isfinite(o.rim_taper_heights)) throw InputError("the rim taper must be >= 0 scale heights");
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

namespace {

// The bulge of a ring profile by a joint fit of an exponential disk and a Sersic bulge (index 1, 2 or 4, the best),
// least squares on ln S over the rings inside `outer` of the half-width: the disk under the centre is the fitted
// disk's, not the outer disk's exponential carried inwards (which leaves most of a bulge like M81's in the disk).
// Returns the bulge per ring (empty: the joint fit is not clearly better than a disk alone, or not a bulge).
std::vector<double> sersicBulge(const std::vector<double>& prof, const DiskProfile& dp, double outer)
{
    const int rings = int(prof.size()), last = std::min(rings - 1, int(outer * rings));
    std::vector<int> rr;
    for (int r = 0; r <= last; ++r)
        if (prof[size_t(r)] > 0.0) rr.push_back(r);
    if (rr.size() < 8 || !(prof[0] > 0.0)) return {};
    const auto sersic = [](double r, double lnIe, double re, double nn) {
        const double b = 2.0 * nn - 1.0 / 3.0 + 0.009876 / nn;
        return std::exp(lnIe - b * (std::pow(r / re, 1.0 / nn) - 1.0));
    };
    // p = {ln I0 of the disk, ln h, ln I_e, logit of r_e in (0.5, 0.25 rings) texels: a bulge, not a second disk}
    const double reMax = 0.25 * rings;
    const auto effRadius = [&](double u) { return 0.5 + (reMax - 0.5) / (1.0 + std::exp(-u)); };
    const auto cost = [&](const std::vector<double>& p, double nn, bool bulge) {
        double c = 0.0;
        const double h = std::exp(p[1]), re = effRadius(p[3]);
        for (int r : rr) {
            const double x = r + 0.5;
            const double m = std::exp(p[0] - x / h) + (bulge ? sersic(x, p[2], re, nn) : 0.0);
            const double d = std::log(std::max(m, 1e-30)) - std::log(prof[size_t(r)]);
            c += d * d;
        }
        return c;
    };
    PowellSettings ps;
    ps.ftol = 1e-7;
    ps.max_iterations = 60;
    ps.steps = {0.3, 0.2, 0.5, 0.3};
    const std::vector<double> disk0 = {dp.intercept, std::log(dp.scale_texels), 0.0, 0.0};
    const FitResult d = powellMinimize([&](const std::vector<double>& p) { return cost({p[0], p[1], 0.0, 0.0}, 1.0, false); },
                                       {disk0[0], disk0[1]}, PowellSettings{.ftol = 1e-7, .max_iterations = 60, .steps = {0.3, 0.2}});
    double best = std::numeric_limits<double>::infinity(), bestN = 0.0;
    std::vector<double> bestP;
    for (double nn : {1.0, 2.0, 4.0}) {
        const double re0 = std::clamp(0.05 * rings, 1.0, 0.5 * reMax);
        const double lnIe0 = std::log(std::max(1e-30, prof[size_t(std::min(int(re0), rings - 1))] * 0.5));
        const FitResult f = powellMinimize([&](const std::vector<double>& p) { return cost(p, nn, true); },
                                           {d.x[0] - 0.3, d.x[1], lnIe0, -std::log((reMax - 0.5) / (re0 - 0.5) - 1.0)}, ps);
        if (f.f < best) best = f.f, bestN = nn, bestP = f.x;
    }
    if (bestP.empty() || !(best < 0.5 * d.f)) return {};
    const double h = std::exp(bestP[1]), re = effRadius(bestP[3]);
    if (!(h > re) || !(h < 4.0 * rings)) return {}; // a bulge smaller than the disk
    std::vector<double> bulge(size_t(rings), 0.0);
    for (int r = 0; r < rings; ++r) bulge[size_t(r)] = std::min(prof[size_t(r)], sersic(r + 0.5, bestP[2], re, bestN));
    return bulge;
}

} // namespace

void estimateBulge(FaceOnMaps& maps, const ShapeOptions& opt)
{
    const int n = maps.n;
    maps.B.assign(size_t(n) * n, 0.0f);
    maps.bulge_radius_kpc = 0.0;
    maps.bulge_profile.clear();
    if (!opt.bulge) return;
    const double l = shapeVoxelSize(n, opt), R = opt.radius_kpc;
    const int rings = n / 2;
    const DiskProfile dp = fitDiskProfile(maps.S, n);
    if (!dp.ok) return;
    const std::vector<double>& prof = dp.ring;
    // The bulge per ring: the joint disk + Sersic fit, else the excess over the outer disk's exponential.
    std::vector<double> excess = sersicBulge(prof, dp, 0.6);
    const bool fitted = !excess.empty();
    if (!fitted) {
        excess.assign(size_t(rings), 0.0);
        for (int r = 0; r < rings; ++r) excess[size_t(r)] = prof[size_t(r)] - dp.at(r + 0.5);
    }
    // A bulge only where the centre stands clearly above the disk; it ends where it is below 5% of the light (and, a
    // measured excess being noisy, below 5% of its centre), at most at 0.3 R.
    if (!(excess[0] > 0.2 * prof[0])) return;
    int rb = 0;
    const int rmax = std::max(1, int(0.3 * R / l));
    while (rb + 1 < std::min(rings, rmax) && (fitted || excess[size_t(rb) + 1] > 0.05 * excess[0]) &&
           excess[size_t(rb) + 1] > 0.05 * prof[size_t(rb) + 1])
        ++rb;
    maps.bulge_radius_kpc = (rb + 1.0) * l;
    maps.bulge_step_kpc = l;
    maps.bulge_profile.assign(size_t(rb) + 1, 0.0);
    for (int r = 0; r <= rb; ++r) maps.bulge_profile[size_t(r)] = std::max(0.0, excess[size_t(r)]);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const double rr = glm::length(texelCentre(i, j, n, l)) / l - 0.5;
            if (rr >= rb + 1) continue;
            // Linear interpolation of the bulge between ring centres, tapered to 0 at r_b.
            const double u = std::clamp(rr, 0.0, double(rb));
            const int r0 = std::min(int(u), rb), r1 = std::min(r0 + 1, rb);
            double e = excess[size_t(r0)] + (excess[size_t(r1)] - excess[size_t(r0)]) * (u - r0);
            e *= bulgeTaper(glm::length(texelCentre(i, j, n, l)) / maps.bulge_radius_kpc);
            const size_t t = size_t(j) * n + i;
            maps.B[t] = float(std::clamp(e, 0.0, double(maps.S[t])));
        }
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
// it is evaluated once on a lattice of that spacing and interpolated trilinearly; directly elsewhere; not at all
// with amplitude 0.
class NoiseField {
public:
    NoiseField(const ShapeOptions& opt, const glm::vec3& offset, double amp, double halfXY_voxels, double halfZ_voxels, double l,
               double height_kpc)
        : mScale(opt.noise_scale_kpc), mOffset(offset), mAmp(amp), mSp(opt.noise_scale_kpc / 8.0), mL(l)
    {
        if (mAmp == 0.0) return;
        if (opt.noise_scale_voxels > 0.0) {
            tile(opt.noise_scale_voxels, std::clamp(height_kpc / l, 1.0, opt.noise_scale_voxels), int(std::lround(2.0 * halfZ_voxels)));
            return;
        }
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

    double at(const glm::dvec3& q) const
    {
        if (mAmp == 0.0) return 1.0; // what direct() gives without noise, with no Perlin evaluated
        if (!mTile.empty()) return tiled(q);
        return mLattice.empty() ? direct(glm::vec3(q)) : interpolated(q);
    }

private:
    // The voxel-scale texture (ShapeOptions::noise_scale_voxels = f): two octaves of periodic Perlin, features f and
    // f / 2 voxels across and fz (the profile's scale height, 1 to f voxels) and fz / 2 tall, on the voxel centres of
    // a kTile x kTile x nz block that repeats across x and y (kTile / f whole periods, so it joins seamlessly). Taller
    // features than the profile would be nearly constant along a column, and the per-column renormalisation would take
    // them out again. Evaluating the noise once per voxel of a 256^2 map cost 2.9 s on M81; the block, 0.1 s.
    static constexpr int kTile = 64;
    void tile(double f, double fz, int nz)
    {
        mNz = nz;
        mTile.resize(size_t(kTile) * kTile * nz);
        const float rep = float(std::lround(kTile / f));
        const float k = rep / kTile, kz = float(1.0 / fz); // noise units per voxel
        tbb::parallel_for(0, kTile, [&](int a) {
            for (int b = 0; b < kTile; ++b)
                for (int c = 0; c < nz; ++c) {
                    const glm::vec3 q = glm::vec3(a * k, b * k, c * kz) + mOffset;
                    mTile[(size_t(a) * kTile + b) * nz + c] = float(0.5 * glm::perlin(q, glm::vec3(rep, rep, 1e6f)) +
                                                                    0.25 * glm::perlin(2.0f * q, glm::vec3(2.0f * rep, 2.0f * rep, 1e6f)));
                }
        });
        // Here the amplitude is the field's relative RMS: the raw sum's own RMS (about 0.14) is divided out.
        double ss = 0.0;
        for (float v : mTile) ss += double(v) * v;
        const double rms = std::sqrt(ss / double(mTile.size()));
        for (float& v : mTile) v = float(std::max(0.05, 1.0 + mAmp * (rms > 0.0 ? v / rms : 0.0)));
    }
    double tiled(const glm::dvec3& q) const
    {
        const auto wrap = [](int i) { return ((i % kTile) + kTile) % kTile; };
        const int a = wrap(int(std::floor(q.x / mL))), b = wrap(int(std::floor(q.y / mL)));
        const int c = std::clamp(int(std::floor(q.z / mL)) + mNz / 2, 0, mNz - 1);
        return mTile[(size_t(a) * kTile + b) * mNz + c];
    }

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
    double mAmp, mSp, mL;
    int mNz = 0;
    std::vector<float> mTile;
    double mHalfXY = 0.0, mHalfZ = 0.0;
    int mLx = 0, mLz = 0;
    std::vector<float> mLattice;
};

// The bulge's density on the spheroid m (kpc), tapered like the face-on bulge: its excess profile, linearly interpolated, 0 beyond r_b; a uniform
// spheroid where the maps carry no profile.
double bulgeDensity(const FaceOnMaps& maps, double m)
{
    if (!(m < maps.bulge_radius_kpc)) return 0.0;
    const std::vector<double>& p = maps.bulge_profile;
    if (p.empty() || !(maps.bulge_step_kpc > 0.0)) return 1.0;
    const double u = std::max(0.0, m / maps.bulge_step_kpc - 0.5);
    const int r0 = std::min(int(u), int(p.size()) - 1), r1 = std::min(r0 + 1, int(p.size()) - 1);
    const double e = p[size_t(r0)] + (p[size_t(r1)] - p[size_t(r0)]) * std::min(1.0, u - r0);
    return e * bulgeTaper(m / maps.bulge_radius_kpc);
}

// A map split by scale (shape.h): the a-trous planes of the B3-spline starlet (Starck & Murtagh), W_j = c_{j-1} - c_j
// with c_j = c_{j-1} smoothed by [1 4 6 4 1] / 16 at a spacing of 2^(j-1) texels, each with its scale height
// h_j = cloud_aspect 2^(j-2) l (structure about 2^(j-1) texels wide gets a profile about as tall), and the residual
// c_J with the disk's height once h_j reaches it. The planes and the residual sum to the map exactly.
struct ScalePlanes {
    std::vector<std::vector<float>> W;
    std::vector<double> h;
};

ScalePlanes scalePlanes(const std::vector<float>& map, int n, double l, double diskHeight, double aspect)
{
    ScalePlanes P;
    std::vector<float> c = map;
    const float k[5] = {1.0f / 16, 4.0f / 16, 6.0f / 16, 4.0f / 16, 1.0f / 16};
    for (int j = 1; aspect > 0.0 && j <= 10; ++j) {
        const double h = aspect * std::ldexp(1.0, j - 2) * l;
        const int step = 1 << (j - 1);
        if (!(h < diskHeight) || step >= n) break;
        std::vector<float> rows(c.size(), 0.0f), next(c.size(), 0.0f);
        const auto at = [&](const std::vector<float>& v, int i, int jj) { // zero outside the map
            return i < 0 || jj < 0 || i >= n || jj >= n ? 0.0f : v[size_t(jj) * n + i];
        };
        tbb::parallel_for(0, n, [&](int jj) {
            for (int i = 0; i < n; ++i) {
                float s = 0.0f;
                for (int d = -2; d <= 2; ++d) s += k[d + 2] * at(c, i + d * step, jj);
                rows[size_t(jj) * n + i] = s;
            }
        });
        tbb::parallel_for(0, n, [&](int jj) {
            for (int i = 0; i < n; ++i) {
                float s = 0.0f;
                for (int d = -2; d <= 2; ++d) s += k[d + 2] * at(rows, i, jj + d * step);
                next[size_t(jj) * n + i] = s;
            }
        });
        std::vector<float> w(c.size());
        for (size_t t = 0; t < c.size(); ++t) w[t] = c[t] - next[t];
        P.W.push_back(std::move(w));
        P.h.push_back(h);
        c = std::move(next);
    }
    P.W.push_back(std::move(c));
    P.h.push_back(diskHeight);
    return P;
}

// One map's column t: each plane in its own profile (exponential in |z| / h_j, cut off, times the noise n), summed;
// where deficits (W_j < 0) would make a voxel negative it is cut at 0 and the column rescaled, so the column holds
// exactly the map's value. `thin` (<= 1) scales the disk's height near the rim (rimDistance). Returns the column's
// sum (0: empty column, v all 0).
double scaleColumn(const ScalePlanes& P, size_t t, double thin, const std::vector<double>& noise, int nz, double l, double cutoff,
                   std::vector<double>& v, std::vector<double>& g)
{
    const double hmax = thin * P.h.back();
    v.assign(nz, 0.0);
    double target = 0.0;
    for (size_t p = 0; p < P.W.size(); ++p) {
        const double W = P.W[p][t];
        target += W;
        if (W == 0.0) continue;
        g.assign(nz, 0.0);
        double sg = 0.0;
        for (int k = 0; k < nz; ++k) {
            const double u = std::abs(zCentre(k, nz, l)) / std::min(P.h[p], hmax);
            sg += g[k] = std::exp(-u) * cutoffTaper(u, cutoff) * noise[k];
        }
        if (!(sg > 0.0)) { // thinner than a voxel: the two mid-plane voxels
            g.assign(nz, 0.0);
            g[nz / 2 - 1] = g[nz / 2] = 0.5;
            sg = 1.0;
        }
        for (int k = 0; k < nz; ++k) v[k] += W * g[k] / sg;
    }
    if (!(target > 0.0)) {
        v.assign(nz, 0.0);
        return 0.0;
    }
    double pos = 0.0;
    for (double& x : v) pos += x = std::max(0.0, x);
    if (!(pos > 0.0)) return 0.0;
    for (double& x : v) x *= target / pos;
    return target;
}

// The disk's height factor per texel near the rim (shape.h): 1 at least rim_taper_heights h_s (and 8 texels) inside
// the edge of the light (the map's circle, or where S falls below 1e-3 of its 99% quantile, as at a mosaic's border),
// down to 0.15 at the edge, by smoothstep on the chamfer (3-4) distance. rim_taper_heights 0: all 1.
std::vector<float> rimThinning(const std::vector<float>& S, int n, double l, const ShapeOptions& opt)
{
    const size_t nn = size_t(n) * n;
    std::vector<float> f(nn, 1.0f);
    if (!(opt.rim_taper_heights > 0.0)) return f;
    std::vector<float> pos;
    for (float v : S)
        if (v > 0.0f) pos.push_back(v);
    const double eps = pos.empty() ? 0.0 : 1e-3 * quantile(pos, 0.99);
    const float big = 1e9f;
    std::vector<float> d(nn, big);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const size_t t = size_t(j) * n + i;
            if (!(S[t] > eps) || glm::length(texelCentre(i, j, n, 1.0)) > 0.5 * n - 0.5) d[t] = 0.0f;
        }
    const auto relax = [&](int i, int j, int di, int dj, float w) {
        const int a = i + di, b = j + dj;
        const float o = a < 0 || b < 0 || a >= n || b >= n ? 0.0f : d[size_t(b) * n + a]; // beyond the map: outside
        float& x = d[size_t(j) * n + i];
        x = std::min(x, o + w);
    };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) relax(i, j, -1, 0, 3), relax(i, j, 0, -1, 3), relax(i, j, -1, -1, 4), relax(i, j, 1, -1, 4);
    for (int j = n - 1; j >= 0; --j)
        for (int i = n - 1; i >= 0; --i) relax(i, j, 1, 0, 3), relax(i, j, 0, 1, 3), relax(i, j, 1, 1, 4), relax(i, j, -1, 1, 4);
    const double d0 = std::max(8.0, opt.rim_taper_heights * opt.star_height_kpc / l);
    for (size_t t = 0; t < nn; ++t) {
        const double x = std::clamp(d[t] / 3.0 / d0, 0.0, 1.0);
        f[t] = float(0.15 + 0.85 * x * x * (3.0 - 2.0 * x));
    }
    return f;
}

// One column's w (per kpc, integrating to 1) and L_ill: the dust and the disk's star light by scale, the bulge in
// its spheroid.
void fillColumn(const FaceOnMaps& maps, size_t t, const glm::dvec2& p, int nz, double l, const ShapeOptions& opt,
                const NoiseField& dustNoise, const NoiseField& starNoise, const ScalePlanes& dP, const ScalePlanes& sP, double thin,
                std::vector<double>& nd, std::vector<double>& ns, std::vector<double>& vd, std::vector<double>& vs,
                std::vector<double>& b, std::vector<double>& g, float* w, float* L)
{
    nd.assign(nz, 0.0), ns.assign(nz, 0.0), b.assign(nz, 0.0);
    const double Bt = maps.B.empty() ? 0.0 : maps.B[t];
    const double r2 = glm::dot(p, p), q = opt.bulge_flattening;
    double sb = 0.0;
    for (int k = 0; k < nz; ++k) {
        const double z = zCentre(k, nz, l);
        const glm::dvec3 x(p.x, p.y, z);
        nd[k] = dustNoise.at(x);
        ns[k] = starNoise.at(x);
        sb += b[k] = Bt > 0.0 ? bulgeDensity(maps, std::sqrt(r2 + (z / q) * (z / q))) : 0.0;
    }
    if (!(sb > 0.0)) {
        b.assign(nz, 0.0);
        b[nz / 2 - 1] = b[nz / 2] = 0.5;
        sb = 1.0;
    }
    const double dsum = scaleColumn(dP, t, thin, nd, nz, l, opt.cutoff, vd, g);
    if (!(dsum > 0.0)) { // no dust to shape this column: the disk's plain profile (w must integrate to 1 whatever D is)
        ScalePlanes one{{std::vector<float>{1.0f}}, {opt.dust_height_kpc}};
        scaleColumn(one, 0, thin, nd, nz, l, opt.cutoff, vd, g);
    }
    const double ssum = scaleColumn(sP, t, thin, ns, nz, l, opt.cutoff, vs, g);
    const double dn = dsum > 0.0 ? dsum : 1.0;
    for (int k = 0; k < nz; ++k) {
        w[k] = float(vd[k] / dn / l);
        L[k] = float((ssum > 0.0 ? vs[k] : 0.0) + Bt * b[k] / sb);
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
    const NoiseField dustNoise(opt, offD, opt.dust_noise, 0.5 * n, 0.5 * nz, l, opt.dust_height_kpc);
    const NoiseField starNoise(opt, offS, opt.star_noise, 0.5 * n, 0.5 * nz, l, opt.star_height_kpc);

    // The maps at each height: D (or D_shape) and the disk's star light S - B.
    std::vector<float> Sdisk(maps.S);
    if (!maps.B.empty())
        for (size_t t = 0; t < Sdisk.size(); ++t) Sdisk[t] = std::max(0.0f, maps.S[t] - maps.B[t]);
    const std::vector<float> rim = rimThinning(maps.S, n, l, opt);
    const ScalePlanes dP = scalePlanes(maps.D_shape.empty() ? maps.D : maps.D_shape, n, l, opt.dust_height_kpc, opt.cloud_aspect);
    const ScalePlanes sP = scalePlanes(Sdisk, n, l, opt.star_height_kpc, opt.cloud_aspect);

    tbb::parallel_for(0, n, [&](int j) {
        std::vector<double> nd, ns, vd, vs, b, g;
        for (int i = 0; i < n; ++i) {
            const size_t t = size_t(j) * n + i;
            fillColumn(maps, t, texelCentre(i, j, n, l), nz, l, opt, dustNoise, starNoise, dP, sP, rim[t], nd, ns, vd, vs, b, g,
                       c.w.data() + t * nz, c.L.data() + t * nz);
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
