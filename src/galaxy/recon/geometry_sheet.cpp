// The geometry contact sheet (geometry_sheet.h).
#include "galaxy/recon/geometry_sheet.h"

#include "galaxy/core/format.h"
#include "galaxy/core/html.h"

#include <cmath>
#include <filesystem>
#include <sstream>

namespace galaxy {

namespace {

void row(std::ostringstream& h, const char* label, const std::string& value)
{
    h << "<tr><td>" << label << "</td><td>" << value << "</td></tr>";
}

std::string plusMinus(double v, double err, const char* format)
{
    return formatWith(format, v) + (err > 0.0 ? " &plusmn; " + formatWith(format, err) : std::string());
}

void card(std::ostringstream& h, const GeometrySheetEntry& e)
{
    const std::string name = std::filesystem::path(e.input).filename().string();
    h << "<div class=\"card\">";
    if (!e.figure.empty())
        h << "<a href=\"" << htmlEscape(urlPathEscape(e.figure)) << "\"><img loading=\"lazy\" src=\""
          << htmlEscape(urlPathEscape(e.figure)) << "\" alt=\"geometry of " << htmlEscape(name) << "\"></a>";
    else
        h << "<div class=\"blank\"></div>";
    h << "<div title=\"" << htmlEscape(e.input) << "\"><b>" << htmlEscape(name) << "</b></div>";
    if (!e.error.empty()) {
        h << "<div class=\"failed\">failed</div><div class=\"err\">" << htmlEscape(e.error) << "</div></div>\n";
        return;
    }
    const ReconReport::Deprojection& d = e.deprojection;
    h << "<table>";
    row(h, "inclination", plusMinus(d.inclination_deg, d.uncertainty.inclination_deg, "%.1f&deg;"));
    row(h, "PA", plusMinus(d.position_angle_deg, d.uncertainty.position_angle_deg, "%.1f&deg;"));
    if (std::isfinite(d.position_angle_east_of_north_deg))
        row(h, "PA on the sky", plusMinus(d.position_angle_east_of_north_deg, d.uncertainty.position_angle_deg, "%.1f&deg;") + " east of north");
    row(h, "decided by", htmlEscape(d.geometry_cue.empty() ? d.geometry_method : d.geometry_cue));
    row(h, "centre", formatWith("(%.1f, ", d.centre_px[0]) + formatWith("%.1f) px", d.centre_px[1]));
    row(h, "outer isophote", formatWith("%.0f px", d.outer_isophote_px));
    row(h, "removed", std::to_string(d.stars_removed) + " stars, " + std::to_string(d.companions_masked) + " companions");
    row(h, "time", formatWith("%.2f s", e.seconds));
    h << "</table>";
    if (d.inclination_deg > e.max_inclination_deg)
        h << "<div class=\"warn\">beyond " << formatWith("%g&deg;", e.max_inclination_deg) << ": recon refuses it</div>";
    for (const std::string& n : d.notes) h << "<div class=\"note\">" << htmlEscape(n) << "</div>";
    h << "</div>\n";
}

} // namespace

std::string geometrySheetHtml(const std::vector<GeometrySheetEntry>& entries, std::size_t total)
{
    std::size_t failed = 0, beyond = 0;
    for (const auto& e : entries) {
        failed += !e.error.empty();
        beyond += e.error.empty() && e.deprojection.inclination_deg > e.max_inclination_deg;
    }
    std::ostringstream h;
    h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>galaxyvdb geometry</title><style>\n"
         "body{font-family:sans-serif;background:#111;color:#ddd;margin:1.5em}a{color:#9cf}\n"
         ".grid{display:flex;flex-wrap:wrap;gap:14px}.card{background:#1c1c1c;padding:8px;width:240px;border-radius:4px}\n"
         ".card img,.blank{width:240px;height:240px;object-fit:contain;background:#000;display:block}\n"
         ".failed{color:#f88}.warn{color:#fc6;font-size:12px}.err{font-size:11px;color:#f99;overflow-wrap:anywhere}\n"
         ".note{font-size:11px;color:#aaa;margin-top:3px;overflow-wrap:anywhere}td{padding:0 6px 0 0;font-size:12px}td:first-child{white-space:nowrap}\n"
         "</style></head><body>\n<h1>galaxyvdb geometry</h1><p>"
      << entries.size() << (entries.size() < total ? " of " + std::to_string(total) : std::string()) << " images: "
      << entries.size() - failed << " measured";
    if (beyond) h << " (" << beyond << " beyond recon's inclination limit)";
    h << ", " << failed << " failed" << (entries.size() < total ? "; interrupted" : "")
      << ". The figure: the isophote ellipses (magenta), the major axis (cyan), the disk at the map radius (yellow), the "
         "bar (orange), masked galaxies (red), removed stars (green). PA: the major axis counter-clockwise as displayed "
         "from the image's +x axis.</p>\n<div class=\"grid\">\n";
    for (const auto& e : entries) card(h, e);
    h << "</div></body></html>\n";
    return h.str();
}

} // namespace galaxy
