// Image comparison metrics (image/metrics.h) against values worked out by hand.
#include "galaxy/core/error.h"
#include "galaxy/image/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace galaxy;

namespace {

ImageRGB filled(int w, int h, float r, float g, float b)
{
    ImageRGB img(w, h);
    for (size_t q = 0; q < size_t(w) * h; ++q) img.data[3 * q] = r, img.data[3 * q + 1] = g, img.data[3 * q + 2] = b;
    return img;
}

} // namespace

TEST(Metrics, PsnrOfAKnownDifference)
{
    // Reference peak 2 in R (one pixel 2, the others 1), a constant error of 0.1: 10 log10(4 / 0.01) = 26.0206 dB.
    ImageRGB ref = filled(4, 3, 1.0f, 0.5f, 0.25f), a = ref;
    ref.pixel(2, 1)[0] = 2.0f;
    a.pixel(2, 1)[0] = 2.0f;
    for (float& v : a.data) v += 0.1f;
    const glm::dvec3 p = psnr(a, ref);
    EXPECT_NEAR(p.x, 10.0 * std::log10(4.0 / 0.01), 1e-4);
    EXPECT_NEAR(p.y, 10.0 * std::log10(0.25 / 0.01), 1e-4);
    EXPECT_NEAR(p.z, 10.0 * std::log10(0.0625 / 0.01), 1e-4);
}

TEST(Metrics, PsnrIdenticalIsInfiniteAndNoDataIsNan)
{
    ImageRGB ref = filled(3, 3, 1.0f, 1.0f, 1.0f), a = ref;
    for (size_t q = 0; q < 9; ++q) a.data[3 * q + 2] = std::numeric_limits<float>::quiet_NaN(); // B: nothing to compare
    a.data[0] = std::numeric_limits<float>::quiet_NaN(); // one R pixel left out: the others still identical
    const glm::dvec3 p = psnr(a, ref);
    EXPECT_TRUE(std::isinf(p.x) && p.x > 0);
    EXPECT_TRUE(std::isinf(p.y) && p.y > 0);
    EXPECT_TRUE(std::isnan(p.z));
    EXPECT_THROW(psnr(filled(2, 3, 1, 1, 1), filled(3, 2, 1, 1, 1)), InputError);
}

TEST(Metrics, ScoresOfASingleBandFitLeaveRAndBOut)
{
    // 6 pixels off by 0.5 in every channel: SSD 6 x 0.25 = 1.5 per channel; mono keeps G only.
    const ImageRGB t = filled(3, 2, 1.0f, 1.0f, 1.0f), r = filled(3, 2, 1.5f, 1.5f, 1.5f);
    const ImageScores all = scores(r, t, false), mono = scores(r, t, true);
    for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(all.ssd[c], 1.5);
    EXPECT_NEAR(all.psnr_db.y, 10.0 * std::log10(1.0 / 0.25), 1e-9);
    EXPECT_DOUBLE_EQ(mono.ssd.y, 1.5);
    EXPECT_EQ(mono.ssd.x, 0.0);
    EXPECT_EQ(mono.ssd.z, 0.0);
    EXPECT_TRUE(std::isnan(mono.psnr_db.x) && std::isnan(mono.psnr_db.z));
    EXPECT_DOUBLE_EQ(mono.psnr_db.y, all.psnr_db.y);
}
