// EXR files and the OpenColorIO display path.
#include "galaxy/core/error.h"
#include "galaxy/image/image_io.h"
#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace galaxy;

TEST(Exr, FloatRoundTripIsExactAndKeepsAttributes)
{
    const std::string dir = test::scratchDir("exr_float");
    ImageRGB img(7, 5);
    for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = 0.001f * float(i * i) + 1e-7f;
    writeExr(dir + "/a.exr", img, false, {{"camera", "ortho 7x5"}});
    ImageAttributes attrs;
    const ImageRGB r = readExr(dir + "/a.exr", &attrs);
    EXPECT_EQ(r.data, img.data);
    EXPECT_EQ(attrs.at("camera"), "ortho 7x5");
}

namespace {
// An EXR written by OpenImageIO (a second implementation: galaxyvdb writes and reads EXR with OpenEXR itself).
void writeWithOpenImageIo(const std::string& path, OIIO::ImageSpec spec, const std::vector<float>& pixels)
{
    auto o = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(o);
    ASSERT_TRUE(o->open(path, spec)) << o->geterror();
    ASSERT_TRUE(o->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << o->geterror();
    ASSERT_TRUE(o->close());
}
} // namespace

TEST(Exr, ReadsTheLayoutsOtherWritersUse)
{
    // Half RGBA with a data window away from the origin, tiled (as Blender and oiiotool write them), and a layered
    // file (ViewLayer.Combined.*): readExr gives the R, G, B pixels of the data window, row 0 first.
    const std::string dir = test::scratchDir("exr_layouts");
    const int w = 5, h = 3;
    std::vector<float> rgba(size_t(w) * h * 4);
    for (size_t i = 0; i < rgba.size(); ++i) rgba[i] = 0.25f * float(i % 17) + float(i / 4) * 0.5f; // exact in half
    for (const bool layered : {false, true}) {
        OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::HALF);
        spec.x = 3, spec.y = -2;
        spec.full_x = 0, spec.full_y = 0, spec.full_width = 10, spec.full_height = 4;
        if (layered) {
            spec.channelnames = {"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B", "ViewLayer.Combined.A"};
        } else {
            spec.tile_width = spec.tile_height = 16;
        }
        const std::string path = dir + (layered ? "/layered.exr" : "/rgba.exr");
        writeWithOpenImageIo(path, spec, rgba);
        const ImageRGB r = readExr(path);
        ASSERT_EQ(r.width, w);
        ASSERT_EQ(r.height, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 3; ++c)
                    ASSERT_EQ(r.pixel(x, y)[c], rgba[(size_t(y) * w + x) * 4 + c]) << x << " " << y << " " << c << " layered " << layered;
    }
}

TEST(Exr, AnImageWithoutRgbIsRefusedNamingItsChannels)
{
    const std::string dir = test::scratchDir("exr_grey");
    OIIO::ImageSpec spec(2, 2, 1, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"Y"};
    writeWithOpenImageIo(dir + "/y.exr", spec, std::vector<float>(4, 0.5f));
    try {
        readExr(dir + "/y.exr");
        FAIL() << "a luminance-only EXR was read as RGB";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("found the channel(s) Y"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("y.exr"), std::string::npos) << e.what();
    }
}

TEST(Exr, ASmallFileDeclaringAHugeImageIsRefusedBeforeAllocating)
{
    // A 1 x 2 pixel file whose header declares a 2147483647 x 2 data window (51 GB of floats): refused with the size
    // before anything is allocated, not a crash. OpenEXR refuses such a window itself; behind it readExr refuses more
    // than 2^31 pixels, and an image that does not fit the memory available.
    // The file is written by OpenEXR itself, then the data window's xMax is rewritten (its one block of scanlines
    // stays valid, so OpenEXR opens it).
    const std::string dir = test::scratchDir("exr_huge");
    writeExr(dir + "/h.exr", ImageRGB(1, 2), false);
    std::string bytes;
    {
        std::ifstream f(dir + "/h.exr", std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(f), {});
    }
    const std::string key = std::string("dataWindow") + '\0' + "box2i" + '\0';
    const size_t at = bytes.find(key);
    ASSERT_NE(at, std::string::npos);
    const size_t box = at + key.size() + 4; // after the attribute's size: xMin, yMin, xMax, yMax
    const std::int32_t huge = 2147483646; // xMax: width 2^31 - 1
    std::memcpy(&bytes[box + 8], &huge, 4);
    {
        std::ofstream f(dir + "/h.exr", std::ios::binary);
        f.write(bytes.data(), std::streamsize(bytes.size()));
    }
    try {
        readExr(dir + "/h.exr");
        FAIL() << "a 2^31 x 2 image was read";
    } catch (const IoError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("h.exr"), std::string::npos) << m;
        EXPECT_NE(m.find("data window"), std::string::npos) << m; // OpenEXR's own check, or ours behind it
    }
}

TEST(Exr, HalfClampsInsteadOfOverflowing)
{
    const std::string dir = test::scratchDir("exr_half");
    ImageRGB img(2, 1);
    img.data = {1e6f, 0.5f, 1.0f / 3.0f, 0.0f, 2.0f, 70000.0f};
    writeExr(dir + "/h.exr", img, true);
    const ImageRGB r = readExr(dir + "/h.exr");
    EXPECT_EQ(r.data[0], 65504.0f);
    EXPECT_EQ(r.data[1], 0.5f);
    EXPECT_NEAR(r.data[2], 1.0f / 3.0f, 2e-4);
}

TEST(Exr, FailedWriteLeavesNothing)
{
    const std::string dir = test::scratchDir("exr_fail");
    EXPECT_THROW(writeExr(dir + "/missing/a.exr", ImageRGB(2, 2), false), IoError);
    EXPECT_THROW(writeExr(dir + "/a.unknownext", ImageRGB(2, 2), false), IoError);
    EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(Ocio, StandardViewHitsTheSrgbReferenceValues)
{
    ImageRGB img(3, 1);
    img.data = {0.18f, 0.18f, 0.18f, 0.0f, 0.0f, 0.0f, 1.0f, 1.0f, 1.0f};
    DisplayOptions d;
    d.config = GALAXYVDB_OCIO_CONFIG_FILE;
    applyDisplayTransform(img, d);
    EXPECT_NEAR(img.data[0], 0.4614f, 1e-4);
    EXPECT_NEAR(img.data[3], 0.0f, 1e-6);
    EXPECT_NEAR(img.data[6], 1.0f, 1e-5);
}

TEST(Ocio, ExposureIsAppliedInSceneLinear)
{
    ImageRGB img(1, 1);
    img.data = {0.09f, 0.09f, 0.09f};
    DisplayOptions d;
    d.config = GALAXYVDB_OCIO_CONFIG_FILE;
    d.exposure_stops = 1.0;
    applyDisplayTransform(img, d);
    EXPECT_NEAR(img.data[0], 0.4614f, 1e-4);
}

TEST(Ocio, UnknownDisplayOrViewListsTheAvailableOnes)
{
    ImageRGB img(1, 1);
    DisplayOptions d;
    d.config = GALAXYVDB_OCIO_CONFIG_FILE;
    d.display = "Dome";
    try {
        applyDisplayTransform(img, d);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("no display 'Dome' (available: sRGB, Display P3)"), std::string::npos) << e.what();
    }
    d.display = "sRGB";
    d.view = "ACES"; // (the config has a Filmic view and a Display P3 display too)
    try {
        applyDisplayTransform(img, d);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("(available: Standard, Filmic, Raw)"), std::string::npos) << e.what();
    }
}

TEST(Ocio, PngIsEightBitDisplayReferred)
{
    const std::string dir = test::scratchDir("png");
    ImageRGB img(2, 1);
    img.data = {0.18f, 0.18f, 0.18f, 4.0f, 0.0f, 1.0f};
    DisplayOptions d;
    d.config = GALAXYVDB_OCIO_CONFIG_FILE;
    writeDisplayPng(dir + "/a.png", img, d);
    auto in = OIIO::ImageInput::open(dir + "/a.png");
    ASSERT_TRUE(in);
    std::vector<unsigned char> px(6);
    in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data());
    EXPECT_EQ(px[0], 118); // round(0.4614 * 255)
    EXPECT_EQ(px[3], 255);
    EXPECT_EQ(px[4], 0);
}

TEST(Ocio, AutoExposureMapsTheBrightPercentileToPointEight)
{
    ImageRGB img(100, 10);
    for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = 2.0f;
    EXPECT_NEAR(autoExposureStops(img), std::log2(0.4), 1e-9);
    EXPECT_EQ(autoExposureStops(ImageRGB(4, 4)), 0.0);
}

namespace {
// RGB -> XYZ of primaries and white given as x, y (red, green, blue, white), white scaled to Y = 1.
glm::dmat3 rgbToXyz(const double c[8])
{
    glm::dmat3 m;
    for (int i = 0; i < 3; ++i) m[i] = glm::dvec3(c[2 * i] / c[2 * i + 1], 1.0, (1.0 - c[2 * i] - c[2 * i + 1]) / c[2 * i + 1]);
    const glm::dvec3 w(c[6] / c[7], 1.0, (1.0 - c[6] - c[7]) / c[7]);
    const glm::dvec3 s = glm::inverse(m) * w;
    for (int i = 0; i < 3; ++i) m[i] *= s[i];
    return m;
}
double srgbDecode(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }
} // namespace

// The EXR's chromaticities are the primaries the config's own conversions are built on: the Rec.709 -> P3-D65
// matrix computed from them and P3's published chromaticities (SMPTE EG 432-1) is what the config's
// Display P3 / Standard transform does (its sRGB encoding undone).
TEST(Exr, ChromaticitiesAreTheScenelinearSpaceOfTheConfig)
{
    const std::string dir = test::scratchDir("exr_chroma");
    writeExr(dir + "/c.exr", ImageRGB(2, 2), false);
    auto in = OIIO::ImageInput::open(dir + "/c.exr");
    ASSERT_TRUE(in);
    const OIIO::ParamValue* p = in->spec().find_attribute("chromaticities", OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, 8));
    ASSERT_NE(p, nullptr);
    double c[8];
    for (int i = 0; i < 8; ++i) c[i] = static_cast<const float*>(p->data())[i];
    for (int i = 0; i < 8; ++i) EXPECT_EQ(float(c[i]), kSceneLinearChromaticities[i]);
    EXPECT_NEAR(c[6], 0.3127, 1e-6); // D65
    EXPECT_NEAR(c[7], 0.3290, 1e-6);

    const double p3[8] = {0.680, 0.320, 0.265, 0.690, 0.150, 0.060, 0.3127, 0.3290};
    const glm::dmat3 toP3 = glm::inverse(rgbToXyz(p3)) * rgbToXyz(c);
    DisplayOptions d;
    d.config = GALAXYVDB_OCIO_CONFIG_FILE;
    d.display = "Display P3";
    ImageRGB img(3, 1);
    for (int i = 0; i < 3; ++i) img.pixel(i, 0)[i] = 0.5f;
    applyDisplayTransform(img, d);
    for (int i = 0; i < 3; ++i)
        for (int ch = 0; ch < 3; ++ch)
            EXPECT_NEAR(srgbDecode(img.pixel(i, 0)[ch]) / 0.5, toP3[i][ch], 2e-4) << "input " << i << " channel " << ch;
}

TEST(Exr, FramesPerSecondIsWrittenAsTheStandardRationalAndReadBack)
{
    const std::string dir = test::scratchDir("exr_fps");
    writeExr(dir + "/none.exr", ImageRGB(2, 2), false);
    EXPECT_EQ(exrFramesPerSecond(dir + "/none.exr"), 0.0);
    for (const double fps : {24.0, 30000.0 / 1001.0, 12.5, 0.15}) {
        writeExr(dir + "/f.exr", ImageRGB(2, 2), false, {}, false, fps);
        EXPECT_NEAR(exrFramesPerSecond(dir + "/f.exr"), fps, 1e-9 * fps);
        auto in = OIIO::ImageInput::open(dir + "/f.exr");
        const OIIO::ParamValue* r = in->spec().find_attribute("FramesPerSecond", OIIO::TypeRational);
        ASSERT_NE(r, nullptr) << fps;
        const int* q = static_cast<const int*>(r->data());
        EXPECT_NEAR(double(q[0]) / q[1], fps, 1e-3 * fps) << q[0] << "/" << q[1];
    }
}
