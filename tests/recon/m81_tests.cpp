// The real M81 picture (tests/data/m81, credits there): a stretched 8-bit sRGB photograph with dozens of
// foreground stars. Catalogue inclination about 59 deg; the image is not north-up, so the PA is checked
// against the picture itself, where the disk runs top to bottom (PA near 90 in image axes).
#include "galaxy/preprocess/preprocess.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace galaxy;

namespace {

const Preprocessed& m81()
{
    static const Preprocessed p = [] {
        PreprocessOptions o;
        o.deproject.outside = 0.0f;
        return preprocess(readBand(std::string(GALAXYVDB_TEST_DATA) + "/m81/m81-vasey.png"), o);
    }();
    return p;
}

} // namespace

TEST(M81, InclinationIsNearTheCatalogueValue)
{
    const Geometry& g = m81().deprojection.geometry;
    std::printf("M81: centre (%.1f, %.1f) px, PA %.1f deg (image axes), q %.3f, inclination %.1f deg, %zu stars\n", g.cx, g.cy,
                g.pa_deg, g.axis_ratio, g.inclination_deg, m81().stars.stars.size());
    EXPECT_NEAR(g.inclination_deg, 59.0, 10.0);
}

TEST(M81, MajorAxisRunsTopToBottom)
{
    EXPECT_NEAR(m81().deprojection.geometry.pa_deg, 90.0, 15.0);
}

TEST(M81, CentreIsTheNucleus)
{
    // The nucleus sits near the middle of the picture, at about (258, 258)
    EXPECT_NEAR(m81().moments.cx, 258.0, 8.0);
    EXPECT_NEAR(m81().moments.cy, 258.0, 8.0);
}

TEST(M81, DozensOfStarsAreRemovedAndLittleElse)
{
    const Preprocessed& p = m81();
    EXPECT_GE(p.stars.stars.size(), 24u);
    EXPECT_LT(double(p.stars.star_pixels), 0.06 * double(p.cleaned.pixelCount()));
}

TEST(M81, FaceOnImageIsRound)
{
    // The disk's outline (unit weight over the region), not its light: M81's bulge is rounder than its disk, so
    // stretched with the disk it is elongated across, and it dominates intensity-weighted moments.
    MomentOptions o;
    o.isophote = true;
    const Moments f = measureMoments(m81().deprojection.face_on, o);
    std::printf("M81 face-on: q %.3f\n", f.axis_ratio);
    EXPECT_GT(f.axis_ratio, 0.9);
}
