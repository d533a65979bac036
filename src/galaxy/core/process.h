#pragma once
// Child processes, the one way galaxyvdb starts them: argv with no shell (nothing in a path or name is ever
// interpreted), stdout and stderr into a log file, the environment with additions, and a poll while it runs.
// Used by batch (each step of a galaxy as a sub-process of the same binary, so a crash stays with its galaxy),
// blender render (Blender) and movie encoding (ffmpeg). Children die with the thread that started them
// (PR_SET_PDEATHSIG, SIGTERM: recon then removes what it was writing), so a killed batch leaves no orphans writing
// into its folder.
//
//   galaxy::ProcessResult r = galaxy::runProcess({exe, "recon", ...}, "DIR/logs/g1.log");
#include <functional>
#include <string>
#include <vector>

namespace galaxy {

struct ProcessResult {
    int exit_code = -1;  ///< the exit status, or -1 when killed by a signal
    int signal = 0;      ///< the signal that killed it
    bool ok() const { return exit_code == 0; }
    std::string describe() const; ///< "exit status 1", "killed by signal 9"
};

struct ProcessOptions {
    std::string log;                ///< the child's stdout (and stderr, with stderr_to_log) go here; empty: inherited
    bool append = true;             ///< append to the log, else truncate it
    bool stderr_to_log = true;      ///< false: the child's stderr stays the caller's (Blender's own messages)
    std::vector<std::string> env;   ///< "NAME=value" added to (or replacing in) this process's environment
    /// Called about 4 times a second while the child runs, and once after. An exception from it stops the child
    /// (SIGTERM, then waited for) and is rethrown.
    std::function<void()> poll;
};

/// Runs argv[0] with argv (no shell) and waits. Throws IoError when the log cannot be opened or the process cannot
/// be started (naming argv[0]).
ProcessResult runProcess(const std::vector<std::string>& argv, const ProcessOptions& opt);

/// runProcess with stdout and stderr appended to `logFile`.
inline ProcessResult runProcess(const std::vector<std::string>& argv, const std::string& logFile)
{
    ProcessOptions opt;
    opt.log = logFile;
    return runProcess(argv, opt);
}

/// Sends SIGTERM to every child runProcess is waiting for (for a batch asked to stop).
void terminateChildren();

/// The last line of `logFile` that starts with "galaxyvdb " (an error in the documented format), or "".
std::string lastErrorLine(const std::string& logFile);

/// The last `lines` lines of `file`, each on its own line indented by two spaces ("" when unreadable).
std::string logTail(const std::string& file, int lines);

/// The path of the running executable (/proc/self/exe).
std::string selfExecutable();

} // namespace galaxy
