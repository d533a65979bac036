// The reconstruction end to end (recon/recon.h) and its parts (recon/shape.h, recon/fit_maps.h), each
// against an independent truth: the reference ray-marcher for the column model, the known geometry and
// the noise-free synthetic galaxy for the round trip, exact equality for determinism.
#include "galaxy/core/error.h"
#include "galaxy/core/format.h"
#include "galaxy/image/image_io.h"
#include "galaxy/image/metrics.h"
#include "galaxy/recon/recon.h"
#include "galaxy/recon/recon_stages.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"
#include "galaxy/vdb/volume_io.h"
#include "recon/gain_psnr.h"
#include "recon/synthetic_photo.h"
#include "recon/test_images.h"
#include "test_fits.h"
#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <glm/trigonometric.hpp>
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include <unistd.h>

using namespace galaxy;
namespace fs = std::filesystem;

namespace {

// A synthetic galaxy seen at a known inclination and position angle, with its star light on the same grid.
struct SyntheticObservation {
    std::string visible, stars, dust;
    double inclination = 50.0, pa = 30.0;
};

const SyntheticObservation& observation()
{
    static const SyntheticObservation o = [] {
        SyntheticObservation ob;
        // One folder per process: ctest -j runs the cases as parallel processes, each building this.
        const std::string dir = test::scratchDir("recon_synthetic_" + std::to_string(::getpid()));
        SynthOptions so;
        so.resolution = 128;
        const SynthResult g = synthesizeGalaxy(so, {.entries = 41, .photons = 20000});
        CameraSpec cam;
        cam.width = cam.height = 256;
        cam.inclination_deg = ob.inclination;
        cam.roll_deg = -ob.pa; // the line of nodes appears at -roll from the image +x axis (camera.h frame)
        const Bounds b = activeWorldBounds(g.volume);
        ob.visible = dir + "/visible.exr";
        writeExr(ob.visible, RayMarcher(g.volume).render(Camera(cam, b)), false);
        // Star light alone: no dust, direct light only, white.
        GalaxyVolume stars = g.volume;
        stars.density = openvdb::FloatGrid::create(0.0f);
        stars.density->setTransform(g.volume.density->transform().copy());
        stars.model.direct_emission = 1.0;
        stars.model.star_color = glm::vec3(1.0f);
        ob.stars = dir + "/stars.exr";
        writeExr(ob.stars, RayMarcher(stars).render(Camera(cam, b)), false);
        // "Dust emission": the dust itself glowing, no extinction (what an 8/24 um image shows).
        GalaxyVolume glow = stars;
        glow.illumination = g.volume.density->deepCopy();
        glow.illumination->setName("illumination");
        ob.dust = dir + "/dust.exr";
        writeExr(ob.dust, RayMarcher(glow).render(Camera(cam, b)), false);
        return ob;
    }();
    return o;
}

ReconOptions syntheticOptions()
{
    ReconOptions r;
    r.visible = observation().visible;
    r.stars = observation().stars;
    r.quality = Quality::Draft;
    r.table = {.entries = 41, .photons = 20000};
    // q0 stays at its default, 0.2: the synthetic disk's h_z / h_R is about 0.1, so its isophotes are rounder than
    // cos i (with q0 = 0 the inclination comes out 47 instead of 50 degrees).
    return r;
}

const ReconResult& syntheticRecon()
{
    static const ReconResult r = reconstruct(syntheticOptions());
    return r;
}

// A 24 x 24 disk: star light exp(-3 r), dust dustPeak exp(-2 r) rippled along x (r in map half-widths).
FaceOnMaps smallDisk(double dustPeak)
{
    FaceOnMaps maps;
    maps.n = 24;
    maps.D.resize(24 * 24);
    maps.S.resize(24 * 24);
    for (int j = 0; j < 24; ++j)
        for (int i = 0; i < 24; ++i) {
            const double r = std::hypot(i - 11.5, j - 11.5) / 12.0;
            maps.D[j * 24 + i] = float(dustPeak * std::exp(-2.0 * r) * (1.0 + 0.5 * std::sin(i * 0.7)));
            maps.S[j * 24 + i] = float(std::exp(-3.0 * r));
        }
    return maps;
}

// Its shape: voxel 0.5 kpc (the dust is thinner than a voxel, the stars a few voxels thick), every column active.
ShapeOptions smallDiskShape()
{
    ShapeOptions so;
    so.radius_kpc = 6.0;
    so.active_fraction = 0.0;
    return so;
}

} // namespace

TEST(Recon, ColumnModelMatchesTheReferenceRayMarcher)
{
    // The fit's per-column march against RayMarcher on the volume built from the same columns.
    const ModelParams& model = test::fastModel();
    FaceOnMaps maps = smallDisk(3.0);
    const ShapeOptions so = smallDiskShape();
    estimateBulge(maps, so);
    const ShapeColumns cols = buildColumns(maps, so);
    ModelParams m = model;
    m.star_color = glm::vec3(0.9f, 0.8f, 0.7f);
    m.direct_emission = 0.3;
    const GalaxyVolume vol = buildVolume(maps, cols, so, m);
    CameraSpec face;
    face.width = face.height = 24;
    const ImageRGB ref = RayMarcher(vol).render(Camera(face, shapeBounds(cols)));
    const std::vector<float> col = renderColumns(cols, maps.D, {m.star_color, m.direct_emission}, m, 1e-4f);
    double maxRel = 0, peak = 0;
    for (float v : ref.data) peak = std::max(peak, double(v));
    for (size_t q = 0; q < col.size(); ++q) maxRel = std::max(maxRel, std::abs(double(col[q]) - ref.data[q]) / peak);
    std::printf("column model vs RayMarcher: max |diff| / peak = %.2e\n", maxRel);
    EXPECT_GT(peak, 0.0);
    EXPECT_LT(maxRel, 1e-5);
}

TEST(Recon, TheFitReportsTheObjectiveOfItsMaps)
{
    // A target rendered from known maps and colours (s = 0.9, 0.8, 0.7, eps = 0.3), fitted from half the dust and grey
    // colours: the objective the fit reports is the SSD recomputed here from its maps by renderColumns (the global
    // step evaluates the colours from sums over the texels; with the bounds inactive the penalties are 0), and the
    // image is reproduced. Not the colours themselves: a brighter star colour with more dust, or more direct light
    // with less, renders almost the same (this fit ends near s = 0.33, eps = 0.8 with and without the colours'
    // extrapolation, at an SSD of 3e-5 of the image's energy).
    const ModelParams& model = test::fastModel();
    FaceOnMaps maps = smallDisk(1.5);
    const ShapeOptions so = smallDiskShape();
    estimateBulge(maps, so);
    const ShapeColumns cols = buildColumns(maps, so);
    const ColourParams truth{glm::vec3(0.9f, 0.8f, 0.7f), 0.3};
    FitTarget target{24, renderColumns(cols, maps.D, truth, model, 1e-4f), glm::vec3(1.0f)};
    std::vector<float> D0(maps.D.size());
    for (size_t q = 0; q < D0.size(); ++q) D0[q] = 0.5f * maps.D[q];
    MapFitSettings s;
    s.ftol = 1e-9;
    s.max_sweeps = 40;
    s.d_tol = 1e-6;
    const MapFitOutcome out = fitLevel(target, cols, D0, {glm::vec3(0.5f), 0.1}, model, s, 0, 0.0, {});
    const std::vector<float> fit = renderColumns(cols, out.D, out.colours, model, 1e-4f);
    double ssd = 0, energy = 0;
    for (size_t q = 0; q < fit.size(); ++q) ssd += std::pow(double(fit[q]) - target.rgb[q], 2), energy += std::pow(double(target.rgb[q]), 2);
    std::printf("fit of known maps: objective %.3e, recomputed SSD %.3e (of %.3e), s %.4f %.4f %.4f eps %.4f\n", out.objective, ssd, energy,
                out.colours.star_colour.x, out.colours.star_colour.y, out.colours.star_colour.z, out.colours.direct_emission);
    EXPECT_NEAR(out.objective, ssd, 1e-9 * energy + 1e-6 * ssd);
    EXPECT_LT(ssd, 1e-4 * energy);
}

TEST(Recon, ShapeKeepsTheFaceOnColumnIntegrals)
{
    // sum_k kappa_V l = D and sum_k L_ill = S for every column, whatever the noise and scale heights.
    FaceOnMaps maps;
    maps.n = 16;
    maps.D.assign(256, 0.0f);
    maps.S.assign(256, 0.0f);
    for (int t = 0; t < 256; ++t) {
        maps.D[t] = 0.1f * (t % 17);
        maps.S[t] = 0.05f * (t % 13);
    }
    ShapeOptions so;
    so.radius_kpc = 4.0;
    so.dust_noise = 0.9;
    so.star_noise = 0.5;
    estimateBulge(maps, so);
    const ShapeColumns c = buildColumns(maps, so);
    for (int t = 0; t < 256; ++t) {
        double dz = 0, sz = 0;
        for (int k = 0; k < c.nz; ++k) {
            dz += maps.D[t] * c.wColumn(t)[k] * c.voxel_kpc;
            sz += c.LColumn(t)[k];
        }
        ASSERT_NEAR(dz, maps.D[t], 1e-5 * (1 + maps.D[t]));
        ASSERT_NEAR(sz, maps.S[t], 1e-5 * (1 + maps.S[t]));
    }
}

TEST(Recon, SyntheticRoundTripRecoversGeometryAndImage)
{
    const ReconResult& r = syntheticRecon();
    const auto& g = r.report.deprojection;
    const auto& f = r.report.fit;
    std::printf("synthetic: inclination %.2f (true %.1f), PA %.2f (true %.1f), PSNR %.2f %.2f %.2f dB, %.2f s\n",
                g.inclination_deg, observation().inclination, g.position_angle_deg,
                observation().pa, f.psnr_db[0], f.psnr_db[1], f.psnr_db[2],
                r.report.total_seconds);
    EXPECT_NEAR(g.inclination_deg, observation().inclination, 2.0);
    EXPECT_NEAR(g.position_angle_deg, observation().pa, 3.0);
    for (int c = 0; c < 3; ++c) EXPECT_GE(f.psnr_db[c], 40.0) << "channel " << c;
    // The reported PSNR is the reference renderer's, recomputed here from the images.
    const glm::dvec3 p = psnr(r.render_final, r.deprojected);
    EXPECT_NEAR(p.x, f.psnr_db[0], 1e-9);
}

namespace {

// Voxel-by-voxel equality of two float grids (values and topology).
bool sameGrid(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b)
{
    if (a.activeVoxelCount() != b.activeVoxelCount()) return false;
    auto acc = b.getConstAccessor();
    for (auto it = a.cbeginValueOn(); it; ++it) {
        if (!acc.isValueOn(it.getCoord()) || acc.getValue(it.getCoord()) != *it) return false;
    }
    return true;
}

} // namespace

TEST(Recon, SameInputsAndSeedGiveAnIdenticalVolume)
{
    // A second run, on one thread instead of all: the same grids and metadata (the date aside), and after
    // writing, the same file content read back.
    ReconOptions o = syntheticOptions();
    o.threads = 1;
    const ReconResult b = reconstruct(o);
    const ReconResult& a = syntheticRecon();
    EXPECT_TRUE(sameGrid(*a.volume.density, *b.volume.density));
    EXPECT_TRUE(sameGrid(*a.volume.illumination, *b.volume.illumination));
    auto pa = a.volume.provenance, pb = b.volume.provenance;
    pa.erase("date");
    pb.erase("date");
    EXPECT_EQ(pa, pb);
    EXPECT_EQ(a.volume.model.star_color, b.volume.model.star_color);
    EXPECT_EQ(a.volume.model.direct_emission, b.volume.model.direct_emission);
    const std::string dir = test::scratchDir("recon_determinism");
    writeVolume(dir + "/a.vdb", a.volume);
    writeVolume(dir + "/b.vdb", b.volume);
    const GalaxyVolume ra = readVolume(dir + "/a.vdb"), rb = readVolume(dir + "/b.vdb");
    EXPECT_TRUE(sameGrid(*ra.density, *rb.density));
    EXPECT_TRUE(sameGrid(*ra.illumination, *rb.illumination));
    // A different seed changes the noise, hence the grids.
    o.shape.seed = 2;
    const ReconResult c = reconstruct(o);
    EXPECT_FALSE(sameGrid(*a.volume.density, *c.volume.density));
}

TEST(Recon, AThreadCountOfItsOwnLeavesTheCallersSettingAlone)
{
    // threads = 1 runs the stages in an arena of one thread: inside the call the arena has one slot while the
    // process-wide limit stays the caller's (a tbb::global_control would have set it to 1 for every thread), and
    // after it both are as before.
    const int arenaBefore = tbb::this_task_arena::max_concurrency();
    const size_t limitBefore = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
    ReconOptions o = syntheticOptions();
    o.map_res = 16;
    o.threads = 1;
    int insideArena = -1;
    size_t insideLimit = 0;
    const ReconResult r = reconstruct(o, [&](const ReconProgress&) {
        insideArena = tbb::this_task_arena::max_concurrency();
        insideLimit = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
    });
    EXPECT_EQ(insideArena, 1);
    EXPECT_EQ(insideLimit, limitBefore);
    EXPECT_EQ(tbb::this_task_arena::max_concurrency(), arenaBefore);
    EXPECT_EQ(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism), limitBefore);
    EXPECT_EQ(r.report.threads, 1);
}

TEST(Recon, TheReportReadsBackFromItsJson)
{
    // fit.json's text through the typed reader and back: the same text, field for field.
    const ReconReport& rep = syntheticRecon().report;
    const std::string text = toJson(rep).dump(2);
    const ReconReport back = reconReportFromJson(nlohmann::json::parse(text));
    EXPECT_EQ(toJson(back).dump(2), text);
    EXPECT_EQ(back.fit.psnr_db, rep.fit.psnr_db);
    EXPECT_EQ(back.deprojection.ellipses.size(), rep.deprojection.ellipses.size());
    ASSERT_FALSE(back.fit.convergence.empty());
    EXPECT_EQ(back.fit.convergence.back().evaluations, rep.fit.convergence.back().evaluations);
    EXPECT_EQ(back.total_seconds, rep.total_seconds);
    EXPECT_EQ(back.stage_seconds, rep.stage_seconds);
    EXPECT_EQ(nlohmann::json::parse(text)["galaxyvdb"], "recon"); // what an output folder is recognised by

    // A channel that was not fitted is null in the file and NaN read back; a missing key keeps its default.
    ReconReport mono;
    mono.fit.psnr_db = {ReconReport::none, 31.5, ReconReport::none};
    const nlohmann::json j = nlohmann::json::parse(toJson(mono).dump());
    EXPECT_TRUE(j["fit"]["psnr_db"][0].is_null());
    EXPECT_EQ(j["fit"]["psnr_db"][1], 31.5);
    EXPECT_FALSE(j.contains("vdb_file_bytes"));
    const ReconReport m = reconReportFromJson(j);
    EXPECT_TRUE(std::isnan(m.fit.psnr_db[0]) && std::isnan(m.fit.psnr_db[2]));
    EXPECT_EQ(m.fit.psnr_db[1], 31.5);
    const ReconReport partial = reconReportFromJson(nlohmann::json::parse(R"({"fit": {"map_res": 64}})"));
    EXPECT_EQ(partial.fit.map_res, 64);
    EXPECT_EQ(partial.active_voxels.density, -1);
    EXPECT_EQ(partial.vdb_file_bytes, -1);
}

TEST(Recon, BlanksNegativeSkyAndSaturationAreHandled)
{
    // The synthetic observation with NaN blanks (scattered pixels and a block), a negative sky offset and
    // a clipped (saturated) core: the reconstruction runs, its outputs are finite, the geometry holds.
    ImageRGB img = readExr(observation().visible);
    float peak = 0;
    for (float v : img.data) peak = std::max(peak, v);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            float* p = img.pixel(x, y);
            for (int c = 0; c < 3; ++c) p[c] = std::min(p[c], 0.3f * peak) - 0.002f * peak; // saturated core, sky < 0
            if ((x * 7 + y * 13) % 97 == 0 || (x > 20 && x < 30 && y > 200 && y < 215))
                p[0] = p[1] = p[2] = std::numeric_limits<float>::quiet_NaN();
        }
    const std::string path = test::scratchDir("recon_blanks") + "/visible.exr";
    writeExr(path, img, false);
    ReconOptions o = syntheticOptions();
    o.visible = path;
    const ReconResult r = reconstruct(o);
    const auto& g = r.report.deprojection;
    EXPECT_NEAR(g.inclination_deg, observation().inclination, 4.0);
    EXPECT_NEAR(g.position_angle_deg, observation().pa, 5.0);
    for (float v : r.render_final.data) ASSERT_TRUE(std::isfinite(v));
    for (float v : r.D) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f);
    for (int c = 0; c < 3; ++c) EXPECT_GT(r.report.fit.psnr_db[c], 30.0);
}

TEST(Recon, BadInputIsAClearError)
{
    const std::string dir = test::scratchDir("recon_bad");
    const auto expectError = [&](ReconOptions o, const std::string& needle) {
        try {
            reconstruct(o);
            ADD_FAILURE() << "no error for " << needle;
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        }
    };
    ReconOptions o = syntheticOptions();
    o.stars.clear();
    // All zero.
    writeExr(dir + "/zero.exr", ImageRGB(64, 64), false);
    o.visible = dir + "/zero.exr";
    expectError(o, "zero.exr");
    // Noise without a galaxy.
    ImageRGB noise(64, 64);
    std::uint32_t h = 1;
    for (float& v : noise.data) { h = h * 1664525u + 1013904223u; v = float(h >> 8) / float(1u << 24); }
    writeExr(dir + "/noise.exr", noise, false);
    o.visible = dir + "/noise.exr";
    expectError(o, "noise.exr");
    // Bands of different sizes.
    o.visible = observation().visible;
    o.stars = dir + "/noise.exr";
    expectError(o, "noise.exr");
    // Unreadable.
    o.stars.clear();
    o.visible = dir + "/missing.png";
    expectError(o, "missing.png");
    // Beyond the edge-on limit: an override of 85 degrees names the limit and the override.
    o.visible = observation().visible;
    o.preprocess.deproject.inclination_deg = 85.0;
    expectError(o, "75");
    // Dust weights that do not match the images.
    o.preprocess.deproject.inclination_deg.reset();
    o.dust = {observation().stars};
    o.dust_weights = {1.0, 2.0};
    expectError(o, "dust weight");
}

TEST(Recon, DustBandGivesABetterStartThanTheColourExcess)
{
    // The multi-band path: a dust image on the same grid initialises D; its initial render is closer to
    // the input than the colour-excess guess, and the fit still reaches the same quality.
    ReconOptions o = syntheticOptions();
    o.dust = {observation().dust};
    const ReconResult r = reconstruct(o);
    const ReconResult& ce = syntheticRecon();
    EXPECT_NE(r.report.bands.initial_dust.find("dust bands"), std::string::npos);
    EXPECT_NE(ce.report.bands.initial_dust.find("colour excess"), std::string::npos);
    const glm::dvec3 pd = psnr(r.render_initial, r.deprojected), pc = psnr(ce.render_initial, ce.deprojected);
    std::printf("initial PSNR (G): dust band %.2f dB, colour excess %.2f dB; final %.2f dB\n", pd.y, pc.y,
                r.report.fit.psnr_db[1]);
    EXPECT_GT(pd.y, pc.y);
    for (int c = 0; c < 3; ++c) EXPECT_GE(r.report.fit.psnr_db[c], 40.0);
}

TEST(Recon, SingleBandVisibleFitsOneChannelWithAGreyStarColour)
{
    // A monochrome visible image (the G channel of the observation): PSNR only for G, a grey star colour.
    ImageRGB img = readExr(observation().visible);
    const std::string path = test::scratchDir("recon_mono") + "/v.exr";
    {
        std::vector<float> g(size_t(img.width) * img.height);
        for (size_t q = 0; q < g.size(); ++q) g[q] = img.data[3 * q + 1];
        auto out = OIIO::ImageOutput::create(path);
        ASSERT_TRUE(out && out->open(path, OIIO::ImageSpec(img.width, img.height, 1, OIIO::TypeDesc::FLOAT)));
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, g.data()));
        out->close();
    }
    ASSERT_EQ(readBand(path).channels, 1);
    ReconOptions o = syntheticOptions();
    o.visible = path;
    const ReconResult r = reconstruct(o);
    const glm::vec3 s = r.volume.model.star_color;
    EXPECT_EQ(s.x, s.y);
    EXPECT_EQ(s.z, s.y);
    EXPECT_GE(r.report.fit.psnr_db[1], 35.0);
}

TEST(Recon, IsophoteMomentsHoldThePositionAngleOfALowInclinationDisk)
{
    // At 30 degrees the spiral arms pull the intensity-weighted moments off the line of nodes; the outer
    // isophote (--moments isophote) keeps the PA within 3 degrees (intensity: about 6.6 here).
    SynthOptions so;
    so.resolution = 128;
    const SynthResult g = synthesizeGalaxy(so, {.entries = 41, .photons = 20000});
    CameraSpec cam;
    cam.width = cam.height = 256;
    cam.inclination_deg = 30.0;
    cam.roll_deg = -150.0; // PA 150
    const std::string path = test::scratchDir("recon_isophote") + "/v.exr";
    writeExr(path, RayMarcher(g.volume).render(Camera(cam, activeWorldBounds(g.volume))), false);
    PreprocessOptions po;
    po.moments.isophote = true;
    po.ellipse_geometry = false; // the moments' geometry (--moments isophote), not the isophote ellipses
    po.deproject.q0 = 0.0;
    const Preprocessed p = preprocess(readBand(path), po);
    std::printf("isophote moments at i = 30, PA = 150: i %.2f, PA %.2f\n", p.deprojection.geometry.inclination_deg,
                p.deprojection.geometry.pa_deg);
    EXPECT_NEAR(p.deprojection.geometry.pa_deg, 150.0, 3.0);
    EXPECT_NEAR(p.deprojection.geometry.inclination_deg, 30.0, 2.0);
}

// ---- The reconstruction in 3D: scale, thickness, oblique views, the observed view, the galaxy's extent ----

namespace {

// The synthetic observation's true pixel scale: the ortho camera frames the synthetic volume's projected bounds.
double observationKpcPerPx()
{
    SynthOptions so;
    so.resolution = 128;
    static const double k = [&] {
        const SynthResult g = synthesizeGalaxy(so, {.entries = 41, .photons = 20000});
        CameraSpec cam;
        cam.width = cam.height = 256;
        cam.inclination_deg = observation().inclination;
        cam.roll_deg = -observation().pa;
        return Camera(cam, activeWorldBounds(g.volume)).orthoWidth() / cam.width;
    }();
    return k;
}

const SynthResult& truthGalaxy()
{
    static const SynthResult g = [] {
        SynthOptions so;
        so.resolution = 128;
        return synthesizeGalaxy(so, {.entries = 41, .photons = 20000});
    }();
    return g;
}

// The synthetic observation's options in real kpc (its distance and pixel scale given) with the truth's own
// thickness ratio h_R / h_z = 3.5 / 0.35.
ReconOptions scaledOptions()
{
    ReconOptions o = syntheticOptions();
    o.pixel_scale_arcsec = 1.0;
    o.distance_mpc = observationKpcPerPx() * 206264.806247 / 1e3;
    o.thickness_ratio = SynthOptions{}.disk_scale_kpc / SynthOptions{}.star_height_kpc;
    return o;
}

// Its reconstruction, and the one from its visible image alone (what a photograph gives).
const ReconResult& scaledRecon()
{
    static const ReconResult r = reconstruct(scaledOptions());
    return r;
}

ReconOptions visibleOnlyOptions()
{
    ReconOptions o = scaledOptions();
    o.stars.clear();
    return o;
}

const ReconResult& visibleOnlyRecon()
{
    static const ReconResult r = reconstruct(visibleOnlyOptions());
    return r;
}

// Perspective view from a fixed pose, the same for any volume (the framing does not depend on its bounds).
ImageRGB viewFrom(const GalaxyVolume& v, double incl_deg)
{
    CameraSpec c;
    c.type = CameraType::Perspective;
    c.width = 160;
    c.height = 96;
    c.fov_deg = 40.0;
    c.explicit_pose = true;
    const double a = incl_deg * M_PI / 180.0, d = 45.0;
    c.position = {0.0, -d * std::sin(a), d * std::cos(a)};
    c.look_at = {0.0, 0.0, 0.0};
    c.up_hint = incl_deg > 89.0 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
    return RayMarcher(v).render(Camera(c, activeWorldBounds(v)));
}


} // namespace

TEST(Recon3d, DistanceAndPixelScaleGiveRealKpc)
{
    const ReconResult& r = scaledRecon();
    const auto& s = r.report.scale;
    EXPECT_EQ(s.method, "distance");
    EXPECT_NEAR(r.kpc_per_px, observationKpcPerPx(), 1e-9 * observationKpcPerPx());
    // The measured disk scale length is the synthetic disk's 3.5 kpc (stars band: its exponential, tapered at the edge).
    std::printf("scale: %.4f kpc/px, h_R %.2f kpc (truth 3.5), map half-width %.2f kpc\n", r.kpc_per_px,
                s.disk_scale_length_kpc, s.map_radius_kpc);
    EXPECT_NEAR(s.disk_scale_length_kpc, 3.5, 0.7);
    EXPECT_NE(r.volume.provenance.at("length_unit_note").find("distance"), std::string::npos);
}

TEST(Recon3d, WithoutADistanceTheScaleLengthIsAssumed)
{
    const ReconResult& r = syntheticRecon();
    const auto& s = r.report.scale;
    EXPECT_EQ(s.method, "scale length");
    EXPECT_NEAR(s.disk_scale_length_kpc, 3.0, 1e-9);
    EXPECT_NEAR(s.kpc_per_px * s.disk_scale_length_px, 3.0, 1e-9);
    EXPECT_NE(r.volume.provenance.at("length_unit_note").find("assumed"), std::string::npos);
}

TEST(Recon3d, BadDistanceOrPixelScaleIsRefused)
{
    for (double bad : {0.0, -3.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
        ReconOptions o = syntheticOptions();
        o.distance_mpc = bad;
        try {
            reconstruct(o);
            ADD_FAILURE() << "distance " << bad << " accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("--distance-mpc"), std::string::npos) << e.what();
        }
        o.distance_mpc = 10.0;
        o.pixel_scale_arcsec = bad;
        EXPECT_THROW(reconstruct(o), InputError);
    }
    // A distance without any pixel scale (an EXR has no WCS) names the missing piece.
    ReconOptions o = syntheticOptions();
    o.distance_mpc = 10.0;
    try {
        reconstruct(o);
        ADD_FAILURE() << "distance without a pixel scale accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("--pixel-scale-arcsec"), std::string::npos) << e.what();
    }
}

TEST(Recon3d, FitsWcsGivesThePixelScale)
{
    // The synthetic observation's G channel as FITS with CDELT = 1 arcsec: with --distance-mpc the kpc match.
    const ImageRGB img = readExr(observation().visible);
    std::vector<float> g(size_t(img.width) * img.height);
    for (int y = 0; y < img.height; ++y) // FITS row 0 is the bottom
        for (int x = 0; x < img.width; ++x) g[size_t(img.height - 1 - y) * img.width + x] = img.pixel(x, y)[1];
    const std::string path = test::scratchDir("recon_wcs") + "/v.fits";
    test::writeFits<float>(path, FLOAT_IMG, TFLOAT, img.width, img.height, g, [](fitsfile* f, int* st) {
        double c1 = -1.0 / 3600.0, c2 = 1.0 / 3600.0;
        fits_write_key(f, TDOUBLE, "CDELT1", &c1, nullptr, st);
        fits_write_key(f, TDOUBLE, "CDELT2", &c2, nullptr, st);
    });
    ReconOptions o = syntheticOptions();
    o.visible = path;
    o.distance_mpc = observationKpcPerPx() * 206264.806247 / 1e3;
    const ReconResult r = reconstruct(o);
    EXPECT_NEAR(r.kpc_per_px, observationKpcPerPx(), 1e-9 * observationKpcPerPx());
    EXPECT_NE(r.report.scale.pixel_scale_source.find("WCS"), std::string::npos);
}

TEST(Recon3d, ThicknessFollowsTheDiskWithin20Percent)
{
    // A clean exponential disk, h_R = 3 kpc and h_z = 0.3 kpc, dust-free, tapered to 0 at 5.5 h_R, seen at 50 degrees;
    // reconstructed with its distance known and the thickness ratio 10. Light-weighted z_rms / r_rms of the star
    // light, reconstruction against the truth (both measured on their grids the same way).
    const double hR = 3.0, hz = 0.3, l = 0.125;
    const int n = 256, nz = 48;
    const openvdb::CoordBBox box(openvdb::Coord(-n / 2, -n / 2, -nz / 2), openvdb::Coord(n / 2 - 1, n / 2 - 1, nz / 2 - 1));
    DenseGrid kappa(box, 0.0f), light(box, 0.0f);
    for (int x = box.min().x(); x <= box.max().x(); ++x)
        for (int y = box.min().y(); y <= box.max().y(); ++y)
            for (int z = box.min().z(); z <= box.max().z(); ++z) {
                const double r = std::hypot((x + 0.5) * l, (y + 0.5) * l), u = std::clamp((r - 4.5 * hR) / hR, 0.0, 1.0);
                const double taper = 1.0 - u * u * (3.0 - 2.0 * u);
                light.setValue(openvdb::Coord(x, y, z), float(std::exp(-r / hR - std::abs((z + 0.5) * l) / hz) * taper));
            }
    GalaxyVolume truth = volumeFromDense(kappa, light, l, 1e-5);
    truth.model = test::fastModel();
    truth.model.direct_emission = 1.0;
    ReconOptions o = test::photographed(truth, 50.0, -20.0, test::scratchDir("recon_thickness") + "/v.exr");
    o.preprocess = PreprocessOptions{}; // star removal and segmentation as by default
    o.thickness_ratio = hR / hz;
    const ReconResult r = reconstruct(o);
    const double want = lightThicknessRatio(truth), got = lightThicknessRatio(r.volume);
    std::printf("thickness z_rms / r_rms: truth %.4f, reconstruction %.4f (h_R measured %.2f kpc)\n", want, got,
                r.report.scale.disk_scale_length_kpc);
    EXPECT_NEAR(got, want, 0.2 * want);
    EXPECT_NEAR(r.report.scale.disk_scale_length_kpc, hR, 0.15 * hR);
}

TEST(Recon3d, ObliqueViewsMatchTheTruth)
{
    // The views the photograph never saw: 75 degrees and edge-on, truth and reconstruction through the same camera.
    for (double incl : {75.0, 90.0}) {
        const ImageRGB t = viewFrom(truthGalaxy().volume, incl), r = viewFrom(scaledRecon().volume, incl);
        const double p = test::gainPsnrG(r, t);
        std::printf("oblique %.0f deg: PSNR (G, gain-matched) %.2f dB\n", incl, p);
        EXPECT_GT(p, 22.0) << incl;
    }
}

namespace {

// The synthetic observation as an astrophotograph shows it, written as an 8-bit sRGB PNG: 40 foreground stars with a
// core and halo PSF along a stellar locus (four saturating, off and on the disk), a companion in the frame's corner
// joined to the disk by a bridge above 30% of its peak, a sky gradient, noise of 0.2% of the peak, and a stretch
// that clips the core.
std::string hostileObservation()
{
    Band b{Image<float>(readExr(observation().visible))};
    float peak = 0.0f;
    for (float v : b.data) peak = std::max(peak, v);
    for (float& v : b.data) v /= peak;
    const double cx = 0.5 * b.width, cy = 0.5 * b.height, kx = 30.0, ky = 228.0;
    test::addCompanion(b, kx, ky, 0.3, 5.0);
    for (int k = 0; k <= 30; ++k) { // the bridge: soft blobs from the disk's edge (56 px out) to the companion
        const double t = 0.4 + 0.6 * k / 30.0;
        test::addStar(b, cx + t * (kx - cx), cy + t * (ky - cy), 0.12, 3.0);
    }
    std::mt19937 rng(23);
    std::uniform_real_distribution<double> u(6.0, b.width - 6.0), ua(0.0, 1.0);
    for (int k = 0; k < 40; ++k) {
        const double x = u(rng), y = u(rng), amp = k < 4 ? 6.0 : 0.05 + 0.5 * ua(rng), blue = 0.6 + 0.6 * ua(rng);
        const std::array<double, 3> colour{1.0, std::sqrt(blue), blue};
        test::addStar(b, x, y, amp, 1.3, colour);
        test::addStar(b, x, y, 0.04 * amp, 4.0, colour); // the halo
    }
    for (int y = 0; y < b.height; ++y)
        for (int x = 0; x < b.width; ++x)
            for (int c = 0; c < 3; ++c) b.at(x, y, c) += float(0.004 + 2e-5 * x + 1e-5 * y);
    test::addSkyAndNoise(b, 0.0, 0.002, 29);
    std::vector<unsigned char> codes(b.data.size());
    for (size_t q = 0; q < codes.size(); ++q) { // stretched 1.6 times: the core clips at code 255
        const double x = std::clamp(1.6 * double(b.data[q]), 0.0, 1.0);
        codes[q] = static_cast<unsigned char>(std::lround(255.0 * (x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055)));
    }
    const std::string path = test::scratchDir("recon_hostile") + "/photo.png";
    auto out = OIIO::ImageOutput::create(path);
    if (!out || !out->open(path, OIIO::ImageSpec(b.width, b.height, 3, OIIO::TypeDesc::UINT8)) || !out->write_image(OIIO::TypeDesc::UINT8, codes.data()))
        throw std::runtime_error("cannot write " + path);
    out->close();
    return path;
}

// A grazing perspective close-up from inside 1.5 disk radii (the truth's light ends at 14.2 kpc): 20 kpc out, 3 kpc up.
ImageRGB closeUp(const GalaxyVolume& v) { return test::perspectiveView(v, {0.0, -20.0, 3.0}, {0.0, 0.0, 0.0}, 160, 96, 60.0); }

} // namespace

// The issue's "real sky": reconstructed from the hostile photograph of the synthetic galaxy, the volume seen at 80
// degrees, edge-on and close up in perspective matches the truth nearly as well as the one from its clean
// observation (the same pre-processing, star removal and segmentation on, for both): within 2 dB. Measured: 39.12
// against 40.24 dB at 80 degrees, 34.68 against 30.24 edge-on, 36.24 against 35.63 close up. Without the
// segmentation the hostile one's are 28.79, 23.56 and 25.33 dB (the companion and its bridge in the volume, the
// geometry 73 deg); without the star removal 37.86, 30.65 and 33.60.
TEST(Recon3d, FromAHostilePhotographTheVolumeMatchesTheTruthNearlyAsWell)
{
    ReconOptions o = visibleOnlyOptions();
    const ReconResult& clean = visibleOnlyRecon();
    o.visible = hostileObservation();
    const ReconResult hostile = reconstruct(o);
    const GalaxyVolume& truth = truthGalaxy().volume;
    const auto compare = [&](const char* name, const auto& view) {
        const ImageRGB t = view(truth);
        const double c = test::gainPsnrG(view(clean.volume), t), h = test::gainPsnrG(view(hostile.volume), t);
        std::printf("%s against the truth: from the clean observation %.2f dB, from the hostile photograph %.2f dB\n", name, c, h);
        EXPECT_GT(h, c - 2.0) << name;
    };
    compare("80 deg", [](const GalaxyVolume& v) { return viewFrom(v, 80.0); });
    compare("edge-on", [](const GalaxyVolume& v) { return viewFrom(v, 90.0); });
    compare("close-up", [](const GalaxyVolume& v) { return closeUp(v); });
    const Geometry& g = hostile.visible.deprojection.geometry;
    std::printf("hostile photograph: geometry %.2f / %.2f deg (truth %.0f / %.0f), %zu stars removed, %d companions masked\n", g.inclination_deg,
                g.pa_deg, observation().inclination, observation().pa, hostile.visible.stars.stars.size(), hostile.visible.segment.companions);
    EXPECT_NEAR(g.inclination_deg, observation().inclination, 3.0);
    EXPECT_LT(test::paDifference(g.pa_deg, observation().pa), 4.0);
}

namespace {

// The synthetic galaxy's visible image with white noise of `rel` times its peak in every channel (seeded).
std::string noisyObservation(double rel)
{
    ImageRGB img = readExr(observation().visible);
    float peak = 0.0f;
    for (float v : img.data) peak = std::max(peak, v);
    std::mt19937 rng(17);
    std::normal_distribution<float> noise(0.0f, float(rel) * peak);
    for (float& v : img.data) v += noise(rng);
    const std::string path = test::scratchDir("recon_noisy") + "/v.exr";
    writeExr(path, img, false);
    return path;
}

// Beads along the edge-on mid-plane: the RMS of ln G against its 7-pixel running mean along the mid-plane (the view's
// two middle rows, averaged: the camera looks at the centre), where the light is above a tenth of its peak there.
double midPlaneBeads(const ImageRGB& v)
{
    std::vector<double> g(size_t(v.width));
    double peak = 0.0;
    for (int x = 0; x < v.width; ++x) {
        g[size_t(x)] = 0.5 * (v.pixel(x, v.height / 2 - 1)[1] + v.pixel(x, v.height / 2)[1]);
        peak = std::max(peak, g[size_t(x)]);
    }
    double e = 0.0;
    size_t n = 0;
    for (int x = 3; x + 3 < v.width; ++x) {
        double m = 0.0;
        bool ok = true;
        for (int k = -3; k <= 3; ++k) ok &= g[size_t(x + k)] > 0.1 * peak, m += std::log(std::max(1e-30, g[size_t(x + k)])) / 7.0;
        if (!ok) continue;
        const double d = std::log(g[size_t(x)]) - m;
        e += d * d, ++n;
    }
    return n ? std::sqrt(e / n) : 0.0;
}

// A photograph's faint disk is a few noise sigmas per pixel; taken pixel by pixel, its noise becomes the volume's
// structure (speckle, and dust beads along the mid-plane edge-on). The synthetic galaxy's visible image with noise of
// 1% of its peak, reconstructed with the faint disk smoothed (DenoiseOptions, the default) and as taken, against the
// volume the same options make from the noise-free image (what the method makes without noise) and against the
// truth. The other targets' rows are printed for the README's table of the knob.
struct NoisyRow {
    double dustRms = 0, dustSum = 0, beads = 0, observedG = 0;
    std::array<double, 4> vsClean{}, vsTruth{};
};

NoisyRow noisyRow(const ReconResult& r, const ReconResult& clean)
{
    NoisyRow row;
    for (size_t t = 0; t < clean.D.size(); ++t) row.dustRms += std::pow(r.D[t] - clean.D[t], 2), row.dustSum += r.D[t];
    row.dustRms = std::sqrt(row.dustRms / clean.D.size());
    const std::array<double, 4> incl{0.0, 60.0, 80.0, 90.0};
    for (size_t k = 0; k < incl.size(); ++k) {
        const ImageRGB v = viewFrom(r.volume, incl[k]);
        row.vsClean[k] = test::gainPsnrG(v, viewFrom(clean.volume, incl[k]));
        row.vsTruth[k] = test::gainPsnrG(v, viewFrom(truthGalaxy().volume, incl[k]));
    }
    row.beads = midPlaneBeads(viewFrom(r.volume, 90.0));
    row.observedG = r.report.fit.observed_psnr_db[1];
    return row;
}

void printNoisyRow(const std::string& label, const NoisyRow& r)
{
    std::printf("| %s | %.4f | %.0f | %.2f / %.2f / %.2f / %.2f | %.2f / %.2f / %.2f / %.2f | %.3f | %.2f |\n", label.c_str(), r.dustRms,
                r.dustSum, r.vsClean[0], r.vsClean[1], r.vsClean[2], r.vsClean[3], r.vsTruth[0], r.vsTruth[1], r.vsTruth[2], r.vsTruth[3],
                r.beads, r.observedG);
}

} // namespace

TEST(Recon3d, FromANoisyPhotographTheSmoothedFaintDiskIsNearerTheTruth)
{
    ReconOptions o = visibleOnlyOptions();
    const ReconResult& clean = visibleOnlyRecon();
    o.visible = noisyObservation(0.01);
    const double snr = o.preprocess.denoise.snr;
    std::printf("| --smooth-snr | dust map RMS against the noise-free one's | total dust | views 0 / 60 / 80 / 90 deg against the "
                "noise-free reconstruction (dB) | against the truth (dB) | edge-on beads | observed view G (dB) |\n");
    NoisyRow smoothed, taken;
    for (double s : {0.0, 5.0, 10.0, 20.0, 40.0}) {
        o.preprocess.denoise.snr = s;
        o.preprocess.denoise.colour_snr = 4.0 * s;
        const NoisyRow row = noisyRow(reconstruct(o), clean);
        printNoisyRow(s == 0.0 ? "0 (as taken)" : formatNumber(s) + (s == snr ? " (default)" : ""), row);
        if (s == 0.0) taken = row;
        if (s == snr) smoothed = row;
    }
    NoisyRow c = noisyRow(clean, clean);
    printNoisyRow("noise-free image", c);
    std::printf("the truth's edge-on beads %.3f\n", midPlaneBeads(viewFrom(truthGalaxy().volume, 90.0)));
    EXPECT_LT(smoothed.dustRms, 0.5 * taken.dustRms) << "the noise became dust";
    for (size_t k = 0; k < 4; ++k) EXPECT_GT(smoothed.vsClean[k], taken.vsClean[k] + 2.0) << k;
    EXPECT_LT(smoothed.beads, 0.5 * taken.beads) << "the noise made beads";
    EXPECT_GT(smoothed.observedG, taken.observedG);
}

TEST(Recon3d, ObservedViewReproducesTheInput)
{
    const ReconResult& r = syntheticRecon();
    EXPECT_EQ(r.observed.width, r.visible_input.width);
    EXPECT_EQ(r.observed.height, r.visible_input.height);
    const auto& po = r.report.fit.observed_psnr_db;
    std::printf("observed view PSNR %.2f %.2f %.2f dB\n", po[0], po[1], po[2]);
    for (int c = 0; c < 3; ++c) EXPECT_GT(po[c], 30.0);
    // The reported number is the observed render's against its target.
    EXPECT_NEAR(psnr(r.observed, r.observed_target).y, po[1], 1e-9);
}

TEST(Recon3d, NoActiveColumnOutsideTheGalaxy)
{
    // A spiral with a companion: no voxel beyond the map radius, and none of the companion's light above it. The
    // disk goes on behind the companion (its place takes the disk's light at that radius), so the star light there
    // is compared with the point-symmetric place across the centre: the companion's own peak is 100 times the
    // disk's there.
    test::SpiralSpec sp;
    sp.inclination_deg = 40.0;
    sp.pa_deg = 60.0;
    Band b = test::spiralImage(sp);
    const double a = sp.pa_deg * M_PI / 180.0, d = 5.2 * sp.h;
    const double compX = sp.cx + d * std::cos(a + 0.4), compY = sp.cy - d * std::sin(a + 0.4);
    test::addCompanion(b, compX, compY, 0.6, 6.0);
    test::addSkyAndNoise(b, 0.05, 0.002, 3);
    ImageRGB img(b.width, b.height);
    for (size_t q = 0; q < b.pixelCount(); ++q) img.data[3 * q] = img.data[3 * q + 1] = img.data[3 * q + 2] = b.data[q];
    const std::string path = test::scratchDir("recon_extent") + "/v.exr";
    writeExr(path, img, false);
    ReconOptions o;
    o.visible = path;
    o.quality = Quality::Draft;
    o.table = {.entries = 41, .photons = 20000};
    const ReconResult r = reconstruct(o);
    const double R = r.report.scale.map_radius_kpc, l = r.volume.voxelSize();
    // The companion's centre on the disk plane (observed.h's frame, inverted).
    const Geometry& g = r.visible.deprojection.geometry;
    const double pa = g.pa_deg * M_PI / 180.0, ci = std::cos(g.inclination_deg * M_PI / 180.0);
    const double dx = compX - g.cx, dy = g.cy - compY;
    const glm::dvec2 comp((dx * std::cos(pa) + dy * std::sin(pa)) * r.kpc_per_px, (-dx * std::sin(pa) + dy * std::cos(pa)) * r.kpc_per_px / ci);
    size_t beyond = 0;
    double onCompanion = 0.0, mirrored = 0.0, total = 0.0;
    for (auto grid : {r.volume.density, r.volume.illumination})
        for (auto it = grid->cbeginValueOn(); it; ++it) {
            const openvdb::Vec3d p = grid->transform().indexToWorld(it.getCoord());
            beyond += std::hypot(p.x(), p.y()) > R + 2 * l;
            if (grid != r.volume.illumination) continue;
            const double near = 2.0 * 6.0 * r.kpc_per_px;
            total += *it;
            if (std::hypot(p.x() - comp.x, p.y() - comp.y) < near) onCompanion += *it;
            if (std::hypot(p.x() + comp.x, p.y() + comp.y) < near) mirrored += *it;
        }
    std::printf("map radius %.2f kpc, companion at (%.2f, %.2f) kpc: %zu voxels beyond; star light on it %.4g, across the centre %.4g (of %.4g)\n",
                R, comp.x, comp.y, beyond, onCompanion, mirrored, total);
    EXPECT_GE(r.report.deprojection.companions_masked, 1);
    EXPECT_EQ(beyond, 0u);
    EXPECT_LE(onCompanion, 2.0 * mirrored + 1e-6 * total);
}

TEST(Recon3d, StarColourMapRecoversATwoColourGalaxy)
{
    // The synthetic galaxy with a red centre and blue outer disk (star-colour map ratio B/R 0.46 inside 2 kpc, 1.75
    // beyond 6 kpc), seen at 50 degrees: the reconstructed map's B/R contrast between the two regions is the truth's
    // within 25% (dust reddening and the map's smoothing share the colour), and it beats one star colour face-on.
    GalaxyVolume truth = truthGalaxy().volume;
    const auto colour = [](double r) {
        const float t = float(std::clamp((r - 2.0) / 4.0, 0.0, 1.0));
        return openvdb::Vec3s(1.3f - 0.5f * t, 1.0f, 0.6f + 0.8f * t);
    };
    setStarColorPlane(truth, [&](double x, double y) { return colour(std::hypot(x, y)); });
    CameraSpec cam;
    cam.width = cam.height = 256;
    cam.inclination_deg = observation().inclination;
    cam.roll_deg = -observation().pa;
    const std::string path = test::scratchDir("recon_two_colour") + "/v.exr";
    writeExr(path, RayMarcher(truth).render(Camera(cam, activeWorldBounds(truth))), false);
    ReconOptions o = syntheticOptions();
    o.visible = path;
    o.stars.clear();
    o.pixel_scale_arcsec = 1.0;
    o.distance_mpc = observationKpcPerPx() * 206264.806247 / 1e3;
    const ReconResult r = reconstruct(o);
    ASSERT_TRUE(r.volume.star_color_map);
    EXPECT_TRUE(r.volume.star_color_plane) << "recon writes the map as a plane";
    double inner = 0, outer = 0;
    size_t ni = 0, no = 0;
    for (auto it = r.volume.star_color_map->cbeginValueOn(); it; ++it) {
        const openvdb::Vec3d p = r.volume.star_color_map->transform().indexToWorld(it.getCoord());
        const double rho = std::hypot(p.x(), p.y()), br = double((*it)[2]) / std::max(1e-6f, (*it)[0]);
        if (rho < 2.0) inner += br, ++ni;
        if (rho > 6.0 && rho < 9.0) outer += br, ++no;
    }
    ASSERT_GT(ni, 0u);
    ASSERT_GT(no, 0u);
    const double got = (outer / no) / (inner / ni), want = (1.4 / 0.8) / (0.6 / 1.3);
    std::printf("two-colour galaxy: B/R contrast outer/inner %.2f (truth %.2f); face-on PSNR G %.2f dB, one colour %.2f dB\n", got,
                want, r.report.fit.psnr_db[1],
                r.report.star_colour_map.face_on_psnr_db_g_single_colour);
    EXPECT_NEAR(got, want, 0.25 * want);
    EXPECT_GT(r.report.fit.psnr_db[1], r.report.star_colour_map.face_on_psnr_db_g_single_colour);
}

// The synthetic galaxy's visible image as a photograph: 30 field stars in the empty corners (blackbody-like, G between
// R and B: they calibrate the stellar locus) and a little noise; with `knots`, twelve pink knots on the disk, 2 x the
// disk's light under them, pink (Halpha and Hbeta without the green, as in star_colour_tests.cpp).
std::string photoWithKnots(bool knots)
{
    ImageRGB img = readExr(observation().visible);
    float peak = 0.0f;
    for (size_t i = 0; i < img.pixelCount(); ++i) peak = std::max(peak, img.data[3 * i + 1]);
    Band b{Image<float>(img)};
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < 30; ++k) {
        const bool topLeft = k % 2 == 0;
        const double x = topLeft ? 6 + 34 * u(rng) : 216 + 34 * u(rng), y = topLeft ? 6 + 34 * u(rng) : 216 + 34 * u(rng);
        const double blue = 0.6 + 0.6 * u(rng);
        test::addStar(b, x, y, (0.2 + 0.5 * u(rng)) * peak, 1.3, {1.0, std::sqrt(blue), blue});
    }
    const double ca = std::cos(glm::radians(observation().pa)), sa = std::sin(glm::radians(observation().pa));
    const double cosi = std::cos(glm::radians(observation().inclination));
    if (knots)
        for (double r : {-60.0, -48.0, -36.0, -24.0, 24.0, 36.0, 48.0, 60.0, 30.0, -30.0, 42.0, -42.0}) {
            // Along the major axis (the first eight) and, 90 degrees on in the disk, along the minor one
            const bool minor = std::abs(r) == 30.0 || std::abs(r) == 42.0;
            const double x = 127.5 + (minor ? -sa * cosi : ca) * r, y = 127.5 - (minor ? ca * cosi : sa) * r;
            test::addStar(b, x, y, 2.0 * b.at(int(std::lround(x)), int(std::lround(y)), 1), 1.3, {1.0, 0.3, 0.75});
        }
    std::normal_distribution<float> noise(0.0f, 0.001f * peak);
    std::mt19937 rng2(7);
    for (float& v : b.data) v += noise(rng2);
    const std::string path = test::scratchDir(std::string("recon_pink_knots_") + (knots ? "with" : "without")) + "/v.exr";
    ImageRGB out(b.width, b.height);
    out.data = b.data;
    writeExr(path, out, false);
    return path;
}

// Pink HII knots are emission, not dust: the knots leave the dust map where the same photograph without them puts it,
// and the reconstruction still shows them pink. Without their colour taken from around them in the dust fit, the fit
// imitated the pink with dust clumps: here 1.46 times the dust of the photograph without them on the knots' texels
// (now 1.05), and the knots rendered paler (green excess -0.083 against the image's -0.155; now -0.137).
TEST(Recon3d, PinkKnotsAreEmissionNotDust)
{
    ReconOptions o = syntheticOptions();
    o.stars.clear(); // the star light from the visible image's red channel, as from a photograph
    o.pixel_scale_arcsec = 1.0;
    o.distance_mpc = observationKpcPerPx() * 206264.806247 / 1e3;
    o.visible = photoWithKnots(false);
    const ReconResult clean = reconstruct(o);
    o.visible = photoWithKnots(true);
    const ReconResult knots = reconstruct(o);
    ASSERT_EQ(knots.n, clean.n);
    ASSERT_EQ(knots.render_final.width, knots.n);
    // The knots' texels: where the target's red exceeds the photograph's without knots by a fifth, on the disk
    float rMax = 0.0f;
    for (size_t t = 0; t < clean.deprojected.pixelCount(); ++t)
        if (std::isfinite(clean.deprojected.data[3 * t])) rMax = std::max(rMax, clean.deprojected.data[3 * t]);
    double dKnots = 0, dClean = 0, gObserved = 0, gRendered = 0;
    size_t m = 0;
    const auto g = [](const float* c) { return std::log(c[1]) - 0.5 * (std::log(c[0]) + std::log(c[2])); };
    for (int y = 0; y < knots.n; ++y)
        for (int x = 0; x < knots.n; ++x) {
            const float *a = knots.deprojected.pixel(x, y), *b = clean.deprojected.pixel(x, y), *f = knots.render_final.pixel(x, y);
            if (!(b[0] > 0.02f * rMax) || !(a[0] > 1.2f * b[0]) || !(a[1] > 0.0f && a[2] > 0.0f) || !(f[0] > 0.0f && f[1] > 0.0f && f[2] > 0.0f))
                continue;
            const size_t t = size_t(y) * knots.n + x;
            dKnots += knots.D[t], dClean += clean.D[t], gObserved += g(a), gRendered += g(f), ++m;
        }
    ASSERT_GT(m, 12u);
    std::printf("pink knots: %zu compact sources kept, %zu texels, dust %.3f (without knots %.3f), green excess observed %.3f, "
                "rendered %.3f; %zu texels in the colour around them\n",
                knots.report.deprojection.sources_kept_for_colour, m, dKnots / m, dClean / m, gObserved / m, gRendered / m,
                knots.report.bands.knot_texels);
    EXPECT_GE(knots.report.deprojection.sources_kept_for_colour, 8u);
    EXPECT_LT(dKnots, 1.2 * dClean) << "the knots became dust";
    EXPECT_NEAR(gRendered / m, gObserved / m, 0.04) << "the knots are rendered pink";
}

TEST(Recon, FitLevelsHalveWhileEvenAndAtLeast32Texels)
{
    // The one rule that faceOnMaps and the progress plan both use: 256^2 fits at 32, 64, 128 and 256 texels.
    EXPECT_EQ(recon_detail::fitLevels(256, false), 4);
    EXPECT_EQ(recon_detail::fitLevels(512, false), 4); // at most 4 levels: 64 to 512
    EXPECT_EQ(recon_detail::fitLevels(128, false), 3);
    EXPECT_EQ(recon_detail::fitLevels(100, false), 2); // 50, then 25 is below 32
    EXPECT_EQ(recon_detail::fitLevels(70, false), 1);  // 35 is odd
    EXPECT_EQ(recon_detail::fitLevels(256, true), 1);  // the dense fit runs one level
    EXPECT_EQ(recon_detail::levelSize(256, 4, 0), 32);
    EXPECT_EQ(recon_detail::levelSize(256, 4, 3), 256);
}

TEST(Recon, ProgressMovesWithEverySweep)
{
    // M81's last level ran 11 sweeps at one percentage (the share stopped at 3 sweeps a level). Each sweep now moves
    // it, within the level's share (a level weighs as its texels: 256^2 of 32^2 + 64^2 + 128^2 + 256^2).
    const double all = 32.0 * 32 + 64 * 64 + 128 * 128 + 256 * 256, before = (all - 256.0 * 256) / all;
    EXPECT_DOUBLE_EQ(recon_detail::levelProgress(256, 4, 3, 0, 20), before);
    double last = before;
    for (int sweep = 1; sweep <= 20; ++sweep) {
        const double f = recon_detail::levelProgress(256, 4, 3, sweep, 20);
        EXPECT_GT(f, last + 1e-4) << "sweep " << sweep;
        EXPECT_LT(f, 1.0) << "sweep " << sweep;
        last = f;
    }
    EXPECT_NEAR(recon_detail::levelProgress(256, 4, 3, 3, 20), before + (1.0 - before) * (1.0 - std::exp(-1.0)), 1e-12);
}

// The disk scale length sets the kpc scale (without a distance) and so every height: one measured longer than half
// the map's half-width is not an exponential disk's (the light of any photographed disk falls by e^-2 or more from
// the centre to its outer isophote) but a flat, arm- or ring-dominated profile (M51's V band measured 2.5 times the
// half-width, and its volume came out as a slab 0.14 thick), and the half-width / 4 stands in for it.
TEST(Recon, AScaleLengthBeyondHalfTheMapIsNotTakenAsMeasured)
{
    const auto scaleOf = [](double h_texels) {
        recon_detail::Maps M;
        M.n = 64, M.F = 128;
        M.S.resize(size_t(M.n) * M.n);
        for (int j = 0; j < M.n; ++j)
            for (int i = 0; i < M.n; ++i) M.S[size_t(j) * M.n + i] = float(std::exp(-std::hypot(i + 0.5 - 32.0, j + 0.5 - 32.0) / h_texels));
        return recon_detail::physicalScale(ReconOptions{}, Band(128, 128, 1), M);
    };
    const recon_detail::Scale steep = scaleOf(8.0); // the half-width is 4 scale lengths
    EXPECT_TRUE(steep.h_R_measured);
    EXPECT_NEAR(steep.h_R_px, 16.0, 0.8); // 8 texels of 2 px
    const recon_detail::Scale flat = scaleOf(40.0);  // the half-width is 0.8 of one
    EXPECT_FALSE(flat.h_R_measured);
    EXPECT_DOUBLE_EQ(flat.h_R_px, 16.0); // half-width (64 px) / 4
    EXPECT_NEAR(flat.map_radius_kpc, 4.0 * 3.0, 1e-9);
}
