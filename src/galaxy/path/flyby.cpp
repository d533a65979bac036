#include "galaxy/path/flyby.h"

#include "galaxy/core/error.h"
#include "galaxy/image/image_io.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <system_error>

namespace galaxy {

namespace fs = std::filesystem;

double defaultSubjectElevation(bool preset, bool domemaster)
{
    return preset && domemaster ? kDomeSubjectElevationDeg : 0.0;
}

double flybyFrameTime(const CameraPath& path, int k, int frames, double fps)
{
    if (frames < 1) throw InputError("a fly-by needs at least 1 frame");
    if (k < 1 || k > frames) throw InputError("frame " + std::to_string(k) + " is outside 1.." + std::to_string(frames));
    if (fps > 0.0) return path.startTime() + (k - 1) / fps;
    if (frames == 1) return path.startTime();
    const double steps = path.loop ? frames : frames - 1;
    return path.startTime() + path.duration() * (k - 1) / steps;
}

int flybyFrameCount(const CameraPath& path, double fps)
{
    if (!(fps > 0.0) || !std::isfinite(fps)) throw InputError("fps must be positive");
    const double n = std::floor(path.duration() * fps + 1e-9);
    if (n > 1e7) throw InputError("too many frames (duration x fps above 1e7)");
    return int(n) + (path.loop ? 0 : 1);
}

std::string flybyFrameName(int k)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "frame_%05d.exr", k);
    return buf;
}

std::string flybySourceName(const std::string& volumeFile)
{
    namespace fs = std::filesystem;
    return fs::path(volumeFile).filename().string() + " (" + std::to_string(fs::file_size(volumeFile)) + " bytes)";
}

namespace {

// The frame in `file` read whole (every pixel: a damaged file fails), if it is width x height; its attributes in
// `attrs` when given.
bool frameOfSize(const std::string& file, int width, int height, ImageAttributes* attrs)
{
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) return false;
    try {
        const ImageRGB img = readExr(file, attrs);
        return img.width == width && img.height == height;
    } catch (const Error&) {
        return false;
    }
}

} // namespace

bool flybyFrameComplete(const std::string& file, int width, int height, const std::string& signature)
{
    ImageAttributes attrs;
    if (!frameOfSize(file, width, height, &attrs)) return false;
    const auto it = attrs.find("flyby");
    return it != attrs.end() && it->second == signature;
}

bool flybyFrameReadable(const std::string& file, int width, int height) { return frameOfSize(file, width, height, nullptr); }

int removeStaleFrameTemps(const std::string& dir, int first, int last)
{
    int removed = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string n = e.path().filename().string();
        // AtomicFile's temporary of frame_KKKKK.exr: ".frame_KKKKK.tmp<pid>.exr"
        int k = 0;
        char tail[8] = {0};
        if (n.size() < 20 || n.rfind(".frame_", 0) != 0 || n.substr(n.size() - 4) != ".exr") continue;
        if (std::sscanf(n.c_str(), ".frame_%5d.tm%1[p]", &k, tail) != 2) continue;
        if (k < first || k > last) continue;
        std::error_code rc;
        if (fs::remove(e.path(), rc)) ++removed;
    }
    return removed;
}

std::string flybySignature(const FrameSignature& s)
{
    std::ostringstream sig;
    sig << "frame " << s.frame << "/" << s.frames << " t " << s.time_s << "; " << s.camera << "; step " << s.march.step
        << " t_min " << s.march.t_min << " skip " << s.march.skip_empty << " half " << s.half << "; " << s.source
        << "; renderer " << s.renderer;
    return sig.str();
}

} // namespace galaxy
