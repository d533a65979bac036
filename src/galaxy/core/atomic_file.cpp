#include "galaxy/core/atomic_file.h"

#include "galaxy/core/error.h"

#include <filesystem>
#include <system_error>
#include <unistd.h>

namespace galaxy {

namespace fs = std::filesystem;

AtomicFile::AtomicFile(std::string path) : mPath(std::move(path))
{
    const fs::path p(mPath);
    // Keep the extension last: writers (OpenImageIO) pick the format from it.
    mTemp = (p.parent_path() / ("." + p.stem().string() + ".tmp" + std::to_string(::getpid()) +
                                p.extension().string())).string();
    const fs::path parent = p.parent_path();
    if (!parent.empty() && !fs::is_directory(parent)) {
        throw IoError(mPath, "output folder '" + parent.string() + "' does not exist");
    }
}

AtomicFile::~AtomicFile()
{
    if (!mCommitted) {
        std::error_code ec;
        fs::remove(mTemp, ec);
    }
}

void AtomicFile::commit()
{
    std::error_code ec;
    fs::rename(mTemp, mPath, ec);
    if (ec) throw IoError(mPath, "cannot move the finished file into place: " + ec.message());
    mCommitted = true;
}

} // namespace galaxy
