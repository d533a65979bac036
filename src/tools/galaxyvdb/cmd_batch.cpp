// galaxyvdb batch: a catalogue of galaxies (TOML) reconstructed and rendered into one folder, on this machine or
// as Slurm job arrays (galaxy/batch/).
//
//   galaxyvdb batch pipeline/catalog.toml -o out/catalog                 # local, galaxies in parallel
//   galaxyvdb batch pipeline/catalog.toml -o out/catalog --slurm --partition short --time 01:00:00
//   galaxyvdb batch --status out/catalog
#include "commands.h"

#include "galaxy/batch/batch.h"
#include "galaxy/core/process.h"
#include "galaxy/batch/slurm.h"
#include "galaxy/core/error.h"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>

namespace galaxyvdb {

namespace {

std::atomic<bool> gBatchCancel{false};
extern "C" void onBatchSignal(int) { gBatchCancel.store(true); }

// The catalogue's recon keys must be the recon command's flags (less inputs, output, threads, force, quiet).
void checkKeysMatchRecon(const CLI::App& app)
{
    const CLI::App* recon = app.get_subcommand("recon");
    static const std::set<std::string> notInCatalogue{"visible", "stars", "dust", "output", "threads", "force", "quiet", "help"};
    std::set<std::string> flags, keys;
    for (const CLI::Option* o : recon->get_options())
        for (const std::string& n : o->get_lnames())
            if (!notInCatalogue.count(n)) flags.insert(n);
    for (const galaxy::CatalogKey& k : galaxy::catalogReconKeys()) keys.insert(k.name);
    for (const std::string& f : flags)
        if (!keys.count(f)) throw galaxy::Error("internal error: recon's --" + f + " is not a catalogue key");
    for (const std::string& k : keys)
        if (!flags.count(k)) throw galaxy::Error("internal error: catalogue key '" + k + "' is not a recon flag");
}

std::string duration(double s)
{
    char buf[32];
    if (s < 90) std::snprintf(buf, sizeof buf, "%.0f s", s);
    else if (s < 5400) std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
    else std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
    return buf;
}

void printProgress(const galaxy::BatchProgress& p, bool quiet)
{
    if (quiet) return;
    std::string line = "batch: ";
    if (p.finished) {
        const auto& g = *p.finished;
        char buf[64] = "";
        if (g.status == "ok" && !std::isnan(g.psnr_db)) std::snprintf(buf, sizeof buf, ", PSNR %.2f dB", g.psnr_db);
        line += g.name + " " + g.status + " in " + duration(g.seconds) + buf + (g.error.empty() ? "" : " (" + g.error + ")") + "; ";
    }
    line += std::to_string(p.done) + " done (" + std::to_string(p.failed) + " failed, " + std::to_string(p.skipped) + " skipped), " +
            std::to_string(p.running) + " running, " + std::to_string(p.left) + " left";
    if (p.eta_seconds >= 0 && p.left + p.running > 0) line += ", ETA " + duration(p.eta_seconds);
    std::fprintf(stderr, "%s\n", line.c_str());
    std::fflush(stderr);
}

struct Opts {
    std::string catalog, out, status, task, partition, time;
    int jobs = 0, threads = 0, index = -1, cpus = 2;
    bool force = false, quiet = false, slurm = false, check = false;
};

int failedCount(const std::vector<galaxy::GalaxyOutcome>& v)
{
    int n = 0;
    for (const auto& g : v) n += g.status == "failed";
    return n;
}

int finishRun(const std::vector<galaxy::GalaxyOutcome>& v, const std::string& out)
{
    std::cout << galaxy::summaryTable(v) << std::flush;
    const int failed = failedCount(v);
    if (failed) std::cerr << "galaxyvdb batch: " << failed << " of " << v.size() << " galaxies failed (see " << out << "/summary.json)\n";
    return failed ? 1 : 0;
}

// A Slurm task: one galaxy's recon and stills, one fly-by chunk, or the collect step.
int runTask(const Opts& o, const galaxy::Catalog& c, const galaxy::BatchOptions& b)
{
    if (!std::filesystem::exists(o.out + "/plan.json")) throw galaxy::IoError(o.out, "not a planned batch folder (no plan.json)");
    if (o.task == "collect") return finishRun(galaxy::collectBatch(c, o.out), o.out);
    if (o.index < 0) throw galaxy::InputError("--task " + o.task + " needs --index");
    const int threads = std::max(1, o.threads);
    galaxy::GalaxyOutcome r;
    if (o.task == "recon") {
        if (size_t(o.index) >= c.galaxies.size()) throw galaxy::InputError("--index " + std::to_string(o.index) + ": no such galaxy");
        r = galaxy::runGalaxy(c, size_t(o.index), b, threads, false);
    } else if (o.task == "flyby") {
        const galaxy::PlannedChunk ch = galaxy::plannedChunk(c, o.out, o.index);
        r = galaxy::runFlybyChunk(c, ch.galaxy, b, threads, ch.first, ch.last);
    } else {
        throw galaxy::InputError("--task must be recon, flyby or collect, got '" + o.task + "'");
    }
    std::cerr << "batch: " << r.name << " " << o.task << " " << r.status << " in " << duration(r.seconds)
              << (r.error.empty() ? "" : ": " + r.error) << "\n";
    return r.status == "failed" ? 1 : 0;
}

int runBatch(const Opts& o, const CLI::App& app)
{
    checkKeysMatchRecon(app);
    if (!o.status.empty()) {
        std::cout << galaxy::batchStatus(o.status) << std::flush;
        return 0;
    }
    if (o.catalog.empty() || (o.out.empty() && !o.check)) throw galaxy::InputError("give a CATALOG and -o DIR (or --status DIR)");
    const galaxy::Catalog c = galaxy::loadCatalog(o.catalog); // every problem, before any work
    galaxy::BatchOptions b;
    b.out = o.out;
    b.exe = galaxy::selfExecutable();
    b.jobs = o.jobs;
    b.threads = o.threads;
    b.force = o.force;
    b.cancel = &gBatchCancel;
    if (o.check) {
        std::cout << o.catalog << ": " << c.galaxies.size() << " galaxies, valid\n";
        return 0;
    }
    if (!o.task.empty()) return runTask(o, c, b);
    if (o.slurm) {
        galaxy::SlurmOptions s{o.partition, o.time, o.cpus};
        const galaxy::SlurmSubmission r = galaxy::submitSlurm(c, b, s);
        std::cout << "recon job " << (r.recon_job.empty() ? "-" : r.recon_job) << " (" << r.recon_tasks << " tasks), fly-by job "
                  << (r.flyby_job.empty() ? "-" : r.flyby_job) << " (" << r.flyby_tasks << " tasks), collect job " << r.collect_job
                  << "; scripts in " << o.out << "/slurm/; progress: galaxyvdb batch --status " << o.out << "\n";
        return 0;
    }
    std::signal(SIGINT, onBatchSignal);
    std::signal(SIGTERM, onBatchSignal);
    const auto v = galaxy::runBatchLocal(c, b, [&](const galaxy::BatchProgress& p) { printProgress(p, o.quiet); });
    return finishRun(v, o.out);
}

} // namespace

void addBatchCommand(CLI::App& app, Runner& run)
{
    auto o = std::make_shared<Opts>();
    CLI::App* c = app.add_subcommand("batch", "Reconstruct and render a catalogue of galaxies (TOML), locally or on Slurm");
    c->add_option("catalog", o->catalog, "Catalogue (TOML): [defaults] and one [[galaxy]] table per galaxy");
    c->add_option("-o,--output", o->out, "Output folder: DIR/NAME/ per galaxy, summary.json, index.html");
    c->add_option("--jobs", o->jobs, "Galaxies at once (default: one per core of --threads, at most the galaxies)");
    c->add_option("--threads", o->threads, "Thread budget, split over the galaxies running at once (0 = all cores)")->capture_default_str();
    c->add_flag("--check", o->check, "Only validate the catalogue (every problem reported), write nothing");
    c->add_flag("--slurm", o->slurm, "Submit Slurm job arrays (scripts in DIR/slurm/) instead of running here");
    c->add_option("--partition", o->partition, "--slurm: the partition");
    c->add_option("--time", o->time, "--slurm: the time limit per task (sbatch --time)");
    c->add_option("--cpus-per-task", o->cpus, "--slurm: CPUs (threads) per task")->capture_default_str();
    c->add_option("--status", o->status, "Report the progress of the batch in this folder (local or Slurm) and exit");
    c->add_option("--task", o->task, "Internal (the Slurm scripts): recon | flyby | collect")->group("");
    c->add_option("--index", o->index, "Internal: the task's galaxy or fly-by chunk")->group("");
    c->add_flag("--force", o->force, "Write into folders galaxyvdb did not write (recon --force, flyby --force)");
    c->add_flag("-q,--quiet", o->quiet, "No progress output");
    c->callback([&run, &app, o] { run = [&app, o] { return runBatch(*o, app); }; });
}

} // namespace galaxyvdb
