// The refinement in the observed view (recon_stages.h, stage_refine.cpp): the vertical parameters fitted to the
// photograph as the telescope saw it. Truth: a synthetic galaxy of known scale heights, observed at 60 degrees, and
// its own volume seen from the side.
#include "galaxy/image/image_io.h"
#include "galaxy/recon/recon.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"
#include "recon/gain_psnr.h"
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

} // namespace

TEST(Recon3d, RefineFitsTheHeightsToTheObservedViewWithinBounds)
{
    // The synthetic disk has star and dust heights 0.35 and 0.15 kpc; the reconstruction is told a thickness ratio
    // that makes both twice that. With --refine, the observed view (the volume at the measured geometry, as fit.json
    // scores it after the checks) must come at least 0.3 dB closer to the photograph than without, every refined
    // parameter stay within its bounds, and the volume be built with what the report says. Without it nothing runs and
    // the shape is the scaled one. The side view against the truth's is printed: the refinement is biased thin
    // (stage_refine.cpp), which is why it is not the default.
    SynthOptions so;
    so.resolution = 128;
    const SynthResult g = synthesizeGalaxy(so, {.entries = 41, .photons = 20000});
    CameraSpec cam;
    cam.width = cam.height = 256;
    cam.inclination_deg = 60.0;
    cam.roll_deg = -30.0;
    const Bounds tb = activeWorldBounds(g.volume);
    const Camera camera(cam, tb);
    const std::string path = test::scratchDir("recon_refine_" + std::to_string(::getpid())) + "/v.exr";
    writeExr(path, RayMarcher(g.volume).render(camera), false);
    ReconOptions o;
    o.visible = path;
    o.quality = Quality::Draft;
    o.table = {.entries = 41, .photons = 20000};
    o.pixel_scale_arcsec = 1.0;
    o.distance_mpc = camera.orthoWidth() / cam.width * 206264.806247 / 1e3;
    o.thickness_ratio = so.disk_scale_kpc / (2.0 * so.star_height_kpc);
    o.dust_to_star_height = so.dust_height_kpc / so.star_height_kpc;
    o.preprocess.remove_stars = false;
    o.preprocess.segment_galaxy = false;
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

    const ImageRGB t = side(g.volume, tb);
    std::printf("refine: star height %.3f -> %.3f kpc (truth %.3f), dust %.3f -> %.3f (truth %.3f); observed G %.2f -> %.2f dB; "
                "80 deg against the truth %.2f -> %.2f dB; %d evaluations, %.2f s\n",
                h0, h1, so.star_height_kpc, parameter(r.report, "dust_height_kpc", false), parameter(r.report, "dust_height_kpc", true),
                so.dust_height_kpc, g0, g1, test::gainPsnrG(side(r0.volume, tb), t), test::gainPsnrG(side(r.volume, tb), t), f.evaluations,
                f.seconds);
}
