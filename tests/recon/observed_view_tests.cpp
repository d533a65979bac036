// What recon takes from the observed view (recon_stages.h): the refinement of the vertical parameters
// (stage_refine.cpp) and the texture noise's strength (stage_noise.cpp). Truth: a synthetic galaxy of known scale
// heights, observed at 60 degrees, its own volume seen from the side, and the observed view's residual computed here.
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

double parameter(const ReconReport& rep, const std::string& name, bool after)
{
    for (const auto& p : rep.refinement.parameters)
        if (p.name == name) return after ? p.after : p.before;
    ADD_FAILURE() << "no refined parameter " << name;
    return NAN;
}

// The volume from the side (80 degrees), orthographic, framing the truth's bounds.
ImageRGB side(const GalaxyVolume& v, const Bounds& b)
{
    CameraSpec c;
    c.width = 192;
    c.height = 96;
    c.inclination_deg = 80.0;
    return RayMarcher(v).render(Camera(c, b));
}

// A grazing close-up inside the disk: 12 kpc from the centre, 3 kpc above the plane, looking 4 kpc in.
ImageRGB closeUp(const GalaxyVolume& v) { return test::perspectiveView(v, {0.0, -12.0, 3.0}, {0.0, -4.0, 0.0}, 192, 108, 60.0); }

// The image's fine structure: the mean squared difference of horizontally and vertically adjacent pixels (G), over
// the mean squared value.
double fineEnergy(const ImageRGB& im)
{
    double d = 0.0, e = 0.0;
    for (int y = 0; y + 1 < im.height; ++y)
        for (int x = 0; x + 1 < im.width; ++x) {
            const double v = im.pixel(x, y)[1];
            d += std::pow(im.pixel(x + 1, y)[1] - v, 2) + std::pow(im.pixel(x, y + 1)[1] - v, 2);
            e += v * v;
        }
    return e > 0.0 ? d / e : 0.0;
}

// The synthetic galaxy (heights 0.35 and 0.15 kpc) observed at 60 degrees, PA 30, and recon's options for it (draft,
// real kpc, the truth's dust-to-star height ratio, no star removal or segmentation).
struct Observation {
    SynthOptions so;
    SynthResult g;
    Bounds tb;
    ReconOptions o;
};

const Observation& observation60()
{
    static const Observation ob = [] {
        Observation b;
        b.so.resolution = 128;
        b.g = synthesizeGalaxy(b.so, {.entries = 41, .photons = 20000});
        b.tb = activeWorldBounds(b.g.volume);
        b.o = test::photographed(b.g.volume, 60.0, -30.0, test::scratchDir("recon_observed_" + std::to_string(::getpid())) + "/v.exr");
        b.o.dust_to_star_height = b.so.dust_height_kpc / b.so.star_height_kpc;
        return b;
    }();
    return ob;
}

// The options with a thickness ratio that makes the heights `start` times the truth's.
ReconOptions options60(double start)
{
    const Observation& ob = observation60();
    ReconOptions o = ob.o;
    o.thickness_ratio = ob.so.disk_scale_kpc / (start * ob.so.star_height_kpc);
    return o;
}

} // namespace

TEST(Recon3d, RefineFitsTheHeightsToTheObservedViewWithinBounds)
{
    // The synthetic disk has star and dust heights 0.35 and 0.15 kpc; the reconstruction is told a thickness ratio
    // that makes both twice that. With --refine, the observed view (the volume at the measured geometry, as fit.json
    // scores it after the checks) must come at least 0.3 dB closer to the photograph than without, every refined
    // parameter stay within its bounds, and the volume be built with what the report says. Without it nothing runs and
    // the shape is the scaled one. The side view against the truth's is printed: the refinement is biased thin
    // (stage_refine.cpp), which is why it is not the default.
    const Observation& ob = observation60();
    const SynthOptions& so = ob.so;
    ReconOptions o = options60(2.0);
    const ReconResult r0 = reconstruct(o);
    EXPECT_FALSE(r0.report.refinement.ran);
    EXPECT_TRUE(r0.report.refinement.parameters.empty());

    o.refine = true;
    const ReconResult r = reconstruct(o);
    const ReconReport::Refinement& f = r.report.refinement;
    ASSERT_TRUE(f.ran);
    ASSERT_TRUE(f.kept) << f.note;
    const double h0 = parameter(r.report, "star_height_kpc", false), h1 = parameter(r.report, "star_height_kpc", true);
    EXPECT_NEAR(h0, 2.0 * so.star_height_kpc, 0.3 * so.star_height_kpc); // the start is what the test set up
    EXPECT_DOUBLE_EQ(r0.report.parameters.star_height_kpc, h0);
    EXPECT_DOUBLE_EQ(r.report.parameters.star_height_kpc, h1);
    EXPECT_DOUBLE_EQ(r.report.parameters.dust_height_kpc, parameter(r.report, "dust_height_kpc", true));
    EXPECT_DOUBLE_EQ(r.report.parameters.cloud_aspect, parameter(r.report, "cloud_aspect", true));
    for (const auto& p : f.parameters) EXPECT_TRUE(p.after >= p.lo && p.after <= p.hi) << p.name << " " << p.after;
    const double g0 = r0.report.fit.observed_psnr_db[1], g1 = r.report.fit.observed_psnr_db[1];
    EXPECT_GT(g1, g0 + 0.3);

    const Bounds& tb = ob.tb;
    const ImageRGB t = side(ob.g.volume, tb);
    std::printf("refine: star height %.3f -> %.3f kpc (truth %.3f), dust %.3f -> %.3f (truth %.3f); observed G %.2f -> %.2f dB; "
                "80 deg against the truth %.2f -> %.2f dB; %d evaluations, %.2f s\n",
                h0, h1, so.star_height_kpc, parameter(r.report, "dust_height_kpc", false), parameter(r.report, "dust_height_kpc", true),
                so.dust_height_kpc, g0, g1, test::gainPsnrG(side(r0.volume, tb), t), test::gainPsnrG(side(r.volume, tb), t), f.evaluations,
                f.seconds);
}

TEST(Recon3d, TheTextureIsAsStrongAsTheObservedResidual)
{
    // With --no-noise the volume is smooth in z: no amplitude, no residual. By default the star light's amplitude is
    // the noise-free volume's observed-view residual (relative RMS), computed here on the full-resolution observed
    // view of the --no-noise run (the stage measures it on a coarse copy: within 25%), and so is the dust's. The
    // face-on fit is the same bit for bit (the maps D and S); the volume seen from 80 degrees and close up differs
    // from the smooth one, and the close-up has more fine structure (the curtains broken up).
    ReconOptions o = options60(1.0);
    o.noise = false;
    const ReconResult smooth = reconstruct(o);
    EXPECT_EQ(smooth.report.parameters.star_noise, 0.0);
    EXPECT_EQ(smooth.report.parameters.dust_noise, 0.0);
    EXPECT_TRUE(std::isnan(smooth.report.parameters.noise_observed_residual));
    double ssd = 0.0, energy = 0.0;
    for (size_t q = 0; q < smooth.observed.data.size(); ++q) {
        const double t = smooth.observed_target.data[q], v = smooth.observed.data[q];
        if (!std::isfinite(t)) continue;
        ssd += (v - t) * (v - t), energy += t * t;
    }
    const double residual = std::sqrt(ssd / energy);

    o.noise = true;
    const ReconResult tex = reconstruct(o);
    const auto& p = tex.report.parameters;
    std::printf("texture: observed residual %.4f (here, full resolution: %.4f); star noise %.3f, dust noise %.3f, scale %.3f kpc "
                "(voxel %.3f)\n",
                p.noise_observed_residual, residual, p.star_noise, p.dust_noise, p.noise_scale_kpc, p.voxel_kpc);
    EXPECT_NEAR(p.noise_observed_residual, residual, 0.25 * residual);
    EXPECT_DOUBLE_EQ(p.star_noise, std::min(0.5, p.noise_observed_residual));
    EXPECT_DOUBLE_EQ(p.dust_noise, p.star_noise);
    EXPECT_NEAR(p.noise_scale_kpc, 8.0 * p.voxel_kpc, 1e-9);
    EXPECT_EQ(tex.D, smooth.D);
    EXPECT_EQ(tex.S, smooth.S);
    const ImageRGB a = side(tex.volume, observation60().tb), b = side(smooth.volume, observation60().tb);
    const ImageRGB ca = closeUp(tex.volume), cb = closeUp(smooth.volume);
    const double p80 = psnr(a, b).y, pc = psnr(ca, cb).y;
    std::printf("texture: with against without, 80 deg %.2f dB, close-up %.2f dB; close-up fine-scale energy %.4g with, %.4g without\n", p80, pc,
                fineEnergy(ca), fineEnergy(cb));
    EXPECT_LT(p80, 55.0); // identical volumes give infinity, a fine-scale ratio of 1
    EXPECT_LT(pc, 55.0);
    EXPECT_GT(fineEnergy(ca), 1.01 * fineEnergy(cb));
}

TEST(Recon3d, AlongTheValleyOnlyAFitNoWorseFaceOnAndNearerInTheObservedViewIsKept)
{
    // The face-on view fixes the product of the star colour and the direct emission better than either (README, Known
    // limits). With --valley the last level is fitted again with epsilon held at 2 and 4, then 1/2 and 1/4 times the free
    // fit's (in each direction while the steps are admissible); a candidate is admissible only if its face-on objective is no higher than the free fit's, and of those the one
    // nearest in the observed view replaces the free fit only when it is nearer than it. Truth: the synthetic galaxy's
    // own epsilon (synth's default), which a model that matches the photograph must keep within a factor of 2, and the
    // free reconstruction, which the result may not fit worse face-on nor see farther in the observed view.
    const Observation& ob = observation60();
    ReconOptions o = options60(1.0);
    const ReconResult r0 = reconstruct(o);
    EXPECT_FALSE(r0.report.valley.ran);
    o.valley = true;
    const ReconResult r = reconstruct(o);
    const ReconReport::Valley& v = r.report.valley;
    ASSERT_TRUE(v.ran) << v.note;
    ASSERT_GE(v.candidates.size(), 2u); // one step up and one down at least
    ASSERT_LE(v.candidates.size(), 4u);
    EXPECT_DOUBLE_EQ(v.free_direct_emission, r0.report.parameters.direct_emission);
    EXPECT_DOUBLE_EQ(v.free_objective, r0.report.fit.objective);
    double best = v.free_observed_ssd;
    for (const auto& c : v.candidates) {
        EXPECT_EQ(c.admissible, c.objective <= v.free_objective) << c.direct_emission;
        if (c.admissible) best = std::min(best, c.observed_ssd);
        std::printf("valley: epsilon %.3f objective %.5f (free %.5f) observed SSD %.5g (free %.5g)%s\n", c.direct_emission, c.objective,
                    v.free_objective, c.observed_ssd, v.free_observed_ssd, c.admissible ? "" : ", not admissible");
    }
    EXPECT_EQ(v.moved, best < v.free_observed_ssd);
    if (v.moved) {
        EXPECT_LE(r.report.fit.objective, r0.report.fit.objective);
        EXPECT_GE(r.report.fit.observed_psnr_db[1], r0.report.fit.observed_psnr_db[1] - 0.05);
    } else {
        EXPECT_EQ(r.D, r0.D);
        EXPECT_DOUBLE_EQ(r.report.parameters.direct_emission, r0.report.parameters.direct_emission);
    }
    const double eps = r.report.parameters.direct_emission, truth = ob.so.direct_emission;
    std::printf("valley: epsilon %.3f -> %.3f (truth %.3f), observed G %.2f -> %.2f dB, %s, %.2f s\n", v.free_direct_emission, eps, truth,
                r0.report.fit.observed_psnr_db[1], r.report.fit.observed_psnr_db[1], v.note.c_str(), v.seconds);
    EXPECT_GT(eps, 0.5 * truth);
    EXPECT_LT(eps, 2.0 * truth);
}

TEST(Recon3d, AlongTheValleyAPhotographsObservedViewComesNearer)
{
    // M64 (tests/data/real), whose free fit ends at epsilon 0.45: at 4 times that its face-on objective is lower and
    // its observed view nearer the photograph (measured with the CLI at standard: +0.7 dB in each channel). The
    // photograph itself is the truth: the observed view's PSNR is against it. (NGC 3621 was this test's galaxy until
    // its close double stars went: its free fit then ended 0.6 dB nearer, and nothing along the valley was admissible.)
    ReconOptions o;
    o.visible = std::string(GALAXYVDB_TEST_DATA) + "/real/m64.png"; // standard quality, as measured
    const ReconResult r0 = reconstruct(o);
    o.valley = true;
    const ReconResult r = reconstruct(o);
    const ReconReport::Valley& v = r.report.valley;
    ASSERT_TRUE(v.ran) << v.note;
    for (const auto& c : v.candidates)
        std::printf("valley: epsilon %.3f objective %.4f (free %.4f) observed SSD %.5g (free %.5g)%s\n", c.direct_emission, c.objective,
                    v.free_objective, c.observed_ssd, v.free_observed_ssd, c.admissible ? "" : ", not admissible");
    std::printf("valley: %s; observed %.2f/%.2f/%.2f -> %.2f/%.2f/%.2f dB, %.2f s\n", v.note.c_str(), r0.report.fit.observed_psnr_db[0],
                r0.report.fit.observed_psnr_db[1], r0.report.fit.observed_psnr_db[2], r.report.fit.observed_psnr_db[0],
                r.report.fit.observed_psnr_db[1], r.report.fit.observed_psnr_db[2], v.seconds);
    ASSERT_TRUE(v.moved) << v.note;
    EXPECT_LE(r.report.fit.objective, r0.report.fit.objective);
    for (int ch = 0; ch < 3; ++ch) EXPECT_GT(r.report.fit.observed_psnr_db[ch], r0.report.fit.observed_psnr_db[ch] + 0.5) << ch;
}
