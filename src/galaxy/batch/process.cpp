// Sub-processes of the batch tool (process.h).
#include "galaxy/batch/process.h"

#include "galaxy/core/error.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

namespace galaxy {

namespace {
std::mutex gChildrenMutex;
std::set<pid_t> gChildren;
} // namespace

std::string ProcessResult::describe() const
{
    if (signal) return "killed by signal " + std::to_string(signal) + " (" + strsignal(signal) + ")";
    return "exit status " + std::to_string(exit_code);
}

ProcessResult runProcess(const std::vector<std::string>& argv, const std::string& logFile)
{
    if (argv.empty()) throw InputError("runProcess: no command");
    const int log = ::open(logFile.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log < 0) throw IoError(logFile, std::string("cannot open the log: ") + std::strerror(errno));
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_t pid;
    {
        std::lock_guard<std::mutex> lock(gChildrenMutex); // terminateChildren sees every child
        pid = ::fork();
        if (pid == 0) {
            // Only async-signal-safe calls until exec.
            ::prctl(PR_SET_PDEATHSIG, SIGTERM);
            if (::getppid() != parent) ::_exit(127);
            ::dup2(log, 1);
            ::dup2(log, 2);
            ::execv(args[0], args.data());
            ::_exit(127);
        }
        if (pid > 0) gChildren.insert(pid);
    }
    ::close(log);
    if (pid < 0) throw IoError(argv[0], std::string("cannot start: ") + std::strerror(errno));
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
    {
        std::lock_guard<std::mutex> lock(gChildrenMutex);
        gChildren.erase(pid);
    }
    ProcessResult r;
    if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
    else if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    return r;
}

void terminateChildren()
{
    std::lock_guard<std::mutex> lock(gChildrenMutex);
    for (pid_t p : gChildren) ::kill(p, SIGTERM);
}

std::string lastErrorLine(const std::string& logFile)
{
    std::ifstream in(logFile);
    std::string line, last;
    while (std::getline(in, line))
        if (line.rfind("galaxyvdb ", 0) == 0) last = line;
    return last;
}

std::string selfExecutable()
{
    std::error_code ec;
    const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec) throw IoError("/proc/self/exe", "cannot find the running executable: " + ec.message());
    return p.string();
}

} // namespace galaxy
