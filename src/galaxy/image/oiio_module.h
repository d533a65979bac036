#pragma once
// OpenImageIO, loaded only when a command needs it. Debian's OpenImageIO 2.4 pulls in about 260 shared libraries
// (OpenCV with GStreamer and GDAL, DCMTK, FFmpeg, libheif, ...); loading them took 0.4-0.5 s of every process,
// half of a whole `galaxyvdb render` (README, Benchmarks). So the few calls that need it (reading input pictures,
// writing display-referred PNG/TIFF, resizing thumbnails) live in a module, src/plugins/oiio, that the first such
// call opens with dlopen; scene-linear EXR goes through OpenEXR directly (image_io.cpp), which loads in a few ms.
//
// The module is found at $GALAXYVDB_OIIO_MODULE, else at <bin>/../lib/galaxyvdb/ (installed, and build/src/galaxyvdb
// in the build tree), else at <bin>/../../lib/galaxyvdb/ (the build tree's tests and benchmarks); no path is compiled in. Nothing crosses the boundary but plain values and std types of the one
// compiler and standard library both sides are built with; errors come back as messages, not exceptions.
#include <string>
#include <vector>

namespace galaxy::oiio {

struct Picture {
    int width = 0, height = 0, depth = 1, channels = 0;
    bool integer = false;     ///< stored as integer codes (normalised to [0, 1] in `pixels`)
    std::string format;       ///< OpenImageIO's format name (png, jpeg, openexr, ...)
    std::vector<float> pixels; ///< channels interleaved, row 0 first
};

/// The table the module exports (galaxyvdb_oiio_api). Every function returns "" on success, else the message.
struct Api {
    int abi; ///< kAbi
    /// Opens `path`, fills `out` (header only when `pixels` is false). A reader that reports an error after giving
    /// its pixels (libjpeg's grey fill of a truncated JPEG) is an error: "damaged or truncated image: ...".
    std::string (*read)(const std::string& path, bool pixels, Picture& out);
    /// Writes 8- or 16-bit integer pixels (channels interleaved) to `path`, format from its extension; `alpha`:
    /// channel 3 is alpha; `zip`: zip compression where the format has it.
    std::string (*write)(const std::string& path, int width, int height, int channels, int bits, const void* data,
                         const std::string& colorspace, bool alpha, bool zip);
    /// Resizes a 3-channel float image (OpenImageIO's default filter).
    std::string (*resize)(int width, int height, const float* src, int toWidth, int toHeight, float* dst);
};
inline constexpr int kAbi = 1;

/// The module's table, opened on first use. Throws galaxy::Error (naming the paths tried) when it cannot be loaded.
const Api& api();

} // namespace galaxy::oiio
