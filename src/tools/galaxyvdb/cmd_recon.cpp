// galaxyvdb recon: images of a spiral galaxy -> a sparse dust and star-light volume (paper §5-6).
#include "commands.h"

#include "galaxy/core/memory.h"

#include "galaxy/core/error.h"
#include "galaxy/core/atomic_dir.h"
#include "galaxy/recon/recon.h"
#include "galaxy/recon/report.h"
#include "galaxy/render/raymarch.h"


#include <atomic>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <array>
#include <sstream>
#include <stdexcept>

namespace galaxyvdb {

namespace {

std::array<double, 2> parseCentre(const std::string& s)
{
    const auto comma = s.find(',');
    try {
        if (comma == std::string::npos) throw std::invalid_argument("no comma");
        size_t a = 0, b = 0;
        const double x = std::stod(s.substr(0, comma), &a), y = std::stod(s.substr(comma + 1), &b);
        if (a != comma || b != s.size() - comma - 1) throw std::invalid_argument("trailing text");
        return {x, y};
    } catch (const std::exception&) {
        throw galaxy::InputError("--center expects X,Y in input pixels, got '" + s + "'");
    }
}

// "44.81/51.84/43.82", or just the G value for a single-band fit (R and B are NaN: null in fit.json).
std::string psnrText(const galaxy::ReconReport::Channels& p)
{
    char buf[64];
    if (std::isnan(p[0]) || std::isnan(p[2])) {
        if (std::isnan(p[1])) return "n/a";
        std::snprintf(buf, sizeof buf, "%.2f (single band)", p[1]);
        return buf;
    }
    std::snprintf(buf, sizeof buf, "%.2f/%.2f/%.2f", p[0], p[1], p[2]);
    return buf;
}

struct ReconCliOptions {
    galaxy::ReconOptions r;
    std::string out, quality = "standard", centre, colorspace, ocio;
    double inclination = -1, pa = -1, maxIncl = 75.0, q0 = 0.2;
    std::uint64_t seed = 1;
    bool quiet = false, dense = false, keepStars = false, noSegment = false, force = false, singleColour = false, bakeEmission = false, floatGrids = false;
    std::string moments = "ellipses";
    double distance = -1, pixelScale = -1;
};

// The library's options from the command line's (`c` says which were given).
galaxy::ReconOptions toReconOptions(const ReconCliOptions& o, const CLI::App& c)
{
    galaxy::ReconOptions r = o.r;
    r.quality = galaxy::parseQuality(o.quality);
    r.shape.seed = o.seed;
    r.dense = o.dense;
    r.input.colorspace = o.colorspace;
    r.input.config = o.ocio;
    r.preprocess.remove_stars = !o.keepStars;
    if (o.moments != "ellipses" && o.moments != "intensity" && o.moments != "isophote")
        throw galaxy::InputError("--moments must be 'ellipses', 'intensity' or 'isophote', got '" + o.moments + "'");
    r.preprocess.moments.isophote = o.moments == "isophote";
    r.preprocess.ellipse_geometry = o.moments == "ellipses";
    r.preprocess.segment_galaxy = !o.noSegment;
    r.colour_map = !o.singleColour;
    // Given at all, a distance or pixel scale must be valid: 0, negative or NaN is an error, not "unset".
    if (c.count("--distance-mpc")) r.distance_mpc = o.distance;
    if (c.count("--pixel-scale-arcsec")) r.pixel_scale_arcsec = o.pixelScale;
    auto& dp = r.preprocess.deproject;
    dp.max_inclination_deg = o.maxIncl;
    dp.limit_name = "--max-inclination DEG";
    dp.override_name = "--inclination DEG";
    dp.q0 = o.q0;
    // Given at all, an override counts: --pa -20 is PA 160 (the library wraps it), --inclination -5 is an error.
    if (c.count("--inclination")) dp.inclination_deg = o.inclination;
    if (c.count("--pa")) dp.pa_deg = o.pa;
    if (!o.centre.empty()) dp.centre = parseCentre(o.centre);
    return r;
}

// The one-line summary on stderr at the end.
void printSummary(const ReconCliOptions& o, const galaxy::ReconResult& res)
{
    const galaxy::ReconReport& rep = res.report;
    std::fprintf(stderr,
                 "recon: %s: inclination %.1f deg, PA %.1f deg, map %d^2 (%.3g kpc/px, %s), PSNR face-on %s dB, "
                 "observed %s dB, %.1f s -> %s/report.html\n",
                 o.r.visible.c_str(), rep.deprojection.inclination_deg, rep.deprojection.position_angle_deg, res.n,
                 res.kpc_per_px, rep.scale.method.c_str(), psnrText(rep.fit.psnr_db).c_str(),
                 psnrText(rep.fit.observed_psnr_db).c_str(), rep.total_seconds, o.out.c_str());
}

// Ctrl-C / SIGTERM: the library stops at its next check and removes what it was writing.
std::atomic<bool> gCancel{false};
extern "C" void onSignal(int) { gCancel.store(true); }

} // namespace

void addReconCommand(CLI::App& app, Runner& run)
{
    auto o = std::make_shared<ReconCliOptions>();
    CLI::App* c = app.add_subcommand("recon", "Reconstruct a 3D galaxy volume from images (analysis-by-synthesis)");
    c->add_option("--visible", o->r.visible, "Visible-light image (FITS, PNG, JPEG, TIFF, EXR; RGB or single band)")->required();
    c->add_option("--stars", o->r.stars, "Near-IR star-light image on the same pixel grid (e.g. Spitzer 3.6 um)");
    c->add_option("--dust", o->r.dust, "Mid/far-IR dust image(s) on the same grid (e.g. 8 and 24 um), summed; repeatable");
    c->add_option("--dust-weights", o->r.dust_weights, "One weight per --dust image")->delimiter(',');
    c->add_option("-o,--output", o->out, "Output folder (galaxy.vdb, EXR maps, fit.json, report.html)")->required();
    c->add_option("--inclination", o->inclination, "Override the measured inclination (degrees, 0 = face-on)");
    c->add_option("--pa", o->pa, "Override the measured position angle (degrees, CCW as displayed from image +x)");
    c->add_option("--center", o->centre, "Override the measured centre: X,Y in input pixels (column, row from the top)");
    c->add_option("--max-inclination", o->maxIncl, "Refuse to de-project beyond this inclination (degrees)")->capture_default_str();
    c->add_option("--q0", o->q0, "Intrinsic disk flattening for the inclination (0 = thin disk)")->capture_default_str();
    c->add_option("--quality", o->quality, "draft | standard | final")->capture_default_str();
    c->add_option("--map-res", o->r.map_res, "Dust-map texels across (default by quality: 128, 256, 512)");
    c->add_option("--depth", o->r.depth, "Voxels along the rotation axis (even; default: 5 stellar scale heights and the bulge)");
    c->add_option("--seed", o->seed, "Seed of the procedural noise")->capture_default_str();
    c->add_option("--threads", o->r.threads, "Threads (0 = all cores)")->capture_default_str();
    c->add_option("--distance-mpc", o->distance, "Distance of the galaxy (Mpc): lengths in real kpc, with the file's WCS pixel scale or --pixel-scale-arcsec");
    c->add_option("--pixel-scale-arcsec", o->pixelScale, "Pixel scale (arcsec per pixel) for images without a WCS; overrides the WCS");
    c->add_option("--radius-kpc", o->r.radius_kpc, "Without a distance: assume the map's half-width is this many kpc (default: scale from the disk scale length)");
    c->add_option("--scale-length-kpc", o->r.scale_length_kpc, "Without a distance: assume the measured disk scale length h_R is this long (kpc)")->capture_default_str();
    c->add_option("--thickness-ratio", o->r.thickness_ratio, "h_R / h_z of the stellar disk, 1 to 50 (the dust's h_z is half the stars')")->capture_default_str();
    c->add_option("--cloud-aspect", o->r.shape.cloud_aspect,
                  "Height over width of the maps' structure in 3D, 0 to 4 (0: every texel gets the disk's whole vertical profile)")
        ->check(CLI::Range(0.0, 4.0))->capture_default_str();
    c->add_flag("--single-colour", o->singleColour, "One star colour for the whole galaxy (no star-colour map)");
    c->add_flag("--no-segment", o->noSegment, "Do not segment the galaxy (no companion mask; the map radius from the moments' region)");
    c->add_option("--albedo", o->r.albedo, "Dust albedo in (0, 1]")->capture_default_str();
    c->add_option("--colorspace", o->colorspace, "Input colour space override ('linear' or an OCIO colour space)");
    c->add_option("--ocio", o->ocio, "OCIO config (default: $OCIO, else the project's)");
    c->add_flag("--dense", o->dense, "Paper-faithful dense Powell over all parameters (slow; use a coarse --map-res such as 16)");
    c->add_flag("--keep-stars", o->keepStars, "Do not remove foreground stars");
    c->add_flag("--float-grids", o->floatGrids, "Store galaxy.vdb's grids as 32-bit floats (default: 16-bit halves, a third smaller)");
    c->add_flag("--bake-emission", o->bakeEmission, "Also write the vec3 'emission' grid (j_c baked per channel, for Blender's match material)");
    c->add_option("--moments", o->moments, "Geometry from isophote 'ellipses' fitted over the outer disk, or from the moments of the "
                                           "'intensity'-weighted light or of the 'isophote' region (weight 1)")
        ->capture_default_str();
    c->add_flag("--force", o->force, "Replace the output folder even if galaxyvdb recon did not write it (its files are lost)");
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->callback([&run, o, c] { run = [o, c] {
        // Before the work, not after it; an input inside the folder would go with it, --force or not.
        std::vector<std::string> inputs = o->r.dust;
        inputs.push_back(o->r.visible);
        inputs.push_back(o->r.stars);
        galaxy::checkInputsOutsideDir(o->out, inputs);
        galaxy::checkReplaceableDir(o->out, "recon", o->force);
        galaxy::ReconOptions r = toReconOptions(*o, *c);
        // The folder's disk before the work (a full one was found only after the whole reconstruction): a quarter of
        // the estimate, low on purpose as for frames, so that no run that would fit is refused.
        galaxy::requireDiskRoom(o->out, galaxy::estimatedOutputBytes(r, !o->floatGrids) / 4, "the reconstruction's outputs",
                                "free some space or choose another output folder");
        limitThreads(r.threads);
        r.cancel = &gCancel;
        std::signal(SIGINT, onSignal);
        std::signal(SIGTERM, onSignal);
        Progress progress("recon", o->quiet);
        galaxy::ReconResult res = galaxy::reconstruct(r, [&](const galaxy::ReconProgress& p) { progress(p.fraction, p.stage, p.detail); });
        res.volume.provenance["command_line"] = commandLine();
        galaxy::DisplayOptions d;
        d.config = o->ocio;
        if (o->bakeEmission) res.volume.emission = galaxy::bakeEmission(res.volume);
        res.half_grids = !o->floatGrids;
        galaxy::writeReconOutputs(o->out, res, d, &gCancel, o->force);
        if (!o->quiet) printSummary(*o, res);
        return 0;
    }; });
}

} // namespace galaxyvdb
