// CCM89 against the values MODEL.md §3 quotes from the paper's formulas (R_V = 3.1).
#include "galaxy/core/error.h"
#include "galaxy/model/extinction.h"

#include <gtest/gtest.h>

#include <cmath>

using galaxy::ccm89Ratio;

TEST(Ccm89, OpticalBranchMatchesPublishedValues)
{
    EXPECT_NEAR(ccm89Ratio(0.44), 1.3245, 5e-5);
    EXPECT_NEAR(ccm89Ratio(0.70), 0.7502, 5e-5);
    EXPECT_NEAR(ccm89Ratio(0.90), 0.4788, 5e-5);
}

TEST(Ccm89, IsOneAtTheVBandReference)
{
    // y = x - 1.82 = 0 gives a = 1, b = 0.
    EXPECT_NEAR(ccm89Ratio(1.0 / 1.82), 1.0, 1e-12);
}

TEST(Ccm89, InfraredBranchIsThePowerLaw)
{
    const double x = 0.8; // lambda = 1.25 um
    EXPECT_NEAR(ccm89Ratio(1.0 / x, 3.1), (0.574 - 0.527 / 3.1) * std::pow(x, 1.61), 1e-12);
}

TEST(Ccm89, BlueIsExtinguishedMoreThanRed)
{
    const glm::vec3 r = galaxy::extinctionRatios({0.65f, 0.55f, 0.45f});
    EXPECT_GT(r.z, r.y);
    EXPECT_GT(r.y, r.x);
}

TEST(Ccm89, RefusesWavelengthsOutsideTheImplementedRange)
{
    EXPECT_THROW(ccm89Ratio(0.2), galaxy::InputError);
    EXPECT_THROW(ccm89Ratio(5.0), galaxy::InputError);
    EXPECT_THROW(ccm89Ratio(0.55, 0.0), galaxy::InputError);
}
