// The reconstruction's vertical structure (recon/shape.h): scale-dependent thickness, the 3D bulge, the soft rim,
// and a clumpy synthetic galaxy (synth --clumps) seen from where the photograph never was. Truths: analytic
// profiles (an exponential's z_rms is sqrt(2) h), the maps put in, and the synthetic volume itself.
#include "galaxy/core/stats.h"
#include "galaxy/image/image_io.h"
#include "galaxy/recon/recon.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"
#include "recon/gain_psnr.h"
#include "recon/synthetic_photo.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include <unistd.h>

using namespace galaxy;

namespace {

// Light-weighted z_rms (kpc) of one column of L_ill.
double columnZrms(const ShapeColumns& c, size_t t, const std::vector<float>* minus = nullptr)
{
    double s = 0, s2 = 0;
    for (int k = 0; k < c.nz; ++k) {
        const double z = (k - c.nz / 2 + 0.5) * c.voxel_kpc;
        const double v = c.LColumn(t)[k] - (minus ? (*minus)[size_t(k)] : 0.0);
        s += v, s2 += v * z * z;
    }
    return std::sqrt(s2 / s);
}

FaceOnMaps flatDisk(int n, float S, float D)
{
    FaceOnMaps m;
    m.n = n;
    m.S.assign(size_t(n) * n, 0.0f);
    m.D.assign(size_t(n) * n, 0.0f);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
            if (std::hypot(i + 0.5 - 0.5 * n, j + 0.5 - 0.5 * n) < 0.5 * n - 1) m.S[size_t(j) * n + i] = S, m.D[size_t(j) * n + i] = D;
    return m;
}

} // namespace

TEST(Shape, AKnotIsAsThinAsItIsWideAndTheSmoothDiskKeepsItsHeight)
{
    // A flat disk with a one-texel knot (10x its light) and a wide blob (sigma 12 texels): the knot's own light (its
    // column minus a neighbour's) stays within about a texel of the mid-plane; the disk far from both keeps the
    // z_rms of the exponential exp(-|z| / h_s) with its smoothstep cutoff between 3 and 4 h_s (integrated here);
    // without scales (cloud_aspect 0) the knot has the whole column's height, as before.
    const int n = 96;
    FaceOnMaps m = flatDisk(n, 1.0f, 0.0f);
    const int ki = 60, kj = 48, bi = 30, bj = 48;
    m.S[size_t(kj) * n + ki] = 10.0f;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
            if (m.S[size_t(j) * n + i] > 0.0f && !(i == ki && j == kj))
                m.S[size_t(j) * n + i] += float(3.0 * std::exp(-0.5 * (std::pow(i - bi, 2) + std::pow(j - bj, 2)) / 144.0));
    ShapeOptions so;
    so.radius_kpc = 9.6; // voxel 0.2 kpc
    so.star_height_kpc = 0.8; // 4 voxels
    so.dust_height_kpc = 0.4;
    so.star_noise = so.dust_noise = 0.0;
    so.bulge = false;
    so.rim_taper_heights = 0.0;
    const ShapeColumns c = buildColumns(m, so);
    const size_t knot = size_t(kj) * n + ki, beside = knot + 2, far = size_t(48) * n + 80;
    std::vector<float> bg(c.LColumn(beside), c.LColumn(beside) + c.nz);
    const double zKnot = columnZrms(c, knot, &bg), zFar = columnZrms(c, far), zBlob = columnZrms(c, size_t(bj) * n + bi);
    double m0 = 0, m2 = 0;
    for (double u = 0.0005; u < 4.0; u += 0.001) {
        const double t = std::clamp(u - 3.0, 0.0, 1.0), w = std::exp(-u) * (1.0 - t * t * (3.0 - 2.0 * t));
        m0 += w, m2 += w * u * u;
    }
    const double zExp = std::sqrt(m2 / m0) * so.star_height_kpc; // about 0.86 sqrt(2) h_s
    so.cloud_aspect = 0.0;
    const ShapeColumns c0 = buildColumns(m, so);
    std::vector<float> bg0(c0.LColumn(beside), c0.LColumn(beside) + c0.nz);
    const double zKnot0 = columnZrms(c0, knot, &bg0);
    std::printf("z_rms: knot %.3f kpc (without scales %.3f), blob centre %.3f, smooth disk %.3f (exponential %.3f), voxel %.2f\n", zKnot,
                zKnot0, zBlob, zFar, zExp, c.voxel_kpc);
    EXPECT_LT(zKnot, 1.5 * c.voxel_kpc);
    EXPECT_NEAR(zKnot0, zFar, 0.02 * zFar);
    EXPECT_NEAR(zFar, zExp, 0.03 * zExp); // voxels of h_s / 4
    EXPECT_GT(zBlob, 0.6 * zFar); // 12 texels wide: most of the disk's height
    // Exact columns, nothing negative.
    for (size_t t = 0; t < size_t(n) * n; ++t) {
        double s = 0;
        for (int k = 0; k < c.nz; ++k) {
            ASSERT_GE(c.LColumn(t)[k], 0.0f);
            s += c.LColumn(t)[k];
        }
        ASSERT_NEAR(s, m.S[t], 1e-5 * (1 + m.S[t]));
    }
}

TEST(Shape, TheDiskThinsToASoftEdgeAtItsRim)
{
    // A uniform disk: its height falls smoothly to 0.15 of itself at the edge, over rim_taper_heights h_s, instead of a
    // vertical wall; rim_taper_heights 0 keeps the wall (only the finest scales thin the edge column a little).
    const int n = 96;
    FaceOnMaps m = flatDisk(n, 1.0f, 0.5f);
    ShapeOptions so;
    so.radius_kpc = 9.6;
    so.star_height_kpc = 0.4;
    so.star_noise = so.dust_noise = 0.0;
    so.bulge = false;
    const ShapeColumns c = buildColumns(m, so);
    so.rim_taper_heights = 0.0;
    const ShapeColumns wall = buildColumns(m, so);
    const size_t centre = size_t(48) * n + 48, rim = size_t(48) * n + 2, inside = size_t(48) * n + 20;
    std::printf("z_rms: centre %.3f, 18 texels inside the rim %.3f, at the rim %.3f (no taper %.3f) kpc\n", columnZrms(c, centre),
                columnZrms(c, inside), columnZrms(c, rim), columnZrms(wall, rim));
    EXPECT_LT(columnZrms(c, rim), 0.35 * columnZrms(c, centre));
    EXPECT_NEAR(columnZrms(c, inside), columnZrms(c, centre), 0.02 * columnZrms(c, centre));
    EXPECT_GT(columnZrms(wall, rim), 0.8 * columnZrms(wall, centre));
}

TEST(Shape, TheBulgeIsASpheroidFittedWithTheDisk)
{
    // S = an exponential disk (h = 12 texels) + an exponential bulge (Sersic 1, h_b = 3 texels, 4x the disk at the
    // centre): the joint fit finds the bulge's light within 15%, and in 3D the bulge's light has the spheroid's axis
    // ratio: z_rms / x_rms of B alone is the flattening q_b within 20% (a column model gives 0.1 and less).
    const int n = 128;
    FaceOnMaps m;
    m.n = n;
    m.S.assign(size_t(n) * n, 0.0f);
    m.D.assign(size_t(n) * n, 0.0f);
    double truthB = 0, truthS = 0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const double r = std::hypot(i + 0.5 - 0.5 * n, j + 0.5 - 0.5 * n);
            const double disk = std::exp(-r / 12.0), bulge = 4.0 * std::exp(-r / 3.0);
            m.S[size_t(j) * n + i] = float(disk + bulge);
            truthB += bulge, truthS += disk + bulge;
        }
    ShapeOptions so;
    so.radius_kpc = 12.8;
    so.bulge_flattening = 0.6;
    so.star_noise = so.dust_noise = 0.0;
    estimateBulge(m, so);
    double gotB = 0;
    for (float b : m.B) gotB += b;
    // The bulge's light alone, in 3D: columns built from B only.
    FaceOnMaps bm = m;
    bm.S = m.B;
    const ShapeColumns c = buildColumns(bm, so);
    double s = 0, sx = 0, sz = 0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
            for (int k = 0; k < c.nz; ++k) {
                const double v = c.LColumn(size_t(j) * n + i)[k];
                const double x = (i + 0.5 - 0.5 * n) * c.voxel_kpc, z = (k - c.nz / 2 + 0.5) * c.voxel_kpc;
                s += v, sx += v * x * x, sz += v * z * z;
            }
    const double ratio = std::sqrt(sz / sx);
    std::printf("bulge light %.4f of S (truth %.4f), r_b %.2f kpc, 3D z_rms / x_rms %.3f (q_b %.2f)\n", gotB / truthS, truthB / truthS,
                m.bulge_radius_kpc, ratio, so.bulge_flattening);
    EXPECT_NEAR(gotB / truthS, truthB / truthS, 0.15 * truthB / truthS);
    EXPECT_NEAR(ratio, so.bulge_flattening, 0.2 * so.bulge_flattening);
}

// ---- A clumpy synthetic galaxy, reconstructed, seen from the side and close up ----

namespace {

double anisotropy(const ImageRGB& img, double y0, double y1)
{
    // sqrt(<gx^2> / <gy^2>) of the luminance minus its 17 x 17 box mean, in rows y0..y1 of the frame: 1 for isotropic
    // texture, well above 1 for vertical curtains.
    const int w = img.width, h = img.height, r = 8;
    std::vector<double> L(size_t(w) * h);
    for (size_t q = 0; q < L.size(); ++q) L[q] = 0.2126 * img.data[3 * q] + 0.7152 * img.data[3 * q + 1] + 0.0722 * img.data[3 * q + 2];
    const auto at = [&](int x, int y) { return L[size_t(std::clamp(y, 0, h - 1)) * w + std::clamp(x, 0, w - 1)]; };
    std::vector<double> hp(L.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double m = 0;
            for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx) m += at(x + dx, y + dy);
            hp[size_t(y) * w + x] = at(x, y) - m / ((2 * r + 1) * (2 * r + 1));
        }
    double gx = 0, gy = 0;
    for (int y = int(y0 * h); y < int(y1 * h) - 1; ++y)
        for (int x = 0; x < w - 1; ++x) {
            const double c = hp[size_t(y) * w + x];
            gx += std::pow(hp[size_t(y) * w + x + 1] - c, 2.0);
            gy += std::pow(hp[size_t(y + 1) * w + x] - c, 2.0);
        }
    return std::sqrt(gx / gy);
}

} // namespace

TEST(Recon3d, AClumpyGalaxySeenFromTheSideAndCloseUp)
{
    // The truth: the synthetic galaxy with 160 dust clouds and 80 knots as round blobs; observed at 50 degrees, PA 30
    // (with its distance, so lengths are real kpc), reconstructed at draft quality. Through the same cameras as the
    // truth: the observed direction, 80 and 88 degrees, and a grazing close-up 12 kpc from the centre (inside 1.5
    // radii) 3 kpc above the plane. Each view's gain-matched PSNR stays within 8 dB of the observed direction's (the
    // close-up loses most: the truth's disk flares and reaches 6 scale heights, the reconstruction's 4); the
    // close-up's curtain measure (anisotropy) within 40% of the truth's, and, without the texture noise, clearly below
    // that of the same reconstruction without scale-dependent thickness; and the reconstruction's dust sits in light (no beads):
    // under 2% of its dust mass lies where the light is below 1% of its 99% quantile.
    SynthOptions so;
    so.resolution = 128;
    so.clumps = 160;
    const SynthResult g = synthesizeGalaxy(so, {.entries = 41, .photons = 20000});
    ReconOptions o =
        test::photographed(g.volume, 50.0, -30.0, test::scratchDir("recon_clumpy_" + std::to_string(::getpid())) + "/v.exr");
    o.thickness_ratio = so.disk_scale_kpc / so.star_height_kpc;
    const ReconResult r = reconstruct(o);

    const auto both = [&](const glm::dvec3& pos, const glm::dvec3& at, int w, int h, double fov) {
        return std::pair{test::perspectiveView(g.volume, pos, at, w, h, fov), test::perspectiveView(r.volume, pos, at, w, h, fov)};
    };
    const auto orbit = [](double incl, double d) {
        const double a = incl * M_PI / 180.0;
        return glm::dvec3(0.0, -d * std::sin(a), d * std::cos(a));
    };
    const auto [t50, r50] = both(orbit(50.0, 45.0), {0, 0, 0}, 160, 96, 40.0);
    const double pObserved = test::gainPsnrG(r50, t50);
    std::printf("clumpy: observed direction %.2f dB\n", pObserved);
    for (double incl : {80.0, 88.0}) {
        const auto [t, rr] = both(orbit(incl, 45.0), {0, 0, 0}, 160, 96, 40.0);
        const double p = test::gainPsnrG(rr, t);
        std::printf("clumpy: %.0f deg %.2f dB\n", incl, p);
        EXPECT_GT(p, pObserved - 8.0) << incl;
    }
    const auto [tc, rc] = both({0.0, -12.0, 3.0}, {0.0, -4.0, 0.0}, 192, 108, 60.0);
    // Scale by scale against every texel the disk's whole height (cloud aspect 0: the curtains this test is about),
    // both without the texture noise, which breaks up curtains of either kind (observed_view_tests.cpp).
    o.noise = false;
    const ImageRGB rSmooth = test::perspectiveView(reconstruct(o).volume, {0.0, -12.0, 3.0}, {0.0, -4.0, 0.0}, 192, 108, 60.0);
    o.shape.cloud_aspect = 0.0;
    const ImageRGB rFlat = test::perspectiveView(reconstruct(o).volume, {0.0, -12.0, 3.0}, {0.0, -4.0, 0.0}, 192, 108, 60.0);
    const double pClose = test::gainPsnrG(rc, tc), aTruth = anisotropy(tc, 0.5, 0.95), aRecon = anisotropy(rc, 0.5, 0.95);
    const double aFlat = anisotropy(rFlat, 0.5, 0.95), aSmooth = anisotropy(rSmooth, 0.5, 0.95);
    if (const char* d = std::getenv("GALAXYVDB_TEST_PICTURES")) {
        writeExr(std::string(d) + "/clumpy_close_truth.exr", tc, false);
        writeExr(std::string(d) + "/clumpy_close_recon.exr", rc, false);
    }
    std::printf("clumpy: close-up %.2f dB (without scales %.2f dB), curtain measure truth %.3f, reconstruction %.3f (without noise %.3f, "
                "without noise and scales %.3f)\n",
                pClose, test::gainPsnrG(rFlat, tc), aTruth, aRecon, aSmooth, aFlat);
    EXPECT_GT(pClose, pObserved - 8.0);
    EXPECT_LT(aRecon, 1.4 * aTruth);
    EXPECT_LT(aSmooth, aFlat - 0.1);

    // Beads: dust mass where the light is faint.
    std::vector<float> lights;
    for (auto it = r.volume.illumination->cbeginValueOn(); it; ++it) lights.push_back(*it);
    const double faint = 0.01 * quantile(lights, 0.99);
    auto la = r.volume.illumination->getConstAccessor();
    double all = 0, dark = 0;
    for (auto it = r.volume.density->cbeginValueOn(); it; ++it) {
        all += *it;
        if (la.getValue(it.getCoord()) < faint) dark += *it;
    }
    std::printf("clumpy: %.4f of the dust mass where the light is below 1%% of its 99%% quantile\n", dark / all);
    EXPECT_LT(dark / all, 0.02);
}
