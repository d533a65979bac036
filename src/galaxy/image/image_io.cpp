#include "galaxy/image/image_io.h"

#include "galaxy/core/atomic_file.h"
#include "galaxy/core/data_dir.h"
#include "galaxy/core/error.h"
#include "galaxy/core/stats.h"
#include "galaxy/image/ocio_util.h"

#include <OpenColorIO/OpenColorIO.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <numeric>

namespace OCIO = OCIO_NAMESPACE;

namespace galaxy {

namespace {

void writeWithOiio(const std::string& path, const OIIO::ImageSpec& spec, OIIO::TypeDesc srcType, const void* data)
{
    AtomicFile out(path);
    auto o = OIIO::ImageOutput::create(out.tempPath());
    if (!o) throw IoError(path, "no image writer for this extension: " + OIIO::geterror());
    if (!o->open(out.tempPath(), spec)) throw IoError(path, "cannot open for writing: " + o->geterror());
    if (!o->write_image(srcType, data)) throw IoError(path, "cannot write: " + o->geterror());
    if (!o->close()) throw IoError(path, "cannot finish writing: " + o->geterror());
    o.reset();
    out.commit();
}

// The lower-case extension of a display-referred image's path; InputError unless .png, .tif, .tiff.
std::string displayExtension(const std::string& path)
{
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
    if (ext != ".png" && ext != ".tif" && ext != ".tiff")
        throw InputError(path + ": display-referred images are written as .png, .tif or .tiff");
    return ext;
}

} // namespace

ImageRGB finiteOrZero(ImageRGB img)
{
    for (float& v : img.rgb) if (!std::isfinite(v)) v = 0.0f;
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

void writeExr(const std::string& path, const ImageRGB& img, bool half, const ImageAttributes& attrs, bool dateTime,
              double framesPerSecond)
{
    OIIO::ImageSpec spec(img.width, img.height, 3, half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"R", "G", "B"};
    spec.attribute("compression", "zip");
    spec.attribute("chromaticities", OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, 8), kSceneLinearChromaticities);
    if (!dateTime) spec.attribute("DateTime", ""); // an empty value: OpenImageIO writes no DateTime
    for (const auto& [k, v] : attrs) spec.attribute("galaxyvdb:" + k, v);
    if (framesPerSecond > 0.0 && std::isfinite(framesPerSecond)) {
        int r[2];
        rationalFps(framesPerSecond, r);
        spec.attribute("FramesPerSecond", OIIO::TypeRational, r);
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.10g", framesPerSecond);
        spec.attribute("galaxyvdb:fps", std::string(buf));
    }
    if (!half) {
        writeWithOiio(path, spec, OIIO::TypeDesc::FLOAT, img.rgb.data());
        return;
    }
    std::vector<float> clamped(img.rgb);
    for (float& v : clamped) v = std::clamp(v, -65504.0f, 65504.0f); // half overflows to inf above
    writeWithOiio(path, spec, OIIO::TypeDesc::FLOAT, clamped.data());
}

namespace {

std::unique_ptr<OIIO::ImageInput> openExr(const std::string& path)
{
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw IoError(path, "cannot open image: " + OIIO::geterror());
    const std::string format = in->format_name();
    if (format != "openexr") {
        throw IoError(path, "not an OpenEXR file but " + format + "; a scene-linear EXR is needed (galaxyvdb render -o, "
                            "flyby frames), not a display-referred picture");
    }
    return in;
}

} // namespace

void checkExrInput(const std::string& path) { openExr(path); }

double exrFramesPerSecond(const std::string& path)
{
    auto in = openExr(path);
    const OIIO::ImageSpec& spec = in->spec();
    const std::string tagged = spec.get_string_attribute("galaxyvdb:fps");
    if (!tagged.empty()) {
        char* end = nullptr;
        const double fps = std::strtod(tagged.c_str(), &end);
        if (end == tagged.c_str() || *end || !(fps > 0.0) || !std::isfinite(fps))
            throw IoError(path, "galaxyvdb:fps is not a positive number: '" + tagged + "'");
        return fps;
    }
    if (const OIIO::ParamValue* p = spec.find_attribute("FramesPerSecond", OIIO::TypeRational)) {
        const int* r = static_cast<const int*>(p->data());
        if (r[0] > 0 && r[1] > 0) return double(r[0]) / double(r[1]);
    }
    return 0.0;
}

ImageRGB readExr(const std::string& path, ImageAttributes* attrs)
{
    auto in = openExr(path);
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.nchannels < 3) throw IoError(path, "expected an RGB image, found " + std::to_string(spec.nchannels) + " channel(s)");
    ImageRGB img(spec.width, spec.height);
    if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, img.rgb.data())) {
        throw IoError(path, "cannot read pixels: " + in->geterror());
    }
    if (attrs) {
        for (const auto& p : spec.extra_attribs) {
            const std::string name = p.name().string();
            if (name.rfind("galaxyvdb:", 0) == 0) (*attrs)[name.substr(10)] = p.get_string();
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
    for (size_t i = 0; i + 2 < img.rgb.size(); i += 3) {
        const float v = std::max({img.rgb[i], img.rgb[i + 1], img.rgb[i + 2]});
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
    for (float& v : img.rgb) v *= gain;
    try {
        OCIO::PackedImageDesc desc(img.rgb.data(), img.width, img.height, 3);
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
    OIIO::ImageSpec spec(width, height, channels, bits == 8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16);
    if (channels == 4) spec.alpha_channel = 3;
    spec.attribute("oiio:ColorSpace", colorspace);
    if (ext != ".png") spec.attribute("compression", "zip");
    if (bits == 8) {
        std::vector<unsigned char> px(values.size());
        for (size_t i = 0; i < px.size(); ++i) px[i] = (unsigned char)std::lround(q(values[i]) * 255.0f);
        writeWithOiio(path, spec, OIIO::TypeDesc::UINT8, px.data());
    } else {
        std::vector<unsigned short> px(values.size());
        for (size_t i = 0; i < px.size(); ++i) px[i] = (unsigned short)std::lround(double(q(values[i])) * 65535.0);
        writeWithOiio(path, spec, OIIO::TypeDesc::UINT16, px.data());
    }
}

void writeDisplayImage(const std::string& path, const ImageRGB& img, const DisplayOptions& opt, int bits)
{
    if (bits != 8 && bits != 16) throw InputError(path + ": bit depth must be 8 or 16, got " + std::to_string(bits));
    ImageRGB display = img;
    applyDisplayTransform(display, opt);
    writeQuantized(path, img.width, img.height, 3, display.rgb, bits, opt.display);
}

} // namespace galaxy
