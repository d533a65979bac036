#include "test_util.h"

#include <filesystem>

namespace galaxy::test {

Bounds box(double x0, double y0, double z0, double x1, double y1, double z1)
{
    Bounds b;
    b.min = {x0, y0, z0};
    b.max = {x1, y1, z1};
    b.empty = false;
    return b;
}


std::string scratchDir(const std::string& name)
{
    namespace fs = std::filesystem;
    const fs::path p = fs::path(GALAXYVDB_TEST_TMP) / name;
    fs::remove_all(p);
    fs::create_directories(p);
    return p.string();
}

GalaxyVolume homogeneousCube(int n, double l, float kappa_V, float L_ill, const ModelParams& model)
{
    initVdb();
    GalaxyVolume v;
    const openvdb::CoordBBox box(openvdb::Coord(-n / 2), openvdb::Coord(n - n / 2 - 1));
    auto xf = openvdb::math::Transform::createLinearTransform(l);
    v.density = openvdb::FloatGrid::create(0.0f);
    v.illumination = openvdb::FloatGrid::create(0.0f);
    v.density->setTransform(xf);
    v.illumination->setTransform(xf);
    if (kappa_V > 0.0f) v.density->denseFill(box, kappa_V, true);
    if (L_ill > 0.0f) v.illumination->denseFill(box, L_ill, true);
    v.density->setName("density");
    v.illumination->setName("illumination");
    v.model = model;
    return v;
}

const ModelParams& fastModel()
{
    static const ModelParams m = [] {
        PTableOptions t;
        t.entries = 41;
        t.photons = 20000;
        return ModelParams::defaults(0.6, t);
    }();
    return m;
}

} // namespace galaxy::test
