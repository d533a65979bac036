#pragma once
// Linear RGB images and their files: scene-linear EXR through OpenImageIO, display-referred PNG/TIFF
// through OpenColorIO (the project's config, pipeline/ocio/ installed beside the binary as
// <bin>/../share/galaxyvdb/ocio/, or $OCIO). No hard-coded gamma.
//
//   galaxy::DisplayOptions d;  d.display = "Display P3"; d.view = "Filmic"; d.look = "High Contrast";
//   galaxy::writeDisplayImage("out/frame_00001.png", galaxy::readExr("frame_00001.exr"), d, 16);
#include "galaxy/image/image.h"

#include <map>
#include <string>
#include <vector>

namespace galaxy {

/// Linear RGB (image.h's layout, three channels): what the renderers make and the files they write.
struct ImageRGB : Image<float> {
    ImageRGB() : Image(0, 0, 3) {}
    ImageRGB(int w, int h) : Image(w, h, 3) {}
};

/// `img` with its non-finite values (NaN where an image has no data) set to 0, for the files and figures that need
/// numbers everywhere.
ImageRGB finiteOrZero(ImageRGB img);

/// Header attributes written as strings, prefixed "galaxyvdb:".
using ImageAttributes = std::map<std::string, std::string>;

/// The scene-linear space of the project's OCIO config (lin_rec709) as OpenEXR's standard
/// `chromaticities` attribute: red, green, blue and white x, y (Rec.709 primaries, D65 white).
inline constexpr float kSceneLinearChromaticities[8] = {0.64f, 0.33f, 0.30f, 0.60f, 0.15f, 0.06f, 0.3127f, 0.3290f};

/// Writes a linear EXR (half or float, zip) with `chromaticities` (kSceneLinearChromaticities). Half
/// clamps to +-65504 first. Atomic (temp + rename). `dateTime` adds OpenEXR's standard `capDate` (the
/// DateTime OpenImageIO shows); false leaves it out, so that writing the same image again gives the same bytes
/// (resumable sequences).
/// `framesPerSecond` > 0 (a frame of a sequence) adds OpenEXR's standard `framesPerSecond` rational
/// and `galaxyvdb:fps`.
void writeExr(const std::string& path, const ImageRGB& img, bool half, const ImageAttributes& attrs = {},
              bool dateTime = true, double framesPerSecond = 0.0);

/// The frame rate an EXR carries (`galaxyvdb:fps`, else the standard `framesPerSecond`); 0 if none.
/// Throws IoError for a file that is not an EXR.
double exrFramesPerSecond(const std::string& path);

/// Reads an EXR's first three channels (tests, grading). Throws IoError, also for a file of another
/// format (a PNG is display-referred: reading it as scene-linear would be wrong without a word).
ImageRGB readExr(const std::string& path, ImageAttributes* attrs = nullptr);

struct DisplayOptions {
    std::string config;              ///< OCIO config file; empty: defaultOcioConfigPath()
    std::string display = "sRGB";
    std::string view = "Standard";
    std::string look{};              ///< an OCIO look applied in scene-linear before the view; empty: none
    double exposure_stops = 0.0;     ///< applied in scene-linear before the display transform
};

/// The OCIO config that DisplayOptions{} resolves to: $OCIO, else the project's beside the binary
/// (galaxy/core/data_dir.h: <bin>/../share/galaxyvdb/ocio/config.ocio). Throws IoError, naming where it
/// looked, when that is missing.
std::string defaultOcioConfigPath();

/// Checks before any work starts that `path` is an OpenEXR file that readExr reads (its header only).
/// Throws IoError naming the file, and the format it has instead.
void checkExrInput(const std::string& path);

/// Checks `opt` before any work starts: InputError for an unknown display, view or look (listing the
/// available ones), IoError for an unreadable OCIO config.
void checkDisplayOptions(const DisplayOptions& opt);

/// Checks before any work starts that writeDisplayImage can write `path`: a .png, .tif or .tiff
/// extension (else InputError) in an existing folder (else IoError).
void checkDisplayImagePath(const std::string& path);

/// Scene-linear scale that maps the 99.5th percentile of max(R,G,B) over non-black pixels to 0.8,
/// as exposure in stops (0 for an all-black image).
double autoExposureStops(const ImageRGB& img);

/// Applies exposure and the display/view transform in place (OCIO CPU processor).
void applyDisplayTransform(ImageRGB& img, const DisplayOptions& opt);

/// Display-referred 8-bit PNG: exposure, OCIO display/view, quantise. Atomic.
void writeDisplayPng(const std::string& path, const ImageRGB& img, const DisplayOptions& opt);

/// Display-referred image: exposure, look, OCIO display/view, quantise to `bits` (8 or 16) and write
/// in the format of the extension (.png, .tif, .tiff). Atomic. Throws InputError (bad bits or
/// extension, unknown display/view/look) or IoError.
void writeDisplayImage(const std::string& path, const ImageRGB& img, const DisplayOptions& opt, int bits);

/// Writes display-referred values in [0, 1] (clamped; NaN -> 0), `channels` 1..4 interleaved, rounded
/// to `bits` (8 or 16) unsigned integers, as PNG or TIFF by extension. Atomic.
void writeQuantized(const std::string& path, int width, int height, int channels, const std::vector<float>& values,
                    int bits, const std::string& colorspace = "sRGB");

} // namespace galaxy
