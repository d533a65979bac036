#include "galaxy/image/image_io.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/data_dir.h"
#include "galaxy/core/error.h"
#include "galaxy/core/memory.h"
#include "galaxy/core/stats.h"
#include "galaxy/image/ocio_util.h"
#include "galaxy/image/oiio_module.h"

#include <OpenColorIO/OpenColorIO.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>
#include <Imath/half.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <numeric>
#include <thread>

namespace OCIO = OCIO_NAMESPACE;

namespace galaxy {

namespace {

// Display-referred pictures (PNG, TIFF) through the OpenImageIO module, into a temporary file renamed on success.
void writeWithOiio(const std::string& path, int width, int height, int channels, int bits, const void* data,
                   const std::string& colorspace, bool zip)
{
    AtomicFile out(path);
    const std::string error = oiio::api().write(out.tempPath(), width, height, channels, bits, data, colorspace, channels == 4, zip);
    if (!error.empty()) throw IoError(path, error);
    out.commit();
}

std::string lowerExtension(const std::string& path)
{
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
    return ext;
}

// The lower-case extension of a display-referred image's path; InputError unless .png, .tif, .tiff.
std::string displayExtension(const std::string& path)
{
    const std::string ext = lowerExtension(path);
    if (ext != ".png" && ext != ".tif" && ext != ".tiff")
        throw InputError(path + ": display-referred images are written as .png, .tif or .tiff");
    return ext;
}

} // namespace

ImageRGB finiteOrZero(ImageRGB img)
{
    for (float& v : img.data) if (!std::isfinite(v)) v = 0.0f;
    return img;
}

void checkDisplayOptions(const DisplayOptions& opt) { displayProcessor(opt); }

void checkDisplayImagePath(const std::string& path)
{
    displayExtension(path);
    AtomicFile{path}; // throws IoError when the folder does not exist; creates nothing
}

namespace {

// fps as a rational: n/1, NTSC's n*1000/1001, else millihertz reduced.
void rationalFps(double fps, int r[2])
{
    const double ntsc = fps * 1001.0 / 1000.0;
    if (std::abs(fps - std::round(fps)) < 1e-9) r[0] = int(std::lround(fps)), r[1] = 1;
    else if (std::abs(ntsc - std::round(ntsc)) < 1e-6) r[0] = int(std::lround(ntsc)) * 1000, r[1] = 1001;
    else {
        r[0] = int(std::lround(fps * 1000.0)), r[1] = 1000;
        const int g = std::gcd(r[0], r[1]);
        r[0] /= g, r[1] /= g;
    }
}

} // namespace

// Scene-linear EXR goes through OpenEXR itself (not the OpenImageIO module: oiio_module.h says why), R, G, B, zip.
void writeExr(const std::string& path, const ImageRGB& img, bool half, const ImageAttributes& attrs, bool dateTime,
              double framesPerSecond)
{
    if (img.width <= 0 || img.height <= 0) throw IoError(path, "cannot write an empty image");
    if (lowerExtension(path) != ".exr") throw IoError(path, "scene-linear images are written as .exr");
    Imf::Header header(img.width, img.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(half ? Imf::HALF : Imf::FLOAT));
    const float* k = kSceneLinearChromaticities;
    Imf::addChromaticities(header, Imf::Chromaticities({k[0], k[1]}, {k[2], k[3]}, {k[4], k[5]}, {k[6], k[7]}));
    if (dateTime) { // OpenEXR's standard capDate (what OpenImageIO calls DateTime); frames leave it out
        const std::time_t now = std::time(nullptr);
        char date[32];
        std::strftime(date, sizeof date, "%Y:%m:%d %H:%M:%S", std::localtime(&now));
        Imf::addCapDate(header, date);
    }
    for (const auto& [key, v] : attrs) header.insert("galaxyvdb:" + key, Imf::StringAttribute(v));
    if (framesPerSecond > 0.0 && std::isfinite(framesPerSecond)) {
        int r[2];
        rationalFps(framesPerSecond, r);
        Imf::addFramesPerSecond(header, Imf::Rational(r[0], unsigned(r[1])));
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.10g", framesPerSecond);
        header.insert("galaxyvdb:fps", Imf::StringAttribute(buf));
    }
    // OpenEXR converts pixel types when reading, not when writing: halves are made here.
    std::vector<Imath::half> halves;
    char* base = reinterpret_cast<char*>(const_cast<float*>(img.data.data()));
    size_t bytes = sizeof(float);
    if (half) {
        halves.resize(img.data.size());
        for (size_t i = 0; i < halves.size(); ++i) halves[i] = std::clamp(img.data[i], -65504.0f, 65504.0f); // not inf
        base = reinterpret_cast<char*>(halves.data());
        bytes = sizeof(Imath::half);
    }
    // Zip-compress scanline blocks on every core, as OpenImageIO did (OpenEXR alone compresses on one thread).
    static std::once_flag threads;
    std::call_once(threads, [] { Imf::setGlobalThreadCount(int(std::max(1u, std::thread::hardware_concurrency()))); });
    AtomicFile out(path);
    try {
        Imf::OutputFile file(out.tempPath().c_str(), header);
        Imf::FrameBuffer fb;
        const size_t xs = 3 * bytes, ys = xs * size_t(img.width);
        for (int c = 0; c < 3; ++c) {
            const char* name = c == 0 ? "R" : c == 1 ? "G" : "B";
            fb.insert(name, Imf::Slice(half ? Imf::HALF : Imf::FLOAT, base + c * bytes, xs, ys));
        }
        file.setFrameBuffer(fb);
        file.writePixels(img.height);
    } catch (const std::exception& e) {
        throw IoError(path, std::string("cannot write: ") + e.what());
    }
    out.commit();
}

namespace {

// Whether the file starts with OpenEXR's magic number.
bool hasExrMagic(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    unsigned char m[4] = {0, 0, 0, 0};
    return f.read(reinterpret_cast<char*>(m), 4) && m[0] == 0x76 && m[1] == 0x2f && m[2] == 0x31 && m[3] == 0x01;
}

// The header of an OpenEXR file, opened for reading; IoError naming what the file is when it is not one.
std::unique_ptr<Imf::InputFile> openExr(const std::string& path)
{
    if (!std::filesystem::exists(path)) throw IoError(path, "cannot open image: no such file");
    if (!hasExrMagic(path)) {
        // Not EXR: ask OpenImageIO what it is, for the message (only on this error path).
        oiio::Picture head;
        const std::string error = oiio::api().read(path, false, head);
        if (!error.empty()) throw IoError(path, error);
        throw IoError(path, "not an OpenEXR file but " + head.format + "; a scene-linear EXR is needed (galaxyvdb render -o, "
                            "flyby frames), not a display-referred picture");
    }
    try {
        return std::make_unique<Imf::InputFile>(path.c_str());
    } catch (const std::exception& e) {
        throw IoError(path, std::string("cannot open image: ") + e.what());
    }
}

// The names of the R, G and B channels: "R", "G", "B", else those of the first layer that has all three
// ("ViewLayer.Combined.R", ...). IoError naming the channels there are otherwise.
std::array<std::string, 3> rgbChannels(const std::string& path, const Imf::ChannelList& channels)
{
    if (channels.findChannel("R") && channels.findChannel("G") && channels.findChannel("B")) return {"R", "G", "B"};
    std::string names;
    for (auto it = channels.begin(); it != channels.end(); ++it) {
        const std::string n = it.name();
        names += (names.empty() ? "" : ", ") + n;
        if (n.size() > 2 && n.compare(n.size() - 2, 2, ".R") == 0) {
            const std::string layer = n.substr(0, n.size() - 1);
            if (channels.findChannel(layer + "G") && channels.findChannel(layer + "B")) return {n, layer + "G", layer + "B"};
        }
    }
    throw IoError(path, "expected an RGB image, found the channel(s) " + (names.empty() ? std::string("none") : names));
}

} // namespace

void checkExrInput(const std::string& path)
{
    auto in = openExr(path);
    rgbChannels(path, in->header().channels());
}

double exrFramesPerSecond(const std::string& path)
{
    auto in = openExr(path);
    const Imf::Header& h = in->header();
    if (const auto* a = h.findTypedAttribute<Imf::StringAttribute>("galaxyvdb:fps")) {
        const std::string& tagged = a->value();
        char* end = nullptr;
        const double fps = std::strtod(tagged.c_str(), &end);
        if (end == tagged.c_str() || *end || !(fps > 0.0) || !std::isfinite(fps))
            throw IoError(path, "galaxyvdb:fps is not a positive number: '" + tagged + "'");
        return fps;
    }
    if (Imf::hasFramesPerSecond(h)) {
        const Imf::Rational& r = Imf::framesPerSecond(h);
        if (r.n > 0 && r.d > 0) return double(r.n) / double(r.d);
    }
    return 0.0;
}

ImageRGB readExr(const std::string& path, ImageAttributes* attrs)
{
    auto in = openExr(path);
    const Imf::Header& h = in->header();
    const std::array<std::string, 3> names = rgbChannels(path, h.channels());
    const Imath::Box2i dw = h.dataWindow();
    const std::int64_t w = std::int64_t(dw.max.x) - dw.min.x + 1, ht = std::int64_t(dw.max.y) - dw.min.y + 1;
    if (w <= 0 || ht <= 0 || w * ht > (std::int64_t(1) << 31)) {
        throw IoError(path, "the header declares a " + std::to_string(w) + " x " + std::to_string(ht) +
                                " data window (an image of 1 to 2^31 pixels is read)");
    }
    // A small file can declare any size: the pixels must fit in memory before they are allocated.
    try {
        requireMemory(std::uint64_t(w) * std::uint64_t(ht) * 3 * sizeof(float),
                      "a " + std::to_string(w) + " x " + std::to_string(ht) + " image");
    } catch (const InputError& e) {
        throw IoError(path, e.what());
    }
    ImageRGB img{int(w), int(ht)};
    try {
        Imf::FrameBuffer fb;
        const size_t xs = 3 * sizeof(float), ys = xs * size_t(w);
        // OpenEXR addresses pixel (x, y) of the data window at base + x * xs + y * ys.
        char* origin = reinterpret_cast<char*>(img.data.data()) - std::ptrdiff_t(dw.min.x) * std::ptrdiff_t(xs) -
                       std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(ys);
        for (int c = 0; c < 3; ++c) fb.insert(names[size_t(c)], Imf::Slice(Imf::FLOAT, origin + c * sizeof(float), xs, ys, 1, 1, 0.0));
        in->setFrameBuffer(fb);
        in->readPixels(dw.min.y, dw.max.y);
    } catch (const std::exception& e) {
        throw IoError(path, std::string("cannot read pixels: ") + e.what());
    }
    if (attrs) {
        for (auto it = h.begin(); it != h.end(); ++it) {
            const std::string name = it.name();
            const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute());
            if (s && name.rfind("galaxyvdb:", 0) == 0) (*attrs)[name.substr(10)] = s->value();
        }
    }
    return img;
}

std::string defaultOcioConfigPath()
{
    if (const char* env = std::getenv("OCIO"); env && *env) return env;
    // Beside the binary, installed or in the build tree (galaxy/core/data_dir.h); no source path compiled in.
    const std::string cfg = (std::filesystem::path(dataDir()) / "ocio" / "config.ocio").string();
    std::error_code ec;
    if (dataDir().empty() || !std::filesystem::is_regular_file(cfg, ec))
        throw IoError(cfg, "the project's OpenColorIO config is not there (galaxyvdb looks for it in "
                           "<bin>/../share/galaxyvdb/ocio, where cmake --install and the build tree put it); "
                           "pass --ocio CONFIG or set $OCIO");
    return cfg;
}

double autoExposureStops(const ImageRGB& img)
{
    std::vector<float> m;
    m.reserve(size_t(img.width) * img.height);
    for (size_t i = 0; i + 2 < img.data.size(); i += 3) {
        const float v = std::max({img.data[i], img.data[i + 1], img.data[i + 2]});
        if (v > 0.0f && std::isfinite(v)) m.push_back(v);
    }
    if (m.empty()) return 0.0;
    // The order statistic of rank floor(0.995 n) (core/stats.h's quantile takes floor(0.995 (n - 1))).
    return std::log2(0.8 / orderStatistic(m, std::min(m.size() - 1, std::size_t(0.995 * double(m.size())))));
}

OCIO::ConstProcessorRcPtr displayProcessor(const DisplayOptions& opt)
{
    const std::string cfgPath = opt.config.empty() ? defaultOcioConfigPath() : opt.config;
    try {
        OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(cfgPath.c_str());
        const char* src = config->getColorSpace(OCIO::ROLE_SCENE_LINEAR) ? OCIO::ROLE_SCENE_LINEAR : OCIO::ROLE_DEFAULT;
        bool found = false;
        std::string displays;
        for (int i = 0; i < config->getNumDisplays(); ++i) {
            displays += std::string(i ? ", " : "") + config->getDisplay(i);
            if (opt.display == config->getDisplay(i)) found = true;
        }
        if (!found) throw InputError("OCIO config " + cfgPath + " has no display '" + opt.display + "' (available: " + displays + ")");
        std::string views;
        found = false;
        for (int i = 0; i < config->getNumViews(opt.display.c_str()); ++i) {
            const char* v = config->getView(opt.display.c_str(), i);
            views += std::string(i ? ", " : "") + v;
            if (opt.view == v) found = true;
        }
        if (!found) throw InputError("OCIO display '" + opt.display + "' has no view '" + opt.view + "' (available: " + views + ")");
        if (opt.look.empty())
            return config->getProcessor(src, opt.display.c_str(), opt.view.c_str(), OCIO::TRANSFORM_DIR_FORWARD);
        if (!config->getLook(opt.look.c_str())) {
            std::string looks;
            for (int i = 0; i < config->getNumLooks(); ++i) looks += std::string(i ? ", " : "") + config->getLookNameByIndex(i);
            throw InputError("OCIO config " + cfgPath + " has no look '" + opt.look + "' (available: " +
                             (looks.empty() ? "none" : looks) + ")");
        }
        // The look in scene-linear, then the display/view (the view's own looks still apply).
        auto look = OCIO::LookTransform::Create();
        look->setSrc(src);
        look->setDst(src);
        look->setLooks(opt.look.c_str());
        auto dv = OCIO::DisplayViewTransform::Create();
        dv->setSrc(src);
        dv->setDisplay(opt.display.c_str());
        dv->setView(opt.view.c_str());
        auto group = OCIO::GroupTransform::Create();
        group->appendTransform(look);
        group->appendTransform(dv);
        return config->getProcessor(group);
    } catch (const OCIO::Exception& e) {
        throw IoError(cfgPath, std::string("OpenColorIO: ") + e.what());
    }
}

void applyDisplayTransform(ImageRGB& img, const DisplayOptions& opt)
{
    OCIO::ConstProcessorRcPtr proc = displayProcessor(opt);
    const float gain = float(std::exp2(opt.exposure_stops));
    for (float& v : img.data) v *= gain;
    try {
        OCIO::PackedImageDesc desc(img.data.data(), img.width, img.height, 3);
        proc->getDefaultCPUProcessor()->apply(desc);
    } catch (const OCIO::Exception& e) {
        throw Error(std::string("OpenColorIO: ") + e.what());
    }
}

void writeDisplayPng(const std::string& path, const ImageRGB& img, const DisplayOptions& opt)
{
    writeDisplayImage(path, img, opt, 8);
}

void writeQuantized(const std::string& path, int width, int height, int channels, const std::vector<float>& values,
                    int bits, const std::string& colorspace)
{
    if (bits != 8 && bits != 16) throw InputError(path + ": bit depth must be 8 or 16, got " + std::to_string(bits));
    if (channels < 1 || channels > 4 || values.size() != size_t(width) * height * channels)
        throw InputError(path + ": image buffer does not match its size");
    const std::string ext = displayExtension(path);
    auto q = [](float v) { return std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f; };
    if (bits == 8) {
        std::vector<unsigned char> px(values.size());
        for (size_t i = 0; i < px.size(); ++i) px[i] = (unsigned char)std::lround(q(values[i]) * 255.0f);
        writeWithOiio(path, width, height, channels, 8, px.data(), colorspace, ext != ".png");
    } else {
        std::vector<unsigned short> px(values.size());
        for (size_t i = 0; i < px.size(); ++i) px[i] = (unsigned short)std::lround(double(q(values[i])) * 65535.0);
        writeWithOiio(path, width, height, channels, 16, px.data(), colorspace, ext != ".png");
    }
}

void writeDisplayImage(const std::string& path, const ImageRGB& img, const DisplayOptions& opt, int bits)
{
    if (bits != 8 && bits != 16) throw InputError(path + ": bit depth must be 8 or 16, got " + std::to_string(bits));
    ImageRGB display = img;
    applyDisplayTransform(display, opt);
    writeQuantized(path, img.width, img.height, 3, display.data, bits, opt.display);
}

} // namespace galaxy
