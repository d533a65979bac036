// shaders/model.glsl.h compiled as C++ (the same text the GLSL viewer compiles), tested directly against
// the analytic answers of MODEL.md §5: the homogeneous segment, its limits, and the source term.
#include "galaxy/model/model_params.h"
#include "shaders/model.glsl.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

// March a homogeneous medium of length D in n equal steps with the header's segment integrator.
void march(const gx::vec3& kappa, const gx::vec3& j, double D, int n, gx::vec3& T, gx::vec3& L)
{
    T = gx::vec3(1.0f);
    L = gx::vec3(0.0f);
    for (int k = 0; k < n; ++k) gx::gx_integrate_segment(kappa, j, float(D / n), T, L);
}

} // namespace

TEST(ModelHeader, HomogeneousSegmentIsExactForAnyStepCount)
{
    const gx::vec3 kappa(0.3f, 0.8f, 2.0f), j(1.0f, 0.5f, 0.25f);
    const double D = 3.0;
    for (int n : {1, 3, 12, 250}) {
        gx::vec3 T, L;
        march(kappa, j, D, n, T, L);
        for (int c = 0; c < 3; ++c) {
            const double exact = j[c] / kappa[c] * -std::expm1(-kappa[c] * D);
            EXPECT_NEAR(L[c], exact, 1e-5 * exact) << "steps " << n << " channel " << c; // float, as on the GPU
            EXPECT_NEAR(T[c], std::exp(-kappa[c] * D), 1e-5) << "steps " << n;
        }
    }
}

TEST(ModelHeader, NoDustGivesEmissionTimesLengthAndExtremesStayFinite)
{
    gx::vec3 T, L;
    march(gx::vec3(0.0f), gx::vec3(2.0f), 1.5, 7, T, L);
    EXPECT_NEAR(L.x, 3.0, 1e-6);
    EXPECT_EQ(T.x, 1.0f);
    // kappa D = 1e-8: L = j D (1 - kappa D / 2); kappa D = 1e4: L = j / kappa, T = 0, no NaN or Inf.
    march(gx::vec3(1e-8f), gx::vec3(1.0f), 1.0, 1, T, L);
    EXPECT_NEAR(L.x, 1.0, 1e-7);
    march(gx::vec3(1e4f), gx::vec3(1.0f), 1.0, 1, T, L);
    EXPECT_TRUE(std::isfinite(L.x) && std::isfinite(T.x));
    EXPECT_NEAR(L.x, 1e-4, 1e-10);
    EXPECT_EQ(T.x, 0.0f);
    EXPECT_NEAR(gx::gx_phi(0.0f), 1.0f, 0.0f);
}

TEST(ModelHeader, SourceTermIsStarLightTimesScatteringPlusDirect)
{
    // j_c = s_c L_ill (P(a r_c kappa_V l) + eps) / l, with P interpolated in the model's table.
    galaxy::ModelParams m = galaxy::test::fastModel();
    m.star_color = glm::vec3(0.9f, 0.7f, 0.5f);
    m.direct_emission = 0.25;
    const double l = 0.5;
    const gx::GxModel g = m.gxModel(l);
    const float kappaV = 1.7f, Lill = 2.0f;
    const gx::vec3 j = gx::gx_source(m.gxTable(), kappaV, Lill, g);
    const auto& P = m.p_table.P;
    for (int c = 0; c < 3; ++c) {
        const double tau = m.albedo * m.extinction_ratio[c] * kappaV * l;
        const double u = tau / m.p_table.tau_max * (P.size() - 1);
        const int i = int(u);
        const double p = P[i] + (P[i + 1] - P[i]) * (u - i);
        const double exact = m.star_color[c] * Lill * (p + m.direct_emission) / l;
        EXPECT_NEAR(j[c], exact, 1e-5 * exact) << "channel " << c;
    }
}
