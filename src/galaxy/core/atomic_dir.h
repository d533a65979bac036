#pragma once
// Folder outputs that never destroy what galaxyvdb did not write.
//
// Every folder galaxyvdb writes holds a marker file, DIR/.galaxyvdb, whose first line is
// "galaxyvdb <command>". A folder may then be written over only when it is missing, empty, or was
// written by galaxyvdb; any other non-empty folder is refused (IoError naming it) unless `force`.
//
//   AtomicDir out("out/m81", "recon", force);   // refuses a foreign folder here, before any work
//   writeFiles(out.tempPath());                 // a sibling folder on the same file system
//   out.commit();                               // marks it and swaps it in; the old folder goes only now
//
//   OutputDir frames("fly", "flyby", force);    // a folder written in place, file by file (resumable)
//   frames.create();                            // creates and marks it, after every other check
#include <filesystem>
#include <string>
#include <vector>

namespace galaxy {

/// The marker file's name inside every folder galaxyvdb writes.
inline constexpr const char* kOutputDirMarker = ".galaxyvdb";
/// The lock file's name inside a folder a DirLock holds (a folder holding only it counts as empty).
inline constexpr const char* kOutputDirLock = ".galaxyvdb.lock";

/// The command named by DIR's marker ("recon", "flyby", ...), or, for folders written before the
/// marker existed, the command recognised from its files (recon: fit.json with "galaxyvdb": "recon";
/// flyby: only path.json, overlay.png and frame_NNNNN.exr files). Empty when not galaxyvdb's.
std::string outputDirCommand(const std::string& dir);

/// Writes the marker naming `command` into `dir` (an existing folder). Throws IoError.
void markOutputDir(const std::string& dir, const std::string& command);

/// The check AtomicDir's constructor makes, alone, creating nothing: to refuse before long work.
void checkReplaceableDir(const std::string& dir, const std::string& command, bool force = false);

/// Refuses (IoError naming `dir` and the input) when one of `inputs` lies inside `dir`, which replacing `dir` would
/// delete, with --force or without (`recon --visible photos/m.png -o photos --force`, or a recon folder's own
/// render.png as the next recon's input). Symbolic links to folders are followed, an input's own name is not (a
/// link inside `dir` is itself deleted). Empty entries are ignored; a missing `dir` holds nothing.
void checkInputsOutsideDir(const std::string& dir, const std::vector<std::string>& inputs);

/// This machine's host name (gethostname; "" when it cannot say).
std::string hostName();

/// Writers' temporary folders named PREFIX + PID (AtomicDir's ".NAME.tmp-PID", blender render's
/// ".blender_staging-PID"): markWriterFolder records in one whose it is (a ".host" file); removeDeadWritersFolders
/// removes those in `parent` whose pid is gone on this host, as a SIGKILLed writer leaves them. One of a live
/// process, or of another host (a cluster node sharing the folder), stays; one without a host file only after an
/// hour untouched.
inline constexpr const char* kWriterHostFile = ".host";
void markWriterFolder(const std::filesystem::path& dir);
void removeDeadWritersFolders(const std::filesystem::path& parent, const std::string& prefix);

/// A folder output built aside and swapped in whole: on failure or cancellation `dir` is as it was.
/// Replaces only a folder that `command` itself wrote (replacing deletes everything in it), or any
/// folder with `force`. Throws IoError naming `dir` when it may not be replaced.
class AtomicDir {
public:
    AtomicDir(std::string dir, std::string command, bool force = false);
    ~AtomicDir(); ///< removes an uncommitted temporary folder
    AtomicDir(const AtomicDir&) = delete;
    AtomicDir& operator=(const AtomicDir&) = delete;

    const std::string& tempPath() const { return mTemp; }
    const std::string& path() const { return mPath; }
    /// Marks the temporary folder, checks `dir` again (it may have changed meanwhile) and swaps the
    /// two atomically (renameat2 RENAME_EXCHANGE; two renames where the file system lacks it), then
    /// removes the old contents. Throws IoError; `dir` is then left as it was.
    void commit();

private:
    std::string mPath, mTemp, mCommand;
    bool mForce, mCommitted = false;
};

/// A folder written in place, file by file, that a later run resumes or adds to (flyby frames, grade
/// images): nothing is deleted, files of the same name are overwritten. Accepts a missing or empty
/// folder or any folder galaxyvdb wrote; another non-empty folder is refused unless `force`.
class OutputDir {
public:
    /// Checks only (throws IoError naming `dir`); nothing is created yet.
    OutputDir(std::string dir, std::string command, bool force = false);
    /// Creates the folder if missing and marks it (a foreign folder taken with force stays unmarked).
    void create();
    const std::string& path() const { return mPath; }

private:
    std::string mPath, mCommand;
    bool mMark = true;
};

/// One writer at a time for a folder written in place: an flock on DIR/.galaxyvdb.lock, taken without waiting and
/// held for the lock's life. Two runs into one folder would replace each other's files (and a failing one would
/// delete the folder the other is writing), so the second is refused at once, with the holder's pid and command
/// (the lock file holds them). Creates `dir` (and its parents) when missing; created() says whether this lock's
/// own mkdir made it, so that only that run may remove it again. Throws IoError naming `dir`.
///
///   DirLock lock(out, "blender render");   // after OutputDir's check
///   lock.removeOnRelease(true);            // a failure before the first output leaves no folder
///   ...; lock.removeOnRelease(false);      // an output is written: the folder stays
class DirLock {
public:
    /// `shared`: a writer of one part of the folder (a fly-by's --start/--end range, as batch's Slurm tasks split
    /// one sequence): shared locks coexist, an exclusive one excludes them and they it. A shared lock leaves the
    /// lock file in place on release (another part may still hold it) and records no pid.
    DirLock(const std::string& dir, const std::string& command, bool shared = false);
    /// Removes the lock file (while still holding it), and with removeOnRelease the marker and the folder, only
    /// when nothing else is in it.
    ~DirLock();
    DirLock(const DirLock&) = delete;
    DirLock& operator=(const DirLock&) = delete;

    bool created() const { return mCreated; }
    /// Whether releasing removes the folder again: only ever one this lock created.
    void removeOnRelease(bool yes) { mRemove = yes && mCreated; }

private:
    std::string mPath;
    int mFd = -1;
    bool mCreated = false, mRemove = false, mShared = false;
};

} // namespace galaxy
