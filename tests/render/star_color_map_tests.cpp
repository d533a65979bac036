// The star-colour map (MODEL.md §2, §4): an optional vec3 grid multiplying the star colour per voxel, stored as a
// plane (one voxel layer, what recon writes) or, in files written before the plane, as a 3D grid. Checked against
// the single-colour model it generalises (a second path through the same renderer), the plane against the 3D map
// of the same colours (the other layout), across a file round trip, and in the baked emission.
#include "galaxy/core/error.h"
#include "galaxy/render/raymarch.h"
#include "galaxy/synth/synth.h"
#include "galaxy/vdb/volume_io.h"
#include "test_util.h"

#include <gtest/gtest.h>
#include <openvdb/io/File.h>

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
    for (float v : b.data) peak = std::max(peak, double(v));
    for (size_t i = 0; i < a.data.size(); ++i) d = std::max(d, std::abs(double(a.data[i]) - b.data[i]));
    return d / std::max(peak, 1e-300);
}

} // namespace

TEST(StarColorMap, NoMapRendersAsTheSingleColourModel)
{
    // A volume without a map is rendered by the untinted path, exactly as before maps existed; a map of ones by the
    // tinted one: the same numbers.
    GalaxyVolume ones = galaxy64();
    setStarColorPlane(ones, [](double, double) { return openvdb::Vec3s(1.0f); });
    EXPECT_EQ(maxRelDiff(render(ones), render(galaxy64())), 0.0);
}

TEST(StarColorMap, UniformMapEqualsChangingTheStarColour)
{
    const openvdb::Vec3s c(0.5f, 1.0f, 2.0f);
    GalaxyVolume mapped = galaxy64(), recoloured = galaxy64();
    setStarColorPlane(mapped, [&](double, double) { return c; });
    recoloured.model.star_color *= glm::vec3(c.x(), c.y(), c.z());
    EXPECT_LT(maxRelDiff(render(mapped), render(recoloured)), 1e-6);
}

namespace {
// Red inside 4 kpc, blue outside: a colour that changes across the disk, not with height.
openvdb::Vec3s redCentre(double x, double y)
{
    return std::hypot(x, y) < 4.0 ? openvdb::Vec3s(1.3f, 1.0f, 0.6f) : openvdb::Vec3s(0.8f, 1.0f, 1.4f);
}
} // namespace

TEST(StarColorMap, PlaneRendersAsTheVolumeOfTheSameColours)
{
    // The 3D map gives every voxel of a column the colour the plane holds once: both layouts must render the same
    // image, at 50 deg and edge-on. Two samplers: the plane's dense bilinear one (PlaneBilinear) and the 3D map's
    // trilinear one through the tree (LeafTrilinear), whose lerp along z between equal layers is exact, so the
    // images agree bit for bit.
    GalaxyVolume plane = galaxy64(), volume = galaxy64();
    setStarColorPlane(plane, redCentre);
    setStarColorMap(volume, [](const openvdb::Vec3d& p) { return redCentre(p.x(), p.y()); });
    ASSERT_TRUE(plane.star_color_plane);
    ASSERT_FALSE(volume.star_color_plane);
    const openvdb::CoordBBox b = plane.star_color_map->evalActiveVoxelBoundingBox();
    EXPECT_EQ(b.min().z(), 0);
    EXPECT_EQ(b.max().z(), 0);
    // One layer against the light's columns: the plane stores a small fraction of the 3D map's voxels.
    EXPECT_LT(plane.star_color_map->activeVoxelCount() * 8, volume.star_color_map->activeVoxelCount());
    for (double incl : {50.0, 90.0}) {
        const ImageRGB a = render(plane, incl), c = render(volume, incl);
        EXPECT_EQ(maxRelDiff(a, c), 0.0) << incl; // the same arithmetic: see PlaneBilinear
        EXPECT_GT(maxRelDiff(a, render(galaxy64(), incl)), 0.05) << "the colours must change the image";
    }
}

TEST(StarColorMap, MapSurvivesTheFileAndTheBakedEmission)
{
    // Both layouts: the plane recon writes, and the 3D map of earlier files, which must stay readable.
    for (bool planar : {true, false}) {
        SCOPED_TRACE(planar ? "plane" : "3D map");
        GalaxyVolume v = galaxy64();
        if (planar) setStarColorPlane(v, redCentre);
        else setStarColorMap(v, [](const openvdb::Vec3d& p) { return redCentre(p.x(), p.y()); });
        const std::string path = test::scratchDir("star_color_map") + (planar ? "/plane.vdb" : "/map.vdb");
        writeVolume(path, v);
        const GalaxyVolume r = readVolume(path);
        ASSERT_TRUE(r.star_color_map);
        EXPECT_EQ(r.star_color_plane, planar);
        EXPECT_EQ(r.star_color_map->getName(), planar ? "star_color_plane" : "star_color_map");
        EXPECT_EQ(r.star_color_map->activeVoxelCount(), v.star_color_map->activeVoxelCount());
        EXPECT_EQ(r.star_color_map->background(), openvdb::Vec3s(1.0f));
        EXPECT_EQ(maxRelDiff(render(r), render(v)), 0.0);
        // Baked j_c: the colour's ratio between channels, voxel by voxel, against the untinted bake; the colour
        // from the analytic function, not from the grid.
        GalaxyVolume plain = galaxy64();
        const auto bakedMap = bakeEmission(v), bakedPlain = bakeEmission(plain);
        auto acc = bakedPlain->getConstAccessor();
        const openvdb::math::Transform& xf = v.density->transform();
        size_t checked = 0;
        for (auto it = bakedMap->cbeginValueOn(); it && checked < 5000; ++it) {
            const openvdb::Vec3d p = xf.indexToWorld(it.getCoord());
            const openvdb::Vec3s j = *it, j0 = acc.getValue(it.getCoord()), c = redCentre(p.x(), p.y());
            for (int k = 0; k < 3; ++k) ASSERT_NEAR(j[k], j0[k] * c[k], 1e-6f * (1.0f + std::abs(j0[k])));
            ++checked;
        }
        EXPECT_GT(checked, 1000u);
    }
}

TEST(StarColorMap, MapWithABadValueOrBackgroundIsRefused)
{
    GalaxyVolume v = galaxy64();
    setStarColorPlane(v, [](double x, double) { return x > 0 ? openvdb::Vec3s(-1.0f) : openvdb::Vec3s(1.0f); });
    EXPECT_THROW(writeVolume(test::scratchDir("star_color_map_bad") + "/v.vdb", v), IoError);
}

TEST(StarColorMap, PlaneWithMoreThanOneLayerIsRefused)
{
    // A plane is read at index z = 0 whatever the height; a second layer would be silently ignored, so neither
    // writing nor reading accepts one, and the error names the grid.
    GalaxyVolume v = galaxy64();
    setStarColorPlane(v, redCentre);
    v.star_color_map->tree().setValueOn(openvdb::Coord(0, 0, 3), openvdb::Vec3s(1.0f));
    try {
        writeVolume(test::scratchDir("star_color_plane_bad") + "/v.vdb", v);
        FAIL() << "a two-layer plane was written";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("star_color_plane"), std::string::npos) << e.what();
    }
    // The same grid in a file written without the check (under the plane's name) is refused on reading.
    const std::string path = test::scratchDir("star_color_plane_bad") + "/raw.vdb";
    GalaxyVolume ok = galaxy64();
    writeVolume(path, ok);
    openvdb::io::File f(path);
    f.open();
    openvdb::GridPtrVec grids = *f.getGrids();
    const openvdb::MetaMap::Ptr meta = f.getMetadata();
    f.close();
    grids.push_back(v.star_color_map);
    openvdb::io::File(path).write(grids, *meta);
    try {
        readVolume(path);
        FAIL() << "a two-layer plane was read";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("one voxel layer"), std::string::npos) << e.what();
    }
}
