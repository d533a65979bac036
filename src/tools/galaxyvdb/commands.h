#pragma once
// Subcommands of the galaxyvdb tool. Each registers its options on `app` and sets `run`, which main
// calls inside its one try/catch. Commands parse, call the library and report; no physics here.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace galaxyvdb {

using Runner = std::function<int()>;

void addSynthCommand(CLI::App& app, Runner& run);
void addRenderCommand(CLI::App& app, Runner& run);
void addInfoCommand(CLI::App& app, Runner& run);
void addTableCommand(CLI::App& app, Runner& run);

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
