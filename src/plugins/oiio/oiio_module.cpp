// The OpenImageIO module (src/galaxy/image/oiio_module.h says why it is one): the only code that links
// OpenImageIO. No exceptions leave it; each entry point returns "" or the error message.
#include "galaxy/image/oiio_module.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <OpenImageIO/filesystem.h>

#include <exception>
#include <filesystem>
#include <memory>

namespace {

using galaxy::oiio::Picture;

std::string readPicture(const std::string& path, bool pixels, Picture& out)
try {
    // OpenImageIO 2.4 takes what follows a '?' in a file name for REST-style options ("a.exr?subimage=1") even when
    // the file exists, and refuses "M51 (crop?).png" as a "malformed filename". Such a file is read through an IOProxy
    // on it, under a stand-in name with its extension (the format is told from that).
    std::unique_ptr<OIIO::Filesystem::IOFile> proxy; // outlives `in`, which reads through it
    std::string name = path;
    if (path.find('?') != std::string::npos) {
        const std::string ext = std::filesystem::path(path).extension().string();
        if (ext.find('?') != std::string::npos)
            return "cannot open image: its extension has a '?' (OpenImageIO reads what follows one as options): rename the file";
        proxy = std::make_unique<OIIO::Filesystem::IOFile>(path, OIIO::Filesystem::IOProxy::Read);
        if (!proxy->handle()) return "cannot open image: cannot open the file for reading";
        name = "image" + ext;
    }
    auto in = OIIO::ImageInput::open(name, nullptr, proxy.get());
    if (!in) return "cannot open image: " + OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    out.width = spec.width, out.height = spec.height, out.depth = spec.depth, out.channels = spec.nchannels;
    out.integer = !spec.format.is_floating_point();
    out.format = in->format_name();
    if (!pixels) return {};
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) return "image has no pixels";
    out.pixels.assign(size_t(spec.width) * spec.height * std::max(1, spec.depth) * spec.nchannels, 0.0f);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, out.pixels.data()))
        return "cannot read pixels: " + in->geterror();
    if (in->has_error()) return "damaged or truncated image: " + in->geterror();
    return {};
} catch (const std::exception& e) {
    return std::string("cannot read: ") + e.what();
}

std::string writePicture(const std::string& path, int width, int height, int channels, int bits, const void* data,
                         const std::string& colorspace, bool alpha, bool zip)
try {
    const OIIO::TypeDesc type = bits == 8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16;
    OIIO::ImageSpec spec(width, height, channels, type);
    if (alpha) spec.alpha_channel = 3;
    spec.attribute("oiio:ColorSpace", colorspace);
    if (zip) spec.attribute("compression", "zip");
    auto o = OIIO::ImageOutput::create(path);
    if (!o) return "no image writer for this extension: " + OIIO::geterror();
    if (!o->open(path, spec)) return "cannot open for writing: " + o->geterror();
    if (!o->write_image(type, data)) return "cannot write: " + o->geterror();
    if (!o->close()) return "cannot finish writing: " + o->geterror();
    return {};
} catch (const std::exception& e) {
    return std::string("cannot write: ") + e.what();
}

std::string resizePicture(int width, int height, const float* src, int toWidth, int toHeight, float* dst)
try {
    const OIIO::ImageBuf in(OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::FLOAT), const_cast<float*>(src));
    OIIO::ImageBuf out(OIIO::ImageSpec(toWidth, toHeight, 3, OIIO::TypeDesc::FLOAT));
    if (!OIIO::ImageBufAlgo::resize(out, in)) return "cannot resize: " + out.geterror();
    out.get_pixels(OIIO::ROI(0, toWidth, 0, toHeight, 0, 1, 0, 3), OIIO::TypeDesc::FLOAT, dst);
    return {};
} catch (const std::exception& e) {
    return std::string("cannot resize: ") + e.what();
}

const galaxy::oiio::Api kApi{galaxy::oiio::kAbi, readPicture, writePicture, resizePicture};

} // namespace

extern "C" __attribute__((visibility("default"))) const galaxy::oiio::Api* galaxyvdb_oiio_api() { return &kApi; }
