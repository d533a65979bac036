// report.html and its PNG figures: see report_html.h.
#include "galaxy/recon/report_html.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/format.h"
#include "galaxy/core/html.h"
#include "galaxy/core/stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace galaxy {
namespace {

namespace fs = std::filesystem;

std::string fmt(double v, const char* f = "%.4g") { return formatWith(f, v); }

// The p-quantile of |v| over its finite values.
double quantileAbs(std::vector<float> v, double p)
{
    for (float& x : v) x = std::abs(x);
    return quantile(v, p);
}

// Signed residual as a diverging map (linear values, shown through the display transform): red where the
// render is brighter than the input, blue where darker, white for 0; luminance of the three channels averaged.
ImageRGB divergingResidual(const ImageRGB& res, double& scale)
{
    std::vector<float> lum(size_t(res.width) * res.height);
    for (size_t q = 0; q < lum.size(); ++q) lum[q] = (res.data[3 * q] + res.data[3 * q + 1] + res.data[3 * q + 2]) / 3.0f;
    scale = std::max(1e-12, quantileAbs(lum, 0.99));
    ImageRGB out(res.width, res.height);
    for (size_t q = 0; q < lum.size(); ++q) {
        if (!std::isfinite(lum[q])) continue;
        const float u = float(std::clamp(lum[q] / scale, -1.0, 1.0));
        const float a = 1.0f - std::abs(u);
        out.data[3 * q] = u > 0 ? 1.0f : a;
        out.data[3 * q + 1] = a;
        out.data[3 * q + 2] = u < 0 ? 1.0f : a;
        for (int c = 0; c < 3; ++c) out.data[3 * q + c] *= 0.8f;
    }
    return out;
}

// Dust map through a perceptual ramp (black - purple - orange - yellow), 0 .. its 99.5th percentile.
ImageRGB dustRamp(const std::vector<float>& D, int n, double& scale)
{
    scale = std::max(1e-12, quantileAbs(D, 0.995));
    static const float stops[5][3] = {{0, 0, 0}, {0.15f, 0.02f, 0.3f}, {0.65f, 0.1f, 0.25f}, {0.95f, 0.45f, 0.05f}, {1.0f, 0.95f, 0.5f}};
    ImageRGB out(n, n);
    for (size_t q = 0; q < D.size(); ++q) {
        const double u = std::clamp(D[q] / scale, 0.0, 1.0) * 4.0;
        const int k = std::min(3, int(u));
        const float f = float(u - k);
        for (int c = 0; c < 3; ++c) {
            const float v = stops[k][c] + (stops[k + 1][c] - stops[k][c]) * f;
            out.data[3 * q + c] = v * v; // the ramp is defined display-referred; square ~ sRGB decode
        }
    }
    return out;
}

// Tick values of a log axis over [10^lo, 10^hi]: 1, 2, 5 x 10^k over a span of up to three decades, else
// the decades only (every other one over more than six).
std::vector<double> logTicks(double lo, double hi)
{
    std::vector<double> t;
    const double span = hi - lo;
    const int step = span > 6.0 ? 2 : 1;
    for (int k = int(std::floor(lo)) - 1; k <= int(std::ceil(hi)); ++k) {
        if (k % step) continue;
        for (const double m : span > 3.0 ? std::vector<double>{1.0} : std::vector<double>{1.0, 2.0, 5.0}) {
            const double v = m * std::pow(10.0, k), lv = std::log10(v);
            if (lv >= lo - 1e-9 && lv <= hi + 1e-9) t.push_back(v);
        }
    }
    return t;
}

// 1, 2 or 5 x 10^k, the nearest at or above `raw`.
double niceStep(double raw)
{
    if (!(raw > 0.0)) return 1.0;
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    for (const double m : {1.0, 2.0, 5.0})
        if (m * p >= raw * (1.0 - 1e-9)) return m * p;
    return 10.0 * p;
}

// "0.0002", "5e-5", "1e+6", "1.5": the shortest plain number (%g without exponent zero padding).
std::string tickLabel(double v)
{
    std::string t = fmt(std::abs(v) < 1e-12 ? 0.0 : v, "%.3g");
    const size_t e = t.find('e');
    if (e != std::string::npos) {
        size_t d = e + 2;
        while (d + 1 < t.size() && t[d] == '0') t.erase(d, 1);
    }
    return t;
}

// The objective per texel of its level (the levels have 4x as many texels each: a raw sum rises from
// level to level), on a log axis.
double perTexel(const ConvergencePoint& c)
{
    const double n = c.n;
    return std::max(1e-300, c.objective / std::max(1.0, n * n));
}

std::string svgConvergence(const std::vector<ConvergencePoint>& conv)
{
    const double W = 640, H = 320, ml = 70, mr = 20, mt = 20, mb = 45;
    double xmax = 0, ymin = 1e300, ymax = -1e300;
    for (const auto& c : conv) {
        xmax = std::max(xmax, c.seconds);
        const double y = std::log10(perTexel(c));
        ymin = std::min(ymin, y);
        ymax = std::max(ymax, y);
    }
    if (!(xmax > 0)) xmax = 1;
    if (!(ymax > ymin)) { ymin -= 0.5; ymax += 0.5; }
    const double pad = 0.05 * (ymax - ymin);
    ymin -= pad;
    ymax += pad;
    const auto X = [&](double x) { return ml + (W - ml - mr) * x / xmax; };
    const auto Y = [&](double y) { return mt + (H - mt - mb) * (ymax - y) / (ymax - ymin); };
    std::ostringstream s;
    s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "' font-family='sans-serif' font-size='12'>\n";
    s << "<rect x='" << ml << "' y='" << mt << "' width='" << W - ml - mr << "' height='" << H - mt - mb << "' fill='none' stroke='#888'/>\n";
    for (const double v : logTicks(ymin, ymax)) {
        const double y = Y(std::log10(v));
        s << "<line x1='" << ml << "' x2='" << W - mr << "' y1='" << y << "' y2='" << y << "' stroke='#ddd'/>";
        s << "<text x='" << ml - 6 << "' y='" << y + 4 << "' text-anchor='end'>" << tickLabel(v) << "</text>\n";
    }
    const double xstep = niceStep(xmax / 5.0);
    for (double x = 0.0; x <= xmax * (1.0 + 1e-9); x += xstep)
        s << "<text x='" << X(x) << "' y='" << H - mb + 16 << "' text-anchor='middle'>" << tickLabel(x) << "</text>\n";
    s << "<text x='" << (ml + W - mr) / 2 << "' y='" << H - 8 << "' text-anchor='middle'>fit time (s)</text>\n";
    s << "<text x='14' y='" << (mt + H - mb) / 2 << "' transform='rotate(-90 14 " << (mt + H - mb) / 2
      << ")' text-anchor='middle'>objective per texel</text>\n";
    static const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"};
    int level = -1;
    std::string pts;
    const auto flush = [&] {
        if (!pts.empty())
            s << "<polyline fill='none' stroke='" << colours[std::max(0, level) % 4] << "' stroke-width='2' points='" << pts << "'/>\n";
        pts.clear();
    };
    for (const auto& c : conv) {
        const double x = X(c.seconds), y = Y(std::log10(perTexel(c)));
        if (c.level != level) {
            flush();
            level = c.level;
            s << "<text x='" << x + 4 << "' y='" << y - 6 << "' fill='" << colours[level % 4] << "'>" << c.n << "&#178;</text>\n";
        }
        pts += std::to_string(x) + "," + std::to_string(y) + " ";
        s << "<circle cx='" << x << "' cy='" << y << "' r='2.5' fill='" << colours[level % 4] << "'/>";
    }
    flush();
    s << "</svg>\n";
    return s.str();
}

// The full scales of the two false-colour figures, for their captions.
struct FigureScales {
    double residual = 0, dust = 0;
};

// A display figure with its own exposure (auto-exposed on `img`, plus the user's).
DisplayOptions exposedFor(const ImageRGB& img, const DisplayOptions& display)
{
    DisplayOptions d = display;
    d.exposure_stops = autoExposureStops(img) + display.exposure_stops;
    return d;
}

// The PNG figures of report.html.
FigureScales writeFigures(const fs::path& tmp, const ReconResult& r, const DisplayOptions& display, const std::function<void()>& check)
{
    // Input and render with one exposure, so they compare.
    const DisplayOptions d = exposedFor(finiteOrZero(r.deprojected), display);
    check();
    writeDisplayPng((tmp / "input.png").string(), finiteOrZero(r.deprojected), d);
    check();
    writeDisplayPng((tmp / "render.png").string(), r.render_final, d);
    check();
    writeDisplayPng((tmp / "render_initial.png").string(), r.render_initial, d);
    const DisplayOptions d60 = exposedFor(r.render_60, display);
    check();
    writeDisplayPng((tmp / "render_60.png").string(), r.render_60, d60);
    check();
    if (r.perspective.width > 0) writeDisplayPng((tmp / "perspective.png").string(), r.perspective, exposedFor(r.perspective, display));
    check();
    if (r.closeup.width > 0) writeDisplayPng((tmp / "closeup.png").string(), r.closeup, exposedFor(r.closeup, display));
    // The oblique checks share the 60 degree view's exposure, so that they compare.
    if (r.render_80.width > 0) writeDisplayPng((tmp / "render_80.png").string(), r.render_80, d60);
    if (r.render_edge_on.width > 0) writeDisplayPng((tmp / "render_edge_on.png").string(), r.render_edge_on, d60);
    if (r.observed.width > 0) {
        // The observed view and the input it is compared with, one exposure (the input's).
        const DisplayOptions dobs = exposedFor(finiteOrZero(r.observed_target), display);
        check();
        writeDisplayPng((tmp / "observed_input.png").string(), finiteOrZero(r.observed_target), dobs);
        writeDisplayPng((tmp / "observed.png").string(), r.observed, dobs);
    }
    if (r.visible_input.width > 0) {
        check();
        const ImageRGB g = geometryFigure(r.visible_input, r.visible, display); // display-referred already: quantise only
        writeQuantized((tmp / "geometry.png").string(), g.width, g.height, 3, g.data, 8);
    }
    DisplayOptions plain = display;
    plain.exposure_stops = 0;
    FigureScales sc;
    check();
    writeDisplayPng((tmp / "difference.png").string(), divergingResidual(r.residual, sc.residual), plain);
    check();
    writeDisplayPng((tmp / "dust.png").string(), dustRamp(r.D, r.n, sc.dust), plain);
    return sc;
}

// A number for the page: "&ndash;" for a missing one (NaN).
std::string num(double v, const char* f) { return std::isnan(v) ? std::string("&ndash;") : fmt(v, f); }

std::string channelsText(const ReconReport::Channels& c, const char* f)
{
    return num(c[0], f) + ", " + num(c[1], f) + ", " + num(c[2], f);
}

// report.html's head, the reading guide and the figures of the face-on fit and the observed view.
void htmlFaceOn(std::ostringstream& h, const ReconResult& r, const ReconReport& rep, const FigureScales& scales)
{
    const std::string& visible = rep.inputs.visible;
    h << "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>galaxyvdb reconstruction: "
      << htmlEscape(fs::path(visible).filename().string()) << "</title>\n"
      << "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
         "figure{display:inline-block;margin:0 12px 12px 0;vertical-align:top}figure img{width:250px;image-rendering:pixelated;border:1px solid #ccc}"
         "figcaption{font-size:13px;max-width:250px}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}</style>\n"
      << "</head><body>\n<h1>Reconstruction of " << htmlEscape(visible) << "</h1>\n"
      << "<p>galaxyvdb recon, " << htmlEscape(rep.date) << ". In the manner of the paper's Figs. 6 and 8.</p>\n"
      << "<p><b>Reading the numbers.</b> PSNR (peak signal-to-noise ratio, in dB) compares a render with its "
         "target: 20 log<sub>10</sub>(the target's peak / the RMS difference), per channel; higher is closer. Above 40 dB the two are "
         "indistinguishable, 30&ndash;40 dB hard to tell apart by eye, 20&ndash;30 dB visibly different in "
         "places, below 20 dB clearly different. The face-on fit is what the optimiser minimised; the observed "
         "view is the honest check of the 3D model.</p>\n";
    if (r.visible_input.width > 0)
        h << "<figure><img src='geometry.png' alt='the photograph with the measured geometry drawn on it'><figcaption>the photograph with the measured geometry: centre and major axis "
             "(cyan), the isophote ellipses it was fitted from (magenta), a bar where one was found (orange), the disk at the map radius (yellow), other galaxies "
             "masked (red tint), "
          << r.visible.stars.stars.size() << " foreground stars removed (tinted green, the saturated ones ringed)"
          << (r.visible.stars.crowded ? "; a crowded star field: stars outlined down to the saddle between neighbours, " +
                                            std::to_string(r.visible.stars.grouped_kept) + " compact sources kept as the galaxy's for the group they sit in, "
                                            "the stellar locus sloped by " + fmt(r.visible.stars.locus_slope, "%.2f") + " with the tint (reddened stars)"
                                      : std::string())
          << (r.visible.stars.knots_kept > 0 ? "; " + std::to_string(r.visible.stars.knots_kept) + " compact sources kept for their colour (off the stellar locus: HII knots)"
                                             : std::string())
          << "</figcaption></figure><br>\n";
    const Denoising& dn = r.visible.denoise;
    h << "<figure><img src='input.png' alt='the visible image de-projected to face-on'><figcaption>(a) visible image, sky and stars removed, de-projected to face-on ("
      << r.n << "&#178;)"
      << (dn.smoothed > 0 ? "; its faint disk smoothed to its signal-to-noise (" + std::to_string(dn.smoothed) +
                                " pixels, median Gaussian " + fmt(dn.median_scale_px, "%.1f") + " px; noise from " + htmlEscape(dn.sigma_from) + ")"
                          : std::string())
      << "</figcaption></figure>\n";
    h << "<figure><img src='render.png' alt='the reconstructed volume rendered face-on'><figcaption>(b) face-on rendering of the reconstructed volume (reference CPU ray-marcher), same exposure</figcaption></figure>\n";
    h << "<figure><img src='difference.png' alt='the difference of the face-on render and the image'><figcaption>(c) difference (b) &minus; (a): red brighter, blue darker; full scale &plusmn;"
      << fmt(scales.residual) << " (99th percentile)</figcaption></figure>\n";
    h << "<figure><img src='dust.png' alt='the dust map'><figcaption>(d) dust map D (face-on V optical depth), 0 to " << fmt(scales.dust)
      << " (the 99.5th percentile of D; the few texels above it are drawn at full colour)</figcaption></figure>\n";
    h << "<figure><img src='render_initial.png' alt='the initial guess rendered face-on'><figcaption>initial guess (" << htmlEscape(rep.bands.initial_dust) << ")</figcaption></figure>\n";
    if (r.observed.width > 0) {
        h << "<h2>The observed view: the 3D model where the photograph is the truth</h2>\n"
          << "<figure><img src='observed_input.png' alt='the input as observed'><figcaption>the input (sky and stars removed), as observed</figcaption></figure>\n"
          << "<figure><img src='observed.png' alt='the volume rendered as observed'><figcaption>the volume rendered at the measured geometry onto the input's pixel grid, "
             "same exposure; PSNR "
          << channelsText(rep.fit.observed_psnr_db, "%.2f") << " dB (face-on fit: " << num(rep.fit.psnr_db[1], "%.2f")
          << " dB in G)</figcaption></figure>\n";
    }
}

// The oblique views, the geometry notes and the convergence plot.
void htmlObliqueAndConvergence(std::ostringstream& h, const ReconResult& r, const ReconReport& rep)
{
    h << "<h2>Angles the photograph never saw</h2>\n";
    h << "<figure><img src='render_60.png' alt='the volume at 60 degrees inclination'><figcaption>an oblique view: the volume at 60&deg; inclination (ortho)</figcaption></figure>\n";
    if (r.render_80.width > 0)
        h << "<figure><img src='render_80.png' alt='the volume at 80 degrees inclination'><figcaption>at 80&deg;, same exposure</figcaption></figure>\n";
    if (r.render_edge_on.width > 0)
        h << "<figure><img src='render_edge_on.png' alt='the volume edge-on'><figcaption>edge-on (90&deg;), same exposure</figcaption></figure>\n";
    h << "<figure><img src='perspective.png' alt='a perspective view of the volume' style='width:375px'><figcaption style='max-width:375px'>a perspective preview "
         "(inclination 65&deg;, azimuth 20&deg;, 45&deg; field of view), as a fly-by or the viewer would show it</figcaption></figure>\n";
    h << "<figure><img src='closeup.png' alt='a close-up above the disk' style='width:384px'><figcaption style='max-width:384px'>close up: above the disk's edge, one radius from the "
         "centre, 8&deg; above the plane (60&deg; field of view), where a fly-by spends its time: knots and clouds should be blobs, not "
         "vertical curtains</figcaption></figure>\n";
    if (!rep.deprojection.notes.empty()) {
        h << "<p><b>Geometry notes:</b></p><ul>\n";
        for (const auto& note : rep.deprojection.notes) h << "<li>" << htmlEscape(note) << "</li>\n";
        h << "</ul>\n";
    }
    h << "<h2>Convergence</h2>\n<p>The fit's objective (the squared difference to the target plus penalties) per "
         "texel of each level, over the fit's time; the fit runs coarse to fine, each level (colour, labelled with its "
         "size) starting from the one before.</p>\n" << svgConvergence(rep.fit.convergence);
}

// The refinement's row: what it fitted, from what to what, and what the observed view gained, at what cost.
std::string refinementText(const ReconReport::Refinement& f)
{
    if (!f.ran) return "not run (" + htmlEscape(f.note) + ")";
    std::string t;
    for (const auto& p : f.parameters)
        t += htmlEscape(p.name) + " " + fmt(p.before, "%.3g") + " &rarr; " + fmt(p.after, "%.3g") + " (bounds " + fmt(p.lo, "%.3g") + "&ndash;" +
             fmt(p.hi, "%.3g") + "); ";
    return t + "observed view at half resolution (one star colour): PSNR " + channelsText(f.observed_psnr_db_before, "%.2f") + " &rarr; " +
           channelsText(f.observed_psnr_db_after, "%.2f") + " dB, " + htmlEscape(f.kept ? "kept" : "not kept (no gain)") + "; " +
           std::to_string(f.evaluations) + " coarse evaluations at " + std::to_string(f.coarse_texels) + "&#178;, " + fmt(f.seconds, "%.2f") + " s";
}

// The valley's row: the candidates tried, which were admissible, and what was kept.
std::string valleyText(const ReconReport::Valley& v)
{
    if (!v.ran) return "not run (" + htmlEscape(v.note) + ")";
    std::string t = "free fit: direct emission " + fmt(v.free_direct_emission, "%.3g") + ", face-on objective " + fmt(v.free_objective, "%.5g") +
                    ", observed SSD " + fmt(v.free_observed_ssd, "%.5g") + "; ";
    for (const auto& c : v.candidates)
        t += fmt(c.direct_emission, "%.3g") + ": " + fmt(c.objective, "%.5g") + " / " + fmt(c.observed_ssd, "%.5g") + (c.admissible ? "" : " (worse face-on)") + "; ";
    return t + htmlEscape(v.note) + ", " + fmt(v.seconds, "%.2f") + " s";
}

// The table of numbers at the end of report.html.
void htmlNumbers(std::ostringstream& h, const ReconResult& r, const ReconReport& rep)
{
    const auto& fit = rep.fit;
    const auto& dp = rep.deprojection;
    const auto& scl = rep.scale;
    h << "<h2>Numbers</h2>\n<table>\n";
    const auto row = [&](const std::string& k, const std::string& v) { h << "<tr><th>" << k << "</th><td>" << v << "</td></tr>\n"; };
    row("PSNR face-on fit (R, G, B)", channelsText(fit.psnr_db, "%.2f") + " dB (higher is closer; above 40: indistinguishable)");
    row("PSNR observed view (R, G, B)", channelsText(fit.observed_psnr_db, "%.2f") +
                                            " dB (30 dB and more: hard to tell apart by eye; below 20: visibly different)");
    row("refinement in the observed view", refinementText(rep.refinement));
    row("along the valley of star colour and direct emission", valleyText(rep.valley));
    const auto& pm = rep.parameters;
    row("texture (3D noise)", pm.star_noise > 0.0 || pm.dust_noise > 0.0
                                  ? "relative RMS " + fmt(pm.star_noise, "%.3f") + " (stars) and " + fmt(pm.dust_noise, "%.3f") +
                                        " (dust), from the noise-free volume's observed residual " + fmt(pm.noise_observed_residual, "%.3f") +
                                        "; features " + fmt(pm.noise_scale_kpc, "%.3g") + " kpc across"
                                  : std::string("none (--no-noise, or no residual)"));
    row("scale", fmt(scl.kpc_per_px, "%.4g") + " kpc/px, map half-width " + fmt(scl.map_radius_kpc, "%.3g") +
                     " kpc, disk scale length " + fmt(scl.disk_scale_length_kpc, "%.3g") + " kpc; " + htmlEscape(scl.note));
    row("thickness (light-weighted z_rms / r_rms)", fmt(rep.shape_check.light_weighted_z_rms_over_r_rms, "%.3f") +
                                                        " (an exponential disk of h_R / h_z = " +
                                                        fmt(rep.parameters.thickness_ratio, "%.2g") + ": " +
                                                        fmt(rep.shape_check.exponential_disk_expectation, "%.3f") + ")");
    row("SSD (R, G, B)", channelsText(fit.ssd, "%.4g"));
    row("mode, quality", htmlEscape(fit.mode + ", " + fit.quality));
    row("map, levels, depth", std::to_string(r.n) + "&#178;, " + std::to_string(fit.levels) + ", " +
                                  std::to_string(fit.depth_voxels) + " voxels");
    row("sweeps, column marches", std::to_string(fit.iterations) + ", " + std::to_string(fit.column_marches));
    const auto& un = dp.uncertainty;
    row("centre (px), PA, axis ratio, inclination (" + htmlEscape(dp.geometry_method) + ")",
        fmt(dp.centre_px[0], "%.1f") + ", " + fmt(dp.centre_px[1], "%.1f") + "; " + fmt(dp.position_angle_deg, "%.1f") +
            "&plusmn;" + fmt(un.position_angle_deg, "%.1f") + "&deg;; " + fmt(dp.axis_ratio, "%.3f") + "&plusmn;" +
            fmt(un.axis_ratio, "%.3f") + "; " + fmt(dp.inclination_deg, "%.1f") + "&plusmn;" + fmt(un.inclination_deg, "%.1f") + "&deg;");
    if (dp.nucleus_shift_px > 0.0)
        row("centre", "the nucleus, " + fmt(dp.nucleus_shift_px, "%.1f") + " px from the isophote ellipses' median centre (a lopsided disk's "
                      "outer isophotes are centred off it)");
    std::string cues; // each cue's estimate, the bar, and which decided (the notes say when they disagree)
    for (const auto& c : dp.cues)
        if (c.ok)
            cues += htmlEscape(c.name) + ": i " + fmt(inclinationFromAxisRatio(c.axis_ratio, dp.q0), "%.1f") + "&deg;, PA " +
                    fmt(c.pa_deg, "%.1f") + "&deg;; ";
    if (dp.bar.found) cues += "bar: ellipticity " + fmt(dp.bar.ellipticity, "%.2f") + " at " + fmt(dp.bar.radius_px, "%.0f") + " px, PA " +
                              fmt(dp.bar.pa_deg, "%.0f") + "&deg;";
    if (!cues.empty()) row("geometry cues (decided by " + htmlEscape(dp.geometry_cue) + ")", cues);
    row("position angle convention", htmlEscape(dp.position_angle_convention));
    if (std::isfinite(dp.position_angle_east_of_north_deg))
        row("position angle on the sky (the file's WCS)", fmt(dp.position_angle_east_of_north_deg, "%.1f") + "&deg; east of north");
    row("star light, initial dust", htmlEscape(rep.bands.star_light + "; " + rep.bands.initial_dust));
    const auto& pr = rep.parameters;
    row("star colour s, direct emission &epsilon;", fmt(pr.star_colour[0], "%.3f") + ", " + fmt(pr.star_colour[1], "%.3f") + ", " +
                                                        fmt(pr.star_colour[2], "%.3f") + "; " + fmt(pr.direct_emission, "%.3f"));
    row("active voxels (density, illumination, dense box)", std::to_string(rep.active_voxels.density) + ", " +
                                                                std::to_string(rep.active_voxels.illumination) + ", " +
                                                                std::to_string(rep.active_voxels.dense_equivalent));
    row("galaxy.vdb size", fmt(double(rep.vdb_file_bytes) / 1e6, "%.2f") + " MB");
    row("wall time (s)", fmt(rep.total_seconds, "%.2f"));
    h << "</table>\n<p>Files: <a href='galaxy.vdb'>galaxy.vdb</a>, <a href='fit.json'>fit.json</a>, EXR maps (deprojected, "
         "render_initial, render_final, residual, render_60, perspective, closeup, dust_map, star_map, observed).</p>\n</body></html>\n";
}

std::string reportHtml(const ReconResult& r, const ReconReport& rep, const FigureScales& scales)
{
    std::ostringstream h;
    htmlFaceOn(h, r, rep, scales);
    htmlObliqueAndConvergence(h, r, rep);
    htmlNumbers(h, r, rep);
    return h.str();
}

} // namespace

void writeReportHtml(const std::string& dir, const ReconResult& r, const std::function<const ReconReport&()>& report,
                     const DisplayOptions& display, const std::function<void()>& betweenFiles)
{
    std::function<void()> check = betweenFiles;
    if (!check) check = [] {};
    const fs::path tmp(dir);
    const FigureScales scales = writeFigures(tmp, r, display, check);
    const ReconReport& rep = report();
    check();
    writeFileAtomically((tmp / "report.html").string(), reportHtml(r, rep, scales));
}

} // namespace galaxy
