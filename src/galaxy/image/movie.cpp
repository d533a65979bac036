#include "galaxy/image/movie.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"
#include "galaxy/core/process.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <system_error>

namespace galaxy {

namespace fs = std::filesystem;

namespace {

// Removes a folder when it goes out of scope.
struct TempDir {
    fs::path path;
    ~TempDir()
    {
        std::error_code ec;
        if (!path.empty()) fs::remove_all(path, ec);
    }
};

} // namespace

std::string ffmpegPath()
{
    if (const char* env = std::getenv("GALAXYVDB_FFMPEG"); env && *env)
        return ::access(env, X_OK) == 0 ? std::string(env) : std::string();
    const char* pathEnv = std::getenv("PATH");
    std::stringstream ss(pathEnv ? pathEnv : "");
    std::string dir;
    while (std::getline(ss, dir, ':')) {
        if (dir.empty()) continue;
        const fs::path p = fs::path(dir) / "ffmpeg";
        if (::access(p.c_str(), X_OK) == 0) return p.string();
    }
    return {};
}

void encodeMovie(const std::vector<std::string>& frames, double fps, const std::string& out)
{
    const std::string ffmpeg = ffmpegPath();
    if (ffmpeg.empty())
        throw InputError(out + ": making a movie needs ffmpeg, which is not on PATH (install the Debian package ffmpeg)");
    if (frames.empty()) throw InputError(out + ": no frames to encode");
    if (!(fps > 0.0) || !std::isfinite(fps)) throw InputError(out + ": fps must be positive");
    std::string ext = fs::path(frames.front()).extension().string();
    AtomicFile movie(out);
    // ffmpeg reads numbered sequences: link the frames, in order, into a private folder (named without the movie's
    // name, whose '%' would be read as part of the pattern).
    std::string scratch = ".galaxyvdb-frames";
    scratch += std::to_string(::getpid());
    TempDir links{fs::path(movie.tempPath()).parent_path() / scratch};
    std::error_code ec;
    fs::remove_all(links.path, ec);
    if (!fs::create_directory(links.path, ec)) throw IoError(out, "cannot create a scratch folder: " + ec.message());
    for (size_t i = 0; i < frames.size(); ++i) {
        if (fs::path(frames[i]).extension().string() != ext) throw InputError(out + ": frames must share one format");
        char name[32];
        std::snprintf(name, sizeof name, "%06zu", i + 1);
        fs::create_symlink(fs::absolute(frames[i]), links.path / (name + ext), ec);
        if (ec) throw IoError(out, "cannot link frame " + frames[i] + ": " + ec.message());
    }
    ProcessOptions po;
    po.log = (links.path / "ffmpeg.log").string();
    po.append = false;
    // The folder is the user's ("renders/100%/"; "a:b/"): in the pattern its '%' is written "%%", the pattern is a
    // plain sequence (no glob), and both paths are "file:" URLs, so that no ':' before them reads as a protocol.
    std::string pattern = "file:";
    for (const char c : fs::absolute(links.path).string()) pattern += c == '%' ? std::string("%%") : std::string(1, c);
    pattern += "/%06d" + ext;
    char rate[32];
    std::snprintf(rate, sizeof rate, "%.10g", fps);
    std::vector<std::string> argv{ffmpeg, "-nostdin", "-hide_banner", "-loglevel", "error", "-y", "-framerate", rate,
                                  "-f", "image2", "-pattern_type", "sequence", "-i", pattern};
    for (const char* a : {"-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "18",
                          "-color_primaries", "bt709", "-color_trc", "bt709", "-colorspace", "bt709", "-movflags", "+faststart"})
        argv.emplace_back(a);
    argv.push_back("file:" + fs::absolute(movie.tempPath()).string());
    const ProcessResult r = runProcess(argv, po);
    if (!r.ok()) {
        std::string why = "ffmpeg failed (";
        why += r.describe();
        why += ")";
        why += logTail(po.log, 6);
        throw IoError(out, why);
    }
    movie.commit();
}

} // namespace galaxy
