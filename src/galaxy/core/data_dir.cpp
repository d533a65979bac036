#include "galaxy/core/data_dir.h"

#include "galaxy/core/error.h"

#include <filesystem>
#include <system_error>

namespace galaxy {

std::string executableDir()
{
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::string() : exe.parent_path().string();
}

std::string dataDir()
{
    const std::string bin = executableDir();
    if (bin.empty()) return {};
    return (std::filesystem::path(bin) / ".." / "share" / "galaxyvdb").lexically_normal().string();
}

std::string dataPath(const std::string& relative)
{
    const std::string dir = dataDir();
    if (dir.empty()) throw IoError(relative, "cannot tell where the galaxyvdb executable is (no /proc/self/exe)");
    const std::filesystem::path p = std::filesystem::path(dir) / relative;
    std::error_code ec;
    if (!std::filesystem::exists(p, ec))
        throw IoError(p.string(), "not found: galaxyvdb looks for its data in <bin>/../share/galaxyvdb (install with "
                                  "cmake --install, or run the binary from its build tree)");
    return p.string();
}

} // namespace galaxy
