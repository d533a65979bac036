#pragma once
// Write-to-temporary-then-rename, so that a failed or interrupted write never leaves partial output.
//
//   AtomicFile out(path);           // out.tempPath() is beside path, same file system
//   writeSomething(out.tempPath());
//   out.commit();                   // rename over path; the destructor removes an uncommitted temp
//
// Small files (JSON state, text, scripts) go through writeFileAtomically, which checks every step.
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

/// Writes `text` to `path` whole or not at all: a temporary beside it is written, fsynced, closed and renamed over
/// `path` (then its folder is fsynced), every step checked. Throws IoError naming `path` with the system's reason
/// (e.g. "No space left on device"); the temporary is removed then and `path` keeps what it held before.
/// `executable`: the file gets execute permission (as the umask allows), for scripts.
void writeFileAtomically(const std::string& path, const std::string& text, bool executable = false);

} // namespace galaxy
