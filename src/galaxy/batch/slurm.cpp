// A batch on Slurm (slurm.h): the job scripts, their submission with sbatch, and the collect step.
#include "galaxy/batch/slurm.h"

#include "galaxy/batch/batch_state.h"
#include "galaxy/core/process.h"
#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace galaxy {

namespace fs = std::filesystem;

namespace {

// Single-quoted for bash.
std::string quote(const std::string& s)
{
    std::string o = "'";
    for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return o + "'";
}

// A value for an #SBATCH line: double-quoted, as sbatch's own parser reads it (a backslash escapes the next
// character, quotes group, an unquoted '#' starts a comment), so that spaces and shell metacharacters stay in it.
std::string sbatchQuote(const std::string& s)
{
    std::string o = "\"";
    for (char c : s) o += c == '"' || c == '\\' ? std::string("\\") + c : std::string(1, c);
    return o + "\"";
}

// A path inside sbatch's --output pattern, where '%' starts a replacement (%j, %A, %a) and "%%" is one '%'.
std::string outputPatternPath(const std::string& s)
{
    std::string o;
    for (char c : s) o += c == '%' ? std::string("%%") : std::string(1, c);
    return o;
}

// The value as the message shows it: control characters spelled out (a newline as \n).
std::string shown(const std::string& s)
{
    std::string o;
    for (unsigned char c : s) {
        if (c == '\n') o += "\\n";
        else if (c == '\r') o += "\\r";
        else if (c == '\t') o += "\\t";
        else if (c < 0x20 || c == 0x7f) o += "\\x" + std::string(1, "0123456789abcdef"[c >> 4]) + "0123456789abcdef"[c & 15];
        else o += char(c);
    }
    return o;
}

// Everything that goes into a job script is checked first: a newline in a value would end its #SBATCH line or
// its command and start a line of its own (a command the job runs), so no control character is accepted.
void checkScriptText(const std::string& option, const std::string& value)
{
    for (unsigned char c : value) {
        if (c >= 0x20 && c != 0x7f) continue;
        throw InputError(option + " '" + shown(value) + "': contains " + (c == '\n' ? "a newline" : "a control character") +
                         ", which cannot go into a Slurm job script");
    }
}

// The option values the job scripts carry, checked against what Slurm accepts, before anything is written.
void checkSlurmValues(const Catalog& c, const BatchOptions& o, const SlurmOptions& s)
{
    checkScriptText("-o", o.out);
    checkScriptText("the catalogue's path", c.path);
    checkScriptText("the galaxyvdb executable's path", o.exe);
    // sbatch's --output would read a backslash as "no replacements" and drop it from the log path.
    if (o.out.find('\\') != std::string::npos)
        throw InputError("-o '" + o.out + "': contains a backslash, which Slurm's --output log path cannot hold");
    // A partition name, or a comma-separated list of them (sbatch --partition).
    static const std::regex partition("[A-Za-z0-9_.-]+(,[A-Za-z0-9_.-]+)*");
    if (!s.partition.empty() && !std::regex_match(s.partition, partition))
        throw InputError("--partition '" + shown(s.partition) + "': not a Slurm partition name (letters, digits, '_', '.', '-'; "
                         "several separated by commas)");
    // sbatch --time: minutes, minutes:seconds, hours:minutes:seconds, days-hours, days-hours:minutes,
    // days-hours:minutes:seconds, or UNLIMITED / INFINITE.
    static const std::regex time("[0-9]+(:[0-9]+){0,2}|[0-9]+-[0-9]+(:[0-9]+){0,2}|UNLIMITED|INFINITE",
                                 std::regex::icase);
    if (!s.time.empty() && !std::regex_match(s.time, time))
        throw InputError("--time '" + shown(s.time) + "': not a Slurm time limit (MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, "
                         "D-HH:MM:SS or UNLIMITED)");
}

std::string arrayList(const std::vector<int>& idx)
{
    std::string s;
    for (int i : idx) { // appended piece by piece: GCC 12's -Wrestrict misfires on "," + std::string
        if (!s.empty()) s += ',';
        s += std::to_string(i);
    }
    return s;
}

void writeScript(const std::string& path, const std::string& text)
{
    writeFileAtomically(path, text, /*executable=*/true);
}

// One job script: the #SBATCH header, then the batch tool's task.
std::string script(const std::string& job, const std::string& array, int cpus, const SlurmOptions& s, const BatchOptions& o,
                   const std::string& catalog, const std::string& task)
{
    const std::string logs = fs::absolute(o.out + "/slurm/logs").lexically_normal().string();
    std::ostringstream t;
    t << "#!/bin/bash\n# Written by galaxyvdb batch --slurm; submit.sh submits the three jobs again.\n";
    t << "#SBATCH --job-name=galaxyvdb-" << job << "\n";
    if (!array.empty()) t << "#SBATCH --array=" << array << "\n";
    t << "#SBATCH --cpus-per-task=" << cpus << "\n#SBATCH --ntasks=1\n";
    t << "#SBATCH --output=" << sbatchQuote(outputPatternPath(logs) + "/" + job + (array.empty() ? "_%j.out" : "_%A_%a.out")) << "\n";
    if (!s.partition.empty()) t << "#SBATCH --partition=" << s.partition << "\n"; // checked: no quoting needed
    if (!s.time.empty()) t << "#SBATCH --time=" << s.time << "\n";
    t << "set -eu\nexec " << quote(o.exe) << " batch " << quote(catalog) << " -o " << quote(fs::absolute(o.out).lexically_normal().string())
      << " " << task << (o.force ? " --force" : "") << "\n";
    return t.str();
}

// sbatch --parsable [--dependency=afterany:DEP] SCRIPT -> the job id.
std::string sbatch(const std::string& exe, const std::string& scriptPath, const std::string& dependency, const std::string& outFile)
{
    std::vector<std::string> argv{exe, "--parsable"};
    if (!dependency.empty()) argv.push_back("--dependency=afterany:" + dependency);
    argv.push_back(scriptPath);
    fs::remove(outFile);
    const ProcessResult r = runProcess(argv, outFile);
    std::ifstream in(outFile);
    std::string line, last, all;
    while (std::getline(in, line))
        if (!line.empty()) last = line, all += (all.empty() ? "" : "; ") + line;
    const std::string id = last.substr(0, last.find(';'));
    if (!r.ok() || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
        throw IoError(scriptPath, "sbatch refused the job (" + r.describe() + "): " + all);
    return id;
}

// The cluster's MaxArraySize (`scontrol show config`: "MaxArraySize = 1001"; array indices must be below it), or 0
// when scontrol is missing or does not say (then sbatch itself is the judge, and a refusal is rolled back).
long maxArraySize(const std::string& scontrol, const std::string& outFile)
{
    if (scontrol.empty()) return 0;
    fs::remove(outFile);
    const ProcessResult r = runProcess({scontrol, "show", "config"}, outFile);
    std::ifstream in(outFile);
    std::string line;
    long v = 0;
    static const std::regex re(R"(^\s*MaxArraySize\s*=\s*([0-9]+)\s*$)");
    std::smatch m;
    while (std::getline(in, line))
        if (std::regex_match(line, m, re)) v = std::stol(m[1]);
    fs::remove(outFile);
    return r.ok() ? v : 0;
}

// Refuses (InputError, before anything is submitted) job arrays the cluster's MaxArraySize would refuse: the recon
// array's indices are the galaxies', the fly-by's 0 .. chunks - 1.
void checkArraySizes(const std::vector<int>& recon, int chunks, const std::string& scontrolOut)
{
    if (const long maxArray = maxArraySize(findProgram("scontrol"), scontrolOut); maxArray > 0) {
        const auto refuse = [&](const std::string& what, long top, const std::string& hint) {
            throw InputError("the " + what + " job array would reach index " + std::to_string(top) + ", and this cluster's MaxArraySize is " +
                             std::to_string(maxArray) + " (indices 0 to " + std::to_string(maxArray - 1) + "; `scontrol show config`): " + hint +
                             "; nothing was submitted");
        };
        if (!recon.empty() && recon.back() >= maxArray)
            refuse("recon", recon.back(), "split the catalogue into batches of at most " + std::to_string(maxArray) + " galaxies");
        if (chunks > maxArray) refuse("fly-by", chunks - 1, "give a larger chunk (frames per task) in the catalogue's renders");
    }
}

// Submitted jobs, cancelled again (scancel) unless the whole submission went through.
class Submitted {
public:
    explicit Submitted(std::string scancel, std::string outFile) : mScancel(std::move(scancel)), mOut(std::move(outFile)) {}
    void add(const std::string& id) { mIds.push_back(id); }
    void commit() { mIds.clear(); }
    // Cancels what was queued; returns what the message should say.
    std::string rollBack()
    {
        if (mIds.empty()) return "";
        std::string ids;
        for (const std::string& id : mIds) ids += (ids.empty() ? "" : ", ") + id;
        if (mScancel.empty()) return "; job(s) " + ids + " were queued and could not be cancelled (no scancel on PATH): cancel them";
        std::vector<std::string> argv{mScancel};
        argv.insert(argv.end(), mIds.begin(), mIds.end());
        const ProcessResult r = runProcess(argv, mOut);
        fs::remove(mOut);
        mIds.clear();
        return r.ok() ? "; cancelled job(s) " + ids + ", which were already queued: nothing of this batch is left in the queue"
                      : "; job(s) " + ids + " were queued and scancel failed (" + r.describe() + "): cancel them";
    }

private:
    std::string mScancel, mOut;
    std::vector<std::string> mIds;
};

} // namespace

std::string findProgram(const std::string& program)
{
    const char* path = std::getenv("PATH");
    std::stringstream dirs(path ? path : "");
    std::string d;
    while (std::getline(dirs, d, ':')) {
        const fs::path p = fs::path(d.empty() ? "." : d) / program;
        if (::access(p.c_str(), X_OK) == 0) return p.string();
    }
    return "";
}

SlurmSubmission submitSlurm(const Catalog& c, const BatchOptions& o, const SlurmOptions& s)
{
    checkSlurmValues(c, o, s); // before anything is written or submitted
    const std::string sb = findProgram("sbatch");
    if (sb.empty()) throw IoError("sbatch", "not found on PATH: --slurm needs Slurm's client commands (Debian: slurm-client)");
    if (s.cpus_per_task < 1) throw InputError("--cpus-per-task must be at least 1");
    std::vector<GalaxyNeeds> needs;
    std::vector<int> recon;
    int chunks = 0;
    for (size_t i = 0; i < c.galaxies.size(); ++i) {
        needs.push_back(galaxyNeeds(c, i, o.out, c.galaxies[i].renders.chunk));
        if (needs[i].recon || needs[i].stills) recon.push_back(int(i));
        chunks += int(needs[i].frame_chunks.size());
    }
    requireBatchRoom(c, o.out, needs); // before anything is written or submitted
    prepareBatchDir(o.out, o.force);
    const std::string dir = o.out + "/slurm";
    fs::create_directories(dir + "/logs");
    writePlan(c, o.out, "slurm", needs);
    const std::string threads = " --threads \"${SLURM_CPUS_PER_TASK:-" + std::to_string(s.cpus_per_task) + "}\"";
    // Only this plan's scripts: a job with nothing to do has none.
    fs::remove(dir + "/recon.sbatch");
    fs::remove(dir + "/flyby.sbatch");
    if (!recon.empty())
        writeScript(dir + "/recon.sbatch", script("recon", arrayList(recon), s.cpus_per_task, s, o, c.path,
                                                  "--task recon --index \"$SLURM_ARRAY_TASK_ID\"" + threads));
    if (chunks > 0)
        writeScript(dir + "/flyby.sbatch", script("flyby", "0-" + std::to_string(chunks - 1), s.cpus_per_task, s, o, c.path,
                                                  "--task flyby --index \"$SLURM_ARRAY_TASK_ID\"" + threads));
    writeScript(dir + "/collect.sbatch", script("collect", "", 1, s, o, c.path, "--task collect"));
    // All or nothing: arrays the cluster would refuse are refused before anything is queued, and a refusal after
    // a job went in cancels what went in.
    checkArraySizes(recon, chunks, dir + "/.scontrol.out");
    Submitted queued(findProgram("scancel"), dir + "/.scancel.out");
    // The same error, with what the roll-back did appended (what() is "PATH: message").
    const auto rolledBack = [&](const IoError& e) {
        return IoError(e.path(), std::string(e.what()).substr(e.path().size() + 2) + queued.rollBack());
    };
    const auto submitOne = [&](const std::string& script, const std::string& dependency) {
        try {
            const std::string id = sbatch(sb, script, dependency, dir + "/.sbatch.out");
            queued.add(id);
            return id;
        } catch (const IoError& e) {
            throw rolledBack(e);
        }
    };
    SlurmSubmission r;
    r.recon_tasks = int(recon.size());
    r.flyby_tasks = chunks;
    std::string submit = "#!/bin/bash\n# Submits this plan's jobs again (galaxyvdb batch --slurm plans a new run).\nset -eu\ncd \"$(dirname \"$0\")\"\n";
    std::string dep;
    if (!recon.empty()) {
        r.recon_job = dep = submitOne(dir + "/recon.sbatch", "");
        submit += "recon=$(sbatch --parsable recon.sbatch); echo \"recon $recon\"\n";
    }
    if (chunks > 0) {
        r.flyby_job = submitOne(dir + "/flyby.sbatch", dep);
        submit += std::string("flyby=$(sbatch --parsable ") + (dep.empty() ? "" : "--dependency=afterany:$recon ") +
                  "flyby.sbatch); echo \"flyby $flyby\"\n";
        dep = r.flyby_job;
    }
    r.collect_job = submitOne(dir + "/collect.sbatch", dep);
    submit += std::string("sbatch --parsable ") +
              (chunks > 0 ? "--dependency=afterany:$flyby " : !recon.empty() ? "--dependency=afterany:$recon " : "") + "collect.sbatch\n";
    fs::remove(dir + "/.sbatch.out");
    try {
        writeScript(dir + "/submit.sh", submit);
        writeFileAtomically(dir + "/jobs.json", nlohmann::json{{"recon", r.recon_job}, {"flyby", r.flyby_job}, {"collect", r.collect_job},
                                                               {"run", readPlanRun(o.out)}}.dump(2) + "\n");
    } catch (const IoError& e) { // jobs nobody could follow (no jobs.json: --status could not say what runs)
        throw rolledBack(e);
    }
    queued.commit();
    return r;
}

PlannedChunk plannedChunk(const Catalog& c, const std::string& dir, int k)
{
    const nlohmann::json plan = readCheckedPlan(dir);
    int n = 0;
    for (const auto& g : plan["galaxies"]) {
        for (const auto& ch : g["frame_chunks"]) {
            if (n++ != k) continue;
            const std::string name = g["name"].get<std::string>();
            for (size_t i = 0; i < c.galaxies.size(); ++i)
                if (c.galaxies[i].name == name) return {i, ch[0].get<int>(), ch[1].get<int>()};
            throw InputError(dir + "/plan.json: galaxy '" + name + "' is not in the catalogue");
        }
    }
    throw InputError(dir + "/plan.json: no fly-by chunk " + std::to_string(k) + " (" + std::to_string(n) + " planned)");
}

std::vector<GalaxyOutcome> collectBatch(const Catalog& c, const std::string& dir)
{
    std::vector<GalaxyOutcome> out;
    for (size_t i = 0; i < c.galaxies.size(); ++i) out.push_back(finishGalaxy(c, i, dir));
    writeSummary(dir, out);
    return out;
}

} // namespace galaxy
