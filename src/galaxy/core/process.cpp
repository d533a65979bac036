// Child processes (process.h).
#include "galaxy/core/process.h"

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
#include <vector>

extern char** environ;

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

namespace {

// This process's environment with `add` on top ("NAME=value" replaces NAME), built before fork: after it only
// async-signal-safe calls are allowed.
std::vector<std::string> environmentWith(const std::vector<std::string>& add)
{
    std::vector<std::string> out = add;
    for (char** e = environ; *e; ++e) {
        const std::string kv = *e;
        bool replaced = false;
        for (const auto& x : add) replaced |= kv.compare(0, x.find('=') + 1, x, 0, x.find('=') + 1) == 0;
        if (!replaced) out.push_back(kv);
    }
    return out;
}

void forget(pid_t pid)
{
    std::lock_guard<std::mutex> lock(gChildrenMutex);
    gChildren.erase(pid);
}

} // namespace

ProcessResult runProcess(const std::vector<std::string>& argv, const ProcessOptions& opt)
{
    if (argv.empty()) throw InputError("runProcess: no command");
    int log = -1;
    if (!opt.log.empty()) {
        log = ::open(opt.log.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (opt.append ? O_APPEND : O_TRUNC), 0644);
        if (log < 0) throw IoError(opt.log, std::string("cannot open the log: ") + std::strerror(errno));
    }
    std::vector<char*> args, envp;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const std::vector<std::string> env = environmentWith(opt.env);
    for (const std::string& kv : env) envp.push_back(const_cast<char*>(kv.c_str()));
    envp.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_t pid;
    {
        std::lock_guard<std::mutex> lock(gChildrenMutex); // terminateChildren sees every child
        pid = ::fork();
        if (pid == 0) {
            // Only async-signal-safe calls until exec.
            ::prctl(PR_SET_PDEATHSIG, SIGTERM);
            if (::getppid() != parent) ::_exit(127);
            if (log >= 0) {
                ::dup2(log, 1);
                if (opt.stderr_to_log) ::dup2(log, 2);
            }
            ::execve(args[0], args.data(), envp.data());
            ::_exit(127);
        }
        if (pid > 0) gChildren.insert(pid);
    }
    if (log >= 0) ::close(log);
    if (pid < 0) throw IoError(argv[0], std::string("cannot start: ") + std::strerror(errno));
    int status = 0;
    try {
        if (!opt.poll) {
            while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
        } else {
            for (;;) {
                const pid_t r = ::waitpid(pid, &status, WNOHANG);
                if (r == pid || (r < 0 && errno != EINTR)) break;
                opt.poll();
                ::usleep(250000);
            }
            opt.poll();
        }
    } catch (...) {
        ::kill(pid, SIGTERM);
        while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
        forget(pid);
        throw;
    }
    forget(pid);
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

std::string logTail(const std::string& file, int lines)
{
    std::ifstream in(file);
    std::vector<std::string> all;
    for (std::string l; std::getline(in, l);) all.push_back(l);
    std::string out;
    for (size_t i = all.size() > size_t(lines) ? all.size() - lines : 0; i < all.size(); ++i) out += "\n  " + all[i];
    return out;
}

std::string selfExecutable()
{
    std::error_code ec;
    const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec) throw IoError("/proc/self/exe", "cannot find the running executable: " + ec.message());
    return p.string();
}

} // namespace galaxy
