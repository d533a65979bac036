// Grading (galaxyvdb grade's library side): OCIO displays, views and looks of the shipped config
// through writeDisplayImage, checked against the transfer functions and matrices computed here.
#include "galaxy/core/error.h"
#include "galaxy/image/image_io.h"
#include "galaxy/image/movie.h"

#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>

using namespace galaxy;

namespace {
double srgbEncode(double y) { return y <= 0.0031308 ? 12.92 * y : 1.055 * std::pow(y, 1.0 / 2.4) - 0.055; }

DisplayOptions opts(const std::string& display, const std::string& view, const std::string& look = "")
{
    DisplayOptions d;
    d.config = GALAXYVDB_OCIO_CONFIG_FILE;
    d.display = display;
    d.view = view;
    d.look = look;
    return d;
}
// One row of grey levels (R = G = B = v).
ImageRGB greys(const std::vector<float>& v)
{
    ImageRGB img(int(v.size()), 1);
    for (size_t i = 0; i < v.size(); ++i) img.pixel(int(i), 0)[0] = img.pixel(int(i), 0)[1] = img.pixel(int(i), 0)[2] = v[i];
    return img;
}
// Reads back a display-referred file as floats in [0, 1].
std::vector<float> readBack(const std::string& f, int* bits = nullptr)
{
    auto in = OIIO::ImageInput::open(f);
    EXPECT_TRUE(in) << f;
    if (!in) return {};
    const OIIO::ImageSpec& s = in->spec();
    if (bits) *bits = int(s.format.size() * 8);
    std::vector<float> px(size_t(s.width) * s.height * s.nchannels);
    in->read_image(0, 0, 0, -1, OIIO::TypeDesc::FLOAT, px.data());
    return px;
}
std::string bytes(const std::string& f)
{
    std::ifstream in(f, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}
} // namespace

TEST(Grade, StandardViewGivesTheSrgbValuesIn8And16Bits)
{
    const std::string dir = test::scratchDir("grade_known");
    const ImageRGB img = greys({0.0f, 0.18f, 1.0f, 0.5f});
    for (int bits : {8, 16}) {
        const std::string f = dir + "/g" + std::to_string(bits) + ".png";
        writeDisplayImage(f, img, opts("sRGB", "Standard"), bits);
        int got = 0;
        const std::vector<float> px = readBack(f, &got);
        EXPECT_EQ(got, bits);
        const double q = 0.5 / ((1 << bits) - 1) + 1e-6; // half a quantisation step
        ASSERT_EQ(px.size(), 12u);
        EXPECT_EQ(px[0], 0.0f);
        EXPECT_NEAR(px[3], 0.4614, q + 5e-5);        // the published value, 4 digits
        EXPECT_NEAR(px[3], srgbEncode(0.18), q);
        EXPECT_EQ(px[6], 1.0f);
        EXPECT_NEAR(px[9], srgbEncode(0.5), q);
    }
}

TEST(Grade, TiffSixteenBitsMatchesThePng)
{
    const std::string dir = test::scratchDir("grade_tif");
    const ImageRGB img = greys({0.0f, 0.02f, 0.18f, 0.7f, 1.0f});
    writeDisplayImage(dir + "/a.tif", img, opts("sRGB", "Standard"), 16);
    writeDisplayImage(dir + "/a.png", img, opts("sRGB", "Standard"), 16);
    EXPECT_EQ(readBack(dir + "/a.tif"), readBack(dir + "/a.png"));
    EXPECT_THROW(writeDisplayImage(dir + "/a.jpg", img, opts("sRGB", "Standard"), 8), InputError);
    EXPECT_THROW(writeDisplayImage(dir + "/b.png", img, opts("sRGB", "Standard"), 12), InputError);
}

TEST(Grade, DisplayP3ConvertsThePrimaries)
{
    // Linear Rec.709 red in P3-D65 (matrix from the primaries' chromaticities), sRGB transfer.
    const std::string dir = test::scratchDir("grade_p3");
    ImageRGB img(2, 1);
    img.pixel(0, 0)[0] = 1.0f;                                  // pure red
    img.pixel(1, 0)[0] = img.pixel(1, 0)[1] = img.pixel(1, 0)[2] = 1.0f; // white stays white
    writeDisplayImage(dir + "/p3.png", img, opts("Display P3", "Standard"), 16);
    const std::vector<float> px = readBack(dir + "/p3.png");
    const double q = 0.5 / 65535 + 1e-5;
    EXPECT_NEAR(px[0], srgbEncode(0.8224619687), q);
    EXPECT_NEAR(px[1], srgbEncode(0.0331941989), q);
    EXPECT_NEAR(px[2], srgbEncode(0.0170826307), q);
    for (int c = 3; c < 6; ++c) EXPECT_NEAR(px[c], 1.0, q);
}

TEST(Grade, FilmicKeepsMiddleGreyAndRollsOffHighlights)
{
    const std::string dir = test::scratchDir("grade_filmic");
    const std::vector<float> in = {0.0f, 0.01f, 0.18f, 1.0f, 2.0f, 4.0f, 8.0f, 16.0f, 1000.0f};
    writeDisplayImage(dir + "/f.png", greys(in), opts("sRGB", "Filmic"), 16);
    const std::vector<float> px = readBack(dir + "/f.png");
    EXPECT_EQ(px[0], 0.0f);
    EXPECT_NEAR(px[3 * 2], 0.4614, 2e-3); // middle grey as in Standard
    for (size_t i = 1; i < in.size(); ++i) EXPECT_GT(px[3 * i], px[3 * (i - 1)] - 1e-6) << i; // monotone
    EXPECT_LT(px[3 * 3], 0.95); // 1.0 is not clipped (Standard would give 1)
    EXPECT_LT(px[3 * 5], 1.0);  // nor is 4.0
    EXPECT_EQ(px[3 * 8], 1.0f); // far above the shoulder: white
}

TEST(Grade, ContrastLooksPivotOnMiddleGrey)
{
    // High Contrast: y = 0.18 (x / 0.18)^1.25 in scene-linear, then Standard.
    const std::string dir = test::scratchDir("grade_look");
    writeDisplayImage(dir + "/h.png", greys({0.18f, 0.36f, 0.09f}), opts("sRGB", "Standard", "High Contrast"), 16);
    const std::vector<float> px = readBack(dir + "/h.png");
    const double q = 0.5 / 65535 + 2e-5;
    EXPECT_NEAR(px[0], srgbEncode(0.18), q);
    EXPECT_NEAR(px[3], srgbEncode(0.18 * std::pow(2.0, 1.25)), q);
    EXPECT_NEAR(px[6], srgbEncode(0.18 * std::pow(0.5, 1.25)), q);
}

TEST(Grade, GradingTwiceGivesIdenticalFiles)
{
    const std::string dir = test::scratchDir("grade_twice");
    ImageRGB img(17, 9);
    for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = float(std::fmod(i * 0.37, 3.0));
    for (const char* view : {"Standard", "Filmic"}) {
        writeDisplayImage(dir + "/a.png", img, opts("sRGB", view, "Low Contrast"), 16);
        writeDisplayImage(dir + "/b.png", img, opts("sRGB", view, "Low Contrast"), 16);
        EXPECT_EQ(bytes(dir + "/a.png"), bytes(dir + "/b.png"));
        EXPECT_FALSE(bytes(dir + "/a.png").empty());
    }
}

TEST(Grade, UnknownDisplayViewOrLookListsTheAvailableOnes)
{
    const std::string dir = test::scratchDir("grade_unknown");
    const ImageRGB img = greys({0.5f});
    auto message = [&](const DisplayOptions& d) -> std::string {
        try {
            writeDisplayImage(dir + "/x.png", img, d, 8);
        } catch (const InputError& e) {
            return e.what();
        }
        return "no error";
    };
    EXPECT_NE(message(opts("Rec.2020", "Standard")).find("has no display 'Rec.2020' (available: sRGB, Display P3)"), std::string::npos);
    EXPECT_NE(message(opts("sRGB", "ACES")).find("has no view 'ACES' (available: Standard, Filmic, Raw)"), std::string::npos);
    EXPECT_NE(message(opts("sRGB", "Standard", "Punchy")).find("has no look 'Punchy' (available: High Contrast, Low Contrast)"),
              std::string::npos);
    EXPECT_FALSE(std::ifstream(dir + "/x.png").good()); // nothing written
}

TEST(Movie, MissingFfmpegIsAClearError)
{
    const std::string dir = test::scratchDir("movie_missing");
    ::setenv("GALAXYVDB_FFMPEG", (dir + "/no-ffmpeg").c_str(), 1);
    EXPECT_EQ(ffmpegPath(), "");
    try {
        encodeMovie({dir + "/a.png"}, 24.0, dir + "/m.mp4");
        ADD_FAILURE();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("Debian package ffmpeg"), std::string::npos) << e.what();
    }
    ::unsetenv("GALAXYVDB_FFMPEG");
    EXPECT_FALSE(std::ifstream(dir + "/m.mp4").good());
}
