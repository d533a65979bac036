#pragma once
// Observed galaxy images as linear float bands.
//
//   Band v = readBand("m51/hst_f555w_v.fits", {});     // FITS through cfitsio, linear as stored
//   Band c = readBand("m81/m81-vasey.png", {});        // 8-bit sRGB, linearised through OpenColorIO
//   checkSameGrid({v, ir});                            // bands of one galaxy must share a pixel grid
//
// - FITS (.fits .fit .fts, or any file starting "SIMPLE  =") is read with cfitsio from the first HDU
//   that holds an image: 8/16/32/64-bit integer and 32/64-bit float, BSCALE/BZERO applied, BLANK
//   values and NaNs become NaN. FITS stores row 0 at the bottom; rows are flipped to our convention.
//   (OpenImageIO 2.4's FITS reader drops a row and ignores the scaling keywords: not used.)
//   Band::pixel_scale_arcsec comes from that HDU's WCS (Greisen & Calabretta 2002, FITS WCS paper I):
//   sqrt(|det CD|) degrees when any CDi_j is present (missing elements 0), else
//   sqrt(|CDELT1 CDELT2 det PC|) (PCi_j default to the identity): the geometric mean for non-square
//   pixels. It stays 0 (unknown, not an error) without a CD matrix or both CDELTs, for a CUNIT1/2
//   other than 'deg', or for a zero or non-finite scale. Other formats carry no pixel scale (0).
//   Band::sky_cd is that WCS's CD matrix (CDi_j, else CDELTi PCi_j, else CDELT and CROTA2) where its axes are
//   RA and Dec: what turns a direction in the picture into one on the sky (positionAngleEastOfNorth).
// - Everything else goes through OpenImageIO (PNG incl. palette PNGs, JPEG, TIFF, EXR, ...), first
//   subimage. Palette images arrive as RGB; an alpha channel is dropped.
// - Colour: integer PNG/JPEG/TIFF/... files are display-encoded and are converted from the OCIO colour
//   space `srgb_display` to the config's scene_linear role (lin_rec709) with an OCIO CPU processor
//   before any arithmetic; float files (EXR, float TIFF) and FITS are taken as linear.
//   InputOptions::colorspace overrides the guess: "linear" (no conversion) or any colour space of the
//   config, converted to scene_linear.
#include "galaxy/image/image.h"

#include <array>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace galaxy {

/// One image of a galaxy as read: linear values (image.h's layout), with the file it came from.
struct Band : Image<float> {
    std::string path;             ///< the file it came from (named in every error about it)
    std::string colorspace;       ///< colour space it was converted from, or "linear"
    size_t saturated = 0;         ///< pixels with some channel at the file's maximum code value
    double pixel_scale_arcsec = 0; ///< arcsec per pixel from the file's WCS (0: unknown)
    /// The WCS's CD matrix {CD1_1, CD1_2, CD2_1, CD2_2}, degrees toward east (RA) and north (Dec) per pixel along x
    /// (right) and up as displayed (FITS's j); NaN without a celestial (RA, Dec) WCS.
    std::array<double, 4> sky_cd{kNoWcs, kNoWcs, kNoWcs, kNoWcs};
    static constexpr double kNoWcs = std::numeric_limits<double>::quiet_NaN();

    Band() : Image(0, 0, 0) {}
    Band(int w, int h, int c) : Image(w, h, c) {}
    /// The pixels of `img`, without a file behind them (tests, the renders recon compares).
    explicit Band(Image<float> img) : Image(std::move(img)) {}
};

struct InputOptions {
    /// Empty: guess (see the header comment). "linear": take values as they are. Otherwise the name
    /// of an OCIO colour space in the config to convert from.
    std::string colorspace;
    std::string config; ///< OCIO config file; empty: defaultOcioConfigPath() ($OCIO, else the project's)
};

/// Reads a FITS or OpenImageIO image as a linear Band. Throws IoError (naming the file) when the file
/// cannot be read or holds no usable image, InputError for an unknown colour space.
Band readBand(const std::string& path, const InputOptions& opt = {});

/// A picture's size as readBand would give it, from its header alone (nothing the size of the picture is read or
/// allocated): for a job to say before reading it what it will need. Throws as readBand does for a file it cannot
/// open or whose header declares more than the file can hold.
struct ImageShape {
    int width = 0, height = 0, channels = 0; ///< channels: 3 for RGB(A...), 1 for grey(+alpha)
};
ImageShape readImageShape(const std::string& path);

/// The position angle, east of north and in [0, 180), of an axis at `pa_deg` in the picture (counter-clockwise as
/// displayed from +x toward up, mod 180) through the CD matrix `cd` (Band::sky_cd): the direction (cos, sin) goes to
/// (east, north) = CD (cos, sin), and its angle from north toward east is atan2(east, north). NaN without a WCS.
double positionAngleEastOfNorth(const std::array<double, 4>& cd, double pa_deg);

/// Reads a FITS file's first image HDU with cfitsio (used by readBand; no colour conversion).
Band readFits(const std::string& path);

/// True for a file that readBand would hand to cfitsio (by extension or by its "SIMPLE  =" card).
bool isFitsFile(const std::string& path);

/// Throws InputError, naming both files and sizes, unless every band has the same width and height.
void checkSameGrid(const std::vector<Band>& bands);

/// Single-channel luminance of a band (Rec.709 luma weights, the primaries of scene_linear, for RGB; a copy for
/// one channel). NaN in any channel gives NaN.
Band luminance(const Band& band);

} // namespace galaxy
