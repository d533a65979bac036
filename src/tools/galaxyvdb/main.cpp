// galaxyvdb: one binary, one subcommand per file. Errors are caught here and printed as
// "galaxyvdb <cmd>: <file>: <what is wrong>", with a non-zero exit.
#include "commands.h"

#include "galaxy/core/error.h"
#include "galaxy/core/nearest_name.h"

#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace galaxyvdb {

namespace {
std::string gCommandLine;
std::vector<std::string> gCommandArgs;
std::unique_ptr<tbb::global_control> gThreads;
double nowSeconds()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
// The first "--name" on the command line that the subcommand does not know, with the nearest known flag: "" when
// every flag is known. Checked before CLI11 parses, so a misspelt flag is reported as such, not as a missing one.
std::string unknownFlag(const CLI::App& sub, int argc, char** argv, int first)
{
    std::vector<std::string> names;
    for (const CLI::Option* o : sub.get_options())
        for (const std::string& n : o->get_lnames()) names.push_back(n);
    for (int i = first; i < argc; ++i) {
        const std::string t = argv[i];
        if (t == "--") break;
        if (t.size() < 3 || t.compare(0, 2, "--") != 0) continue;
        const std::string name = t.substr(2, t.find('=') == std::string::npos ? std::string::npos : t.find('=') - 2);
        if (std::find(names.begin(), names.end(), name) != names.end()) continue;
        const std::string best = galaxy::nearestName(name, names); // within 3 edits
        return "unknown option --" + name + (best.empty() ? "" : "; did you mean --" + best + "?") + " (see --help)";
    }
    return "";
}
} // namespace

std::string commandLine() { return gCommandLine; }
const std::vector<std::string>& commandArgs() { return gCommandArgs; }
void setCommandLine(int argc, char** argv)
{
    for (int i = 0; i < argc; ++i) gCommandLine += (i ? " " : "") + std::string(argv[i]), gCommandArgs.push_back(argv[i]);
}

void limitThreads(int n)
{
    if (n > 0) gThreads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(n));
}

Progress::Progress(std::string name, bool quiet)
    : mName(std::move(name)), mQuiet(quiet), mTty(::isatty(2) != 0), mStart(nowSeconds()) {}

double Progress::elapsed() const { return nowSeconds() - mStart; }

double Progress::eta(double el, double f) { return f > 0.02 ? el * (1.0 - f) / f : 0.0; }

void Progress::operator()(double f)
{
    if (mQuiet) return;
    const double el = elapsed();
    if (mTty) {
        const int width = int(f * 30.0 + 0.5);
        if (width == mLastWidth) return;
        mLastWidth = width;
        std::fprintf(stderr, "\r%s [%-30s] %3d%%  %.1fs, ETA %.1fs ", mName.c_str(), std::string(width, '#').c_str(),
                     int(f * 100.0), el, eta(el, f));
    } else {
        const int decile = int(f * 10.0);
        if (decile == mLastDecile) return;
        mLastDecile = decile;
        std::fprintf(stderr, "%s: %d%% (%.1fs, ETA %.1fs)\n", mName.c_str(), decile * 10, el, eta(el, f));
    }
    std::fflush(stderr);
}

void Progress::operator()(double f, const std::string& stage, const std::string& detail)
{
    if (mQuiet) return;
    const double el = elapsed();
    if (mTty) {
        const int w = int(f * 30 + 0.5);
        std::fprintf(stderr, "\r\033[K%s %-10s [%-30s] %3d%% %6.1fs ETA %5.1fs  %s", mName.c_str(), stage.c_str(),
                     std::string(size_t(w), '#').c_str(), int(f * 100), el, eta(el, f), detail.c_str());
        if (stage == "done") std::fprintf(stderr, "\n");
    } else if (stage != mLastStage || !detail.empty()) {
        std::fprintf(stderr, "%s: %s %3d%% (%.1fs, ETA %.1fs)%s%s\n", mName.c_str(), stage.c_str(), int(f * 100), el, eta(el, f),
                     detail.empty() ? "" : ": ", detail.c_str());
    }
    mLastStage = stage;
    std::fflush(stderr);
}

void Progress::done()
{
    if (mQuiet) return;
    if (mTty) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "%s: done in %.2fs\n", mName.c_str(), elapsed());
}

} // namespace galaxyvdb

int main(int argc, char** argv)
{
    galaxyvdb::setCommandLine(argc, argv);
    CLI::App app{"galaxyvdb: 3D volumes of spiral galaxies from 2D images (Hildebrand, Magnor & Froehlich 2006)"};
    app.set_version_flag("--version", GALAXYVDB_VERSION);
    app.require_subcommand(1);
    galaxyvdb::Runner run;
    galaxyvdb::addSynthCommand(app, run);
    galaxyvdb::addRenderCommand(app, run);
    galaxyvdb::addInfoCommand(app, run);
    galaxyvdb::addTableCommand(app, run);
    galaxyvdb::addViewCommand(app, run);
    galaxyvdb::addReconCommand(app, run);
    galaxyvdb::addFlybyCommand(app, run);
    galaxyvdb::addGradeCommand(app, run);
    galaxyvdb::addBakeCommand(app, run);
    galaxyvdb::addBlenderCommand(app, run);
    galaxyvdb::addBatchCommand(app, run);
    galaxyvdb::addGeometryCommand(app, run);
    if (!GALAXYVDB_WITH_GPU && argc > 1 && std::string(argv[1]) == "view") {
        std::cerr << "galaxyvdb view: " << galaxyvdb::kNoGpu << "\n";
        return 1;
    }
    if (argc > 1 && argv[1][0] != '-') {
        // An unknown subcommand is a flag error (exit 2) with the nearest name, also with --help after it.
        std::vector<std::string> names;
        for (const CLI::App* sub : app.get_subcommands({})) names.push_back(sub->get_name());
        if (std::find(names.begin(), names.end(), argv[1]) == names.end()) {
            const std::string best = galaxy::nearestName(argv[1], names);
            std::cerr << "galaxyvdb: unknown command '" << argv[1] << "'" << (best.empty() ? "" : "; did you mean '" + best + "'?")
                      << " (see galaxyvdb --help)\n";
            return 2;
        }
    }
    if (argc > 1) {
        for (const CLI::App* sub : app.get_subcommands({})) {
            if (sub->get_name() != argv[1]) continue;
            std::string name = sub->get_name();
            int first = 2;
            if (argc > 2) // a nested subcommand ("blender render") checks its own flags
                for (const CLI::App* nested : sub->get_subcommands({}))
                    if (nested->get_name() == argv[2]) sub = nested, name += " " + nested->get_name(), first = 3;
            const std::string unknown = galaxyvdb::unknownFlag(*sub, argc, argv, first);
            if (!unknown.empty()) {
                std::cerr << "galaxyvdb " << name << ": " << unknown << "\n";
                return 2;
            }
        }
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e); // --help, --version
        // The documented format: "galaxyvdb <cmd>: <what is wrong>".
        const std::string cmd = app.get_subcommands().empty() ? "" : " " + app.get_subcommands().front()->get_name();
        std::cerr << "galaxyvdb" << cmd << ": " << e.what() << " (see galaxyvdb" << cmd << " --help)\n";
        return 2; // every flag error, as the README says (CLI11's own codes differ by kind)
    }
    std::string cmd = app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name();
    if (!cmd.empty() && !app.get_subcommands().front()->get_subcommands().empty())
        cmd += " " + app.get_subcommands().front()->get_subcommands().front()->get_name();
    try {
        return run();
    } catch (const galaxy::Cancelled& e) {
        std::cerr << "galaxyvdb " << cmd << ": " << e.what() << "\n";
        return 130; // as a shell reports a process stopped by SIGINT
    } catch (const galaxy::Error& e) {
        std::cerr << "galaxyvdb " << cmd << ": " << e.what() << "\n";
    } catch (const std::filesystem::filesystem_error& e) {
        // A path the file system refuses (a symlink loop, no permission): the path and the reason, not an internal error.
        std::cerr << "galaxyvdb " << cmd << ": " << (e.path1().empty() ? std::string() : e.path1().string() + ": ")
                  << e.code().message() << "\n";
    } catch (const std::exception& e) {
        std::cerr << "galaxyvdb " << cmd << ": internal error: " << e.what() << "\n";
    }
    return 1;
}
