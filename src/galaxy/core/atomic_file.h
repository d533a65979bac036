#pragma once
// Write-to-temporary-then-rename, so that a failed or interrupted write never leaves partial output.
//
//   AtomicFile out(path);           // out.tempPath() is beside path, same file system
//   writeSomething(out.tempPath());
//   out.commit();                   // rename over path; the destructor removes an uncommitted temp
#include <string>

namespace galaxy {

class AtomicFile {
public:
    explicit AtomicFile(std::string path);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::string& tempPath() const { return mTemp; }
    const std::string& path() const { return mPath; }
    /// Renames the temporary file over the target. Throws IoError on failure.
    void commit();

private:
    std::string mPath, mTemp;
    bool mCommitted = false;
};

} // namespace galaxy
