// The faint disk smoothed to a signal-to-noise ratio (preprocess.h, DenoiseOptions; denoise.cpp). Truths: the same
// galaxy without noise, de-projected on the same grid; white noise's RMS under a Gaussian of sigma s, 1 / (2 sqrt(pi)
// s) per input pixel, so 1 / (2 sqrt(pi) s sqrt(cos i)) on the face-on grid (its y is stretched by 1 / cos i); the
// noise put in.
#include "galaxy/preprocess/preprocess.h"
#include "recon/test_images.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace galaxy;

namespace {

constexpr double kSigma = 0.004, kIncl = 50.0;

// The test spiral in colour (R, G, B = 1, 0.8, 0.6 of its light): without noise, and with the sky's noise.
Band colourSpiral(bool noisy)
{
    test::SpiralSpec sp;
    sp.inclination_deg = kIncl;
    sp.h = 30.0;
    const Band mono = test::spiralImage(sp, "spiral.exr");
    Band b(mono.width, mono.height, 3);
    b.path = mono.path;
    b.colorspace = "linear";
    for (size_t q = 0; q < mono.pixelCount(); ++q)
        for (int c = 0; c < 3; ++c) b.data[3 * q + c] = mono[q] * float(1.0 - 0.2 * c);
    if (noisy) test::addSkyAndNoise(b, 0.0, kSigma, 3);
    return b;
}

struct Errors {
    double faint = 0, colour = 0;
    size_t faintN = 0;
};

// RMS of (face-on - truth) over the galaxy's faint pixels (truth's light below 3 sigmas of the channels' sum: sqrt(3)
// sigma), and of ln(B / R) where the truth's light is between 3 and 10 sigmas and both are positive.
Errors errorsAgainst(const Band& got, const Band& truth)
{
    Errors e;
    size_t nc = 0;
    const double s3 = std::sqrt(3.0) * kSigma;
    for (size_t q = 0; q < got.pixelCount(); ++q) {
        const float *g = &got.data[3 * q], *t = &truth.data[3 * q];
        if (!std::isfinite(g[0]) || !std::isfinite(t[0]) || !(t[0] > 0.0f)) continue;
        const double light = double(t[0]) + t[1] + t[2];
        if (light < 3.0 * s3 && light > 0.5 * s3) {
            for (int c = 0; c < 3; ++c) e.faint += (g[c] - t[c]) * (g[c] - t[c]);
            e.faintN += 3;
        }
        if (light >= 3.0 * s3 && light < 10.0 * s3 && g[0] > 0.0f && g[2] > 0.0f) {
            const double d = std::log(g[2] / g[0]) - std::log(t[2] / t[0]);
            e.colour += d * d;
            ++nc;
        }
    }
    e.faint = std::sqrt(e.faint / std::max<size_t>(1, e.faintN));
    e.colour = std::sqrt(e.colour / std::max<size_t>(1, nc));
    return e;
}

} // namespace

TEST(Denoise, TheFaintDiskIsSmoothedAndTheBrightOneKeptAsTaken)
{
    PreprocessOptions on;
    PreprocessOptions off = on;
    off.denoise.snr = 0.0;
    const Band noisy = colourSpiral(true);
    const Preprocessed p = preprocess(noisy, on), raw = preprocess(noisy, off);
    ASSERT_EQ(p.deprojection.face_on.width, raw.deprojection.face_on.width);
    // The truth on the same grid: the noise-free galaxy through the same segment weight and de-projection.
    const Band truth = deprojectGalaxy(colourSpiral(false), p.moments, p.segment, on.deproject).face_on;
    ASSERT_EQ(truth.width, p.deprojection.face_on.width);

    const Denoising& d = p.denoise;
    EXPECT_EQ(d.sigma_from, "sky");
    ASSERT_EQ(d.sigma.size(), 3u);
    for (double s : d.sigma) EXPECT_NEAR(s, kSigma, 0.1 * kSigma);
    // The propagated noise against white noise's analytic RMS on the face-on grid, for the wide kernels.
    const double ci = std::cos(p.deprojection.geometry.inclination_deg * M_PI / 180.0);
    for (size_t k = 0; k < d.scales_px.size(); ++k) {
        if (d.scales_px[k] < 2.0) continue;
        const double want = 1.0 / (2.0 * std::sqrt(M_PI) * d.scales_px[k] * std::sqrt(ci));
        std::printf("unit noise at sigma %.2f px: %.4f (white noise %.4f)\n", d.scales_px[k], d.unit_noise[k], want);
        EXPECT_NEAR(d.unit_noise[k], want, 0.12 * want) << d.scales_px[k];
    }

    const Errors eOn = errorsAgainst(p.deprojection.face_on, truth), eOff = errorsAgainst(raw.deprojection.face_on, truth);
    std::printf("faint disk (%zu values): RMS error %.5f smoothed, %.5f as taken; colour ln(B/R) RMS error %.3f, %.3f; "
                "%zu pixels smoothed, median sigma %.2f px\n",
                eOn.faintN, eOn.faint, eOff.faint, eOn.colour, eOff.colour, d.smoothed, d.median_scale_px);
    ASSERT_GT(eOn.faintN, 1000u);
    EXPECT_LT(eOn.faint, 0.5 * eOff.faint);
    EXPECT_LT(eOn.colour, 0.5 * eOff.colour);

    // Where the light is bright (100 sigmas), the pixels are those taken.
    size_t bright = 0, same = 0;
    const Band &a = p.deprojection.face_on, &b = raw.deprojection.face_on;
    for (size_t q = 0; q < a.pixelCount(); ++q) {
        const double light = double(truth.data[3 * q]) + truth.data[3 * q + 1] + truth.data[3 * q + 2];
        if (!(light > 100.0 * std::sqrt(3.0) * kSigma)) continue;
        ++bright;
        same += a.data[3 * q] == b.data[3 * q] && a.data[3 * q + 1] == b.data[3 * q + 1] && a.data[3 * q + 2] == b.data[3 * q + 2];
    }
    ASSERT_GT(bright, 1000u);
    EXPECT_EQ(same, bright);
}

TEST(Denoise, ASkyClippedToBlackTakesTheNoiseOfTheFaintDisk)
{
    // The photographer's sky at 0: the border has no noise left (its MAD is 0), the disk keeps its own.
    Band b = colourSpiral(true);
    for (float& v : b.data) v = std::max(v, 0.0f);
    const Preprocessed p = preprocess(b);
    const Denoising& d = p.denoise;
    for (double s : p.sky.sigma) EXPECT_EQ(s, 0.0);
    EXPECT_EQ(d.sigma_from, "the faint disk's pixel differences");
    ASSERT_EQ(d.sigma.size(), 3u);
    for (int c = 0; c < 3; ++c) {
        std::printf("clipped sky: channel %d noise %.5f (put in %.5f)\n", c, d.sigma[size_t(c)], kSigma);
        EXPECT_NEAR(d.sigma[size_t(c)], kSigma, 0.2 * kSigma);
    }
    EXPECT_GT(d.smoothed, 1000u);
}

TEST(Denoise, ANoiseFreeRenderingOnABlackSkyIsNotSmoothed)
{
    // Its sky is 0 (no noise there), and its disk's pixel differences are the light's curvature, which the
    // quadratic-blind kernel does not see: no noise, no smoothing, the face-on map as without it.
    Band b = colourSpiral(false);
    for (float& v : b.data) v = v < 1e-3f ? 0.0f : v;
    PreprocessOptions off;
    off.denoise.snr = 0.0;
    const Preprocessed p = preprocess(b), raw = preprocess(b, off);
    for (double s : p.sky.sigma) EXPECT_EQ(s, 0.0);
    EXPECT_TRUE(p.denoise.sigma.empty());
    EXPECT_EQ(p.denoise.smoothed, 0u);
    ASSERT_EQ(p.deprojection.face_on.data.size(), raw.deprojection.face_on.data.size());
    for (size_t q = 0; q < p.deprojection.face_on.data.size(); ++q)
        if (std::isfinite(raw.deprojection.face_on.data[q])) ASSERT_EQ(p.deprojection.face_on.data[q], raw.deprojection.face_on.data[q]) << q;
}
