#include "galaxy/image/image_input.h"

#include "galaxy/core/error.h"
#include "galaxy/core/memory.h"
#include "galaxy/image/image_io.h"
#include "galaxy/image/oiio_module.h"

#include <OpenColorIO/OpenColorIO.h>
#include <fitsio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <type_traits>

namespace OCIO = OCIO_NAMESPACE;

namespace galaxy {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string lowercase(std::string s)
{
    for (char& c : s) c = char(std::tolower((unsigned char)c));
    return s;
}

std::string trim(const std::string& s)
{
    const size_t a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
    return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

// cfitsio's status text plus its error-message stack
std::string fitsMessage(int status)
{
    char text[FLEN_STATUS] = {0};
    fits_get_errstatus(status, text);
    std::string msg = std::string("cfitsio: ") + text;
    char line[FLEN_ERRMSG];
    while (fits_read_errmsg(line)) msg += std::string("; ") + line;
    return msg;
}

// Closes a cfitsio file when the reader leaves, also by an exception
struct FitsCloser {
    fitsfile* f = nullptr;
    ~FitsCloser()
    {
        int status = 0;
        if (f) fits_close_file(f, &status);
    }
};

// A header keyword's value, or nothing when it is absent or unreadable (not a number); cfitsio's messages
// about it are taken back off its error stack, so a later error reports only itself
template <typename T>
std::optional<T> readFitsKey(fitsfile* f, const char* name)
{
    int status = 0;
    std::optional<T> out;
    fits_write_errmark();
    if constexpr (std::is_same_v<T, std::string>) {
        char text[FLEN_VALUE] = {0};
        if (!fits_read_key(f, TSTRING, name, text, nullptr, &status)) out = std::string(text);
    } else {
        double v = 0;
        if (!fits_read_key(f, TDOUBLE, name, &v, nullptr, &status)) out = v;
    }
    fits_clear_errmark();
    return out;
}

// The current HDU's WCS (FITS WCS papers I and II, Greisen & Calabretta 2002, Calabretta & Greisen 2002): its CD
// matrix, CDi_j (missing elements 0), else CDELTi PCi_j (PC the identity by default), else the older CDELT and
// CROTA2 (paper II, eq. 189), in degrees (CUNIT1/2 absent or 'deg'). From it the pixel scale, sqrt(|det CD|) in
// arcsec (0 when absent or unusable), and, where the axes are RA and Dec (CTYPE1 "RA--...", CTYPE2 "DEC-..."), the
// matrix itself for the sky's directions (NaN otherwise).
struct Wcs {
    double pixel_scale_arcsec = 0.0;
    std::array<double, 4> sky_cd{Band::kNoWcs, Band::kNoWcs, Band::kNoWcs, Band::kNoWcs};
};

Wcs readWcs(fitsfile* f)
{
    Wcs wcs;
    for (const char* key : {"CUNIT1", "CUNIT2"}) {
        const std::optional<std::string> unit = readFitsKey<std::string>(f, key);
        if (unit && trim(lowercase(*unit)) != "deg") return wcs;
    }
    const auto key = [&](const char* name) { return readFitsKey<double>(f, name); };
    const auto cd11 = key("CD1_1"), cd12 = key("CD1_2"), cd21 = key("CD2_1"), cd22 = key("CD2_2");
    std::array<double, 4> cd{0.0, 0.0, 0.0, 0.0};
    if (cd11 || cd12 || cd21 || cd22) { // the CD matrix wins over CDELT with PC or CROTA2
        cd = {cd11.value_or(0.0), cd12.value_or(0.0), cd21.value_or(0.0), cd22.value_or(0.0)};
    } else if (const auto c1 = key("CDELT1"), c2 = key("CDELT2"); c1 && c2) {
        const auto pc11 = key("PC1_1"), pc12 = key("PC1_2"), pc21 = key("PC2_1"), pc22 = key("PC2_2");
        if (pc11 || pc12 || pc21 || pc22) {
            cd = {*c1 * pc11.value_or(1.0), *c1 * pc12.value_or(0.0), *c2 * pc21.value_or(0.0), *c2 * pc22.value_or(1.0)};
        } else {
            const double rho = key("CROTA2").value_or(0.0) * M_PI / 180.0;
            cd = {*c1 * std::cos(rho), -*c2 * std::sin(rho), *c1 * std::sin(rho), *c2 * std::cos(rho)};
        }
    }
    const double det = cd[0] * cd[3] - cd[1] * cd[2], scale = std::sqrt(std::abs(det)) * 3600.0;
    if (!std::isfinite(scale) || !(scale > 0.0)) return wcs;
    wcs.pixel_scale_arcsec = scale;
    const auto type = [&](const char* k) { return trim(lowercase(readFitsKey<std::string>(f, k).value_or(""))); };
    if (type("CTYPE1").rfind("ra--", 0) == 0 && type("CTYPE2").rfind("dec-", 0) == 0) wcs.sky_cd = cd;
    return wcs;
}

} // namespace

double positionAngleEastOfNorth(const std::array<double, 4>& cd, double pa_deg)
{
    const double a = pa_deg * M_PI / 180.0, east = cd[0] * std::cos(a) + cd[1] * std::sin(a), north = cd[2] * std::cos(a) + cd[3] * std::sin(a);
    if (!std::isfinite(east) || !std::isfinite(north) || (east == 0.0 && north == 0.0)) return std::numeric_limits<double>::quiet_NaN();
    const double pa = std::fmod(std::atan2(east, north) * 180.0 / M_PI + 360.0, 180.0);
    return pa >= 180.0 ? 0.0 : pa;
}

namespace {

// Converts band from colour space `from` to the config's scene_linear role, keeping NaN blanks
void convertToSceneLinear(Band& band, const std::string& from, const std::string& configPath)
{
    const std::string cfgPath = configPath.empty() ? defaultOcioConfigPath() : configPath;
    OCIO::ConstConfigRcPtr config;
    try {
        config = OCIO::Config::CreateFromFile(cfgPath.c_str());
    } catch (const OCIO::Exception& e) {
        throw IoError(cfgPath, std::string("OpenColorIO: ") + e.what());
    }
    if (!config->getColorSpace(from.c_str())) {
        std::string names;
        for (int i = 0; i < config->getNumColorSpaces(); ++i) names += std::string(i ? ", " : "") + config->getColorSpaceNameByIndex(i);
        throw InputError(band.path + ": OCIO config " + cfgPath + " has no colour space '" + from + "' (available: " + names +
                         ", or \"linear\" for no conversion)");
    }
    // Process as packed RGB; a single band is carried in all three channels and read back from R
    const size_t n = band.pixelCount();
    std::vector<float> rgb(3 * n);
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) rgb[3 * i + c] = band.data[i * band.channels + (band.channels == 3 ? c : 0)];
    try {
        OCIO::ConstProcessorRcPtr proc = config->getProcessor(from.c_str(), OCIO::ROLE_SCENE_LINEAR);
        OCIO::PackedImageDesc desc(rgb.data(), band.width, band.height, 3);
        proc->getDefaultCPUProcessor()->apply(desc);
    } catch (const OCIO::Exception& e) {
        throw IoError(cfgPath, std::string("OpenColorIO: ") + e.what());
    }
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < band.channels; ++c) {
            float& v = band.data[i * band.channels + c];
            if (!std::isnan(v)) v = rgb[3 * i + c];
        }
    band.colorspace = from;
}

// What a picture's header declares, against which its file's length is checked before any buffer (checkDeclaredSize).
struct Declared {
    std::string format;             ///< "PNG", "JPEG", "TIFF", "BigTIFF"
    std::uint64_t width = 0, rows = 0;
    double least = 0.0;             ///< the fewest bytes that can hold what is declared
    std::string detail;             ///< how `least` follows, for the message
};

// Bytes as formatBytes writes them, for the doubles a lying header can make (up to 2^65).
std::string formatLargeBytes(double bytes) { return formatBytes(std::uint64_t(std::min(bytes, 9e18))); }

// A PNG's rows are deflated, and deflate expands at most 1032 to 1 (zlib's FAQ): a file shorter than its IHDR's rows
// (at least one filter byte and the packed samples each) over 1032 is cut short or lies about its size. A 69-byte PNG
// declaring 20000 x 20000 took 13 s and 4.8 GB to fail as "Not enough image data", and 30000 x 30000 would take 20 GB.
std::optional<Declared> pngDeclares(std::istream& in)
{
    unsigned char h[26] = {0};
    if (!in.read(reinterpret_cast<char*>(h), sizeof h)) return std::nullopt;
    static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (!std::equal(kSignature, kSignature + 8, h) || std::memcmp(h + 12, "IHDR", 4) != 0) return std::nullopt;
    const auto be32 = [&](int at) { return std::uint64_t(h[at]) << 24 | std::uint64_t(h[at + 1]) << 16 | std::uint64_t(h[at + 2]) << 8 | h[at + 3]; };
    const std::uint64_t w = be32(16), rows = be32(20), bits = h[24];
    static const int kSamples[7] = {1, 0, 3, 1, 2, 0, 4}; // per colour type: grey, -, RGB, palette, grey+alpha, -, RGBA
    const int samples = h[25] < 7 ? kSamples[h[25]] : 0;
    if (w == 0 || rows == 0 || samples == 0 || bits == 0 || bits > 16) return std::nullopt; // the reader says what is wrong
    const double filtered = double(rows) * double(1 + w * samples * bits / 8), least = filtered / 1032.0;
    return Declared{"PNG", w, rows, least, formatLargeBytes(filtered) + " of rows, at least " + formatLargeBytes(least) + " deflated"};
}

// A Huffman-coded JPEG (baseline, extended or progressive: SOF0-SOF2) codes each 8 x 8 block of its first component
// with at least one bit (its DC difference, a Huffman code of one bit or more), so a file of fewer bits than its
// declared frame has luminance blocks is cut short or lies about its size: a 2000-byte JPEG declaring 20000 x 20000
// took 32 s and 4.9 GB to fail ("Premature end of JPEG file"). Arithmetic-coded and other frames are left to the
// reader (arithmetic coding can spend less than a bit on a block), as is a file whose markers cannot be followed.
std::optional<Declared> jpegDeclares(std::istream& in)
{
    unsigned char b[9];
    if (!in.read(reinterpret_cast<char*>(b), 2) || b[0] != 0xFF || b[1] != 0xD8) return std::nullopt; // not a JPEG (SOI)
    for (int segment = 0; segment < 1000; ++segment) {
        if (!in.read(reinterpret_cast<char*>(b), 4) || b[0] != 0xFF) return std::nullopt;
        const int marker = b[1], length = b[2] << 8 | b[3];
        if (marker == 0xD9 || marker == 0xDA || length < 2) return std::nullopt; // EOI or the scan before any frame header
        if (marker >= 0xC0 && marker <= 0xC2) {
            if (length < 8 || !in.read(reinterpret_cast<char*>(b), 5)) return std::nullopt;
            const std::uint64_t rows = std::uint64_t(b[1]) << 8 | b[2], w = std::uint64_t(b[3]) << 8 | b[4];
            const std::uint64_t blocks = ((w + 7) / 8) * ((rows + 7) / 8); // 0 rows: set later by DNL, not checked
            return Declared{"JPEG", w, rows, double(blocks) / 8.0,
                            std::to_string(blocks) + " blocks of 8 x 8, each coded in at least one bit: at least " +
                                formatBytes((blocks + 7) / 8)};
        }
        in.seekg(length - 2, std::ios::cur);
    }
    return std::nullopt;
}

// A TIFF's first image (what is read) stores its samples raw or compressed, and each codec expands its bytes at most
// so far: none 1, PackBits 64 (a run of 128 in 2 bytes), deflate 1032, LZW 4096 (a code of 9 bits or more gives at
// most 4096 bytes). A file shorter than its declared samples over that is cut short or lies about its size: a 12 KB
// TIFF declaring 20000 x 20000 took 29 s and 4.9 GB to fail ("Read error at scanline"). Classic TIFF and BigTIFF
// (8-byte offsets and counts, 20-byte entries). Other codecs (JPEG, LZMA, ZSTD, ...) and a header that cannot be
// followed are left to the reader.
std::optional<Declared> tiffDeclares(std::istream& in)
{
    unsigned char b[20];
    if (!in.read(reinterpret_cast<char*>(b), 8)) return std::nullopt;
    const bool little = b[0] == 'I' && b[1] == 'I', bigEndian = b[0] == 'M' && b[1] == 'M';
    if (!little && !bigEndian) return std::nullopt;
    const auto num = [&](const unsigned char* p, int bytes) {
        std::uint64_t v = 0;
        for (int k = 0; k < bytes; ++k) v |= std::uint64_t(p[little ? k : bytes - 1 - k]) << (8 * (little ? k : bytes - 1 - k));
        return v;
    };
    const std::uint64_t version = num(b + 2, 2);
    const bool bigTiff = version == 43;
    if (version != 42 && !(bigTiff && num(b + 4, 2) == 8 && num(b + 6, 2) == 0)) return std::nullopt;
    // Offsets and value fields: 4 bytes (classic) or 8 (BigTIFF); the entry count 2 or 8; an entry 12 or 20 bytes.
    const int off = bigTiff ? 8 : 4, countBytes = bigTiff ? 8 : 2, entry = bigTiff ? 20 : 12;
    if (bigTiff && !in.read(reinterpret_cast<char*>(b + 8), 8)) return std::nullopt;
    in.seekg(std::streamoff(num(b + (bigTiff ? 8 : 4), off)));
    if (!in.read(reinterpret_cast<char*>(b), countBytes)) return std::nullopt;
    std::uint64_t w = 0, rows = 0, bits = 1, samples = 1, compression = 1;
    for (std::uint64_t e = 0, n = num(b, countBytes); e < n && in.read(reinterpret_cast<char*>(b), entry); ++e) {
        const std::uint64_t tag = num(b, 2), type = num(b + 2, 2);
        const int size = type == 3 ? 2 : type == 4 ? 4 : type == 16 ? 8 : 0; // SHORT, LONG, LONG8 (BigTIFF)
        if (size == 0 || size > off) continue;
        const unsigned char* value = b + 4 + off; // the first value is inline for these tags
        const std::uint64_t v = num(value, size), count = num(b + 4, off);
        if (tag == 256) w = v;
        else if (tag == 257) rows = v;
        else if (tag == 258 && count * std::uint64_t(size) <= std::uint64_t(off)) bits = v;
        else if (tag == 258) { // one value per sample, stored at an offset: the first
            const std::streampos here = in.tellg();
            unsigned char first[8];
            in.seekg(std::streamoff(num(value, off)));
            if (in.read(reinterpret_cast<char*>(first), size)) bits = num(first, size);
            in.clear();
            in.seekg(here);
        }
        else if (tag == 259) compression = v;
        else if (tag == 277) samples = v;
    }
    const double expands = compression == 1 ? 1.0 : compression == 32773 ? 64.0 : (compression == 8 || compression == 32946) ? 1032.0
                         : compression == 5 ? 4096.0 : 0.0;
    if (expands == 0.0 || w == 0 || rows == 0 || bits == 0 || bits > 64 || samples == 0) return std::nullopt;
    const double declared = double(w) * double(rows) * double(samples) * double(bits) / 8.0, least = declared / expands;
    return Declared{bigTiff ? "BigTIFF" : "TIFF", w, rows, least,
                    formatLargeBytes(declared) + " of samples, at least " + formatLargeBytes(least) + " as stored"};
}

// A small file can declare any size: one shorter than its header's pixels could be stored in (each format's bound
// above) is refused before its buffers are allocated, naming both. Read once; other formats are left to the reader.
void checkDeclaredSize(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::error_code ec;
    const std::uint64_t size = std::filesystem::file_size(path, ec);
    if (!in || ec) return;
    for (const auto declares : {pngDeclares, jpegDeclares, tiffDeclares}) {
        in.clear();
        in.seekg(0);
        const std::optional<Declared> d = declares(in);
        if (!d) continue;
        if (double(size) < d->least)
            throw IoError(path, "the " + d->format + " header declares " + std::to_string(d->width) + " x " + std::to_string(d->rows) +
                                    " pixels (" + d->detail + "), but the file is only " + formatBytes(size) +
                                    (size >= 1024 ? " (" + std::to_string(size) + " bytes)" : std::string()) +
                                    ": truncated, or not the image it claims to be");
        return;
    }
}

// An OpenImageIO picture's header (no pixels), once its declared size is checked against the file (readWithOiio,
// readImageShape).
oiio::Picture readOiioHeader(const std::string& path)
{
    checkDeclaredSize(path);
    oiio::Picture pic;
    if (const std::string error = oiio::api().read(path, false, pic); !error.empty()) throw IoError(path, error);
    if (pic.width <= 0 || pic.height <= 0 || pic.channels <= 0) throw IoError(path, "image has no pixels");
    if (pic.depth > 1) throw IoError(path, "volume images are not supported");
    return pic;
}

Band readWithOiio(const std::string& path)
{
    // The header first: a small file can declare any size, and the pixels (as floats, twice: the picture and the
    // band) must fit in memory before they are read.
    oiio::Picture pic = readOiioHeader(path);
    try {
        requireMemory(2 * std::uint64_t(pic.width) * std::uint64_t(pic.height) * std::uint64_t(pic.channels) * sizeof(float),
                      "a " + std::to_string(pic.width) + " x " + std::to_string(pic.height) + " picture");
    } catch (const InputError& e) {
        throw IoError(path, e.what());
    }
    if (const std::string error = oiio::api().read(path, true, pic); !error.empty()) throw IoError(path, error);
    // RGB(A...) keeps the first three channels; grey(+alpha) keeps one
    const int nc = pic.channels;
    Band band(pic.width, pic.height, nc >= 3 ? 3 : 1);
    band.path = path;
    for (size_t i = 0; i < band.pixelCount(); ++i) {
        bool sat = false;
        for (int c = 0; c < band.channels; ++c) {
            const float v = pic.pixels[i * nc + c];
            band.data[i * band.channels + c] = v;
            sat = sat || (pic.integer && v >= 1.0f); // integer codes are normalised to [0, 1]
        }
        band.saturated += sat;
    }
    // 8/16-bit files are display-encoded; float files are linear
    band.colorspace = pic.integer ? "srgb_display" : "linear";
    return band;
}

} // namespace

bool isFitsFile(const std::string& path)
{
    const std::string name = lowercase(std::filesystem::path(path).filename().string());
    for (const char* ext : {".fits", ".fit", ".fts", ".fits.gz", ".fit.gz", ".fz"}) {
        const std::string e(ext);
        if (name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0) return true;
    }
    std::ifstream f(path, std::ios::binary);
    char card[9] = {0};
    return f.read(card, 9) && std::string(card, 9) == "SIMPLE  =";
}

// A header can declare any size (100000 x 100000 in a 5.7 KB file): the data it declares must lie in the file, and
// the floats it becomes must fit in memory, before anything is allocated. A tile-compressed image holds less than it
// declares, so only the memory is checked for it.
void checkFitsDataSize(fitsfile* f, const std::string& path, int bitpix, int w, int h, int nc)
{
    const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h) * std::uint64_t(nc);
    const std::uint64_t declared = pixels * std::uint64_t(std::abs(bitpix) / 8);
    int status = 0, compressed = fits_is_compressed_image(f, &status);
    LONGLONG headStart = 0, dataStart = 0, dataEnd = 0;
    std::error_code ec;
    const std::uint64_t size = std::filesystem::file_size(path, ec);
    if (!compressed && !ec && !fits_get_hduaddrll(f, &headStart, &dataStart, &dataEnd, &status) &&
        std::uint64_t(dataStart) + declared > size) {
        throw IoError(path, "the header declares a " + std::to_string(w) + " x " + std::to_string(h) +
                                (nc > 1 ? " x " + std::to_string(nc) : std::string()) + " image of " +
                                std::to_string(std::abs(bitpix) / 8) + "-byte pixels (" + formatBytes(declared) +
                                " of data), but the file is only " + formatBytes(size) + " (" + std::to_string(size) +
                                " bytes): truncated, or not the image it claims to be");
    }
    requireMemory(pixels * 2 * sizeof(float), path + ": a " + std::to_string(w) + " x " + std::to_string(h) + " FITS image",
                  "use a smaller (cropped or binned) image");
}

namespace {

constexpr int kMaxAxes = 9; // the most axes a FITS image may have (a 2D image, RGB planes or axes of length 1 beyond)

// A FITS file's first image HDU, opened and its header read (readFits, readImageShape).
struct FitsImageHeader {
    FitsCloser file;
    int bitpix = 0, width = 0, height = 0, planes = 1;
};

void openFitsImage(const std::string& path, FitsImageHeader& hdr)
{
    if (!std::filesystem::is_regular_file(path)) throw IoError(path, "no such file");
    FitsCloser& file = hdr.file;
    int status = 0;
    // The file as named: fits_open_diskfile, not fits_open_image, which parses cfitsio's extended file-name syntax and
    // calls "m51[1].fits" (an archive's cut-out name) a "parse error in input file URL". So the first HDU that holds
    // an image is found here, as fits_open_image finds it (a primary HDU without data is skipped).
    if (fits_open_diskfile(&file.f, path.c_str(), READONLY, &status)) throw IoError(path, "cannot open FITS image: " + fitsMessage(status));
    for (int type = 0, dims = 0;; type = 0, dims = 0) {
        if (fits_get_hdu_type(file.f, &type, &status)) throw IoError(path, "cannot read the header: " + fitsMessage(status));
        if (type == IMAGE_HDU && !fits_get_img_dim(file.f, &dims, &status) && dims > 0) break;
        if (fits_movrel_hdu(file.f, 1, nullptr, &status)) {
            if (status == END_OF_FILE) throw IoError(path, "no image in the FITS file (no HDU with image data)");
            throw IoError(path, "cannot read the next HDU: " + fitsMessage(status));
        }
    }
    int naxis = 0;
    LONGLONG naxes[kMaxAxes] = {0};
    if (fits_get_img_paramll(file.f, kMaxAxes, &hdr.bitpix, &naxis, naxes, &status)) throw IoError(path, "cannot read the image header: " + fitsMessage(status));
    if (naxis < 2 || naxis > kMaxAxes) throw IoError(path, "FITS image has " + std::to_string(naxis) + " axes; expected a 2D image");
    LONGLONG planes = 1;
    for (int a = 2; a < naxis; ++a) planes *= naxes[a];
    if (planes != 1 && !(planes == 3 && naxes[2] == 3)) {
        throw IoError(path, "FITS image has " + std::to_string(planes) + " planes; expected one (single band) or three (RGB)");
    }
    if (naxes[0] <= 0 || naxes[1] <= 0) throw IoError(path, "FITS image has no pixels");
    if (naxes[0] > std::numeric_limits<int>::max() || naxes[1] > std::numeric_limits<int>::max()) throw IoError(path, "FITS image is too large");
    hdr.width = int(naxes[0]), hdr.height = int(naxes[1]), hdr.planes = int(planes);
}

} // namespace

Band readFits(const std::string& path)
{
    FitsImageHeader hdr;
    openFitsImage(path, hdr);
    FitsCloser& file = hdr.file;
    int status = 0;
    const int bitpix = hdr.bitpix, w = hdr.width, h = hdr.height, nc = hdr.planes;
    checkFitsDataSize(file.f, path, bitpix, w, h, nc);

    // BSCALE/BZERO are applied by cfitsio; BLANK values and NaNs come back as the null value NaN
    std::vector<float> buf(size_t(w) * h * nc);
    LONGLONG first[kMaxAxes];
    std::fill(first, first + kMaxAxes, LONGLONG(1));
    float nulval = kNaN;
    int anynul = 0;
    if (fits_read_pixll(file.f, TFLOAT, first, LONGLONG(buf.size()), &nulval, buf.data(), &anynul, &status)) {
        throw IoError(path, "cannot read pixels: " + fitsMessage(status));
    }

    // FITS row 0 is the bottom row: flip, and interleave the planes
    Band band(w, h, nc);
    band.path = path;
    band.colorspace = "linear";
    const Wcs wcs = readWcs(file.f);
    band.pixel_scale_arcsec = wcs.pixel_scale_arcsec;
    band.sky_cd = wcs.sky_cd;
    const size_t plane = size_t(w) * h;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < nc; ++c) band.at(x, y, c) = buf[c * plane + size_t(h - 1 - y) * w + x];
    return band;
}

Band readBand(const std::string& path, const InputOptions& opt)
{
    if (!std::filesystem::exists(path)) throw IoError(path, "no such file");
    Band band = isFitsFile(path) ? readFits(path) : readWithOiio(path);
    // Linearise before any arithmetic: the guess, or the caller's colour space
    const std::string from = opt.colorspace.empty() ? band.colorspace : opt.colorspace;
    if (from == "linear") {
        band.colorspace = "linear";
    } else {
        convertToSceneLinear(band, from, opt.config);
    }
    return band;
}

ImageShape readImageShape(const std::string& path)
{
    if (!std::filesystem::exists(path)) throw IoError(path, "no such file");
    if (isFitsFile(path)) {
        FitsImageHeader hdr;
        openFitsImage(path, hdr);
        checkFitsDataSize(hdr.file.f, path, hdr.bitpix, hdr.width, hdr.height, hdr.planes);
        return {hdr.width, hdr.height, hdr.planes};
    }
    const oiio::Picture pic = readOiioHeader(path);
    return {pic.width, pic.height, pic.channels >= 3 ? 3 : 1};
}

void checkSameGrid(const std::vector<Band>& bands)
{
    for (size_t i = 1; i < bands.size(); ++i) {
        const Band& a = bands[0];
        const Band& b = bands[i];
        if (a.width != b.width || a.height != b.height) {
            throw InputError("bands do not share a pixel grid: " + a.path + " is " + std::to_string(a.width) + "x" +
                             std::to_string(a.height) + ", " + b.path + " is " + std::to_string(b.width) + "x" +
                             std::to_string(b.height) + " (resample them onto one grid first)");
        }
    }
}

Band luminance(const Band& band)
{
    if (band.channels == 1) return band;
    Band out(band.width, band.height, 1);
    out.path = band.path;
    out.colorspace = band.colorspace;
    out.saturated = band.saturated;
    out.pixel_scale_arcsec = band.pixel_scale_arcsec;
    out.sky_cd = band.sky_cd;
    // Rec.709 luma: the primaries of the scene_linear space (lin_rec709); NaN propagates
    for (size_t i = 0; i < band.pixelCount(); ++i) {
        const float* p = &band.data[i * band.channels];
        out.data[i] = 0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2];
    }
    return out;
}

} // namespace galaxy
