// galaxyvdb: one binary, one subcommand per file. Errors are caught here and printed as
// "galaxyvdb <cmd>: <file>: <what is wrong>", with a non-zero exit.
#include "commands.h"

#include "galaxy/core/error.h"

#include <tbb/global_control.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

namespace galaxyvdb {

namespace {
std::string gCommandLine;
std::unique_ptr<tbb::global_control> gThreads;
double nowSeconds()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
} // namespace

std::string commandLine() { return gCommandLine; }
void setCommandLine(int argc, char** argv)
{
    for (int i = 0; i < argc; ++i) gCommandLine += (i ? " " : "") + std::string(argv[i]);
}

void limitThreads(int n)
{
    if (n > 0) gThreads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(n));
}

Progress::Progress(std::string stage, bool quiet)
    : mStage(std::move(stage)), mQuiet(quiet), mTty(::isatty(2) != 0), mStart(nowSeconds()) {}

void Progress::operator()(double f)
{
    if (mQuiet) return;
    const double el = nowSeconds() - mStart;
    const double eta = f > 0.0 ? el * (1.0 - f) / f : 0.0;
    if (mTty) {
        const int width = int(f * 30.0 + 0.5);
        if (width == mLastWidth) return;
        mLastWidth = width;
        std::fprintf(stderr, "\r%s [%-30s] %3d%%  %.1fs, ETA %.1fs ", mStage.c_str(), std::string(width, '#').c_str(),
                     int(f * 100.0), el, eta);
    } else {
        const int decile = int(f * 10.0);
        if (decile == mLastDecile) return;
        mLastDecile = decile;
        std::fprintf(stderr, "%s: %d%% (%.1fs, ETA %.1fs)\n", mStage.c_str(), decile * 10, el, eta);
    }
    std::fflush(stderr);
}

void Progress::done()
{
    if (mQuiet) return;
    if (mTty) std::fprintf(stderr, "\n");
    std::fprintf(stderr, "%s: done in %.2fs\n", mStage.c_str(), nowSeconds() - mStart);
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
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    const std::string cmd = app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name();
    try {
        return run();
    } catch (const galaxy::Error& e) {
        std::cerr << "galaxyvdb " << cmd << ": " << e.what() << "\n";
    } catch (const std::exception& e) {
        std::cerr << "galaxyvdb " << cmd << ": internal error: " << e.what() << "\n";
    }
    return 1;
}
