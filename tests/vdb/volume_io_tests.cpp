// VDB round trips and every bad file.
#include "galaxy/core/error.h"
#include "galaxy/vdb/volume_io.h"
#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <openvdb/io/File.h>

#include <filesystem>
#include <fstream>

using namespace galaxy;
namespace fs = std::filesystem;

namespace {

GalaxyVolume sampleVolume()
{
    GalaxyVolume v = test::homogeneousCube(16, 0.25, 0.0f, 0.0f, test::fastModel());
    auto da = v.density->getAccessor();
    auto ia = v.illumination->getAccessor();
    for (int i = -8; i < 8; ++i)
        for (int j = -8; j < 8; ++j)
            for (int k = -2; k < 2; ++k) {
                da.setValue({i, j, k}, 0.01f * float((i + 8) * (j + 9) + k + 3));
                ia.setValue({i, j, k}, 1.0f + 0.5f * float(i * i + j + 8));
            }
    v.model.star_color = {0.9f, 0.8f, 0.7f};
    v.model.direct_emission = 0.3;
    v.provenance["command_line"] = "test";
    return v;
}

// Writes grids and metadata as raw OpenVDB, bypassing writeVolume's checks.
void writeRaw(const std::string& path, openvdb::GridPtrVec grids, const openvdb::MetaMap& meta = {})
{
    openvdb::io::File f(path);
    f.write(grids, meta);
    f.close();
}

std::string readError(const std::string& path)
{
    try {
        readVolume(path);
    } catch (const IoError& e) {
        return e.what();
    }
    return "";
}

openvdb::FloatGrid::Ptr namedCube(const char* name, float value, double voxel = 0.5)
{
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setName(name);
    g->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
    g->denseFill(openvdb::CoordBBox({0, 0, 0}, {3, 3, 3}), value, true);
    return g;
}

} // namespace

TEST(VolumeIo, RoundTripKeepsValuesAndMetadata)
{
    const std::string dir = test::scratchDir("vdb_roundtrip");
    const GalaxyVolume v = sampleVolume();
    writeVolume(dir + "/v.vdb", v);
    const GalaxyVolume r = readVolume(dir + "/v.vdb");
    EXPECT_TRUE(r.warnings.empty());
    EXPECT_EQ(r.density->activeVoxelCount(), v.density->activeVoxelCount());
    for (auto it = v.density->cbeginValueOn(); it; ++it)
        EXPECT_EQ(r.density->tree().getValue(it.getCoord()), *it);
    for (auto it = v.illumination->cbeginValueOn(); it; ++it)
        EXPECT_EQ(r.illumination->tree().getValue(it.getCoord()), *it);
    EXPECT_DOUBLE_EQ(r.voxelSize(), 0.25);
    EXPECT_DOUBLE_EQ(r.model.albedo, v.model.albedo);
    EXPECT_DOUBLE_EQ(r.model.direct_emission, 0.3);
    EXPECT_EQ(r.model.star_color, v.model.star_color);
    EXPECT_EQ(r.model.extinction_ratio, v.model.extinction_ratio);
    EXPECT_EQ(r.model.p_table.P, v.model.p_table.P);
    EXPECT_EQ(r.provenance.at("command_line"), "test");
    EXPECT_EQ(r.length_unit, "kpc");
    EXPECT_FALSE(fs::exists(dir + "/.v.tmp" + std::to_string(::getpid()) + ".vdb"));
}

TEST(VolumeIo, HalfStorageKeepsHalfPrecision)
{
    const std::string dir = test::scratchDir("vdb_half");
    const GalaxyVolume v = sampleVolume();
    writeVolume(dir + "/h.vdb", v, {.half = true});
    writeVolume(dir + "/f.vdb", v, {.half = false});
    const GalaxyVolume r = readVolume(dir + "/h.vdb");
    for (auto it = v.density->cbeginValueOn(); it; ++it)
        EXPECT_NEAR(r.density->tree().getValue(it.getCoord()), *it, 1e-3 * *it);
    EXPECT_LT(fs::file_size(dir + "/h.vdb"), fs::file_size(dir + "/f.vdb"));
}

TEST(VolumeIo, OptionalEmissionGridRoundTrips)
{
    const std::string dir = test::scratchDir("vdb_emission");
    GalaxyVolume v = sampleVolume();
    v.emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    v.emission->setTransform(v.density->transformPtr());
    v.emission->tree().setValue({1, 2, 0}, openvdb::Vec3s(0.1f, 0.2f, 0.3f));
    writeVolume(dir + "/e.vdb", v);
    const GalaxyVolume r = readVolume(dir + "/e.vdb");
    ASSERT_TRUE(r.emission);
    EXPECT_EQ(r.emission->tree().getValue({1, 2, 0}), openvdb::Vec3s(0.1f, 0.2f, 0.3f));
}

TEST(VolumeIo, MissingMetadataFallsBackAndIsReported)
{
    const std::string dir = test::scratchDir("vdb_nometa");
    writeRaw(dir + "/m.vdb", {namedCube("density", 1.0f), namedCube("illumination", 2.0f)});
    const GalaxyVolume r = readVolume(dir + "/m.vdb");
    EXPECT_DOUBLE_EQ(r.model.albedo, 0.6);
    EXPECT_GE(r.warnings.size(), 5u);
    EXPECT_NO_THROW(r.model.validate());
}

TEST(VolumeIo, NumbersMayBeFloatDoubleOrInt)
{
    const std::string dir = test::scratchDir("vdb_numtypes");
    openvdb::MetaMap meta;
    meta.insertMeta("albedo", openvdb::FloatMetadata(1.0f));
    meta.insertMeta("direct_emission", openvdb::Int32Metadata(2));
    meta.insertMeta("star_color", openvdb::Vec3DMetadata(openvdb::Vec3d(1, 0.5, 0.25)));
    writeRaw(dir + "/n.vdb", {namedCube("density", 1.0f), namedCube("illumination", 2.0f)}, meta);
    const GalaxyVolume r = readVolume(dir + "/n.vdb");
    EXPECT_DOUBLE_EQ(r.model.albedo, 1.0);
    EXPECT_DOUBLE_EQ(r.model.direct_emission, 2.0);
    EXPECT_EQ(r.model.star_color, glm::vec3(1.0f, 0.5f, 0.25f));
}

TEST(VolumeIo, MalformedMetadataIsAnError)
{
    const std::string dir = test::scratchDir("vdb_badmeta");
    openvdb::MetaMap meta;
    meta.insertMeta("albedo", openvdb::StringMetadata("high"));
    writeRaw(dir + "/b.vdb", {namedCube("density", 1.0f), namedCube("illumination", 2.0f)}, meta);
    EXPECT_NE(readError(dir + "/b.vdb").find("metadata 'albedo' is malformed"), std::string::npos);
    openvdb::MetaMap meta2;
    meta2.insertMeta("p_table", openvdb::StringMetadata("0,0.1,x"));
    writeRaw(dir + "/p.vdb", {namedCube("density", 1.0f), namedCube("illumination", 2.0f)}, meta2);
    EXPECT_NE(readError(dir + "/p.vdb").find("'p_table' is malformed"), std::string::npos);
    openvdb::MetaMap meta3;
    meta3.insertMeta("albedo", openvdb::DoubleMetadata(0.0));
    writeRaw(dir + "/a.vdb", {namedCube("density", 1.0f), namedCube("illumination", 2.0f)}, meta3);
    EXPECT_NE(readError(dir + "/a.vdb").find("albedo must be in (0, 1]"), std::string::npos);
}

TEST(VolumeIo, MissingGridIsAClearError)
{
    const std::string dir = test::scratchDir("vdb_missing");
    writeRaw(dir + "/d.vdb", {namedCube("density", 1.0f)});
    const std::string e = readError(dir + "/d.vdb");
    EXPECT_NE(e.find(dir + "/d.vdb: no 'illumination' grid (grids present: 'density')"), std::string::npos) << e;
}

TEST(VolumeIo, WrongGridTypeIsAClearError)
{
    const std::string dir = test::scratchDir("vdb_type");
    auto d = openvdb::DoubleGrid::create(0.0);
    d->setName("density");
    d->tree().setValue({0, 0, 0}, 1.0);
    writeRaw(dir + "/t.vdb", {d, namedCube("illumination", 2.0f)});
    EXPECT_NE(readError(dir + "/t.vdb").find("grid 'density' has type double, expected float"), std::string::npos)
        << readError(dir + "/t.vdb");
}

TEST(VolumeIo, NonUniformTransformIsRefused)
{
    const std::string dir = test::scratchDir("vdb_nonuniform");
    auto d = namedCube("density", 1.0f);
    d->setTransform(openvdb::math::Transform::Ptr(
        new openvdb::math::Transform(openvdb::math::MapBase::Ptr(new openvdb::math::ScaleMap(openvdb::Vec3d(1, 1, 2))))));
    auto i = namedCube("illumination", 1.0f);
    i->setTransform(d->transformPtr());
    writeRaw(dir + "/n.vdb", {d, i});
    EXPECT_NE(readError(dir + "/n.vdb").find("non-uniform transform"), std::string::npos) << readError(dir + "/n.vdb");
}

TEST(VolumeIo, NonInvertibleTransformIsRefused)
{
    // OpenVDB will not build a singular map, but a file can hold one: write a voxel size of 0.37 and
    // overwrite every copy of that double in the file with 0.
    const std::string dir = test::scratchDir("vdb_singular");
    writeRaw(dir + "/s.vdb", {namedCube("density", 1.0f, 0.37), namedCube("illumination", 1.0f, 0.37)});
    std::string bytes;
    {
        std::ifstream in(dir + "/s.vdb", std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    const double from = 0.37, to = 0.0;
    const std::string pat(reinterpret_cast<const char*>(&from), 8), rep(reinterpret_cast<const char*>(&to), 8);
    int patched = 0;
    for (size_t p = bytes.find(pat); p != std::string::npos; p = bytes.find(pat, p + 8), ++patched) bytes.replace(p, 8, rep);
    ASSERT_GT(patched, 0);
    std::ofstream(dir + "/s.vdb", std::ios::binary) << bytes;
    const std::string e = readError(dir + "/s.vdb");
    EXPECT_NE(e.find("non-invertible transform"), std::string::npos) << e;
}

TEST(VolumeIo, VoxelSizesOutsideTheRenderableRangeAreRefused)
{
    // OpenVDB builds no transform much below 1e-5, but a file can hold one: write 0.37 and patch the doubles, as
    // above. 1e30 kpc voxels rendered black and 1e9 never finished; the range's own ends read.
    const std::string dir = test::scratchDir("vdb_voxel_size");
    for (double l : {1e-30, 1e-5, 2e4, 1e9, 1e30}) {
        writeRaw(dir + "/s.vdb", {namedCube("density", 1.0f, 0.37), namedCube("illumination", 1.0f, 0.37)});
        std::string bytes;
        {
            std::ifstream in(dir + "/s.vdb", std::ios::binary);
            bytes.assign(std::istreambuf_iterator<char>(in), {});
        }
        const double from = 0.37;
        const std::string pat(reinterpret_cast<const char*>(&from), 8), rep(reinterpret_cast<const char*>(&l), 8);
        for (size_t p = bytes.find(pat); p != std::string::npos; p = bytes.find(pat, p + 8)) bytes.replace(p, 8, rep);
        std::ofstream(dir + "/s.vdb", std::ios::binary) << bytes;
        const std::string e = readError(dir + "/s.vdb");
        EXPECT_NE(e.find("outside the 0.0001 to 1e+04 kpc galaxyvdb renders"), std::string::npos) << l << ": " << e;
    }
    for (double l : {kMinVoxelKpc, kMaxVoxelKpc}) {
        writeRaw(dir + "/ok.vdb", {namedCube("density", 1.0f, l), namedCube("illumination", 1.0f, l)});
        EXPECT_EQ(readError(dir + "/ok.vdb"), "") << l;
    }
}

TEST(VolumeIo, NegativeAndNonFiniteValuesAreRefused)
{
    const std::string dir = test::scratchDir("vdb_values");
    auto d = namedCube("density", 1.0f);
    d->tree().setValue({1, 1, 1}, -0.5f);
    writeRaw(dir + "/neg.vdb", {d, namedCube("illumination", 1.0f)});
    EXPECT_NE(readError(dir + "/neg.vdb").find("invalid value -0.5"), std::string::npos) << readError(dir + "/neg.vdb");
    auto i = namedCube("illumination", 1.0f);
    i->tree().setValue({2, 1, 1}, std::numeric_limits<float>::quiet_NaN());
    writeRaw(dir + "/nan.vdb", {namedCube("density", 1.0f), i});
    EXPECT_NE(readError(dir + "/nan.vdb").find("grid 'illumination' has an invalid value nan"), std::string::npos)
        << readError(dir + "/nan.vdb");
    auto inf = namedCube("density", 1.0f);
    inf->tree().setValue({0, 1, 1}, std::numeric_limits<float>::infinity());
    writeRaw(dir + "/inf.vdb", {inf, namedCube("illumination", 1.0f)});
    EXPECT_NE(readError(dir + "/inf.vdb").find("invalid value inf"), std::string::npos);
}

TEST(VolumeIo, TruncatedFileIsAClearError)
{
    const std::string dir = test::scratchDir("vdb_truncated");
    writeVolume(dir + "/full.vdb", sampleVolume());
    const auto size = fs::file_size(dir + "/full.vdb");
    for (double keep : {0.2, 0.6, 0.95}) {
        fs::copy_file(dir + "/full.vdb", dir + "/cut.vdb", fs::copy_options::overwrite_existing);
        fs::resize_file(dir + "/cut.vdb", std::uintmax_t(keep * size));
        const std::string e = readError(dir + "/cut.vdb");
        EXPECT_NE(e.find(dir + "/cut.vdb: "), std::string::npos) << "kept " << keep;
        EXPECT_NE(e.find("truncated"), std::string::npos) << "kept " << keep << ": " << e;
    }
}

TEST(VolumeIo, EveryTruncationIsCaughtBeforeOpenVdbReadsIt)
{
    // Cut anywhere (densely through the header, metadata and grid descriptors, then every ~0.5%): always
    // the same clear error, found by the container walk before OpenVDB trusts a garbage length (which
    // made it allocate gigabytes for a "string" at some cuts).
    const std::string dir = test::scratchDir("vdb_truncated_all");
    writeVolume(dir + "/full.vdb", sampleVolume());
    const std::uintmax_t size = fs::file_size(dir + "/full.vdb");
    std::vector<std::uintmax_t> cuts;
    for (std::uintmax_t k = 8; k < std::min<std::uintmax_t>(size, 1200); k += 3) cuts.push_back(k);
    for (std::uintmax_t k = 1200; k < size; k += std::max<std::uintmax_t>(1, size / 200)) cuts.push_back(k);
    cuts.push_back(size - 1);
    for (std::uintmax_t keep : cuts) {
        fs::copy_file(dir + "/full.vdb", dir + "/cut.vdb", fs::copy_options::overwrite_existing);
        fs::resize_file(dir + "/cut.vdb", keep);
        const std::string e = readError(dir + "/cut.vdb");
        ASSERT_NE(e.find("truncated or corrupt VDB file"), std::string::npos) << "kept " << keep << " of " << size << ": " << e;
    }
}

TEST(VolumeIo, NotAVdbIsAClearError)
{
    const std::string dir = test::scratchDir("vdb_text");
    std::ofstream(dir + "/x.vdb") << "this is a text file, not a volume\n";
    EXPECT_EQ(readError(dir + "/x.vdb"), dir + "/x.vdb: not a VDB file");
    EXPECT_EQ(readError(dir + "/none.vdb"), dir + "/none.vdb: no such file");
}

TEST(VolumeIo, FailedWriteLeavesNothing)
{
    const std::string dir = test::scratchDir("vdb_failwrite");
    EXPECT_THROW(writeVolume(dir + "/no/such/dir/v.vdb", sampleVolume()), IoError);
    GalaxyVolume bad = sampleVolume();
    bad.model.albedo = 2.0;
    EXPECT_THROW(writeVolume(dir + "/v.vdb", bad), InputError);
    EXPECT_TRUE(fs::is_empty(dir));
}

TEST(VolumeIo, InfoDescribesGridsAndValidity)
{
    const std::string dir = test::scratchDir("vdb_info");
    writeVolume(dir + "/v.vdb", sampleVolume());
    const nlohmann::json j = describeVolumeFile(dir + "/v.vdb");
    ASSERT_EQ(j["grids"].size(), 2u);
    EXPECT_EQ(j["grids"][0]["name"], "density");
    EXPECT_EQ(j["grids"][0]["active_voxels"], 16 * 16 * 4);
    EXPECT_EQ(j["file_size_bytes"], fs::file_size(dir + "/v.vdb"));
    EXPECT_TRUE(j["galaxy_volume"]["valid"].get<bool>());
    EXPECT_DOUBLE_EQ(j["grids"][0]["world_bounds"][0][0].get<double>(), -8.5 * 0.25);
}
