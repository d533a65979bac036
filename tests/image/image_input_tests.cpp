// Reading observed images: FITS through cfitsio, PNG/EXR through OpenImageIO, linearised by OpenColorIO.
#include "galaxy/core/error.h"
#include "galaxy/image/image_input.h"
#include "galaxy/image/image_io.h"
#include "test_fits.h"
#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <fitsio.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>

using namespace galaxy;

namespace {

// sRGB decoding (IEC 61966-2-1), the independent truth for the OCIO conversion
double srgbToLinear(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

// A minimal PNG writer for an 8-bit palette image: stored (uncompressed) deflate blocks, CRC-32, Adler-32
uint32_t crc32(const std::string& s)
{
    uint32_t c = 0xffffffffu;
    for (unsigned char b : s) {
        c ^= b;
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return ~c;
}
std::string be32(uint32_t v) { return {char(v >> 24), char(v >> 16), char(v >> 8), char(v)}; }
std::string chunk(const std::string& type, const std::string& data) { return be32(uint32_t(data.size())) + type + data + be32(crc32(type + data)); }

void writePalettePng(const std::string& path, int w, int h, const std::vector<std::array<uint8_t, 3>>& palette, const std::vector<uint8_t>& index)
{
    std::string raw;
    for (int y = 0; y < h; ++y) {
        raw += char(0); // filter: none
        for (int x = 0; x < w; ++x) raw += char(index[size_t(y) * w + x]);
    }
    uint32_t a = 1, b = 0;
    for (unsigned char c : raw) a = (a + c) % 65521, b = (b + a) % 65521;
    std::string z = {char(0x78), char(0x01), char(1), char(raw.size() & 0xff), char(raw.size() >> 8), char(~raw.size() & 0xff),
                     char((~raw.size() >> 8) & 0xff)};
    z += raw + be32((b << 16) | a);
    std::string plte;
    for (const auto& p : palette) plte += std::string{char(p[0]), char(p[1]), char(p[2])};
    const std::string ihdr = be32(w) + be32(h) + std::string{char(8), char(3), char(0), char(0), char(0)};
    std::ofstream f(path, std::ios::binary);
    f << std::string("\x89PNG\r\n\x1a\n", 8) << chunk("IHDR", ihdr) << chunk("PLTE", plte) << chunk("IDAT", z) << chunk("IEND", "");
}

void writePng8(const std::string& path, int w, int h, int nc, const std::vector<uint8_t>& px)
{
    auto o = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(o);
    ASSERT_TRUE(o->open(path, OIIO::ImageSpec(w, h, nc, OIIO::TypeDesc::UINT8)));
    ASSERT_TRUE(o->write_image(OIIO::TypeDesc::UINT8, px.data()));
    o->close();
}

} // namespace

TEST(Fits, EightBitValuesAndRowFlip)
{
    const std::string p = test::scratchDir("fits8") + "/a.fits";
    // Stored row 0 (FITS y = 1) is the bottom of the image
    test::writeFits<uint8_t>(p, BYTE_IMG, TBYTE, 3, 2, {1, 2, 3, 250, 251, 252});
    const Band b = readBand(p);
    ASSERT_EQ(b.width, 3);
    ASSERT_EQ(b.height, 2);
    ASSERT_EQ(b.channels, 1);
    EXPECT_EQ(b.colorspace, "linear");
    EXPECT_EQ(b.at(0, 0), 250.0f); // top row = last stored row
    EXPECT_EQ(b.at(2, 0), 252.0f);
    EXPECT_EQ(b.at(0, 1), 1.0f);
    EXPECT_EQ(b.at(2, 1), 3.0f);
}

TEST(Fits, SixteenBitUnsignedViaBzero)
{
    const std::string p = test::scratchDir("fits16") + "/u.fits";
    // Unsigned 16-bit: BITPIX 16 with BZERO 32768, stored value = value - 32768
    test::writeFits<int16_t>(p, SHORT_IMG, TSHORT, 2, 1, {int16_t(-32768), int16_t(32767)}, [](fitsfile* f, int* st) {
        double bzero = 32768.0, bscale = 1.0;
        fits_write_key(f, TDOUBLE, "BZERO", &bzero, "unsigned", st);
        fits_write_key(f, TDOUBLE, "BSCALE", &bscale, "", st);
    });
    const Band b = readBand(p);
    EXPECT_EQ(b.at(0, 0), 0.0f);
    EXPECT_EQ(b.at(1, 0), 65535.0f);
}

TEST(Fits, ThirtyTwoBitIntegerWithBscale)
{
    const std::string p = test::scratchDir("fits32") + "/s.fits";
    test::writeFits<int32_t>(p, LONG_IMG, TINT, 2, 2, {-4, 0, 7, 2000000000}, [](fitsfile* f, int* st) {
        double bzero = 10.0, bscale = 0.5;
        fits_write_key(f, TDOUBLE, "BSCALE", &bscale, "", st);
        fits_write_key(f, TDOUBLE, "BZERO", &bzero, "", st);
    });
    const Band b = readBand(p);
    EXPECT_EQ(b.at(0, 1), 0.5f * -4 + 10); // bottom row
    EXPECT_EQ(b.at(1, 1), 10.0f);
    EXPECT_EQ(b.at(0, 0), 0.5f * 7 + 10);
    EXPECT_FLOAT_EQ(b.at(1, 0), 1e9f + 10);
}

TEST(Fits, FloatNaNIsBlank)
{
    const std::string p = test::scratchDir("fitsf") + "/f.fits";
    const float nan = std::numeric_limits<float>::quiet_NaN();
    test::writeFits<float>(p, FLOAT_IMG, TFLOAT, 3, 1, {-1.5f, nan, 3.25e7f});
    const Band b = readBand(p);
    EXPECT_EQ(b.at(0, 0), -1.5f);
    EXPECT_TRUE(std::isnan(b.at(1, 0)));
    EXPECT_EQ(b.at(2, 0), 3.25e7f);
}

TEST(Fits, IntegerBlankBecomesNaN)
{
    const std::string p = test::scratchDir("fitsblank") + "/b.fits";
    test::writeFits<int16_t>(p, SHORT_IMG, TSHORT, 2, 2, {5, -999, 6, 7}, [](fitsfile* f, int* st) {
        int blank = -999;
        fits_write_key(f, TINT, "BLANK", &blank, "undefined", st);
    });
    const Band b = readBand(p);
    EXPECT_EQ(b.at(0, 1), 5.0f);
    EXPECT_TRUE(std::isnan(b.at(1, 1)));
    EXPECT_EQ(b.at(1, 0), 7.0f);
}

TEST(Fits, FirstImageHduAfterAnEmptyPrimary)
{
    const std::string p = test::scratchDir("fitsext") + "/e.fits";
    fitsfile* f = nullptr;
    int st = 0;
    fits_create_file(&f, p.c_str(), &st);
    fits_create_img(f, BYTE_IMG, 0, nullptr, &st); // data-less primary HDU
    long naxes[2] = {2, 1};
    fits_create_img(f, FLOAT_IMG, 2, naxes, &st);
    float px[2] = {0.25f, 4.0f};
    long first[2] = {1, 1};
    fits_write_pix(f, TFLOAT, first, 2, px, &st);
    fits_close_file(f, &st);
    ASSERT_EQ(st, 0);
    const Band b = readBand(p);
    ASSERT_EQ(b.width, 2);
    EXPECT_EQ(b.at(0, 0), 0.25f);
    EXPECT_EQ(b.at(1, 0), 4.0f);
}

TEST(Fits, ANameWithBracketsAndParenthesesIsTheFileItself)
{
    // cfitsio's extended syntax would read "m51[1]" as HDU 1 of m51 and "(...)" as a template: the file is read as named.
    const std::string dir = test::scratchDir("fitsname");
    test::writeFits<float>(dir + "/plain.fits", FLOAT_IMG, TFLOAT, 2, 1, {0.5f, 3.0f});
    const std::string p = dir + "/m51[1] (cut)+1.fits";
    std::filesystem::rename(dir + "/plain.fits", p);
    const Band b = readBand(p);
    ASSERT_EQ(b.width, 2);
    EXPECT_EQ(b.at(0, 0), 0.5f);
    EXPECT_EQ(b.at(1, 0), 3.0f);
}

TEST(Fits, AFileWithoutAnImageIsAnIoErrorSayingSo)
{
    const std::string p = test::scratchDir("fitsnoimage") + "/header.fits";
    fitsfile* f = nullptr;
    int st = 0;
    fits_create_file(&f, p.c_str(), &st);
    fits_create_img(f, BYTE_IMG, 0, nullptr, &st); // a primary HDU without data, and nothing after it
    fits_close_file(f, &st);
    ASSERT_EQ(st, 0);
    try {
        readBand(p);
        FAIL();
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("header.fits: no image in the FITS file"), std::string::npos) << e.what();
    }
}

TEST(Fits, TruncatedFileIsAnIoErrorNamingIt)
{
    const std::string p = test::scratchDir("fitsbad") + "/cut.fits";
    test::writeFits<float>(p, FLOAT_IMG, TFLOAT, 64, 64, std::vector<float>(64 * 64, 1.0f));
    std::filesystem::resize_file(p, 3000); // header intact, pixels missing
    try {
        readBand(p);
        FAIL();
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("cut.fits"), std::string::npos) << e.what();
    }
}

namespace {

// The pixel scale readBand finds in a 2x2 float FITS image whose header gets `keys`
double fitsPixelScale(const std::string& name, const std::function<void(fitsfile*, int*)>& keys)
{
    // One folder per case: ctest -j runs the cases as parallel processes, and scratchDir empties its folder.
    const std::string p = test::scratchDir("fitswcs_" + name) + "/" + name + ".fits";
    test::writeFits<float>(p, FLOAT_IMG, TFLOAT, 2, 2, {1, 2, 3, 4}, keys);
    return readBand(p).pixel_scale_arcsec;
}

void writeDouble(fitsfile* f, const char* key, double v, int* st) { fits_write_key(f, TDOUBLE, key, &v, "", st); }
void writeText(fitsfile* f, const char* key, const char* v, int* st) { fits_write_key(f, TSTRING, key, (void*)v, "", st); }

} // namespace

TEST(Fits, CdeltGivesArcsecPerPixel)
{
    const double scale = fitsPixelScale("cdelt", [](fitsfile* f, int* st) {
        writeDouble(f, "CDELT1", -1e-4, st); // RA increases to the left
        writeDouble(f, "CDELT2", 1e-4, st);
        writeText(f, "CUNIT1", "deg", st);
        writeText(f, "CUNIT2", "deg", st);
    });
    EXPECT_NEAR(scale, 0.36, 0.36e-9);
}

TEST(Fits, RotatedCdMatrixGivesArcsecPerPixel)
{
    const double scale = fitsPixelScale("cd", [](fitsfile* f, int* st) {
        const double s = 0.5 / 3600, t = 30 * std::numbers::pi / 180;
        writeDouble(f, "CD1_1", -s * std::cos(t), st);
        writeDouble(f, "CD1_2", s * std::sin(t), st);
        writeDouble(f, "CD2_1", s * std::sin(t), st);
        writeDouble(f, "CD2_2", s * std::cos(t), st);
    });
    EXPECT_NEAR(scale, 0.5, 0.5e-9);
}

TEST(Fits, PcMatrixDeterminantScalesCdelt)
{
    const double scale = fitsPixelScale("pc", [](fitsfile* f, int* st) {
        writeDouble(f, "CDELT1", 1e-4, st);
        writeDouble(f, "CDELT2", 1e-4, st);
        writeDouble(f, "PC1_1", 2.0, st); // det PC = 2 * 3 - 1 * 2 = 4: pixels twice as wide each way
        writeDouble(f, "PC1_2", 1.0, st);
        writeDouble(f, "PC2_1", 2.0, st);
        writeDouble(f, "PC2_2", 3.0, st);
    });
    EXPECT_NEAR(scale, 0.72, 0.72e-9);
}

TEST(Fits, DegreeUnitIsCaseInsensitive)
{
    const double scale = fitsPixelScale("deg", [](fitsfile* f, int* st) {
        writeDouble(f, "CDELT1", 1e-4, st);
        writeDouble(f, "CDELT2", 1e-4, st);
        writeText(f, "CUNIT1", "DEG", st);
        writeText(f, "CUNIT2", "Deg", st);
    });
    EXPECT_NEAR(scale, 0.36, 0.36e-9);
}

TEST(Fits, NoWcsGivesUnknownPixelScale)
{
    EXPECT_EQ(fitsPixelScale("nowcs", {}), 0.0);
}

// CDELT1 = 'abc': cfitsio pushes conversion messages when it reads that as a number
void writeTextCdelt(fitsfile* f, int* st)
{
    writeText(f, "CDELT1", "abc", st);
    writeDouble(f, "CDELT2", 1e-4, st);
}

TEST(Fits, NonNumericCdeltGivesUnknownPixelScale)
{
    EXPECT_EQ(fitsPixelScale("cdelttext", writeTextCdelt), 0.0);
}

TEST(Fits, UnreadableWcsKeywordsLeaveNoCfitsioMessages)
{
    fits_clear_errmsg();
    fitsPixelScale("cdeltstack", writeTextCdelt);
    char line[FLEN_ERRMSG] = {0};
    EXPECT_EQ(fits_read_errmsg(line), 0) << line;
}

TEST(Fits, ZeroCdeltGivesUnknownPixelScale)
{
    const double scale = fitsPixelScale("cdelt0", [](fitsfile* f, int* st) {
        writeDouble(f, "CDELT1", 0.0, st);
        writeDouble(f, "CDELT2", 1e-4, st);
    });
    EXPECT_EQ(scale, 0.0);
}

TEST(Fits, UnitOtherThanDegreesGivesUnknownPixelScale)
{
    const double scale = fitsPixelScale("arcsec", [](fitsfile* f, int* st) {
        writeDouble(f, "CDELT1", 0.36, st);
        writeDouble(f, "CDELT2", 0.36, st);
        writeText(f, "CUNIT1", "arcsec", st);
    });
    EXPECT_EQ(scale, 0.0);
}

TEST(Png, Srgb118LinearisesToEighteenPercent)
{
    const std::string p = test::scratchDir("png118") + "/g.png";
    writePng8(p, 2, 1, 3, {118, 118, 118, 255, 0, 255});
    const Band b = readBand(p);
    EXPECT_EQ(b.colorspace, "srgb_display");
    EXPECT_NEAR(b.at(0, 0, 0), 0.1812f, 1e-3);
    EXPECT_NEAR(b.at(0, 0, 0), srgbToLinear(118.0 / 255.0), 1e-4);
    EXPECT_NEAR(b.at(1, 0, 0), 1.0f, 1e-5);
    EXPECT_NEAR(b.at(1, 0, 1), 0.0f, 1e-6);
    EXPECT_EQ(b.saturated, 1u); // the pixel with a channel at 255
}

TEST(Png, ANameWithAQuestionMarkIsTheFileItself)
{
    // OpenImageIO 2.4 reads "a?b=c.png" as the file "a" with the option b=c.png, and "q?.png" as malformed.
    const std::string dir = test::scratchDir("pngname");
    writePng8(dir + "/plain.png", 2, 1, 1, {51, 204});
    const Band want = readBand(dir + "/plain.png");
    for (const char* name : {"a?b=c.png", "q?.png", "M51 #1?.png"}) {
        std::filesystem::copy_file(dir + "/plain.png", dir + "/" + name);
        const Band b = readBand(dir + "/" + name);
        ASSERT_EQ(b.width, 2) << name;
        EXPECT_EQ(b.data, want.data) << name;
        EXPECT_EQ(b.colorspace, want.colorspace) << name;
    }
}

TEST(Png, PixelScaleIsUnknown)
{
    const std::string p = test::scratchDir("pngscale") + "/g.png";
    writePng8(p, 1, 1, 1, {51});
    EXPECT_EQ(readBand(p).pixel_scale_arcsec, 0.0);
}

TEST(Png, PaletteImageReadsAsRgb)
{
    const std::string p = test::scratchDir("pngpal") + "/pal.png";
    writePalettePng(p, 3, 2, {{118, 0, 255}, {10, 200, 60}}, {0, 1, 0, 1, 1, 0});
    const Band b = readBand(p);
    ASSERT_EQ(b.channels, 3);
    ASSERT_EQ(b.width, 3);
    EXPECT_NEAR(b.at(0, 0, 0), srgbToLinear(118 / 255.0), 1e-4);
    EXPECT_NEAR(b.at(0, 0, 1), 0.0, 1e-6);
    EXPECT_NEAR(b.at(0, 0, 2), 1.0, 1e-5);
    EXPECT_NEAR(b.at(1, 0, 1), srgbToLinear(200 / 255.0), 1e-4);
    EXPECT_NEAR(b.at(2, 1, 2), 1.0, 1e-5);
}

TEST(Png, GreyscaleIsOneBandAndLinearOverrideKeepsCodes)
{
    const std::string p = test::scratchDir("pnggrey") + "/g.png";
    writePng8(p, 2, 1, 1, {51, 204});
    InputOptions o;
    o.colorspace = "linear";
    const Band b = readBand(p, o);
    ASSERT_EQ(b.channels, 1);
    EXPECT_NEAR(b.at(0, 0), 0.2f, 1e-6);
    EXPECT_NEAR(b.at(1, 0), 0.8f, 1e-6);
    EXPECT_EQ(b.colorspace, "linear");
}

TEST(Png, UnknownColourSpaceListsTheConfigsOnes)
{
    const std::string p = test::scratchDir("pngcs") + "/g.png";
    writePng8(p, 1, 1, 1, {51});
    InputOptions o;
    o.colorspace = "ACEScg";
    o.config = GALAXYVDB_OCIO_CONFIG_FILE;
    try {
        readBand(p, o);
        FAIL();
    } catch (const InputError& e) {
        const std::string w = e.what();
        EXPECT_NE(w.find("g.png"), std::string::npos) << w;
        EXPECT_NE(w.find("no colour space 'ACEScg'"), std::string::npos) << w;
        EXPECT_NE(w.find("srgb_display"), std::string::npos) << w;
    }
}

TEST(Exr, LinearValuesAreUnchanged)
{
    const std::string p = test::scratchDir("exrin") + "/l.exr";
    ImageRGB img(2, 2);
    img.data = {0.18f, 2.5f, -0.01f, 100.0f, 0.0f, 1e-4f, 0.5f, 0.25f, 0.125f, 7.0f, 8.0f, 9.0f};
    writeExr(p, img, false);
    const Band b = readBand(p);
    EXPECT_EQ(b.colorspace, "linear");
    ASSERT_EQ(b.channels, 3);
    EXPECT_EQ(b.data, img.data);
    EXPECT_EQ(b.saturated, 0u);
}

TEST(Input, UnreadableAndMissingFilesAreIoErrorsNamingThem)
{
    const std::string dir = test::scratchDir("badin");
    std::ofstream(dir + "/junk.png") << "this is not an image";
    for (const std::string& p : {dir + "/junk.png", dir + "/missing.png", dir + "/missing.fits"}) {
        try {
            readBand(p);
            FAIL() << p;
        } catch (const IoError& e) {
            EXPECT_EQ(e.path(), p);
            EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
        }
    }
}

TEST(Input, BandsOnDifferentGridsAreRefusedNamingBoth)
{
    Band a(10, 8, 1), b(10, 8, 1), c(12, 8, 1);
    a.path = "v.fits";
    b.path = "ir4.fits";
    c.path = "ir8.fits";
    EXPECT_NO_THROW(checkSameGrid({a, b}));
    try {
        checkSameGrid({a, b, c});
        FAIL();
    } catch (const InputError& e) {
        const std::string w = e.what();
        EXPECT_NE(w.find("v.fits is 10x8"), std::string::npos) << w;
        EXPECT_NE(w.find("ir8.fits is 12x8"), std::string::npos) << w;
    }
}

TEST(Input, LuminanceUsesRec709Weights)
{
    Band b(1, 1, 3);
    b.data = {1.0f, 0.0f, 0.0f};
    EXPECT_NEAR(luminance(b).data[0], 0.2126f, 1e-7);
    b.data = {0.5f, 0.5f, 0.5f};
    EXPECT_NEAR(luminance(b).data[0], 0.5f, 1e-6);
}

TEST(Input, LuminanceKeepsThePixelScale)
{
    Band b(1, 1, 3);
    b.pixel_scale_arcsec = 0.492;
    EXPECT_EQ(luminance(b).pixel_scale_arcsec, 0.492);
}

// The header alone gives the size readBand gives (for jobs that plan their memory before reading): grey, RGB, RGBA
// and palette PNGs, a FITS image after an empty primary HDU; a FITS header declaring more than its file holds is
// refused as readBand refuses it.
TEST(ImageShape, TheHeaderGivesTheSizeTheBandHas)
{
    const std::string dir = test::scratchDir("imageshape");
    writePng8(dir + "/grey.png", 3, 2, 1, {1, 2, 3, 4, 5, 6});
    writePng8(dir + "/rgb.png", 2, 3, 3, std::vector<std::uint8_t>(18, 100));
    writePng8(dir + "/rgba.png", 4, 1, 4, std::vector<std::uint8_t>(16, 200));
    writePalettePng(dir + "/pal.png", 3, 2, {{118, 0, 255}, {10, 200, 60}}, {0, 1, 0, 1, 1, 0});
    test::writeFits<float>(dir + "/g.fits", FLOAT_IMG, TFLOAT, 5, 4, std::vector<float>(20, 1.0f));
    for (const char* name : {"grey.png", "rgb.png", "rgba.png", "pal.png", "g.fits"}) {
        const ImageShape s = readImageShape(dir + "/" + name);
        const Band b = readBand(dir + "/" + name);
        EXPECT_EQ(s.width, b.width) << name;
        EXPECT_EQ(s.height, b.height) << name;
        EXPECT_EQ(s.channels, b.channels) << name;
    }
    EXPECT_EQ(readImageShape(dir + "/rgba.png").channels, 3);
    test::writeFits<float>(dir + "/cut.fits", FLOAT_IMG, TFLOAT, 64, 64, std::vector<float>(64 * 64, 1.0f));
    std::filesystem::resize_file(dir + "/cut.fits", 5760); // the header and one block of the 16 KiB declared
    for (const auto& read : {std::function<void()>([&] { readImageShape(dir + "/cut.fits"); }),
                             std::function<void()>([&] { readBand(dir + "/cut.fits"); })}) {
        try {
            read();
            ADD_FAILURE() << "a short FITS file was read";
        } catch (const IoError& e) {
            EXPECT_NE(std::string(e.what()).find("cut.fits: the header declares a 64 x 64 image"), std::string::npos) << e.what();
        }
    }
    EXPECT_THROW(readImageShape(dir + "/none.png"), IoError);
}

// The sky's position angle through a WCS, worked by hand: with north up and east left (CD = diag(-s, s)) the
// picture's up is north (0 deg), its +x west (90 deg, mod 180), its 45 deg diagonal north-west (135); with east to the
// right (the other parity) that diagonal is north-east (45). No WCS: NaN.
TEST(Fits, TheSkyPositionAngleTurnsThroughTheWcs)
{
    const double s = 1e-4, nan = std::numeric_limits<double>::quiet_NaN();
    EXPECT_NEAR(positionAngleEastOfNorth({-s, 0, 0, s}, 90.0), 0.0, 1e-9);
    EXPECT_NEAR(positionAngleEastOfNorth({-s, 0, 0, s}, 0.0), 90.0, 1e-9);
    EXPECT_NEAR(positionAngleEastOfNorth({-s, 0, 0, s}, 45.0), 135.0, 1e-9);
    EXPECT_NEAR(positionAngleEastOfNorth({s, 0, 0, s}, 45.0), 45.0, 1e-9);
    EXPECT_TRUE(std::isnan(positionAngleEastOfNorth({nan, nan, nan, nan}, 45.0)));

    // CROTA2 = 30 (north turned 30 deg from up toward the left, east): north lies along the picture's 120 deg, so an
    // axis there is at 0, and one along 30 deg at 90.
    const auto cd = [](const std::string& name, const std::function<void(fitsfile*, int*)>& keys) {
        const std::string p = test::scratchDir("fitssky_" + name) + "/" + name + ".fits";
        test::writeFits<float>(p, FLOAT_IMG, TFLOAT, 2, 2, {1, 2, 3, 4}, keys);
        return readBand(p).sky_cd;
    };
    const auto radec = [](fitsfile* f, int* st) {
        writeText(f, "CTYPE1", "RA---TAN", st);
        writeText(f, "CTYPE2", "DEC--TAN", st);
    };
    const std::array<double, 4> crota = cd("crota", [&](fitsfile* f, int* st) {
        radec(f, st);
        writeDouble(f, "CDELT1", -s, st);
        writeDouble(f, "CDELT2", s, st);
        writeDouble(f, "CROTA2", 30.0, st);
    });
    EXPECT_NEAR(positionAngleEastOfNorth(crota, 120.0), 0.0, 1e-6);
    EXPECT_NEAR(positionAngleEastOfNorth(crota, 30.0), 90.0, 1e-6);
    // CDi_j as written; CDELTi PCi_j; no RA and Dec (galactic axes, or none), or other units: no sky PA.
    const std::array<double, 4> cdm = cd("cdm", [&](fitsfile* f, int* st) {
        radec(f, st);
        writeDouble(f, "CD1_1", -2e-4, st);
        writeDouble(f, "CD1_2", 1e-5, st);
        writeDouble(f, "CD2_2", 3e-4, st);
    });
    EXPECT_EQ(cdm, (std::array<double, 4>{-2e-4, 1e-5, 0.0, 3e-4}));
    const std::array<double, 4> pc = cd("pc", [&](fitsfile* f, int* st) {
        radec(f, st);
        writeDouble(f, "CDELT1", 2e-4, st);
        writeDouble(f, "CDELT2", 3e-4, st);
        writeDouble(f, "PC1_2", 0.5, st);
        writeDouble(f, "PC2_1", -0.25, st);
    });
    EXPECT_EQ(pc, (std::array<double, 4>{2e-4, 2e-4 * 0.5, 3e-4 * -0.25, 3e-4}));
    for (const char* axes : {"none", "glon", "arcsec"}) {
        const std::array<double, 4> no = cd(axes, [&](fitsfile* f, int* st) {
            if (std::string(axes) == "glon") writeText(f, "CTYPE1", "GLON-TAN", st), writeText(f, "CTYPE2", "GLAT-TAN", st);
            if (std::string(axes) == "arcsec") radec(f, st), writeText(f, "CUNIT1", "arcsec", st), writeText(f, "CUNIT2", "arcsec", st);
            writeDouble(f, "CDELT1", -s, st);
            writeDouble(f, "CDELT2", s, st);
        });
        EXPECT_TRUE(std::isnan(no[0])) << axes;
    }
}
