// Checks shared by the subcommands that write images, made before any work or output starts.
#include "commands.h"

#include "galaxy/core/error.h"
#include "galaxy/core/memory.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

namespace galaxyvdb {

void requireImageMemory(const std::string& what, int width, int height, double bytesPerPixel)
{
    if (width < 1 || height < 1) return; // the camera's own check names a bad size
    const double bytes = std::ceil(double(width) * double(height) * bytesPerPixel);
    galaxy::requireMemory(std::uint64_t(bytes),
                          what + " of " + std::to_string(width) + "x" + std::to_string(height) + " (image buffers)",
                          "choose a smaller --width/--height");
}

void requireFrameRoom(const std::string& dir, std::uint64_t frames, int width, int height, double rawBytesPerPixel)
{
    if (frames == 0 || width < 1 || height < 1) return;
    const double raw = double(frames) * double(width) * double(height) * rawBytesPerPixel;
    galaxy::requireDiskRoom(dir, std::uint64_t(std::ceil(raw / 4.0)),
                            std::to_string(frames) + " frame(s) of " + std::to_string(width) + "x" + std::to_string(height),
                            "free some space, render fewer or smaller frames, or choose another output folder");
}

namespace {

// The extension of `path`, lower case (".exr", "" for none).
std::string lowerExtension(const std::string& path)
{
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

} // namespace

void checkExrOutput(const std::string& path)
{
    if (lowerExtension(path) == ".exr") return;
    throw galaxy::InputError(path + ": -o writes a scene-linear EXR and needs the extension .exr; for a display-referred "
                                    "picture add --png " + std::filesystem::path(path).replace_extension(".png").string() +
                                    " (with -o " + std::filesystem::path(path).replace_extension(".exr").string() + ")");
}

void checkCsvOutput(const std::string& path)
{
    if (lowerExtension(path) == ".csv") return;
    // `table -o g.vdb` wrote CSV over a volume.
    throw galaxy::InputError(path + ": -o writes a CSV table (tau,P) and needs the extension .csv, e.g. -o " +
                             std::filesystem::path(path).replace_extension(".csv").string());
}

void checkMovieOutput(const std::string& path)
{
    // H.264 goes into MP4 or QuickTime (or Matroska); ffmpeg picks the container from the extension, so another one
    // (.gif, .avi, none) failed only after every frame was graded, or made an odd file.
    const std::string ext = lowerExtension(path);
    if (ext == ".mp4" || ext == ".mov" || ext == ".m4v" || ext == ".mkv") return;
    throw galaxy::InputError(path + ": --movie writes H.264 and needs the extension .mp4, .mov, .m4v or .mkv (the container "
                                    "follows it); nothing was written");
}

} // namespace galaxyvdb
