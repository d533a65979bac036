#include "galaxy/image/movie.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/error.h"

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

std::string shellQuote(const std::string& s)
{
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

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
    // ffmpeg reads numbered sequences: link the frames, in order, into a private folder.
    TempDir links{fs::path(movie.tempPath()).parent_path() / ("." + fs::path(out).stem().string() + ".frames" +
                                                              std::to_string(::getpid()))};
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
    std::ostringstream cmd;
    cmd << shellQuote(ffmpeg) << " -nostdin -hide_banner -loglevel error -y -framerate " << fps << " -i "
        << shellQuote((links.path / ("%06d" + ext)).string())
        << " -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v libx264 -pix_fmt yuv420p -crf 18"
        << " -color_primaries bt709 -color_trc bt709 -colorspace bt709 -movflags +faststart "
        << shellQuote(movie.tempPath()) << " 2>" << shellQuote((links.path / "ffmpeg.log").string());
    const int rc = std::system(cmd.str().c_str());
    if (rc != 0) {
        std::string log;
        if (FILE* f = std::fopen((links.path / "ffmpeg.log").c_str(), "r")) {
            char buf[512];
            size_t n = std::fread(buf, 1, sizeof buf - 1, f);
            buf[n] = 0;
            log = buf;
            std::fclose(f);
        }
        throw IoError(out, "ffmpeg failed (exit status " + std::to_string(rc) + ")" + (log.empty() ? "" : ": " + log));
    }
    movie.commit();
}

} // namespace galaxy
