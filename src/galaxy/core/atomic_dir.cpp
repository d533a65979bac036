#include "galaxy/core/atomic_dir.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>
#include <system_error>
#include <vector>

namespace galaxy {

namespace fs = std::filesystem;

namespace {

// "out/m81/" and "out/./m81" name the folder "out/m81".
fs::path folderPath(const std::string& dir)
{
    if (dir.empty()) throw InputError("the output folder's name is empty");
    fs::path p = fs::path(dir).lexically_normal();
    if (p.filename().empty() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
    return p;
}

// Files a fly-by writes (and AtomicFile's temporaries of them), for folders from before the marker.
bool isFlybyName(const std::string& n)
{
    static const std::regex names(R"(path\.json|overlay\.png|frame_[0-9]{5,}\.exr|\.(frame_[0-9]{5,}|path|overlay)\.tmp[0-9]+\.(exr|json|png))");
    return std::regex_match(n, names);
}

// "notes.txt, sub, todo.md, ..." (sorted, the first three).
std::string someEntries(const fs::path& dir)
{
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().filename() != kOutputDirLock) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    std::string s;
    for (size_t i = 0; i < names.size() && i < 3; ++i) s += (i ? ", " : "") + names[i];
    if (names.size() > 3) s += ", ...";
    return s;
}

// Empty but perhaps for a lock file (another writer's DirLock in a folder it has not marked yet, which refuses this
// writer itself naming its pid, or one a killed run left) and for the marker being written (AtomicFile's temporary of
// it: another writer of the same folder, e.g. a fly-by chunk beside this one on Slurm, between its mkdir and its
// marker).
bool emptyButLock(const fs::path& dir)
{
    std::string markerTemp = "."; // AtomicFile's temporary of the marker: "..galaxyvdb.tmpPID" (appended: GCC 12's
    markerTemp += kOutputDirMarker; // -Wrestrict misfires on "." + std::string)
    markerTemp += ".tmp";
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (name != kOutputDirLock && name.rfind(markerTemp, 0) != 0) return false;
    }
    return !ec;
}

enum class Use { Replace, InPlace };

// Throws IoError unless `dir` may be used; returns true for a foreign folder taken with `force`.
bool checkOutputDir(const fs::path& dir, const std::string& command, Use use, bool force)
{
    std::error_code ec;
    const fs::file_status st = fs::status(dir, ec);
    if (!fs::exists(st)) return false;
    if (!fs::is_directory(st)) throw IoError(dir.string(), "exists and is not a folder; choose another output folder");
    if (emptyButLock(dir)) return false;
    const std::string owner = outputDirCommand(dir.string());
    if (use == Use::Replace ? owner == command : !owner.empty()) return false;
    if (force) return true;
    const std::string action = use == Use::Replace ? "replace it" : "write into it anyway";
    if (!owner.empty()) {
        throw IoError(dir.string(), "not written by galaxyvdb " + command + " (it holds the output of galaxyvdb " + owner +
                                        ", which " + command + " would delete); pass --force to " + action);
    }
    throw IoError(dir.string(), "this folder is not empty and was not written by galaxyvdb (it holds " + someEntries(dir) +
                                    "); pass --force to " + action);
}

} // namespace

std::string outputDirCommand(const std::string& dir)
{
    const fs::path d(dir);
    std::error_code ec;
    if (std::ifstream m(d / kOutputDirMarker); m) {
        std::string line;
        std::getline(m, line);
        if (line.rfind("galaxyvdb ", 0) == 0) {
            std::string cmd = line.substr(10);
            cmd.erase(std::find_if(cmd.begin(), cmd.end(), [](unsigned char c) { return std::isspace(c); }), cmd.end());
            if (!cmd.empty()) return cmd;
        }
    }
    // Written before the marker: recon's fit.json names its generator.
    if (fs::is_regular_file(d / "fit.json", ec)) {
        std::ifstream f(d / "fit.json");
        const nlohmann::json j = nlohmann::json::parse(f, nullptr, /*allow_exceptions=*/false);
        if (j.is_object() && j.contains("galaxyvdb") && j["galaxyvdb"] == "recon") return "recon";
    }
    // ... and a fly-by's folder holds its path.json and nothing but the files it writes.
    if (fs::is_regular_file(d / "path.json", ec)) {
        bool all = true;
        for (const auto& e : fs::directory_iterator(d, ec)) {
            if (!e.is_regular_file() || !isFlybyName(e.path().filename().string())) {
                all = false;
                break;
            }
        }
        if (all && !ec) return "flyby";
    }
    return {};
}

void markOutputDir(const std::string& dir, const std::string& command)
{
    writeFileAtomically((fs::path(dir) / kOutputDirMarker).string(),
                        "galaxyvdb " + command + "\n"
                        "This folder was written by galaxyvdb. galaxyvdb replaces a folder, or writes into one, only when it holds this file.\n");
}

void checkReplaceableDir(const std::string& dir, const std::string& command, bool force)
{
    checkOutputDir(folderPath(dir), command, Use::Replace, force);
}

namespace {

// `p` absolute, its folders' symbolic links resolved but not its own name.
fs::path resolvedEntry(const fs::path& p)
{
    const fs::path a = fs::absolute(p).lexically_normal();
    std::error_code ec;
    const fs::path parent = fs::weakly_canonical(a.parent_path(), ec);
    return (ec ? a.parent_path() : parent) / a.filename();
}

// Whether `file` is below `dir` (both absolute and normal), by whole path components.
bool isBelow(const fs::path& file, const fs::path& dir)
{
    auto f = file.begin();
    for (auto d = dir.begin(); d != dir.end(); ++d, ++f) {
        if (d->empty()) continue; // a trailing separator
        if (f == file.end() || *f != *d) return false;
    }
    return f != file.end();
}

} // namespace

void checkInputsOutsideDir(const std::string& dir, const std::vector<std::string>& inputs)
{
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return;
    const fs::path d = fs::canonical(fs::absolute(dir), ec);
    if (ec) return;
    for (const std::string& in : inputs) {
        if (in.empty() || !isBelow(resolvedEntry(in), d)) continue;
        throw IoError(dir, "holds the input " + in + ", which replacing this folder would delete (with or without --force); "
                           "choose another output folder or move the input out of it");
    }
}

std::string hostName()
{
    char buf[256] = {};
    return ::gethostname(buf, sizeof buf - 1) == 0 ? std::string(buf) : std::string();
}

void markWriterFolder(const fs::path& dir) { std::ofstream(dir / kWriterHostFile) << hostName() << "\n"; }

void removeDeadWritersFolders(const fs::path& parent, const std::string& prefix)
{
    const std::string here = hostName();
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(parent, ec)) {
        const std::string n = e.path().filename().string();
        if (n.size() <= prefix.size() || n.compare(0, prefix.size(), prefix) != 0) continue;
        const std::string digits = n.substr(prefix.size());
        if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) continue;
        const long pid = std::stol(digits);
        if (pid == long(::getpid()) || pid <= 0 || !(::kill(pid_t(pid), 0) == -1 && errno == ESRCH)) continue;
        std::string host;
        std::ifstream(e.path() / kWriterHostFile) >> host;
        std::error_code e2;
        const auto age = fs::file_time_type::clock::now() - fs::last_write_time(e.path(), e2);
        if (host.empty() ? (e2 || age < std::chrono::hours(1)) : host != here) continue;
        fs::remove_all(e.path(), e2);
    }
}

AtomicDir::AtomicDir(std::string dir, std::string command, bool force)
    : mCommand(std::move(command)), mForce(force)
{
    const fs::path target = folderPath(dir);
    mPath = target.string();
    checkOutputDir(target, mCommand, Use::Replace, mForce);
    const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw IoError(parent.string(), "cannot create the output's parent folder: " + ec.message());
    std::string name = "."; // built by appending: GCC 12's -Wrestrict misfires on "." + std::string
    name += target.filename().string();
    name += ".tmp-" + std::to_string(::getpid());
    const fs::path tmp = parent / name;
    mTemp = tmp.string();
    std::string prefix = "."; // appended: GCC 12's -Wrestrict misfires on "." + std::string
    prefix += target.filename().string();
    prefix += ".tmp-";
    removeDeadWritersFolders(parent, prefix); // a SIGKILLed writer's
    fs::remove_all(tmp, ec);
    fs::create_directories(tmp, ec);
    if (ec) throw IoError(mTemp, "cannot create: " + ec.message());
    markWriterFolder(tmp);
}

AtomicDir::~AtomicDir()
{
    if (!mCommitted) {
        std::error_code ec;
        fs::remove_all(mTemp, ec);
    }
}

void AtomicDir::commit()
{
    std::error_code hc;
    fs::remove(fs::path(mTemp) / kWriterHostFile, hc); // the temporary's, not the output's
    markOutputDir(mTemp, mCommand);
    const fs::path target(mPath);
    checkOutputDir(target, mCommand, Use::Replace, mForce); // it may have changed while we worked
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(target, ec))) {
        fs::rename(mTemp, target, ec);
        if (ec) throw IoError(mPath, "cannot move the outputs in place: " + ec.message());
        mCommitted = true;
        return;
    }
    // One atomic exchange: `dir` is at every moment either the old folder or the new one.
    if (::renameat2(AT_FDCWD, mTemp.c_str(), AT_FDCWD, mPath.c_str(), RENAME_EXCHANGE) == 0) {
        mCommitted = true;
        fs::remove_all(mTemp, ec); // now the old folder; a failure leaves it hidden beside the output
        return;
    }
    const int err = errno;
    if (err != EINVAL && err != ENOSYS && err != ENOTSUP && err != EOPNOTSUPP)
        throw IoError(mPath, std::string("cannot replace: ") + std::strerror(err));
    // The file system cannot exchange: move the old folder aside, the new one in, then delete the old.
    const fs::path old = target.parent_path() / ("." + target.filename().string() + ".old-" + std::to_string(::getpid()));
    fs::rename(target, old, ec);
    if (ec) throw IoError(mPath, "cannot replace: " + ec.message());
    fs::rename(mTemp, target, ec);
    if (ec) {
        std::error_code e2;
        fs::rename(old, target, e2);
        throw IoError(mPath, "cannot move the outputs in place: " + ec.message());
    }
    mCommitted = true;
    fs::remove_all(old, ec);
}

OutputDir::OutputDir(std::string dir, std::string command, bool force) : mCommand(std::move(command))
{
    const fs::path p = folderPath(dir);
    mPath = p.string();
    mMark = !checkOutputDir(p, mCommand, Use::InPlace, force);
}

void OutputDir::create()
{
    std::error_code ec;
    fs::create_directories(mPath, ec);
    if (!fs::is_directory(mPath)) throw IoError(mPath, "cannot create the output folder: " + ec.message());
    if (!mMark || fs::exists(fs::path(mPath) / kOutputDirMarker, ec)) return;
    // A folder from before the marker keeps its recognised owner (a recon folder stays recon's).
    const std::string owner = outputDirCommand(mPath);
    markOutputDir(mPath, owner.empty() ? mCommand : owner);
}

namespace {

// "blender render (pid 1234)" from a held lock file; its holder writes it just after locking, so wait a moment for it.
std::string lockHolder(const std::string& file)
{
    std::string who;
    for (int i = 0; i < 40 && who.empty(); ++i) {
        if (i) std::this_thread::sleep_for(std::chrono::milliseconds(25));
        std::ifstream in(file);
        std::getline(in, who);
    }
    return who.empty() ? "run (pid unknown)" : who;
}

bool sameFile(int fd, const std::string& path)
{
    struct stat a {}, b {};
    return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

} // namespace

DirLock::DirLock(const std::string& dir, const std::string& command, bool shared) : mShared(shared)
{
    const fs::path p = folderPath(dir);
    mPath = p.string();
    std::error_code ec;
    if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
    const std::string file = (p / kOutputDirLock).string();
    // A holder ending removes the file (and perhaps the folder) as we open it: the lock counts only on the file
    // the name still names, else try again.
    for (int attempt = 0; mFd < 0; ++attempt) {
        if (attempt == 20) throw IoError(mPath, "cannot lock this folder: its lock file keeps changing");
        mCreated = ::mkdir(mPath.c_str(), 0777) == 0; // only the run whose mkdir made the folder may remove it
        if (!mCreated && errno != EEXIST) throw IoError(mPath, std::string("cannot create the output folder: ") + std::strerror(errno));
        if (!fs::is_directory(p, ec)) throw IoError(mPath, "exists and is not a folder; choose another output folder");
        const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (fd < 0 && errno == ENOENT) continue;
        if (fd < 0) throw IoError(file, std::string("cannot create the folder's lock: ") + std::strerror(errno));
        // A shared holder that ends takes the lock exclusively for a moment (to remove the file when it is the
        // last): a shared request waits that moment out.
        int got = ::flock(fd, (shared ? LOCK_SH : LOCK_EX) | LOCK_NB);
        for (int wait = 0; got != 0 && errno == EWOULDBLOCK && shared && wait < 20; ++wait) {
            std::this_thread::sleep_for(std::chrono::milliseconds(25));
            got = ::flock(fd, LOCK_SH | LOCK_NB);
        }
        if (got != 0) {
            const int err = errno;
            ::close(fd);
            if (err != EWOULDBLOCK) throw IoError(file, std::string("cannot lock: ") + std::strerror(err));
            throw IoError(mPath, "another galaxyvdb " + lockHolder(file) +
                                     " is writing into this folder; wait for it to end, or choose another output folder");
        }
        if (sameFile(fd, file)) mFd = fd;
        else ::close(fd);
    }
    if (shared) { // several hold it, each writing the same line
        const std::string who = command + " (parts of one sequence)\n";
        if (::pwrite(mFd, who.data(), who.size(), 0) != ssize_t(who.size())) {} // the message only
        return;
    }
    const std::string who = command + " (pid " + std::to_string(::getpid()) + ")\n";
    if (::ftruncate(mFd, 0) != 0 || ::write(mFd, who.data(), who.size()) != ssize_t(who.size())) {} // the message only
}

DirLock::~DirLock()
{
    const fs::path p(mPath);
    if (mRemove) ::unlink((p / kOutputDirMarker).c_str());
    // Still held: a writer that opened it meanwhile finds the name gone. A shared holder removes it only when it
    // can take it exclusively, i.e. it is the last.
    if (!mShared || ::flock(mFd, LOCK_EX | LOCK_NB) == 0) ::unlink((p / kOutputDirLock).c_str());
    if (mRemove) ::rmdir(mPath.c_str());    // only when empty: nothing another run wrote is deleted
    ::close(mFd);
}

} // namespace galaxy
