// EXR files and the OpenColorIO display path.
#include "galaxy/core/error.h"
#include "galaxy/image/image_io.h"
#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>

using namespace galaxy;

TEST(Exr, FloatRoundTripIsExactAndKeepsAttributes)
{
    const std::string dir = test::scratchDir("exr_float");
    ImageRGB img(7, 5);
    for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = 0.001f * float(i * i) + 1e-7f;
    writeExr(dir + "/a.exr", img, false, {{"camera", "ortho 7x5"}});
    ImageAttributes attrs;
    const ImageRGB r = readExr(dir + "/a.exr", &attrs);
    EXPECT_EQ(r.rgb, img.rgb);
    EXPECT_EQ(attrs.at("camera"), "ortho 7x5");
}

TEST(Exr, HalfClampsInsteadOfOverflowing)
{
    const std::string dir = test::scratchDir("exr_half");
    ImageRGB img(2, 1);
    img.rgb = {1e6f, 0.5f, 1.0f / 3.0f, 0.0f, 2.0f, 70000.0f};
    writeExr(dir + "/h.exr", img, true);
    const ImageRGB r = readExr(dir + "/h.exr");
    EXPECT_EQ(r.rgb[0], 65504.0f);
    EXPECT_EQ(r.rgb[1], 0.5f);
    EXPECT_NEAR(r.rgb[2], 1.0f / 3.0f, 2e-4);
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
    img.rgb = {0.18f, 0.18f, 0.18f, 0.0f, 0.0f, 0.0f, 1.0f, 1.0f, 1.0f};
    DisplayOptions d;
    d.config = GALAXYVDB_OCIO_CONFIG_FILE;
    applyDisplayTransform(img, d);
    EXPECT_NEAR(img.rgb[0], 0.4614f, 1e-4);
    EXPECT_NEAR(img.rgb[3], 0.0f, 1e-6);
    EXPECT_NEAR(img.rgb[6], 1.0f, 1e-5);
}

TEST(Ocio, ExposureIsAppliedInSceneLinear)
{
    ImageRGB img(1, 1);
    img.rgb = {0.09f, 0.09f, 0.09f};
    DisplayOptions d;
    d.config = GALAXYVDB_OCIO_CONFIG_FILE;
    d.exposure_stops = 1.0;
    applyDisplayTransform(img, d);
    EXPECT_NEAR(img.rgb[0], 0.4614f, 1e-4);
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
    d.view = "ACES"; // (the config gained a Filmic view and a Display P3 display in issue 5)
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
    img.rgb = {0.18f, 0.18f, 0.18f, 4.0f, 0.0f, 1.0f};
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
    for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = 2.0f;
    EXPECT_NEAR(autoExposureStops(img), std::log2(0.4), 1e-9);
    EXPECT_EQ(autoExposureStops(ImageRGB(4, 4)), 0.0);
}
