#include "galaxy/core/memory.h"

#include "galaxy/core/error.h"

#include <sys/resource.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace galaxy {

namespace {

// A "Key:   123 kB" line of a /proc file, in bytes; 0 when missing.
std::uint64_t procKiB(const char* file, const std::string& key)
{
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind(key + ":", 0) != 0) continue;
        std::istringstream s(line.substr(key.size() + 1));
        std::uint64_t kib = 0;
        s >> kib;
        return kib * 1024;
    }
    return 0;
}

} // namespace

AvailableMemory availableMemory()
{
    AvailableMemory a;
    const std::uint64_t memAvailable = procKiB("/proc/meminfo", "MemAvailable");
    if (memAvailable > 0) {
        a.bytes = memAvailable;
        a.source = "MemAvailable in /proc/meminfo";
    }
    rlimit lim{};
    if (::getrlimit(RLIMIT_AS, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY) {
        const std::uint64_t mapped = procKiB("/proc/self/status", "VmSize");
        const std::uint64_t left = lim.rlim_cur > mapped ? std::uint64_t(lim.rlim_cur) - mapped : 0;
        if (memAvailable == 0 || left < memAvailable) {
            a.bytes = left;
            a.source = "address space left under ulimit -v" +
                       (memAvailable > 0 ? "; MemAvailable in /proc/meminfo is " + formatBytes(memAvailable) : std::string());
        }
    }
    return a;
}

std::string formatBytes(std::uint64_t bytes)
{
    const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB"};
    double v = double(bytes);
    int u = 0;
    while (v >= 1024.0 && u < 4) {
        v /= 1024.0;
        ++u;
    }
    char buf[32];
    if (u == 0) std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(bytes));
    else std::snprintf(buf, sizeof buf, v < 10.0 ? "%.1f %s" : "%.0f %s", v, units[u]);
    return buf;
}

void requireMemory(std::uint64_t bytes, const std::string& what, const std::string& hint)
{
    const AvailableMemory a = availableMemory();
    if (a.source.empty() || bytes <= a.bytes) return;
    throw InputError(what + " needs about " + formatBytes(bytes) + " of memory, but only " + formatBytes(a.bytes) +
                     " is available (" + a.source + ")" + (hint.empty() ? "" : "; " + hint));
}

std::vector<size_t> pairedRuns(const std::vector<std::uint64_t>& peaks, std::uint64_t available)
{
    std::vector<size_t> starts;
    for (size_t i = 0; i < peaks.size(); ++i)
        if (i == 0 || (available > 0 && peaks[i - 1] > available - std::min(available, peaks[i]))) starts.push_back(i);
    return starts;
}

void requireDiskRoom(const std::string& dir, std::uint64_t bytes, const std::string& what, const std::string& hint)
{
    namespace fs = std::filesystem;
    fs::path p = fs::absolute(fs::path(dir.empty() ? "." : dir)).lexically_normal();
    std::error_code ec;
    while (!fs::exists(p, ec) && p.has_parent_path() && p != p.parent_path()) p = p.parent_path();
    if (::access(p.c_str(), W_OK) != 0)
        throw IoError(dir, "cannot write here (" + p.string() + ": " + std::strerror(errno) + "); choose another output folder");
    struct statvfs st{};
    if (::statvfs(p.c_str(), &st) != 0) return;
    const std::uint64_t free = std::uint64_t(st.f_bavail) * std::uint64_t(st.f_frsize);
    if (bytes <= free) return;
    throw IoError(dir, what + " need at least about " + formatBytes(bytes) + " of disk, but only " + formatBytes(free) +
                           " is free there" + (hint.empty() ? "" : "; " + hint));
}

} // namespace galaxy
