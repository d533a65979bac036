// galaxyvdb recon: images of a spiral galaxy -> a sparse dust and star-light volume (paper §5-6).
#include "commands.h"

#include "galaxy/core/memory.h"

#include "galaxy/core/error.h"
#include "galaxy/core/atomic_dir.h"
#include "galaxy/recon/recon.h"
#include "galaxy/recon/recon_options.h"
#include "galaxy/recon/output_folder.h"
#include "galaxy/render/raymarch.h"


#include <atomic>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace galaxyvdb {

namespace {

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

// The flags outside the option table (recon_options.h): the inputs, the output folder and how the command runs.
struct ReconCliOptions {
    galaxy::ReconOptions r; // visible, stars, dust, threads
    std::string out;
    bool quiet = false, force = false;
    std::map<std::string, std::string> values; // the table's options, as given
    std::map<std::string, bool> flags;
};

// The request from the command line (`c` says which options were given): the table's options in its order.
galaxy::ReconRequest toRequest(const ReconCliOptions& o, const CLI::App& c)
{
    galaxy::ReconRequest q;
    q.recon.visible = o.r.visible;
    q.recon.stars = o.r.stars;
    q.recon.dust = o.r.dust;
    q.recon.threads = o.r.threads;
    auto& dp = q.recon.preprocess.deproject;
    dp.limit_name = "--max-inclination DEG";
    dp.override_name = "--inclination DEG";
    // Given at all, a value counts: --pa -20 is PA 160 (the library wraps it), --inclination -5 and
    // --distance-mpc 0 are errors, not "unset". Applied as a catalogue's recon_args are, in the table's order.
    std::vector<std::string> args;
    for (const galaxy::OptionSpec& s : galaxy::reconOptionTable()) {
        if (!c.count("--" + s.name)) continue;
        args.push_back("--" + s.name);
        if (s.kind != galaxy::OptionKind::Flag) args.push_back(o.values.at(s.name));
    }
    return galaxy::parseReconArgs(args, q);
}

// How --help names a value of this kind.
std::string typeName(galaxy::OptionKind k)
{
    switch (k) {
    case galaxy::OptionKind::Integer: return "INT";
    case galaxy::OptionKind::Number: return "FLOAT";
    case galaxy::OptionKind::Path: return "FILE";
    case galaxy::OptionKind::NumberList: return "W,...";
    case galaxy::OptionKind::Centre: return "X,Y";
    default: return "TEXT";
    }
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
    // Where the time went, stage by stage in the order they ran (fit.json's wall_seconds).
    std::string line;
    std::map<std::string, double> left = rep.stage_seconds;
    left.erase("total");
    const auto add = [&](const std::string& k, double v) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%s%s %.2f s", line.empty() ? "" : ", ", k.c_str(), v);
        line += buf;
    };
    for (const char* k : {"read", "preprocess", "maps_and_shape", "fit", "valley", "refine", "volume", "render"}) {
        if (auto it = left.find(k); it != left.end()) add(it->first, it->second), left.erase(it);
    }
    for (const auto& [k, v] : left) add(k, v);
    if (!line.empty()) std::fprintf(stderr, "recon: stage costs: %s\n", line.c_str());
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
    c->add_option("-o,--output", o->out, "Output folder (galaxy.vdb, EXR maps, fit.json, report.html)")->required();
    for (const galaxy::OptionSpec& s : galaxy::reconOptionTable()) {
        if (s.kind == galaxy::OptionKind::Flag) {
            c->add_flag("--" + s.name, o->flags[s.name], s.help);
            continue;
        }
        CLI::Option* opt = c->add_option("--" + s.name, o->values[s.name], s.help)->type_name(typeName(s.kind));
        if (!s.default_text.empty()) opt->default_str(s.default_text);
    }
    c->add_option("--threads", o->r.threads, "Threads (0 = all cores)")->capture_default_str();
    c->add_flag("--force", o->force, "Replace the output folder even if galaxyvdb recon did not write it (its files are lost)");
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->callback([&run, o, c] { run = [o, c] {
        // Before the work, not after it; an input inside the folder would go with it, --force or not.
        std::vector<std::string> inputs = o->r.dust;
        inputs.push_back(o->r.visible);
        inputs.push_back(o->r.stars);
        galaxy::checkInputsOutsideDir(o->out, inputs);
        galaxy::checkReplaceableDir(o->out, "recon", o->force);
        const galaxy::ReconRequest q = toRequest(*o, *c);
        galaxy::ReconOptions r = q.recon;
        // The folder's disk before the work (a full one was found only after the whole reconstruction): a quarter of
        // the estimate, low on purpose as for frames, so that no run that would fit is refused.
        galaxy::requireDiskRoom(o->out, galaxy::estimatedOutputBytes(r, !q.float_grids) / 4, "the reconstruction's outputs",
                                "free some space or choose another output folder");
        limitThreads(r.threads);
        r.cancel = &gCancel;
        std::signal(SIGINT, onSignal);
        std::signal(SIGTERM, onSignal);
        Progress progress("recon", o->quiet);
        galaxy::ReconResult res = galaxy::reconstruct(r, [&](const galaxy::ReconProgress& p) { progress(p.fraction, p.stage, p.detail); });
        res.volume.provenance["command_line"] = commandLine();
        galaxy::DisplayOptions d;
        d.config = r.input.config;
        if (q.bake_emission) res.volume.emission = galaxy::bakeEmission(res.volume);
        res.half_grids = !q.float_grids;
        galaxy::writeReconOutputs(o->out, res, d, &gCancel, o->force);
        if (!o->quiet) printSummary(*o, res);
        return 0;
    }; });
}

} // namespace galaxyvdb
