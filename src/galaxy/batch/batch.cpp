// One galaxy of a batch, step by step (batch.h): its state, what it needs, the recon, render and flyby
// sub-processes, and the local scheduler that runs the galaxies in parallel.
#include "galaxy/batch/batch.h"

#include "galaxy/batch/batch_state.h"
#include "galaxy/core/process.h"
#include "galaxy/core/atomic_dir.h"
#include "galaxy/core/error.h"
#include "galaxy/core/memory.h"
#include "galaxy/recon/recon.h"
#include "galaxy/recon/recon_options.h"
#include "galaxy/path/flyby.h"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

namespace galaxy {

namespace fs = std::filesystem;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// A step that failed: its message is the galaxy's error.
struct StepFailed {
    std::string what;
};

void runStep(const std::vector<std::string>& argv, const std::string& log, const std::string& step)
{
    const ProcessResult r = runProcess(argv, log);
    if (r.ok()) return;
    const std::string line = lastErrorLine(log);
    throw StepFailed{line.empty() ? "galaxyvdb " + step + ": " + r.describe() + " (see " + log + ")" : line};
}

std::string argValue(const std::vector<std::string>& args, const std::string& flag)
{
    const auto it = std::find(args.begin(), args.end(), flag);
    return it != args.end() && it + 1 != args.end() ? *(it + 1) : "";
}

std::vector<std::string> reconArgv(const CatalogGalaxy& g, const BatchOptions& o, const std::string& out, int threads)
{
    std::vector<std::string> a{o.exe, "recon", "--visible", g.visible};
    if (!g.stars.empty()) a.insert(a.end(), {"--stars", g.stars});
    for (const std::string& d : g.dust) a.insert(a.end(), {"--dust", d});
    a.insert(a.end(), {"-o", out, "--threads", std::to_string(threads)});
    a.insert(a.end(), g.recon_args.begin(), g.recon_args.end());
    if (o.force) a.push_back("--force");
    return a;
}

std::vector<std::string> flybyArgv(const CatalogGalaxy& g, const RenderPlan& r, const BatchOptions& o, const std::string& out,
                                   int threads, int first, int last)
{
    std::vector<std::string> a{o.exe, "flyby", out + "/galaxy.vdb", "-o", out + "/flyby", "--path", r.flyby,
                               "--frames", std::to_string(r.frames), "--start", std::to_string(first), "--end",
                               std::to_string(last), "--threads", std::to_string(threads)};
    if (r.dome > 0) a.insert(a.end(), {"--camera", "fisheye", "--width", std::to_string(r.dome), "--height", std::to_string(r.dome)});
    else a.insert(a.end(), {"--width", std::to_string(r.flyby_width), "--height", std::to_string(r.flyby_height)});
    if (o.force) a.push_back("--force");
    (void)g;
    return a;
}

void renderStills(const CatalogGalaxy& g, const RenderPlan& r, const BatchOptions& o, const std::string& out, int threads,
                  const std::string& log)
{
    fs::remove_all(out + "/stills");
    fs::remove_all(out + "/flyby"); // frames of another plan must not mix with this one's
    if (r.stills.empty()) return;
    fs::create_directories(out + "/stills");
    const std::string ocio = argValue(g.recon_args, "--ocio");
    for (double inc : r.stills) {
        const std::string base = out + "/stills/" + stillName(inc);
        std::vector<std::string> a{o.exe, "render", out + "/galaxy.vdb", "-o", base + ".exr", "--png", base + ".png",
                                   "--inclination", std::to_string(inc), "--width", std::to_string(r.still_size),
                                   "--height", std::to_string(r.still_size), "--threads", std::to_string(threads), "-q"};
        if (!ocio.empty()) a.insert(a.end(), {"--ocio", ocio});
        runStep(a, log, "render");
    }
}

// A frame counts as done when it is a readable EXR of the plan's size (a truncated or garbage frame is redone).
bool frameDone(const std::string& out, const RenderPlan& r, int k)
{
    return flybyFrameReadable(out + "/flyby/" + flybyFrameName(k), r.dome > 0 ? r.dome : r.flyby_width,
                              r.dome > 0 ? r.dome : r.flyby_height);
}

bool framesComplete(const std::string& out, const RenderPlan& r)
{
    for (int k = 1; k <= r.frames; ++k)
        if (!frameDone(out, r, k)) return false;
    return true;
}

// Ranges of frames with a frame missing in out/flyby (all of them when `out` is empty), at most `chunk` long (0: one
// range of all the frames).
std::vector<std::pair<int, int>> missingChunks(const std::string& out, const RenderPlan& r, int chunk)
{
    std::vector<std::pair<int, int>> ranges;
    const int step = chunk > 0 ? chunk : std::max(1, r.frames);
    for (int a = 1; a <= r.frames; a += step) {
        const int b = std::min(r.frames, a + step - 1);
        for (int k = a; k <= b; ++k)
            if (out.empty() || !frameDone(out, r, k)) {
                ranges.emplace_back(a, b);
                break;
            }
    }
    return ranges;
}

GalaxyOutcome outcomeOf(const std::string& dir, const std::string& name, const std::string& status, double seconds,
                        const std::string& error)
{
    GalaxyOutcome g;
    g.name = name;
    g.status = status;
    g.seconds = seconds;
    g.error = error;
    readFitNumbers(dir, g);
    return g;
}

} // namespace

// What recon leaves in a galaxy's folder that the batch relies on (signed in the state when recon finished).
constexpr const char* kReconOutputs[] = {"galaxy.vdb", "fit.json", "report.html"};

GalaxyNeeds galaxyNeeds(const Catalog& c, size_t index, const std::string& dir, int chunk)
{
    const CatalogGalaxy& g = c.galaxies[index];
    const std::string out = dir + "/" + g.name;
    const GalaxyState st = readState(dir, g.name);
    GalaxyNeeds n;
    // Each output is there and is what its step wrote (size and hash in the state), or it is redone.
    n.recon = st.recon_key != reconKey(g);
    for (const char* f : kReconOutputs) n.recon = n.recon || !st.intact(out, f);
    n.stills = n.recon || st.stills_key != rendersKey(g, g.renders);
    for (double inc : g.renders.stills)
        for (const char* ext : {".png", ".exr"}) n.stills = n.stills || !st.intact(out, "stills/" + stillName(inc) + ext);
    // New stills clear the fly-by folder: then every frame is to render.
    if (g.renders.hasFlyby()) n.frame_chunks = missingChunks(n.stills ? "" : out, g.renders, chunk);
    return n;
}

namespace {

// A rough size of what the batch still has to write: each recon's folder (from its recon options, as recon reads them),
// its stills (EXR and PNG) and its missing frames (raw float RGB).
std::uint64_t pendingBytes(const Catalog& c, const std::vector<GalaxyNeeds>& needs)
{
    double bytes = 0.0;
    for (size_t i = 0; i < c.galaxies.size() && i < needs.size(); ++i) {
        const CatalogGalaxy& g = c.galaxies[i];
        if (needs[i].recon) {
            const ReconRequest r = parseReconArgs(g.recon_args); // the catalogue has checked the values
            bytes += double(estimatedOutputBytes(r.recon, !r.float_grids));
        }
        const RenderPlan& p = g.renders;
        if (needs[i].stills) bytes += double(p.stills.size()) * p.still_size * p.still_size * 16.0; // EXR and PNG
        double frames = 0.0;
        for (const auto& [first, last] : needs[i].frame_chunks) frames += last - first + 1;
        bytes += frames * (p.dome > 0 ? double(p.dome) * p.dome : double(p.flyby_width) * p.flyby_height) * 12.0;
    }
    return std::uint64_t(bytes);
}

} // namespace

void requireBatchRoom(const Catalog& c, const std::string& dir, const std::vector<GalaxyNeeds>& needs)
{
    size_t pending = 0;
    for (const GalaxyNeeds& n : needs) pending += n.any();
    if (pending == 0) return;
    requireDiskRoom(dir, pendingBytes(c, needs) / 4, "the outputs of " + std::to_string(pending) + " galaxie(s) still to do",
                    "free some space, reconstruct fewer galaxies or frames, or choose another output folder");
}

GalaxyOutcome runGalaxy(const Catalog& c, size_t index, const BatchOptions& o, int threads, bool flyby)
{
    const CatalogGalaxy& g = c.galaxies[index];
    const std::string out = o.out + "/" + g.name, log = o.out + "/logs/" + g.name + ".log";
    const double t0 = now();
    const GalaxyNeeds need = galaxyNeeds(c, index, o.out);
    GalaxyState st = readState(o.out, g.name);
    if (!need.any()) {
        if (st.status != "ok") st.status = "ok", writeState(o.out, g.name, st);
        return outcomeOf(out, g.name, "skipped", 0, "");
    }
    st.status = "running";
    st.pid = int(::getpid());
    st.host = hostName();
    st.run = readPlanRun(o.out);
    st.error.clear();
    writeState(o.out, g.name, st);
    try {
        if (need.recon) {
            runStep(reconArgv(g, o, out, threads), log, "recon");
            st.recon_key = reconKey(g);
            st.stills_key.clear();
            st.files.clear();
            for (const char* f : kReconOutputs) st.sign(out, f);
            writeState(o.out, g.name, st);
        }
        if (need.stills) {
            renderStills(g, g.renders, o, out, threads, log);
            st.stills_key = rendersKey(g, g.renders);
            for (double inc : g.renders.stills)
                for (const char* ext : {".png", ".exr"}) st.sign(out, "stills/" + stillName(inc) + ext);
        }
        if (flyby && g.renders.hasFlyby()) {
            for (const auto& [a, b] : missingChunks(out, g.renders, 0)) runStep(flybyArgv(g, g.renders, o, out, threads, a, b), log, "flyby");
            writeFlybyStrip(out, g.renders.frames);
        }
        st.status = flyby || !g.renders.hasFlyby() ? "ok" : "rendering";
        st.seconds = now() - t0;
        writeState(o.out, g.name, st);
        return outcomeOf(out, g.name, "ok", st.seconds, "");
    } catch (const StepFailed& e) {
        st.status = "failed";
        st.error = e.what;
    } catch (const Error& e) {
        st.status = "failed";
        st.error = e.what();
    }
    // A step that failed because the batch was stopped (Ctrl-C, SIGTERM: its child was terminated) did not fail:
    // --status says interrupted, as after a SIGKILL, and a rerun redoes it.
    if (o.cancel && o.cancel->load()) st.status = "interrupted", st.error = "interrupted (the batch was stopped)";
    st.seconds = now() - t0;
    writeState(o.out, g.name, st);
    return outcomeOf(out, g.name, st.status, st.seconds, st.error);
}

GalaxyOutcome runFlybyChunk(const Catalog& c, size_t index, const BatchOptions& o, int threads, int first, int last)
{
    const CatalogGalaxy& g = c.galaxies[index];
    const std::string out = o.out + "/" + g.name, log = o.out + "/logs/" + g.name + ".log";
    const double t0 = now();
    ChunkState ch;
    ch.run = readPlanRun(o.out);
    ch.first = first;
    ch.last = last;
    const GalaxyState st = readState(o.out, g.name);
    if (st.status == "failed" || st.stills_key != rendersKey(g, g.renders)) {
        ch.status = "failed";
        ch.error = "galaxyvdb batch: " + g.name + ": no fly-by: its reconstruction or stills did not complete" +
                   (st.error.empty() ? "" : " (" + st.error + ")");
    } else {
        try {
            runStep(flybyArgv(g, g.renders, o, out, threads, first, last), log, "flyby");
            ch.status = "ok";
        } catch (const StepFailed& e) {
            ch.status = "failed";
            ch.error = e.what;
        }
    }
    ch.seconds = now() - t0;
    writeChunkState(o.out, g.name, ch);
    return outcomeOf(out, g.name, ch.status, ch.seconds, ch.error);
}

std::pair<int, int> splitThreads(int budget, int jobs, int galaxies)
{
    if (budget <= 0) budget = int(std::max(1u, std::thread::hardware_concurrency()));
    if (jobs <= 0) jobs = budget;
    jobs = std::max(1, std::min(jobs, std::max(1, galaxies)));
    return {jobs, std::max(1, budget / jobs)};
}

std::vector<GalaxyOutcome> runBatchLocal(const Catalog& c, const BatchOptions& o,
                                         const std::function<void(const BatchProgress&)>& progress)
{
    std::vector<GalaxyNeeds> needs;
    for (size_t i = 0; i < c.galaxies.size(); ++i) needs.push_back(galaxyNeeds(c, i, o.out));
    requireBatchRoom(c, o.out, needs); // before anything is written
    prepareBatchDir(o.out, o.force);
    writePlan(c, o.out, "local", needs);
    std::vector<GalaxyOutcome> outcomes(c.galaxies.size());
    std::vector<size_t> queue;
    for (size_t i = 0; i < c.galaxies.size(); ++i) {
        if (needs[i].any()) queue.push_back(i);
        else outcomes[i] = runGalaxy(c, i, o, 1, true); // skipped (marks a lagging state ok)
    }
    const auto [jobs, threads] = splitThreads(o.threads, o.jobs, int(queue.size()));
    std::mutex m;
    std::condition_variable cv;
    size_t next = 0;
    std::vector<size_t> finished;
    bool stop = false;
    BatchProgress p;
    p.left = int(queue.size());
    p.skipped = int(c.galaxies.size() - queue.size());
    p.done = p.skipped;
    if (progress) progress(p);
    std::vector<std::thread> workers;
    for (int w = 0; w < jobs; ++w) {
        workers.emplace_back([&, threads = threads] {
            for (;;) {
                size_t i;
                {
                    std::lock_guard<std::mutex> lock(m);
                    if (stop || next >= queue.size()) return;
                    i = queue[next++];
                }
                GalaxyOutcome r = runGalaxy(c, i, o, threads, true);
                std::lock_guard<std::mutex> lock(m);
                outcomes[i] = std::move(r);
                finished.push_back(i);
                cv.notify_all();
            }
        });
    }
    // Report each galaxy as it finishes; stop the children when asked to.
    double worked = 0;
    int nWorked = 0;
    size_t reported = 0;
    for (;;) {
        std::unique_lock<std::mutex> lock(m);
        cv.wait_for(lock, std::chrono::milliseconds(200));
        if (o.cancel && o.cancel->load() && !stop) {
            stop = true;
            terminateChildren();
        }
        for (; reported < finished.size(); ++reported) {
            const GalaxyOutcome& r = outcomes[finished[reported]];
            worked += r.seconds;
            ++nWorked;
            p.done++;
            p.failed += r.status == "failed";
            p.skipped += r.status == "skipped";
            p.left = int(queue.size() - std::min(next, queue.size()));
            p.running = int(std::min(next, queue.size()) - finished.size());
            p.eta_seconds = worked / nWorked * double(p.left + p.running) / double(jobs);
            p.finished = &r;
            if (progress && !stop) progress(p);
        }
        if (finished.size() == queue.size() || (stop && finished.size() == std::min(next, queue.size()))) break;
    }
    for (auto& w : workers) w.join();
    if (stop) throw Cancelled("interrupted; the galaxies completed so far are kept, and a rerun resumes the rest");
    writeSummary(o.out, outcomes);
    return outcomes;
}

GalaxyOutcome finishGalaxy(const Catalog& c, size_t index, const std::string& dir)
{
    const CatalogGalaxy& g = c.galaxies[index];
    const std::string out = dir + "/" + g.name, run = readPlanRun(dir);
    if (!planNeedsWork(dir, g.name)) return outcomeOf(out, g.name, "skipped", 0, "");
    GalaxyState st = readState(dir, g.name);
    double seconds = st.run == run ? st.seconds : 0.0;
    std::string chunkError;
    for (const ChunkState& ch : readChunkStates(dir, g.name)) {
        if (ch.run != run) continue;
        seconds += ch.seconds;
        if (ch.status != "ok" && chunkError.empty()) chunkError = ch.error;
    }
    if (st.status == "failed") return outcomeOf(out, g.name, "failed", seconds, st.error);
    const bool stillsOk = st.recon_key == reconKey(g) && st.stills_key == rendersKey(g, g.renders);
    if (stillsOk && (!g.renders.hasFlyby() || framesComplete(out, g.renders))) {
        if (g.renders.hasFlyby()) {
            try {
                writeFlybyStrip(out, g.renders.frames);
            } catch (const Error& e) { // every frame is there: the galaxy is done, only index.html lacks its sheet
                std::fprintf(stderr, "galaxyvdb batch: %s: no fly-by strip: %s\n", g.name.c_str(), e.what());
            }
        }
        st.status = "ok";
        writeState(dir, g.name, st);
        return outcomeOf(out, g.name, "ok", seconds, "");
    }
    std::string error = !chunkError.empty() ? chunkError
                        : !stillsOk         ? "galaxyvdb batch: " + g.name + ": the reconstruction task did not finish (see logs/)"
                                            : "galaxyvdb batch: " + g.name + ": fly-by frames missing (see logs/)";
    st.status = "failed";
    st.error = error;
    writeState(dir, g.name, st);
    return outcomeOf(out, g.name, "failed", seconds, error);
}

} // namespace galaxy
