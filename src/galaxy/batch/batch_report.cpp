// A batch's reports (batch.h): summary.json, index.html, the summary table and the status read from the folder.
#include "galaxy/batch/batch.h"

#include "galaxy/batch/batch_state.h"
#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"
#include "galaxy/core/format.h"
#include "galaxy/core/html.h"
#include "galaxy/image/image_io.h"
#include "galaxy/image/oiio_module.h"
#include "galaxy/path/flyby.h"
#include "galaxy/recon/fit_json.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace galaxy {

namespace fs = std::filesystem;

namespace {

nlohmann::json readJsonFile(const std::string& path)
{
    std::ifstream in(path);
    if (!in) return nlohmann::json();
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception&) {
        return nlohmann::json();
    }
}

// The picture shown for a galaxy: its still nearest 60 degrees (a view that shows the disk in 3D), else the recon's
// 60-degree view, else its face-on render.
std::string thumbnail(const std::string& dir, const std::string& name)
{
    std::error_code ec;
    std::string best;
    double bestOff = 1e9;
    for (const auto& e : fs::directory_iterator(dir + "/" + name + "/stills", ec)) {
        const std::string f = e.path().stem().string(); // still_060, still_012p5
        if (e.path().extension() != ".png" || f.rfind("still_", 0) != 0) continue;
        std::string num = f.substr(6);
        std::replace(num.begin(), num.end(), 'p', '.');
        const double off = std::abs(std::atof(num.c_str()) - 60.0);
        if (off < bestOff || (off == bestOff && f < best)) bestOff = off, best = e.path().filename().string();
    }
    if (!best.empty()) return name + "/stills/" + best;
    for (const char* f : {"render_60.png", "render.png"})
        if (fs::exists(dir + "/" + name + "/" + f)) return name + "/" + f;
    return "";
}

int framesOnDisk(const std::string& dir, const std::string& name, int frames)
{
    int n = 0;
    for (int k = 1; k <= frames; ++k) n += fs::exists(dir + "/" + name + "/flyby/" + flybyFrameName(k));
    return n;
}

// The fly-by's cell: its contact sheet (which a browser shows, where the EXR frames are not) opening full size, and
// the frames' folder.
void flybyCell(std::ostringstream& h, const std::string& dir, const std::string& name)
{
    if (!fs::exists(dir + "/" + name + "/flyby")) return;
    const std::string strip = name + "/" + kFlybyStrip;
    if (fs::exists(dir + "/" + strip))
        h << "<tr><td colspan=\"2\"><a href=\"" << htmlEscape(strip) << "\"><img class=\"strip\" src=\"" << htmlEscape(strip)
          << "\" alt=\"" << htmlEscape(name) << " fly-by, frames from first to last\"></a></td></tr>";
    h << "<tr><td>fly-by</td><td><a href=\"" << htmlEscape(name) << "/flyby/\">EXR frames</a></td></tr>";
}

std::string indexHtml(const std::string& dir, const std::vector<GalaxyOutcome>& outcomes)
{
    std::ostringstream h;
    int ok = 0, failed = 0, skipped = 0;
    for (const auto& g : outcomes) ok += g.status == "ok", failed += g.status == "failed", skipped += g.status == "skipped";
    h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>galaxyvdb batch</title><style>\n"
         "body{font-family:sans-serif;background:#111;color:#ddd;margin:1.5em}a{color:#9cf}\n"
         ".grid{display:flex;flex-wrap:wrap;gap:14px}.card{background:#1c1c1c;padding:8px;width:220px;border-radius:4px}\n"
         ".card img{width:220px;height:220px;object-fit:contain;background:#000;display:block}\n"
         ".failed{color:#f88}.skipped{color:#aaa}.ok{color:#8e8}.err{font-size:11px;color:#f99;word-wrap:break-word}\n"
         "td{padding:0 6px 0 0;font-size:12px}.card img.strip{width:220px;height:auto}</style></head><body>\n";
    h << "<h1>galaxyvdb batch</h1><p>" << outcomes.size() << " galaxies: " << ok << " ok, " << skipped << " skipped (up to date), "
      << failed << " failed. <a href=\"summary.json\">summary.json</a></p>\n<div class=\"grid\">\n";
    for (const auto& g : outcomes) {
        const std::string thumb = thumbnail(dir, g.name), report = g.name + "/report.html";
        const bool hasReport = fs::exists(dir + "/" + report);
        h << "<div class=\"card\">";
        if (hasReport) h << "<a href=\"" << htmlEscape(report) << "\">";
        if (!thumb.empty()) h << "<img src=\"" << htmlEscape(thumb) << "\" alt=\"" << htmlEscape(g.name) << "\">";
        else h << "<div style=\"width:220px;height:220px;background:#000\"></div>";
        if (hasReport) h << "</a>";
        h << "<div><b>" << htmlEscape(g.name) << "</b> <span class=\"" << htmlEscape(g.status) << "\">" << htmlEscape(g.status) << "</span></div><table>";
        if (!std::isnan(g.psnr_db)) h << "<tr><td>PSNR</td><td>" << formatWith("%.2f dB", g.psnr_db) << "</td></tr>";
        if (g.active_voxels >= 0) h << "<tr><td>voxels</td><td>" << g.active_voxels << "</td></tr>";
        if (g.vdb_bytes >= 0) h << "<tr><td>VDB</td><td>" << formatWith("%.2f MB", double(g.vdb_bytes) / 1e6) << "</td></tr>";
        if (g.status != "skipped") h << "<tr><td>time</td><td>" << formatWith("%.1f s", g.seconds) << "</td></tr>";
        flybyCell(h, dir, g.name);
        h << "</table>";
        if (!g.error.empty()) h << "<div class=\"err\">" << htmlEscape(g.error) << "</div>";
        h << "</div>\n";
    }
    h << "</div></body></html>\n";
    return h.str();
}

} // namespace

void readFitNumbers(const std::string& dir, GalaxyOutcome& g)
{
    g.psnr_db = std::numeric_limits<double>::quiet_NaN();
    const nlohmann::json j = readJsonFile(dir + "/fit.json");
    if (!j.is_object()) return;
    ReconReport rep;
    try {
        rep = reconReportFromJson(j);
    } catch (const nlohmann::json::exception&) {
        return; // not recon's fit.json: the numbers stay unknown
    }
    double sum = 0;
    int n = 0;
    for (const double v : rep.fit.psnr_db)
        if (std::isfinite(v)) sum += v, ++n;
    if (n) g.psnr_db = sum / n;
    if (rep.active_voxels.density >= 0) g.active_voxels = rep.active_voxels.density;
    if (rep.vdb_file_bytes >= 0) g.vdb_bytes = rep.vdb_file_bytes;
}

void writeSummary(const std::string& dir, const std::vector<GalaxyOutcome>& outcomes)
{
    nlohmann::json list = nlohmann::json::array();
    for (const auto& g : outcomes) {
        list.push_back({{"name", g.name},
                        {"status", g.status},
                        {"seconds", std::round(g.seconds * 1000.0) / 1000.0},
                        {"psnr_db", std::isnan(g.psnr_db) ? nlohmann::json() : nlohmann::json(g.psnr_db)},
                        {"active_voxels", g.active_voxels < 0 ? nlohmann::json() : nlohmann::json(g.active_voxels)},
                        {"vdb_bytes", g.vdb_bytes < 0 ? nlohmann::json() : nlohmann::json(g.vdb_bytes)},
                        {"error", g.error.empty() ? nlohmann::json() : nlohmann::json(g.error)}});
    }
    writeFileAtomically(dir + "/summary.json", list.dump(2) + "\n");
    writeFileAtomically(dir + "/index.html", indexHtml(dir, outcomes));
}

std::string summaryTable(const std::vector<GalaxyOutcome>& outcomes)
{
    std::ostringstream s;
    char buf[512];
    std::snprintf(buf, sizeof buf, "%-20s %-8s %9s %9s %12s %10s  %s\n", "galaxy", "status", "seconds", "PSNR dB", "voxels", "VDB MB", "error");
    s << buf;
    for (const auto& g : outcomes) {
        std::snprintf(buf, sizeof buf, "%-20s %-8s %9.1f %9s %12s %10s  %s\n", g.name.c_str(), g.status.c_str(), g.seconds,
                      std::isnan(g.psnr_db) ? "-" : formatWith("%.2f", g.psnr_db).c_str(),
                      g.active_voxels < 0 ? "-" : std::to_string(g.active_voxels).c_str(),
                      g.vdb_bytes < 0 ? "-" : formatWith("%.2f", double(g.vdb_bytes) / 1e6).c_str(), g.error.c_str());
        s << buf;
    }
    return s.str();
}

std::string batchStatus(const std::string& dir)
{
    const nlohmann::json plan = readCheckedPlan(dir);
    const std::string run = plan.value("run", "");
    int done = 0, running = 0, left = 0, failed = 0, worked = 0, framesDone = 0, framesAll = 0, interrupted = 0;
    std::ostringstream rows;
    char buf[512];
    for (const auto& g : plan["galaxies"]) {
        const std::string name = g.value("name", ""), action = g.value("action", "");
        const GalaxyState st = readState(dir, name);
        std::string shown;
        if (action == "skip") shown = "skipped", ++done;
        else if (st.run != run || st.status.empty()) shown = "waiting", ++left;
        else if (st.status == "ok") shown = "ok", ++done, ++worked;
        else if (st.status == "failed") shown = "failed", ++failed, ++done;
        else if (st.status == "interrupted" || stateIsStale(st)) shown = "interrupted", ++left, ++interrupted; // stopped or killed: a rerun redoes it
        else shown = st.status, ++running;                          // running, or rendering its fly-by
        const int frames = g.value("frames", 0);
        const int f = frames > 0 ? framesOnDisk(dir, name, frames) : 0;
        framesDone += f, framesAll += frames;
        std::snprintf(buf, sizeof buf, "  %-20s %-12s %s %s\n", name.c_str(), shown.c_str(),
                      frames > 0 ? (std::to_string(f) + "/" + std::to_string(frames) + " frames").c_str() : "",
                      st.status == "failed" && st.run == run ? st.error.c_str() : "");
        rows << buf;
    }
    std::ostringstream s;
    s << "batch " << dir << ": " << plan.value("mode", "?") << " run started " << plan.value("started", "?") << ", catalogue "
      << plan.value("catalog", "?") << "\n";
    s << plan["galaxies"].size() << " galaxies: " << done << " done (" << failed << " failed), " << running << " running, " << left
      << " left";
    if (framesAll > 0) s << "; fly-by frames " << framesDone << "/" << framesAll;
    const double epoch = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    const double elapsed = epoch - plan.value("started_epoch", epoch);
    if (running == 0 && interrupted > 0) s << "; stopped (the batch was interrupted or killed: run it again to finish)";
    else if (worked > 0 && left + running > 0) s << "; ETA " << formatWith("%.0f s", elapsed / worked * (left + running));
    else if (left + running == 0) s << "; finished";
    s << "\n" << rows.str();
    return s.str();
}

void writeFlybyStrip(const std::string& galaxyDir, int frames)
{
    constexpr int kWidth = 240;
    if (frames < 1) return;
    const int tiles = std::min(8, frames), cols = std::min(4, tiles); // evenly spaced, the first and the last among them
    std::vector<ImageRGB> shots;
    for (int i = 0; i < tiles; ++i) {
        const int k = 1 + (tiles == 1 ? 0 : int(std::lround(double(i) * (frames - 1) / (tiles - 1))));
        const ImageRGB f = readExr(galaxyDir + "/flyby/" + flybyFrameName(k));
        // Scene-linear, so the filtered resize averages light, as a smaller camera would
        const int h = std::max(1, int(std::lround(double(kWidth) * f.height / f.width)));
        ImageRGB t(kWidth, h);
        const std::string error = oiio::api().resize(f.width, f.height, f.data.data(), kWidth, h, t.data.data());
        if (!error.empty()) throw IoError(galaxyDir + "/" + kFlybyStrip, "frame " + std::to_string(k) + ": " + error);
        shots.push_back(std::move(t));
    }
    const int h = shots.front().height, gap = 2;
    const int rows = (tiles + cols - 1) / cols;
    ImageRGB sheet(cols * kWidth + (cols - 1) * gap, rows * h + (rows - 1) * gap);
    for (size_t i = 0; i < shots.size(); ++i) {
        const int x0 = int(i % cols) * (kWidth + gap), y0 = int(i / cols) * (h + gap);
        for (int y = 0; y < std::min(h, shots[i].height); ++y)
            for (int x = 0; x < kWidth; ++x) std::copy_n(shots[i].pixel(x, y), 3, sheet.pixel(x0 + x, y0 + y));
    }
    writeDisplayPng(galaxyDir + "/" + kFlybyStrip, sheet, DisplayOptions{});
}

} // namespace galaxy
