// galaxyvdb geometry: pre-processing alone (sky, stars, segmentation, centre, PA, inclination, outer radius, the
// cues and which decided), the same code recon runs (0.3-0.7 s on 2 cores for the 256^2 and 512^2 real photographs: README).
#include "commands.h"

#include "galaxy/core/error.h"
#include "galaxy/preprocess/preprocess.h"
#include "galaxy/recon/fit_json.h"

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

namespace galaxyvdb {

namespace {

struct GeometryCliOptions {
    std::string image, figure, colorspace, ocio;
    double q0 = 0.2, maxIncl = 75.0;
    bool json = false, keepStars = false, noSymmetry = false;
};

// The one-paragraph summary (stdout without --json).
void printGeometry(const GeometryCliOptions& o, const galaxy::ReconReport::Deprojection& d, double seconds)
{
    std::printf("%s: inclination %.1f +- %.1f deg, PA %.1f +- %.1f deg (image axes), axis ratio %.3f, centre (%.1f, %.1f) px\n",
                o.image.c_str(), d.inclination_deg, d.uncertainty.inclination_deg, d.position_angle_deg,
                d.uncertainty.position_angle_deg, d.axis_ratio, d.centre_px[0], d.centre_px[1]);
    std::printf("  decided by: %s; outer isophote %.1f px, map radius %.1f px, %d companion(s) masked, %zu star(s) removed\n",
                d.geometry_cue.empty() ? d.geometry_method.c_str() : d.geometry_cue.c_str(), d.outer_isophote_px,
                d.crop_radius_px, d.companions_masked, d.stars_removed);
    if (d.nucleus_shift_px > 0.0)
        std::printf("  centre: the nucleus, %.1f px from the isophote ellipses' median centre\n", d.nucleus_shift_px);
    if (d.crowded_field)
        std::printf("  a crowded star field: stars outlined downhill, %zu compact source(s) kept as the galaxy's for their group; "
                    "stellar locus slope %.3f with the tint\n",
                    d.stars_kept_in_groups, d.stellar_locus_slope);
    if (d.sources_kept_for_colour > 0)
        std::printf("  %zu compact source(s) kept for their colour (off the stellar locus: HII knots)\n", d.sources_kept_for_colour);
    for (const auto& c : d.cues)
        if (c.ok)
            std::printf("  cue %-16s PA %6.1f deg, axis ratio %.3f, inclination %5.1f deg  (%s)\n", c.name.c_str(), c.pa_deg,
                        c.axis_ratio, galaxy::inclinationFromAxisRatio(c.axis_ratio, d.q0), c.detail.c_str());
    if (d.bar.found)
        std::printf("  bar: ellipticity %.2f at %.1f px, PA %.1f deg, ends near %.1f px\n", d.bar.ellipticity, d.bar.radius_px,
                    d.bar.pa_deg, d.bar.end_px);
    for (const auto& n : d.notes) std::printf("  note: %s\n", n.c_str());
    std::printf("  %.2f s\n", seconds);
}

int runGeometry(const GeometryCliOptions& o)
{
    const auto t0 = std::chrono::steady_clock::now();
    galaxy::InputOptions in;
    in.colorspace = o.colorspace;
    in.config = o.ocio;
    const galaxy::Band band = galaxy::readBand(o.image, in);
    galaxy::PreprocessOptions p;
    p.remove_stars = !o.keepStars;
    p.segment.cues.symmetry = !o.noSymmetry;
    p.deproject.q0 = o.q0;
    // Measure, never refuse: the limit is reported (an edge-on galaxy is measured as such), recon refuses it.
    p.deproject.max_inclination_deg = 90.0;
    p.deproject.resample = false; // the face-on pixels are recon's: no cue, report or figure reads them
    const galaxy::Preprocessed pre = galaxy::preprocess(band, p);
    galaxy::ReconReport::Deprojection d = galaxy::deprojectionReport(p, pre, 0);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (d.inclination_deg > o.maxIncl)
        d.notes.push_back("inclination " + std::to_string(d.inclination_deg).substr(0, 4) + " deg is beyond " +
                          std::to_string(o.maxIncl).substr(0, 4) + " deg: recon refuses to de-project it (--max-inclination)");
    if (!o.figure.empty()) {
        galaxy::DisplayOptions disp;
        disp.config = o.ocio;
        const galaxy::ImageRGB fig = galaxy::geometryFigure(band, pre, disp);
        galaxy::writeQuantized(o.figure, fig.width, fig.height, 3, fig.data, 8);
    }
    if (o.json) {
        nlohmann::json j = galaxy::toJson(d);
        j["input"] = o.image;
        j["beyond_max_inclination"] = d.inclination_deg > o.maxIncl;
        j["max_inclination_deg"] = o.maxIncl;
        j["seconds"] = seconds;
        std::cout << j.dump(2) << "\n";
    } else {
        printGeometry(o, d, seconds);
    }
    return 0;
}

} // namespace

void addGeometryCommand(CLI::App& app, Runner& run)
{
    auto o = std::make_shared<GeometryCliOptions>();
    CLI::App* c = app.add_subcommand("geometry", "Measure a galaxy's centre, PA, inclination and outer radius (recon's pre-processing alone)");
    c->add_option("image", o->image, "Visible-light image (FITS, PNG, JPEG, TIFF, EXR)")->required();
    c->add_flag("--json", o->json, "Print fit.json's 'deprojection' object (with the cues) instead of the summary");
    c->add_option("-o,--output", o->figure, "Write the geometry figure (PNG or TIFF): ellipses, axes, bar, masks, stars");
    c->add_option("--q0", o->q0, "Intrinsic disk flattening for the inclination (0 = thin disk)")->capture_default_str();
    c->add_option("--max-inclination", o->maxIncl, "Report an inclination beyond this as one recon refuses (degrees)")->capture_default_str();
    c->add_flag("--keep-stars", o->keepStars, "Do not remove foreground stars");
    c->add_flag("--no-symmetry", o->noSymmetry, "The outer isophotes alone (no symmetry cue)");
    c->add_option("--colorspace", o->colorspace, "Input colour space override ('linear' or an OCIO colour space)");
    c->add_option("--ocio", o->ocio, "OCIO config (default: $OCIO, else the project's)");
    c->callback([&run, o] { run = [o] {
        if (!o->figure.empty()) {
            const std::string ext = o->figure.size() > 4 ? o->figure.substr(o->figure.size() - 4) : "";
            if (ext != ".png" && ext != ".tif" && o->figure.substr(o->figure.size() >= 5 ? o->figure.size() - 5 : 0) != ".tiff")
                throw galaxy::InputError(o->figure + ": the geometry figure is written as .png or .tif(f)");
        }
        if (!(o->q0 >= 0.0 && o->q0 < 1.0)) throw galaxy::InputError("--q0 must be in [0, 1), got " + std::to_string(o->q0));
        return runGeometry(*o);
    }; });
}

} // namespace galaxyvdb
