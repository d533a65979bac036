// The one image type (image/image.h): its layout is the one every reader, renderer and file writer assumes, checked
// against index arithmetic written out here and against the files' own order (an EXR read back).
#include "galaxy/image/image.h"
#include "galaxy/image/image_input.h"
#include "galaxy/image/image_io.h"
#include "galaxy/image/filters.h"
#include "galaxy/core/stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>
#include <filesystem>
#include <random>

using namespace galaxy;

TEST(Image, PixelsAreRowMajorWithInterleavedChannels)
{
    Image<float> img(5, 3, 2);
    ASSERT_EQ(img.size(), 30u);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 5; ++x)
            for (int c = 0; c < 2; ++c) img.at(x, y, c) = float(100 * y + 10 * x + c);
    // Flat index (y w + x) c_n + c, written out: row 1, column 4, channel 1 is element (1 * 5 + 4) * 2 + 1 = 19.
    EXPECT_EQ(img[19], 141.0f);
    EXPECT_EQ(img.pixel(4, 1)[1], 141.0f);
    EXPECT_EQ(img.pixel(0, 2) - img.data.data(), 20);
    EXPECT_EQ(img.pixelCount(), 15u);
}

TEST(Image, MasksAndBandsShareTheLayout)
{
    const Mask m(4, 2, 1, 7);
    EXPECT_EQ(m.size(), 8u);
    for (size_t i = 0; i < m.size(); ++i) EXPECT_EQ(m[i], 7);
    Band b(4, 2, 3);
    EXPECT_TRUE(m.sameSize(b));
    EXPECT_FALSE(m.sameSize(Image<float>(2, 4)));
    // A band made from an image keeps its pixels and has no file behind it.
    Image<float> g(2, 2, 1, 0.5f);
    g.at(1, 0) = 2.0f;
    const Band from(g);
    EXPECT_EQ(from.channels, 1);
    EXPECT_EQ(from.at(1, 0), 2.0f);
    EXPECT_TRUE(from.path.empty());
}

TEST(Image, AnRgbImageIsTheOrderOfItsFile)
{
    // Pixel (x, y) of an ImageRGB is what OpenEXR stores at column x of row y (row 0 at the top).
    ImageRGB img(3, 2);
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 3; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = float(1 + 9 * y + 3 * x + c);
    const std::string path = (std::filesystem::temp_directory_path() / "galaxyvdb_image_layout.exr").string();
    writeExr(path, img, false, {}, false);
    const ImageRGB back = readExr(path);
    std::filesystem::remove(path);
    ASSERT_EQ(back.width, 3);
    ASSERT_EQ(back.height, 2);
    EXPECT_EQ(back.channels, 3);
    EXPECT_EQ(back.data, img.data);
}

TEST(Image, MedianFilterIsTheMedianOfEachWindow)
{
    // The sliding median against the definition: every window gathered anew and its median taken (galaxy::median:
    // the middle value, or the mean of the two middle ones), on noise with NaN blanks, repeated values and
    // windows cut by the border, for several radii.
    Image<float> img(37, 23);
    std::uint32_t state = 12345u;
    for (size_t i = 0; i < img.size(); ++i) {
        state = state * 1664525u + 1013904223u;
        img[i] = (state >> 9) % 7 == 0 ? std::nanf("") : float((state >> 12) % 50) * 0.25f;
    }
    for (int r : {1, 2, 5, 7}) {
        const Image<float> med = medianFilter(img, r);
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                std::vector<float> win;
                for (int yy = std::max(0, y - r); yy <= std::min(img.height - 1, y + r); ++yy)
                    for (int xx = std::max(0, x - r); xx <= std::min(img.width - 1, x + r); ++xx)
                        if (!std::isnan(img.at(xx, yy))) win.push_back(img.at(xx, yy));
                ASSERT_EQ(med.at(x, y), float(galaxy::median(win))) << "r " << r << " at " << x << "," << y;
            }
    }
}

TEST(Image, WindowMediansAreEachWindowsMedianAtAnyCentres)
{
    // The histogram of ranks against the definition on a picture of many distinct values (its cursors step whole
    // blocks of ranks), long runs of one value, NaN blanks, both zeros and both infinities; at centres with
    // repeats, steps wider than the window and the clamped last ones (localSigma's grid), and at every pixel.
    Image<float> img(61, 47);
    std::uint32_t state = 99u;
    for (size_t i = 0; i < img.size(); ++i) {
        state = state * 1664525u + 1013904223u;
        const std::uint32_t u = state >> 8;
        img[i] = u % 11 == 0 ? std::nanf("") : u % 13 == 0 ? 0.5f : u % 17 == 0 ? -0.0f : u % 19 == 0 ? 0.0f
               : u % 101 == 0 ? std::numeric_limits<float>::infinity() : u % 103 == 0 ? -std::numeric_limits<float>::infinity()
               : float(int(u % 20001) - 10000) * 1e-3f;
    }
    for (int y = 30; y < 40; ++y)
        for (int x = 0; x < 61; ++x) img.at(x, y) = std::nanf(""); // a blank band: some windows hold nothing
    const auto check = [&](int r, const std::vector<int>& xs, const std::vector<int>& ys) {
        const std::vector<double> m = galaxy::windowMedians(img, r, xs, ys);
        ASSERT_EQ(m.size(), xs.size() * ys.size());
        for (size_t j = 0; j < ys.size(); ++j)
            for (size_t i = 0; i < xs.size(); ++i) {
                std::vector<float> win;
                for (int yy = std::max(0, ys[j] - r); yy <= std::min(img.height - 1, ys[j] + r); ++yy)
                    for (int xx = std::max(0, xs[i] - r); xx <= std::min(img.width - 1, xs[i] + r); ++xx)
                        if (!std::isnan(img.at(xx, yy))) win.push_back(img.at(xx, yy));
                const double got = m[j * xs.size() + i];
                const double want = win.empty() ? std::nan("") : galaxy::median(win); // NaN too for (-inf + inf) / 2
                if (std::isnan(want)) EXPECT_TRUE(std::isnan(got)) << "r " << r << " at " << xs[i] << "," << ys[j];
                else ASSERT_EQ(got, want) << "r " << r << " at " << xs[i] << "," << ys[j];
            }
    };
    check(3, {0, 0, 1, 2, 9, 30, 31, 60, 60}, {0, 5, 5, 34, 46});
    check(14, {1, 4, 7, 10, 13, 60}, {1, 4, 33, 46});
    std::vector<int> all(61), rows(47);
    for (int x = 0; x < 61; ++x) all[size_t(x)] = x;
    for (int y = 0; y < 47; ++y) rows[size_t(y)] = y;
    check(0, all, rows);
    check(7, all, rows);
    check(40, {0, 30, 60}, {0, 23, 46}); // windows wider than the picture
}

TEST(Image, FiltersLeaveBlankPixelsOutOfTheirWindows)
{
    // A 3 x 3 box (r = 1) over a one-channel image with a NaN: the centre's mean is that of the 8 others.
    Image<float> img(3, 3);
    for (size_t i = 0; i < img.size(); ++i) img[i] = float(i);
    img.at(0, 0) = std::nanf("");
    const Image<float> box = boxBlur(img, 1);
    EXPECT_FLOAT_EQ(box.at(1, 1), (1 + 2 + 3 + 4 + 5 + 6 + 7 + 8) / 8.0f);
    EXPECT_EQ(box.width, 3);
    const Image<float> med = medianFilter(img, 1);
    EXPECT_FLOAT_EQ(med.at(1, 1), 4.5f); // the median of 1..8
    Image<float> blank(2, 2, 1, std::nanf(""));
    EXPECT_TRUE(std::isnan(boxBlur(blank, 1).at(0, 0)));
}

TEST(Image, BoxBlurIsEachWindowsMeanTermByTermToTheBit)
{
    // The second implementation: each output's window summed one term at a time, in the order left to right, top to
    // bottom (the rows' sums first), NaN left out; on values of 1 and +-1e20, whose sums depend on their order (summed in reverse, a dozen or more windows come out different),
    // with NaN pixels, a NaN column, negative zeros, windows wider than the picture and r = 0.
    std::mt19937 rng(41);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    Image<float> img(37, 23);
    for (size_t i = 0; i < img.size(); ++i) img[i] = u(rng) > 0.2f ? u(rng) : (u(rng) > 0.0f ? 1e20f : -1e20f);
    for (size_t i = 0; i < img.size(); i += 7) img[i] = std::nanf("");
    for (int y = 0; y < img.height; ++y) img.at(5, y) = std::nanf("");
    img.at(3, 3) = -0.0f;
    const int w = img.width, h = img.height;
    for (int r : {0, 1, 3, 12, 40}) {
        std::vector<double> rs(img.size()), rc(img.size());
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0, c = 0.0;
                for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx)
                    if (const float v = img.at(xx, y); !std::isnan(v)) s += v, c += 1.0;
                rs[size_t(y) * w + x] = s, rc[size_t(y) * w + x] = c;
            }
        const Image<float> box = boxBlur(img, r);
        long mismatched = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double s = 0.0, c = 0.0;
                for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy) s += rs[size_t(yy) * w + x], c += rc[size_t(yy) * w + x];
                const float want = c > 0.0 ? float(s / c) : std::nanf(""), got = box.at(x, y);
                mismatched += std::isnan(want) ? !std::isnan(got) : std::memcmp(&want, &got, sizeof got) != 0;
            }
        EXPECT_EQ(mismatched, 0) << "r = " << r;
    }
    EXPECT_TRUE(std::isnan(boxBlur(img, 0).at(5, 4))); // a NaN alone in its window
}

TEST(Image, GaussianBlurIsTheNormalisedGaussianOfTheFinitePixels)
{
    // A unit delta becomes the Gaussian exp(-r^2 / 2 s^2) / (2 pi s^2) (within 1% of its peak) and keeps its flux; a
    // constant with blanks stays that constant; white noise's RMS falls to 1 / (2 sqrt(pi) s), the 2D Gaussian's.
    for (double s : {1.0, 2.5, 6.0}) {
        Image<float> d(81, 81);
        d.at(40, 40) = 1.0f;
        const Image<float> g = gaussianBlur(d, s);
        const double peak = 1.0 / (2.0 * M_PI * s * s);
        double flux = 0.0, worst = 0.0;
        for (int y = 0; y < 81; ++y)
            for (int x = 0; x < 81; ++x) {
                const double r2 = (x - 40.0) * (x - 40.0) + (y - 40.0) * (y - 40.0);
                worst = std::max(worst, std::abs(g.at(x, y) - peak * std::exp(-0.5 * r2 / (s * s))));
                flux += g.at(x, y);
            }
        EXPECT_LT(worst, 0.01 * peak) << s;
        EXPECT_NEAR(flux, 1.0, 1e-3) << s;
    }
    Image<float> c(40, 30, 1, 0.75f);
    for (size_t i = 0; i < c.size(); i += 7) c[i] = std::nanf("");
    const Image<float> gc = gaussianBlur(c, 3.0);
    for (size_t i = 0; i < gc.size(); ++i) ASSERT_NEAR(gc[i], 0.75f, 1e-6f) << i;
    EXPECT_TRUE(std::isnan(gaussianBlur(Image<float>(5, 5, 1, std::nanf("")), 2.0).at(2, 2)));
    Image<float> noise(512, 512);
    std::mt19937 rng(3);
    std::normal_distribution<float> n01(0.0f, 1.0f);
    for (float& v : noise.data) v = n01(rng);
    for (double s : {2.0, 4.0}) {
        const Image<float> gn = gaussianBlur(noise, s);
        double ss = 0.0;
        size_t m = 0;
        for (int y = 40; y < 472; ++y)
            for (int x = 40; x < 472; ++x) ss += double(gn.at(x, y)) * gn.at(x, y), ++m;
        const double want = 1.0 / (2.0 * std::sqrt(M_PI) * s);
        EXPECT_NEAR(std::sqrt(ss / m), want, 0.05 * want) << s;
    }
}

// The 5-point Laplacian of x^2 - y^2 + 3x - 2y is zero exactly, so the discrete harmonic fill of any hole in it is the
// field itself (a maximum principle: the solution is unique). Holes from one pixel to 64 x 48 and a disc of radius 30,
// which need hundreds of over-relaxed sweeps, in each of three channels (one the field's negative, one constant). (A
// hole at the picture's border is not held to it: there the stencil has fewer neighbours, a zero-slope edge.)
TEST(Image, HarmonicInpaintingGivesAHarmonicFieldBackInEveryHole)
{
    const int w = 160, h = 140;
    const auto field = [](double x, double y) { return 5000.0 + (x - 80.0) * (x - 80.0) - (y - 70.0) * (y - 70.0) + 3.0 * x - 2.0 * y; };
    galaxy::Image<float> img(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            img.at(x, y, 0) = float(field(x, y));
            img.at(x, y, 1) = float(20000.0 - field(x, y));
            img.at(x, y, 2) = 7.0f;
        }
    const galaxy::Image<float> truth = img;
    std::vector<size_t> holes;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const bool rect = x >= 10 && x < 74 && y >= 8 && y < 56;
            const bool disc = std::hypot(x - 115.0, y - 95.0) <= 30.0;
            const bool dot = (x == 30 && y == 100) || (x >= 40 && x < 43 && y >= 110 && y < 113);
            if (rect || disc || dot) holes.push_back(size_t(y) * w + x), img.at(x, y, 0) = img.at(x, y, 1) = img.at(x, y, 2) = 0.0f;
        }
    galaxy::inpaintHarmonic(img, holes);
    double worst[3] = {0, 0, 0};
    for (size_t i : holes)
        for (int c = 0; c < 3; ++c) worst[c] = std::max(worst[c], std::abs(double(img.data[i * 3 + c]) - truth.data[i * 3 + c]));
    // The field spans about 1.1e4 in the holes; float's spacing there is 1e-3 and the sweeps stop at 1e-7 of it a sweep.
    EXPECT_LT(worst[0], 0.05);
    EXPECT_LT(worst[1], 0.05);
    EXPECT_LT(worst[2], 1e-5);
}
