#pragma once
// Linear RGB images and their files: scene-linear EXR through OpenImageIO, display-referred PNG
// through OpenColorIO (the project's config in pipeline/ocio/, or $OCIO). No hard-coded gamma.
#include <map>
#include <string>
#include <vector>

namespace galaxy {

/// Linear RGB, row-major, row 0 at the top.
struct ImageRGB {
    int width = 0, height = 0;
    std::vector<float> rgb; ///< 3 * width * height

    ImageRGB() = default;
    ImageRGB(int w, int h) : width(w), height(h), rgb(size_t(3) * w * h, 0.0f) {}
    float* at(int x, int y) { return &rgb[(size_t(y) * width + x) * 3]; }
    const float* at(int x, int y) const { return &rgb[(size_t(y) * width + x) * 3]; }
};

/// Header attributes written as strings, prefixed "galaxyvdb:".
using ImageAttributes = std::map<std::string, std::string>;

/// Writes a linear EXR (half or float, zip). Half clamps to +-65504 first. Atomic (temp + rename).
void writeExr(const std::string& path, const ImageRGB& img, bool half, const ImageAttributes& attrs = {});

/// Reads an EXR's first three channels (tests, grading). Throws IoError.
ImageRGB readExr(const std::string& path, ImageAttributes* attrs = nullptr);

struct DisplayOptions {
    std::string config;              ///< OCIO config file; empty: $OCIO, else the project's config
    std::string display = "sRGB";
    std::string view = "Standard";
    double exposure_stops = 0.0;     ///< applied in scene-linear before the display transform
};

/// The OCIO config that DisplayOptions{} resolves to.
std::string defaultOcioConfigPath();

/// Scene-linear scale that maps the 99.5th percentile of max(R,G,B) over non-black pixels to 0.8,
/// as exposure in stops (0 for an all-black image).
double autoExposureStops(const ImageRGB& img);

/// Applies exposure and the display/view transform in place (OCIO CPU processor).
void applyDisplayTransform(ImageRGB& img, const DisplayOptions& opt);

/// Display-referred 8-bit PNG: exposure, OCIO display/view, quantise. Atomic.
void writeDisplayPng(const std::string& path, const ImageRGB& img, const DisplayOptions& opt);

} // namespace galaxy
