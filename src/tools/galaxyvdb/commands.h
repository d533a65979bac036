#pragma once
// Subcommands of the galaxyvdb tool. Each registers its options on `app` and sets `run`, which main
// calls inside its one try/catch. Commands parse, call the library and report; no physics here.
#include "galaxy/render/camera.h"
#include "galaxy/render/raymarch.h"

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace galaxyvdb {

using Runner = std::function<int()>;

void addSynthCommand(CLI::App& app, Runner& run);
void addRenderCommand(CLI::App& app, Runner& run);
void addInfoCommand(CLI::App& app, Runner& run);
void addTableCommand(CLI::App& app, Runner& run);
void addViewCommand(CLI::App& app, Runner& run);
void addReconCommand(CLI::App& app, Runner& run);

/// The camera and march flags shared by `render` and `view` (same names, same meaning).
struct CameraOptions {
    std::string camera = "ortho";
    galaxy::CameraSpec spec;
    galaxy::MarchSettings march;
};
void addCameraOptions(CLI::App* c, CameraOptions& o);
/// Parses the camera type into spec (throws InputError).
void finishCameraOptions(CameraOptions& o);

/// Progress on stderr: a bar on a terminal, plain lines (every 10%) otherwise.
class Progress {
public:
    Progress(std::string stage, bool quiet);
    void operator()(double fraction);
    void done();
private:
    std::string mStage;
    bool mQuiet, mTty;
    int mLastDecile = -1, mLastWidth = -1;
    double mStart;
};

/// "a b c" from argv, for provenance.
std::string commandLine();
void setCommandLine(int argc, char** argv);

/// Limits TBB's threads for the rest of the process (0 = all cores).
void limitThreads(int n);

} // namespace galaxyvdb
