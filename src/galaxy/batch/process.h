#pragma once
// Child processes of `galaxyvdb batch`: each step of a galaxy (recon, render, flyby) runs as a sub-process of the
// same binary, so a crash or a failure stays with its galaxy. Children die with the thread that started them
// (PR_SET_PDEATHSIG, SIGTERM: recon then removes what it was writing), so a killed batch leaves no orphans
// writing into its folder.
#include <string>
#include <vector>

namespace galaxy {

struct ProcessResult {
    int exit_code = -1;  ///< the exit status, or -1 when killed by a signal
    int signal = 0;      ///< the signal that killed it
    bool ok() const { return exit_code == 0; }
    std::string describe() const; ///< "exit status 1", "killed by signal 9"
};

/// Runs argv[0] with argv (no shell), stdout and stderr appended to `logFile`, and waits. Throws IoError when the
/// log cannot be opened or the process cannot be started.
ProcessResult runProcess(const std::vector<std::string>& argv, const std::string& logFile);

/// Sends SIGTERM to every child runProcess is waiting for (for a batch asked to stop).
void terminateChildren();

/// The last line of `logFile` that starts with "galaxyvdb " (an error in the documented format), or "".
std::string lastErrorLine(const std::string& logFile);

/// The path of the running executable (/proc/self/exe).
std::string selfExecutable();

} // namespace galaxy
