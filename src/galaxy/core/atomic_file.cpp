#include "galaxy/core/atomic_file.h"

#include "galaxy/core/error.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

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

namespace {

// The step that failed and the system's reason, for the message; errno is read at once.
std::string failure(const char* step)
{
    return std::string(step) + ": " + std::strerror(errno);
}

// All of `text` into the open file `fd`; "" or what failed. A full disk shows at write (ENOSPC) or, on file systems
// that delay allocation or write back later (NFS, some FUSE), only at fsync or close: each is checked.
std::string writeAll(int fd, const std::string& text)
{
    size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return failure("cannot write");
        if (n == 0) return "cannot write: the file system accepted nothing";
        done += size_t(n);
    }
    if (::fsync(fd) != 0) return failure("cannot write (fsync)");
    return "";
}

} // namespace

void writeFileAtomically(const std::string& path, const std::string& text, bool executable)
{
    AtomicFile f(path); // its destructor removes the temporary on every failure below
    const int fd = ::open(f.tempPath().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, executable ? 0777 : 0666);
    if (fd < 0) throw IoError(path, failure("cannot create its temporary file"));
    std::string err = writeAll(fd, text);
    if (::close(fd) != 0 && err.empty()) err = failure("cannot write (close)");
    if (!err.empty()) throw IoError(path, err);
    f.commit();
    // The rename is durable only once the folder is on disk; file systems that cannot sync a folder say EINVAL.
    const fs::path parent = fs::path(path).parent_path();
    const int dfd = ::open(parent.empty() ? "." : parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        if (::fsync(dfd) != 0 && errno != EINVAL && errno != EROFS) {
            const std::string e = failure("cannot sync its folder");
            ::close(dfd);
            throw IoError(path, e);
        }
        ::close(dfd);
    }
}

} // namespace galaxy
