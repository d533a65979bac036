// Albedo validation (MODEL.md §3: an input error, not a clamp) and the shader parameter block.
#include "galaxy/core/error.h"
#include "galaxy/model/model_params.h"

#include <gtest/gtest.h>

using namespace galaxy;

TEST(Albedo, ZeroNegativeAndAboveOneAreRefused)
{
    EXPECT_THROW(validateAlbedo(0.0), InputError);
    EXPECT_THROW(validateAlbedo(-0.2), InputError);
    EXPECT_THROW(validateAlbedo(1.0001), InputError);
    EXPECT_THROW(validateAlbedo(std::nan("")), InputError);
}

TEST(Albedo, OneAndOneThousandthAreAccepted)
{
    EXPECT_NO_THROW(validateAlbedo(1.0));
    EXPECT_NO_THROW(validateAlbedo(1e-3));
    PTableOptions t;
    t.entries = 5;
    t.photons = 1000;
    EXPECT_NO_THROW(ModelParams::defaults(1.0, t).validate());
    EXPECT_NO_THROW(ModelParams::defaults(1e-3, t).validate());
}

TEST(ModelParams, RejectsATableOfAnotherAlbedo)
{
    PTableOptions t;
    t.entries = 5;
    t.photons = 100;
    ModelParams m = ModelParams::defaults(0.6, t);
    m.albedo = 0.5;
    EXPECT_THROW(m.validate(), InputError);
}

TEST(ModelParams, ShaderBlockIsSixteenByteAlignedVec4s)
{
    static_assert(sizeof(gx::GxModel) == 48, "GxModel must be three vec4 (std140/std430 layout)");
    PTableOptions t;
    t.entries = 5;
    t.photons = 100;
    ModelParams m = ModelParams::defaults(0.6, t);
    m.direct_emission = 0.25;
    const gx::GxModel g = m.gxModel(0.5);
    EXPECT_FLOAT_EQ(g.ratio_albedo.w, 0.6f);
    EXPECT_FLOAT_EQ(g.star_eps.w, 0.25f);
    EXPECT_FLOAT_EQ(g.voxel.x, 0.5f);
    EXPECT_FLOAT_EQ(g.voxel.y, 10.0f);
    EXPECT_FLOAT_EQ(g.voxel.z, 5.0f);
}

TEST(ShaderMath, PhiIsAccurateAcrossTheSeriesSwitch)
{
    for (double x : {0.0, 1e-8, 1e-4, 0.05, 0.0999, 0.1, 0.1001, 1.0, 30.0, 1e4}) {
        const double exact = x == 0.0 ? 1.0 : -std::expm1(-x) / x;
        EXPECT_NEAR(gx::gx_phi(float(x)), exact, 3e-7 * exact) << "x = " << x;
    }
}
