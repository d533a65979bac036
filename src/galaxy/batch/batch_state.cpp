// A batch's state files (batch_state.h) and its plan.
#include "galaxy/batch/batch_state.h"

#include "galaxy/batch/batch.h"
#include "galaxy/batch/catalog.h"
#include "galaxy/core/atomic_dir.h"
#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"

#include <nlohmann/json.hpp>

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>

namespace galaxy {

namespace fs = std::filesystem;

namespace {

nlohmann::json readJson(const std::string& path)
{
    std::ifstream in(path);
    if (!in) return nlohmann::json();
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception&) {
        return nlohmann::json(); // a state written by a killed run is never partial (temp + rename); be lenient anyway
    }
}

// Whole or not at all, and a full disk named as such: a plan.json or state emptied by a failed write would make
// --status call the folder "not a batch folder" and a rerun redo everything.
void writeJson(const std::string& path, const nlohmann::json& j)
{
    writeFileAtomically(path, j.dump(2) + "\n");
}

std::string utcNow()
{
    const std::time_t t = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
    return buf;
}

std::string str(const nlohmann::json& j, const char* key)
{
    return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}
double num(const nlohmann::json& j, const char* key)
{
    return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
}

} // namespace

bool stateIsStale(const GalaxyState& s)
{
    if (s.status != "running") return false; // "rendering" waits for fly-by jobs, not for its process
    if (s.pid <= 0 || s.host.empty() || s.host != hostName()) return false;
    return ::kill(pid_t(s.pid), 0) != 0 && errno == ESRCH;
}

FileSignature fileSignature(const std::string& path)
{
    FileSignature f;
    std::error_code ec;
    const std::uintmax_t bytes = fs::file_size(path, ec);
    if (ec) return f;
    try {
        f.fnv1a64 = hashFiles({path}, ""); // the resume keys' FNV-1a (catalog.h)
    } catch (const IoError&) {
        return f;
    }
    f.bytes = std::int64_t(bytes);
    return f;
}

bool GalaxyState::intact(const std::string& dir, const std::string& rel) const
{
    const std::string path = dir + "/" + rel;
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return false;
    const auto it = files.find(rel);
    if (it == files.end()) return files.empty(); // a state from before signatures: existence, as it was
    if (fs::file_size(path, ec) != std::uintmax_t(it->second.bytes) || ec) return false;
    return fileSignature(path) == it->second;
}

GalaxyState readState(const std::string& dir, const std::string& name)
{
    const nlohmann::json j = readJson(dir + "/status/" + name + ".json");
    GalaxyState s;
    s.status = str(j, "status");
    s.recon_key = str(j, "recon_key");
    s.stills_key = str(j, "stills_key");
    s.run = str(j, "run");
    s.seconds = num(j, "seconds");
    s.error = str(j, "error");
    s.pid = int(num(j, "pid"));
    s.host = str(j, "host");
    if (j.is_object() && j.contains("files") && j["files"].is_object())
        for (const auto& [rel, f] : j["files"].items())
            if (f.is_object() && f.contains("bytes") && f["bytes"].is_number_integer() && f.contains("fnv1a64") && f["fnv1a64"].is_string())
                s.files[rel] = {f["bytes"].get<std::int64_t>(), f["fnv1a64"].get<std::string>()};
    return s;
}

void writeState(const std::string& dir, const std::string& name, const GalaxyState& s)
{
    nlohmann::json files = nlohmann::json::object();
    for (const auto& [rel, f] : s.files) files[rel] = {{"bytes", f.bytes}, {"fnv1a64", f.fnv1a64}};
    writeJson(dir + "/status/" + name + ".json", {{"name", name},
                                                  {"status", s.status},
                                                  {"recon_key", s.recon_key},
                                                  {"stills_key", s.stills_key},
                                                  {"run", s.run},
                                                  {"seconds", s.seconds},
                                                  {"error", s.error},
                                                  {"pid", s.pid},
                                                  {"host", s.host},
                                                  {"files", files},
                                                  {"updated", utcNow()}});
}

void writeChunkState(const std::string& dir, const std::string& name, const ChunkState& s)
{
    const std::string file = dir + "/status/" + name + ".frames_" + std::to_string(s.first) + "-" + std::to_string(s.last) + ".json";
    writeJson(file, {{"name", name}, {"run", s.run}, {"status", s.status}, {"first", s.first}, {"last", s.last},
                     {"seconds", s.seconds}, {"error", s.error}, {"updated", utcNow()}});
}

std::vector<ChunkState> readChunkStates(const std::string& dir, const std::string& name)
{
    std::vector<ChunkState> out;
    std::error_code ec;
    const std::string prefix = name + ".frames_";
    for (const auto& e : fs::directory_iterator(dir + "/status", ec)) {
        const std::string f = e.path().filename().string();
        if (f.rfind(prefix, 0) != 0 || e.path().extension() != ".json") continue;
        const nlohmann::json j = readJson(e.path().string());
        ChunkState s;
        s.run = str(j, "run");
        s.status = str(j, "status");
        s.error = str(j, "error");
        s.first = int(num(j, "first"));
        s.last = int(num(j, "last"));
        s.seconds = num(j, "seconds");
        out.push_back(s);
    }
    return out;
}

std::string readPlanRun(const std::string& dir) { return str(readJson(dir + "/plan.json"), "run"); }

nlohmann::json readCheckedPlan(const std::string& dir)
{
    const std::string path = dir + "/plan.json";
    if (!fs::exists(path)) throw IoError(dir, "not a batch folder (no plan.json)");
    const nlohmann::json j = readJson(path);
    const auto bad = [&](const std::string& what) { throw IoError(path, "damaged or edited by hand: " + what + "; plan the batch again"); };
    if (!j.is_object()) bad("not a JSON object");
    for (const char* k : {"catalog", "mode", "run", "started"})
        if (j.contains(k) && !j[k].is_string()) bad(std::string("'") + k + "' must be a string");
    if (j.contains("started_epoch") && !(j["started_epoch"].is_number() && std::isfinite(j["started_epoch"].get<double>())))
        bad("'started_epoch' must be a number");
    if (!j.contains("galaxies") || !j["galaxies"].is_array()) bad("no 'galaxies' list");
    int i = 0;
    for (const auto& g : j["galaxies"]) {
        const std::string at = "galaxy #" + std::to_string(++i);
        if (!g.is_object()) bad(at + " is not an object");
        if (!g.contains("name") || !g["name"].is_string() || g["name"].get<std::string>().empty() ||
            g["name"].get<std::string>().find('/') != std::string::npos)
            bad(at + "'s 'name' must be a folder name");
        if (g.contains("action") && !g["action"].is_string()) bad(at + "'s 'action' must be a string");
        const auto& f = g.contains("frames") ? g["frames"] : nlohmann::json(0);
        if (!f.is_number_integer() || f.get<std::int64_t>() < 0 || f.get<std::int64_t>() > 1000000)
            bad(at + "'s 'frames' must be an integer from 0 to 1000000, got " + f.dump());
        const std::int64_t frames = f.get<std::int64_t>();
        if (g.contains("frame_chunks")) {
            if (!g["frame_chunks"].is_array()) bad(at + "'s 'frame_chunks' must be a list");
            for (const auto& ch : g["frame_chunks"])
                if (!ch.is_array() || ch.size() != 2 || !ch[0].is_number_integer() || !ch[1].is_number_integer() ||
                    ch[0].get<std::int64_t>() < 1 || ch[1].get<std::int64_t>() < ch[0].get<std::int64_t>() ||
                    ch[1].get<std::int64_t>() > frames)
                    bad(at + "'s frame chunk " + ch.dump() + " is not [first, last] within its " + std::to_string(frames) + " frames");
        }
    }
    return j;
}

bool planNeedsWork(const std::string& dir, const std::string& name)
{
    const nlohmann::json j = readJson(dir + "/plan.json");
    if (!j.is_object() || !j.contains("galaxies")) return true;
    for (const auto& g : j["galaxies"])
        if (str(g, "name") == name) return str(g, "action") != "skip";
    return true;
}

void writePlan(const Catalog& c, const std::string& dir, const std::string& mode, const std::vector<GalaxyNeeds>& needs)
{
    const double epoch = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    nlohmann::json gs = nlohmann::json::array();
    for (size_t i = 0; i < c.galaxies.size(); ++i) {
        const GalaxyNeeds& n = needs[i];
        nlohmann::json chunks = nlohmann::json::array();
        for (const auto& [a, b] : n.frame_chunks) chunks.push_back({a, b});
        const RenderPlan& r = c.galaxies[i].renders;
        gs.push_back({{"name", c.galaxies[i].name},
                      {"action", !n.any() ? "skip" : n.recon ? "recon" : n.stills ? "renders" : "frames"},
                      {"frames", r.hasFlyby() ? r.frames : 0},
                      {"frame_chunks", chunks}});
    }
    writeJson(dir + "/plan.json", {{"catalog", c.path},
                                   {"mode", mode},
                                   {"run", utcNow() + "-" + std::to_string(long(std::fmod(epoch, 1.0) * 1e6))},
                                   {"started", utcNow()},
                                   {"started_epoch", epoch},
                                   {"galaxies", gs}});
}

void prepareBatchDir(const std::string& dir, bool force)
{
    OutputDir out(dir, "batch", force);
    out.create();
    std::error_code ec;
    fs::create_directories(dir + "/status", ec);
    fs::create_directories(dir + "/logs", ec);
    if (ec) throw IoError(dir, "cannot create status/ and logs/: " + ec.message());
}

std::string stillName(double inclination)
{
    char buf[48];
    if (inclination == std::floor(inclination)) std::snprintf(buf, sizeof buf, "still_%03d", int(inclination));
    else std::snprintf(buf, sizeof buf, "still_%05.1f", inclination);
    std::string s = buf;
    for (char& ch : s)
        if (ch == '.') ch = 'p';
    return s;
}

} // namespace galaxy
