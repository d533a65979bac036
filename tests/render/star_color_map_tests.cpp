// The star-colour map (MODEL.md §2, §4): an optional vec3 grid multiplying the star colour per voxel. Checked
// against the single-colour model it generalises (a second path through the same renderer), across a file round
// trip, and in the baked emission.
#include "galaxy/core/error.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"
#include "galaxy/vdb/volume_io.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace galaxy;

namespace {

const GalaxyVolume& galaxy64()
{
    static const GalaxyVolume v = [] {
        SynthOptions o;
        o.resolution = 64;
        return synthesizeGalaxy(o, {.entries = 41, .photons = 20000}).volume;
    }();
    return v;
}

ImageRGB render(const GalaxyVolume& v, double incl = 50.0)
{
    CameraSpec c;
    c.width = c.height = 64;
    c.inclination_deg = incl;
    return RayMarcher(v).render(Camera(c, activeWorldBounds(v)));
}

double maxRelDiff(const ImageRGB& a, const ImageRGB& b)
{
    double peak = 0, d = 0;
    for (float v : b.rgb) peak = std::max(peak, double(v));
    for (size_t i = 0; i < a.rgb.size(); ++i) d = std::max(d, std::abs(double(a.rgb[i]) - b.rgb[i]));
    return d / std::max(peak, 1e-300);
}

} // namespace

TEST(StarColorMap, NoMapRendersAsTheSingleColourModel)
{
    // A volume without a map is rendered by the untinted path, exactly as before maps existed; a map of ones by the
    // tinted one: the same numbers.
    GalaxyVolume ones = galaxy64();
    setStarColorMap(ones, [](const openvdb::Vec3d&) { return openvdb::Vec3s(1.0f); });
    EXPECT_EQ(maxRelDiff(render(ones), render(galaxy64())), 0.0);
}

TEST(StarColorMap, UniformMapEqualsChangingTheStarColour)
{
    const openvdb::Vec3s c(0.5f, 1.0f, 2.0f);
    GalaxyVolume mapped = galaxy64(), recoloured = galaxy64();
    setStarColorMap(mapped, [&](const openvdb::Vec3d&) { return c; });
    recoloured.model.star_color *= glm::vec3(c.x(), c.y(), c.z());
    EXPECT_LT(maxRelDiff(render(mapped), render(recoloured)), 1e-6);
}

TEST(StarColorMap, MapSurvivesTheFileAndTheBakedEmission)
{
    GalaxyVolume v = galaxy64();
    // Red inside 4 kpc, blue outside.
    setStarColorMap(v, [](const openvdb::Vec3d& p) {
        return std::hypot(p.x(), p.y()) < 4.0 ? openvdb::Vec3s(1.3f, 1.0f, 0.6f) : openvdb::Vec3s(0.8f, 1.0f, 1.4f);
    });
    const std::string path = test::scratchDir("star_color_map") + "/v.vdb";
    writeVolume(path, v);
    const GalaxyVolume r = readVolume(path);
    ASSERT_TRUE(r.star_color_map);
    EXPECT_EQ(r.star_color_map->activeVoxelCount(), v.star_color_map->activeVoxelCount());
    EXPECT_EQ(r.star_color_map->background(), openvdb::Vec3s(1.0f));
    EXPECT_EQ(maxRelDiff(render(r), render(v)), 0.0);
    // Baked j_c: the colour map's ratio between channels, voxel by voxel, against the untinted bake.
    GalaxyVolume plain = galaxy64();
    const auto bakedMap = bakeEmission(v), bakedPlain = bakeEmission(plain);
    auto acc = bakedPlain->getConstAccessor();
    auto cAcc = v.star_color_map->getConstAccessor();
    size_t checked = 0;
    for (auto it = bakedMap->cbeginValueOn(); it && checked < 5000; ++it) {
        const openvdb::Vec3s j = *it, j0 = acc.getValue(it.getCoord()), c = cAcc.getValue(it.getCoord());
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(j[k], j0[k] * c[k], 1e-6f * (1.0f + std::abs(j0[k])));
        ++checked;
    }
    EXPECT_GT(checked, 1000u);
}

TEST(StarColorMap, MapWithABadValueOrBackgroundIsRefused)
{
    GalaxyVolume v = galaxy64();
    setStarColorMap(v, [](const openvdb::Vec3d& p) { return p.x() > 0 ? openvdb::Vec3s(-1.0f) : openvdb::Vec3s(1.0f); });
    EXPECT_THROW(writeVolume(test::scratchDir("star_color_map_bad") + "/v.vdb", v), IoError);
}
